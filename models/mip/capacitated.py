r"""The capacitated MIP (HiGHS): direction nodes, refill arcs through sites, loads and MTZ positions.

For a capacitated instance (:attr:`Instance.capacitated`; :mod:`instances.plans.refill`)
:func:`models.mip.solve.solve_mip` runs this compact model on small farms
(:data:`MAX_LINES` lines). One copy of the graph per machine k (no vehicle
reduction): its start :math:`\sigma_k`, its end :math:`\omega_k` and the
direction nodes v = (i, e) (line i entered at e, flat node 2i + e, left at
:math:`\bar v` = 2i + 1 - e). Arcs of machine k, with their idle metres c and
whether they stop:

* :math:`\sigma_k \to v`: :math:`D[\sigma_k, v]`; and through a site (a stop
  before the first line): :math:`R(\sigma_k, v)`;
* :math:`u \to v` (lines i != j): :math:`D[\bar u, v]`; and the *refill arc*
  :math:`R(\bar u, v)` (a stop between them);
* :math:`u \to \omega_k`: :math:`D[\bar u, \omega_k]`; the stay arc
  :math:`\sigma_k \to \omega_k`: the empty route :math:`E_k`;

with :math:`R(a, b) = \min_{r} D[a, 2r] + D[2r, b]` over the refill sites
(:func:`instances.plans.refill.site_leg`: which site does not matter to the
rest of the plan, so the best one is taken). Variables: :math:`x_{ka} \in
\{0, 1\}`, the load :math:`\ell_i \in [q_i, \bar Q]` of the trip when line i
is done, the position :math:`\pi_i \in [1, L]`, and T (time). Rows:

.. math::

    \sum_k \sum_{a \in \delta^-(i, \cdot)} x_{ka} = 1, \qquad
    \sum_{\delta^-(v)} x_k = \sum_{\delta^+(v)} x_k, \qquad
    \sum_{\delta^+(\sigma_k)} x_k = 1,

    \pi_j \ge \pi_i + 1 - L (1 - X_{ij}), \qquad
    \ell_j \ge \ell_i + q_j - \bar Q (1 - X^d_{ij}), \qquad
    \ell_j \ge u_k + q_j - \bar Q (1 - x_{k, \sigma_k \to (j, \cdot)}^d),
    \qquad \ell_j \le \sum_k Q_k y_{kj},

with :math:`X_{ij}` every arc of every machine from line i to line j,
:math:`X^d_{ij}` the direct ones, :math:`y_{kj}` machine k's arcs into j,
:math:`Q_k` with the validator's slack (a machine without a capacity: the total
demand) and :math:`\bar Q` the largest. A refill arc starts a new trip: no load
row follows it (:math:`\ell_j \ge q_j` only). The positions rule out subtours
(a cycle of lines would need :math:`\pi` to grow around it). Objective: machine
k's route costs :math:`\alpha_k c + \beta_k [\text{stop}]`
(:func:`instances.plans.refill.route_weights`) plus its work terms on the arcs
into each line; distance and fuel minimise the sum, time minimises T with
:math:`T \ge r_k + \sum_a (\alpha_k c_a + \beta_k [\text{stop}_a] + w_{ka}) x_{ka}`
and T at least the static bound.

The model is exact (any d, yards, ready times, part-loaded machines, stop
times); it is meant for small farms: its size is :math:`O(M L^2)` binaries and
MTZ rows are weak, so beyond :data:`MAX_LINES` lines it refuses.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from instances.errors import EdvrpError
from instances.instance import Instance
from instances.plans.refill import route_weights, site_leg
from instances.solution import Route, Solution, Stop
from models.mip.fleet import _Rows

#: the capacitated model's size limit (lines)
MAX_LINES = 40

START, LINE, END = -1, 0, -2  # arc ends: the machine's start, a direction node (>= 2), its end


@dataclass(frozen=True)
class Arc:
    """One arc of machine k: ``tail`` and ``head`` are flat direction nodes (2i + e) or START / END;
    ``stop`` says it goes through ``site``; ``idle`` its metres."""

    k: int
    tail: int
    head: int
    stop: bool
    site: int
    idle: float


@dataclass
class CapacitatedModel:
    """The built model: its arcs (columns 0..A-1), then loads, positions and T (time)."""

    instance: Instance
    objective: str
    arcs: list[Arc]
    n_cols: int
    load_col: int          # column of l_1 (l_i at load_col + i - 1)
    pos_col: int           # column of pi_1
    t_col: int             # column of T (time), else -1
    index: dict[tuple[int, int, int, bool], int] = field(default_factory=dict)
    note: str = "capacitated model: refill arcs, loads and MTZ positions"

    def integer_columns(self) -> np.ndarray:
        return np.arange(len(self.arcs))

    def read(self, x: np.ndarray) -> Solution:
        """The plan of a MIP point: each machine's path from its start, a refill arc a stop."""
        inst = self.instance
        out: dict[tuple[int, int], Arc] = {}
        for j, a in enumerate(self.arcs):
            if x[j] > 0.5:
                out[(a.k, a.tail)] = a
        routes: list[Route] = []
        refills: list[tuple[Stop, ...]] = []
        for k in range(inst.n_machines):
            route: list[tuple[int, int]] = []
            stops: list[Stop] = []
            a = out[(k, START)]
            while a.head != END:
                if a.stop:
                    stops.append((len(route), a.site))
                route.append((a.head // 2, a.head % 2))
                if len(route) > inst.n_lines:
                    raise EdvrpError("mip: the capacitated model's point has a cycle (a bug)")
                a = out[(k, a.head)]
            routes.append(tuple(route))
            refills.append(tuple(stops))
        return Solution(tuple(routes), refills=tuple(refills))

    def start_columns(self, plan: Solution) -> np.ndarray:
        """Column values of a valid plan (with its stops): arcs, trip loads, positions and T."""
        inst = self.instance
        x = np.zeros(self.n_cols)
        q = inst.demand
        for k in range(inst.n_machines):
            route = plan.routes[k] if k < len(plan.routes) else ()
            via = dict(plan.stops(k))
            if not route:
                x[self.index[(k, START, END, False)]] = 1.0
                continue
            load = 0.0 if 0 in via else float(inst.start_load[k])
            tail = START
            for t, (p, e) in enumerate(route):
                head = 2 * p + e
                stop = t in via
                x[self.index[(k, tail, head, stop)]] = 1.0
                load = (0.0 if stop else load) + float(q[p])
                x[self.load_col + p - 1] = load
                x[self.pos_col + p - 1] = t + 1
                tail = head
            x[self.index[(k, tail, END, False)]] = 1.0
        if self.t_col >= 0:
            from instances.evaluate import evaluate

            x[self.t_col] = float(evaluate(inst, plan).time.max())
        return x


def _cost_rates(instance: Instance, objective: str, k: int) -> tuple[float, float, np.ndarray]:
    """(alpha, beta, work) of machine k: the route cost alpha c + beta [stop] and the work term of each line."""
    alpha, beta = route_weights(instance, objective, k)
    ll = instance.line_length
    if objective == "distance":
        work = np.zeros(instance.n_lines + 1)
    elif objective == "time":
        work = ll / float(instance.work_speed[k])
    else:
        work = ll / float(instance.work_speed[k]) * float(instance.work_fuel[k])
    return alpha, beta, work


def _arcs(instance: Instance) -> list[Arc]:
    """Every arc of every machine (module docstring)."""
    L = instance.n_lines
    nodes = [2 * i + e for i in range(1, L + 1) for e in (0, 1)]
    arcs: list[Arc] = []
    for k in range(instance.n_machines):
        D = instance.machine_flat(k)  # each machine's arcs on its own distance profile
        s0, e0 = int(instance.start_flat[k]), int(instance.end_flat[k])
        arcs.append(Arc(k, START, END, False, -1, float(instance.empty_idle[k])))
        for v in nodes:
            arcs.append(Arc(k, START, v, False, -1, float(D[s0, v])))
            c, site = site_leg(instance, s0, v, k)
            arcs.append(Arc(k, START, v, True, site, c))
            arcs.append(Arc(k, v, END, False, -1, float(D[v ^ 1, e0])))
            for w in nodes:
                if w // 2 == v // 2:
                    continue
                arcs.append(Arc(k, v, w, False, -1, float(D[v ^ 1, w])))
                c, site = site_leg(instance, v ^ 1, w, k)
                arcs.append(Arc(k, v, w, True, site, c))
    return arcs


def build_capacitated(instance: Instance, objective: str, h: object, static_bound: float = 0.0) -> CapacitatedModel:
    """The model of the module docstring in HiGHS ``h`` (columns and rows added)."""
    from instances.validate import LOAD_TOL

    L, M = instance.n_lines, instance.n_machines
    if L > MAX_LINES:
        raise EdvrpError(f"mip: the capacitated model is for small farms (L <= {MAX_LINES} lines); this instance "
                         f"has {L}: use the memetic search or certify for its bound")
    arcs = _arcs(instance)
    A = len(arcs)
    q = instance.demand.astype(float)
    total = float(q.sum())
    cap = np.where(np.isfinite(instance.capacity), instance.capacity * (1 + LOAD_TOL),
                   total + float(instance.start_load.max()) + 1.0)
    big = float(cap.max())
    load_col, pos_col = A, A + L
    t_col = A + 2 * L if objective == "time" else -1
    n_cols = A + 2 * L + (1 if objective == "time" else 0)
    rates = [_cost_rates(instance, objective, k) for k in range(M)]
    arc_cost = np.zeros(A)
    for j, a in enumerate(arcs):
        alpha, beta, work = rates[a.k]
        arc_cost[j] = alpha * a.idle + (beta if a.stop else 0.0) + (work[a.head // 2] if a.head >= 2 else 0.0)
    obj = np.zeros(n_cols)
    lo = np.zeros(n_cols)
    hi = np.ones(n_cols)
    lo[load_col:load_col + L] = q[1:]
    hi[load_col:load_col + L] = big
    lo[pos_col:pos_col + L] = 1.0
    hi[pos_col:pos_col + L] = float(L)
    if objective == "time":
        obj[t_col] = 1.0
        lo[t_col], hi[t_col] = max(0.0, static_bound), math.inf
    else:
        obj[:A] = arc_cost
    h.addCols(n_cols, obj, lo, hi, 0, np.array([], dtype=np.int32), np.array([], dtype=np.int32),  # type: ignore[attr-defined]
              np.array([], dtype=float))
    rows = _Rows()
    into_line: dict[int, list[int]] = {i: [] for i in range(1, L + 1)}
    node_in: dict[tuple[int, int], list[int]] = {}
    node_out: dict[tuple[int, int], list[int]] = {}
    pair_all: dict[tuple[int, int], list[int]] = {}
    pair_direct: dict[tuple[int, int], list[int]] = {}
    start_direct: dict[tuple[int, int], list[int]] = {}
    served: dict[tuple[int, int], list[int]] = {}
    index: dict[tuple[int, int, int, bool], int] = {}
    for j, a in enumerate(arcs):
        index[(a.k, a.tail, a.head, a.stop)] = j
        node_out.setdefault((a.k, a.tail), []).append(j)
        node_in.setdefault((a.k, a.head), []).append(j)
        if a.head >= 2:
            i = a.head // 2
            into_line[i].append(j)
            served.setdefault((a.k, i), []).append(j)
            if a.tail >= 2:
                pair_all.setdefault((a.tail // 2, i), []).append(j)
                if not a.stop:
                    pair_direct.setdefault((a.tail // 2, i), []).append(j)
            elif not a.stop:
                start_direct.setdefault((a.k, i), []).append(j)
    for i in range(1, L + 1):
        rows.add(into_line[i], np.ones(len(into_line[i])), 1.0, 1.0)
    for k in range(M):
        out = node_out[(k, START)]
        rows.add(out, np.ones(len(out)), 1.0, 1.0)
        for v in range(2, 2 * L + 2):
            i_, o_ = node_in[(k, v)], node_out[(k, v)]
            rows.add(i_ + o_, np.r_[np.ones(len(i_)), -np.ones(len(o_))], 0.0, 0.0)
    for (i, j), cols in pair_all.items():  # pi_j - pi_i - L X_ij >= 1 - L
        rows.add([pos_col + j - 1, pos_col + i - 1, *cols], np.r_[1.0, -1.0, -L * np.ones(len(cols))],
                 1.0 - L, math.inf)
    for (i, j), cols in pair_direct.items():  # l_j - l_i - big Xd_ij >= q_j - big
        rows.add([load_col + j - 1, load_col + i - 1, *cols], np.r_[1.0, -1.0, -big * np.ones(len(cols))],
                 q[j] - big, math.inf)
    for (k, j), cols in start_direct.items():  # l_j - big x >= u_k + q_j - big
        used = float(instance.start_load[k])
        if used > 0:
            rows.add([load_col + j - 1, *cols], np.r_[1.0, -big * np.ones(len(cols))], used + q[j] - big, math.inf)
    for j in range(1, L + 1):  # l_j - sum_k Q_k y_kj <= 0
        idx, val = [load_col + j - 1], [1.0]
        for k in range(M):
            cols = served.get((k, j), [])
            idx += cols
            val += [-float(cap[k])] * len(cols)
        rows.add(idx, val, -math.inf, 0.0)
    if objective == "time":
        for k in range(M):  # T - sum_a cost_a x_a >= r_k
            cols = [j for j, a in enumerate(arcs) if a.k == k]
            rows.add([t_col, *cols], np.r_[1.0, -arc_cost[cols]], float(instance.ready_s[k]), math.inf)
    rows.load(h)
    return CapacitatedModel(instance, objective, arcs, n_cols, load_col, pos_col, t_col, index)


def plan_of_routes(instance: Instance, routes: Sequence[Sequence[tuple[int, int]]], objective: str) -> Solution:
    """A plan from routes without stops: the optimal stops of :func:`instances.plans.refill.refill_plan`."""
    from instances.plans.refill import refill_plan

    return refill_plan(instance, Solution(tuple(tuple(r) for r in routes)), objective)


__all__ = ["CapacitatedModel", "Arc", "build_capacitated", "plan_of_routes", "MAX_LINES"]
