"""Solve the EDVRP MIP with HiGHS (Pyomo ``appsi_highs``): limits, warm starts, cut loop.

:func:`solve_mip` builds the model of :mod:`models.mip_model` and runs HiGHS
on it, either once (single-commodity flow, a complete model) or in a
solve-separate-resolve loop (no flow; every round adds one cut per subtour,
over the whole lines of the subtour, and re-solves). The time limit bounds the
whole call: model building, every round and the repairs.

The best plan seen (the warm start, every round's plan, subtours repaired by
cheapest insertion) is re-scored by :func:`instances.evaluate.evaluate`, so the
returned plan is never worse than the warm start. ``extra`` reports

* ``status``: ``optimal`` (proven within ``mip_gap``), ``time_limit``,
  ``infeasible`` or ``error``;
* ``bound``: the best lower bound in the evaluator's units (each round of the
  cut loop solves a relaxation, so its bound is valid; the largest is kept);
* ``gap``: (incumbent - bound) / incumbent;
* ``runtime_s``, ``cut_rounds``, ``warm_start_accepted`` (whether HiGHS
  reported the start feasible; None without a start).

With ``record_progress=True``, ``extra["progress"]`` lists, in time order, the
plans found, as ``[seconds since the call began, event, value, bound]``:
``start`` (the warm start, scored by the evaluator), ``greedy`` (the
nearest-neighbour plan used when there is no start), ``incumbent`` (an
improving HiGHS solution of the flow model; its value is HiGHS' objective,
used for timing only, the bound HiGHS' dual bound at that moment) and
``plan`` (a round's plan, scored by the evaluator). The cut loop's HiGHS
incumbents may contain subtours, so there only ``plan`` events count.
``extra["first_plan_s"]`` is the time of the first event (None if none).
"""

from __future__ import annotations

import logging
import math
import time
from typing import Any

import numpy as np
import pyomo.environ as pyo
from pyomo.contrib.appsi.base import TerminationCondition
from pyomo.contrib.appsi.solvers import Highs

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.solution import Solution
from instances.validate import validate
from models.bounds import lower_bound
from models.highs import start_accepted
from models.mip_model import MipModel, add_subtour_cut, build_model, decompose, read_arcs, set_start
from models.mip_fleet import solve_fleet
from models.mip_tour import is_symmetric, solve_tour

log = logging.getLogger(__name__)

SUBTOUR_MODES = ("auto", "flow", "cuts", "tour")

class _LogCapture(logging.Handler):
    """Collects the HiGHS log lines that appsi forwards to a logger."""

    def __init__(self) -> None:
        super().__init__(logging.INFO)
        self.lines: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.lines.extend(record.getMessage().splitlines())


def _route_cost(D: np.ndarray, nodes: list[int]) -> float:
    """Idle metres of a closed walk given as direction nodes (0 = depot)."""
    return float(sum(D[u ^ 1 if u else 0, v] for u, v in zip(nodes[:-1], nodes[1:])))


def repair(mm: MipModel, routes: list[list[tuple[int, int]]], subtours: list[list[tuple[int, int]]],
           capacity: int) -> list[list[tuple[int, int]]]:
    """Insert each subtour into the vehicle's routes at its cheapest break and position.

    A subtour (cycle of steps) is opened at one arc and spliced between two
    consecutive nodes of a route (or becomes a new route while capacity
    allows); the cheapest choice by idle metres is taken.
    """
    D = mm.instance.flat_distance

    def ex(n: int) -> int:
        return n ^ 1 if n else 0

    routes = [list(r) for r in routes]
    for cyc in subtours:
        cn = [2 * p + e for p, e in cyc]
        n = len(cn)
        best = (math.inf, None, None, None)
        for r in range(n):
            first, last = cn[r], cn[r - 1]
            opened = -D[ex(last), first]
            cands = [(ri, pos) for ri, rt in enumerate(routes) for pos in range(len(rt) + 1)]
            if len(routes) < capacity:
                cands.append((-1, 0))
            for ri, pos in cands:
                if ri == -1:
                    a = b = 0
                else:
                    rn = [0] + [2 * p + e for p, e in routes[ri]] + [0]
                    a, b = rn[pos], rn[pos + 1]
                delta = opened + D[ex(a), first] + D[ex(last), b] - D[ex(a), b]
                if delta < best[0]:
                    best = (delta, r, ri, pos)
        _, r, ri, pos = best
        path = cyc[r:] + cyc[:r]
        if ri == -1:
            routes.append(path)
        else:
            routes[ri][pos:pos] = path
    return routes


