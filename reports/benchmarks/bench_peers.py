r"""Peer benchmark (issue 13): OR-Tools routing, PyVRP 0.14, OGA, the new heuristic and the MIP bound.

In one run, on the same 16 farms -- the 15 paper-size farms of
:func:`reports.benchmarks.bench_mip.farms` (``generate_instance(fields=F,
machines=M, seed=10 F + M)``, F in 1, 2, 3, 4, 6, M in 3, 5, 7) plus the
default farm ``instances/data/default_farm.json`` -- and for each objective:

* ``routing``: :func:`models.routing.solve_routing` with ``time_limit=T``;
* ``pyvrp``: PyVRP 0.14's iterated local search (:func:`solve_pyvrp`, below),
  wall budget T, seed 0;
* ``memetic``: ``heuristics.memetic.solve_memetic(instance, objective,
  rng=0, deadline=Deadline(T))`` when that module exists (it is being
  written in parallel; without it the column is skipped and the report says
  so, so the lead can rerun with ``--methods memetic`` after merging);
* ``oga``: :func:`heuristics.oga.solve_oga` in the paper's configuration
  (200 x 200, seed 0), its own iteration budget: the paper's reference;
* ``mip``: :func:`models.mip.solve_mip` for 60 s, warm-started from the best
  plan of the run, for its lower bound ``Result.bound`` (cached in the CSV).

for T in 1 s and 10 s. One solve at a time, pinned to one core
(``os.sched_setaffinity``, ``--cpu``); every row records wall seconds, CPU
seconds (``time.process_time``, all threads of the process) and
``os.getloadavg()[0]`` after the solve, since the machine is shared. Every
plan is re-scored by the one evaluator (:class:`instances.result.Result` via
``Result.of``); every row keeps its plan (JSON routes) so it can be
re-scored and so the MIP's warm start is the best plan of all rows, also
after a resumed run.

The PyVRP model
---------------
PyVRP solves node-routing problems with clients at locations; the EDVRP's
choice of entrance is modelled as routing does (:mod:`models.routing`):

* **locations and clients**: location 0 is the depot (one ``Depot``); line i
  has two clients, ``2i - 1`` = (i, 0) (entered at entrance 0, left at 1) and
  ``2i`` = (i, 1), each at its own location (client c is routing node c + 1,
  :func:`models.routing.direction_node`). Coordinates are all 0: PyVRP uses
  them only for plotting; everything it optimises comes from the matrices.
* **one of two directions**: each line's pair is a
  ``ClientGroup(required=True)`` (PyVRP 0.14 supports only mutually
  exclusive groups: exactly one member of a required group is visited), and
  its two clients are ``required=False`` (PyVRP forbids required clients in
  a mutually exclusive group). PyVRP's ``ReplaceGroup`` and
  ``RelocateAlternative`` operators flip a line's direction.
* **arcs**: the idle distance of arc u -> v is
  :math:`a_{uv} = d_{i j \bar e f}` (:func:`models.routing.idle_matrix`), so a
  route's arc sum is the evaluator's :math:`s_k`; the work on line j is folded
  into the arcs *entering* its direction nodes (as routing does), where the
  objective depends on the machine. The diagonal is 0; arcs between the two
  directions of one line exist but are never used together.
* **fleet**: one ``VehicleType`` per machine (``num_available=1``), vehicle
  type k = machine k, all starting and ending at the depot; an unused vehicle
  is a machine that stays home. Each type has its own routing *profile*
  (distance and duration matrices) where the machines differ; identical
  matrices share one profile (for distance all machines share one).
* **integers**: PyVRP's matrices are int64. Each quantity is divided by the
  resolution of routing (:func:`models.routing._resolution`: 1 mm, 1 ms,
  1 µL, coarsened by powers of ten only past 1e12 units per plan) and
  rounded; every plan is re-scored in floats by :mod:`instances.evaluate`.
* **distance**: cost = idle distance (``unit_distance_cost=1``; the work is
  the same for every plan and left out).
* **fuel**: per-profile distance matrix
  :math:`a_{uv} c^v_k / v^v_k + l_j c^w_k / v^w_k` (litres), cost 1 per unit.
* **makespan**: PyVRP has no min-max objective. As its users do (and as
  VROOM's maintainers suggest for route balance), the makespan is found by
  *bisection on the shift duration*: every vehicle type gets
  ``shift_duration`` S (a route longer than S is infeasible, penalised as
  time warp during the search), the per-profile duration matrix is
  :math:`a_{uv} / v^v_k + l_j / v^w_k` (seconds; the distance matrix is the
  same matrix with ``unit_distance_cost=0``), and the cost is the total time
  (``unit_duration_cost=1``), the tie breaker among plans that fit the shift.
  The bisection keeps ``hi`` (the makespan of the best plan, re-scored) and
  ``lo`` (first the valid bound :math:`W / \sum_k v^w_k`, total work over
  the fleet's work speed, O(L); then every failed target): it starts from the nearest-neighbour tour split
  exactly over the machines (:func:`models.routing.makespan_start`, the
  start routing gets), tries S = (lo + hi) / 2 from the current best plan
  until PyVRP's first feasible solution (``FirstFeasible``) or the step's
  share of the time left (the time left over the steps still needed to reach
  ``bisection_tol``, plus one); a feasible plan sets ``hi`` to its
  re-scored makespan, a failure sets ``lo`` = S (heuristically: PyVRP did not
  find one, nothing is proven). Once hi - lo <= tol hi, the remaining time
  goes to "squeeze" steps at S = hi (1 - tol). The total wall budget is T,
  as for the other methods; the returned plan is never worse than the start.
* **stopping and seeds**: a stopping criterion that reads one
  :class:`~instances.stopping.Deadline` started before the model is built
  (PyVRP's ``MaxRuntime`` would start its clock only after PyVRP's initial
  local search); ``pyvrp.solve(..., seed=seed)`` for distance and fuel,
  ``seed + step`` for the bisection's steps. Default ``SolveParams``
  (operators, neighbourhood, penalties). Distance and fuel start from PyVRP's
  own random solution improved by its local search (cold, as routing is
  cold); a warm start (optional) becomes PyVRP's initial solution.

What limits the comparison
--------------------------
* The makespan is not PyVRP's objective: each bisection step solves a
  feasibility problem (fit the shift, minimise total time), and a step that
  fails may only have lacked time, so ``lo`` can exceed the optimum and the
  bisection then never tries a shorter shift than ``hi (1 - tol)`` per step.
  With T = 1 s a step gets about 0.1 s.
* Two clients per line double the clients PyVRP's granular neighbourhood
  (50 nearest) ranks; direction changes are group moves, not a DP over
  entrances.
* Integer rounding (1 mm, 1 ms, 1 µL per arc) can make PyVRP prefer a plan
  that is worse in floats by at most (L + M) q / 2; the evaluator decides.

Outputs and commands
--------------------
``reports/bench_peers.csv`` (one row per farm x objective x method x
budget, the source; the run resumes from it, skipping rows already there)
and ``reports/bench_peers.md`` generated from it::

    nice .venv/bin/python -m reports.benchmarks.bench_peers            # the full run
    .venv/bin/python -m reports.benchmarks.bench_peers --report-only   # the markdown from the CSV
    nice .venv/bin/python -m reports.benchmarks.bench_peers --methods memetic   # add the new method

``--farms f1-m3,default``, ``--budgets 1,10``, ``--methods routing,pyvrp,...``
run subsets. The scaling table of issue 13 (time to a first plan and value
after 1, 10, 60 s at 50-500 lines) is :func:`run_scaling`, which takes its
instances from a callable (``--scaling MODULE:FUNCTION``, called as
``f(lines, seed)``): the farm generator has no large-farm option in this
branch, so that run is left to the lead.
"""

