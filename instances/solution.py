"""Plans: one route per machine, each a list of (line, entrance) steps.

A step (p, e) means the machine enters line p at entrance e and leaves it at
the other end 1 - e. A route may be empty: that machine stays in the garage.
The chromosome encoding used by the GA (a permutation T of the lines with
their entrances, plus M-1 sorted cut points) converts to and from this form.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from instances.errors import EdvrpError
from instances.formats.numbers import INT_MAX, number, show

Step = tuple[int, int]
Route = tuple[Step, ...]


def _as_routes(routes: Iterable[Iterable[Sequence[int]]]) -> tuple[Route, ...]:
    out = []
    for k, r in enumerate(routes):
        steps = []
        for i, s in enumerate(r):
            try:
                p, e = s
            except (TypeError, ValueError):
                raise EdvrpError(f"routes[{k}][{i}]: a step is [line, entrance], got {show(s)}") from None
            if not (type(p) is int and type(e) is int and abs(p) <= INT_MAX and abs(e) <= INT_MAX):
                p, e = (int(number(v, f"routes[{k}][{i}]: {what}", integer=True))
                        for what, v in (("line", p), ("entrance", e)))
            steps.append((p, e))
        out.append(tuple(steps))
    return tuple(out)


@dataclass(frozen=True)
class Solution:
    """A plan plus the metadata of the run that produced it.

    ``values`` (distance, time, fuel) are filled by the evaluator, never by a
    solver's own objective. What a solve found out (status, bound, gap, the
    method's statistics) is in its :class:`~instances.result.Result`.
    """

    routes: tuple[Route, ...]
    objective: str | None = None
    method: str | None = None
    seed: int | None = None
    runtime_s: float | None = None
    instance: str | None = None
    values: dict[str, float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "routes", _as_routes(self.routes))

    @property
    def n_machines(self) -> int:
        return len(self.routes)

    def steps(self) -> list[tuple[int, int, int]]:
        """All steps as (machine, line, entrance)."""
        return [(k, p, e) for k, r in enumerate(self.routes) for p, e in r]

    def replace(self, **changes: Any) -> Solution:
        return replace(self, **changes)

    # -- chromosome conversion ----------------------------------------------
    def to_chromosome(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (lines, entrances, cuts): T as two int arrays and M-1 cut points.

        Machine k serves positions ``cuts[k-1]:cuts[k]`` with cuts[-1] = 0 and
        cuts[M-1] = L implied.
        """
        lines = np.array([p for r in self.routes for p, _ in r], dtype=np.int64)
        ent = np.array([e for r in self.routes for _, e in r], dtype=np.int64)
        cuts = np.cumsum([len(r) for r in self.routes])[:-1].astype(np.int64)
        return lines, ent, cuts

    @classmethod
    def from_chromosome(cls, lines: Sequence[int] | np.ndarray, entrances: Sequence[int] | np.ndarray,
                        cuts: Sequence[int] | np.ndarray, **meta: Any) -> Solution:
        """Inverse of :meth:`to_chromosome` (cuts are M-1 sorted positions)."""
        p = np.asarray(lines, dtype=np.int64)
        e = np.asarray(entrances, dtype=np.int64)
        bounds = [0, *[int(c) for c in cuts], p.size]
        routes = [tuple(zip(p[a:b].tolist(), e[a:b].tolist())) for a, b in zip(bounds[:-1], bounds[1:])]
        return cls(tuple(routes), **meta)
