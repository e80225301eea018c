"""models.routing: the OR-Tools routing model -- arc costs equal the evaluator, plans are valid and
near-optimal against brute force, warm starts are honoured, limits are kept, progress is recorded."""

from __future__ import annotations

import math

import numpy as np
import pytest

from heuristics.simple import simple_plan
from instances.errors import EdvrpError, InvalidSolution
from instances.evaluate import evaluate
from instances.formats.numbers import SPEED_MIN
from instances.generate.generator import PUBLIC_SIDE, generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.instance import Instance
from instances.machines import Machine
from instances.plans.construct import best_split, nearest_tour
from instances.result import Status
from instances.solution import Solution
from instances.stopping import Deadline, clear_interrupt, request_interrupt
from instances.validate import validate
from models.brute import solve_brute
from models.routing import (
    BASE_RESOLUTION,
    RoutingModel,
    RoutingStats,
    build_model,
    direction_node,
    idle_matrix,
    makespan_start,
    node_step,
    search_parameters,
    solve_routing,
)
from models.routing_params import FIRST_SOLUTIONS, METAHEURISTICS, RoutingParams
from tests.helpers import random_plan

OBJECTIVES = ("distance", "time", "fuel")


def _is_opt(value: float, best: float) -> bool:
    return value <= best * (1 + 1e-7) + 1e-9


def _own(inst: Instance, objective: str) -> float:
    """The value of the constructive plan that routing compares a warm start with."""
    return best_split(inst, nearest_tour(inst), objective)[1]


# -- the model itself -----------------------------------------------------------
def test_direction_nodes_roundtrip():
    for line in range(1, 6):
        for e in (0, 1):
            assert node_step(direction_node(line, e)) == (line, e)
    assert sorted(direction_node(p, e) for p in range(1, 4) for e in (0, 1)) == list(range(1, 7))


def assert_model_cost_is_the_evaluators(inst: Instance, plan, objective: str) -> None:
    """The model's per-vehicle arc cost (distance, fuel) or end cumul (time) of ``plan`` is the
    evaluator's value to within the stated integer resolution."""
    ev = evaluate(inst, plan)
    model = build_model(inst, objective, tie_break=0.0)
    routing = model.routing
    routing.CloseModelWithParameters(search_parameters(1.0))
    asg = routing.ReadAssignmentFromRoutes(model.index_routes(plan), True)
    assert asg is not None
    assert model.read_plan(asg) == tuple(plan.routes) + ((),) * (inst.n_machines - len(plan.routes))
    tol = (inst.n_lines + inst.n_machines) * max(model.resolution.values())
    q = model.resolution[objective]
    if objective == "time":
        dim = routing.GetDimensionOrDie("time")
        for k in range(inst.n_machines):
            assert asg.Value(dim.CumulVar(routing.End(k))) * q == pytest.approx(ev.time[k], abs=tol)
        return
    per = ev.idle if objective == "distance" else ev.fuel
    for k in range(inst.n_machines):
        idx, total = routing.Start(k), 0
        while not routing.IsEnd(idx):
            nxt = asg.Value(routing.NextVar(idx))
            total += routing.GetArcCostForVehicle(idx, nxt, k)
            idx = nxt
        assert total * q == pytest.approx(per[k], abs=tol)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_model_cost_of_a_plan_equals_the_evaluator(objective):
    """Arc costs (distance, fuel) and the time dimension's end cumuls reproduce the
    evaluator's values of a random plan to within the stated integer resolution."""
    rng = np.random.default_rng(3)
    inst = random_matrix_instance(rng, 7, 3, break_triangle=True)
    assert_model_cost_is_the_evaluators(inst, random_plan(rng, inst), objective)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_model_cost_of_a_plan_equals_the_evaluator_with_yards_and_ready_times(objective):
    """Per-vehicle starts and ends (empty vehicles driving start -> end charged), start cumuls at the
    ready times: the model's per-vehicle cost and end cumul are the evaluator's."""
    for seed in range(4):
        rng = np.random.default_rng(40 + seed)
        inst = random_matrix_instance(rng, 6, 3, break_triangle=bool(seed % 2), yards=2, ready=120.0)
        assert_model_cost_is_the_evaluators(inst, random_plan(rng, inst), objective)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_routing_reaches_the_optimum_with_yards_and_ready_times(objective):
    """10 tiny instances with machines at random yards and ready times, 200 solutions each (0.3-0.6 s for the
    ten: deterministic, where a 0.4 s limit each took 4 s and depended on the machine's load).

    Measured: 10/10 per objective at 200 solutions (time 9/10 at 50); 30/30 over seeds 0-29 at 0.5 s each.
    """
    hits = 0
    for t in range(10):
        rng = np.random.default_rng(700 + t)
        inst = random_matrix_instance(rng, int(rng.integers(2, 7)), int(rng.integers(1, 4)),
                                      break_triangle=bool(t % 2), yards=int(rng.integers(1, 3)), ready=100.0)
        best = solve_brute(inst, objective).values[objective]
        sol = solve_routing(inst, objective, RoutingParams(solution_limit=200))
        validate(inst, sol.solution)
        assert sol.values[objective] >= best * (1 - 1e-9) - 1e-9
        hits += _is_opt(sol.values[objective], best)
    assert hits == 10, f"{objective}: optimum on {hits}/10"