from __future__ import annotations

import argparse
import csv
import importlib
import json
import logging
import math
import os
import statistics
import sys
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from instances.construct import best_split, nearest_tour
from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.instance import Instance
from instances.objectives import OBJECTIVES, parse_objective
from instances.result import Result, Status, relative_gap
from instances.solution import Solution
from instances.stopping import Deadline
from instances.validate import validate
from models.routing import (
    BASE_RESOLUTION,
    _resolution,
    direction_node,
    idle_matrix,
    makespan_start,
    node_step,
    work_vector,
)
from reports import REPORTS_DIR, ROOT

log = logging.getLogger(__name__)

CSV_PATH = REPORTS_DIR / "bench_peers.csv"
MD_PATH = REPORTS_DIR / "bench_peers.md"
SCALING_CSV = REPORTS_DIR / "bench_peers_scaling.csv"
DEFAULT_FARM = ROOT / "instances" / "data" / "default_farm.json"
FIELDS = (1, 2, 3, 4, 6)
MACHINES = (3, 5, 7)
BUDGETS = (1.0, 10.0)
#: Methods run per budget, then once per (farm, objective).
BUDGET_METHODS = ("routing", "pyvrp", "memetic")
METHODS = BUDGET_METHODS + ("oga", "mip")
MIP_LIMIT = 60.0
SEED = 0
#: Relative difference under which two values tie.
TIE = 1e-9
COLUMNS = ["farm", "instance", "lines", "machines", "objective", "method", "budget", "value", "distance", "time",
           "fuel", "cpu_s", "wall_s", "load1", "status", "bound", "seed", "note", "code", "plan"]
SCALING_LINES = (50, 100, 200, 500)
SCALING_BUDGETS = (1.0, 10.0, 60.0)


# ----------------------------------------------------------------------------------------------------------------
# PyVRP model
# ----------------------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PyVRPParams:
    """Settings of :func:`solve_pyvrp` (frozen; bad values raise :class:`EdvrpError`).

    Attributes
    ----------
    bisection_tol : float
        Makespan: the bisection stops halving once hi - lo <= tol hi and then
        tries S = hi (1 - tol) until time is up.
    max_iterations : int or None
        An iteration budget (reproducible, for tests and experiments): PyVRP's
        ILS iterations for distance and fuel, per bisection step for the
        makespan. Without a time limit the makespan bisection ends at its
        first failed squeeze step.
    display : bool
        Let PyVRP print its progress (stdout).
    """

    bisection_tol: float = 1e-3
    max_iterations: int | None = None
    display: bool = False

    def __post_init__(self) -> None:
        if isinstance(self.bisection_tol, bool) or not isinstance(self.bisection_tol, (int, float)) or not (
                0 < self.bisection_tol < 1):
            raise EdvrpError(f"bisection_tol: must be a number in (0, 1), got {self.bisection_tol!r}")
        if self.max_iterations is not None and (isinstance(self.max_iterations, bool) or not isinstance(
                self.max_iterations, int) or self.max_iterations < 1):
            raise EdvrpError(f"max_iterations: must be a positive integer or None, got {self.max_iterations!r}")


@dataclass(frozen=True)
class BisectionStep:
    """One makespan bisection step: the shift tried (s), its seconds, whether PyVRP fitted it, the plan's makespan."""

    shift: float
    seconds: float
    feasible: bool
    makespan: float | None


@dataclass(frozen=True)
class PyVRPStats:
    """What a PyVRP run did (``Result.stats`` of :func:`solve_pyvrp`).

    Attributes
    ----------
    iterations : int
        ILS iterations over all PyVRP calls.
    profiles : int
        Routing profiles (distinct per-machine matrices).
    resolution : float
        Units (m, s or L) per integer step of the matrices.
    start : str
        ``pyvrp`` (its own random start, distance and fuel), ``split`` (the
        makespan start), ``warm_start``.
    fallback : bool
        PyVRP returned no feasible plan: the start plan (or the split nearest
        tour) was returned.
    first_plan_s : float or None
        Seconds from the call to the first complete plan (PyVRP's initial
        local search; the start for the makespan).
    steps : tuple of BisectionStep
        Makespan only: the bisection steps in order.
    lower : float or None
        Makespan only: the bisection's final lo (a heuristic lower end, not a bound).
    """

    iterations: int
    profiles: int
    resolution: float
    start: str
    fallback: bool
    first_plan_s: float | None
    steps: tuple[BisectionStep, ...] = ()
    lower: float | None = None


@dataclass
class PyVRPModel:
    """A PyVRP ``ProblemData`` of an instance and what is needed to read its solutions."""

    instance: Instance
    objective: str
    data: Any
    resolution: float
    profiles: int


def _cost_matrices(instance: Instance, objective: str) -> list[np.ndarray]:
    """Per machine, the float matrix PyVRP optimises over routing nodes (see the module docstring)."""
    a = idle_matrix(instance)
    np.fill_diagonal(a, 0.0)
    w = work_vector(instance)[None, :]
    M = instance.n_machines
    if objective == "distance":
        return [a] * M
    if objective == "fuel":
        mats = [a * (instance.idle_fuel[k] / instance.idle_speed[k]) + w * (instance.work_fuel[k]
                                                                          / instance.work_speed[k])
                for k in range(M)]
    else:
        mats = [a / instance.idle_speed[k] + w / instance.work_speed[k] for k in range(M)]
    for m in mats:  # new arrays: the work term must not sit on the (unused) diagonal
        np.fill_diagonal(m, 0.0)
    return mats


