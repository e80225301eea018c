r"""The directed MIP (Pyomo): direction nodes, binary entrance choices, any d (HiGHS).

Used for every objective when d is asymmetric or breaks the triangle
inequality (the endpoint models need both); also on request
(``subtour="cuts"`` or ``"flow"``).

Graph
-----
Every line i has two *direction nodes* ``(i, e)``: "line i entered at
entrance e" (and so left at 1 - e). Node ``0`` is the depot. The arc
:math:`(i,e) \to (j,f)` costs the idle distance
:math:`d_{i j \bar e f}` (leave i at :math:`\bar e = 1-e`, enter j at f);
:math:`0 \to (j,f)` costs :math:`d_{0 j 0 f}`, :math:`(i,e) \to 0` costs
:math:`d_{i 0 \bar e 0}`. There are no arcs between the two direction nodes
of one line.

Vehicles
--------
The model is indexed by the model vehicles of :mod:`models.mip.vehicles`
(idle rate :math:`\alpha_k`, work rate :math:`\beta_k`, route capacity
:math:`R_k`).

Variables and constraints
-------------------------
:math:`x_{k a} \in \{0,1\}` (vehicle k uses arc a), :math:`y_i \in \{0,1\}`
(line i entered at entrance 1), and, with the flow formulation, a single
commodity :math:`g_a \ge 0`:

.. math::

    \sum_{a \in \delta^-(n)} x_{k a} = \sum_{a \in \delta^+(n)} x_{k a}
        \quad \forall k, n \qquad
    \sum_k \sum_{a \in \delta^-((i,1))} x_{k a} = y_i, \quad
    \sum_k \sum_{a \in \delta^-((i,0))} x_{k a} = 1 - y_i,

    \sum_{a \in \delta^+(0)} x_{k a} \le R_k, \qquad
    \sum_{a \in \delta^+(0)} g_a = L, \qquad
    \sum_{\delta^-(n)} g - \sum_{\delta^+(n)} g = \sum_k \sum_{\delta^-(n)} x_k
        \quad \forall n \ne 0,

    X_a \le g_a \le (L - [a \text{ leaves a line}]) X_a, \qquad X_a = \sum_k x_{k a}
        \quad (a \text{ into a line}); \quad g_a = 0 \ (a \text{ into the depot}).

Without the flow the model is a relaxation closed by subtour cuts over whole
lines (:mod:`models.mip.cutloop`): for a set S of lines,
:math:`\sum_{a \subseteq V(S)} X_a \le |S| - 1` with V(S) both direction
nodes of every line in S. Two-line cuts (|S| = 2) are always added.

Objectives: distance and fuel minimise
:math:`\sum_k \alpha_k \sum_a c_a x_{k a} + \beta_k \sum_i l_i n_{k i}`
(:math:`n_{k i}` = vehicle k serves line i); time minimises T subject to
:math:`T \ge t_k` for every vehicle and :math:`T \ge` the best round trip to
any single line.

The model is written in Pyomo and compiled to matrices
(``LinearStandardFormCompiler``) that are loaded into the one HiGHS set-up of
:mod:`models.highs`, so it runs in the same cut loop as the endpoint models.

Machines at yards
-----------------
(and machines with their own distance profiles, :attr:`Instance.has_profiles`: each vehicle's arcs
then cost its machine's :math:`d^{p_k}`, on the same per-vehicle path)
When the machines do not all start and end at the depot (yards;
:attr:`~instances.instance.Instance.at_depot` false) node 0 stands for *each
vehicle's own* start and end: vehicle k's arcs :math:`0 \to (j, f)` cost
:math:`d_{\sigma_k j 0 f}`, its arcs :math:`(i, e) \to 0` cost
:math:`d_{i \omega_k \bar e 0}`, and a *stay arc* :math:`0 \to 0` costs its
empty route :math:`d_{\sigma_k \omega_k 0 0}` (0 when they coincide); every
vehicle leaves node 0 exactly once (:math:`\sum_{a \in \delta^+(0)} x_{ka} = 1`,
the stay arc included), and the makespan rows read
:math:`T \ge r_k + \alpha_k \sum_a c_{ka} x_{ka} + \beta_k \sum_i l_i n_{ki}`
(the round-trip rows use k's own start and end). Route reversal is not
exploited there.

Symmetry
--------
Vehicles with identical :math:`(\alpha, \beta)` are interchangeable; within
such a group vehicle g may serve line i only if vehicle g-1 serves a line
with a smaller index (routes ordered by their lowest line, empty routes last).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyomo.environ as pyo

from instances.instance import Instance
from instances.objectives import parse_objective
from instances.plans.construct import insert_lines
from models.bounds import machine_round_trips, round_trips
from models.mip.separation import line_support, whole_line_cuts
from models.mip.vehicles import Vehicle, make_vehicles, vehicle_routes

Node = int  # 0 = depot, 2*i + e = line i entered at entrance e (as in Instance.flat_distance)
Arc = tuple[int, int]
Route = list[tuple[int, int]]


@dataclass
class MipModel:
    """A built model plus what is needed to read and write plans."""

    instance: Instance
    objective: str
    vehicles: list[Vehicle]
    arcs: list[Arc]
    cost: np.ndarray          # idle metres of each arc
    model: Any  # pyo.ConcreteModel
    flow: bool
    scale: float              # model objective = scale * evaluator's objective
    reduced: str = ""         # how the fleet was reduced, for the result's extra
    cuts: list[frozenset[int]] = field(default_factory=list)
    trip: float = 0.0         # time: the round-trip lower bound on T
    reversible: bool = False  # d symmetric: one-route vehicles keep first line <= last line
    kcost: np.ndarray | None = None  # (K, A) per-vehicle arc costs (machines at yards), else None: ``cost``
    stay: int = -1            # the stay arc 0 -> 0 (machines at yards), else -1

    def vehicle_cost(self, k: int) -> np.ndarray:
        """Idle metres of each arc for vehicle k."""
        return self.cost if self.kcost is None else self.kcost[k]

    # -- node helpers -------------------------------------------------------
    @staticmethod
    def line_of(n: Node) -> int:
        return n // 2

    @staticmethod
    def entrance_of(n: Node) -> int:
        return n % 2


def _vehicle_costs(instance: Instance, vehicles: list[Vehicle], arcs: list[Arc], cost: np.ndarray) -> np.ndarray:
    """(K, A) arc costs with node 0 as each vehicle's start (arcs out of 0), end (arcs into 0), and the stay arc;
    with distance profiles every arc on the vehicle's machine's own d."""
    out = np.tile(cost, (len(vehicles), 1))
    u = np.array([a for a, _ in arcs])
    v = np.array([b for _, b in arcs])
    lines = (u != 0) & (v != 0)
    for k, vk in enumerate(vehicles):
        D = instance.flat_distance if vk.machine is None else instance.machine_flat(vk.machine)
        if instance.has_profiles:
            out[k, lines] = D[u[lines] ^ 1, v[lines]]
        s0, e0 = int(instance.start_flat[vk.machine]), int(instance.end_flat[vk.machine])
        leave = (u == 0) & (v != 0)
        back = (v == 0) & (u != 0)
        out[k, leave] = D[s0, v[leave]]
        out[k, back] = D[u[back] ^ 1, e0]
        out[k, (u == 0) & (v == 0)] = instance.empty_idle[vk.machine]
    return out


def _arcs(instance: Instance) -> tuple[list[Arc], np.ndarray]:
    L = instance.n_lines
    D = instance.flat_distance
    nodes = [2 * i + e for i in range(1, L + 1) for e in (0, 1)]
    arcs: list[Arc] = []
    cost: list[float] = []
    for v in nodes:
        arcs.append((0, v))
        cost.append(D[0, v])
    for u in nodes:
        ex = u ^ 1  # the exit point of line u // 2 when entered at u % 2
        for v in nodes:
            if u // 2 != v // 2:
                arcs.append((u, v))
                cost.append(D[ex, v])
        arcs.append((u, 0))
        cost.append(D[ex, 0])
    return arcs, np.asarray(cost, dtype=float)


def build_pyomo(instance: Instance, objective: str, flow: bool = True,
                triangle: bool | None = None, vehicle_flow: bool = False,
                leave_cuts: bool = True, reverse_cuts: bool = True, assign: bool = True) -> MipModel:
    """Build the Pyomo model (see the module docstring for the formulation).

    Parameters
    ----------
    instance : Instance
    objective : {"distance", "time", "fuel"}
    flow : bool
        Add the single-commodity flow (a complete model). Without it the
        model needs subtour cuts (:func:`add_subtour_cut`).
    triangle : bool, optional
        Whether d obeys the triangle inequality (computed when omitted).
    """
    objective = parse_objective(objective)
    if triangle is None:
        triangle = instance.obeys_triangle()
    L = instance.n_lines
    vehicles, note = make_vehicles(instance, objective, triangle)
    arcs, cost = _arcs(instance)
    # node 0 is each vehicle's own start and end; with profiles each vehicle has its own arc costs
    general = not instance.at_depot or instance.has_profiles
    kcost = None
    stay = -1
    if general:
        arcs.append((0, 0))
        cost = np.r_[cost, 0.0]
        stay = len(arcs) - 1
        kcost = _vehicle_costs(instance, vehicles, arcs, cost)
    A = range(len(arcs))
    K = range(len(vehicles))
    out_arcs: dict[int, list[int]] = {}
    in_arcs: dict[int, list[int]] = {}
    for a, (u, v) in enumerate(arcs):
        out_arcs.setdefault(u, []).append(a)
        in_arcs.setdefault(v, []).append(a)
    nodes = [2 * i + e for i in range(1, L + 1) for e in (0, 1)]
    length = instance.line_length

    m = pyo.ConcreteModel(name=f"edvrp_{objective}")
    m.x = pyo.Var(K, A, domain=pyo.Binary)
    m.y = pyo.Var(range(1, L + 1), domain=pyo.Binary)
    x = m.x
    qs = pyo.quicksum

    def indeg(k: int, n: int):
        return qs(x[k, a] for a in in_arcs[n])

    m.balance = pyo.Constraint(K, nodes, rule=lambda _, k, n: indeg(k, n) == qs(x[k, a] for a in out_arcs[n]))
    m.depot_balance = pyo.Constraint(
        K, rule=lambda _, k: qs(x[k, a] for a in out_arcs[0]) == qs(x[k, a] for a in in_arcs[0]))
    if general:  # every machine drives from its start to its end once (the stay arc: nothing between)
        m.depot_cap = pyo.Constraint(K, rule=lambda _, k: qs(x[k, a] for a in out_arcs[0]) == 1)
    else:
        m.depot_cap = pyo.Constraint(
            K, rule=lambda _, k: qs(x[k, a] for a in out_arcs[0]) <= vehicles[k].capacity)
    m.enter1 = pyo.Constraint(range(1, L + 1), rule=lambda _, i: qs(indeg(k, 2 * i + 1) for k in K) == m.y[i])
    m.enter0 = pyo.Constraint(range(1, L + 1), rule=lambda _, i: qs(indeg(k, 2 * i) for k in K) == 1 - m.y[i])
    if len(vehicles) == 1 and vehicles[0].capacity == 1 and not general:
        # one route, and it must leave (every line has to be served)
        m.depot_one = pyo.Constraint(expr=qs(x[0, a] for a in out_arcs[0]) == 1)

    # served[k][i]: vehicle k serves line i (an expression)
    if assign and len(vehicles) > 1:
        # explicit assignment binaries z[k, i] (vehicle k serves line i): better branching
        m.z = pyo.Var(K, range(1, L + 1), domain=pyo.Binary)
        m.assign = pyo.Constraint(K, range(1, L + 1), rule=lambda _, k, i: m.z[k, i] == indeg(
            k, 2 * i) + indeg(k, 2 * i + 1))

        def served(k: int, i: int):
            return m.z[k, i]
    else:
        def served(k: int, i: int):
            return indeg(k, 2 * i) + indeg(k, 2 * i + 1)

    # symmetry: identical vehicles ordered by their lowest line
    sym = []
    for k in K:
        if vehicles[k].rank == 0:
            continue
        prev = next(j for j in K if vehicles[j].group == vehicles[k].group
                    and vehicles[j].rank == vehicles[k].rank - 1)
        for i in range(1, L + 1):
            sym.append((k, prev, i))
    def sym_rule(_, s):
        k, prev, i = sym[s]
        if i == 1:
            return served(k, 1) == 0
        return served(k, i) <= qs(served(prev, j) for j in range(1, i))

    m.sym = pyo.Constraint(range(len(sym)), rule=sym_rule)

    # a route and its reverse (entrances flipped) cost the same when d is symmetric: keep the
    # one whose last line is not lower than its first
    D = instance.flat_distance
    reversible = bool(reverse_cuts and not general and np.allclose(D, D.T, rtol=1e-12, atol=1e-9))
    if reversible:
        rev = [(k, j) for k in K if vehicles[k].capacity == 1 for j in range(1, L + 1)]
        m.reverse = pyo.Constraint(range(len(rev)), rule=lambda _, r: qs(
            x[rev[r][0], a] for a in out_arcs[0] if arcs[a][1] // 2 == rev[r][1]) <= qs(
            x[rev[r][0], a] for a in in_arcs[0] if arcs[a][0] // 2 >= rev[r][1]))

    # two-line subtours are cheap to forbid up front (whole-line cuts with |S| = 2)
    pair_arcs: dict[tuple[int, int], list[int]] = {}
    for a, (u, v) in enumerate(arcs):
        if u and v:
            i, j = sorted((u // 2, v // 2))
            pair_arcs.setdefault((i, j), []).append(a)
    pairs = sorted(pair_arcs)
    m.pair = pyo.Constraint(range(len(pairs)), rule=lambda _, p: qs(
        x[k, a] for k in K for a in pair_arcs[pairs[p]]) <= 1)

    # a vehicle that serves any line leaves the depot (tightens the LP of a split fleet)
    if len(vehicles) > 1 and leave_cuts:
        m.leave = pyo.Constraint(K, range(1, L + 1), rule=lambda _, k, i: served(k, i) <= qs(
            x[k, a] for a in out_arcs[0] if a != stay))

    into_line = [a for a, (u, v) in enumerate(arcs) if v != 0]
    if flow and L >= 2 and (len(vehicles) == 1 or not vehicle_flow):
        # one commodity: the depot sends L units, every visited direction node keeps one
        m.g = pyo.Var(into_line, domain=pyo.NonNegativeReals)
        g = m.g
        m.flow_src = pyo.Constraint(expr=qs(g[a] for a in out_arcs[0] if a != stay) == L)
        m.flow_bal = pyo.Constraint(nodes, rule=lambda _, n: qs(g[a] for a in in_arcs[n]) - qs(
            g[a] for a in out_arcs[n] if arcs[a][1] != 0) == qs(indeg(k, n) for k in K))
        m.flow_ub = pyo.Constraint(into_line, rule=lambda _, a: g[a] <= (L if arcs[a][0] == 0 else L - 1) * qs(
            x[k, a] for k in K))
        m.flow_lb = pyo.Constraint(into_line, rule=lambda _, a: g[a] >= qs(x[k, a] for k in K))
    elif flow and L >= 2:
        # one commodity per vehicle: the depot sends each vehicle as many units as it serves lines
        m.gk = pyo.Var(K, into_line, domain=pyo.NonNegativeReals)
        g = m.gk
        m.flow_src = pyo.Constraint(K, rule=lambda _, k: qs(g[k, a] for a in out_arcs[0] if a != stay) == qs(
            served(k, i) for i in range(1, L + 1)))
        m.flow_bal = pyo.Constraint(K, nodes, rule=lambda _, k, n: qs(g[k, a] for a in in_arcs[n]) - qs(
            g[k, a] for a in out_arcs[n] if arcs[a][1] != 0) == indeg(k, n))
        m.flow_ub = pyo.Constraint(K, into_line, rule=lambda _, k, a: g[k, a] <= (
            L if arcs[a][0] == 0 else L - 1) * x[k, a])
        m.flow_lb = pyo.Constraint(K, into_line, rule=lambda _, k, a: g[k, a] >= x[k, a])

    # objective, scaled so that values are O(1..1e4) for HiGHS' tolerances
    def vehicle_cost(k: int):
        vk = vehicles[k]
        ck = cost if kcost is None else kcost[k]
        idle = qs(float(ck[a]) * x[k, a] for a in A)
        if vk.beta == 0.0:
            return vk.alpha * idle
        if len(vehicles) == 1 and objective != "time":
            # one vehicle serves every line: its work cost is a constant, kept out of the arcs
            return vk.alpha * idle + vk.beta * float(length.sum())
        work = qs(float(length[i]) * served(k, i) for i in range(1, L + 1))
        return vk.alpha * idle + vk.beta * work

    scale = 1.0
    trip = 0.0
    if objective == "fuel":
        scale = 1000.0  # litres are small numbers: optimise millilitres
    if objective == "time":
        ready = [float(instance.ready_s[vk.machine]) for vk in vehicles]
        m.T = pyo.Var(domain=pyo.NonNegativeReals)
        m.makespan = pyo.Constraint(K, rule=lambda _, k: m.T >= (
            vehicle_cost(k) + ready[k] if ready[k] else vehicle_cost(k)))
        # a machine serving line i drives at least the shortest trip through it (over the
        # closure of d, so valid without the triangle inequality): T >= t_k >= that + its work
        tau = machine_round_trips(instance)
        trip = max(min(ready[v] + vk.alpha * tau[vk.machine, i] + vk.beta * length[i]
                       for v, vk in enumerate(vehicles)) for i in range(1, L + 1))
        m.T_trip = pyo.Constraint(expr=m.T >= float(trip))
        if len(vehicles) > 1:
            trips: dict[tuple[int, int], np.ndarray] = {}
            for vk in vehicles:  # one per (start, end): the depot's round trips in the paper's case
                key = (int(instance.start_flat[vk.machine]), int(instance.end_flat[vk.machine]))
                if key not in trips:
                    trips[key] = round_trips(instance, *key)
            rtk = [trips[(int(instance.start_flat[vk.machine]), int(instance.end_flat[vk.machine]))]
                   for vk in vehicles]

            def served_rule(_, k, i):
                expr = float(vehicles[k].alpha * rtk[k][i]) * served(k, i) + vehicles[k].beta * qs(
                    float(length[j]) * served(k, j) for j in range(1, L + 1))
                return m.T >= (expr + ready[k] if ready[k] else expr)

            m.T_served = pyo.Constraint(K, range(1, L + 1), rule=served_rule)
        m.obj = pyo.Objective(expr=m.T, sense=pyo.minimize)
    else:
        m.obj = pyo.Objective(expr=scale * qs(vehicle_cost(k) for k in K), sense=pyo.minimize)
    m.cuts = pyo.ConstraintList()
    mm = MipModel(instance, objective, vehicles, arcs, cost, m, flow and L >= 2, scale, note)
    mm.trip = float(trip)
    mm.reversible = reversible
    mm.kcost, mm.stay = kcost, stay
    return mm


def _oriented(mm: MipModel, route: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """The route, reversed with flipped entrances (same cost, d symmetric) if its first line is
    higher than its last, as the reversal-symmetry constraints require."""
    if mm.reversible and route and route[0][0] > route[-1][0]:
        return [(p, 1 - e) for p, e in reversed(route)]
    return list(route)


def decompose(arcs: list[Arc]) -> tuple[list[list[tuple[int, int]]], list[list[tuple[int, int]]]]:
    """Split one vehicle's arcs into depot routes and subtours (as (line, entrance) steps)."""
    succ: dict[int, list[int]] = {}
    for u, v in arcs:
        succ.setdefault(u, []).append(v)
    routes = []
    for first in list(succ.get(0, [])):
        r, n = [], first
        while n != 0:
            r.append((n // 2, n % 2))
            n = succ[n].pop()
        routes.append(r)
    seen = {2 * p + e for r in routes for p, e in r}
    subtours = []
    for start in list(succ):
        if start == 0 or start in seen or not succ.get(start):
            continue
        cyc, n = [], start
        while n not in seen:
            seen.add(n)
            cyc.append((n // 2, n % 2))
            n = succ[n][0]
        subtours.append(cyc)
    return routes, subtours


def _compile(m: Any) -> tuple[Any, list[Any], np.ndarray, np.ndarray, float, np.ndarray]:
    """The Pyomo model as matrices: (csr A, columns, row lower, row upper, objective offset, objective c)."""
    from pyomo.repn.plugins.standard_form import LinearStandardFormCompiler, StandardFormFormat

    repn = LinearStandardFormCompiler().write(m, format=StandardFormFormat.EXTENDED_MIXED_STANDARD_FORM)
    rhs = np.asarray(repn.rhs, dtype=float)
    width = np.asarray(repn.rhs_range, dtype=float)
    lo = np.where(np.isinf(width), -np.inf, rhs - width)
    hi = rhs.copy()
    # EXTENDED_MIXED rows are lo <= A x <= hi with rhs the upper side and rhs_range = hi - lo;
    # ">=" rows come with their upper side at +inf
    for r, (_, kind) in enumerate(repn.rows):
        if getattr(kind, "name", "") == "LOWER":
            lo[r], hi[r] = rhs[r], np.inf
    c = np.asarray(repn.c.toarray()).ravel() if repn.c.shape[0] else np.zeros(len(repn.columns))
    offset = float(np.asarray(repn.c_offset).ravel()[0]) if np.size(repn.c_offset) else 0.0
    return repn.A.tocsr(), list(repn.columns), lo, hi, offset, c


class DirectedModel:
    """The directed Pyomo model compiled into HiGHS ``h`` (a :class:`~models.mip.cutloop.CutModel`)."""

    lp_share = 0.3

    def __init__(self, instance: Instance, objective: str, h: Any, flow: bool, triangle: bool,
                 **options: Any) -> None:
        self.instance = instance
        self.objective = parse_objective(objective)
        self.mm = mm = build_pyomo(instance, self.objective, flow=flow, triangle=triangle, **options)
        self.scale = mm.scale
        self.complete = mm.flow
        L = instance.n_lines
        self.max_lp_rounds = 0 if mm.flow or L < 3 else 200
        self.note = mm.reduced
        A, cols, lo, hi, offset, c = _compile(mm.model)
        n = len(cols)
        lb = np.array([-np.inf if v.lb is None else float(v.lb) for v in cols])
        ub = np.array([np.inf if v.ub is None else float(v.ub) for v in cols])
        h.addCols(n, c, lb, ub, 0, np.array([], dtype=np.int32), np.array([], dtype=np.int32), np.array([]))
        h.addRows(A.shape[0], lo, hi, A.nnz, A.indptr[:-1].astype(np.int32), A.indices.astype(np.int32),
                  A.data.astype(float))
        if offset:
            h.changeObjectiveOffset(offset)
        self._int = np.array([j for j, v in enumerate(cols) if v.is_integer() or v.is_binary()], dtype=np.int64)
        self.n_cols = n
        self._col = {id(v): j for j, v in enumerate(cols)}
        K, nA = len(mm.vehicles), len(mm.arcs)
        m = mm.model
        # column of x[k, a] (-1: the compiler left out an unused variable)
        self.xcol = np.array([[self._col.get(id(m.x[k, a]), -1) for a in range(nA)] for k in range(K)])
        self.arc_u = np.array([u for u, _ in mm.arcs])
        self.arc_v = np.array([v for _, v in mm.arcs])
        self.arc_index = {arc: a for a, arc in enumerate(mm.arcs)}

    def _vals(self, x: np.ndarray) -> np.ndarray:
        """x[k, a] values of a column vector (0 for variables the compiler left out)."""
        return np.where(self.xcol >= 0, x[np.maximum(self.xcol, 0)], 0.0)

    # -- the CutModel protocol --------------------------------------------------------
    def integer_columns(self) -> np.ndarray:
        return self._int

    def start_columns(self, plan: Sequence[Route]) -> np.ndarray:
        mm = self.mm
        m = mm.model
        L = self.instance.n_lines
        vr = self._vehicle_routes(plan)
        K, nA = len(mm.vehicles), len(mm.arcs)
        xv = np.zeros((K, nA))
        gv = np.zeros((K, nA))
        yv = np.zeros(L + 1)
        for k, rs in enumerate(vr):
            if mm.stay >= 0 and not rs:
                xv[k, mm.stay] = 1.0  # the machine drives straight from its start to its end
            for r in rs:
                nodes = [0] + [2 * p + e for p, e in r] + [0]
                for pos, (u, v) in enumerate(zip(nodes[:-1], nodes[1:])):
                    a = self.arc_index[(u, v)]
                    xv[k, a] = 1.0
                    gv[k, a] = float(len(r) - pos) if v else 0.0
                for p, e in r:
                    yv[p] = float(e)
        out = np.zeros(self.n_cols)

        def put(var: Any, value: float) -> None:
            j = self._col.get(id(var))
            if j is not None:
                out[j] = value

        for (k, a), var in m.x.items():
            put(var, xv[k, a])
        for i, var in m.y.items():
            put(var, yv[i])
        if hasattr(m, "g"):
            for a, var in m.g.items():
                put(var, gv[:, a].sum())
        if hasattr(m, "gk"):
            for (k, a), var in m.gk.items():
                put(var, gv[k, a])
        if hasattr(m, "z"):
            for (k, i), var in m.z.items():
                put(var, float(any(p == i for r in vr[k] for p, _ in r)))
        if hasattr(m, "T"):
            tk = [float(self.instance.ready_s[mm.vehicles[k].machine]) + float(
                mm.vehicles[k].alpha * mm.vehicle_cost(k) @ xv[k])
                + mm.vehicles[k].beta * sum(self.instance.line_length[p] for r in vr[k] for p, _ in r)
                for k in range(K)]
            put(m.T, float(max(max(tk), mm.trip)))
        return out

    def _vehicle_routes(self, plan: Sequence[Route]) -> list[list[Route]]:
        """A plan on the model's vehicles: a list of routes per vehicle (see :func:`vehicle_routes`)."""
        mm = self.mm

        def orient(r: Route) -> Route:
            return _oriented(mm, r)

        nonempty = [list(r) for r in plan if r]
        if mm.vehicles[0].machine is None:
            if mm.vehicles[0].capacity == 1:
                return [[orient([tuple(s) for r in nonempty for s in r])] if nonempty else []]
            return [nonempty]
        vr = vehicle_routes(self.instance, self.objective, mm.vehicles, plan, orient)
        return [[r] if r else [] for r in vr]

    def separate(self, x: np.ndarray) -> list[frozenset[int]]:
        X = self._vals(x).sum(axis=0)
        W = line_support(self.instance.n_lines, self.arc_u // 2, self.arc_v // 2, X)
        need = np.r_[0.0, np.full(self.instance.n_lines, 2.0)]
        return [S for S, _ in whole_line_cuts(W, need)]

    def _decomposed(self, x: np.ndarray) -> list[tuple[list[Route], list[Route]]]:
        xv = self._vals(x)
        out = []
        for k in range(len(self.mm.vehicles)):
            used = np.flatnonzero(xv[k] > 0.5)
            out.append(decompose([self.mm.arcs[a] for a in used if a != self.mm.stay]))
        return out

    def subtour_cuts(self, x: np.ndarray) -> list[frozenset[int]]:
        return [frozenset(p for p, _ in c) for _, subtours in self._decomposed(x) for c in subtours]

    def read(self, x: np.ndarray) -> tuple[list[Route], list[frozenset[int]]]:
        mm = self.mm
        M = self.instance.n_machines
        plan: list[Route] = [[] for _ in range(M)]
        cuts: list[frozenset[int]] = []
        for k, (routes, subtours) in enumerate(self._decomposed(x)):
            vk = mm.vehicles[k]
            if subtours:
                cuts.extend(frozenset(p for p, _ in c) for c in subtours)
                lost = [p for c in subtours for p, _ in c]
                if mm.stay >= 0:  # machine vehicle k's route, from its start to its end
                    routes = insert_lines(self.instance, routes or [[]], lost, open_routes=1,
                                          machines=[vk.machine] * max(1, len(routes)))
                else:
                    routes = insert_lines(self.instance, routes, lost, open_routes=vk.capacity)
                routes = [r for r in routes if r]
            if vk.machine is None:
                for j, r in enumerate(routes):
                    plan[j] = list(r)
            else:
                plan[vk.machine] = [s for r in routes for s in r]
        return plan, list(dict.fromkeys(cuts))

    def cut_row(self, S: frozenset[int]) -> tuple[np.ndarray, np.ndarray, float, float]:
        inside = np.flatnonzero((self.arc_u > 0) & (self.arc_v > 0) & np.isin(self.arc_u // 2, list(S))
                                & np.isin(self.arc_v // 2, list(S)))
        idx = self.xcol[:, inside].ravel()
        idx = idx[idx >= 0]
        return idx, np.ones(idx.size), -math.inf, float(len(S) - 1)


__all__ = ["MipModel", "DirectedModel", "build_pyomo", "decompose"]