def test_idle_matrix_follows_the_entrance_convention():
    rng = np.random.default_rng(5)
    inst = random_matrix_instance(rng, 4, 1)
    a = idle_matrix(inst)
    d = inst.distance
    assert a[0, direction_node(2, 1)] == d[0, 2, 0, 1]
    # leave line 1 entered at 0 from its end 1, enter line 3 at 0
    assert a[direction_node(1, 0), direction_node(3, 0)] == d[1, 3, 1, 0]
    assert a[direction_node(4, 1), 0] == d[4, 0, 0, 0]


def test_large_distances_coarsen_the_resolution():
    """Legs near the 1e7 m bound driven at the 0.01 m/s floor need coarser time and fuel ticks."""
    rng = np.random.default_rng(8)
    base = random_matrix_instance(rng, 5, 2)
    scale = 5e4  # d up to about 7e6 m, within instances.formats.numbers.LENGTH_MAX
    slow = tuple(Machine(m.name, SPEED_MIN, SPEED_MIN, m.work_fuel, m.idle_fuel) for m in base.machines)
    big = Instance("big", base.line_length * scale, base.distance * scale, slow)
    for objective in OBJECTIVES:
        assert build_model(base, objective).resolution[objective] == BASE_RESOLUTION[objective]
    for objective in ("time", "fuel"):
        assert build_model(big, objective).resolution[objective] > BASE_RESOLUTION[objective]
    sol = solve_routing(big, "time", deadline=Deadline(0.3))
    validate(big, sol.solution)
    assert dict(sol.stats.resolution)["time"] > BASE_RESOLUTION["time"]
    best = solve_brute(big, "time")
    assert sol.values["time"] <= best.values["time"] * 1.001


# -- quality against brute force ---------------------------------------------------
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_routing_reaches_the_brute_force_optimum_on_most_tiny_instances(objective):
    """10 random tiny instances (3-7 lines, 1-3 machines, some non-metric), 200 solutions each (deterministic;
    0.3-0.7 s for the ten, where a 0.4 s limit each took 4 s).

    Measured (seed 2026): distance, time and fuel 10/10 at 50, 200 and 1000 solutions.
    """
    rng = np.random.default_rng(2026)
    hits = 0
    n = 10
    for t in range(n):
        inst = random_matrix_instance(rng, int(rng.integers(3, 8)), int(rng.integers(1, 4)),
                                      break_triangle=bool(t % 3 == 0))
        best = solve_brute(inst, objective).values[objective]
        sol = solve_routing(inst, objective, RoutingParams(solution_limit=200))
        validate(inst, sol.solution)
        assert sol.values == evaluate(inst, sol.solution).values
        assert sol.values[objective] >= best * (1 - 1e-9) - 1e-9  # never below the optimum
        hits += _is_opt(sol.values[objective], best)
    assert hits == n, f"{objective}: optimum on {hits}/{n}"


@pytest.mark.parametrize("n_lines,n_machines", [(1, 1), (1, 3), (2, 4), (5, 1)])
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_edge_sizes_are_solved_exactly(n_lines, n_machines, objective):
    """One line, one machine, more machines than lines: the optimum, idle machines empty."""
    rng = np.random.default_rng(100 * n_lines + n_machines)
    inst = random_matrix_instance(rng, n_lines, n_machines)
    sol = solve_routing(inst, objective, deadline=Deadline(0.2))
    validate(inst, sol.solution)
    assert len(sol.routes) == n_machines
    assert sum(len(r) for r in sol.routes) == n_lines
    if n_machines > n_lines:
        assert sum(1 for r in sol.routes if not r) >= n_machines - n_lines
    best = solve_brute(inst, objective).values[objective]
    assert _is_opt(sol.values[objective], best)