def build_pyvrp(instance: Instance, objective: str) -> PyVRPModel:
    """The PyVRP ``ProblemData`` of ``instance`` for ``objective`` (no shift duration yet)."""
    import pyvrp

    objective = parse_objective(objective)
    L, M = instance.n_lines, instance.n_machines
    mats = _cost_matrices(instance, objective)
    if objective == "time":  # as routing: any route's time is at most the sum of the dearest arc into each node
        upper = max(max(float(m.max(axis=0).sum()) for m in mats), 1.0)
    else:
        upper = (L + M) * max(float(m.max()) for m in mats)
    q = _resolution(BASE_RESOLUTION[objective], upper)
    scaled: list[np.ndarray] = []
    profile_of: list[int] = []
    seen: dict[bytes, int] = {}
    for m in mats:
        s = np.rint(m / q).astype(np.int64)
        key = s.tobytes()
        if key not in seen:
            seen[key] = len(scaled)
            scaled.append(s)
        profile_of.append(seen[key])
    n = 2 * L + 1
    locations = [pyvrp.Location(0.0, 0.0, name="depot")] + [
        pyvrp.Location(0.0, 0.0, name=f"{node_step(u)[0]}/{node_step(u)[1]}") for u in range(1, n)]
    clients = [pyvrp.Client(location=u, required=False, group=node_step(u)[0] - 1) for u in range(1, n)]
    groups = [pyvrp.ClientGroup([direction_node(i, 0) - 1, direction_node(i, 1) - 1], required=True, name=str(i))
              for i in range(1, L + 1)]
    time_obj = objective == "time"
    vehicles = [pyvrp.VehicleType(1, profile=profile_of[k], unit_distance_cost=0 if time_obj else 1,
                                  unit_duration_cost=1 if time_obj else 0, name=instance.machines[k].name)
                for k in range(M)]
    zero = [np.zeros((n, n), dtype=np.int64)] * len(scaled)
    data = pyvrp.ProblemData(locations, clients, [pyvrp.Depot(0)], vehicles, scaled,
                             scaled if time_obj else zero, groups)
    return PyVRPModel(instance, objective, data, q, len(scaled))


def with_shift(model: PyVRPModel, shift_s: float) -> Any:
    """The model's data with every vehicle's ``shift_duration`` = ``shift_s`` seconds (floored to integer ticks)."""
    ticks = max(0, int(math.floor(shift_s / model.resolution)))
    return model.data.replace(vehicle_types=[vt.replace(shift_duration=ticks) for vt in model.data.vehicle_types()])


def plan_to_pyvrp(data: Any, plan: Solution) -> Any:
    """An edvrp plan as a ``pyvrp.Solution`` of ``data`` (vehicle type k = machine k; empty routes left out)."""
    import pyvrp

    routes = [pyvrp.Route(data, [direction_node(p, e) - 1 for p, e in r], k)
              for k, r in enumerate(plan.routes) if r]
    return pyvrp.Solution(data, routes)


def pyvrp_to_plan(instance: Instance, solution: Any) -> Solution:
    """A ``pyvrp.Solution`` as an edvrp plan: one route per machine, steps (line, entrance)."""
    routes: list[list[tuple[int, int]]] = [[] for _ in range(instance.n_machines)]
    for route in solution.routes():
        k = route.vehicle_type()
        routes[k].extend(node_step(act.idx + 1) for act in route if act.is_client())
    return Solution(tuple(tuple(r) for r in routes))


class _Until:
    """A PyVRP stopping criterion: the deadline (or an interrupt), an iteration budget, optionally the first feasible.

    PyVRP calls it once per iteration with the best solution's cost
    (INT64_MAX while the best is infeasible).
    """

    def __init__(self, deadline: Deadline, max_iterations: int | None = None, first_feasible: bool = False) -> None:
        self.deadline = deadline
        self.max_iterations = max_iterations
        self.first_feasible = first_feasible
        self.calls = 0

    def __call__(self, best_cost: int) -> bool:
        if self.first_feasible and best_cost < np.iinfo(np.int64).max:
            return True
        self.calls += 1
        if self.max_iterations is not None and self.calls > self.max_iterations:
            return True
        return self.deadline.expired()


class _FirstPlan:
    """ILS callbacks recording when PyVRP's search started (its initial solution exists from then on)."""

    def __init__(self) -> None:
        self.at: float | None = None

    def on_start(self, ils: Any) -> None:
        self.at = time.perf_counter()

    def on_end(self, result: Any) -> None:
        pass

    def on_iteration(self, *args: Any) -> None:
        pass

    def on_restart(self, best: Any) -> None:
        pass

    def on_best(self, best: Any) -> None:
        pass


def _run(data: Any, stop: _Until, seed: int, display: bool, initial: Any = None,
         watch: _FirstPlan | None = None) -> Any:
    import pyvrp

    params = pyvrp.SolveParams()
    if watch is not None:
        params = pyvrp.SolveParams(ils=pyvrp.IteratedLocalSearchParams(callbacks=watch))
    return pyvrp.solve(data, stop, seed=seed, collect_stats=False, display=display, params=params,
                       initial_solution=initial)


def _makespan(instance: Instance, plan: Solution) -> float:
    return evaluate(instance, plan, check=False).makespan


def _bisect(model: PyVRPModel, start: Solution, deadline: Deadline, seed: int,
            params: PyVRPParams) -> tuple[Solution, list[BisectionStep], float, int]:
    """Bisection on the shift duration (module docstring); returns the best plan, the steps, lo, iterations."""
    from pyvrp.exceptions import PenaltyBoundWarning

    instance = model.instance
    tol = params.bisection_tol
    best = start
    hi = _makespan(instance, best)
    # total work over the fleet's work speed: a valid bound in O(L) (models.bounds.direct_bound also
    # takes the round-trip term, whose Floyd-Warshall costs seconds at 500 lines; equal on the 16 farms)
    lo = min(float(instance.line_length.sum() / instance.work_speed.sum()), hi)
    steps: list[BisectionStep] = []
    iterations = 0
    while not deadline.expired():
        gap = hi - lo
        squeeze = gap <= tol * hi
        left = deadline.remaining()
        if squeeze:
            target, share = hi * (1 - tol), left
        else:
            target = lo + gap / 2
            needed = max(1, math.ceil(math.log2(gap / (tol * hi))))
            share = left / (needed + 1)
        if target / model.resolution < 1:
            break
        data = with_shift(model, target)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            # a shift under the optimum has no feasible plan: PyVRP's penalties then hit their cap and it warns
            warnings.simplefilter("ignore", PenaltyBoundWarning)
            stop = _Until(Deadline(None if math.isinf(share) else share), params.max_iterations, True)
            res = _run(data, stop, seed + len(steps), params.display, plan_to_pyvrp(data, best))
        iterations += res.num_iterations
        feasible = bool(res.best.is_feasible())
        value = None
        if feasible:
            plan = pyvrp_to_plan(instance, res.best)
            value = _makespan(instance, plan)
            if value < hi:
                best, hi = plan, value
            else:  # fitted the shift in PyVRP's integers only: no progress in floats
                feasible = False
        if not feasible:
            lo = max(lo, target)
        steps.append(BisectionStep(float(target), time.perf_counter() - t0, feasible, value))
        if squeeze and not feasible and deadline.time_limit is None:
            break  # an iteration budget alone: the squeeze failed once, stop
    return best, steps, lo, iterations


