r"""Several routes on line endpoints: the endpoint tour model for fuel and makespan (HiGHS).

The multi-machine sibling of :mod:`models.mip_tour`, for a symmetric d that
obeys the triangle inequality. Nodes are the depot 0 and the 2L line
endpoints (i, a); each line's own edge is fixed; per model vehicle k (a
machine, after the fuel reduction below):

* binary idle edges :math:`z^k_{uv}` between endpoints of different lines
  (cost :math:`d_{ijab}`) and depot edges :math:`z^k_{0u}` (cost :math:`d_{0i0a}`);
* assignment :math:`a_{ik}` (line i served by k), :math:`\sum_k a_{ik} = 1`;
* machine used :math:`o_k \ge a_{ik}`, :math:`o_k \le \sum_i a_{ik}`.

.. math::

    z^k(\delta(u)) = a_{ik} \ \ \forall u = (i, \cdot), \qquad
    z^k(\delta(0)) = 2 o_k, \qquad
    z^k(\delta(V(S))) \ge 2 a_{ik} \ \ \forall S \subseteq \{1..L\}, i \in S

(a one-line route uses both depot edges of its line). The connectivity cuts are
written in whichever of the equivalent forms :math:`z^k(\delta(V(S))) \ge 2 a_{ik}`
or :math:`z^k(E(V(S))) \le \sum_{j \in S} a_{jk} - a_{ik}` has fewer terms
(the endpoint degrees make them equal). They are separated on the LP per
vehicle (components, then a minimum depot-t cut by max flow on the vehicle's
support graph with lines contracted, compared with :math:`2 a_{tk}`), then in
integer rounds (components of each vehicle's routes).

Objectives, with :math:`\alpha_k, \beta_k` the idle and work rates:

* fuel: :math:`\sum_k \alpha_k c \cdot z^k + \beta_k \sum_i l_i a_{ik}`,
  :math:`\alpha = c^v / v^v`, :math:`\beta = c^w / v^w`; dominated machines
  are dropped (:func:`models.mip_model.fuel_dominators`, valid under the
  triangle inequality);
* time: :math:`\min T`, :math:`T \ge \alpha_k c \cdot z^k + \beta_k \sum_i l_i a_{ik}`,
  :math:`\alpha = 1/v^v`, :math:`\beta = 1/v^w`, plus
  :math:`T \ge \alpha_k rt_i a_{ik} + \beta_k \sum_j l_j a_{jk}` (rt the
  shortest round trip to line i) and :math:`T \ge` the round-trip bound.

Both objectives are also bounded below by :func:`models.bounds.lower_bound`
(a valid bound, added as a row). Identical vehicles are ordered by their
lowest line (:math:`a_{ik} \le \sum_{j < i} a_{j,k-1}`).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, maximum_flow

from instances.instance import Instance
from instances.objectives import parse_objective
from models.bounds import lower_bound
from models.mip_model import Vehicle, fuel_dominators, make_vehicles, round_trips
from models.highs import configured_highs, end_status, run_mip, set_time_limit, start_accepted
from models.mip_tour import TourModel, _repair, build_tour, walk

log = logging.getLogger(__name__)

Route = list[tuple[int, int]]
Cut = tuple[int, frozenset[int], int]  # (vehicle, lines S, line i in S)


@dataclass
class FleetResult:
    """What :func:`solve_fleet` found: one route per instance machine, its model value, the bound."""

    routes: list[Route] | None
    value: float
    bound: float
    status: str
    lp_rounds: int
    cut_rounds: int
    n_cuts: int
    columns: int
    start_accepted: bool | None
    note: str


class FleetModel:
    """Column layout: z[k] (E each), then a[k, i] (L each), then o[k], then T (time only)."""

    def __init__(self, instance: Instance, objective: str) -> None:
        self.instance = instance
        self.objective = parse_objective(objective)
        self.tm: TourModel = build_tour(instance)
        self.vehicles, self.note = make_vehicles(instance, self.objective, True)
        self.K = len(self.vehicles)
        self.E = self.tm.u.size
        self.L = instance.n_lines
        self.line_of = self.tm.line_of

    # column indices
    def zc(self, k: int) -> np.ndarray:
        return k * self.E + np.arange(self.E)

    def ac(self, k: int, i: int) -> int:  # i in 1..L
        return self.K * self.E + k * self.L + (i - 1)

    def oc(self, k: int) -> int:
        return self.K * (self.E + self.L) + k

    @property
    def tcol(self) -> int:
        return self.K * (self.E + self.L + 1)

    @property
    def n_cols(self) -> int:
        return self.tcol + (1 if self.objective == "time" else 0)

    def cost(self, k: int) -> np.ndarray:
        return self.vehicles[k].alpha * self.tm.cost

    def work(self, k: int) -> np.ndarray:
        return self.vehicles[k].beta * self.instance.line_length[1:].astype(float)

    def cut_row(self, cut: Cut) -> tuple[np.ndarray, np.ndarray, float, float]:
        """The sparser form of the connectivity cut (vehicle k, set S, line i)."""
        k, S, i = cut
        inS = np.zeros(self.L + 1, dtype=bool)
        inS[list(S)] = True
        iu, iv = inS[self.line_of[self.tm.u]], inS[self.line_of[self.tm.v]]
        inside = np.flatnonzero(iu & iv)
        cross = np.flatnonzero(iu ^ iv)
        if inside.size + len(S) <= cross.size + 1:
            # z(E(V(S))) - sum_{j in S \ i} a_jk <= 0
            others = [self.ac(k, j) for j in sorted(S) if j != i]
            idx = np.concatenate([self.zc(k)[inside], np.array(others, dtype=np.int64)])
            val = np.concatenate([np.ones(inside.size), -np.ones(len(others))])
            return idx, val, -math.inf, 0.0
        idx = np.concatenate([self.zc(k)[cross], [self.ac(k, i)]])
        val = np.concatenate([np.ones(cross.size), [-2.0]])
        return idx, val, 0.0, math.inf

    # plans <-> columns
    def vehicle_routes(self, routes: list[Route]) -> list[Route]:
        """Map a plan (route per instance machine) onto the vehicles (fuel: dropped machines' routes
        appended to their dominator's; identical vehicles ordered by lowest line)."""
        inst = self.instance
        kept = [vk.machine for vk in self.vehicles]
        dom = fuel_dominators(inst) if self.objective == "fuel" and self.K < inst.n_machines else list(
            range(inst.n_machines))
        by_machine: dict[int, Route] = {}
        for m, r in enumerate(routes):
            by_machine.setdefault(dom[m], []).extend(r)
        out: list[Route] = [[] for _ in self.vehicles]
        groups: dict[int, list[int]] = {}
        for v, vk in enumerate(self.vehicles):
            groups.setdefault(vk.group, []).append(v)
        for vs in groups.values():
            rs = [list(by_machine.get(kept[v], [])) for v in vs]
            rs.sort(key=lambda r: min(p for p, _ in r) if r else 10**9)
            for v, r in zip(sorted(vs, key=lambda v: self.vehicles[v].rank), rs):
                out[v] = r
        return out

    def columns_of(self, vroutes: list[Route]) -> np.ndarray:
        """Column values of vehicle routes (a consistent MIP start)."""
        tm = self.tm
        pos = {(int(a), int(b)): e for e, (a, b) in enumerate(zip(tm.u, tm.v))}
        x = np.zeros(self.n_cols)
        tk = []
        for k, r in enumerate(vroutes):
            z = np.zeros(self.E)
            if r:
                prev = 0
                for p, e in r:
                    a, b = sorted((prev, 2 * p + e - 1))
                    z[pos[(a, b)]] = 1.0
                    prev = 2 * p - e
                    x[self.ac(k, p)] = 1.0
                a, b = sorted((prev, 0))
                z[pos[(a, b)]] += 1.0  # the one-line route: both depot edges
                if z.max() > 1:  # one-line route with prev == the other endpoint: fine, distinct edges
                    raise ValueError("route uses an edge twice")
                x[self.oc(k)] = 1.0
            x[self.zc(k)] = z
            tk.append(float(self.cost(k) @ z + sum(self.work(k)[p - 1] for p, _ in r)))
        if self.objective == "time":
            x[self.tcol] = max(tk) if tk else 0.0
        return x

    def plan_of(self, vroutes: list[Route]) -> list[Route]:
        """Vehicle routes -> one route per instance machine."""
        out: list[Route] = [[] for _ in range(self.instance.n_machines)]
        for vk, r in zip(self.vehicles, vroutes):
            out[vk.machine] = list(r)  # type: ignore[index]
        return out

    def model_value(self, vroutes: list[Route]) -> float:
        x = self.columns_of(vroutes)
        t = [float(self.cost(k) @ x[self.zc(k)] + self.work(k) @ x[[self.ac(k, i) for i in range(1, self.L + 1)]])
             for k in range(self.K)]
        return max(t) if self.objective == "time" else sum(t)


def _components(fm: FleetModel, k: int, x: np.ndarray, tol: float) -> list[frozenset[int]]:
    """Line sets of the components of vehicle k's support graph that miss the depot."""
    L = fm.L
    z = x[fm.zc(k)]
    m = z > tol
    a, b = fm.line_of[fm.tm.u[m]], fm.line_of[fm.tm.v[m]]
    G = csr_matrix((np.ones(a.size), (a, b)), shape=(L + 1, L + 1))
    n, lab = connected_components(G, directed=False)
    served = np.array([0.0] + [x[fm.ac(k, i)] for i in range(1, L + 1)]) > tol
    out = []
    for c in range(n):
        if c == lab[0]:
            continue
        S = frozenset(int(p) for p in np.flatnonzero((lab == c) & served))
        if S:
            out.append(S)
    return out


def separate(fm: FleetModel, x: np.ndarray, tol: float = 1e-6) -> list[Cut]:
    r"""Connectivity cuts violated by a fractional point: per vehicle, components, then max flow.

    A component S (without the depot) gives a cut for its line of largest
    :math:`a_{ik}`; otherwise for every line t (not yet covered), a minimum 0-t
    cut of the contracted support graph below :math:`2 a_{tk}` gives S = the
    sink side.
    """
    L = fm.L
    cuts: list[Cut] = []
    for k in range(fm.K):
        av = np.array([0.0] + [x[fm.ac(k, i)] for i in range(1, L + 1)])
        comps = _components(fm, k, x, tol)
        if comps:
            for S in comps:
                i = max(S, key=lambda p: av[p])
                if av[i] > 1e-4:
                    cuts.append((k, S, i))
            continue
        z = x[fm.zc(k)]
        m = z > tol
        a, b, w = fm.line_of[fm.tm.u[m]], fm.line_of[fm.tm.v[m]], z[m]
        W = np.zeros((L + 1, L + 1))
        np.add.at(W, (a, b), w)
        W = W + W.T
        scale = 1e6
        Wi = np.round(W * scale).astype(np.int64)
        C = csr_matrix(Wi)
        covered: set[int] = set()
        for t in np.argsort(-av[1:]) + 1:
            t = int(t)
            if av[t] < 1e-3 or t in covered:
                continue
            res = maximum_flow(C, 0, t)
            if res.flow_value >= (2.0 * av[t] - 1e-4) * scale:
                continue
            F = res.flow.toarray() if hasattr(res.flow, "toarray") else np.asarray(res.flow)
            R = (Wi - F) > 0
            reach = np.zeros(L + 1, dtype=bool)
            reach[0] = True
            stack = [0]
            while stack:
                y = stack.pop()
                for q in np.flatnonzero(R[y] & ~reach):
                    reach[q] = True
                    stack.append(int(q))
            S = frozenset(int(p) for p in np.flatnonzero(~reach) if p != 0)
            if S and t in S:
                cuts.append((k, S, t))
                covered |= S
    return cuts


def _read(fm: FleetModel, x: np.ndarray) -> tuple[list[Route], list[Cut]]:
    """Vehicle routes of an integer point (subtours repaired by cheapest insertion) and its cuts."""
    vroutes: list[Route] = []
    cuts: list[Cut] = []
    for k in range(fm.K):
        served = {i for i in range(1, fm.L + 1) if x[fm.ac(k, i)] > 0.5}
        z = x[fm.zc(k)]
        route, others = walk(fm.tm, z)
        others = [c for c in others if c[0] in served]
        for S in _components(fm, k, x, 0.5):
            cuts.append((k, S, min(S)))
        if others:
            route = _repair(fm.instance, route, others)
        vroutes.append(route)
    return vroutes, cuts


def solve_fleet(instance: Instance, objective: str, deadline: float = math.inf,
                mip_gap: float | None = 1e-6, threads: int = 1, start: list[Route] | None = None,
                verbose: bool = False, seed: int = 0, highs_options: dict[str, Any] | None = None,
                max_lp_rounds: int = 200, lp_share: float = 0.4, static_bound: float | None = None,
                total_idle_lb: float | None = None) -> FleetResult:
    """Solve fuel or makespan on the endpoint graph (d symmetric and metric: the caller checks).

    Parameters
    ----------
    start : list of routes, optional
        A plan (one route per instance machine), mapped onto the vehicles and
        handed to HiGHS as the MIP start.
    lp_share : float
        Share of a finite remaining time the LP cut rounds may use.
    static_bound : float, optional
        A proven lower bound on the optimum (e.g. :func:`models.makespan_bounds.makespan_bound`'s),
        added as a row on the objective beside :func:`models.bounds.lower_bound`.
    total_idle_lb : float, optional
        A proven lower bound on the total idle metres of any plan, e.g. the one-route distance
        optimum (under the triangle inequality m routes never need fewer idle metres than one):
        the row :math:`\sum_k c \cdot z^k \ge` total_idle_lb.

    Returns
    -------
    FleetResult
        ``routes`` one per instance machine; ``value`` the model's value (the
        caller re-scores); ``bound`` a valid lower bound.
    """
    import highspy

    fm = FleetModel(instance, objective)
    obj = fm.objective
    if obj not in ("fuel", "time"):
        raise ValueError("solve_fleet: objective must be fuel or time")
    K, E, L = fm.K, fm.E, fm.L
    n = fm.n_cols
    h, lines = configured_highs(verbose, threads, seed, mip_gap, highs_options)

    c = np.zeros(n)
    if obj == "fuel":
        for k in range(K):
            c[fm.zc(k)] = fm.cost(k)
            c[[fm.ac(k, i) for i in range(1, L + 1)]] = fm.work(k)
    else:
        c[fm.tcol] = 1.0
    ub = np.ones(n)
    if obj == "time":
        ub[fm.tcol] = math.inf
    h.addCols(n, c, np.zeros(n), ub, 0, np.array([], dtype=np.int32), np.array([], dtype=np.int32), np.array([]))

    rows_lo: list[float] = []
    rows_hi: list[float] = []
    r_idx: list[np.ndarray] = []
    r_val: list[np.ndarray] = []

    def row(idx: Any, val: Any, lo: float, hi: float) -> None:
        r_idx.append(np.asarray(idx, dtype=np.int64))
        r_val.append(np.asarray(val, dtype=float))
        rows_lo.append(lo)
        rows_hi.append(hi)

    tm = fm.tm
    inc: list[list[int]] = [[] for _ in range(2 * L + 1)]
    for e, (u, v) in enumerate(zip(tm.u, tm.v)):
        inc[int(u)].append(e)
        inc[int(v)].append(e)
    inc_arr = [np.array(x, dtype=np.int64) for x in inc]
    lengths = instance.line_length.astype(float)
    rt = round_trips(instance)
    for i in range(1, L + 1):  # assignment
        row([fm.ac(k, i) for k in range(K)], np.ones(K), 1.0, 1.0)
    for k in range(K):
        zc = fm.zc(k)
        for u in range(1, 2 * L + 1):  # endpoint degree = a_ik
            i = int(fm.line_of[u])
            row(np.concatenate([zc[inc_arr[u]], [fm.ac(k, i)]]), np.concatenate([np.ones(inc_arr[u].size), [-1.0]]),
                0.0, 0.0)
        row(np.concatenate([zc[inc_arr[0]], [fm.oc(k)]]), np.concatenate([np.ones(inc_arr[0].size), [-2.0]]),
            0.0, 0.0)  # depot degree = 2 o_k
        for i in range(1, L + 1):
            row([fm.oc(k), fm.ac(k, i)], [1.0, -1.0], 0.0, math.inf)
        row([fm.oc(k)] + [fm.ac(k, i) for i in range(1, L + 1)], [1.0] + [-1.0] * L, -math.inf, 0.0)
        if obj == "time":
            vk = fm.vehicles[k]
            acs = [fm.ac(k, i) for i in range(1, L + 1)]
            # T >= alpha_k idle_k + beta_k work_k
            row(np.concatenate([[fm.tcol], zc, acs]), np.concatenate([[1.0], -fm.cost(k), -fm.work(k)]),
                0.0, math.inf)
            # T >= alpha_k rt_i a_ik + beta_k sum_j l_j a_jk
            for i in range(1, L + 1):
                w = -fm.work(k)
                w[i - 1] -= vk.alpha * rt[i]
                row(np.concatenate([[fm.tcol], acs]), np.concatenate([[1.0], w]), 0.0, math.inf)
    # symmetry among identical vehicles: ordered by lowest line
    for k, vk in enumerate(fm.vehicles):
        if vk.rank == 0:
            continue
        prev = next(j for j, vj in enumerate(fm.vehicles) if vj.group == vk.group and vj.rank == vk.rank - 1)
        for i in range(1, L + 1):
            row([fm.ac(k, i)] + [fm.ac(prev, j) for j in range(1, i)], [1.0] + [-1.0] * (i - 1),
                -math.inf, 0.0)
    lb = lower_bound(instance, obj)
    if static_bound is not None and math.isfinite(static_bound):
        lb = max(lb, float(static_bound))
    if total_idle_lb is not None and total_idle_lb > 0:
        row(np.concatenate([fm.zc(k) for k in range(K)]), np.tile(tm.cost, K), float(total_idle_lb), math.inf)
    trip = 0.0
    if obj == "time":
        trip = max(min(vk.alpha * rt[i] + vk.beta * lengths[i] for vk in fm.vehicles) for i in range(1, L + 1))
        row([fm.tcol], [1.0], max(lb, trip), math.inf)
    else:
        row(np.flatnonzero(c), c[c != 0], lb, math.inf)
    # two-line subtours per vehicle: z(E(V({i, j}))) <= a_ik + a_jk - max(...) -> <= a_ik (and a_jk)
    nnz = np.cumsum([0] + [x.size for x in r_idx])
    h.addRows(len(rows_lo), np.array(rows_lo), np.array(rows_hi), int(nnz[-1]), nnz[:-1].astype(np.int32),
              np.concatenate(r_idx).astype(np.int32), np.concatenate(r_val))
    static_bound = max(lb, trip)

    seen: set[Cut] = set()

    def add_cuts(cuts: list[Cut]) -> int:
        new = [ct for ct in dict.fromkeys(cuts) if ct not in seen]
        for ct in new:
            idx, val, lo, hi = fm.cut_row(ct)
            h.addRow(lo, hi, idx.size, idx.astype(np.int32), val)
            seen.add(ct)
        return len(new)

    best_v: list[Route] | None = fm.vehicle_routes(start) if start is not None else None
    best_val = fm.model_value(best_v) if best_v is not None else math.inf
    bound = static_bound
    status = "time_limit"
    lp_rounds = cut_rounds = 0
    accepted: bool | None = None

    def remaining(until: float) -> float:
        return until - time.perf_counter()

    def set_limit(until: float) -> bool:
        return set_time_limit(h, until)

    # --- LP rounds ---------------------------------------------------------
    lp_deadline = deadline if not math.isfinite(deadline) else time.perf_counter() + lp_share * remaining(deadline)
    if L >= 2:
        while lp_rounds < max_lp_rounds and set_limit(lp_deadline):
            h.run()
            if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
                break
            x = np.asarray(h.getSolution().col_value)
            bound = max(bound, float(h.getInfo().objective_function_value))
            if not add_cuts(separate(fm, x)):
                break
            lp_rounds += 1
        log.info("fleet LP: %d round(s), %d cut(s), bound %.6g", lp_rounds, len(seen), bound)

    # --- integer rounds ----------------------------------------------------
    h.changeColsIntegrality(fm.tcol, np.arange(fm.tcol, dtype=np.int32),
                            np.full(fm.tcol, highspy.HighsVarType.kInteger))
    pending: list[Cut] = []

    def on_solution(ev: Any) -> None:
        xx = np.asarray(ev.data_out.mip_solution)
        for k in range(K):
            pending.extend((k, S, min(S)) for S in _components(fm, k, xx, 0.5))

    h.cbMipImprovingSolution.subscribe(on_solution)
    first = True
    while set_limit(deadline):
        ms, stop, db = run_mip(h, None if best_v is None else fm.columns_of(best_v), lines)
        if first and start is not None:
            accepted = start_accepted(lines)
        first = False
        bound = max(bound, db)
        if stop is not None:
            status = stop
            break
        x = np.asarray(h.getSolution().col_value)
        vroutes, cuts = _read(fm, x)
        val = fm.model_value(vroutes)
        if best_v is None or val < best_val - 1e-9 * max(1.0, abs(best_val)):
            best_val, best_v = val, vroutes
        n_new = add_cuts(cuts + pending)
        pending.clear()
        if not cuts:
            status = end_status(ms)
            break
        cut_rounds += 1
        log.info("fleet round %d: %d new cut(s), bound %.6g, best %.6g", cut_rounds, n_new, bound, best_val)
        if ms not in (highspy.HighsModelStatus.kOptimal, highspy.HighsModelStatus.kTimeLimit):
            status = "error"
            break
    routes = fm.plan_of(best_v) if best_v is not None else None
    return FleetResult(routes, best_val, bound, status, lp_rounds, cut_rounds, len(seen), n, accepted,
                       f"{fm.note}; symmetric endpoint fleet model")


__all__ = ["FleetModel", "FleetResult", "Vehicle", "separate", "solve_fleet"]
