r"""Brute-force exact solver: the oracle for every other method (L <= 8, M <= 4).

Two dynamic programmes, both exact.

1. **Held-Karp over line subsets.** For every start node :math:`\sigma` of a
   machine (the depot 0 in the paper's case, else each distinct start), every
   subset S of lines and every last step q = (line j, entrance e) in S,

   .. math::

       g_\sigma(S, q) = \min_{q' \in S \setminus \{j\}} g_\sigma(S \setminus \{j\}, q')
           + D[\mathrm{exit}(q'), \mathrm{enter}(q)],
       \qquad g_\sigma(\{j\}, q) = D[\sigma, \mathrm{enter}(q)],

   and the minimum idle distance of a route from :math:`\sigma` to the end
   node :math:`\omega` serving exactly S is
   :math:`s_{\sigma\omega}(S) = \min_q g_\sigma(S, q) + D[\mathrm{exit}(q), \omega]`
   (:math:`s_{\sigma\omega}(\emptyset)` the empty route's cost), with D the
   flat distance matrix (:attr:`Instance.flat_distance`), enter(j, e) = 2j+e
   and exit(j, e) = 2j+1-e. Idle distance depends on a machine only through
   its (start, end) pair, so one table per distinct pair.

2. **Assignment of subsets to machines.** For a fixed subset S, machine k's
   cost is increasing in the idle distance s (distance: s; time:
   s/v_v + W(S)/v_w; fuel: (s/v_v) c_v + (W(S)/v_w) c_w, W(S) the work length),
   (time adds the machine's ready time, a constant),
   so the min-idle route is optimal for every (machine, subset) pair and
   :math:`\mathrm{cost}_k(S)` follows from s(S). Then

   .. math::

       f_1(S) = \mathrm{cost}_1(S), \qquad
       f_k(S) = \min_{T \subseteq S} f_{k-1}(S \setminus T) \oplus \mathrm{cost}_k(T)

   with :math:`\oplus` = + for distance and fuel and max for time
   (heterogeneous machines, empty T allowed = machine stays home). The optimum
   is f_M(all lines); the plan is recovered by walking the argmins back.

**Capacity** (:attr:`Instance.capacitated`). A route of machine k is then a
sequence of *trips* split by refill stops (:mod:`instances.plans.refill`): the
first trip leaves :math:`\sigma_k` with :math:`Q_k - u_k` of room, every later
one leaves a site r (flat node 2r) with :math:`Q_k`, the last ends at
:math:`\omega_k`, and every trip but the first is non-empty (stops are strictly
increasing; a stop before the first line leaves the first trip empty). For one
machine the route's cost is :math:`\alpha_k s + \beta_k n`
(:func:`instances.plans.refill.route_weights`; n the stops), so the machine's
best route over S is

.. math::

    A_r(S) = \min\Big( \alpha h_{\sigma, 2r}(S) + \beta \;[q(S) \le Q_k - u_k],\;
        \min_{r',\, \emptyset \ne T \subseteq S,\, q(T) \le Q_k}
        A_{r'}(S \setminus T) + \alpha h_{2r', 2r}(T) + \beta \Big),
    \qquad A_r(\emptyset) = \alpha D[\sigma, 2r] + \beta,

    C(S) = \min\Big( \alpha h_{\sigma\omega}(S) \;[q(S) \le Q_k - u_k],\;
        \min_{r', \emptyset \ne T \subseteq S,\, q(T) \le Q_k} A_{r'}(S \setminus T)
        + \alpha h_{2r', \omega}(T) \Big)

with :math:`A_r(S)` the least cost of serving exactly S and standing refilled
at site r, :math:`h_{ab}(T)` the Held-Karp idle of a path from flat node a
through exactly T to flat node b (step 1, one table per anchor a), and
:math:`[\cdot]` a condition (else infinity). The machine's objective cost is
C(S) plus its work terms (time: ready time + W(S)/v_w; fuel: W(S) c_w/v_w),
and step 2 assigns subsets as before. Stops may also be taken where no load
needs them (with a non-metric d a detour through a site can be shorter than
the direct leg), so this is the optimum over every plan the validator accepts.
Work: O(M |sites|^2 3^L), a loop over S vectorised over its submasks.

Cost: O(2^L (2L)^2) for step 1 and O(M 3^L) for step 2, vectorised with numpy
over all (S, T) pairs; L = 8, M = 4 takes milliseconds.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.result import Result, Status
from instances.solution import Solution
from instances.stopping import Deadline

log = logging.getLogger(__name__)

MAX_LINES = 8
MAX_MACHINES = 4


def check_size(instance: Instance) -> None:
    """Raise :class:`EdvrpError` when the instance is too large for brute force."""
    if instance.n_lines > MAX_LINES:
        raise EdvrpError(f"brute: L = {instance.n_lines} lines exceeds the limit L <= {MAX_LINES}")
    if instance.n_machines > MAX_MACHINES:
        raise EdvrpError(f"brute: M = {instance.n_machines} machines exceeds the limit M <= {MAX_MACHINES}")


def subset_routes(instance: Instance, start: int = 0, end: int = 0,
                  profile: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Held-Karp: minimum idle distance of a route from flat node ``start`` to ``end`` serving exactly each subset,
    on distance profile ``profile`` (:meth:`Instance.profile_flat`).

    Returns
    -------
    idle : (2^L,) float array
        s(S) for every bit mask S (bit j-1 = line j); s(empty) = D[start, end] (0 when start = end).
    g : (2^L, 2L) float array
        g(S, q) with step q = 2(j-1) + e (line j entered at e); inf when q is
        not in S or the state is unreachable.
    pred : (2^L, 2L) int array
        The step before q in an optimal g(S, q) route (-1 for the first step).
    """
    L = instance.n_lines
    D = instance.profile_flat(profile)
    q = np.arange(2 * L)
    line_of = q // 2 + 1
    ent_of = q % 2
    enter = 2 * line_of + ent_of
    leave = 2 * line_of + 1 - ent_of
    trans = D[leave[:, None], enter[None, :]]  # trans[q', q] = D[exit(q'), enter(q)]
    first = D[start, enter]
    back = D[leave, end]
    bit = 1 << (line_of - 1)  # (2L,)

    n_sets = 1 << L
    g = np.full((n_sets, 2 * L), np.inf)
    pred = np.full((n_sets, 2 * L), -1, dtype=np.int64)
    g[bit, q] = first
    popcount = np.array([bin(s).count("1") for s in range(n_sets)])
    for S in np.flatnonzero(popcount >= 2):
        # for each last step q whose line is in S: predecessor set S \ {line(q)}
        inside = (S & bit) != 0
        qs = q[inside]
        prev = g[S ^ bit[qs]]  # (|qs|, 2L): g(S \ line(q), q')
        cand = prev + trans[:, qs].T  # cand[i, q'] = g(..., q') + D[exit q', enter qs[i]]
        best = cand.argmin(axis=1)
        g[S, qs] = cand[np.arange(qs.size), best]
        pred[S, qs] = best
    idle = np.zeros(n_sets)
    idle[0] = 0.0 if start == end else D[start, end]
    idle[1:] = (g[1:] + back[None, :]).min(axis=1)
    return idle, g, pred