def separate(n_lines: int, arcs: list[tuple[int, int]], X: np.ndarray, tol: float = 1e-6) -> list[frozenset[int]]:
    r"""Whole-line subtour cuts violated by a (fractional) arc vector X, found by max flow.

    Lines are contracted to one node each (both direction nodes), edge weights
    :math:`w_{ij} = \sum X` over arcs between lines i and j in either
    direction. A set S of lines with cut weight :math:`w(\delta(S)) < 2`
    violates :math:`\sum_{a \subseteq V(S)} X_a \le |S| - 1` (every line has
    in- and out-degree 1); the sink side of a minimum depot-t cut below 2 is
    such a set. Flows are integral in OR-Tools, so weights are scaled by 1e6.
    """
    from ortools.graph.python import max_flow

    L = n_lines
    W = np.zeros((L + 1, L + 1))
    for (u, v), val in zip(arcs, X):
        if val > tol:
            i, j = u // 2, v // 2
            if i != j:
                W[i, j] += val
                W[j, i] += val
    iu, ju = np.nonzero(np.triu(W, 1))
    if iu.size == 0:
        return []
    scale = 1e6
    caps = np.round(W[iu, ju] * scale).astype(np.int64)
    tails = np.concatenate([iu, ju]).astype(np.int64)
    heads = np.concatenate([ju, iu]).astype(np.int64)
    caps2 = np.concatenate([caps, caps])
    found: dict[frozenset[int], None] = {}
    covered: set[int] = set()
    for t in range(1, L + 1):
        if t in covered:
            continue
        smf = max_flow.SimpleMaxFlow()
        smf.add_arcs_with_capacity(tails, heads, caps2)
        if smf.solve(0, t) != smf.OPTIMAL:
            continue
        if smf.optimal_flow() < (2.0 - 1e-4) * scale:
            S = frozenset(int(n) for n in smf.get_sink_side_min_cut() if n != 0)
            inside = W[np.ix_(sorted(S), sorted(S))].sum() / 2.0
            if len(S) >= 2 and inside > len(S) - 1 + 1e-4:
                found[S] = None
                covered |= S
    return list(found)


def _lp_cut_loop(mm: MipModel, solver: Highs, deadline: float, threads: int,
                 max_rounds: int = 200) -> tuple[int, float | None]:
    """Tighten a cut-loop model at the root: solve its LP relaxation, add violated cuts, repeat.

    HiGHS has no cut callback, so the LP is solved by a separate HiGHS
    instance on a copy of the model with integrality dropped. Returns the
    rounds done and the last LP bound (model units).
    """
    import highspy

    h = solver._solver_model  # noqa: SLF001 - the persistent HiGHS model behind appsi
    colmap = solver._pyomo_var_to_solver_var_map  # noqa: SLF001
    keys = list(mm.model.x.keys())
    cols = np.array([colmap[id(mm.model.x[key])] for key in keys], dtype=np.int64)
    A = len(mm.arcs)
    lp_bound = None
    rounds = 0
    while rounds < max_rounds:
        remaining = deadline - time.perf_counter()
        if remaining <= 0:
            break
        lp = h.getLp()
        lp.integrality_ = []
        lph = highspy.Highs()
        lph.setOptionValue("output_flag", False)
        lph.setOptionValue("threads", int(threads))
        if math.isfinite(remaining):
            lph.setOptionValue("time_limit", float(remaining))
        lph.passModel(lp)
        lph.run()
        if lph.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            break
        lp_bound = float(lph.getInfo().objective_function_value)
        vals = np.asarray(lph.getSolution().col_value)[cols]
        X = np.zeros(A)
        for (k, a), v in zip(keys, vals):
            X[a] += v
        cuts = separate(mm.instance.n_lines, mm.arcs, X)
        if not cuts:
            break
        solver.add_constraints([add_subtour_cut(mm, c) for c in cuts])
        rounds += 1
    log.info("LP cut loop: %d round(s), %d cut(s), LP bound %s", rounds, len(mm.cuts), lp_bound)
    return rounds, lp_bound


