r"""The EDVRP as a mixed-integer programme (Pyomo), built for HiGHS.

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
The model is indexed by *model vehicles* k, each with an idle cost
:math:`\alpha_k` per metre, a work cost :math:`\beta_k` per metre of line and
a route capacity :math:`R_k` (how many routes may leave the depot):

* distance: one vehicle with :math:`\alpha=1, \beta=0` and
  :math:`R = 1` when d obeys the triangle inequality (merging two routes never
  adds idle distance, so one route is optimal), else :math:`R = \min(M, L)`
  (idle distance does not depend on the machine, so the routes need no
  machine index);
* fuel: :math:`\alpha_k = c^v_k / v^v_k`, :math:`\beta_k = c^w_k / v^w_k`, one
  vehicle per machine; under the triangle inequality a machine whose
  :math:`(\alpha, \beta)` is dominated by (or equal to) another's is dropped
  (appending its route to the dominating machine's never costs more fuel);
* time: :math:`\alpha_k = 1/v^v_k`, :math:`\beta_k = 1/v^w_k`, one vehicle per
  machine (every machine can shorten the makespan).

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
lines (see :mod:`models.mip_solve`): for a set S of lines,
:math:`\sum_{a \subseteq V(S)} X_a \le |S| - 1` with V(S) both direction
nodes of every line in S. Two-line cuts (|S| = 2) are always added.

Objectives: distance and fuel minimise
:math:`\sum_k \alpha_k \sum_a c_a x_{k a} + \beta_k \sum_i l_i n_{k i}`
(:math:`n_{k i}` = vehicle k serves line i); time minimises T subject to
:math:`T \ge t_k` for every vehicle and :math:`T \ge` the best round trip to
any single line.

Symmetry
--------
Vehicles with identical :math:`(\alpha, \beta)` are interchangeable; within
such a group vehicle g may serve line i only if vehicle g-1 serves a line
with a smaller index (routes ordered by their lowest line, empty routes last).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pyomo.environ as pyo

from instances.instance import Instance
from instances.objectives import parse_objective

Node = int  # 0 = depot, 2*i + e = line i entered at entrance e (as in Instance.flat_distance)
Arc = tuple[int, int]


@dataclass
class Vehicle:
    """One vehicle of the model: its cost rates and the machines it stands for."""

    alpha: float
    beta: float
    capacity: int
    machine: int | None  # instance machine index; None = the aggregated distance vehicle
    group: int = 0       # identical vehicles share a group
    rank: int = 0        # position inside the group


@dataclass
class MipModel:
    """A built model plus what is needed to read and write plans."""

    instance: Instance
    objective: str
    vehicles: list[Vehicle]
    arcs: list[Arc]
    cost: np.ndarray          # idle metres of each arc
    model: pyo.ConcreteModel
    flow: bool
    scale: float              # model objective = scale * evaluator's objective
    reduced: str = ""         # how the fleet was reduced, for the result's extra
    cuts: list[frozenset[int]] = field(default_factory=list)
    trip: float = 0.0         # time: the round-trip lower bound on T
    reversible: bool = False  # d symmetric: one-route vehicles keep first line <= last line

    # -- node helpers -------------------------------------------------------
    @staticmethod
    def line_of(n: Node) -> int:
        return n // 2

    @staticmethod
    def entrance_of(n: Node) -> int:
        return n % 2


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


def _group(keys: list[tuple[float, float]]) -> tuple[list[int], list[int]]:
    """Group equal keys: (group id, rank inside the group) per entry."""
    groups: dict[tuple[float, float], int] = {}
    gid, rank = [], []
    count: dict[int, int] = {}
    for key in keys:
        g = groups.setdefault(key, len(groups))
        gid.append(g)
        rank.append(count.get(g, 0))
        count[g] = count.get(g, 0) + 1
    return gid, rank


def round_trips(instance: Instance) -> np.ndarray:
    """Shortest idle round trip depot -> line i -> depot, over the closure of d.

    Crossing a line (entrance to exit) costs no idle metres, so the closure is
    taken on the direction-node graph with zero-cost edges inside each line.
    """
    D = instance.flat_distance.copy()
    n = D.shape[0]
    idx = np.arange(2, n, 2)
    D[idx, idx + 1] = 0.0
    D[idx + 1, idx] = 0.0
    for y in range(n):
        D = np.minimum(D, D[:, y:y + 1] + D[y:y + 1, :])
    L = instance.n_lines
    rt = np.zeros(L + 1)
    for i in range(1, L + 1):
        rt[i] = min(D[0, 2 * i + e] + D[2 * i + 1 - e, 0] for e in (0, 1))
    return rt


def fuel_dominators(instance: Instance) -> list[int]:
    """For each machine, the kept machine whose route absorbs it under the triangle inequality.

    Machine k is dropped when some machine j has alpha_j <= alpha_k and
    beta_j <= beta_k (ties broken by index); it maps to a kept machine that
    dominates it. Kept machines map to themselves.
    """
    a = instance.idle_fuel / instance.idle_speed
    b = instance.work_fuel / instance.work_speed
    M = instance.n_machines

    def dominates(j: int, k: int) -> bool:
        if a[j] <= a[k] and b[j] <= b[k]:
            return (a[j], b[j], j) < (a[k], b[k], k)
        return False

    kept = [k for k in range(M) if not any(dominates(j, k) for j in range(M) if j != k)]
    out = []
    for k in range(M):
        if k in kept:
            out.append(k)
        else:
            out.append(min((j for j in kept if a[j] <= a[k] and b[j] <= b[k]),
                           key=lambda j: (a[j] + b[j], j)))
    return out


def make_vehicles(instance: Instance, objective: str, triangle: bool) -> tuple[list[Vehicle], str]:
    """The model vehicles for an objective (see module docstring)."""
    objective = parse_objective(objective)
    M, L = instance.n_machines, instance.n_lines
    if objective == "distance":
        if triangle:
            return [Vehicle(1.0, 0.0, 1, None)], "distance: one route (triangle inequality holds)"
        return [Vehicle(1.0, 0.0, min(M, L), None)], f"distance: up to {min(M, L)} routes, machine-free"
    if objective == "fuel":
        a = instance.idle_fuel / instance.idle_speed
        b = instance.work_fuel / instance.work_speed
        machines = list(range(M))
        note = "fuel: all machines"
        if triangle:
            dom = fuel_dominators(instance)
            machines = [k for k in range(M) if dom[k] == k]
            note = f"fuel: {len(machines)} of {M} machines (dominated rates dropped, triangle inequality holds)"
    else:
        a = 1.0 / instance.idle_speed
        b = 1.0 / instance.work_speed
        machines = list(range(M))
        note = "time: all machines"
    keys = [(float(a[k]), float(b[k])) for k in machines]
    gid, rank = _group(keys)
    vs = [Vehicle(float(a[k]), float(b[k]), 1, k, g, r) for k, g, r in zip(machines, gid, rank)]
    return vs, note


def build_model(instance: Instance, objective: str, flow: bool = True,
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
    m.depot_cap = pyo.Constraint(
        K, rule=lambda _, k: qs(x[k, a] for a in out_arcs[0]) <= vehicles[k].capacity)
    m.enter1 = pyo.Constraint(range(1, L + 1), rule=lambda _, i: qs(indeg(k, 2 * i + 1) for k in K) == m.y[i])
    m.enter0 = pyo.Constraint(range(1, L + 1), rule=lambda _, i: qs(indeg(k, 2 * i) for k in K) == 1 - m.y[i])
    if len(vehicles) == 1 and vehicles[0].capacity == 1:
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
    reversible = bool(reverse_cuts and np.allclose(D, D.T, rtol=1e-12, atol=1e-9))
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
            x[k, a] for a in out_arcs[0]))

    into_line = [a for a, (u, v) in enumerate(arcs) if v != 0]
    if flow and L >= 2 and (len(vehicles) == 1 or not vehicle_flow):
        # one commodity: the depot sends L units, every visited direction node keeps one
        m.g = pyo.Var(into_line, domain=pyo.NonNegativeReals)
        g = m.g
        m.flow_src = pyo.Constraint(expr=qs(g[a] for a in out_arcs[0]) == L)
        m.flow_bal = pyo.Constraint(nodes, rule=lambda _, n: qs(g[a] for a in in_arcs[n]) - qs(
            g[a] for a in out_arcs[n] if arcs[a][1] != 0) == qs(indeg(k, n) for k in K))
        m.flow_ub = pyo.Constraint(into_line, rule=lambda _, a: g[a] <= (L if arcs[a][0] == 0 else L - 1) * qs(
            x[k, a] for k in K))
        m.flow_lb = pyo.Constraint(into_line, rule=lambda _, a: g[a] >= qs(x[k, a] for k in K))
    elif flow and L >= 2:
        # one commodity per vehicle: the depot sends each vehicle as many units as it serves lines
        m.gk = pyo.Var(K, into_line, domain=pyo.NonNegativeReals)
        g = m.gk
        m.flow_src = pyo.Constraint(K, rule=lambda _, k: qs(g[k, a] for a in out_arcs[0]) == qs(
            served(k, i) for i in range(1, L + 1)))
        m.flow_bal = pyo.Constraint(K, nodes, rule=lambda _, k, n: qs(g[k, a] for a in in_arcs[n]) - qs(
            g[k, a] for a in out_arcs[n] if arcs[a][1] != 0) == indeg(k, n))
        m.flow_ub = pyo.Constraint(K, into_line, rule=lambda _, k, a: g[k, a] <= (
            L if arcs[a][0] == 0 else L - 1) * x[k, a])
        m.flow_lb = pyo.Constraint(K, into_line, rule=lambda _, k, a: g[k, a] >= x[k, a])

    # objective, scaled so that values are O(1..1e4) for HiGHS' tolerances
    def vehicle_cost(k: int):
        vk = vehicles[k]
        idle = qs(float(cost[a]) * x[k, a] for a in A)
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
        m.T = pyo.Var(domain=pyo.NonNegativeReals)
        m.makespan = pyo.Constraint(K, rule=lambda _, k: m.T >= vehicle_cost(k))
        # a machine serving line i drives at least the shortest round trip to it (over the
        # closure of d, so valid without the triangle inequality): T >= t_k >= that + its work
        rt = round_trips(instance)
        trip = max(min(vk.alpha * rt[i] + vk.beta * length[i] for vk in vehicles) for i in range(1, L + 1))
        m.T_trip = pyo.Constraint(expr=m.T >= float(trip))
        if len(vehicles) > 1:
            m.T_served = pyo.Constraint(K, range(1, L + 1), rule=lambda _, k, i: m.T >= float(
                vehicles[k].alpha * rt[i]) * served(k, i) + vehicles[k].beta * qs(
                float(length[j]) * served(k, j) for j in range(1, L + 1)))
        m.obj = pyo.Objective(expr=m.T, sense=pyo.minimize)
    else:
        m.obj = pyo.Objective(expr=scale * qs(vehicle_cost(k) for k in K), sense=pyo.minimize)
    m.cuts = pyo.ConstraintList()
    mm = MipModel(instance, objective, vehicles, arcs, cost, m, flow and L >= 2, scale, note)
    mm.trip = float(trip)
    mm.reversible = reversible
    return mm


def add_subtour_cut(mm: MipModel, lines: frozenset[int]):
    r"""Forbid a subtour over whole lines: :math:`\sum_{a \subseteq V(S)} X_a \le |S| - 1`.

    Returns the new constraint (a persistent solver must be told about it).
    """
    S = set(lines)
    m = mm.model
    K = range(len(mm.vehicles))
    inside = [a for a, (u, v) in enumerate(mm.arcs) if u and v and u // 2 in S and v // 2 in S]
    con = m.cuts.add(pyo.quicksum(m.x[k, a] for k in K for a in inside) <= len(S) - 1)
    mm.cuts.append(frozenset(S))
    return con


# -- plans <-> variable values ---------------------------------------------

def _oriented(mm: MipModel, route: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """The route, reversed with flipped entrances (same cost, d symmetric) if its first line is
    higher than its last, as the reversal-symmetry constraints require."""
    if mm.reversible and route and route[0][0] > route[-1][0]:
        return [(p, 1 - e) for p, e in reversed(route)]
    return list(route)


def vehicle_routes(mm: MipModel, routes: list[list[tuple[int, int]]]) -> list[list[list[tuple[int, int]]]]:
    """Map a plan (one route per machine) onto the model's vehicles.

    Distance: the routes go to the one aggregated vehicle (concatenated into
    one when it has capacity 1, which the triangle inequality makes no worse).
    Fuel with dropped machines: a dropped machine's route is appended to its
    dominator's. Identical vehicles are reordered to satisfy the symmetry
    constraints. Returns the routes of each vehicle (a list of routes).
    """
    inst = mm.instance
    nonempty = [list(r) for r in routes if r]
    if mm.vehicles[0].machine is None:
        if mm.vehicles[0].capacity == 1:
            return [[_oriented(mm, [s for r in nonempty for s in r])] if nonempty else []]
        return [nonempty]
    by_machine: dict[int, list[tuple[int, int]]] = {}
    kept = {vk.machine for vk in mm.vehicles}
    dom = fuel_dominators(inst) if mm.objective == "fuel" and len(kept) < inst.n_machines else list(
        range(inst.n_machines))
    for k, r in enumerate(routes):
        by_machine.setdefault(dom[k], []).extend(r)
    # symmetry: within each group, routes sorted by their lowest line (empty last)
    out: list[list[list[tuple[int, int]]]] = [[] for _ in mm.vehicles]
    groups: dict[int, list[int]] = {}
    for v, vk in enumerate(mm.vehicles):
        groups.setdefault(vk.group, []).append(v)
    for g, vs in groups.items():
        rs = [_oriented(mm, by_machine.get(mm.vehicles[v].machine, [])) for v in vs]
        rs.sort(key=lambda r: min(p for p, _ in r) if r else 10**9)
        for v, r in zip(sorted(vs, key=lambda v: mm.vehicles[v].rank), rs):
            out[v] = [r] if r else []
    return out


def set_start(mm: MipModel, routes: list[list[tuple[int, int]]]) -> list[list[list[tuple[int, int]]]]:
    """Set every variable to the values of a plan (a consistent MIP start).

    Returns the vehicle routes actually encoded (see :func:`vehicle_routes`).
    """
    m = mm.model
    L = mm.instance.n_lines
    arc_index = {arc: a for a, arc in enumerate(mm.arcs)}
    vr = vehicle_routes(mm, routes)
    xv = np.zeros((len(mm.vehicles), len(mm.arcs)))
    gv = np.zeros((len(mm.vehicles), len(mm.arcs)))
    yv = np.zeros(L + 1)
    for k, rs in enumerate(vr):
        for r in rs:
            nodes = [0] + [2 * p + e for p, e in r] + [0]
            for pos, (u, v) in enumerate(zip(nodes[:-1], nodes[1:])):
                a = arc_index[(u, v)]
                xv[k, a] = 1.0
                gv[k, a] = float(len(r) - pos) if v else 0.0
            for p, e in r:
                yv[p] = float(e)
    for (k, a), var in m.x.items():
        var.set_value(xv[k, a])
    for i, var in m.y.items():
        var.set_value(yv[i])
    if sum(len(r) for rs in vr for r in rs) != L:
        raise ValueError("start does not serve every line")
    if hasattr(m, "g"):
        for a, var in m.g.items():
            var.set_value(gv[:, a].sum())
    if hasattr(m, "gk"):
        for (k, a), var in m.gk.items():
            var.set_value(gv[k, a])
    if hasattr(m, "z"):
        for (k, i), var in m.z.items():
            var.set_value(float(any(p == i for r in vr[k] for p, _ in r)))
    if hasattr(m, "T"):
        tk = [sum(mm.vehicles[k].alpha * mm.cost[a] for a in np.flatnonzero(xv[k]))
              + mm.vehicles[k].beta * sum(mm.instance.line_length[p] for r in vr[k] for p, _ in r)
              for k in range(len(mm.vehicles))]
        m.T.set_value(float(max(max(tk), mm.trip)))
    return vr


def read_arcs(mm: MipModel) -> list[list[Arc]]:
    """The arcs each vehicle uses in the loaded solution (x >= 0.5)."""
    out: list[list[Arc]] = [[] for _ in mm.vehicles]
    for (k, a), var in mm.model.x.items():
        if var.value is not None and var.value > 0.5:
            out[k].append(mm.arcs[a])
    return out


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
