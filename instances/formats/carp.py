r"""CARPLIB ``.dat`` files (gdb, kshs, Beullens C..F, egl ...) as EDVRP instances.

A CARPLIB file lists an undirected graph on vertices 1..VERTICES: required
edges (``LISTA_ARISTAS_REQ``, each ``( u, v) coste c demanda q``), optional
non-required edges (``LISTA_ARISTAS_NOREQ``, ``( u, v) coste c``) and the
depot vertex (``DEPOSITO``). The mapping onto EDVRP:

* every required edge {u, v} becomes a working line with entrances
  (u, v) and length l = c (service cost = traversal cost);
* the passable graph holds **all** edges, required ones included: in arc
  routing a vehicle may deadhead along a required edge, so here lines are
  passable (``meta["passable_lines"] = True``; farm lines are not);
* d*[i, j, a, b] is the shortest-path distance in that graph from entrance a
  of node i to entrance b of node j; node 0 is the depot vertex (it may
  coincide with an entrance vertex, at distance 0);
* the fleet is K identical machines with unit speeds and unit fuel rates
  unless given, so time = route length = idle + work distance.

With one machine, the distance objective s_P is then exactly the deadhead
distance of the undirected rural postman (URPP) tour: required edges served
once, shortest paths in between.

**Capacity** (``capacitated=True``; ``edvrp import carp`` by default): each
required edge's ``demanda`` becomes its line's demand q_i (``line_demand``; a
missing demand is 0), ``CAPACIDAD`` each machine's capacity Q (a machine of an
explicit fleet keeps its own), the depot is the one refill site (node 0) and a
stop takes no time (tau = 0, ``refill_s`` 0). With one machine this is the
classic CARP with an unlimited fleet: each trip from the depot back to the
depot is one vehicle's route, and

.. math:: \text{CARP total cost} = s_P + \sum_{i} c_i

(the plan's idle distance, detours to the depot included, plus the required
edges' costs, :attr:`CarpData.required_cost`; the work distance of a plan is
that sum). ``VEHICULOS`` is not a constraint (CARPLIB's optima use as many
trips as they need). Without ``capacitated`` (the default in Python) demands and
capacity are only kept in ``meta["carp"]``: the uncapacitated (URPP) instance.

``COSTE_TOTAL_REQ`` is not trusted (it is wrong in gdb12): line lengths come
from the edge lines themselves.
"""

from __future__ import annotations

import logging
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from instances.errors import EdvrpError
from instances.formats.io import read_text
from instances.formats.numbers import LENGTH_MAX, MAX_LINES, MAX_MACHINES, show, text_number
from instances.geometry.graph import PassableGraph, distance_tensor
from instances.instance import Instance
from instances.machines import Machine

log = logging.getLogger(__name__)

_HEADER = re.compile(r"^\s*([A-Z_]+)\s*:\s*(.*?)\s*$")
_EDGE = re.compile(r"^\s*\(\s*(\d+)\s*,\s*(\d+)\s*\)\s*coste\s+(.*?)\s*$")
_DEMAND = re.compile(r"^(\S+)(?:\s+demanda\s+(\S+))?$")
_KNOWN = {
    "NOMBRE", "COMENTARIO", "VERTICES", "ARISTAS_REQ", "ARISTAS_NOREQ", "VEHICULOS",
    "CAPACIDAD", "TIPO_COSTES_ARISTAS", "COSTE_TOTAL_REQ", "LISTA_ARISTAS_REQ",
    "LISTA_ARISTAS_NOREQ", "DEPOSITO",
}


@dataclass(frozen=True)
class CarpEdge:
    """One edge of the file; ``u``, ``v`` are 1-based vertices as written."""

    u: int
    v: int
    cost: float
    demand: float | None
    lineno: int


