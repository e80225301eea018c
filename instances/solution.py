"""Plans: one route per machine, each a list of (line, entrance) steps.

A step (p, e) means the machine enters line p at entrance e and leaves it at
the other end 1 - e. A route may be empty: that machine stays in the garage.
On a capacitated instance a route also has *refill stops*
(:attr:`Solution.refills`): machine k's stops are pairs (after, site), "after
the route's first ``after`` lines, drive to node ``site`` (the depot or a yard
that is a refill site) and refill or unload there"; ``after`` runs from 0 (before
the first line, for a machine that starts part-loaded) to the route's length
minus one, strictly increasing. Files write the stops in the route itself, as
``{"refill": site}`` between the ``[line, entrance]`` steps.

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
#: A refill stop: (after, site): after the route's first ``after`` lines, go to node ``site``.
Stop = tuple[int, int]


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


def _as_refills(refills: Iterable[Iterable[Sequence[int]]], n_routes: int) -> tuple[tuple[Stop, ...], ...]:
    """Stops per route as int pairs; ``()`` when no route has one (every uncapacitated plan)."""
    out = []
    for k, r in enumerate(refills):
        stops = []
        for i, s in enumerate(r):
            try:
                a, site = s
            except (TypeError, ValueError):
                raise EdvrpError(f"refills[{k}][{i}]: a stop is [after, site], got {show(s)}") from None
            a, site = (int(number(v, f"refills[{k}][{i}]: {what}", lo=0, hi=INT_MAX, integer=True))
                       for what, v in (("after", a), ("site", site)))
            stops.append((a, site))
        out.append(tuple(stops))
    if len(out) > n_routes:
        raise EdvrpError(f"refills: {len(out)} lists of stops for {n_routes} routes")
    if not any(out):
        return ()
    return tuple(out) + ((),) * (n_routes - len(out))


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
    refills: tuple[tuple[Stop, ...], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "routes", _as_routes(self.routes))
        object.__setattr__(self, "refills", _as_refills(self.refills, len(self.routes)))

    def stops(self, k: int) -> tuple[Stop, ...]:
        """Machine k's refill stops (empty when the plan has none)."""
        return self.refills[k] if k < len(self.refills) else ()

    @property
    def n_stops(self) -> int:
        """Total number of refill stops."""
        return sum(len(r) for r in self.refills)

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
