r"""Solve the EDVRP exactly with HiGHS: choose the model, start from the best plan, run the cut loop.

:func:`solve_mip` picks one of three models:

* **tour** (:mod:`models.mip.tour`) -- distance on a symmetric d that obeys
  the triangle inequality: one route, a symmetric TSP on the line endpoints;
* **fleet** (:mod:`models.mip.fleet`) -- fuel and makespan on such a d;
* **directed** (:mod:`models.mip.directed`, Pyomo) -- any d: direction nodes,
  binary entrance choices, subtour cuts (``subtour="cuts"``, the default
  there) or a single-commodity flow (``subtour="flow"``).

All three run in the one cut loop (:mod:`models.mip.cutloop`) on the one
HiGHS set-up (:mod:`models.highs`), from the best plan known: the warm start
(if any) or the constructive plan (:func:`instances.plans.construct.nearest_tour`
cut by :func:`instances.plans.construct.best_split`), whichever is better; so the
result is never worse than either. The time limit bounds the whole call
(model building, every round); an interrupt (:mod:`instances.stopping`)
stops HiGHS within its next callback and returns the best plan with status
``interrupted``.

Status and bound: the loop's status (``optimal`` when a round without
subtours ends optimal within ``mip_gap``; ``time_limit``; ``interrupted``;
``infeasible``; ``error``); a time-limited run whose gap is within
``mip_gap`` counts as optimal, and a claimed optimum whose gap is far above
it is downgraded to ``error``. The bound is the largest of
:func:`models.bounds.lower_bound`, the makespan's round-trip bound, every LP
round's value and every integer round's dual bound, all valid.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from instances.evaluate import evaluate
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.plans.construct import start_plan as constructive_plan
from instances.result import Result, Status, stopped_status
from instances.solution import Solution
from instances.stopping import Deadline, DeadlineReached, hard_stop
from instances.validate import validate
from models.bounds import lower_bound, timed
from models.highs import configured_highs, end_status
from models.mip.cutloop import plan_value, run_cut_loop
from models.mip.endpoints import is_symmetric
from models.mip.params import MODEL_OPTIONS, SUBTOUR_MODES, MipParams

log = logging.getLogger(__name__)

@dataclass(frozen=True)
class MipStats:
    """What a MIP run did (``Result.stats`` of :func:`solve_mip`).

    Attributes
    ----------
    model : {"tour", "fleet", "directed"}
    subtour : {"tour", "cuts", "flow"}
        How subtours were handled (``tour`` for the endpoint models).
    note : str
        How the fleet was reduced (e.g. dominated fuel machines dropped).
    cut_rounds, lp_cut_rounds, cuts, columns : int
        Integer rounds with subtours, LP rounds, cuts added, model columns.
    plan_source : str
        Where the returned plan came from: ``warm_start``, ``greedy`` (the
        constructive plan), ``mip`` or ``repair`` (a MIP point with subtours
        repaired by insertion).
    progress : tuple or None
        With ``record_progress``: ``(seconds, event, value, bound)`` in time
        order; events ``start`` (the warm start), ``greedy`` (the constructive
        plan), ``incumbent`` (an improving HiGHS point of a complete model,
        HiGHS' value) and ``plan`` (a round's better plan, the evaluator's value).
    first_plan_s : float or None
        Time of the first progress event.
    time_limit : float or None
        The time limit the run was given.
    """

    model: str
    subtour: str
    note: str
    cut_rounds: int
    lp_cut_rounds: int
    cuts: int
    columns: int
    plan_source: str
    progress: tuple[tuple[float, str, float, float | None], ...] | None = None
    first_plan_s: float | None = field(default=None)
    time_limit: float | None = None


#: MipStats.note prefix when machines at yards rule out the endpoint models
PROFILES_NOTE = "directed model: machines drive their own distance profiles (per-vehicle arc costs)"
YARDS_NOTE = ("directed model: machines start or end at yards, so the endpoint models' shortcuts "
              "(depot routes, one tour, route reversal) do not hold")


#: Fuel on the fleet model: share of the time for the one-route distance bound (MipParams.idle_row).
IDLE_SHARE = 0.2


#: Fuel with MipParams.idle_row: share of the time for the plain fleet model first.
PLAIN_SHARE = 0.25


def _fuel_with_idle_row(instance: Instance, params: MipParams, warm_start: Solution | None, seed: int,
                        deadline: Deadline, bound: float | None) -> Result[MipStats]:
    """Fuel on the fleet model in two steps (``MipParams.idle_row``).

    The plain model runs first on :data:`PLAIN_SHARE` of the time (it proves
    most farms in seconds; the idle row can slow its search for plans). If it
    does not prove its plan, the one-route distance bound is proven on
    :data:`IDLE_SHARE` of what is left and the model runs again with the total-idle row, warm-started
    from the first plan and floored at the first bound.
    """
    plain_params = replace(params, idle_row=False)
    plain = solve_mip(instance, "fuel", plain_params, warm_start=warm_start, seed=seed,
                      deadline=deadline.sub(PLAIN_SHARE), bound=bound)
    if plain.status in (Status.OPTIMAL, Status.INTERRUPTED, Status.ERROR) or deadline.expired():
        return plain
    dist = solve_mip(instance, "distance", replace(plain_params, record_progress=False, verbose=False), seed=seed,
                     deadline=deadline.sub(IDLE_SHARE))
    if dist.bound is None or deadline.expired():
        return plain
    floor = max(b for b in (bound, plain.bound, -math.inf) if b is not None)
    log.debug("fuel: total idle >= %.6g m (distance %s)", dist.bound, dist.status.value)
    return solve_mip(instance, "fuel", plain_params, warm_start=plain.solution, seed=seed, deadline=deadline,
                     bound=floor if math.isfinite(floor) else None, idle_bound=float(dist.bound) * (1 - 1e-9))


def _model_kind(instance: Instance, objective: str, params: MipParams) -> str:
    """``tour``, ``fleet``, ``cuts`` or ``flow`` for this instance and these parameters.

    The endpoint models (tour, fleet) need every machine to start and end at
    the depot (:attr:`Instance.at_depot`; ready times are fine); otherwise the
    directed model runs, and :data:`YARDS_NOTE` says so in the stats. So it does with distance
    profiles (each vehicle's arcs on its machine's own d).
    """
    mode = params.subtour
    if mode in ("auto", "tour") and not params.model_options and instance.at_depot and not instance.has_profiles:
        if instance.obeys_triangle() and is_symmetric(instance):
            return "tour" if objective == "distance" else "fleet"
    return "flow" if mode == "flow" else "cuts"


def _finish(status: str, bound: float, value: float, mip_gap: float | None) -> str:
    """The final status given the loop's status and the gap it ended with."""
    if not math.isfinite(bound):
        return status
    gap = 0.0 if value <= 0 else max(0.0, (value - bound) / abs(value))
    if status == "time_limit" and mip_gap is not None and gap <= mip_gap:
        return "optimal"
    if status == "optimal" and gap > 10 * max(mip_gap or 0.0, 1e-6):
        log.warning("HiGHS claimed optimality but the gap is %.3g: status error", gap)
        return "error"
    return status


@contextlib.contextmanager
def _quiet_pyomo() -> Iterator[None]:
    """Pyomo logs an ERROR for every component whose construction an exception stopped; the deadline's
    stop is no error (it is logged once, as a warning, by the caller)."""
    pyomo_log = logging.getLogger("pyomo.core")
    level = pyomo_log.level
    pyomo_log.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        pyomo_log.setLevel(level)


#: the module of each model kind, imported before the timed build: an import cut short by the deadline
#: would leave a half-initialised module (Pyomo's) behind for the rest of the process
_MODEL_MODULES = {"tour": "models.mip.tour", "fleet": "models.mip.fleet", "cuts": "models.mip.directed",
                  "flow": "models.mip.directed"}


def prepare_mip(instance: Instance, objective: str, params: MipParams | None = None,
                deadline: Deadline | None = None) -> None:
    """Do early what :func:`solve_mip` would do first: choose the model (its triangle check is O(N^3),
    stopped at ``deadline``) and import its module (Pyomo's, for the directed model, ~1 s). A caller with a
    deadline does this where its time is counted rather than when the MIP starts."""
    objective = parse_objective(objective)
    try:
        with hard_stop(Deadline() if deadline is None else deadline, timed(instance)):
            kind = _model_kind(instance, objective, MipParams() if params is None else params)
    except DeadlineReached:
        return
    importlib.import_module(_MODEL_MODULES[kind])  # never under a timer (see _MODEL_MODULES)


def _build(instance: Instance, objective: str, params: MipParams, kind: str, h: Any, static: float,
           idle_bound: float | None) -> tuple[Any, float]:
    """The MIP model of ``kind`` in HiGHS ``h``, and the static bound raised by what the model knows."""
    if kind == "tour":
        from models.mip.tour import TourModel

        return TourModel(instance, h), static
    if kind == "fleet":
        from models.mip.fleet import FleetModel

        fleet = FleetModel(instance, objective, h, static_bound=static, idle_bound=idle_bound or 0.0)
        return fleet, max(static, fleet.static_bound)
    from models.mip.directed import DirectedModel

    directed = DirectedModel(instance, objective, h, flow=(kind == "flow"), triangle=instance.obeys_triangle(),
                             **dict(params.model_options))
    return directed, max(static, directed.mm.trip)


#: The capacitated model: below this many seconds left, HiGHS' probing (presolve rule 2^15) is switched off. It
#: checks the clock too rarely: on a 30-line sprayer farm with 2 s the solve ended 0.07-0.21 s past the limit
#: ("time limit reached in probing"), 0.13 s before it without probing
PROBING_MIN_SECONDS = 10.0
PROBING_RULE = 1 << 15

#: With distance profiles: the share of the time left for the MIP of the min-d relaxation first (its bound is
#: the instance's, and its model is the strong one: one vehicle class, tour or fleet where d allows)
RELAX_SHARE = 0.5


def _profiles_relaxation(instance: Instance, objective: str, params: MipParams, seed: int, deadline: Deadline,
                         warm_start: Solution | None, bound: float | None) -> tuple[Solution | None, float | None]:
    r"""The MIP of :meth:`Instance.without_profiles` first, on :data:`RELAX_SHARE` of the time: every plan
    costs no more on the min-d relaxation, so its bound bounds the instance (the per-vehicle model of the
    instance has M vehicle classes and a weaker LP), and its plan, with entrances re-chosen for each machine's
    own d (:func:`instances.plans.segments.plan_entrances`), is a start. Returns the better start and bound."""
    from instances.plans.segments import plan_entrances

    relaxed = instance.without_profiles()
    res = solve_mip(relaxed, objective, params, seed=seed, deadline=deadline.sub(RELAX_SHARE),
                    warm_start=warm_start, bound=bound)
    if res.bound is not None and math.isfinite(res.bound):
        bound = res.bound if bound is None else max(bound, res.bound)
    plan = plan_entrances(instance, res.solution)
    if warm_start is None or (plan_value(instance, [list(r) for r in plan.routes], objective)
                              < plan_value(instance, [list(r) for r in warm_start.routes], objective)):
        warm_start = plan
    return warm_start, bound


def solve_mip(instance: Instance, objective: str, params: MipParams | None = None, *, seed: int = 0,
              deadline: Deadline | None = None, warm_start: Solution | None = None, bound: float | None = None,
              idle_bound: float | None = None) -> Result[MipStats]:
    """Solve the EDVRP exactly (or to a bound within the time limit).

    Parameters
    ----------
    instance : Instance
    objective : {"distance", "time", "fuel"}
    params : MipParams, optional
        Solver settings (default :class:`MipParams`).
    seed : int
        HiGHS ``random_seed``.
    deadline : Deadline, optional
        The time limit of the whole call (model building, every round) and the
        interrupt, a clock shared with the caller (its start counts); default
        ``Deadline()``: no limit.
    warm_start : Solution, optional
        A valid plan for ``instance``; the MIP starts from the better of it and
        the constructive plan.
    bound : float, optional
        A lower bound on the optimum proven elsewhere (e.g.
        :func:`models.makespan.bounds.makespan_bound`'s): used like
        :func:`models.bounds.lower_bound` (the larger is a row on the
        objective and the reported bound's floor).
    idle_bound : float, optional
        Fuel on the fleet model: a proven lower bound on the one-route idle
        metres, added as a row on the total idle metres (see ``MipParams.idle_row``,
        which computes it itself).

    Returns
    -------
    Result
        The best plan found, re-scored by the evaluator, with ``stats`` a :class:`MipStats`.
    """
    deadline = Deadline() if deadline is None else deadline
    t0 = deadline.start
    objective = parse_objective(objective)
    params = MipParams() if params is None else params
    if instance.capacitated:
        return _solve_capacitated(instance, objective, params, seed, deadline, warm_start, bound)
    if instance.has_profiles and not params.model_options:
        given = warm_start
        warm_start, bound = _profiles_relaxation(instance, objective, params, seed, deadline, warm_start, bound)
        assert warm_start is not None
        value = evaluate(instance, warm_start).value(objective)
        if bound is not None and value - bound <= max(params.mip_gap or 0.0, 1e-9) * max(1.0, abs(value)):
            # the relaxation's bound meets a plan of the instance: proven without the per-vehicle model
            stats = MipStats(model="directed", subtour="cuts", note=f"{PROFILES_NOTE}; proven by the min-d "
                             "relaxation's bound", cut_rounds=0, lp_cut_rounds=0, cuts=0, columns=0,
                             plan_source="warm_start" if warm_start is given else "relaxation",
                             progress=() if params.record_progress else None, first_plan_s=None,
                             time_limit=deadline.time_limit)
            return Result.of(instance, warm_start, objective, status=Status.OPTIMAL, method="mip",
                             runtime_s=time.perf_counter() - t0, bound=min(bound, value), seed=seed,
                             warm_start_accepted=(warm_start is given) if given is not None else None,
                             stats=stats)
    progress: list[tuple[float, str, float, float | None]] = []

    def event(kind: str, value: float, bound: float | None) -> None:
        progress.append((time.perf_counter() - t0, kind, float(value), bound))

    # the best start: the warm start or the constructive plan, whichever is better
    start_plan: list[list[tuple[int, int]]] | None = None
    start_val, source = math.inf, ""
    if warm_start is not None:
        validate(instance, warm_start)
        start_plan = [list(r) for r in warm_start.routes]
        start_plan += [[] for _ in range(instance.n_machines - len(start_plan))]
        start_val, source = plan_value(instance, start_plan, objective), "warm_start"
        event("start", start_val, None)
    greedy = constructive_plan(instance, objective)
    greedy_val = plan_value(instance, greedy, objective)
    if start_plan is None or greedy_val < start_val - 1e-12 * max(1.0, abs(start_val)):
        start_plan, start_val, source = greedy, greedy_val, "greedy"
        event("greedy", greedy_val, None)

    # Preparing and building poll no deadline: the model kind's triangle check is O(N^3) (minutes at 2000
    # lines), the combinatorial bound solves up to 1023 LPs (timed from models.bounds.TIMED_FROM_LINES lines),
    # Pyomo's construction of the directed model takes seconds at 30 lines with yards. A timer stops them at
    # the deadline, and the start plan is returned.
    kind, static = "unknown", -math.inf
    try:
        with hard_stop(deadline, timed(instance)):
            kind = _model_kind(instance, objective, params)
        if objective == "fuel" and params.idle_row and idle_bound is None and instance.n_lines >= 2 \
                and kind == "fleet":
            return _fuel_with_idle_row(instance, params, warm_start, seed, deadline, bound)
        with hard_stop(deadline, timed(instance)):
            h, lines = configured_highs(params.verbose, params.threads, seed, params.mip_gap,
                                        dict(params.highs_options))
            static = lower_bound(instance, objective)
            if bound is not None and math.isfinite(bound):
                static = max(static, float(bound))
        importlib.import_module(_MODEL_MODULES[kind])  # not under the timer (see _MODEL_MODULES)
        with hard_stop(deadline), _quiet_pyomo():
            model, static = _build(instance, objective, params, kind, h, static, idle_bound)
    except DeadlineReached:
        log.warning("mip: the time limit ran out while preparing or building the %s model; returning the start "
                    "plan", kind)
        stats = MipStats(model="directed" if kind in ("cuts", "flow") else kind,
                         subtour="tour" if kind in ("tour", "fleet") else kind, note="time limit while building",
                         cut_rounds=0, lp_cut_rounds=0, cuts=0, columns=0, plan_source=source,
                         progress=tuple(progress) if params.record_progress else None,
                         first_plan_s=progress[0][0] if params.record_progress and progress else None,
                         time_limit=deadline.time_limit)
        return Result.of(instance, Solution(tuple(tuple(r) for r in start_plan)), objective,
                         status=stopped_status(deadline, Status.TIME_LIMIT), method="mip",
                         runtime_s=time.perf_counter() - t0, bound=static if math.isfinite(static) else None,
                         seed=seed, warm_start_accepted=False if warm_start is not None else None, stats=stats)
    log.debug("%s model built in %.2f s", kind, time.perf_counter() - t0)
    loop = run_cut_loop(h, lines, model, deadline, start_plan, start_val, source, warm_start is not None,
                        event if params.record_progress else None, static)
    status = _finish(loop.status, loop.bound, loop.value, params.mip_gap)
    accepted = None
    if warm_start is not None:
        # HiGHS' verdict on the warm start, or False when the constructive plan beat it (not used)
        accepted = loop.start_accepted if source == "warm_start" else False
    note = model.note
    if not instance.at_depot and params.subtour in ("auto", "tour") and not params.model_options:
        note = f"{YARDS_NOTE}; {note}"
    elif instance.has_profiles and params.subtour in ("auto", "tour") and not params.model_options:
        note = f"{PROFILES_NOTE}; {note}"
    stats = MipStats(model="directed" if kind in ("cuts", "flow") else kind,
                     subtour="tour" if kind in ("tour", "fleet") else kind, note=note,
                     cut_rounds=loop.cut_rounds, lp_cut_rounds=loop.lp_rounds, cuts=loop.n_cuts,
                     columns=model.n_cols, plan_source=loop.source,
                     progress=tuple(progress) if params.record_progress else None,
                     first_plan_s=progress[0][0] if params.record_progress and progress else None,
                     time_limit=deadline.time_limit)
    return Result.of(instance, Solution(tuple(tuple(r) for r in loop.plan)), objective, status=Status(status),
                     method="mip", runtime_s=time.perf_counter() - t0,
                     bound=loop.bound if math.isfinite(loop.bound) else None, seed=seed,
                     warm_start_accepted=accepted, stats=stats)


def _solve_capacitated(instance: Instance, objective: str, params: MipParams, seed: int, deadline: Deadline,
                       warm_start: Solution | None, bound: float | None) -> Result[MipStats]:
    """:func:`solve_mip` on a capacitated instance: the model of :mod:`models.mip.capacitated`, one HiGHS run
    from the better of the warm start (with its stops) and the constructive plan with optimal stops; the
    result is never worse than either."""
    from models.highs import run_mip, set_time_limit, start_accepted
    from models.mip.capacitated import build_capacitated, plan_of_routes

    t0 = deadline.start
    start = plan_of_routes(instance, constructive_plan(instance, objective), objective)
    start_val, source = evaluate(instance, start).value(objective), "greedy"
    if warm_start is not None:
        validate(instance, warm_start)
        warm_val = evaluate(instance, warm_start).value(objective)
        if warm_val <= start_val + 1e-12 * max(1.0, abs(start_val)):
            start, start_val, source = warm_start, warm_val, "warm_start"
    static = lower_bound(instance, objective)
    if bound is not None and math.isfinite(bound):
        static = max(static, float(bound))
    h, lines = configured_highs(params.verbose, params.threads, seed, params.mip_gap, dict(params.highs_options))
    if (deadline.time_limit is not None and deadline.remaining() < PROBING_MIN_SECONDS
            and "presolve_rule_off" not in dict(params.highs_options)):
        h.setOptionValue("presolve_rule_off", PROBING_RULE)  # a short run: a time limit HiGHS keeps
    model = build_capacitated(instance, objective, h, static)
    from models.mip.cutloop import _set_integrality

    _set_integrality(h, model.integer_columns(), True)
    best, best_val, status, db = start, start_val, "time_limit", -math.inf
    accepted: bool | None = None
    if set_time_limit(h, deadline.at, mip=True) and not deadline.interrupted():
        ms, stop, db = run_mip(h, model.start_columns(start), lines)
        if warm_start is not None:
            accepted = start_accepted(lines) if source == "warm_start" else False
        if stop is not None:
            status = stop
        else:
            import highspy

            plan = model.read(np.asarray(h.getSolution().col_value))
            v = evaluate(instance, plan).value(objective)
            if v < best_val - 1e-12 * max(1.0, abs(best_val)):
                best, best_val, source = plan, v, "mip"
            status = "optimal" if ms == highspy.HighsModelStatus.kOptimal else end_status(ms)
    elif deadline.interrupted():
        status = "interrupted"
    bound_val = max(static, db)
    status = _finish(status, bound_val, best_val, params.mip_gap)
    stats = MipStats(model="capacitated", subtour="mtz", note=model.note, cut_rounds=0, lp_cut_rounds=0, cuts=0,
                     columns=model.n_cols, plan_source=source, time_limit=deadline.time_limit)
    return Result.of(instance, best.replace(routes=best.routes), objective, status=Status(status), method="mip",
                     runtime_s=time.perf_counter() - t0, bound=bound_val if math.isfinite(bound_val) else None,
                     seed=seed, warm_start_accepted=accepted, stats=stats)


__all__ = ["solve_mip", "prepare_mip", "MipParams", "MipStats", "SUBTOUR_MODES", "MODEL_OPTIONS"]
