"""argparse value types of the ``edvrp`` CLI (an error becomes exit code 2 with argparse's message)."""

from __future__ import annotations

import argparse
from collections.abc import Callable


def int_at_least(low: int, what: str = "") -> Callable[[str], int]:
    """An argparse type: an integer >= ``low`` (``what`` names it in the docstring, e.g. a seed)."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"{v} must be at least {low}")
        return v

    parse.__doc__ = f"An integer >= {low}{f' ({what})' if what else ''}."
    return parse


#: an integer >= 1 (counts: machines, population, plans, threads)
positive_int = int_at_least(1)
#: an integer >= 0 (seeds)
nonneg_int = int_at_least(0, "a seed")


def nonneg_float(text: str) -> float:
    """A finite-or-infinite number >= 0 (NaN refused)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"{v} must be >= 0")
    return v