def solve_pyvrp(instance: Instance, objective: str, params: PyVRPParams | None = None, *,
                time_limit: float | None = 10.0, seed: int = 0, deadline: Deadline | None = None,
                warm_start: Solution | None = None) -> Result:
    """Solve with PyVRP 0.14's iterated local search (the model of the module docstring).

    Parameters
    ----------
    instance, objective
        The problem and one of distance, time, fuel.
    params : PyVRPParams, optional
    time_limit : float or None
        Wall seconds for the whole call, model build included (ignored when
        ``deadline`` is given). PyVRP's ILS never stops on its own: give a
        time limit, ``params.max_iterations`` or both.
    seed : int
        PyVRP's random seed (the makespan's step i uses ``seed + i``).
    deadline : Deadline, optional
        A clock shared with the caller; an interrupt stops PyVRP at its next iteration.
    warm_start : Solution, optional
        A valid plan: PyVRP's initial solution (distance, fuel), or the
        bisection's start when better than the split start (makespan). The
        result is never worse than it.

    Returns
    -------
    Result
        Status ``feasible`` (``interrupted`` after an interrupt); ``stats`` a :class:`PyVRPStats`.
    """
    params = PyVRPParams() if params is None else params
    deadline = Deadline(time_limit) if deadline is None else deadline
    if deadline.time_limit is None and params.max_iterations is None:
        raise EdvrpError("time_limit: PyVRP's iterated local search never stops on its own; "
                         "give seconds or PyVRPParams.max_iterations")
    t0 = deadline.start
    objective = parse_objective(objective)
    start_plan, start_kind = None, "pyvrp"
    if warm_start is not None:
        validate(instance, warm_start)
        start_plan, start_kind = warm_start, "warm_start"
    model = build_pyvrp(instance, objective)
    steps: list[BisectionStep] = []
    lower = None
    fallback = False
    if objective == "time":
        split = makespan_start(instance)
        if start_plan is None or _makespan(instance, split) < _makespan(instance, start_plan):
            start_plan, start_kind = split, "split"
        first_plan_s = time.perf_counter() - t0
        plan, steps, lower, iterations = _bisect(model, start_plan, deadline, seed, params)
    else:
        watch = _FirstPlan()
        init = None if start_plan is None else plan_to_pyvrp(model.data, start_plan)
        res = _run(model.data, _Until(deadline, params.max_iterations), seed, params.display, init, watch)
        iterations = res.num_iterations
        first_plan_s = None if watch.at is None else watch.at - t0
        if res.best.is_feasible():
            plan = pyvrp_to_plan(instance, res.best)
        else:
            fallback = True
            plan = start_plan or Solution(tuple(tuple(r) for r in best_split(instance, nearest_tour(instance),
                                                                               objective)[0]))
        if start_plan is not None and (evaluate(instance, plan).value(objective)
                                       > evaluate(instance, start_plan).value(objective)):
            plan = start_plan
    status = Status.INTERRUPTED if deadline.interrupted() else Status.FEASIBLE
    stats = PyVRPStats(iterations, model.profiles, model.resolution, start_kind, fallback, first_plan_s,
                       tuple(steps), lower)
    return Result.of(instance, plan, objective, status=status, method="pyvrp", runtime_s=time.perf_counter() - t0,
                     seed=seed, warm_start_accepted=None if warm_start is None else start_kind == "warm_start",
                     stats=stats)


# ----------------------------------------------------------------------------------------------------------------
# The benchmark
# ----------------------------------------------------------------------------------------------------------------

def farm_ids() -> list[str]:
    """The 16 farm ids: ``f{F}-m{M}`` for the paper grid, then ``default``."""
    return [f"f{f}-m{m}" for f in FIELDS for m in MACHINES] + ["default"]


def load_farm(farm: str) -> Instance:
    """The instance of a farm id (:func:`farm_ids`)."""
    from instances.generator import PUBLIC_SIDE, generate_instance
    from instances.io import load_instance

    if farm == "default":
        return load_instance(DEFAULT_FARM)
    try:
        f, m = (int(x[1:]) for x in farm.split("-"))
    except ValueError:
        raise EdvrpError(f"farm: {farm!r} is not one of {', '.join(farm_ids())}") from None
    if f not in FIELDS or m not in MACHINES:
        raise EdvrpError(f"farm: {farm!r} is not one of {', '.join(farm_ids())}")
    return generate_instance(fields=f, machines=m, seed=10 * f + m, sides=PUBLIC_SIDE)


def memetic_solver() -> Callable[..., Result] | None:
    """``heuristics.memetic.solve_memetic`` when that module exists, else None."""
    try:
        mod = importlib.import_module("heuristics.memetic")
    except ModuleNotFoundError as exc:
        if exc.name in ("heuristics.memetic",):
            return None
        raise
    return getattr(mod, "solve_memetic", None)


def _plan_json(sol: Solution) -> str:
    return json.dumps([[list(s) for s in r] for r in sol.routes], separators=(",", ":"))


def plan_of(row: dict) -> Solution:
    """The plan stored in a CSV row."""
    return Solution(tuple(tuple(tuple(s) for s in r) for r in json.loads(row["plan"])))


def _num(x: str) -> float | None:
    return None if x in ("", None, "None") else float(x)


def read_rows(path: Path = CSV_PATH) -> list[dict]:
    """The CSV rows with numbers parsed (empty cells -> None)."""
    from reports.campaign.tables import read_typed_rows

    return read_typed_rows(path, ints=("lines", "machines", "seed"),
                           floats=("budget", "value", "distance", "time", "fuel", "cpu_s", "wall_s", "load1",
                                   "bound"))


def append_row(path: Path, row: dict) -> None:
    """Append one row (:func:`reports.campaign.tables.append_row` with this benchmark's columns)."""
    from reports.campaign.tables import append_row as append

    append(path, row, COLUMNS)


def _key(farm: str, objective: str, method: str, budget: float | None) -> tuple:
    return (farm, objective, method, None if budget is None else float(budget))


def row_key(row: dict) -> tuple:
    return _key(row["farm"], row["objective"], row["method"], row["budget"])


def _measure(fn: Callable[..., Result], *args: Any, **kwargs: Any) -> tuple[Result, float, float, float]:
    """Run ``fn(*args, **kwargs)``: its result, CPU seconds, wall seconds and the 1-min load after it."""
    c0, w0 = time.process_time(), time.perf_counter()
    res = fn(*args, **kwargs)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    return res, cpu, wall, os.getloadavg()[0]


