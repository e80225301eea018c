r"""PyVRP 0.14 as a peer solver of the EDVRP: the model, the makespan bisection, :func:`solve_pyvrp`.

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
  resolution of routing (:func:`models.routing.integer_resolution`: 1 mm, 1 ms,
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
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.plans.construct import best_split, nearest_tour
from instances.result import Result, Status
from instances.solution import Solution
from instances.stopping import Deadline
from instances.validate import validate
from models.routing import (
    BASE_RESOLUTION,
    direction_node,
    idle_matrix,
    integer_resolution,
    makespan_start,
    node_step,
    typical_positive,
    work_vector,
)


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
    q = integer_resolution(BASE_RESOLUTION[objective], upper, typical_positive(*mats))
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


__all__ = ["PyVRPParams", "PyVRPStats", "BisectionStep", "PyVRPModel", "build_pyvrp", "with_shift",
           "plan_to_pyvrp", "pyvrp_to_plan", "solve_pyvrp"]
