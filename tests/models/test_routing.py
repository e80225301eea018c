"""The OR-Tools routing model: arc costs equal the evaluator, plans are valid and
near-optimal against brute force, warm starts are honoured, limits are kept."""

from __future__ import annotations

import json

import numpy as np
import pytest

from edvrp.cli import main as cli_main
from instances.errors import EdvrpError, InvalidSolution
from instances.evaluate import evaluate
from instances.generator import generate_instance
from instances.instance import Instance
from instances.io import save_instance, save_solution
from instances.machines import Machine
from instances.numbers import SPEED_MIN
from instances.random_matrix import random_matrix_instance
from instances.solution import Solution
from instances.validate import validate
from models.brute import solve_brute
from models.routing import (BASE_RESOLUTION, RoutingModel, build_model, direction_node, idle_matrix, node_step,
                            search_parameters, solve_routing)

OBJECTIVES = ("distance", "time", "fuel")


def _random_plan(rng: np.random.Generator, inst: Instance) -> Solution:
    L, M = inst.n_lines, inst.n_machines
    lines = rng.permutation(np.arange(1, L + 1))
    ent = rng.integers(0, 2, L)
    cuts = np.sort(rng.integers(0, L + 1, M - 1))
    return Solution.from_chromosome(lines, ent, cuts)


def _is_opt(value: float, best: float) -> bool:
    return value <= best * (1 + 1e-7) + 1e-9


# -- the model itself -----------------------------------------------------------
def test_direction_nodes_roundtrip():
    for line in range(1, 6):
        for e in (0, 1):
            assert node_step(direction_node(line, e)) == (line, e)
    assert sorted(direction_node(p, e) for p in range(1, 4) for e in (0, 1)) == list(range(1, 7))


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_model_cost_of_a_plan_equals_the_evaluator(objective):
    """Arc costs (distance, fuel) and the time dimension's end cumuls reproduce the
    evaluator's values of a random plan to within the stated integer resolution."""
    rng = np.random.default_rng(3)
    inst = random_matrix_instance(rng, 7, 3, break_triangle=True)
    plan = _random_plan(rng, inst)
    ev = evaluate(inst, plan)
    model = build_model(inst, objective, tie_break=0.0)
    routing = model.routing
    routing.CloseModelWithParameters(search_parameters(1.0))
    asg = routing.ReadAssignmentFromRoutes(model.index_routes(plan), True)
    assert asg is not None
    assert model.read_plan(asg) == tuple(plan.routes) + ((),) * (3 - len(plan.routes))
    tol = (inst.n_lines + inst.n_machines) * max(model.resolution.values())
    if objective == "time":
        dim = routing.GetDimensionOrDie("time")
        q = model.resolution["time"]
        for k in range(inst.n_machines):
            assert asg.Value(dim.CumulVar(routing.End(k))) * q == pytest.approx(ev.time[k], abs=tol)
    else:
        q = model.resolution[objective]
        per = ev.idle if objective == "distance" else ev.fuel
        for k in range(inst.n_machines):
            idx, total = routing.Start(k), 0
            while not routing.IsEnd(idx):
                nxt = asg.Value(routing.NextVar(idx))
                total += routing.GetArcCostForVehicle(idx, nxt, k)
                idx = nxt
            assert total * q == pytest.approx(per[k], abs=tol)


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
    scale = 5e4  # d up to about 7e6 m, within instances.numbers.LENGTH_MAX
    slow = tuple(Machine(m.name, SPEED_MIN, SPEED_MIN, m.work_fuel, m.idle_fuel) for m in base.machines)
    big = Instance("big", base.line_length * scale, base.distance * scale, slow)
    for objective in OBJECTIVES:
        assert build_model(base, objective).resolution[objective] == BASE_RESOLUTION[objective]
    for objective in ("time", "fuel"):
        assert build_model(big, objective).resolution[objective] > BASE_RESOLUTION[objective]
    sol = solve_routing(big, "time", time_limit=0.3)
    validate(big, sol)
    assert sol.extra["resolution"]["time"] > BASE_RESOLUTION["time"]
    best = solve_brute(big, "time")
    assert sol.values["time"] <= best.values["time"] * 1.001