def _row(farm: str, inst: Instance, obj: str, method: str, budget: float | None, res: Result, cpu: float,
         wall: float, load: float, note: str = "") -> dict:
    from reports.campaign.provenance import code_version

    values = evaluate(inst, res.solution).values  # re-scored here too: a row never holds a solver's own number
    return {"farm": farm, "instance": inst.name, "lines": inst.n_lines, "machines": inst.n_machines,
            "objective": obj, "method": method, "budget": budget, "value": values[obj], **values,
            "cpu_s": round(cpu, 4), "wall_s": round(wall, 4), "load1": round(load, 2), "status": res.status.value,
            "bound": res.bound if method == "mip" else None, "seed": res.seed, "note": note, "code": code_version(),
            "plan": _plan_json(res.solution)}


def solver(method: str, memetic: Callable[..., Result] | None = None) -> Callable[[Instance, str, float], Result]:
    """The solve of one method at budget T (seconds): ``f(instance, objective, T) -> Result``."""
    if method == "routing":
        from models.routing import solve_routing

        return lambda inst, obj, t: solve_routing(inst, obj, time_limit=t)
    if method == "pyvrp":
        return lambda inst, obj, t: solve_pyvrp(inst, obj, time_limit=t, seed=SEED)
    if method == "memetic":
        if memetic is None:
            raise EdvrpError("memetic: heuristics.memetic is not there yet")
        from heuristics.params import MemeticParams

        # the wall budget alone stops it (its default iteration budget would end some runs early)
        return lambda inst, obj, t: memetic(inst, obj, MemeticParams(iterations=None), rng=SEED, deadline=Deadline(t))
    if method == "oga":
        from heuristics.oga import solve_oga

        return lambda inst, obj, t: solve_oga(inst, obj, rng=SEED)
    raise EdvrpError(f"method: {method!r} is not one of {', '.join(METHODS)}")


def pin_cpu(cpu: int | None) -> set[int] | None:
    """Pin this process to one core (``cpu``, default the first allowed) and return the new affinity.

    ``cpu < 0`` leaves the affinity alone (e.g. under ``taskset -c 0``).
    """
    if not hasattr(os, "sched_setaffinity"):
        return None
    allowed = sorted(os.sched_getaffinity(0))
    if cpu is not None and cpu < 0:
        return set(allowed)
    target = allowed[0] if cpu is None else cpu
    os.sched_setaffinity(0, {target})
    return os.sched_getaffinity(0)


def _warm_up(methods: Sequence[str], memetic: Callable[..., Result] | None) -> None:
    """Import and compile every method once on a tiny farm, so no row pays for it."""
    from instances.generator import generate_instance

    tiny = generate_instance(lines=6, machines=2, seed=0)
    if "memetic" in methods and memetic is not None:
        from heuristics.memetic import compile_kernels

        compile_kernels()  # loaded (or compiled) untimed: a 0.2 s warm-up run alone may not finish loading them
    for m in methods:
        if m == "mip" or (m == "memetic" and memetic is None):
            continue
        for obj in ("distance", "time"):
            solver(m, memetic)(tiny, obj, 0.2)


def run(farms: Sequence[str], budgets: Sequence[float], methods: Sequence[str], path: Path = CSV_PATH,
        mip_limit: float = MIP_LIMIT, objectives: Sequence[str] = OBJECTIVES,
        progress: Callable[[str], None] | None = None, warm_up: bool = True) -> list[str]:
    """Run the benchmark, appending one CSV row per solve and skipping rows already in ``path``.

    Per farm and objective: for each budget routing, PyVRP and the new
    heuristic; then OGA; then the MIP warm-started from the best plan of all
    rows so far. ``warm_up`` first runs every method on a tiny farm, so that
    no row pays for imports or numba compilation.

    Returns the notes for the report (e.g. a method that could not run).
    """
    notes = []
    memetic = memetic_solver() if "memetic" in methods else None
    if "memetic" in methods and memetic is None:
        notes.append("memetic: `heuristics.memetic` is not in this branch yet; its column was skipped "
                     "(rerun with `--methods memetic` after merging it)")
        methods = [m for m in methods if m != "memetic"]
    rows = read_rows(path)
    done = {row_key(r) for r in rows}
    if warm_up:
        _warm_up([m for m in methods if _needs_run(m, farms, budgets, objectives, done)], memetic)
    say = progress or (lambda s: None)
    t_start = time.perf_counter()
    for i, farm in enumerate(farms, start=1):
        inst = load_farm(farm)
        for obj in objectives:
            say(f"[{i}/{len(farms)}] {farm} ({inst.n_lines} lines, {inst.n_machines} machines) {obj}  "
                f"elapsed {time.perf_counter() - t_start:.0f} s  load {os.getloadavg()[0]:.2f}")
            for t in budgets:
                for m in BUDGET_METHODS:
                    if m not in methods or _key(farm, obj, m, t) in done:
                        continue
                    res, cpu, wall, load = _measure(solver(m, memetic), inst, obj, t)
                    row = _row(farm, inst, obj, m, t, res, cpu, wall, load)
                    append_row(path, row)
                    rows.append(read_back(row))
                    say(f"    {m:8s} {t:g} s: {res.value:.4f} ({res.status.value}, cpu {cpu:.2f} s)")
            if "oga" in methods and _key(farm, obj, "oga", None) not in done:
                res, cpu, wall, load = _measure(solver("oga"), inst, obj, 0.0)
                row = _row(farm, inst, obj, "oga", None, res, cpu, wall, load)
                append_row(path, row)
                rows.append(read_back(row))
                say(f"    oga        : {res.value:.4f} (cpu {cpu:.2f} s)")
            if "mip" in methods and mip_limit > 0 and _key(farm, obj, "mip", mip_limit) not in done:
                res, cpu, wall, load, src = _mip(inst, farm, obj, rows, mip_limit)
                row = _row(farm, inst, obj, "mip", mip_limit, res, cpu, wall, load, note=f"warm start: {src}")
                append_row(path, row)
                rows.append(read_back(row))
                say(f"    mip {mip_limit:g} s: bound {res.bound} value {res.value:.4f} ({res.status.value})")
    return notes


def _needs_run(method: str, farms, budgets, objectives, done) -> bool:
    if method in BUDGET_METHODS:
        return any(_key(f, o, method, t) not in done for f in farms for o in objectives for t in budgets)
    return any(_key(f, o, method, None) not in done for f in farms for o in objectives)


def read_back(row: dict) -> dict:
    """A freshly written row as :func:`read_rows` would give it."""
    out = dict(row)
    for k in ("budget", "value", "distance", "time", "fuel", "cpu_s", "wall_s", "load1", "bound"):
        out[k] = None if out.get(k) is None else float(out[k])
    return out