def _recover_route(instance: Instance, S: int, g: np.ndarray, pred: np.ndarray,
                   end: int = 0, profile: int = 0) -> tuple[tuple[int, int], ...]:
    """The min-idle route serving exactly subset S (ending at flat node ``end``), as (line, entrance) steps."""
    if S == 0:
        return ()
    L = instance.n_lines
    D = instance.profile_flat(profile)
    q = np.arange(2 * L)
    leave = 2 * (q // 2 + 1) + 1 - q % 2
    last = int((g[S] + D[leave, end]).argmin())
    steps = []
    while last >= 0:
        steps.append((last // 2 + 1, last % 2))
        prev = int(pred[S, last])
        S ^= 1 << (last // 2)
        last = prev
    return tuple(reversed(steps))


def _submask_pairs(L: int) -> tuple[np.ndarray, np.ndarray]:
    """All (S, T) with T a subset of S, grouped by S in increasing order."""
    n = 1 << L
    S = np.repeat(np.arange(n), n)
    T = np.tile(np.arange(n), n)
    keep = (S & T) == T
    return S[keep], T[keep]


def machine_costs(instance: Instance, idle: np.ndarray, objective: str) -> np.ndarray:
    """cost_k(S) for every machine k and subset S as an (M, 2^L) array.

    ``idle`` is s(S), shared by every machine (2^L,), or one row per machine
    (M, 2^L) when machines start or end at different nodes.
    """
    L = instance.n_lines
    masks = np.arange(1 << L)
    bits = (masks[:, None] >> np.arange(L)[None, :]) & 1
    work = bits @ instance.line_length[1:]  # W(S)
    idle = np.broadcast_to(idle, (instance.n_machines, 1 << L))
    if objective == "distance":
        return idle.copy()
    t_idle = idle / instance.idle_speed[:, None]
    t_work = work[None, :] / instance.work_speed[:, None]
    if objective == "time":
        return t_idle + t_work + instance.ready_s[:, None]
    return t_idle * instance.idle_fuel[:, None] + t_work * instance.work_fuel[:, None]


def _closed(instance: Instance, g: np.ndarray, start: int, end: int, profile: int = 0) -> np.ndarray:
    """s(S) of the Held-Karp table ``g`` (from ``start``, on ``profile``) closed at flat node ``end``."""
    L = instance.n_lines
    D = instance.profile_flat(profile)
    q = np.arange(2 * L)
    leave = 2 * (q // 2 + 1) + 1 - q % 2
    idle = np.zeros(g.shape[0])
    idle[0] = 0.0 if start == end else D[start, end]
    idle[1:] = (g[1:] + D[leave, end][None, :]).min(axis=1)
    return idle


def _demands(instance: Instance) -> np.ndarray:
    """q(S) for every bit mask S."""
    L = instance.n_lines
    masks = np.arange(1 << L)
    bits = (masks[:, None] >> np.arange(L)[None, :]) & 1
    return bits @ instance.demand[1:]


@dataclass(frozen=True)
class _Trips:
    """Machine k's capacitated route table of the module docstring and its argmins.

    ``cost`` is C(S) (alpha s + beta n) per subset; ``last_site[S]`` the site index r' the last trip
    leaves (-1: one trip from the start, no stop) and ``last_trip[S]`` that trip's subset T;
    ``prev_site[r, S]`` / ``prev_trip[r, S]`` the same for A_r(S) (-1: the first trip, from the start).
    """

    cost: np.ndarray
    last_site: np.ndarray
    last_trip: np.ndarray
    prev_site: np.ndarray
    prev_trip: np.ndarray


def _anchor_tables(instance: Instance, anchors: set[int],
                   profile: int = 0) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Held-Karp (g, pred) from each flat node in ``anchors``, on distance profile ``profile``."""
    out = {}
    for a in sorted(anchors):
        _, g, pred = subset_routes(instance, a, a, profile)
        out[a] = (g, pred)
    return out


def _capacitated_routes(instance: Instance, k: int, objective: str,
                        tables: dict[int, tuple[np.ndarray, np.ndarray]]) -> _Trips:
    """A_r(S) and C(S) of the module docstring for machine k (``tables``: Held-Karp from every anchor, on
    machine k's profile)."""
    from instances.plans.refill import route_weights
    from instances.validate import LOAD_TOL

    L = instance.n_lines
    n_sets = 1 << L
    p = instance.profile_of(k)
    D = instance.profile_flat(p)
    alpha, beta = route_weights(instance, objective, k)
    sigma, omega = int(instance.start_flat[k]), int(instance.end_flat[k])
    sites = [2 * r for r in instance.sites]
    R = len(sites)
    cap = float(instance.capacity[k])
    used = float(instance.start_load[k])
    dem = _demands(instance)
    first_ok = used + dem <= cap * (1 + LOAD_TOL)
    trip_ok = dem <= cap * (1 + LOAD_TOL)
    trip_ok[0] = False  # trips after a stop serve at least one line
    g0 = tables[sigma][0]
    from_start = np.stack([_closed(instance, g0, sigma, b, p) for b in sites])  # (R, 2^L)
    H = np.stack([np.stack([_closed(instance, tables[a][0], a, b, p) for b in sites])
                  for a in sites])  # (R', R, 2^L)
    H_end = np.stack([_closed(instance, tables[a][0], a, omega, p) for a in sites])  # (R', 2^L)
    S_all, T_all = _submask_pairs(L)
    group = np.r_[0, np.cumsum(np.bincount(S_all, minlength=n_sets))]
    A = np.full((R, n_sets), np.inf)
    prev_site = np.full((R, n_sets), -1, dtype=np.int64)
    prev_trip = np.zeros((R, n_sets), dtype=np.int64)
    A[:, 0] = alpha * D[sigma, sites] + beta  # a stop before the first line
    for S in range(1, n_sets):
        if first_ok[S]:
            A[:, S] = alpha * from_start[:, S] + beta
        Ts = T_all[group[S]:group[S + 1]]
        Ts = Ts[trip_ok[Ts]]
        if Ts.size == 0:
            continue
        vals = A[:, S ^ Ts][:, None, :] + alpha * H[:, :, Ts] + beta  # (R', R, |Ts|)
        flat = vals.transpose(1, 0, 2).reshape(R, -1)
        best = flat.argmin(axis=1)
        v = flat[np.arange(R), best]
        better = v < A[:, S]
        A[better, S] = v[better]
        prev_site[better, S] = best[better] // Ts.size
        prev_trip[better, S] = Ts[best[better] % Ts.size]
    cost = np.full(n_sets, np.inf)
    one = _closed(instance, g0, sigma, omega, p)
    cost[first_ok] = alpha * one[first_ok]
    last_site = np.full(n_sets, -1, dtype=np.int64)
    last_trip = np.zeros(n_sets, dtype=np.int64)
    for S in range(1, n_sets):
        Ts = T_all[group[S]:group[S + 1]]
        Ts = Ts[trip_ok[Ts]]
        if Ts.size == 0:
            continue
        vals = (A[:, S ^ Ts] + alpha * H_end[:, Ts]).ravel()
        best = int(vals.argmin())
        if vals[best] < cost[S]:
            cost[S] = vals[best]
            last_site[S], last_trip[S] = best // Ts.size, int(Ts[best % Ts.size])
    return _Trips(cost, last_site, last_trip, prev_site, prev_trip)


def _recover_trips(instance: Instance, k: int, S: int, trips: _Trips,
                   tables: dict[int, tuple[np.ndarray, np.ndarray]]) -> tuple[tuple[tuple[int, int], ...],
                                                                              tuple[tuple[int, int], ...]]:
    """Machine k's route serving exactly S and its refill stops (after, site), walked back from ``trips``."""
    sigma, omega = int(instance.start_flat[k]), int(instance.end_flat[k])
    sites = list(instance.sites)
    if S == 0:
        return (), ()
    legs: list[tuple[int, int, int]] = []  # (anchor, subset, end) back to front
    site_after: list[int] = []  # the site each trip but the last ends at, back to front
    r = int(trips.last_site[S])
    if r < 0:
        legs.append((sigma, S, omega))
    else:
        T = int(trips.last_trip[S])
        legs.append((2 * sites[r], T, omega))
        rest = S ^ T
        while True:
            site_after.append(sites[r])
            if rest == 0:  # a stop before the first line
                legs.append((sigma, 0, 2 * sites[r]))
                break
            r_prev = int(trips.prev_site[r, rest])
            if r_prev < 0:
                legs.append((sigma, rest, 2 * sites[r]))
                break
            T = int(trips.prev_trip[r, rest])
            legs.append((2 * sites[r_prev], T, 2 * sites[r]))
            rest ^= T
            r = r_prev
    legs.reverse()
    site_after.reverse()
    route: list[tuple[int, int]] = []
    stops: list[tuple[int, int]] = []
    for t, (a, T, b) in enumerate(legs):
        g, pred = tables[a]
        route.extend(_recover_route(instance, T, g, pred, b, instance.profile_of(k)))
        if t < len(site_after):
            stops.append((len(route), site_after[t]))
    return tuple(route), tuple(stops)


def _assign(cost: np.ndarray, objective: str) -> list[int]:
    """Step 2: the subset of each machine in an optimal assignment, given cost_k(S) as an (M, 2^L) array."""
    M, n_sets = cost.shape
    L = n_sets.bit_length() - 1
    combine = np.maximum if objective == "time" else np.add
    S, T = _submask_pairs(L)
    starts = np.flatnonzero(np.r_[True, S[1:] != S[:-1]])  # first pair of each S group
    f = cost[0].copy()
    choice = np.zeros((M, n_sets), dtype=np.int64)  # T given to machine k in f_k(S)
    choice[0] = np.arange(n_sets)
    for k in range(1, M):
        vals = combine(f[S ^ T], cost[k][T])
        # per-S argmin: sort by (S, value) and take the first of each group
        order = np.lexsort((vals, S))
        first = order[starts]
        f = vals[first]
        choice[k] = T[first]
    subsets = [0] * M
    rest = n_sets - 1
    for k in range(M - 1, -1, -1):
        subsets[k] = int(choice[k][rest])
        rest ^= subsets[k]
    return subsets


def _assigned_value(cost: np.ndarray, subsets: list[int], objective: str) -> float:
    """The DP's value of an assignment: the sum (distance, fuel) or the max (time) of cost_k(S_k)."""
    vals = [float(cost[k][s]) for k, s in enumerate(subsets)]
    return max(vals) if objective == "time" else float(sum(vals))


def _solve_capacitated(instance: Instance, objective: str, t0: float) -> Result[BruteStats]:
    """:func:`solve_brute` on a capacitated instance: per machine the trip DP, then step 2."""
    M = instance.n_machines
    anchors = {int(s) for s in instance.start_flat.tolist()} | {2 * r for r in instance.sites}
    tables = {p: _anchor_tables(instance, anchors, p) for p in sorted(set(instance.profiles.tolist()))}
    work = machine_costs(instance, np.zeros(1 << instance.n_lines), objective)  # the work terms of cost_k(S)
    trips = [_capacitated_routes(instance, k, objective, tables[instance.profile_of(k)]) for k in range(M)]
    cost = np.stack([trips[k].cost for k in range(M)]) + work
    subsets = _assign(cost, objective)
    plans = [_recover_trips(instance, k, s, trips[k], tables[instance.profile_of(k)]) for k, s in enumerate(subsets)]
    sol = Solution(tuple(r for r, _ in plans), refills=tuple(st for _, st in plans))
    dp_value = _assigned_value(cost, subsets, objective)
    value = evaluate(instance, sol).value(objective)
    if not np.isclose(value, dp_value, rtol=1e-9, atol=1e-9):
        log.warning("brute: DP value %.12g differs from the evaluated %.12g", dp_value, value)
    return Result.of(instance, sol, objective, status=Status.OPTIMAL, method="brute",
                     runtime_s=time.perf_counter() - t0, bound=value, stats=BruteStats(dp_value))


@dataclass(frozen=True)
class BruteStats:
    """The DP's own optimum (the result's value is the evaluator's; they agree to rounding)."""

    dp_value: float


def solve_brute(instance: Instance, objective: str, params: None = None, *, seed: int = 0,
                deadline: Deadline | None = None, warm_start: Solution | None = None) -> Result[BruteStats]:
    """Exact optimum of ``objective`` (distance, time or fuel) by the two DPs above.

    Returns a :class:`~instances.result.Result` with status ``optimal`` and
    bound = value. ``params``, ``seed`` and ``deadline`` are taken so every
    solver has the same keywords: brute force has no settings, draws nothing and
    takes milliseconds at its size limit (it polls no deadline).

    Raises
    ------
    EdvrpError
        When L > 8 or M > 4, when ``params`` is given, or when a ``warm_start``
        is given (an exhaustive search has no use for one).
    """
    t0 = time.perf_counter()
    if params is not None:
        raise EdvrpError(f"params: brute force takes no parameters, got {type(params).__name__}")
    if warm_start is not None:
        raise EdvrpError("warm_start: method 'brute' does not use a warm start")
    objective = parse_objective(objective)
    check_size(instance)
    if instance.capacitated:
        return _solve_capacitated(instance, objective, t0)
    # one Held-Karp table per distinct (start, profile), closed at each distinct end (one of each in the paper)
    tables: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    pairs: dict[tuple[int, int, int], np.ndarray] = {}
    where = list(zip(instance.start_flat.tolist(), instance.end_flat.tolist(), instance.profiles.tolist()))
    for s0, e0, p in where:
        if (s0, p) not in tables:
            tables[(s0, p)] = subset_routes(instance, s0, s0, p)
        if (s0, e0, p) not in pairs:
            pairs[(s0, e0, p)] = tables[(s0, p)][0] if e0 == s0 else _closed(instance, tables[(s0, p)][1], s0, e0, p)
    idle = np.stack([pairs[key] for key in where])
    cost = machine_costs(instance, idle, objective)
    subsets = _assign(cost, objective)
    routes = tuple(_recover_route(instance, s, tables[(s0, p)][1], tables[(s0, p)][2], e0, p)
                   for s, (s0, e0, p) in zip(subsets, where))
    dp_value = _assigned_value(cost, subsets, objective)
    value = evaluate(instance, Solution(routes)).value(objective)
    if not np.isclose(value, dp_value, rtol=1e-9, atol=1e-9):
        log.warning("brute: DP value %.12g differs from the evaluated %.12g", dp_value, value)
    return Result.of(instance, Solution(routes), objective, status=Status.OPTIMAL, method="brute",
                     runtime_s=time.perf_counter() - t0, bound=value, stats=BruteStats(dp_value))


__all__ = ["solve_brute", "BruteStats", "subset_routes", "machine_costs", "check_size", "MAX_LINES", "MAX_MACHINES"]