# -- paper-size farms, warm starts, limits -------------------------------------------
@pytest.fixture(scope="module")
def farm() -> Instance:
    return generate_instance(fields=4, machines=5, seed=1, sides=PUBLIC_SIDE)  # 40 lines


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_paper_size_farm_gives_a_valid_feasible_plan(farm, objective):
    sol = solve_routing(farm, objective, deadline=Deadline(0.7))
    validate(farm, sol.solution)
    assert farm.n_lines == 40
    assert sol.status == Status.FEASIBLE and sol.bound is None and sol.gap is None
    assert sol.warm_start_accepted is None and isinstance(sol.stats, RoutingStats)
    assert sol.method == "routing" and sol.objective == objective
    assert sol.values == evaluate(farm, sol.solution).values
    # better than serving everything with machine 1 in index order
    trivial = Solution((tuple((p, 0) for p in range(1, farm.n_lines + 1)),) + ((),) * 4)
    assert sol.values[objective] < evaluate(farm, trivial).value(objective)


@pytest.mark.serial
def test_time_limit_bounds_the_whole_solve(farm):
    """Guided local search runs until the limit; the call must return right after it."""
    sol = solve_routing(farm, "time", deadline=Deadline(0.3))
    assert 0.25 <= sol.runtime_s <= 0.3 + 1.0
    assert sol.solution.runtime_s == sol.runtime_s and sol.stats.time_limit == 0.3


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_never_worse_than_a_warm_start(farm, objective):
    rng = np.random.default_rng(4)
    good = solve_routing(farm, objective, deadline=Deadline(0.5)).solution
    own = _own(farm, objective)
    for start in (good, random_plan(rng, farm)):
        sol = solve_routing(farm, objective, deadline=Deadline(0.2), warm_start=start)
        validate(farm, sol.solution)
        start_val = evaluate(farm, start).value(objective)
        # the search starts from the better of the warm start and the constructive plan
        assert sol.warm_start_accepted is (start_val <= own)
        assert sol.stats.start == ("warm_start" if start_val <= own else "greedy")
        assert sol.values[objective] <= min(start_val, own) + 1e-9


def test_warm_start_at_the_optimum_stays_optimal():
    rng = np.random.default_rng(21)
    inst = random_matrix_instance(rng, 6, 3)
    for objective in OBJECTIVES:
        opt = solve_brute(inst, objective)
        sol = solve_routing(inst, objective, deadline=Deadline(0.1), warm_start=opt.solution)
        assert sol.warm_start_accepted is True
        assert _is_opt(sol.values[objective], opt.values[objective])


def test_short_warm_start_routes_are_padded():
    """A plan with fewer routes than machines (the rest stay home) is a valid start."""
    rng = np.random.default_rng(9)
    inst = random_matrix_instance(rng, 5, 3)
    # the distance optimum is one route (metric d): given alone, the other machines stay home
    start = Solution(tuple(r for r in solve_brute(inst, "distance").routes if r))
    assert len(start.routes) == 1
    sol = solve_routing(inst, "distance", deadline=Deadline(0.2), warm_start=start)
    assert sol.warm_start_accepted is True
    assert len(sol.routes) == 3
    assert sol.values["distance"] <= evaluate(inst, start).value("distance") + 1e-9


def test_a_rejected_warm_start_is_reported_and_still_never_beaten(monkeypatch):
    """Force ReadAssignmentFromRoutes to return None (a node listed twice)."""
    rng = np.random.default_rng(12)
    inst = random_matrix_instance(rng, 6, 2)
    start = solve_brute(inst, "time")

    def broken(self, solution):
        first = self.manager.NodeToIndex(direction_node(1, 0))
        return [[first, first]] + [[] for _ in range(self.instance.n_machines - 1)]

    monkeypatch.setattr(RoutingModel, "index_routes", broken)
    sol = solve_routing(inst, "time", deadline=Deadline(0.2), warm_start=start.solution)
    validate(inst, sol.solution)
    assert sol.warm_start_accepted is False
    assert sol.values["time"] <= start.values["time"] + 1e-9