def _mip(inst: Instance, farm: str, obj: str, rows: list[dict], limit: float):
    """The MIP warm-started from the best plan in ``rows`` for (farm, objective)."""
    from models.mip import solve_mip

    mine = [r for r in rows if r["farm"] == farm and r["objective"] == obj and r.get("plan")]
    start, src = None, "none"
    if mine:
        best = min(mine, key=lambda r: r["value"])
        start = plan_of(best)
        src = best["method"] + ("" if best["budget"] is None else f"@{best['budget']:g}s")
    res, cpu, wall, load = _measure(solve_mip, inst, obj, time_limit=limit, warm_start=start)
    return res, cpu, wall, load, src


# ----------------------------------------------------------------------------------------------------------------
# The report
# ----------------------------------------------------------------------------------------------------------------

def _mean(xs: Iterable[float]) -> float | None:
    xs = list(xs)
    return statistics.fmean(xs) if xs else None


def _median(xs: Iterable[float]) -> float | None:
    xs = list(xs)
    return statistics.median(xs) if xs else None


def best_known(rows: list[dict]) -> dict[tuple[str, str], float]:
    """Best value per (farm, objective) over every plan of every method and budget."""
    best: dict[tuple[str, str], float] = {}
    for r in rows:
        k = (r["farm"], r["objective"])
        if r["value"] is not None:
            best[k] = min(best.get(k, math.inf), r["value"])
    return best


def _compare(a: float, b: float) -> int:
    """-1 when a is better than b (lower), 0 for a tie, 1 when worse."""
    if abs(a - b) <= TIE * max(abs(a), abs(b), 1.0):
        return 0
    return -1 if a < b else 1


def _wtl(pairs: list[tuple[float, float]]) -> str:
    c = [_compare(a, b) for a, b in pairs]
    return f"{c.count(-1)}/{c.count(0)}/{c.count(1)}" if c else ""


def summary_rows(rows: list[dict]) -> list[dict]:
    """Per objective, budget and method: mean value/best, wins/ties/losses vs routing and PyVRP, gap to the bound."""
    best = best_known(rows)
    by = {row_key(r): r for r in rows}
    bound = {(r["farm"], r["objective"]): r["bound"] for r in rows if r["method"] == "mip" and r["bound"] is not None}
    budgets = sorted({r["budget"] for r in rows if r["method"] in BUDGET_METHODS})
    methods = [m for m in BUDGET_METHODS + ("oga",) if any(r["method"] == m for r in rows)]
    farms = sorted({r["farm"] for r in rows}, key=_farm_order)
    out = []
    for obj in OBJECTIVES:
        for t in budgets:
            for m in methods:
                mine = {f: by.get(_key(f, obj, m, None if m == "oga" else t)) for f in farms}
                mine = {f: r for f, r in mine.items() if r is not None}
                if not mine:
                    continue
                d: dict[str, Any] = {"objective": obj, "budget": f"{t:g} s", "method": m, "farms": len(mine)}
                ratios = [r["value"] / best[(f, obj)] for f, r in mine.items() if best[(f, obj)] > 0]
                d["ratio"] = _mean(ratios)
                d["worst"] = max(ratios) if ratios else None
                for ref in ("routing", "pyvrp"):
                    if ref == m:
                        d[f"vs_{ref}"] = "-"
                        continue
                    pairs = [(r["value"], by[_key(f, obj, ref, t)]["value"]) for f, r in mine.items()
                             if _key(f, obj, ref, t) in by]
                    d[f"vs_{ref}"] = _wtl(pairs)
                gaps = [relative_gap(r["value"], bound[(f, obj)]) for f, r in mine.items() if (f, obj) in bound]
                d["gap"] = _mean(g for g in gaps if g is not None)
                d["n_bound"] = len(gaps)
                d["cpu"] = _median(r["cpu_s"] for r in mine.values())
                d["wall"] = _median(r["wall_s"] for r in mine.values())
                d["load"] = _median(r["load1"] for r in mine.values())
                out.append(d)
    return out


def _farm_order(farm: str) -> tuple:
    ids = farm_ids()
    return (ids.index(farm), farm) if farm in ids else (len(ids), farm)


def detail_rows(rows: list[dict]) -> tuple[list[dict], list[str]]:
    """Per farm and objective: every method@budget's value / best-known, the best value and the MIP bound."""
    best = best_known(rows)
    by = {row_key(r): r for r in rows}
    budgets = sorted({r["budget"] for r in rows if r["method"] in BUDGET_METHODS})
    cols = [f"{m}@{t:g}" for t in budgets for m in BUDGET_METHODS
            if any(r["method"] == m and r["budget"] == t for r in rows)]
    if any(r["method"] == "oga" for r in rows):
        cols.append("oga")
    out = []
    for f in sorted({r["farm"] for r in rows}, key=_farm_order):
        for obj in OBJECTIVES:
            if (f, obj) not in best:
                continue
            any_row = next(r for r in rows if r["farm"] == f and r["objective"] == obj)
            d: dict[str, Any] = {"farm": f, "lines": any_row["lines"], "machines": any_row["machines"],
                                 "objective": obj, "best": best[(f, obj)]}
            for c in cols:
                m, _, t = c.partition("@")
                r = by.get(_key(f, obj, m, float(t) if t else None))
                d[c] = None if r is None or best[(f, obj)] <= 0 else r["value"] / best[(f, obj)]
            mip = next((r for r in rows if r["farm"] == f and r["objective"] == obj and r["method"] == "mip"), None)
            d["bound"] = None if mip is None else mip["bound"]
            d["mip_status"] = None if mip is None else mip["status"]
            d["gap"] = None if mip is None else relative_gap(best[(f, obj)], mip["bound"])
            out.append(d)
    return out, cols


def commands(rows: list[dict], csv_path: Path, md_path: Path) -> list[str]:
    """The command lines that reproduce the CSV and the report."""
    farms = sorted({r["farm"] for r in rows}, key=_farm_order)
    budgets = sorted({r["budget"] for r in rows if r["method"] in BUDGET_METHODS})
    methods = [m for m in METHODS if any(r["method"] == m for r in rows)]
    mips = sorted({r["budget"] for r in rows if r["method"] == "mip"})
    opts = []
    if farms != farm_ids():
        opts.append(f"--farms {','.join(farms)}")
    if budgets != list(BUDGETS):
        opts.append(f"--budgets {','.join(f'{t:g}' for t in budgets)}")
    if methods != [m for m in METHODS if m != "memetic"] and methods != list(METHODS):
        opts.append(f"--methods {','.join(methods)}")
    if mips and mips != [MIP_LIMIT]:
        opts.append(f"--mip-limit {mips[0]:g}")
    paths = []
    if csv_path.resolve() != CSV_PATH:
        paths.append(f"--csv {csv_path}")
    if md_path.resolve() != MD_PATH:
        paths.append(f"--md {md_path}")
    base = ".venv/bin/python -m reports.benchmarks.bench_peers"
    tail = " ".join(paths)
    return [f"nice {base} {' '.join(opts + paths)}".rstrip(), f"{base} --report-only {tail}".rstrip()]


