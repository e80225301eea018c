"""The endpoint fleet model (models.mip_fleet) for fuel and makespan, through solve_mip(subtour="tour")."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generator import generate_instance
from instances.instance import Instance
from instances.machines import random_machines
from instances.random_matrix import random_matrix_instance
from instances.solution import Solution
from instances.validate import validate
from models.bounds import lower_bound
from models.brute import solve_brute
from models.mip import solve_mip
from models.mip_fleet import FleetModel, separate
from models.mip_tour import is_symmetric


def check_optimal(inst: Instance, sol: Solution, objective: str, optimum: float) -> None:
    validate(inst, sol)
    ex = sol.extra
    assert ex["subtour"] == "tour"
    assert ex["status"] == "optimal"
    value = evaluate(inst, sol).value(objective)
    assert sol.values[objective] == pytest.approx(value, rel=1e-12)
    assert value == pytest.approx(optimum, rel=1e-6, abs=1e-9)
    assert ex["bound"] <= optimum * (1 + 1e-6) + 1e-9


@pytest.mark.parametrize("objective", ["fuel", "time"])
def test_equals_brute_force_on_random_tiny_metric_instances(objective: str) -> None:
    for seed in range(30):
        rng = np.random.default_rng([seed, 733])
        L, M = int(rng.integers(1, 8)), int(rng.integers(1, 4))
        inst = random_matrix_instance(rng, L, M, machines=random_machines(rng, M))
        assert inst.obeys_triangle() and is_symmetric(inst)
        opt = solve_brute(inst, objective).values[objective]
        check_optimal(inst, solve_mip(inst, objective, mip_gap=1e-9, subtour="tour"), objective, opt)


@pytest.mark.parametrize("objective", ["fuel", "time"])
@pytest.mark.parametrize("lines,machines,seeds", [(4, 2, 2), (5, 3, 2), (7, 2, 1)])
def test_equals_brute_force_on_tiny_farms(objective: str, lines: int, machines: int, seeds: int) -> None:
    for seed in range(seeds):
        inst = generate_instance(lines=lines, machines=machines, seed=seed)
        assert is_symmetric(inst) and inst.obeys_triangle()
        opt = solve_brute(inst, objective).values[objective]
        check_optimal(inst, solve_mip(inst, objective, mip_gap=1e-9, subtour="tour"), objective, opt)


@pytest.mark.parametrize("objective", ["fuel", "time"])
def test_one_line_and_more_machines_than_lines(objective: str) -> None:
    rng = np.random.default_rng(11)
    for L, M in ((1, 1), (1, 3), (2, 4), (3, 4)):
        inst = random_matrix_instance(rng, L, M, machines=random_machines(rng, M))
        opt = solve_brute(inst, objective).values[objective]
        sol = solve_mip(inst, objective, mip_gap=1e-9, subtour="tour")
        check_optimal(inst, sol, objective, opt)
        assert sum(1 for r in sol.routes if r) <= L


@pytest.mark.parametrize("objective", ["fuel", "time"])
def test_warm_start_accepted_and_never_worse(objective: str) -> None:
    inst = generate_instance(lines=6, machines=3, seed=4)
    start = Solution((((3, 0), (2, 1)), ((1, 0), (5, 0)), ((6, 0), (4, 1))))
    start_val = evaluate(inst, start).value(objective)
    sol = solve_mip(inst, objective, warm_start=start, mip_gap=1e-9, subtour="tour")
    assert sol.extra["warm_start_accepted"] is True
    assert sol.values[objective] <= start_val * (1 + 1e-12)
    check_optimal(inst, sol, objective, solve_brute(inst, objective).values[objective])
    again = solve_mip(inst, objective, warm_start=sol, mip_gap=1e-9, subtour="tour")
    assert again.extra["warm_start_accepted"] is True
    assert again.values[objective] == pytest.approx(sol.values[objective], rel=1e-9)


def test_start_respects_symmetry_of_identical_machines() -> None:
    inst = generate_instance(lines=6, machines=3, seed=2)
    same = inst.with_machines([inst.machines[0]] * 3)
    fm = FleetModel(same, "time")
    assert [v.rank for v in fm.vehicles] == [0, 1, 2]
    # routes given highest-line-first must come back ordered by lowest line
    vr = fm.vehicle_routes([[(5, 0), (6, 1)], [(3, 0), (4, 0)], [(1, 1), (2, 0)]])
    assert [min(p for p, _ in r) for r in vr] == [1, 3, 5]
    start = Solution(((( 5, 0), (6, 1)), ((3, 0), (4, 0)), ((1, 1), (2, 0))))
    sol = solve_mip(same, "time", warm_start=start, mip_gap=1e-9, subtour="tour")
    assert sol.extra["warm_start_accepted"] is True
    check_optimal(same, sol, "time", solve_brute(same, "time").values["time"])


@pytest.mark.parametrize("objective", ["fuel", "time"])
def test_time_limit_returns_a_valid_plan(objective: str) -> None:
    inst = generate_instance(fields=2, machines=3, seed=23)
    start = Solution((tuple((p, 0) for p in range(1, inst.n_lines + 1)),))
    start_val = evaluate(inst, start).value(objective)
    for limit in (0.0, 0.05):
        sol = solve_mip(inst, objective, time_limit=limit, warm_start=start, subtour="tour")
        validate(inst, sol)
        assert sol.extra["subtour"] == "tour"
        assert sol.extra["status"] == "time_limit"
        assert sol.values[objective] <= start_val * (1 + 1e-12)
        assert sol.extra["bound"] >= lower_bound(inst, objective) * (1 - 1e-9)
    cold = solve_mip(inst, objective, time_limit=0.0, subtour="tour")
    validate(inst, cold)
    assert cold.extra["status"] == "time_limit" and cold.extra["plan_source"] in ("greedy", "mip")


def test_lp_separation_finds_a_fractional_subtour() -> None:
    inst = random_matrix_instance(np.random.default_rng(9), 4, 2)
    fm = FleetModel(inst, "time")
    tm = fm.tm
    pos = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(tm.u, tm.v))}
    x = np.zeros(fm.n_cols)
    # vehicle 0: depot - line 1 - line 2 - depot, and a cycle on lines 3-4 (nodes 2i + a - 1)
    for a, b in [(0, 1), (2, 3), (0, 4), (5, 7), (6, 8)]:
        x[fm.zc(0)[pos[(a, b)]]] = 1.0
    for i in range(1, 5):
        x[fm.ac(0, i)] = 1.0
    x[fm.oc(0)] = 1.0
    cuts = separate(fm, x)
    assert [(k, S) for k, S, _ in cuts] == [(0, frozenset({3, 4}))]
    # connected but fractional: half a route through every line plus half the point above
    y = x.copy()
    y[fm.zc(0)] *= 0.5
    for a, b in [(0, 1), (2, 3), (4, 5), (6, 7), (0, 8)]:
        y[fm.zc(0)[pos[(a, b)]]] += 0.5
    found = separate(fm, y)
    assert any(k == 0 and S == frozenset({3, 4}) for k, S, _ in found)


def test_falls_back_to_the_directed_model_when_d_is_asymmetric() -> None:
    rng = np.random.default_rng(17)
    base = random_matrix_instance(rng, 4, 2)
    p = np.concatenate([[0.0, 0.0], rng.uniform(0.0, 0.5, 2 * base.n_lines)]).reshape(-1, 2)
    d = base.distance + p[None, :, None, :] - p[:, None, :, None]
    inst = Instance("asym", base.line_length, d, base.machines)
    assert inst.obeys_triangle() and not is_symmetric(inst)
    sol = solve_mip(inst, "fuel", mip_gap=1e-9, subtour="tour")
    assert sol.extra["subtour"] != "tour" and sol.extra["status"] == "optimal"
    assert sol.values["fuel"] == pytest.approx(solve_brute(inst, "fuel").values["fuel"], rel=1e-6)
