r"""When a solve stops: one :class:`Deadline` for every method.

The stopping vocabulary is the same for all methods:

* a **time limit** (wall-clock seconds for the whole solve, a production
  promise), carried by a :class:`Deadline` that every method polls;
* an **iteration budget** (generations, plans, iterations), a field of the
  method's typed parameters: what experiments use, since it is reproducible;
* an **interrupt** (Ctrl-C): :func:`request_interrupt` sets one process-wide
  flag that :meth:`Deadline.expired` reports, so every method stops at its
  next poll and returns its best plan with status ``interrupted``.

A method polls ``deadline.expired()`` in its loop (cheap: one clock read and
one flag read) and asks ``deadline.remaining()`` before handing a budget to an
external solver (HiGHS, OR-Tools), which is also told to stop on an interrupt.

A deadline also carries an optional **progress sink** (:mod:`instances.progress`): a method
tells it of an improved plan or bound with ``deadline.report(value=..., bound=...)``, which does
nothing without a sink. A deadline takes the sink installed by
:func:`instances.progress.installed` when it is made, and passes it on to its :meth:`Deadline.sub`
deadlines.
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from instances.errors import EdvrpError
from instances.progress import ProgressSink, current_sink

_INTERRUPT = threading.Event()


def request_interrupt() -> None:
    """Ask every running solve to stop at its next poll (the CLI's SIGINT handler calls this)."""
    _INTERRUPT.set()


def clear_interrupt() -> None:
    """Forget an earlier interrupt request (before a new solve)."""
    _INTERRUPT.clear()


def interrupt_requested() -> bool:
    """True once :func:`request_interrupt` was called (until :func:`clear_interrupt`)."""
    return _INTERRUPT.is_set()


def check_time_limit(time_limit: float | None, name: str = "time_limit") -> float | None:
    """``time_limit`` as a float (None = no limit); anything but a finite number >= 0 raises."""
    if time_limit is None:
        return None
    if isinstance(time_limit, bool):
        raise EdvrpError(f"{name}: {time_limit!r} is not a number of seconds")
    try:
        t = float(time_limit)
    except (TypeError, ValueError):
        raise EdvrpError(f"{name}: {time_limit!r} is not a number of seconds") from None
    if not (math.isfinite(t) and t >= 0):
        raise EdvrpError(f"{name}: {time_limit!r} must be a finite number of seconds >= 0")
    return t


def process_age() -> float | None:
    """Seconds since this process started (interpreter start-up and imports included), or None
    where the system does not tell (Linux's ``/proc/self/stat``, at clock-tick resolution).

    A command's ``--time-limit`` counts from here, so that the imports before the command's own
    first line count too.
    """
    try:
        with open("/proc/self/stat", "rb") as f:
            stat = f.read().decode("ascii", "replace")
        # the command name (field 2) is in parentheses and may hold spaces: split after its last ')'
        fields = stat[stat.rindex(")") + 2:].split()
        started = int(fields[19]) / os.sysconf("SC_CLK_TCK")  # field 22: start time in ticks since boot
        age = time.clock_gettime(time.CLOCK_BOOTTIME) - started
    except (OSError, ValueError, IndexError, AttributeError):
        return None
    return age if 0.0 <= age < 86400.0 * 365 else None


@dataclass
class Deadline:
    """A wall-clock budget started at construction (``time.perf_counter`` based).

    Parameters
    ----------
    time_limit : float or None
        Seconds from now; None means no time limit (only an interrupt stops).
    start : float, optional
        A ``time.perf_counter()`` value to count from (default: now), so that a
        caller's set-up time counts against the limit.
    progress : ProgressSink or None, optional
        Where :meth:`report` sends progress (default: the sink installed by
        :func:`instances.progress.installed`, if any).
    """

    time_limit: float | None = None
    start: float = field(default_factory=time.perf_counter)
    progress: ProgressSink | None = field(default_factory=current_sink, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.time_limit = check_time_limit(self.time_limit)

    @property
    def at(self) -> float:
        """The ``time.perf_counter()`` value at which time is up (inf without a limit)."""
        return math.inf if self.time_limit is None else self.start + self.time_limit

    def elapsed(self) -> float:
        """Seconds since the start."""
        return time.perf_counter() - self.start

    def remaining(self) -> float:
        """Seconds left (inf without a limit; 0 once interrupted or expired)."""
        if _INTERRUPT.is_set():
            return 0.0
        return max(0.0, self.at - time.perf_counter())

    def timed_out(self) -> bool:
        """True once the time limit has passed (an interrupt does not count)."""
        return time.perf_counter() >= self.at

    @staticmethod
    def interrupted() -> bool:
        """True once the user asked every solve to stop."""
        return _INTERRUPT.is_set()

    def expired(self) -> bool:
        """True when the method must stop: time is up or an interrupt was requested."""
        return _INTERRUPT.is_set() or time.perf_counter() >= self.at

    def sub(self, share: float = 1.0, seconds: float | None = None) -> Deadline:
        """A deadline for a sub-step: ``share`` of the time left (capped at ``seconds``), never later than this one.

        It reports progress to the same sink.
        """
        left = self.remaining() if self.time_limit is not None else math.inf
        limit = left * share
        if seconds is not None:
            limit = min(limit, seconds)
        return Deadline(None if math.isinf(limit) else limit, progress=self.progress)

    def report(self, value: float | None = None, bound: float | None = None) -> None:
        """Tell the progress sink of an improved plan ``value`` and/or lower ``bound`` (a no-op without one)."""
        if self.progress is not None:
            self.progress.report(value, bound)


#: seconds after which :func:`hard_stop`'s timer fires again while its block has not stopped
REFIRE_S = 0.05


class DeadlineReached(Exception):
    """The deadline passed inside code that cannot poll it (raised by :func:`hard_stop`)."""


@contextmanager
def hard_stop(deadline: Deadline, active: bool = True) -> Iterator[None]:
    """Within the block, raise :class:`DeadlineReached` once ``deadline`` passes.

    For steps that do not poll a deadline (building a large MIP with Pyomo): a timer (``SIGALRM``)
    raises in the main thread at the deadline, wherever the Python code is. A no-op without a time
    limit, with ``active`` false, or outside the main thread. An enclosing timer (an outer
    :func:`hard_stop`, the CLI's own) is restored afterwards with the time it had left.
    """
    if not active or deadline.time_limit is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    left = deadline.remaining()
    if left <= 0.0:
        raise DeadlineReached(f"the time limit ({deadline.time_limit:g} s) had passed")

    done = [False]  # the block has ended (its clean-up below has begun): the timer must not raise any more

    def fire(signum: int, frame: object) -> None:
        if done[0]:
            # a signal delivered while the clean-up runs: raising there would skip it and leave the timer
            # armed (it then fired outside the block, and killed the process once its handler was reset)
            return
        # a signal that lands in a finaliser (__del__, a weakref callback during garbage collection) has
        # its exception swallowed: fire again shortly until the block has really stopped
        signal.setitimer(signal.ITIMER_REAL, REFIRE_S)
        raise DeadlineReached(f"the time limit ({deadline.time_limit:g} s) ran out")

    t_set = time.perf_counter()
    outer_left, _ = signal.getitimer(signal.ITIMER_REAL)
    previous = signal.signal(signal.SIGALRM, fire)
    # an outer timer due earlier ends this block at its time too (then re-armed below)
    signal.setitimer(signal.ITIMER_REAL, left if outer_left <= 0 else min(left, outer_left))
    try:
        yield
    finally:
        done[0] = True  # first, before anything that lets a pending signal run (a call)
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
        if outer_left > 0:
            signal.setitimer(signal.ITIMER_REAL, max(1e-6, outer_left - (time.perf_counter() - t_set)))


__all__ = ["Deadline", "DeadlineReached", "hard_stop", "REFIRE_S", "request_interrupt", "clear_interrupt",
           "interrupt_requested", "check_time_limit", "process_age"]