def _machine_routes(mm: MipModel, vroutes: list[list[list[tuple[int, int]]]]) -> list[list[tuple[int, int]]]:
    """Vehicle routes -> one route per instance machine."""
    M = mm.instance.n_machines
    out: list[list[tuple[int, int]]] = [[] for _ in range(M)]
    if mm.vehicles[0].machine is None:
        for k, r in enumerate(vroutes[0]):
            out[k] = list(r)
        return out
    for vk, rs in zip(mm.vehicles, vroutes):
        out[vk.machine] = [s for r in rs for s in r]  # type: ignore[index]
    return out


def _fallback(instance: Instance) -> list[list[tuple[int, int]]]:
    """Nearest-neighbour single route on machine 0: a valid first incumbent."""
    D = instance.flat_distance
    left = set(range(1, instance.n_lines + 1))
    route, at = [], 0
    while left:
        p, e = min(((p, e) for p in left for e in (0, 1)), key=lambda s: D[at, 2 * s[0] + s[1]])
        route.append((p, e))
        left.remove(p)
        at = 2 * p + 1 - e
    return [route] + [[] for _ in range(instance.n_machines - 1)]


def _watch_incumbents(highs: Any, scale: float, t0: float, progress: list[list[Any]]) -> None:
    """Append ``[t, "incumbent", value, bound]`` to ``progress`` at each improving HiGHS solution."""

    def on_improving(event: Any) -> None:
        out = event.data_out
        bound = out.mip_dual_bound / scale if math.isfinite(out.mip_dual_bound) else None
        progress.append([time.perf_counter() - t0, "incumbent", out.objective_function_value / scale, bound])

    highs.cbMipImprovingSolution.subscribe(on_improving)


def _split_for_makespan(instance: Instance, route: list[tuple[int, int]]) -> list[list[tuple[int, int]]]:
    """Cut one tour into M consecutive pieces, machine k taking piece k, minimising the makespan.

    Exact over the cut points for this tour and machine order, by dynamic programming:
    f[k][j] = best makespan of machines 0..k serving the first j steps.
    """
    D = instance.flat_distance
    L, M = len(route), instance.n_machines
    enter = [2 * p + e for p, e in route]
    leave = [2 * p + 1 - e for p, e in route]
    hop = np.array([0.0] + [D[leave[i], enter[i + 1]] for i in range(L - 1)])
    H = np.cumsum(hop)  # H[j] - H[i] = hops inside steps i..j
    W = np.concatenate([[0.0], np.cumsum([instance.line_length[p] for p, _ in route])])

    def piece(k: int, i: int, j: int) -> float:  # steps i..j-1 on machine k
        if i == j:
            return 0.0
        idle = D[0, enter[i]] + (H[j - 1] - H[i]) + D[leave[j - 1], 0]
        return idle / instance.idle_speed[k] + (W[j] - W[i]) / instance.work_speed[k]

    f = np.full((M, L + 1), np.inf)
    arg = np.zeros((M, L + 1), dtype=int)
    for j in range(L + 1):
        f[0, j] = piece(0, 0, j)
    for k in range(1, M):
        for j in range(L + 1):
            best, bi = np.inf, 0
            for i in range(j + 1):
                v = max(f[k - 1, i], piece(k, i, j))
                if v < best:
                    best, bi = v, i
            f[k, j], arg[k, j] = best, bi
    cuts, j = [], L
    for k in range(M - 1, 0, -1):
        i = int(arg[k, j])
        cuts.append((i, j))
        j = i
    cuts.append((0, j))
    cuts.reverse()
    return [list(route[i:j]) for i, j in cuts]


