"""A small progress bar for long report campaigns (no extra dependency).

On a terminal the bar redraws one stderr line (done/total, rate, ETA, failures) at
most ten times a second; when stderr is not a terminal (CI, ``nohup``, a pipe) it
stays silent and only the final summary line is written, so logs stay readable.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress", "format_duration"]


def format_duration(seconds: float) -> str:
    """``h:mm:ss`` (or ``m:ss`` under an hour) for a duration in seconds; ``?`` if unknown."""
    if not seconds >= 0 or seconds == float("inf"):
        return "?"
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Progress of ``total`` tasks, ``skipped`` of which were already done.

    Parameters
    ----------
    total
        Number of tasks in the campaign (including skipped ones).
    desc
        Label printed in front of the bar and the summary.
    skipped
        Tasks already done before the run (counted as done, excluded from the rate).
    stream
        Where to write (default ``sys.stderr``).
    enabled
        Draw the live bar; default: only when ``stream`` is a terminal. The final
        summary line is written either way (unless ``summary=False``).
    summary
        Write the one-line summary in :meth:`close`.
    """

    _MIN_INTERVAL = 0.1  # seconds between redraws

    def __init__(
        self,
        total: int,
        desc: str = "",
        skipped: int = 0,
        stream: TextIO | None = None,
        enabled: bool | None = None,
        summary: bool = True,
    ) -> None:
        self.total = int(total)
        self.desc = desc
        self.skipped = int(skipped)
        self.done = 0  # tasks finished in this run (ok or failed)
        self.failed = 0
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = enabled
        self.summary = summary
        self._start = time.monotonic()
        self._last_draw = 0.0
        self._closed = False
        if self.enabled:
            self._draw(force=True)

    # -- state -----------------------------------------------------------------------------------
    @property
    def elapsed(self) -> float:
        return time.monotonic() - self._start

    @property
    def rate(self) -> float:
        """Tasks per second finished in this run (skipped ones excluded)."""
        el = self.elapsed
        return self.done / el if el > 0 else 0.0

    @property
    def remaining(self) -> int:
        return max(self.total - self.skipped - self.done, 0)

    @property
    def eta(self) -> float:
        r = self.rate
        return self.remaining / r if r > 0 else float("inf")

    def update(self, n: int = 1, failed: int = 0) -> None:
        """Record ``n`` finished tasks, ``failed`` of which failed."""
        self.done += n
        self.failed += failed
        if self.enabled:
            self._draw()

    # -- output ----------------------------------------------------------------------------------
    def line(self, width: int = 24) -> str:
        """The bar's text (without carriage return)."""
        count = self.skipped + self.done
        frac = count / self.total if self.total else 1.0
        filled = int(round(width * frac))
        bar = "#" * filled + "." * (width - filled)
        head = f"{self.desc}: " if self.desc else ""
        fail = f", {self.failed} failed" if self.failed else ""
        return (
            f"{head}{count}/{self.total} [{bar}] {100 * frac:3.0f}% "
            f"{self.rate:.2f} task/s ETA {format_duration(self.eta)}{fail}"
        )

    def clear(self) -> None:
        """Blank the live bar so a log message can be printed on a clean line (redrawn later)."""
        if self.enabled and not self._closed:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self._last_draw = 0.0  # redraw on the next update

    def _draw(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last_draw < self._MIN_INTERVAL and self.remaining:
            return
        self._last_draw = now
        # \033[K clears what a longer previous line (or a log message) left behind.
        self.stream.write("\r" + self.line() + "\033[K")
        self.stream.flush()

    def summary_line(self, interrupted: bool = False) -> str:
        head = f"{self.desc}: " if self.desc else ""
        state = "interrupted:" if interrupted else "done:"
        ran = self.done
        parts = [f"{ran} run", f"{self.skipped} skipped (already in CSV)"]
        parts.append(f"{self.failed} failed")
        left = f", {self.remaining} not run" if self.remaining else ""
        return (
            f"{head}{state} {self.total} tasks, " + ", ".join(parts) + left
            + f" in {format_duration(self.elapsed)} ({self.rate:.2f} task/s)"
        )

    def close(self, interrupted: bool = False) -> None:
        """Finish the bar and write the summary line (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self.enabled:
            self._draw(force=True)
            self.stream.write("\n")
        if self.summary:
            self.stream.write(self.summary_line(interrupted) + "\n")
        self.stream.flush()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(interrupted=exc_type is not None)