# -- quality against brute force ---------------------------------------------------
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_routing_reaches_the_brute_force_optimum_on_most_tiny_instances(objective):
    """10 random tiny instances (3-7 lines, 1-3 machines, some non-metric), 0.4 s each.

    Measured while writing (seed 2026): distance 10/10, time 10/10, fuel 10/10;
    the assertion leaves room for an unlucky time slice on a loaded machine.
    """
    rng = np.random.default_rng(2026)
    hits = 0
    n = 10
    for t in range(n):
        inst = random_matrix_instance(rng, int(rng.integers(3, 8)), int(rng.integers(1, 4)),
                                      break_triangle=bool(t % 3 == 0))
        best = solve_brute(inst, objective).values[objective]
        sol = solve_routing(inst, objective, time_limit=0.4)
        validate(inst, sol)
        assert sol.values == evaluate(inst, sol).values
        assert sol.values[objective] >= best * (1 - 1e-9) - 1e-9  # never below the optimum
        hits += _is_opt(sol.values[objective], best)
    assert hits >= 8, f"{objective}: optimum on {hits}/{n}"


@pytest.mark.parametrize("n_lines,n_machines", [(1, 1), (1, 3), (2, 4), (5, 1)])
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_edge_sizes_are_solved_exactly(n_lines, n_machines, objective):
    """One line, one machine, more machines than lines: the optimum, idle machines empty."""
    rng = np.random.default_rng(100 * n_lines + n_machines)
    inst = random_matrix_instance(rng, n_lines, n_machines)
    sol = solve_routing(inst, objective, time_limit=0.2)
    validate(inst, sol)
    assert len(sol.routes) == n_machines
    assert sum(len(r) for r in sol.routes) == n_lines
    if n_machines > n_lines:
        assert sum(1 for r in sol.routes if not r) >= n_machines - n_lines
    best = solve_brute(inst, objective).values[objective]
    assert _is_opt(sol.values[objective], best)


# -- paper-size farms, warm starts, limits -------------------------------------------
@pytest.fixture(scope="module")
def farm() -> Instance:
    return generate_instance(fields=4, machines=5, seed=1)  # 40 lines


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_paper_size_farm_gives_a_valid_feasible_plan(farm, objective):
    sol = solve_routing(farm, objective, time_limit=0.7)
    validate(farm, sol)
    assert farm.n_lines == 40
    assert sol.extra["status"] == "feasible"
    assert sol.extra["warm_start_accepted"] is None
    assert sol.method == "routing" and sol.objective == objective
    assert sol.values == evaluate(farm, sol).values
    # better than serving everything with machine 1 in index order
    trivial = Solution((tuple((p, 0) for p in range(1, farm.n_lines + 1)),) + ((),) * 4)
    assert sol.values[objective] < evaluate(farm, trivial).value(objective)


def test_time_limit_bounds_the_whole_solve(farm):
    """Guided local search runs until the limit; the call must return right after it."""
    sol = solve_routing(farm, "time", time_limit=0.3)
    assert 0.25 <= sol.runtime_s <= 0.3 + 1.0
    assert sol.extra["runtime_s"] == sol.runtime_s


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_never_worse_than_a_warm_start(farm, objective):
    rng = np.random.default_rng(4)
    good = solve_routing(farm, objective, time_limit=0.5)
    for start in (good, _random_plan(rng, farm)):
        sol = solve_routing(farm, objective, time_limit=0.2, warm_start=start)
        validate(farm, sol)
        assert sol.extra["warm_start_accepted"] is True
        assert sol.values[objective] <= evaluate(farm, start).value(objective) + 1e-9