def _solve_by_tour(instance: Instance, t0: float, deadline: float, mip_gap: float | None, threads: int,
                   verbose: bool, seed: int, highs_options: dict[str, Any] | None, record_progress: bool,
                   progress: list[list[Any]], best_routes: list[list[tuple[int, int]]], best_val: float,
                   source: str, warm_start: Solution | None) -> Solution:
    """Distance with one route on a symmetric metric d: :func:`models.mip_tour.solve_tour`.

    The incumbent so far (warm start or greedy) is joined into one route (no
    longer under the triangle inequality) and handed to HiGHS as the MIP start.
    """
    start = [s for r in best_routes for s in r]
    res = solve_tour(instance, deadline, mip_gap, threads, start, verbose, seed, highs_options)
    plan = None if res.route is None else [list(res.route)] + [[] for _ in range(instance.n_machines - 1)]
    note = "distance: one route (triangle inequality holds), symmetric endpoint tour"
    return _endpoint_result(instance, "distance", res, plan, note, t0, mip_gap, seed, record_progress,
                            progress, best_routes, best_val, source, warm_start)


def _solve_by_fleet(instance: Instance, objective: str, t0: float, deadline: float, mip_gap: float | None,
                    threads: int, verbose: bool, seed: int, highs_options: dict[str, Any] | None,
                    record_progress: bool, progress: list[list[Any]], best_routes: list[list[tuple[int, int]]],
                    best_val: float, source: str, warm_start: Solution | None) -> Solution:
    """Fuel or makespan on a symmetric metric d: :func:`models.mip_fleet.solve_fleet`."""
    res = solve_fleet(instance, objective, deadline, mip_gap, threads, best_routes, verbose, seed, highs_options)
    return _endpoint_result(instance, objective, res, res.routes, res.note, t0, mip_gap, seed, record_progress,
                            progress, best_routes, best_val, source, warm_start)


def _final_status(status: str, bound: float, best_val: float, mip_gap: float | None,
                  clip: bool) -> tuple[str, float | None, float | None]:
    """``(status, bound, gap)`` of a finished solve in the evaluator's units.

    The bound is clipped to the incumbent when ``clip`` (or when optimal); a time-limited
    run whose gap is within ``mip_gap`` counts as optimal, and a claimed optimum whose gap is
    far above it is downgraded to ``error``.
    """
    bound_out = None if not math.isfinite(bound) else min(bound, best_val) if (clip or status == "optimal") else bound
    gap = None
    if bound_out is not None:
        gap = max(0.0, (best_val - bound_out) / abs(best_val)) if best_val != 0 else 0.0
        if status == "time_limit" and mip_gap is not None and gap <= mip_gap:
            status = "optimal"
    if status == "optimal" and gap is not None and gap > 10 * max(mip_gap or 0.0, 1e-6):
        log.warning("HiGHS claimed optimality but the gap is %.3g: status error", gap)
        status = "error"
    return status, bound_out, gap


def _endpoint_result(instance: Instance, objective: str, res: Any, plan: list[list[tuple[int, int]]] | None,
                     note: str, t0: float, mip_gap: float | None, seed: int, record_progress: bool,
                     progress: list[list[Any]], best_routes: list[list[tuple[int, int]]], best_val: float,
                     source: str, warm_start: Solution | None) -> Solution:
    """The :func:`solve_mip` result of an endpoint model run (tour or fleet).

    The returned plan is the better of the incumbent so far and the model's
    plan, re-scored by the evaluator; the bound is clipped to the incumbent.
    """
    if plan is not None:
        v = evaluate(instance, Solution(tuple(tuple(r) for r in plan))).value(objective)
        if v < best_val - 1e-12 * max(1.0, abs(best_val)):
            best_val, best_routes, source = v, plan, "mip"
            progress.append([time.perf_counter() - t0, "plan", v,
                             res.bound if math.isfinite(res.bound) else None])
    status, bound_out, gap = _final_status(res.status, res.bound, best_val, mip_gap, clip=True)
    runtime = time.perf_counter() - t0
    extra: dict[str, Any] = {
        "status": status, "bound": bound_out, "gap": gap, "runtime_s": runtime,
        "cut_rounds": res.cut_rounds, "lp_cut_rounds": res.lp_rounds,
        "warm_start_accepted": res.start_accepted if warm_start is not None else None,
        "plan_source": source, "subtour": "tour", "model": note,
        "columns": res.columns, "cuts": res.n_cuts,
    }
    if record_progress:
        extra["progress"] = progress
        extra["first_plan_s"] = progress[0][0] if progress else None
    sol = Solution(tuple(tuple(r) for r in best_routes), objective=objective, method="mip",
                   seed=seed, runtime_s=runtime, instance=instance.name, extra=extra)
    return sol.replace(values=evaluate(instance, sol).values)


