"""The MIP (models.mip) against brute force, plus bounds, warm starts, limits and edge cases."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.instance import Instance
from instances.io import save_instance, save_solution
from instances.machines import Machine
from instances.random_matrix import random_matrix_instance
from instances.solution import Solution
from instances.validate import validate
from models.brute import solve_brute
from models.mip import solve_mip
from models.mip_model import build_model, decompose, set_start, vehicle_routes
from models.mip_solve import repair

OBJECTIVES = ("distance", "fuel", "time")
N_RANDOM = 30


def tiny(seed: int, objective: str) -> Instance:
    """A random tiny instance: L <= 7, M <= 3, heterogeneous fleet; odd seeds break the triangle."""
    rng = np.random.default_rng([seed, OBJECTIVES.index(objective)])
    # makespan solves are the slowest: keep its lines a little fewer on average
    L = int(rng.integers(1, 8 if objective != "time" else 7))
    M = int(rng.integers(1, 4))
    return random_matrix_instance(rng, L, M, break_triangle=bool(seed % 2), name=f"tiny{seed}")


def check_result(inst: Instance, sol: Solution, objective: str, optimum: float) -> None:
    validate(inst, sol)
    value = evaluate(inst, sol).value(objective)
    assert sol.values[objective] == pytest.approx(value, rel=1e-12)
    ex = sol.extra
    assert ex["status"] == "optimal"
    assert value == pytest.approx(optimum, rel=1e-6, abs=1e-9)
    # bound <= optimum <= incumbent (to solver tolerance)
    assert ex["bound"] <= optimum * (1 + 1e-6) + 1e-9
    assert optimum <= value * (1 + 1e-9) + 1e-9
    assert 0.0 <= ex["gap"] <= 1e-5


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_equals_brute_force_on_random_tiny_instances(objective: str) -> None:
    broken = 0
    for seed in range(N_RANDOM):
        inst = tiny(seed, objective)
        broken += not inst.obeys_triangle()
        opt = solve_brute(inst, objective).values[objective]
        sol = solve_mip(inst, objective, mip_gap=1e-9)
        check_result(inst, sol, objective, opt)
    assert broken >= 5  # the triangle-breaking general models were exercised


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_both_subtour_modes_agree(objective: str) -> None:
    for seed in (101, 102, 103):
        n = 4 if objective == "time" else 5
        inst = random_matrix_instance(np.random.default_rng(seed), n, 2, break_triangle=seed % 2 == 0)
        opt = solve_brute(inst, objective).values[objective]
        for mode in ("flow", "cuts"):
            check_result(inst, solve_mip(inst, objective, subtour=mode, mip_gap=1e-9), objective, opt)


def test_cut_loop_adds_whole_line_cuts_and_converges() -> None:
    # with the triangle broken, distance uses the multi-route model and the loop needs cuts
    found = False
    for seed in range(20):
        inst = random_matrix_instance(np.random.default_rng(seed), 7, 3, break_triangle=True)
        sol = solve_mip(inst, "distance", subtour="cuts", mip_gap=1e-9)
        assert sol.extra["status"] == "optimal"
        if sol.extra["cut_rounds"] > 0:
            found = True
            assert sol.values["distance"] == pytest.approx(
                solve_brute(inst, "distance").values["distance"], rel=1e-6)
            break
    assert found


def test_identical_machines_symmetry_keeps_optimum() -> None:
    rng = np.random.default_rng(7)
    m = Machine("same", 2.0, 4.0, 0.008, 0.006)
    inst = random_matrix_instance(rng, 6, 3, machines=(m, m, m))
    mm = build_model(inst, "time")
    assert [v.rank for v in mm.vehicles] == [0, 1, 2]
    for obj in OBJECTIVES:
        check_result(inst, solve_mip(inst, obj, mip_gap=1e-9), obj, solve_brute(inst, obj).values[obj])


def test_distance_uses_one_route_when_triangle_holds() -> None:
    inst = random_matrix_instance(np.random.default_rng(3), 7, 3)
    assert inst.obeys_triangle()
    sol = solve_mip(inst, "distance")
    assert sum(1 for r in sol.routes if r) == 1
    assert "one route" in sol.extra["model"]


def test_fuel_drops_dominated_machines_only_under_triangle() -> None:
    good = Machine("good", 3.0, 6.0, 0.007, 0.005)
    bad = Machine("bad", 2.0, 4.0, 0.009, 0.007)  # more fuel per metre, working and idle
    rng = np.random.default_rng(11)
    inst = random_matrix_instance(rng, 6, 2, machines=(bad, good))
    mm = build_model(inst, "fuel")
    assert [v.machine for v in mm.vehicles] == [1]
    sol = solve_mip(inst, "fuel", mip_gap=1e-9)
    assert sol.routes[0] == ()
    check_result(inst, sol, "fuel", solve_brute(inst, "fuel").values["fuel"])
    broken = random_matrix_instance(np.random.default_rng(12), 6, 2, machines=(bad, good), break_triangle=True)
    assert len(build_model(broken, "fuel").vehicles) == 2


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_warm_start_accepted_and_never_worse(objective: str) -> None:
    rng = np.random.default_rng(21)
    inst = random_matrix_instance(rng, 6, 3, break_triangle=True)
    # the first route runs from a higher to a lower line: the model keeps only one orientation
    # of each route (d is symmetric), so the start must be re-oriented to be accepted
    start = Solution((((3, 0), (2, 1), (1, 0)), ((4, 1), (5, 0)), ((6, 0),)))
    start_val = evaluate(inst, start).value(objective)
    sol = solve_mip(inst, objective, warm_start=start, mip_gap=1e-9)
    assert sol.extra["warm_start_accepted"] is True
    assert sol.values[objective] <= start_val * (1 + 1e-12)
    assert sol.values[objective] == pytest.approx(solve_brute(inst, objective).values[objective], rel=1e-6)
    # with no time the start itself comes back, unchanged in value, never a worse plan
    quick = solve_mip(inst, objective, warm_start=start, time_limit=0.0)
    assert quick.extra["status"] == "time_limit"
    assert quick.values[objective] == pytest.approx(start_val, rel=1e-12)
    assert quick.extra["plan_source"] == "warm_start"


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_optimal_warm_start_is_accepted_and_returned_with_its_value(objective: str) -> None:
    for seed in range(4):
        rng = np.random.default_rng([seed, 55])
        inst = random_matrix_instance(rng, 5, 1 + seed % 3, break_triangle=seed % 2 == 1)
        opt = solve_brute(inst, objective)
        sol = solve_mip(inst, objective, warm_start=opt, mip_gap=1e-9)
        assert sol.extra["warm_start_accepted"] is True, seed
        assert sol.values[objective] == pytest.approx(opt.values[objective], rel=1e-9)


def test_start_encoding_is_consistent() -> None:
    # every variable set from a plan: the model's objective equals the evaluator's value
    import pyomo.environ as pyo

    inst = random_matrix_instance(np.random.default_rng(9), 5, 3, break_triangle=True)
    plan = [[(1, 1), (2, 0)], [], [(3, 0), (4, 1), (5, 1)]]
    for obj in OBJECTIVES:
        mm = build_model(inst, obj, flow=True)
        vr = set_start(mm, plan)
        assert sum(len(r) for rs in vr for r in rs) == 5
        model_val = pyo.value(mm.model.obj) / mm.scale
        val = evaluate(inst, Solution(tuple(tuple(r) for r in plan))).value(obj)
        assert model_val == pytest.approx(val, rel=1e-9)
        for con in mm.model.component_data_objects(pyo.Constraint, active=True):
            body = pyo.value(con.body)
            assert con.lower is None or body >= pyo.value(con.lower) - 1e-7, con.name
            assert con.upper is None or body <= pyo.value(con.upper) + 1e-7, con.name


def test_decompose_and_repair_subtour() -> None:
    inst = random_matrix_instance(np.random.default_rng(4), 4, 1)
    mm = build_model(inst, "time", flow=False)
    # route 0 -> (1,0) -> 0 plus subtour (2,0) -> (3,1) -> (4,0) -> (2,0)
    arcs = [(0, 2), (2, 0), (4, 7), (7, 8), (8, 4)]
    routes, subtours = decompose(arcs)
    assert routes == [[(1, 0)]]
    assert len(subtours) == 1 and sorted(p for p, _ in subtours[0]) == [2, 3, 4]
    fixed = repair(mm, routes, subtours, capacity=1)
    assert len(fixed) == 1
    validate(inst, Solution((tuple(fixed[0]),)))


def test_time_limit_honoured_on_a_larger_instance() -> None:
    inst = random_matrix_instance(np.random.default_rng(0), 30, 3, break_triangle=True)
    t0 = time.perf_counter()
    sol = solve_mip(inst, "time", time_limit=2.0)
    took = time.perf_counter() - t0
    validate(inst, sol)
    assert sol.extra["status"] == "time_limit"
    # the limit covers building and solving; allow slack for Pyomo's teardown on a loaded machine
    assert took < 2.0 + 10.0
    assert sol.extra["runtime_s"] < 2.0 + 10.0
    b = sol.extra["bound"]
    assert b is None or b <= sol.values["time"]


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_one_line(objective: str) -> None:
    inst = random_matrix_instance(np.random.default_rng(1), 1, 2)
    sol = solve_mip(inst, objective)
    check_result(inst, sol, objective, solve_brute(inst, objective).values[objective])
    assert sum(len(r) for r in sol.routes) == 1


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_one_machine(objective: str) -> None:
    inst = random_matrix_instance(np.random.default_rng(2), 6, 1, break_triangle=True)
    sol = solve_mip(inst, objective, mip_gap=1e-9)
    check_result(inst, sol, objective, solve_brute(inst, objective).values[objective])
    assert len(sol.routes) == 1


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_more_machines_than_lines(objective: str) -> None:
    inst = random_matrix_instance(np.random.default_rng(3), 2, 4, break_triangle=True)
    sol = solve_mip(inst, objective, mip_gap=1e-9)
    check_result(inst, sol, objective, solve_brute(inst, objective).values[objective])
    assert len(sol.routes) == 4 and sum(1 for r in sol.routes if not r) >= 2


def test_bad_arguments_raise_edvrp_error() -> None:
    from instances.errors import EdvrpError

    inst = random_matrix_instance(np.random.default_rng(1), 3, 1)
    with pytest.raises(EdvrpError, match="time_limit"):
        solve_mip(inst, "time", time_limit=-1)
    with pytest.raises(EdvrpError, match="subtour"):
        solve_mip(inst, "time", subtour="mtz")
    with pytest.raises(EdvrpError, match="mip_gap"):
        solve_mip(inst, "time", mip_gap=-0.1)


def test_vehicle_routes_concatenate_for_one_route_distance() -> None:
    inst = random_matrix_instance(np.random.default_rng(6), 4, 2)
    mm = build_model(inst, "distance")
    vr = vehicle_routes(mm, [[(1, 0), (2, 0)], [(3, 1), (4, 0)]])
    assert vr == [[[(1, 0), (2, 0), (3, 1), (4, 0)]]]


def test_cli_solve_mip_json(tmp_path) -> None:
    inst = random_matrix_instance(np.random.default_rng(8), 5, 2)
    path = tmp_path / "inst.json"
    save_instance(inst, path)
    start = Solution((((1, 0), (2, 0), (3, 0)), ((4, 0), (5, 0))), instance=inst.name)
    sp = tmp_path / "start.json"
    save_solution(start, sp)
    cmd = [sys.executable, "-m", "edvrp.cli", "solve", str(path), "--method", "mip", "--objective", "fuel",
           "--time-limit", "30", "--mip-gap", "0", "--warm-start", str(sp), "--json"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    text = json.dumps(d)
    for key in ("bound", "gap", "status", "warm_start_accepted"):
        assert key in text
    opt = solve_brute(inst, "fuel").values["fuel"]
    assert d["values"]["fuel"] == pytest.approx(opt, rel=1e-6)


def test_method_adapter_runs() -> None:
    from edvrp.methods import get_method

    inst = random_matrix_instance(np.random.default_rng(10), 4, 2)
    args = argparse.Namespace(time_limit=None, mip_gap=None, threads=1, warm_start=None, verbose=False, seed=0)
    sol = get_method("mip").run(inst, "distance", args)
    assert sol.extra["status"] == "optimal"
    assert sol.values["distance"] == pytest.approx(solve_brute(inst, "distance").values["distance"], rel=1e-6)


def test_makespan_split_of_a_tour_is_valid_and_no_worse() -> None:
    from models.mip_solve import _fallback, _split_for_makespan

    inst = random_matrix_instance(np.random.default_rng(13), 12, 3)
    tour = _fallback(inst)[0]
    split = _split_for_makespan(inst, tour)
    assert len(split) == 3 and [s for r in split for s in r] == tour
    one = evaluate(inst, Solution((tuple(tour), (), ()))).value("time")
    many = evaluate(inst, Solution(tuple(tuple(r) for r in split))).value("time")
    assert many < one
    # exact over cut points: no single cut move improves it
    for k in range(2):
        for delta in (-1, 1):
            sizes = [len(r) for r in split]
            sizes[k] += delta
            sizes[k + 1] -= delta
            if min(sizes) < 0:
                continue
            cuts = np.cumsum(sizes)[:-1]
            alt = Solution.from_chromosome([p for p, _ in tour], [e for _, e in tour], cuts)
            assert evaluate(inst, alt).value("time") >= many - 1e-9