def _shown(path: Path) -> str:
    """``path`` relative to the repository when inside it."""
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def markdown(rows: list[dict], notes: Sequence[str] = (), csv_path: Path = CSV_PATH, md_path: Path = MD_PATH,
             scaling: list[dict] | None = None) -> str:
    """The report generated from the CSV rows."""
    from reports.campaign.tables import markdown_table

    summary = summary_rows(rows)
    detail, cols = detail_rows(rows)
    cmds = commands(rows, csv_path, md_path)
    loads = [r["load1"] for r in rows if r["load1"] is not None]
    budget_rows = [r for r in rows if r["method"] in BUDGET_METHODS]
    cpu_share = _median(r["cpu_s"] / r["wall_s"] for r in budget_rows if r["wall_s"])
    codes = sorted({r["code"] for r in rows if r.get("code")})
    missing_memetic = not any(r["method"] == "memetic" for r in rows)
    notes = list(notes)
    if missing_memetic and not any(n.startswith("memetic") for n in notes):
        notes.append("memetic: no rows yet (`heuristics.memetic` was not in the branch of this run); "
                     "rerun with `--methods memetic` after merging it, the other rows are kept")
    bounds = [r for r in rows if r["method"] == "mip"]
    n_opt = {o: sum(1 for r in bounds if r["objective"] == o and r["status"] == "optimal") for o in OBJECTIVES}
    n_mip = {o: sum(1 for r in bounds if r["objective"] == o) for o in OBJECTIVES}
    mip_line = ", ".join(f"{o} {n_opt[o]}/{n_mip[o]}" for o in OBJECTIVES if n_mip[o])
    text = [
        "# Peer benchmark: routing, PyVRP, OGA, the new heuristic and the MIP bound", "",
        f"Generated by `reports/benchmarks/bench_peers.py` from `{_shown(csv_path)}` ({len(rows)} rows, "
        f"{len({r['farm'] for r in rows})} farms; code {', '.join(codes) or 'unknown'}). Reproduce with:", "",
        "```", *cmds, "```", "",
        "Farms: the 15 paper-size farms `generate_instance(fields=F, machines=M, seed=10F+M)` (F in 1, 2, 3, 4, 6; "
        "M in 3, 5, 7; farm id `fF-mM`) and the default farm `instances/data/default_farm.json` (`default`). "
        "Per farm, objective and budget T: OR-Tools routing (`solve_routing(inst, obj, time_limit=T)`), PyVRP 0.14's "
        "ILS (`solve_pyvrp`, seed 0; the model and its limits are in the module docstring and below) and the new "
        "heuristic (`heuristics.memetic.solve_memetic`, seed 0, `Deadline(T)`); OGA once in the paper's "
        "configuration (200 x 200, seed 0; its own budget, shown at every T); the MIP (HiGHS, 1 thread, 60 s) "
        "warm-started from the best plan of the run, for its bound only. Every value is re-scored by "
        "`instances.evaluate`.", "",
        "**best** is the best plan of all methods and budgets (the MIP's plan included); value/best >= 1. "
        "**W/T/L** counts farms where the method is better / equal (relative 1e-9) / worse than routing or PyVRP "
        "at the same budget. **gap** is the mean of (value - bound) / value over farms with a MIP bound "
        f"(proven optimal by the MIP: {mip_line or 'none'}).", "",
        f"Timing: one solve at a time, pinned to one core; the machine has 2 cores shared with other jobs. "
        f"1-minute load after each solve: median {_median(loads) or 0:.2f}, min {min(loads, default=0):.2f}, "
        f"max {max(loads, default=0):.2f}; routing/PyVRP/memetic rows got a median "
        f"{100 * (cpu_share or 0):.0f} % of one core (CPU s / wall s), so their wall budget bought less search "
        "than on an idle core.", "",
    ]
    if notes:
        text += ["Notes:", ""] + [f"- {n}" for n in notes] + [""]
    text += ["## Summary", "",
             markdown_table(summary, ["objective", "budget", "method", "farms", ("ratio", "mean value/best"),
                                      ("worst", "max value/best"), ("vs_routing", "W/T/L vs routing"),
                                      ("vs_pyvrp", "W/T/L vs PyVRP"), ("gap", "mean gap to bound"),
                                      ("n_bound", "farms with bound"), ("cpu", "median CPU s"),
                                      ("wall", "median wall s"), ("load", "median load")],
                            floatfmt={"ratio": ".4f", "worst": ".4f", "gap": ".2%", "cpu": ".2f", "wall": ".2f",
                                      "load": ".2f"}, missing="-"),
             "## Per farm (value / best)", "",
             markdown_table(detail, ["farm", "lines", "machines", "objective", ("best", "best value"), *cols,
                                     ("bound", "MIP bound"), ("gap", "best vs bound"), ("mip_status", "MIP")],
                            floatfmt={"best": ".2f", "bound": ".2f", "gap": ".2%", **{c: ".4f" for c in cols}},
                            missing="-"),
             "## What limits PyVRP here", "",
             "- Makespan is not an objective PyVRP has: it is a bisection on the vehicles' shift duration, each "
             "step a feasibility search (fit the shift, minimise the total time) that ends at PyVRP's first "
             "feasible plan or at its share of the budget; a failed step raises the lower end heuristically, so "
             "later steps never try below it except by a 0.1 % squeeze. At 1 s a step gets roughly 0.1 s.",
             "- A line is two optional clients in a required mutually exclusive group; PyVRP flips directions "
             "with its group operators (ReplaceGroup, RelocateAlternative), not by an exact pass over the "
             "entrances, and its granular neighbourhood (50 nearest) ranks 2L clients.",
             "- Integer matrices (1 mm, 1 ms, 1 µL per arc, as routing): PyVRP may prefer a plan that is "
             "worse in floats by at most (L + M) q / 2; the evaluator decides every value.",
             "- Fuel and makespan give every machine its own routing profile (its own matrices), the "
             "heterogeneous fleet PyVRP supports natively; the per-profile work term sits on the arcs into a "
             "line, as in routing.", ""]
    if scaling:
        text += ["## Scaling", "", scaling_markdown(scaling)]
    return "\n".join(text)


# ----------------------------------------------------------------------------------------------------------------
# Scaling (issue 13 item 5): instances from a callable
# ----------------------------------------------------------------------------------------------------------------

SCALING_COLUMNS = ["lines", "machines", "instance", "objective", "method", "budget", "value", "first_plan_s",
                   "cpu_s", "wall_s", "load1", "status"]


def _first_plan_s(res: Result) -> float | None:
    return getattr(res.stats, "first_plan_s", None)


