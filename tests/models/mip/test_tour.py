"""models.mip.tour: the endpoint tour model for distance, alone and through solve_mip."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.instance import Instance
from instances.plans.construct import best_split, nearest_tour
from instances.result import Status
from instances.solution import Solution
from instances.stopping import Deadline
from instances.validate import validate
from models.brute import solve_brute
from models.highs import configured_highs
from models.mip import MipParams, solve_mip
from models.mip.endpoints import is_symmetric
from models.mip.tour import TourModel
from tests.helpers import assert_proven_optimal

EXACT = MipParams(mip_gap=1e-9)


def check_optimal(inst: Instance, res, optimum: float) -> None:
    assert_proven_optimal(inst, res, "distance", optimum, model="tour")
    assert res.stats.subtour == "tour"
    assert sum(1 for r in res.routes if r) == (1 if inst.n_lines else 0)


def test_equals_brute_force_on_random_tiny_metric_instances() -> None:
    for seed in range(32):
        rng = np.random.default_rng([seed, 401])
        inst = random_matrix_instance(rng, int(rng.integers(1, 8)), int(rng.integers(1, 4)))
        assert inst.obeys_triangle() and is_symmetric(inst)
        opt = solve_brute(inst, "distance").values["distance"]
        check_optimal(inst, solve_mip(inst, "distance", EXACT), opt)


@pytest.mark.parametrize("lines", [2, 4, 6, 7])
def test_equals_brute_force_on_tiny_farms(lines: int) -> None:
    for seed in range(3):
        inst = generate_instance(lines=lines, machines=2, seed=seed)
        assert is_symmetric(inst)
        opt = solve_brute(inst, "distance").values["distance"]
        check_optimal(inst, solve_mip(inst, "distance", EXACT), opt)


def test_one_line_uses_both_depot_edges_of_the_line() -> None:
    inst = random_matrix_instance(np.random.default_rng(5), 1, 2)
    d = inst.distance
    best = min(d[0, 1, 0, e] + d[1, 0, 1 - e, 0] for e in (0, 1))
    res = solve_mip(inst, "distance")
    check_optimal(inst, res, best)
    assert [r for r in res.routes if r][0][0][0] == 1


def test_model_columns_rows_and_cuts() -> None:
    inst = random_matrix_instance(np.random.default_rng(9), 4, 1)
    h, _ = configured_highs()
    tm = TourModel(inst, h)
    g = tm.graph
    assert tm.n_cols == g.n_edges == h.getLp().num_col_ and h.getLp().num_row_ == 2 * 4 + 1  # one degree row a node
    route = [(2, 1), (1, 0), (4, 0), (3, 1)]
    x = tm.start_columns([route])
    assert float(g.cost @ x) == pytest.approx(evaluate(inst, Solution((tuple(route),))).value("distance"))
    plan, cuts = tm.read(x)
    assert cuts == [] and len(plan) == 1 and plan[0] in (route, [(p, 1 - e) for p, e in reversed(route)])
    # a point with the cycle 3-4 apart: cut, and read as one route with the cycle's lines inserted
    z = np.zeros(g.n_edges)
    for a, b in [(0, 1), (2, 3), (4, 0), (5, 7), (6, 8)]:
        z[g.index[tuple(sorted((a, b)))]] = 1.0
    assert tm.subtour_cuts(z) == [frozenset({3, 4})] and tm.separate(z) == [frozenset({3, 4})]
    plan, cuts = tm.read(z)
    assert cuts == [frozenset({3, 4})] and sorted(p for p, _ in plan[0]) == [1, 2, 3, 4]
    idx, val, lo, hi = tm.cut_row(frozenset({3, 4}))
    violated = (z[idx] * val).sum()
    assert violated > hi or violated < lo


def test_warm_start_never_worse_and_an_optimal_start_is_accepted() -> None:
    inst = generate_instance(lines=7, machines=3, seed=4)
    start = Solution((((3, 0), (2, 1)), ((1, 0), (7, 1), (5, 0)), ((6, 0), (4, 1))))
    start_val = evaluate(inst, start).value("distance")
    greedy_val = best_split(inst, nearest_tour(inst), "distance")[1]
    res = solve_mip(inst, "distance", EXACT, warm_start=start)
    # the model starts from the better of the warm start and the constructive plan
    assert res.warm_start_accepted is (False if greedy_val < start_val else True)
    assert res.values["distance"] <= min(start_val, greedy_val) * (1 + 1e-12)
    check_optimal(inst, res, solve_brute(inst, "distance").values["distance"])
    # an optimal start comes back with its value
    again = solve_mip(inst, "distance", EXACT, warm_start=res.solution)
    assert again.warm_start_accepted is True
    assert again.values["distance"] == pytest.approx(res.values["distance"], rel=1e-9)


def test_time_limit_returns_a_valid_plan() -> None:
    inst = generate_instance(fields=2, machines=3, seed=23)
    start = Solution((tuple((p, 0) for p in range(1, inst.n_lines + 1)),))
    start_val = evaluate(inst, start).value("distance")
    for limit in (0.0, 0.01):
        res = solve_mip(inst, "distance", deadline=Deadline(limit), warm_start=start)
        validate(inst, res.solution)
        assert res.stats.subtour == "tour" and res.stats.model == "tour"
        assert res.status == Status.TIME_LIMIT
        assert res.values["distance"] <= start_val * (1 + 1e-12)
    cold = solve_mip(inst, "distance", deadline=Deadline(0.0))
    validate(inst, cold.solution)
    assert cold.status == Status.TIME_LIMIT and cold.stats.plan_source == "greedy"


def test_falls_back_when_d_is_asymmetric_or_not_metric() -> None:
    rng = np.random.default_rng(17)
    base = random_matrix_instance(rng, 5, 2)
    # a potential shift d'(u, v) = d(u, v) + p(v) - p(u) keeps the triangle inequality
    # and makes d asymmetric
    p = np.concatenate([[0.0, 0.0], rng.uniform(0.0, 0.5, 2 * base.n_lines)]).reshape(-1, 2)
    d = base.distance + p[None, :, None, :] - p[:, None, :, None]
    inst = Instance("asym", base.line_length, d, base.machines)
    assert inst.obeys_triangle() and not is_symmetric(inst)
    res = solve_mip(inst, "distance", EXACT)
    assert res.stats.subtour != "tour" and res.stats.model == "directed" and res.status == Status.OPTIMAL
    assert res.values["distance"] == pytest.approx(solve_brute(inst, "distance").values["distance"], rel=1e-6)
    broken = random_matrix_instance(np.random.default_rng(3), 5, 2, break_triangle=True)
    assert not broken.obeys_triangle() and is_symmetric(broken)
    assert solve_mip(broken, "distance").stats.subtour != "tour"