def test_warm_start_at_the_optimum_stays_optimal():
    rng = np.random.default_rng(21)
    inst = random_matrix_instance(rng, 6, 3)
    for objective in OBJECTIVES:
        opt = solve_brute(inst, objective)
        sol = solve_routing(inst, objective, time_limit=0.1, warm_start=opt)
        assert sol.extra["warm_start_accepted"] is True
        assert _is_opt(sol.values[objective], opt.values[objective])


def test_short_warm_start_routes_are_padded():
    """A plan with fewer routes than machines (the rest stay home) is a valid start."""
    rng = np.random.default_rng(9)
    inst = random_matrix_instance(rng, 5, 3)
    start = Solution((tuple((p, 1) for p in range(1, 6)),))
    sol = solve_routing(inst, "distance", time_limit=0.2, warm_start=start)
    assert sol.extra["warm_start_accepted"] is True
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
    sol = solve_routing(inst, "time", time_limit=0.2, warm_start=start)
    validate(inst, sol)
    assert sol.extra["warm_start_accepted"] is False
    assert sol.values["time"] <= start.values["time"] + 1e-9


def test_a_worse_search_result_keeps_the_start(monkeypatch):
    """If the search returned something worse than the start, the start is returned."""
    rng = np.random.default_rng(13)
    inst = random_matrix_instance(rng, 6, 2)
    start = solve_brute(inst, "distance")
    worst = Solution(((), tuple((p, 0) for p in range(1, 7))))
    assert evaluate(inst, worst).value("distance") > start.values["distance"]
    monkeypatch.setattr(RoutingModel, "read_plan", lambda self, asg: worst.routes)
    sol = solve_routing(inst, "distance", time_limit=0.1, warm_start=start)
    assert sol.extra["kept_warm_start"] is True
    assert len(start.routes) == 2 and sol.routes == start.routes
    assert sol.values["distance"] == pytest.approx(start.values["distance"])


# -- bad input ------------------------------------------------------------------
def test_bad_options_raise_one_line_errors():
    rng = np.random.default_rng(1)
    inst = random_matrix_instance(rng, 3, 2)
    with pytest.raises(EdvrpError, match="time_limit"):
        solve_routing(inst, "distance", time_limit=None)
    with pytest.raises(EdvrpError, match="time_limit"):
        solve_routing(inst, "distance", time_limit=0.0)
    with pytest.raises(EdvrpError, match="first_solution"):
        solve_routing(inst, "distance", time_limit=1.0, first_solution="NEAREST_GUESS")
    with pytest.raises(EdvrpError, match="metaheuristic"):
        solve_routing(inst, "distance", time_limit=1.0, metaheuristic="ANNEAL")
    with pytest.raises(EdvrpError, match="tie_break"):
        solve_routing(inst, "time", time_limit=1.0, tie_break=-1.0)
    with pytest.raises(EdvrpError, match="objective"):
        solve_routing(inst, "profit", time_limit=1.0)
    with pytest.raises(InvalidSolution, match="line 4"):
        solve_routing(inst, "distance", time_limit=1.0,
                      warm_start=Solution((((1, 0), (2, 0), (3, 0), (4, 0)), ())))


def test_greedy_descent_needs_no_time_limit():
    rng = np.random.default_rng(2)
    inst = random_matrix_instance(rng, 6, 2)
    sol = solve_routing(inst, "fuel", time_limit=None, metaheuristic="GREEDY_DESCENT")
    validate(inst, sol)
    assert sol.extra["status"] == "feasible"


