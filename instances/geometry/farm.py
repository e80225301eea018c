r"""The :class:`Farm`: field geometry, working lines, depot and passable graph.

A farm is built by :func:`instances.geometry.pipeline.build_farm` from its *defining*
data (field polygons, swath width, headland width, depot, extra roads, swath
angles); everything else (working areas, lines, graph, d*) is derived, so a
farm file stores only the defining data and rebuilds the rest on load.

Lines are numbered 1..L grouped by field, in order across each field
(``rank`` 0, 1, ...). Entrance 0 of every line of a field is on the same
side, so alternating entrances over consecutive ranks is a boustrophedon.

Capacity (optional): a field's application ``rate`` (the user's unit per
hectare: L/ha, kg/ha or t/ha) gives each of its lines the demand

.. math:: q_i = \mathrm{rate} \cdot w \cdot l_i / 10\,000

(w the swath width and l_i the line length in m; 10,000 m^2 = 1 ha), in the
rate's unit (L, kg or t): the unit of the machines' capacities. A field
without a rate has demand 0 on its lines when another field has one. Refill
(or unload) sites are the depot and every yard marked ``refill``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from shapely.geometry import LineString, Polygon

from instances.geometry.graph import PassableGraph, distance_tensor
from instances.instance import Instance
from instances.machines import Machine


@dataclass(frozen=True)
class WorkingLine:
    """One working line: id 1..L, its field, rank across the field, two entrances."""

    id: int
    field: int
    rank: int
    entrances: tuple[tuple[float, float], tuple[float, float]]
    length: float


@dataclass(eq=False)
class Farm:
    """A farm (see module docstring).

    Defining data: ``fields``, ``swath_width``, ``headland``, ``depot``,
    ``roads``, ``angles`` (the swath direction used in each field, radians),
    ``pieces``, ``yard_names`` and ``yard_points`` (where machines may start
    or end; node L+1+y of d*), ``rates`` (per field, the application rate per
    hectare or None; ``()`` = no rates) and ``yard_refill`` (per yard, whether it
    is a refill site; ``()`` = none). Derived: ``working_areas``, ``lines``,
    ``graph``, ``entrance_nodes`` ((L+1+Y, 2) graph nodes; row 0 the depot,
    rows L+1.. the yards), ``depot_node``.
    """

    fields: tuple[Polygon, ...]
    swath_width: float
    headland: float
    depot: tuple[float, float]
    roads: tuple[LineString, ...]
    angles: tuple[float, ...]
    pieces: str
    working_areas: tuple[Polygon, ...]
    lines: tuple[WorkingLine, ...]
    graph: PassableGraph
    entrance_nodes: np.ndarray
    depot_node: int
    _distance: np.ndarray | None = field(default=None, repr=False)
    yard_names: tuple[str, ...] = ()
    yard_points: tuple[tuple[float, float], ...] = ()
    rates: tuple[float | None, ...] = ()
    yard_refill: tuple[bool, ...] = ()
    _drivable: dict[tuple[float, bool], Any] = field(default_factory=dict, repr=False)

    @property
    def n_lines(self) -> int:
        return len(self.lines)

    @property
    def n_fields(self) -> int:
        return len(self.fields)

    @property
    def n_yards(self) -> int:
        return len(self.yard_points)

    def yard_node(self, name: str) -> int | None:
        """Node index (L+1+y) of the yard called ``name``; None if there is none."""
        try:
            return self.n_lines + 1 + self.yard_names.index(name)
        except ValueError:
            return None

    def node_name(self, node: int) -> str:
        """``depot`` for node 0, the yard's name for a yard node."""
        return "depot" if node == 0 else self.yard_names[node - self.n_lines - 1]

    def distance(self) -> np.ndarray:
        """d* tensor (L+1+Y, L+1+Y, 2, 2) by shortest paths over the passable graph (cached).

        Exactly symmetric: ``d[i, j, a, b] == d[j, i, b, a]``.
        """
        if self._distance is None:
            d = distance_tensor(self.graph, self.entrance_nodes)
            # Dijkstra from each end sums the same path in another order; make d exactly symmetric
            d = np.minimum(d, d.transpose(1, 0, 3, 2))
            d.setflags(write=False)
            self._distance = d
        return self._distance

    def drivable(self, radius: float = 0.0, reverse: bool = False) -> Any:
        """The :class:`~instances.geometry.turns.DrivableDistance` of machines with turning radius r (m)
        that may (not) reverse, cached per (r, reverse); r = 0 is :meth:`distance` exactly."""
        from instances.geometry.turns import drivable_distance

        key = (float(radius), bool(reverse) and radius > 0)
        if key not in self._drivable:
            self._drivable[key] = drivable_distance(self, *key)
        return self._drivable[key]

    def transition_xy(self, i: int, a: int, j: int, b: int, radius: float = 0.0,
                      reverse: bool = False) -> np.ndarray:
        """Polyline (K, 2) of the transition from entrance a of i to entrance b of j as a machine with
        turning radius r drives it: the sampled headland turn, else the road route (out along the
        connector, the graph, in along the connector); r = 0: :meth:`path_xy`."""
        if radius <= 0:
            return self.path_xy(i, a, j, b)
        from instances.geometry.turns import reversed_path, road_route_xy

        dd = self.drivable(radius, reverse)
        if (i, a, j, b) in dd.turns:
            return dd.turns[(i, a, j, b)].points()
        if (j, b, i, a) in dd.turns:
            return reversed_path(dd.turns[(j, b, i, a)]).points()
        return road_route_xy(self, i, a, j, b)

    def line_length(self) -> np.ndarray:
        """[0, l_1, .., l_L]."""
        return np.array([0.0] + [ln.length for ln in self.lines])

    def line_field(self) -> np.ndarray:
        """Field id per node (-1 for the depot)."""
        return np.array([-1] + [ln.field for ln in self.lines], dtype=np.int64)

    def line_rank(self) -> np.ndarray:
        """Rank across its field per node (0 for the depot)."""
        return np.array([0] + [ln.rank for ln in self.lines], dtype=np.int64)

    @property
    def has_rates(self) -> bool:
        """True when some field has an application rate (the lines have demands)."""
        return any(r is not None for r in self.rates)

    def field_rate(self, k: int) -> float | None:
        """The application rate of field k (per hectare), None when it has none."""
        return self.rates[k] if k < len(self.rates) else None

    def line_demand(self) -> np.ndarray | None:
        r"""[0, q_1, .., q_L] with :math:`q_i = \mathrm{rate} \cdot w \cdot l_i / 10^4` (None without rates)."""
        if not self.has_rates:
            return None
        w = self.swath_width
        return np.array([0.0] + [(self.field_rate(ln.field) or 0.0) * w * ln.length / 1e4 for ln in self.lines])

    def refill_yards(self) -> tuple[int, ...]:
        """Nodes (L+1+y) of the yards that are refill sites."""
        return tuple(self.n_lines + 1 + y for y, on in enumerate(self.yard_refill) if on)

    def refill_sites(self) -> tuple[int, ...] | None:
        """The instance's refill sites: the depot and the refill yards when the farm has rates or refill
        yards, else None (the instance's default)."""
        if not self.has_rates and not self.refill_yards():
            return None
        return (0, *self.refill_yards())

    def entrance_xy(self, i: int, a: int) -> tuple[float, float]:
        """Coordinates of entrance a of node i (node 0: the depot; nodes L+1..: the yards)."""
        if i == 0:
            return self.depot
        if i > self.n_lines:
            return self.yard_points[i - self.n_lines - 1]
        return self.lines[i - 1].entrances[a]

    def path_xy(self, i: int, a: int, j: int, b: int) -> np.ndarray:
        """Polyline (K, 2) of one shortest passable path from entrance a of i to entrance b of j."""
        nodes = self.graph.path(int(self.entrance_nodes[i, a]), int(self.entrance_nodes[j, b]))
        return np.array([self.graph.points[q] for q in nodes], dtype=float)

    def edges_xy(self, kind: str | None = None) -> list[tuple[tuple[float, float], tuple[float, float], str]]:
        """Graph edges as coordinate pairs with their kind (``road``, ``connector``, ``headland``, ``depot``)."""
        pts = self.graph.points
        return [(pts[u], pts[v], k) for (u, v), k in self.graph.kinds.items() if kind is None or k == kind]

    def to_instance(self, machines: tuple[Machine, ...], name: str = "farm",
                    meta: dict[str, Any] | None = None) -> Instance:
        """The :class:`Instance` of this farm with fleet ``machines`` (demands and refill sites from the
        rates and refill yards, when there are any).

        When some machine has a turning radius, the machines with the same (turning_radius, reverse)
        share a distance profile (:mod:`instances.geometry.turns`): ``profile_distance`` holds each
        profile's drivable d and ``machine_profile`` each machine's (one profile: ``distance`` is
        that profile's d, with no profile arrays).
        """
        from instances.geometry.turns import check_headland, profile_distances, turn_keys

        machines = tuple(machines)
        keys, mp = turn_keys(machines)
        if keys == [(0.0, False)]:
            return Instance(name, self.line_length(), self.distance(), machines,
                            self.line_field(), self.line_rank(), self, dict(meta or {}), None,
                            self.line_demand(), self.refill_sites())
        check_headland(self, machines)
        prof = profile_distances(self, keys)
        return Instance(name, self.line_length(), prof.min(axis=0), machines,
                        self.line_field(), self.line_rank(), self, dict(meta or {}), None,
                        self.line_demand(), self.refill_sites(), profile_distance=prof, machine_profile=mp)