def run_scaling(make: Callable[[int, int], Instance], lines: Sequence[int] = SCALING_LINES,
                budgets: Sequence[float] = SCALING_BUDGETS, methods: Sequence[str] = ("routing", "pyvrp"),
                objectives: Sequence[str] = OBJECTIVES, path: Path = SCALING_CSV, seed: int = 0,
                progress: Callable[[str], None] | None = None) -> list[dict]:
    """The scaling table: per line count, objective, method and budget, the value and the time to a first plan.

    Parameters
    ----------
    make : callable
        ``make(lines, seed) -> Instance``, e.g. a large-farm generator (the
        lead plugs it in; this branch has none).
    lines, budgets, methods, objectives
        The grid; ``methods`` from routing, pyvrp, memetic.
    path : Path
        CSV the rows are appended to (rows already there are skipped).

    Returns
    -------
    list of dict
        All rows of ``path``.
    """
    from models.routing import RoutingParams, solve_routing

    memetic = memetic_solver() if "memetic" in methods else None
    done = {(int(r["lines"]), r["objective"], r["method"], float(r["budget"])) for r in _read_scaling(path)}
    _warm_up([m for m in methods if m == "memetic"], memetic)  # its kernels load untimed
    say = progress or (lambda s: None)
    for n in lines:
        inst = make(n, seed)
        for obj in objectives:
            for t in budgets:
                for m in methods:
                    if (inst.n_lines, obj, m, float(t)) in done:
                        continue
                    if m == "memetic" and memetic is None:
                        continue
                    if m == "routing":  # progress recorded for the time to the first plan
                        res, cpu, wall, load = _measure(solve_routing, inst, obj, RoutingParams(record_progress=True),
                                                        time_limit=t)
                    else:
                        res, cpu, wall, load = _measure(solver(m, memetic), inst, obj, t)
                    fp = _first_plan_s(res)
                    append_csv(path, SCALING_COLUMNS, {
                        "lines": inst.n_lines, "machines": inst.n_machines, "instance": inst.name, "objective": obj,
                        "method": m, "budget": t, "value": res.value, "first_plan_s": fp, "cpu_s": round(cpu, 4),
                        "wall_s": round(wall, 4), "load1": round(load, 2), "status": res.status.value})
                    say(f"scaling {inst.n_lines} lines {obj} {m} {t:g} s: {res.value:.4f}")
    return _read_scaling(path)


def append_csv(path: Path, columns: Sequence[str], row: dict) -> None:
    from reports.campaign.tables import append_row as append

    append(path, row, columns)


def _read_scaling(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k in ("lines", "machines"):
            r[k] = int(r[k])
        for k in ("budget", "value", "first_plan_s", "cpu_s", "wall_s", "load1"):
            r[k] = _num(r[k])
    return rows


def scaling_markdown(rows: list[dict]) -> str:
    """One line per (lines, objective, method): time to the first plan and the value after each budget."""
    from reports.campaign.tables import markdown_table

    budgets = sorted({r["budget"] for r in rows})
    groups: dict[tuple, dict] = {}
    for r in rows:
        g = groups.setdefault((r["lines"], r["objective"], r["method"]),
                              {"lines": r["lines"], "machines": r["machines"], "objective": r["objective"],
                               "method": r["method"], "first": []})
        g[f"v{r['budget']:g}"] = r["value"]
        if r["first_plan_s"] is not None:
            g["first"].append(r["first_plan_s"])
    out = []
    for k in sorted(groups, key=lambda k: (k[0], OBJECTIVES.index(k[1]), k[2])):
        g = groups[k]
        g["first"] = min(g["first"]) if g["first"] else None
        out.append(g)
    cols = ["lines", "machines", "objective", "method", ("first", "first plan s")] + [
        (f"v{t:g}", f"value after {t:g} s") for t in budgets]
    return markdown_table(out, cols, floatfmt={"first": ".3f", **{f"v{t:g}": ".2f" for t in budgets}}, missing="-")


def _callable(spec: str) -> Callable[[int, int], Instance]:
    mod, _, name = spec.partition(":")
    if not name:
        raise EdvrpError(f"--scaling: give MODULE:FUNCTION, got {spec!r}")
    return getattr(importlib.import_module(mod), name)


# ----------------------------------------------------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------------------------------------------------

def _list(text: str) -> list[str]:
    return [x.strip() for x in text.split(",") if x.strip()]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--farms", default=",".join(farm_ids()), help="farm ids (f1-m3 .. f6-m7, default)")
    p.add_argument("--budgets", default=",".join(f"{t:g}" for t in BUDGETS), help="wall seconds per solve")
    p.add_argument("--methods", default=",".join(METHODS), help=f"subset of {','.join(METHODS)}")
    p.add_argument("--objectives", default=",".join(OBJECTIVES))
    p.add_argument("--mip-limit", type=float, default=MIP_LIMIT, help="MIP seconds for the bound (0: none)")
    p.add_argument("--cpu", type=int, default=None,
                   help="core to pin to (default: the first allowed one; -1: leave the affinity alone)")
    p.add_argument("--csv", type=Path, default=CSV_PATH)
    p.add_argument("--md", type=Path, default=MD_PATH)
    p.add_argument("--report-only", action="store_true", help="only regenerate the markdown from the CSV")
    p.add_argument("--scaling", metavar="MODULE:FUNCTION", default=None,
                   help="run the scaling table with instances from f(lines, seed) instead of the benchmark")
    p.add_argument("--scaling-lines", default=",".join(str(n) for n in SCALING_LINES))
    p.add_argument("--scaling-budgets", default=",".join(f"{t:g}" for t in SCALING_BUDGETS))
    p.add_argument("--scaling-csv", type=Path, default=SCALING_CSV)
    a = p.parse_args(argv)
    logging.getLogger("pyvrp").setLevel(logging.WARNING)
    progress = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    methods = _list(a.methods)
    bad = [m for m in methods if m not in METHODS]
    if bad:
        p.error(f"--methods: {', '.join(bad)} not in {', '.join(METHODS)}")
    notes: list[str] = []
    if not a.report_only:
        cpus = pin_cpu(a.cpu)
        progress(f"affinity {sorted(cpus) if cpus else 'unknown'}, pid {os.getpid()}")
        if a.scaling:
            run_scaling(_callable(a.scaling), [int(x) for x in _list(a.scaling_lines)],
                        [float(x) for x in _list(a.scaling_budgets)],
                        [m for m in methods if m in BUDGET_METHODS], _list(a.objectives), a.scaling_csv,
                        progress=progress)
        else:
            farms = _list(a.farms)
            unknown = [f for f in farms if f not in farm_ids()]
            if unknown:
                p.error(f"--farms: {', '.join(unknown)} not in {', '.join(farm_ids())}")
            notes = run(farms, [float(x) for x in _list(a.budgets)], methods, a.csv, a.mip_limit,
                        _list(a.objectives), progress)
    rows = read_rows(a.csv)
    scaling = _read_scaling(a.scaling_csv) or None
    a.md.write_text(markdown(rows, notes, a.csv, a.md, scaling))
    print(f"wrote {a.md} ({len(rows)} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