# -- CLI ----------------------------------------------------------------------------
def test_cli_solve_with_routing_and_warm_start(tmp_path, capsys):
    rng = np.random.default_rng(6)
    inst = random_matrix_instance(rng, 6, 2, name="cli6")
    ipath = tmp_path / "inst.json"
    save_instance(inst, ipath)
    start = _random_plan(rng, inst)
    spath = tmp_path / "start.json"
    save_solution(start, spath)
    rc = cli_main(["solve", str(ipath), "--method", "routing", "--objective", "fuel",
                   "--time-limit", "0.3", "--warm-start", str(spath), "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == "routing" and out["objective"] == "fuel"
    assert out["warm_start_accepted"] is True
    sol = Solution(out["routes"])
    validate(inst, sol)
    assert out["values"]["fuel"] == pytest.approx(evaluate(inst, sol).value("fuel"))
    assert out["values"]["fuel"] <= evaluate(inst, start).value("fuel") + 1e-9
    rc = cli_main(["solve", str(ipath), "--method", "routing", "--objective", "time",
                   "--time-limit", "0"])
    assert rc == 2
    assert "time_limit" in capsys.readouterr().err


def test_public_api_exports_solve_routing():
    import edvrp

    assert edvrp.solve_routing is solve_routing
    assert "routing" in __import__("edvrp.methods", fromlist=["method_names"]).method_names()


def test_no_plan_from_the_search_falls_back(monkeypatch):
    """If OR-Tools returns no assignment: the warm start is kept, else a trivial valid plan."""
    from ortools.constraint_solver import pywrapcp

    monkeypatch.setattr(pywrapcp.RoutingModel, "SolveWithParameters", lambda self, p: None)
    monkeypatch.setattr(pywrapcp.RoutingModel, "SolveFromAssignmentWithParameters", lambda self, a, p: None)
    rng = np.random.default_rng(14)
    inst = random_matrix_instance(rng, 5, 2)
    sol = solve_routing(inst, "fuel", time_limit=0.1)
    validate(inst, sol)
    assert sol.extra["fallback"] == "trivial" and sol.extra["status"] == "failed"
    start = solve_brute(inst, "fuel")
    sol = solve_routing(inst, "fuel", time_limit=0.1, warm_start=start)
    assert sol.extra["kept_warm_start"] is True and sol.routes == start.routes
    assert sol.values["fuel"] == pytest.approx(start.values["fuel"])


def test_split_for_makespan_is_the_best_cut_of_the_sequence():
    """Against every way of cutting the sequence into consecutive (possibly empty) routes."""
    from itertools import combinations_with_replacement

    from models.routing import makespan_start, nearest_tour, split_for_makespan

    rng = np.random.default_rng(31)
    for _ in range(4):
        inst = random_matrix_instance(rng, 6, 3)
        steps = nearest_tour(inst)
        assert sorted(p for p, _ in steps) == list(range(1, 7))
        order = [2, 0, 1]
        sol, val = split_for_makespan(inst, steps, order)
        validate(inst, sol)
        assert evaluate(inst, sol).makespan == pytest.approx(val, rel=1e-12)
        best = np.inf
        for cuts in combinations_with_replacement(range(7), 2):
            b = [0, *cuts, 6]
            routes = [()] * 3
            for i, k in enumerate(order):
                routes[k] = tuple(steps[b[i]:b[i + 1]])
            best = min(best, evaluate(inst, Solution(tuple(routes))).makespan)
        assert val == pytest.approx(best, rel=1e-12)
        start = makespan_start(inst)
        validate(inst, start)
        assert evaluate(inst, start).makespan <= val + 1e-9


def test_makespan_search_starts_from_the_split_unless_warm_started(farm):
    from models.routing import makespan_start

    sol = solve_routing(farm, "time", time_limit=0.3)
    assert sol.extra["start"] == "split" and sol.extra["warm_start_accepted"] is None
    assert sol.values["time"] <= evaluate(farm, makespan_start(farm)).makespan + 1e-9
    cold = solve_routing(farm, "time", time_limit=0.3, split_start=False)
    assert cold.extra["start"] == "first_solution"
    assert solve_routing(farm, "distance", time_limit=0.2).extra["start"] == "first_solution"