def test_a_worse_search_result_keeps_the_start(monkeypatch):
    """If the search returned something worse than the start, the start is returned."""
    rng = np.random.default_rng(13)
    inst = random_matrix_instance(rng, 6, 2)
    start = solve_brute(inst, "distance")
    worst = Solution(((), tuple((p, 0) for p in range(1, 7))))
    assert evaluate(inst, worst).value("distance") > start.values["distance"]
    monkeypatch.setattr(RoutingModel, "read_plan", lambda self, asg: worst.routes)
    sol = solve_routing(inst, "distance", deadline=Deadline(0.1), warm_start=start.solution)
    assert sol.stats.kept_start is True and sol.warm_start_accepted is True
    assert len(start.routes) == 2 and sol.routes == start.routes
    assert sol.values["distance"] == pytest.approx(start.values["distance"])


# -- bad input ------------------------------------------------------------------
def test_bad_options_raise_one_line_errors():
    rng = np.random.default_rng(1)
    inst = random_matrix_instance(rng, 3, 2)
    with pytest.raises(EdvrpError, match="time_limit"):
        solve_routing(inst, "distance", deadline=Deadline())
    with pytest.raises(EdvrpError, match="time_limit"):
        solve_routing(inst, "distance", deadline=Deadline(-1.0))
    with pytest.raises(EdvrpError, match="first_solution"):
        RoutingParams(first_solution="NEAREST_GUESS")
    with pytest.raises(EdvrpError, match="metaheuristic"):
        RoutingParams(metaheuristic="ANNEAL")
    with pytest.raises(EdvrpError, match="tie_break"):
        RoutingParams(tie_break=-1.0)
    with pytest.raises(EdvrpError, match="objective"):
        solve_routing(inst, "profit", deadline=Deadline(1.0))
    with pytest.raises(InvalidSolution, match="line 4"):
        solve_routing(inst, "distance", deadline=Deadline(1.0),
                      warm_start=Solution((((1, 0), (2, 0), (3, 0), (4, 0)), ())))


def test_the_light_params_module_names_or_tools_strategies():
    """models.routing_params validates without OR-Tools: its names are OR-Tools' enums (UNSET aside)."""
    from ortools.constraint_solver import routing_enums_pb2

    assert FIRST_SOLUTIONS == tuple(routing_enums_pb2.FirstSolutionStrategy.Value.keys()[1:])
    assert METAHEURISTICS == tuple(routing_enums_pb2.LocalSearchMetaheuristic.Value.keys()[1:])
    with pytest.raises(EdvrpError, match="solution_limit"):
        RoutingParams(solution_limit=0)
    with pytest.raises(EdvrpError, match="gls_lambda"):
        RoutingParams(gls_lambda=-1.0)
    assert RoutingParams(first_solution="savings").first_solution == "savings"


def test_no_deadline_means_the_default_ten_seconds():
    from models.routing_params import DEFAULT_TIME_LIMIT

    inst = random_matrix_instance(np.random.default_rng(1), 3, 2)
    assert solve_routing(inst, "distance", RoutingParams(solution_limit=5)).stats.time_limit == DEFAULT_TIME_LIMIT


def test_no_time_at_all_still_gives_a_valid_plan():
    inst = random_matrix_instance(np.random.default_rng(1), 3, 2)
    sol = solve_routing(inst, "distance", deadline=Deadline(0.0))
    validate(inst, sol.solution)
    # a plan found in OR-Tools' last millisecond is feasible; none found: the trivial plan, time_limit
    assert sol.status in (Status.FEASIBLE, Status.TIME_LIMIT)
    assert sol.stats.fallback is (sol.status == Status.TIME_LIMIT)


def test_greedy_descent_needs_no_time_limit():
    rng = np.random.default_rng(2)
    inst = random_matrix_instance(rng, 6, 2)
    sol = solve_routing(inst, "fuel", RoutingParams(metaheuristic="GREEDY_DESCENT"), deadline=Deadline())
    validate(inst, sol.solution)
    assert sol.status == Status.FEASIBLE and sol.stats.metaheuristic == "GREEDY_DESCENT"


