"""The endpoint tour model (models.mip_tour) for distance, alone and through solve_mip."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generator import generate_instance
from instances.instance import Instance
from instances.random_matrix import random_matrix_instance
from instances.solution import Solution
from instances.validate import validate
from models.brute import solve_brute
from models.mip import solve_mip
from models.mip_tour import build_tour, components, is_symmetric, route_edges, separate, walk


def check_optimal(inst: Instance, sol: Solution, optimum: float) -> None:
    validate(inst, sol)
    ex = sol.extra
    assert ex["subtour"] == "tour"
    assert ex["status"] == "optimal"
    value = evaluate(inst, sol).value("distance")
    assert sol.values["distance"] == pytest.approx(value, rel=1e-12)
    assert value == pytest.approx(optimum, rel=1e-6, abs=1e-9)
    assert ex["bound"] <= optimum * (1 + 1e-6) + 1e-9
    assert sum(1 for r in sol.routes if r) == (1 if inst.n_lines else 0)


def test_equals_brute_force_on_random_tiny_metric_instances() -> None:
    for seed in range(32):
        rng = np.random.default_rng([seed, 401])
        inst = random_matrix_instance(rng, int(rng.integers(1, 8)), int(rng.integers(1, 4)))
        assert inst.obeys_triangle() and is_symmetric(inst)
        opt = solve_brute(inst, "distance").values["distance"]
        check_optimal(inst, solve_mip(inst, "distance", mip_gap=1e-9), opt)


@pytest.mark.parametrize("lines", [2, 4, 6, 7])
def test_equals_brute_force_on_tiny_farms(lines: int) -> None:
    for seed in range(3):
        inst = generate_instance(lines=lines, machines=2, seed=seed)
        assert is_symmetric(inst)
        opt = solve_brute(inst, "distance").values["distance"]
        check_optimal(inst, solve_mip(inst, "distance", mip_gap=1e-9), opt)


def test_one_line_uses_both_depot_edges_of_the_line() -> None:
    inst = random_matrix_instance(np.random.default_rng(5), 1, 2)
    d = inst.distance
    best = min(d[0, 1, 0, e] + d[1, 0, 1 - e, 0] for e in (0, 1))
    sol = solve_mip(inst, "distance")
    check_optimal(inst, sol, best)
    assert [r for r in sol.routes if r][0][0][0] == 1


def test_route_edges_and_walk_round_trip() -> None:
    inst = random_matrix_instance(np.random.default_rng(8), 6, 1)
    tm = build_tour(inst)
    route = [(3, 1), (1, 0), (6, 1), (2, 0), (5, 0), (4, 1)]
    z = route_edges(tm, route)
    assert z.sum() == 7  # L + 1 idle edges
    back, others = walk(tm, z)
    assert others == []
    # the walk may leave the depot the other way round: same tour reversed
    reverse = [(p, 1 - e) for p, e in reversed(route)]
    assert back in (route, reverse)
    assert float(tm.cost @ z) == pytest.approx(evaluate(inst, Solution((tuple(route),))).value("distance"))


def test_separation_finds_the_subtours_of_integer_and_fractional_points() -> None:
    inst = random_matrix_instance(np.random.default_rng(9), 4, 1)
    tm = build_tour(inst)
    pos = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(tm.u, tm.v))}

    def edge(x: int, y: int) -> int:
        return pos[tuple(sorted((x, y)))]

    # endpoints: (i, a) -> 2i + a - 1. Depot - line 1 - line 2 - depot, and a cycle lines 3-4.
    z = np.zeros(tm.u.size)
    for x, y in [(0, 1), (2, 3), (4, 0), (5, 7), (6, 8)]:
        z[edge(x, y)] = 1.0
    assert components(tm, z) == [frozenset({3, 4})]
    back, others = walk(tm, z)
    assert sorted(p for p, _ in back) == [1, 2] and [sorted(c) for c in others] == [[3, 4]]
    # connected but fractional: half a tour through every line, half the point above;
    # lines {3, 4} are then joined to the rest by a cut of weight 1 < 2
    y = 0.5 * (route_edges(tm, [(1, 0), (2, 0), (3, 0), (4, 0)]) + z)
    assert components(tm, y) == []
    assert frozenset({3, 4}) in separate(tm, y)


def test_warm_start_accepted_and_never_worse() -> None:
    inst = generate_instance(lines=7, machines=3, seed=4)
    start = Solution((((3, 0), (2, 1)), ((1, 0), (7, 1), (5, 0)), ((6, 0), (4, 1))))
    start_val = evaluate(inst, start).value("distance")
    sol = solve_mip(inst, "distance", warm_start=start, mip_gap=1e-9)
    assert sol.extra["warm_start_accepted"] is True
    assert sol.values["distance"] <= start_val * (1 + 1e-12)
    check_optimal(inst, sol, solve_brute(inst, "distance").values["distance"])
    # an optimal start comes back with its value
    again = solve_mip(inst, "distance", warm_start=sol, mip_gap=1e-9)
    assert again.extra["warm_start_accepted"] is True
    assert again.values["distance"] == pytest.approx(sol.values["distance"], rel=1e-9)


def test_time_limit_returns_a_valid_plan() -> None:
    inst = generate_instance(fields=2, machines=3, seed=23)
    start = Solution((tuple((p, 0) for p in range(1, inst.n_lines + 1)),))
    start_val = evaluate(inst, start).value("distance")
    for limit in (0.0, 0.01):
        sol = solve_mip(inst, "distance", time_limit=limit, warm_start=start)
        validate(inst, sol)
        assert sol.extra["subtour"] == "tour"
        assert sol.extra["status"] == "time_limit"
        assert sol.values["distance"] <= start_val * (1 + 1e-12)
    cold = solve_mip(inst, "distance", time_limit=0.0)
    validate(inst, cold)
    assert cold.extra["status"] == "time_limit" and cold.extra["plan_source"] == "greedy"


def test_falls_back_when_d_is_asymmetric_or_not_metric() -> None:
    rng = np.random.default_rng(17)
    base = random_matrix_instance(rng, 5, 2)
    # a potential shift d'(u, v) = d(u, v) + p(v) - p(u) keeps the triangle inequality
    # and makes d asymmetric
    p = np.concatenate([[0.0, 0.0], rng.uniform(0.0, 0.5, 2 * base.n_lines)]).reshape(-1, 2)
    d = base.distance + p[None, :, None, :] - p[:, None, :, None]
    inst = Instance("asym", base.line_length, d, base.machines)
    assert inst.obeys_triangle() and not is_symmetric(inst)
    sol = solve_mip(inst, "distance", mip_gap=1e-9)
    assert sol.extra["subtour"] != "tour" and sol.extra["status"] == "optimal"
    assert sol.values["distance"] == pytest.approx(solve_brute(inst, "distance").values["distance"], rel=1e-6)
    broken = random_matrix_instance(np.random.default_rng(3), 5, 2, break_triangle=True)
    assert not broken.obeys_triangle() and is_symmetric(broken)
    assert solve_mip(broken, "distance").extra["subtour"] != "tour"
