r"""Progress of a long solve: the best value and bound so far, shown on one terminal line.

Every method polls a :class:`~instances.stopping.Deadline`; the deadline carries an optional
**progress sink** (:class:`ProgressSink`), and a method tells it of an improved incumbent value or
a better lower bound with one short call::

    deadline.report(value=best_value)        # a heuristic's new best plan
    deadline.report(bound=lower_bound)       # an exact solver's or a bound's new bound

Without a sink (the default: a library call, a test, a campaign) the call does nothing. The sink
keeps the best of what it was told, over all the methods of one command (certify runs a heuristic,
then exact solvers; every objective is minimised)::

    value = min(reported values),   bound = max(reported bounds),
    gap = (value - bound) / value   (when both are known and value > 0)

A :class:`LineDisplay` is the sink of the CLI (``edvrp certify``, ``edvrp solve`` with a time
limit above 10 s, ``edvrp replan``): while it runs, a background thread redraws one line on
standard error, ``\r`` then the text then an erase-to-end-of-line, at most :data:`REDRAW_S`
apart (4 times a second) -- the best value, the bound, the gap and the elapsed seconds::

    best 12345.67 m | bound 12001.20 m | gap 2.790 % | 12.3 s

and erases the line when the command ends, before the result is printed. :func:`terminal_display`
gives one only when the stream is a terminal (``isatty()``), so nothing extra reaches a file, a
pipe or a CI log; ``--quiet`` turns it off on a terminal too. Reporting itself writes nothing: it
is two comparisons under a lock, cheap enough for a search's inner loop.

The CLI installs the sink for the command with :func:`installed`; every deadline constructed
while it is installed (and every :meth:`~instances.stopping.Deadline.sub` deadline of one) carries
it, so the methods need no new argument.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Protocol, TextIO

#: seconds between two redraws of the progress line (at most 4 per second)
REDRAW_S = 0.25

#: erase from the cursor to the end of the line (ANSI EL)
_ERASE = "\x1b[K"


class ProgressSink(Protocol):
    """Where a method reports progress (see the module docstring)."""

    def report(self, value: float | None = None, bound: float | None = None) -> None:
        """An improved incumbent ``value`` and/or lower ``bound`` (either may be None)."""


@dataclass
class ProgressState:
    """What a sink knows: the best (smallest) value and the best (largest) bound reported so far."""

    value: float | None = None
    bound: float | None = None

    def update(self, value: float | None = None, bound: float | None = None) -> None:
        """Keep the smaller value and the larger bound (NaN and None are ignored)."""
        if value is not None and not math.isnan(value) and (self.value is None or value < self.value):
            self.value = float(value)
        if bound is not None and not math.isnan(bound) and (self.bound is None or bound > self.bound):
            self.bound = float(bound)


def _number(x: float) -> str:
    """A value for the progress line: 2 decimals up to a million, else 6 significant digits."""
    if not math.isfinite(x):
        return str(x)
    return f"{x:.2f}" if abs(x) < 1e6 else f"{x:.6g}"


def format_progress(state: ProgressState, elapsed: float, unit: str = "") -> str:
    r"""The progress line: ``best V | bound B | gap G % | T s`` (``-`` for what is not known yet).

    Parameters
    ----------
    state : ProgressState
        The best value and bound so far.
    elapsed : float
        Seconds since the command started.
    unit : str
        The objective's unit (``m``, ``s``, ``L``), appended to the value and the bound.

    Notes
    -----
    The gap is :math:`(V - B) / V` in per cent, shown when both are known and :math:`V > 0`
    (clipped at 0 when a rounded bound passes the value).
    """
    u = f" {unit}" if unit else ""
    best = "-" if state.value is None else _number(state.value) + u
    bound = "-" if state.bound is None else _number(state.bound) + u
    parts = [f"best {best}", f"bound {bound}"]
    if state.value is not None and state.bound is not None and state.value > 0:
        parts.append(f"gap {100.0 * max(0.0, state.value - state.bound) / state.value:.3f} %")
    parts.append(f"{elapsed:.1f} s")
    return " | ".join(parts)


class LineDisplay:
    """A progress sink that redraws one line on a terminal stream (see the module docstring).

    Parameters
    ----------
    stream : text stream
        Where the line goes (standard error); it is written to only by :meth:`draw` and :meth:`close`.
    unit : str
        The objective's unit, for :func:`format_progress`.
    start : float, optional
        A ``clock()`` value the elapsed seconds count from (default: now).
    clock : callable
        The clock (``time.perf_counter``).
    """

    def __init__(self, stream: TextIO, unit: str = "", start: float | None = None,
                 clock: Callable[[], float] = time.perf_counter):
        self.stream = stream
        self.unit = unit
        self.clock = clock
        self.start = clock() if start is None else start
        self.state = ProgressState()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._drawn = False

    def report(self, value: float | None = None, bound: float | None = None) -> None:
        """Record an improved value or bound (nothing is written here)."""
        with self._lock:
            self.state.update(value, bound)

    def text(self) -> str:
        """The line as it would be drawn now."""
        with self._lock:
            state = ProgressState(self.state.value, self.state.bound)
        return format_progress(state, self.clock() - self.start, self.unit)

    def draw(self) -> None:
        """Redraw the line: ``\\r``, the text, erase to the end of the line (no newline)."""
        try:
            self.stream.write("\r" + self.text() + _ERASE)
            self.stream.flush()
            self._drawn = True
        except (OSError, ValueError):  # a closed terminal: stop drawing
            self._stop.set()

    def erase(self) -> None:
        """Erase the line now (before another message goes to the stream); the next redraw draws it again.

        Takes no lock: the CLI's Ctrl-C handler calls it, in the main thread, wherever that thread is.
        """
        if self._drawn:
            try:
                self.stream.write("\r" + _ERASE)
                self.stream.flush()
            except (OSError, ValueError, RuntimeError):  # RuntimeError: a reentrant write, given up
                pass

    def _run(self) -> None:
        while not self._stop.wait(REDRAW_S):
            self.draw()

    def open(self) -> LineDisplay:
        """Start redrawing every :data:`REDRAW_S` seconds in a daemon thread."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="edvrp-progress", daemon=True)
            self._thread.start()
        return self

    def close(self) -> None:
        """Stop redrawing and erase the line (when one was drawn), so that what follows starts clean."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        if self._drawn:
            try:
                self.stream.write("\r" + _ERASE)
                self.stream.flush()
            except (OSError, ValueError):
                pass
            self._drawn = False


def is_terminal(stream: object) -> bool:
    """Whether ``stream`` is a terminal (``isatty()`` true; a stream without it, or closed, is not)."""
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty()) if callable(isatty) else False
    except (OSError, ValueError):
        return False


def terminal_display(stream: TextIO, enabled: bool = True, unit: str = "",
                     start: float | None = None) -> LineDisplay | None:
    """A :class:`LineDisplay` on ``stream`` when ``enabled`` and the stream is a terminal, else None."""
    if not enabled or not is_terminal(stream):
        return None
    return LineDisplay(stream, unit=unit, start=start)


_SINK: list[ProgressSink | None] = [None]


def current_sink() -> ProgressSink | None:
    """The sink installed by :func:`installed` (None: none); a new deadline carries it."""
    return _SINK[0]


def erase_line() -> None:
    """Erase the installed :class:`LineDisplay`'s line, if any (before printing a message on its stream)."""
    sink = _SINK[0]
    if isinstance(sink, LineDisplay):
        sink.erase()


@contextmanager
def installed(sink: ProgressSink | None) -> Iterator[ProgressSink | None]:
    """Within the block, deadlines carry ``sink``; a :class:`LineDisplay` is opened and closed with it.

    ``sink`` None installs nothing (the block runs as it would without it). The previous sink is
    restored afterwards.
    """
    previous = _SINK[0]
    if sink is not None:
        _SINK[0] = sink
    if isinstance(sink, LineDisplay):
        sink.open()
    try:
        yield sink
    finally:
        _SINK[0] = previous
        if isinstance(sink, LineDisplay):
            sink.close()


__all__ = ["ProgressSink", "ProgressState", "LineDisplay", "format_progress", "terminal_display", "is_terminal",
           "installed", "current_sink", "erase_line", "REDRAW_S"]