def test_no_plan_from_the_search_falls_back(monkeypatch):
    """If OR-Tools returns no assignment: the warm start is kept, else a trivial valid plan."""
    from ortools.constraint_solver import pywrapcp

    monkeypatch.setattr(pywrapcp.RoutingModel, "SolveWithParameters", lambda self, p: None)
    monkeypatch.setattr(pywrapcp.RoutingModel, "SolveFromAssignmentWithParameters", lambda self, a, p: None)
    rng = np.random.default_rng(14)
    inst = random_matrix_instance(rng, 5, 2)
    sol = solve_routing(inst, "fuel", deadline=Deadline(0.1))
    validate(inst, sol.solution)
    assert sol.stats.fallback is True and sol.status == Status.ERROR
    assert sol.routes[0] == tuple((p, 0) for p in range(1, 6))  # every line on machine 1, entrance 0
    start = solve_brute(inst, "fuel")
    sol = solve_routing(inst, "fuel", deadline=Deadline(0.1), warm_start=start.solution)
    assert sol.stats.kept_start is True and sol.routes == start.routes and not sol.stats.fallback
    assert sol.values["fuel"] == pytest.approx(start.values["fuel"])


# -- the makespan start, interrupts ---------------------------------------------------------------
def test_makespan_start_is_the_best_split_of_the_nearest_tour():
    rng = np.random.default_rng(31)
    for _ in range(4):
        inst = random_matrix_instance(rng, 6, 3)
        start = makespan_start(inst)
        validate(inst, start)
        val = evaluate(inst, start).makespan
        assert val == pytest.approx(best_split(inst, nearest_tour(inst), "time")[1], rel=1e-12)
        assert val <= evaluate(inst, Solution((tuple(nearest_tour(inst)), (), ()))).makespan + 1e-9


def test_makespan_search_starts_from_the_split_unless_warm_started(farm):
    sol = solve_routing(farm, "time", deadline=Deadline(0.3))
    assert sol.stats.start == "split" and sol.warm_start_accepted is None
    assert sol.values["time"] <= evaluate(farm, makespan_start(farm)).makespan + 1e-9
    cold = solve_routing(farm, "time", RoutingParams(split_start=False), deadline=Deadline(0.3))
    assert cold.stats.start == "first_solution"
    assert solve_routing(farm, "distance", deadline=Deadline(0.2)).stats.start == "first_solution"


def test_an_interrupt_stops_the_search(farm):
    request_interrupt()
    try:
        sol = solve_routing(farm, "time", deadline=Deadline(30))
    finally:
        clear_interrupt()
    assert sol.status == Status.INTERRUPTED and sol.runtime_s < 30
    validate(farm, sol.solution)


def test_an_interrupt_keeps_the_start(farm):
    request_interrupt()
    try:
        sol = solve_routing(farm, "time", deadline=Deadline(30))
    finally:
        clear_interrupt()
    assert sol.value <= evaluate(farm, makespan_start(farm)).makespan + 1e-9  # the best plan so far


# -- record_progress ---------------------------------------------------------------------------
@pytest.mark.parametrize("warm", [False, True])
@pytest.mark.parametrize("objective", ["time", "fuel"])
def test_progress(tiny_farm, objective, warm):
    opt = solve_brute(tiny_farm, objective).values[objective]
    start = simple_plan(tiny_farm) if warm else None
    sol = solve_routing(tiny_farm, objective, RoutingParams(record_progress=True), deadline=Deadline(1),
                        warm_start=start)
    prog = sol.stats.progress
    assert prog and sol.stats.first_plan_s == prog[0][0]
    times = [e[0] for e in prog]
    assert times == sorted(times) and all(0 <= t <= sol.runtime_s + 1e-6 for t in times)
    values = [e[2] for e in prog]
    assert all(b < a for a, b in zip(values, values[1:]))  # improvements only
    assert all(v >= opt * (1 - 1e-9) for v in values)
    # the last improvement is the returned plan (re-scored by the evaluator)
    assert values[-1] == pytest.approx(sol.values[objective], rel=1e-9)
    if warm:
        # the search starts from the better of the warm start and the constructive plan
        assert prog[0][1] == "start"
        assert prog[0][2] == pytest.approx(min(evaluate(tiny_farm, start).value(objective),
                                               _own(tiny_farm, objective)), rel=1e-12)
    elif objective == "time":
        assert prog[0][1] == "start"  # the makespan split
    else:
        assert {e[1] for e in prog} == {"solution"}
    assert math.isfinite(values[0])


