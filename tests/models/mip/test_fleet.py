"""models.mip.fleet: the endpoint fleet model for fuel and makespan, alone and through solve_mip(subtour="tour")."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.instance import Instance
from instances.machines import random_machines
from instances.plans.construct import best_split, nearest_tour
from instances.result import Status
from instances.solution import Solution
from instances.stopping import Deadline
from instances.validate import validate
from models.bounds import lower_bound
from models.brute import solve_brute
from models.highs import configured_highs
from models.mip import MipParams, solve_mip
from models.mip.endpoints import is_symmetric
from models.mip.fleet import FleetModel
from models.mip.vehicles import vehicle_routes
from tests.helpers import assert_proven_optimal

TOUR = MipParams(mip_gap=1e-9, subtour="tour")


def check_optimal(inst: Instance, res, objective: str, optimum: float) -> None:
    assert_proven_optimal(inst, res, objective, optimum, model="fleet")
    assert res.stats.subtour == "tour"


@pytest.mark.parametrize("objective", ["fuel", "time"])
def test_equals_brute_force_on_random_tiny_metric_instances(objective: str) -> None:
    for seed in range(30):
        rng = np.random.default_rng([seed, 733])
        L, M = int(rng.integers(1, 8)), int(rng.integers(1, 4))
        inst = random_matrix_instance(rng, L, M, machines=random_machines(rng, M))
        assert inst.obeys_triangle() and is_symmetric(inst)
        opt = solve_brute(inst, objective).values[objective]
        check_optimal(inst, solve_mip(inst, objective, TOUR), objective, opt)


@pytest.mark.parametrize("objective", ["fuel", "time"])
@pytest.mark.parametrize("lines,machines,seeds", [(4, 2, 2), (5, 3, 2), (7, 2, 1)])
def test_equals_brute_force_on_tiny_farms(objective: str, lines: int, machines: int, seeds: int) -> None:
    for seed in range(seeds):
        inst = generate_instance(lines=lines, machines=machines, seed=seed)
        assert is_symmetric(inst) and inst.obeys_triangle()
        opt = solve_brute(inst, objective).values[objective]
        check_optimal(inst, solve_mip(inst, objective, TOUR), objective, opt)


@pytest.mark.parametrize("objective", ["fuel", "time"])
def test_one_line_and_more_machines_than_lines(objective: str) -> None:
    rng = np.random.default_rng(11)
    for L, M in ((1, 1), (1, 3), (2, 4), (3, 4)):
        inst = random_matrix_instance(rng, L, M, machines=random_machines(rng, M))
        opt = solve_brute(inst, objective).values[objective]
        res = solve_mip(inst, objective, TOUR)
        check_optimal(inst, res, objective, opt)
        assert sum(1 for r in res.routes if r) <= L


@pytest.mark.parametrize("objective", ["fuel", "time"])
def test_warm_start_never_worse_and_an_optimal_start_is_accepted(objective: str) -> None:
    inst = generate_instance(lines=6, machines=3, seed=4)
    start = Solution((((3, 0), (2, 1)), ((1, 0), (5, 0)), ((6, 0), (4, 1))))
    start_val = evaluate(inst, start).value(objective)
    greedy_val = best_split(inst, nearest_tour(inst), objective)[1]
    res = solve_mip(inst, objective, TOUR, warm_start=start)
    # the model starts from the better of the warm start and the constructive plan
    assert res.warm_start_accepted is (False if greedy_val < start_val else True)
    assert res.values[objective] <= min(start_val, greedy_val) * (1 + 1e-12)
    check_optimal(inst, res, objective, solve_brute(inst, objective).values[objective])
    again = solve_mip(inst, objective, TOUR, warm_start=res.solution)
    assert again.warm_start_accepted is True
    assert again.values[objective] == pytest.approx(res.values[objective], rel=1e-9)


def test_start_respects_symmetry_of_identical_machines() -> None:
    inst = generate_instance(lines=6, machines=3, seed=2)
    same = inst.with_machines([inst.machines[0]] * 3)
    h, _ = configured_highs()
    fm = FleetModel(same, "time", h, static_bound=lower_bound(same, "time"))
    assert [v.rank for v in fm.vehicles] == [0, 1, 2]
    # routes given highest-line-first must come back ordered by lowest line
    plan = [[(5, 0), (6, 1)], [(3, 0), (4, 0)], [(1, 1), (2, 0)]]
    vr = vehicle_routes(same, "time", fm.vehicles, plan)
    assert [min(p for p, _ in r) for r in vr] == [1, 3, 5]
    x = fm.start_columns(plan)
    assert x[fm.tcol] == pytest.approx(max(fm.static_bound, evaluate(same, Solution(plan)).value("time")))
    # the optimum given highest-line-first is accepted
    opt = solve_brute(same, "time")
    start = Solution(tuple(sorted(opt.routes, key=lambda r: -min((p for p, _ in r), default=0))))
    res = solve_mip(same, "time", TOUR, warm_start=start)
    assert res.warm_start_accepted is True
    check_optimal(same, res, "time", opt.value)


@pytest.mark.parametrize("objective", ["fuel", "time"])
def test_time_limit_returns_a_valid_plan(objective: str) -> None:
    inst = generate_instance(fields=2, machines=3, seed=23)
    start = Solution((tuple((p, 0) for p in range(1, inst.n_lines + 1)),))
    start_val = evaluate(inst, start).value(objective)
    for limit in (0.0, 0.05):
        res = solve_mip(inst, objective, MipParams(subtour="tour"), deadline=Deadline(limit), warm_start=start)
        validate(inst, res.solution)
        assert res.stats.subtour == "tour" and res.stats.model == "fleet"
        assert res.status == Status.TIME_LIMIT
        assert res.values[objective] <= start_val * (1 + 1e-12)
        assert res.bound >= lower_bound(inst, objective) * (1 - 1e-9)
    cold = solve_mip(inst, objective, MipParams(subtour="tour"), deadline=Deadline(0.0))
    validate(inst, cold.solution)
    assert cold.status == Status.TIME_LIMIT and cold.stats.plan_source in ("greedy", "mip")


def test_lp_separation_finds_a_fractional_subtour() -> None:
    inst = random_matrix_instance(np.random.default_rng(9), 4, 2)
    h, _ = configured_highs()
    fm = FleetModel(inst, "time", h)
    pos = fm.graph.index
    x = np.zeros(fm.n_cols)
    # vehicle 0: depot - line 1 - line 2 - depot, and a cycle on lines 3-4 (nodes 2i + a - 1)
    for a, b in [(0, 1), (2, 3), (0, 4), (5, 7), (6, 8)]:
        x[fm.zc(0)[pos[(a, b)]]] = 1.0
    for i in range(1, 5):
        x[fm.ac(0, i)] = 1.0
    x[fm.oc(0)] = 1.0
    cuts = fm.separate(x)
    assert [(k, S) for k, S, _ in cuts] == [(0, frozenset({3, 4}))]
    assert [(k, S) for k, S, _ in fm.subtour_cuts(x)] == [(0, frozenset({3, 4}))]
    plan, _ = fm.read(x)
    assert sorted(p for r in plan for p, _ in r) == [1, 2, 3, 4]  # the cycle's lines repaired into the route
    # connected but fractional: half a route through every line plus half the point above
    y = x.copy()
    y[fm.zc(0)] *= 0.5
    for a, b in [(0, 1), (2, 3), (4, 5), (6, 7), (0, 8)]:
        y[fm.zc(0)[pos[(a, b)]]] += 0.5
    found = fm.separate(y)
    assert any(k == 0 and S == frozenset({3, 4}) for k, S, _ in found)


def test_falls_back_to_the_directed_model_when_d_is_asymmetric() -> None:
    rng = np.random.default_rng(17)
    base = random_matrix_instance(rng, 4, 2)
    p = np.concatenate([[0.0, 0.0], rng.uniform(0.0, 0.5, 2 * base.n_lines)]).reshape(-1, 2)
    d = base.distance + p[None, :, None, :] - p[:, None, :, None]
    inst = Instance("asym", base.line_length, d, base.machines)
    assert inst.obeys_triangle() and not is_symmetric(inst)
    res = solve_mip(inst, "fuel", TOUR)
    assert res.stats.subtour != "tour" and res.stats.model == "directed" and res.status == Status.OPTIMAL
    assert res.values["fuel"] == pytest.approx(solve_brute(inst, "fuel").values["fuel"], rel=1e-6)


def test_distance_is_not_a_fleet_objective() -> None:
    h, _ = configured_highs()
    with pytest.raises(ValueError, match="fuel or time"):
        FleetModel(random_matrix_instance(np.random.default_rng(0), 3, 2), "distance", h)


def test_the_total_idle_row_keeps_fuel_optimal_and_is_below_every_plans_idle() -> None:
    """idle_bound = the one-route distance optimum: a valid row (fuel equals brute force), and no plan idles less."""
    from models.mip.solve import _fuel_with_idle_row

    for seed in range(20):
        rng = np.random.default_rng([seed, 91])
        L, M = int(rng.integers(2, 8)), int(rng.integers(1, 4))
        inst = random_matrix_instance(rng, L, M, machines=random_machines(rng, M),
                                      ready=float(rng.choice([0.0, 30.0])))
        s_star = solve_brute(inst, "distance").value
        best = solve_brute(inst, "fuel")
        assert best.values["distance"] >= s_star * (1 - 1e-9)  # the fuel optimum idles at least s*
        res = solve_mip(inst, "fuel", TOUR, idle_bound=s_star * (1 - 1e-9))
        check_optimal(inst, res, "fuel", best.value)
        assert "total idle" in res.stats.note
        two = _fuel_with_idle_row(inst, TOUR, None, 0, Deadline(30.0), None)
        assert two.value == pytest.approx(best.value, rel=1e-6) and two.bound <= best.value * (1 + 1e-9)