def solve_mip(instance: Instance, objective: str, time_limit: float | None = None,
              mip_gap: float | None = 1e-6, threads: int = 1, warm_start: Solution | None = None,
              verbose: bool = False, subtour: str = "auto", seed: int = 0,
              highs_options: dict[str, Any] | None = None, record_progress: bool = False,
              **model_options: Any) -> Solution:
    """Solve the EDVRP exactly (or to a bound within ``time_limit``).

    Parameters
    ----------
    instance : Instance
    objective : {"distance", "time", "fuel"}
    time_limit : float, optional
        Seconds for the whole solve (model building and every round).
    mip_gap : float, optional
        Relative gap at which HiGHS stops (default 1e-6).
    threads : int
        HiGHS threads (1 by default, for reproducibility).
    warm_start : Solution, optional
        A plan for ``instance``, handed to HiGHS as the MIP start.
    verbose : bool
        Echo the HiGHS log on stdout.
    subtour : {"auto", "flow", "cuts", "tour"}
        Subtour elimination: the compact single-commodity flow, the cut loop,
        or auto (= cuts, the faster in our trials; on a symmetric d obeying
        the triangle inequality, the endpoint models: :mod:`models.mip_tour`
        for distance, :mod:`models.mip_fleet` for fuel and time,
        ``extra["subtour"] == "tour"``). ``tour`` asks for the endpoint
        models (falling back to auto when d is not symmetric and metric).
    seed : int
        HiGHS ``random_seed``.
    highs_options : dict, optional
        Extra HiGHS options (name -> value), applied last.
    record_progress : bool
        Record when the best plan improved (``extra["progress"]``, see the
        module docstring).

    Returns
    -------
    Solution
        The best plan found, scored by the evaluator, with the solver facts
        in ``extra`` (see the module docstring).
    """
    t0 = time.perf_counter()
    objective = parse_objective(objective)
    if subtour not in SUBTOUR_MODES:
        raise EdvrpError(f"subtour: {subtour!r} is not one of {', '.join(SUBTOUR_MODES)}")
    if time_limit is not None and not time_limit >= 0:
        raise EdvrpError(f"time_limit: {time_limit!r} must be a non-negative number of seconds")
    if mip_gap is not None and not mip_gap >= 0:
        raise EdvrpError(f"mip_gap: {mip_gap!r} must be a non-negative number")
    if threads < 1:
        raise EdvrpError(f"threads: {threads} must be at least 1")
    deadline = math.inf if time_limit is None else t0 + time_limit
    M = instance.n_machines

    best_val = math.inf
    best_routes: list[list[tuple[int, int]]] | None = None
    source = ""
    start_val = None
    progress: list[list[Any]] = []
    if warm_start is not None:
        validate(instance, warm_start)
        start = [list(r) for r in warm_start.routes] + [[] for _ in range(M - len(warm_start.routes))]
        start_val = evaluate(instance, Solution(tuple(start))).value(objective)
        best_val, best_routes, source = start_val, start, "warm_start"
        progress.append([time.perf_counter() - t0, "start", start_val, None])

    def consider(routes: list[list[tuple[int, int]]], how: str) -> None:
        nonlocal best_val, best_routes, source
        v = evaluate(instance, Solution(tuple(routes))).value(objective)
        if best_routes is None or v < best_val - 1e-12 * max(1.0, abs(best_val)):
            best_val, best_routes, source = v, routes, how
            progress.append([time.perf_counter() - t0, "plan", v, bound if math.isfinite(bound) else None])

    if best_routes is None:
        # a nearest-neighbour plan gives HiGHS an incumbent from the start (and the cut loop a
        # valid plan should the first round run out of time)
        best_routes, source = _fallback(instance), "greedy"
        if objective == "time" and M > 1:
            best_routes = _split_for_makespan(instance, best_routes[0])
        best_val = evaluate(instance, Solution(tuple(best_routes))).value(objective)
        progress.append([time.perf_counter() - t0, "greedy", best_val, None])
    triangle = instance.obeys_triangle()
    if objective == "distance" and subtour == "auto" and triangle and instance.n_lines >= 1 and not model_options \
            and is_symmetric(instance):
        # a symmetric TSP on the line endpoints (models.mip_tour): its subtour LP is far tighter
        return _solve_by_tour(instance, t0, deadline, mip_gap, threads, verbose, seed, highs_options,
                              record_progress, progress, best_routes, best_val, source, warm_start)
    if subtour == "auto" and objective in ("fuel", "time") and triangle and instance.n_lines >= 1 \
            and not model_options and is_symmetric(instance):
        # the endpoint fleet model (models.mip_fleet): on the paper-size farms it proved fuel on
        # far more farms and cut the 60 s makespan gaps from ~75 % to ~15-20 % with 5-7 machines
        subtour = "tour"
    if subtour == "tour":
        if triangle and instance.n_lines >= 1 and not model_options and is_symmetric(instance):
            if objective == "distance":
                return _solve_by_tour(instance, t0, deadline, mip_gap, threads, verbose, seed, highs_options,
                                      record_progress, progress, best_routes, best_val, source, warm_start)
            # several routes on the line endpoints (models.mip_fleet)
            return _solve_by_fleet(instance, objective, t0, deadline, mip_gap, threads, verbose, seed,
                                   highs_options, record_progress, progress, best_routes, best_val, source,
                                   warm_start)
        subtour = "auto"  # d not symmetric or not metric: the directed model
    if subtour == "auto":
        # the cut loop (LP-separated whole-line cuts, then integer rounds) beat the flow on
        # every objective in our trials: 1.8 s vs 50 s on a 23-line distance farm, about 2x on
        # tiny makespan instances
        subtour = "cuts"
    mm = build_model(instance, objective, flow=(subtour == "flow"), triangle=triangle, **model_options)
    m = mm.model

    capture = _LogCapture()
    hlog = logging.getLogger(f"{__name__}.highs.{id(capture)}")
    hlog.propagate = False
    hlog.setLevel(logging.INFO)
    hlog.addHandler(capture)
    solver = Highs()
    solver.config.load_solution = False
    solver.config.stream_solver = verbose
    solver.config.solver_output_logger = hlog
    solver.config.log_level = logging.INFO
    if mip_gap is not None:
        solver.config.mip_gap = mip_gap
    solver.highs_options = {"threads": int(threads), "random_seed": int(seed), **(highs_options or {})}
    uc = solver.update_config
    uc.check_for_new_or_removed_vars = False
    uc.check_for_new_or_removed_params = False
    uc.check_for_new_objective = False
    uc.update_vars = False
    uc.update_params = False
    uc.update_named_expressions = False
    uc.update_objective = False
    uc.update_constraints = False
    uc.check_for_new_or_removed_constraints = False  # cuts are pushed with add_constraints

    status = "time_limit"
    bound = -math.inf
    rounds = 0
    accepted: bool | None = None
    n_cols = None
    lp_rounds = 0
    distrust_start = False
    try:
        log.debug("built in %.2f s", time.perf_counter() - t0)
        solver.set_instance(m)
        log.debug("loaded into HiGHS at %.2f s", time.perf_counter() - t0)
        n_cols = solver._solver_model.getNumCol()  # noqa: SLF001 - size for the report
        # the combinatorial bound (models.bounds) holds before HiGHS has proved anything; it
        # includes the makespan's longest unavoidable round trip (mm.trip)
        bound = max(mm.trip, lower_bound(instance, objective))
        if subtour == "cuts" and instance.n_lines >= 3:
            # leave most of a limited budget to the integer rounds
            lp_deadline = deadline if time_limit is None else time.perf_counter() + 0.3 * (
                deadline - time.perf_counter())
            lp_rounds, lp_bound = _lp_cut_loop(mm, solver, lp_deadline, threads)
            if lp_bound is not None:
                bound = max(bound, lp_bound / mm.scale)  # the LP relaxation's value is a bound
        if record_progress and subtour == "flow":
            _watch_incumbents(solver._solver_model, mm.scale, t0, progress)  # noqa: SLF001
        while True:
            if best_routes is not None and not distrust_start:
                set_start(mm, best_routes)
                solver.config.warmstart = True
            else:
                for var in m.component_data_objects(pyo.Var):
                    var.set_value(None)
                solver.config.warmstart = False
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                status = "time_limit"
                break
            if time_limit is not None:
                # HiGHS overshoots its limit by a few seconds on big models (presolve, probing,
                # loading the solution back): keep 10 % in reserve so the whole call fits
                solver.config.time_limit = max(0.05, 0.9 * remaining)
            capture.lines.clear()
            log.debug("round %d starts at %.2f s, limit %.2f s", rounds, time.perf_counter() - t0, remaining)
            res = solver.solve(m)
            log.debug("round %d ends at %.2f s", rounds, time.perf_counter() - t0)
            if rounds == 0 and warm_start is not None:
                accepted = start_accepted(capture.lines)
            tc = res.termination_condition
            rb = res.best_objective_bound
            prev_bound = bound
            if rb is not None and math.isfinite(rb):
                bound = max(bound, rb / mm.scale)
            if tc in (TerminationCondition.infeasible, TerminationCondition.infeasibleOrUnbounded):
                status = "infeasible"
                break
            has_sol = res.best_feasible_objective is not None
            if not has_sol:
                status = "time_limit" if tc == TerminationCondition.maxTimeLimit else "error"
                if status == "error":
                    log.warning("HiGHS ended with %s and no solution", tc)
                break
            res.solution_loader.load_vars()
            vroutes, cuts = [], []
            for k, arcs in enumerate(read_arcs(mm)):
                routes, subtours = decompose(arcs)
                if subtours:
                    cuts.extend(frozenset(p for p, _ in c) for c in subtours)
                    routes = repair(mm, routes, subtours, mm.vehicles[k].capacity)
                vroutes.append(routes)
            plan = _machine_routes(mm, vroutes)
            consider(plan, "repair" if cuts else "mip")
            if not cuts and solver.config.warmstart:
                # HiGHS 1.16 can mis-price a MIP start after presolve ("feasible in the reduced
                # space" with another objective) and then stop at that start as "optimal" with a
                # bound below it. The returned plan must score what HiGHS says it scores;
                # otherwise re-solve this round without the start.
                pv = res.best_feasible_objective / mm.scale
                ev = evaluate(instance, Solution(tuple(tuple(r) for r in plan))).value(objective)
                if abs(pv - ev) > 1e-6 * max(1.0, abs(ev)):
                    log.warning("HiGHS reported %.9g for a plan scoring %.9g: re-solving without the "
                                "MIP start", pv, ev)
                    distrust_start = True
                    bound = prev_bound
                    solver._solver_model.clearSolver()  # noqa: SLF001 - drop the stored start
                    continue
            if not cuts:
                status = "optimal" if tc == TerminationCondition.optimal else (
                    "time_limit" if tc == TerminationCondition.maxTimeLimit else "error")
                break
            solver.add_constraints([add_subtour_cut(mm, c) for c in dict.fromkeys(cuts)])
            rounds += 1
            log.info("round %d: %d subtour cut(s), bound %.6g, best %.6g", rounds, len(cuts), bound, best_val)
            if tc != TerminationCondition.optimal and tc != TerminationCondition.maxTimeLimit:
                status = "error"
                break
    except RuntimeError as exc:  # HiGHS or appsi failure: keep the best plan we have
        log.warning("HiGHS failed: %s", exc)
        status = "error"
    finally:
        hlog.removeHandler(capture)

    status, bound_out, gap = _final_status(status, bound, best_val, mip_gap, clip=False)
    runtime = time.perf_counter() - t0
    extra: dict[str, Any] = {
        "status": status, "bound": bound_out, "gap": gap, "runtime_s": runtime,
        "cut_rounds": rounds, "lp_cut_rounds": lp_rounds, "warm_start_accepted": accepted, "plan_source": source,
        "subtour": subtour, "model": mm.reduced, "columns": n_cols, "cuts": len(mm.cuts),
    }
    if record_progress:
        extra["progress"] = progress
        extra["first_plan_s"] = progress[0][0] if progress else None
    sol = Solution(tuple(tuple(r) for r in best_routes), objective=objective, method="mip",
                   seed=seed, runtime_s=runtime, instance=instance.name, extra=extra)
    ev = evaluate(instance, sol)
    return sol.replace(values=ev.values)