def test_without_progress_there_is_no_progress(tiny_farm):
    sol = solve_routing(tiny_farm, "fuel", deadline=Deadline(0.2))
    assert sol.stats.progress is None and sol.stats.first_plan_s is None


# -- an honest status ------------------------------------------------------------------------------------
def _scaled_instance(seed: int, factor: float) -> Instance:
    """A random instance whose distances are multiplied by ``factor`` (1e-5: sub-millimetre legs)."""
    import dataclasses

    inst = random_matrix_instance(np.random.default_rng(seed), 5, 2)
    return dataclasses.replace(inst, distance=inst.distance * factor, line_length=inst.line_length * factor)


@pytest.mark.parametrize("objective", ["distance", pytest.param("time", marks=pytest.mark.slow),
                                       pytest.param("fuel", marks=pytest.mark.slow)])  # 6 s each: 12 x 0.5 s
def test_routing_never_claims_optimal_above_brute_force_with_sub_millimetre_distances(objective):
    """At a fixed 1 mm resolution every leg rounded to 0 and OR-Tools called its first plan optimal (94 %
    above the optimum). The resolution now follows the instance's units, and ``optimal`` is kept only when
    it holds for the instance as given."""
    claimed = 0
    for seed in range(12):
        inst = _scaled_instance(seed, 1e-5)
        res = solve_routing(inst, objective, deadline=Deadline(0.5))
        best = solve_brute(inst, objective).value
        assert res.value >= best * (1 - 1e-9)
        if res.status is Status.OPTIMAL:
            claimed += 1
            assert res.value == pytest.approx(best, rel=1e-9)
        assert res.value <= best * 1.5  # the search sees the costs (at 1 mm they were all 0)
    assert claimed < 12


def test_exactness_of_the_scaled_problem():
    """Integer distances at 1 mm are exact; real-valued ones are not; the makespan's tie-breaker never is."""
    inst = _scaled_instance(1, 1.0)
    import dataclasses

    whole = dataclasses.replace(inst, distance=np.rint(inst.distance), line_length=np.ceil(inst.line_length))
    assert build_model(whole, "distance").exact
    assert not build_model(inst, "distance").exact
    assert not build_model(whole, "time").exact  # default tie-breaker on
    assert build_model(inst, "distance").resolution == {"distance": BASE_RESOLUTION["distance"]}
    fine = build_model(_scaled_instance(1, 1e-5), "distance").resolution["distance"]
    assert fine <= BASE_RESOLUTION["distance"] / 100


def test_an_inexact_optimal_is_feasible_unless_the_bound_meets_it(monkeypatch):
    """ROUTING_OPTIMAL on an inexact scaling is checked against the combinatorial bound."""
    import models.routing as routing

    inst = _scaled_instance(3, 1.0)
    model = build_model(inst, "distance")
    assert not model.exact
    best = solve_brute(inst, "distance")
    worst = Solution((tuple((p, 0) for p in range(1, inst.n_lines + 1)), ()))
    assert not routing._proven(model, worst)
    monkeypatch.setattr("models.bounds.lower_bound", lambda instance, objective: best.value)
    assert routing._proven(model, best.solution)


def test_a_model_still_building_at_the_deadline_returns_the_start(monkeypatch):
    """From TIMED_FROM_LINES lines the build runs under the deadline's timer; when it runs out there the
    start plan comes back, valid, with status time_limit (a slow build is simulated)."""
    import time as clock

    import models.bounds
    import models.routing as routing_module

    inst = random_matrix_instance(np.random.default_rng(7), 8, 2)
    real = routing_module.build_model

    def slow(*args, **kwargs):
        clock.sleep(2.0)
        return real(*args, **kwargs)

    monkeypatch.setattr(routing_module, "build_model", slow)
    monkeypatch.setattr(models.bounds, "TIMED_FROM_LINES", 1)
    from instances.stopping import Deadline

    res = solve_routing(inst, "time", deadline=Deadline(0.3))
    validate(inst, res.solution)
    assert res.status is Status.TIME_LIMIT and res.stats.routing_status == "NOT_BUILT"
    assert res.value == pytest.approx(evaluate(inst, makespan_start(inst)).values["time"])