@dataclass(frozen=True)
class CarpData:
    """The parsed content of a CARPLIB file (1-based vertices, as in the file)."""

    name: str
    comment: str
    n_vertices: int
    depot: int
    required: tuple[CarpEdge, ...]
    deadhead: tuple[CarpEdge, ...]
    vehicles: int | None
    capacity: float | None
    where: str = "carp"

    @property
    def required_cost(self) -> float:
        """Sum of the required edges' costs, recomputed from the edge lines."""
        return float(sum(e.cost for e in self.required))

    def graph(self) -> PassableGraph:
        """The passable graph: every edge, required or not (node = vertex - 1)."""
        g = PassableGraph()
        for _ in range(self.n_vertices):
            g.add_node()
        for e in self.required:
            g.add_edge(e.u - 1, e.v - 1, e.cost, kind="line")
        for e in self.deadhead:
            g.add_edge(e.u - 1, e.v - 1, e.cost, kind="road")
        return g

    def entrance_vertices(self) -> np.ndarray:
        """(L+1, 2) graph nodes (0-based) of the entrances; row 0 is the depot."""
        rows = [(self.depot - 1, self.depot - 1)] + [(e.u - 1, e.v - 1) for e in self.required]
        return np.array(rows, dtype=np.int64)

    def to_instance(self, machines: int | Sequence[Machine] = 1, capacitated: bool = False) -> Instance:
        """Build the EDVRP instance (see the module docstring).

        Parameters
        ----------
        machines : int or sequence of Machine
            K identical unit machines (speeds 1, fuel rates 1), or an explicit fleet.
        capacitated : bool
            Keep the demands and the capacity (refills at the depot, tau = 0): the
            classic CARP. Default False: the uncapacitated instance.

        Raises
        ------
        EdvrpError
            When an entrance cannot be reached from the depot (a disconnected graph), or
            (capacitated) a required edge's demand exceeds the capacity.
        """
        fleet = unit_machines(machines) if isinstance(machines, (int, np.integer)) else tuple(machines)
        demand = None
        if capacitated:
            fleet, demand = self._loads(fleet)
        g = self.graph()
        ent = self.entrance_vertices()
        dist, _ = g.shortest([self.depot - 1])
        far = ~np.isfinite(dist[0, ent[1:].ravel()])
        if far.any():
            k = int(np.flatnonzero(far)[0])
            e = self.required[k // 2]
            vert = (e.u, e.v)[k % 2]
            raise EdvrpError(f"{self.where}:{e.lineno}: vertex {vert} of required edge ({e.u}, {e.v}) "
                             f"cannot be reached from the depot vertex {self.depot} (disconnected graph)")
        d = distance_tensor(g, ent)
        lengths = np.array([0.0] + [e.cost for e in self.required])
        meta: dict[str, Any] = {
            "passable_lines": True,
            "source": f"carp:{Path(self.where).name}",
            "carp": {
                "depot_vertex": self.depot,
                "entrance_vertices": [[e.u, e.v] for e in self.required],
                "demand": [e.demand for e in self.required],
                "n_vertices": self.n_vertices,
                "n_deadhead_edges": len(self.deadhead),
                "vehicles": self.vehicles,
                "capacity": self.capacity,
                "comment": self.comment,
            },
        }
        if demand is None:
            return Instance(self.name, lengths, d, fleet, meta=meta)
        return Instance(self.name, lengths, d, fleet, meta=meta, line_demand=demand, refill_sites=(0,))

    def _loads(self, fleet: tuple[Machine, ...]) -> tuple[tuple[Machine, ...], np.ndarray | None]:
        """The fleet with the file's capacity (machines without one) and the demands [0, q_1, .., q_L]."""
        if self.capacity is None:
            log.warning("%s: no CAPACIDAD: the instance is not capacitated", self.where)
            return fleet, None
        q = np.array([0.0] + [e.demand or 0.0 for e in self.required])
        fleet = tuple(m if m.capacity is not None else m.replace(capacity=self.capacity) for m in fleet)
        top = max(float(m.capacity or 0.0) for m in fleet)
        for i, e in enumerate(self.required, start=1):
            if q[i] > top:
                raise EdvrpError(f"{self.where}:{e.lineno}: required edge ({e.u}, {e.v}) has demand {q[i]:g}, more "
                                 f"than the capacity {top:g} (CAPACIDAD {self.capacity:g}); no vehicle can serve it")
        return fleet, q


def unit_machines(k: int, work_speed: float = 1.0, idle_speed: float = 1.0,
                  work_fuel: float = 1.0, idle_fuel: float = 1.0) -> tuple[Machine, ...]:
    """K identical machines; with the unit defaults, time = fuel = route length."""
    if isinstance(k, bool) or int(k) != k or not 1 <= k <= MAX_MACHINES:
        raise EdvrpError(f"machines: {k!r} must be an integer from 1 to {MAX_MACHINES}")
    return tuple(Machine(f"K{i + 1}", work_speed, idle_speed, work_fuel, idle_fuel) for i in range(int(k)))


def _number(text: str, what: str, where: str, lineno: int, **bounds: Any) -> float:
    return text_number(text, f"{where}:{lineno}: {what}", **bounds)


def _integer(text: str, what: str, where: str, lineno: int, **bounds: Any) -> int:
    return int(text_number(text, f"{where}:{lineno}: {what}", integer=True, **bounds))


def parse_carp(text: str, where: str = "carp") -> CarpData:
    """Parse the text of a CARPLIB file; every problem names ``where:line``.

    Raises
    ------
    EdvrpError
        On an unreadable line, a missing or repeated field, a vertex out of
        range, a count that disagrees with the edges listed, a non-positive
        required cost, or direction-dependent (windy) costs.
    """
    header: dict[str, tuple[str, int]] = {}
    lists: dict[str, list[CarpEdge]] = {"LISTA_ARISTAS_REQ": [], "LISTA_ARISTAS_NOREQ": []}
    section: str | None = None
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        m = _EDGE.match(line)
        if m:
            if section is None:
                raise EdvrpError(f"{where}:{lineno}: edge line before LISTA_ARISTAS_REQ / LISTA_ARISTAS_NOREQ")
            u, v = (_integer(t, "vertex", where, lineno, lo=1) for t in (m.group(1), m.group(2)))
            rest = m.group(3)
            cm = _DEMAND.match(rest)
            if cm is None:
                parts = rest.split()
                if len(parts) >= 2 and all(re.fullmatch(r"[-+0-9.eE]+", p) for p in parts[:2]):
                    raise EdvrpError(f"{where}:{lineno}: edge ({u}, {v}) has two costs {parts[0]} and {parts[1]} "
                                     "(a windy file with direction-dependent costs is not a CARPLIB file)")
                raise EdvrpError(f"{where}:{lineno}: cannot read edge ({u}, {v}): expected "
                                 f"'coste C' optionally followed by 'demanda Q', got {show(rest)}")
            cost = _number(cm.group(1), f"cost of edge ({u}, {v})", where, lineno, hi=LENGTH_MAX)
            demand = None if cm.group(2) is None else _number(cm.group(2), f"demand of edge ({u}, {v})", where, lineno)
            if u == v:
                raise EdvrpError(f"{where}:{lineno}: edge ({u}, {v}) is a loop")
            if cost < 0:
                raise EdvrpError(f"{where}:{lineno}: edge ({u}, {v}) has negative cost {cost:g}")
            if section == "LISTA_ARISTAS_REQ" and cost <= 0:
                raise EdvrpError(f"{where}:{lineno}: required edge ({u}, {v}) has cost {cost:g}; "
                                 "a working line needs a positive length")
            lists[section].append(CarpEdge(u, v, cost, demand, lineno))
            continue
        h = _HEADER.match(line)
        if h is None:
            raise EdvrpError(f"{where}:{lineno}: cannot read line {line[:60]!r} "
                             f"(expected 'KEY : value' or '( u, v) coste c')")
        key, value = h.group(1), h.group(2)
        if key not in _KNOWN:
            log.warning("%s:%d: unknown field %s ignored", where, lineno, key)
            continue
        if key in header:
            raise EdvrpError(f"{where}:{lineno}: {key} repeated (first on line {header[key][1]})")
        header[key] = (value, lineno)
        if key in lists:
            if value:
                raise EdvrpError(f"{where}:{lineno}: unexpected text {show(value)} after {key}")
            section = key
        elif key == "DEPOSITO":
            section = None

    def get(key: str, required: bool = True) -> tuple[str, int] | None:
        if key not in header:
            if required:
                raise EdvrpError(f"{where}: missing field {key}")
            return None
        return header[key]

    vtext, vline = get("VERTICES")  # type: ignore[misc]
    n_vertices = _integer(vtext, "VERTICES", where, vline)
    if n_vertices < 1:
        raise EdvrpError(f"{where}:{vline}: VERTICES {n_vertices} must be at least 1")
    # the declared size against the file, before anything is allocated: a vertex on no
    # listed edge can only be the depot
    n_edges = len(lists["LISTA_ARISTAS_REQ"]) + len(lists["LISTA_ARISTAS_NOREQ"])
    if n_vertices > 2 * n_edges + 1:
        raise EdvrpError(f"{where}:{vline}: VERTICES {n_vertices} is more than the {n_edges} edges listed can "
                         f"touch (at most {2 * n_edges + 1} with the depot)")
    dtext, dline = get("DEPOSITO")  # type: ignore[misc]
    depot = _integer(dtext, "DEPOSITO", where, dline)
    if not 1 <= depot <= n_vertices:
        raise EdvrpError(f"{where}:{dline}: DEPOSITO {depot} is not a vertex 1..{n_vertices}")
    kind = get("TIPO_COSTES_ARISTAS", required=False)
    if kind is not None and kind[0].upper() != "EXPLICITOS":
        raise EdvrpError(f"{where}:{kind[1]}: TIPO_COSTES_ARISTAS {show(kind[0])} is not supported (only EXPLICITOS)")
    get("LISTA_ARISTAS_REQ")
    req, noreq = lists["LISTA_ARISTAS_REQ"], lists["LISTA_ARISTAS_NOREQ"]
    if not req:
        raise EdvrpError(f"{where}:{header['LISTA_ARISTAS_REQ'][1]}: no required edges listed")
    if len(req) > MAX_LINES:
        raise EdvrpError(f"{where}:{header['LISTA_ARISTAS_REQ'][1]}: {len(req)} required edges (lines), "
                         f"more than {MAX_LINES}")
    for key, edges in (("ARISTAS_REQ", req), ("ARISTAS_NOREQ", noreq)):
        item = get(key, required=False)
        if item is not None:
            n = _integer(item[0], key, where, item[1])
            if n != len(edges):
                raise EdvrpError(f"{where}:{item[1]}: {key} says {n} edges but {len(edges)} are listed")
    for e in req + noreq:
        for vert in (e.u, e.v):
            if not 1 <= vert <= n_vertices:
                raise EdvrpError(f"{where}:{e.lineno}: vertex {vert} of edge ({e.u}, {e.v}) is not in 1..{n_vertices}")
    total = get("COSTE_TOTAL_REQ", required=False)
    recomputed = sum(e.cost for e in req)
    if total is not None:
        try:
            if float(total[0]) != recomputed:
                log.info("%s:%d: COSTE_TOTAL_REQ %s differs from the edges' sum %g (edges used)",
                         where, total[1], total[0], recomputed)
        except ValueError:
            pass
    veh = get("VEHICULOS", required=False)
    cap = get("CAPACIDAD", required=False)
    name = get("NOMBRE", required=False)
    comment = get("COMENTARIO", required=False)
    return CarpData(
        name=name[0] if name and name[0] else Path(where).stem,
        comment=comment[0] if comment else "",
        n_vertices=n_vertices,
        depot=depot,
        required=tuple(req),
        deadhead=tuple(noreq),
        vehicles=None if veh is None else _integer(veh[0], "VEHICULOS", where, veh[1]),
        capacity=None if cap is None else _number(cap[0], "CAPACIDAD", where, cap[1]),
        where=where,
    )


def load_carp(path: str | os.PathLike) -> CarpData:
    """Read and parse a CARPLIB file."""
    p = Path(path)
    return parse_carp(read_text(p, encoding="latin-1", kind="carp"), str(p))


def read_carp(path: str | os.PathLike, machines: int | Sequence[Machine] = 1, capacitated: bool = False) -> Instance:
    """Read a CARPLIB file as an EDVRP instance with K unit machines (or the given fleet); ``capacitated``
    keeps its demands and capacity (the classic CARP, see the module docstring)."""
    return load_carp(path).to_instance(machines, capacitated)
