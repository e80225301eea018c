"""OGA, its variants and rand: valid plans, reproducibility, history, quality against brute force."""

from __future__ import annotations

import numpy as np
import pytest

from heuristics.baselines import oga_evaluations, solve_rand, solve_variant
from heuristics.chromosome import random_population
from heuristics.fasteval import population_objective, population_values
from heuristics.oga import roulette, solve_oga
from heuristics.params import OGAParams
from instances.errors import EdvrpError
from instances.evaluate import batch_evaluate, evaluate
from instances.generator import generate_instance
from instances.objectives import OBJECTIVES
from instances.random_matrix import random_matrix_instance
from instances.validate import validate
from models.brute import solve_brute

SMALL = OGAParams(population=30, generations=15)
METHODS = ("oga", "ga-no-order", "oga-greedy", "oga-sort", "rand")


def run(method, inst, objective, seed=0, params=SMALL):
    if method == "rand":
        return solve_rand(inst, objective, plans=500, rng=seed)
    return solve_variant(inst, objective, method, params, seed)


@pytest.fixture(scope="module")
def farm():
    return generate_instance(fields=4, machines=5, seed=3)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("shape", [(1, 1), (2, 1), (5, 1), (3, 5), (6, 3)])
def test_valid_plans_on_tiny_instances(method, shape):
    L, M = shape
    inst = random_matrix_instance(np.random.default_rng(L * 10 + M), L, M, break_triangle=L > 3)
    for objective in OBJECTIVES:
        sol = run(method, inst, objective)
        validate(inst, sol)
        assert len(sol.routes) == M
        assert sol.values == evaluate(inst, sol).values
        assert sol.objective == objective and sol.method == method


@pytest.mark.parametrize("method", METHODS)
def test_valid_plans_on_paper_size_farm(method, farm):
    for objective in OBJECTIVES:
        sol = run(method, farm, objective)
        validate(farm, sol)
        assert sol.values == pytest.approx(evaluate(farm, sol).values)


def test_more_machines_than_lines_on_a_generated_farm():
    inst = generate_instance(lines=3, machines=6, seed=1)
    for method in METHODS:
        sol = run(method, inst, "time")
        validate(inst, sol)
        assert sum(1 for r in sol.routes if r) <= 3


@pytest.mark.parametrize("method", METHODS)
def test_same_seed_same_plan(method, farm):
    a = run(method, farm, "fuel", seed=7)
    b = run(method, farm, "fuel", seed=7)
    c = run(method, farm, "fuel", seed=8)
    assert a.routes == b.routes and a.values == b.values
    assert a.routes != c.routes
    if method != "rand":
        assert a.extra["history"] == b.extra["history"]


def test_generator_object_and_int_seed_agree(farm):
    a = solve_oga(farm, "time", SMALL, 5)
    b = solve_oga(farm, "time", SMALL, np.random.default_rng(5))
    assert a.routes == b.routes and a.seed == 5


def test_history_is_monotone_and_ends_at_the_returned_value(farm):
    sol = solve_oga(farm, "distance", OGAParams(population=40, generations=30), 1)
    h = np.array(sol.extra["history"])
    assert h.size == 31 and sol.extra["generations"] == 30
    assert (np.diff(h) <= 1e-9).all()
    assert h[-1] == pytest.approx(sol.values["distance"])
    assert h[-1] < h[0]
    assert sol.extra["evaluations"] == oga_evaluations(OGAParams(population=40, generations=30))


def test_zero_generations_is_best_of_initial_population(farm):
    sol = solve_oga(farm, "time", OGAParams(population=50, generations=0), 4)
    lines, ent, cuts = random_population(np.random.default_rng(4), 50, farm.n_lines, farm.n_machines)
    assert sol.values["time"] == pytest.approx(batch_evaluate(farm, lines, ent, cuts)[:, 1].min())


def test_time_limit_bounds_the_run(farm):
    sol = solve_oga(farm, "time", OGAParams(generations=10_000, time_limit=0.2), 0)
    assert sol.extra["generations"] < 10_000
    validate(farm, sol)


def test_oga_beats_rand_on_every_objective(farm):
    params = OGAParams(population=100, generations=60)
    for objective in OBJECTIVES:
        oga = solve_oga(farm, objective, params, 0).values[objective]
        rnd = solve_rand(farm, objective, plans=oga_evaluations(params), rng=0).values[objective]
        assert oga < rnd


def test_rand_budgets_and_errors(farm):
    sol = solve_rand(farm, "time", plans=2500, rng=1)
    assert sol.extra["plans"] == 2500
    more = solve_rand(farm, "time", plans=5000, rng=1)
    assert more.values["time"] <= sol.values["time"]  # same stream, longer: never worse
    timed = solve_rand(farm, "time", seconds=0.0, rng=1)
    assert timed.extra["plans"] >= 1
    with pytest.raises(EdvrpError, match="budget"):
        solve_rand(farm, "time")
    with pytest.raises(EdvrpError, match="plans"):
        solve_rand(farm, "time", plans=0)
    with pytest.raises(EdvrpError, match="variant"):
        solve_variant(farm, "time", "oga-plus")


def test_fast_evaluator_agrees_with_the_one_evaluator():
    rng = np.random.default_rng(9)
    for _ in range(60):
        L, M = int(rng.integers(1, 15)), int(rng.integers(1, 8))
        inst = random_matrix_instance(rng, L, M, break_triangle=bool(rng.integers(2)))
        li, en, cu = random_population(rng, 40, L, M)
        ref = batch_evaluate(inst, li, en, cu)
        assert np.allclose(population_values(inst, li, en, cu), ref, rtol=1e-12, atol=1e-9)
        assert np.allclose(population_objective(inst, li, en, cu, "t"), ref[:, 1], rtol=1e-12)


def test_roulette_prefers_fit_plans():
    rng = np.random.default_rng(0)
    idx = roulette(rng, np.array([1.0, 4.0]), 100_000)
    # fitness 1 vs 1/4: probabilities 0.8 and 0.2
    assert abs((idx == 0).mean() - 0.8) < 0.01
    assert (roulette(rng, np.array([3.0, 0.0, 2.0]), 50) == 1).all()  # a perfect plan takes all


def _oracle(params, farms=30):
    hits, worst = 0, 0.0
    for k in range(farms):
        L, M = 3 + k % 4, 1 + (k // 4) % 3
        inst = generate_instance(lines=L, machines=M, seed=100 + k)
        objective = OBJECTIVES[k % 3]
        best = solve_brute(inst, objective).values[objective]
        got = solve_oga(inst, objective, params, k).values[objective]
        assert got >= best - 1e-9 * max(best, 1.0)  # brute force is exact
        gap = (got - best) / best
        hits += gap <= 1e-9
        worst = max(worst, gap)
    return hits, worst


def test_oga_finds_the_brute_force_optimum_on_tiny_farms():
    # a reduced budget (the paper's 200 x 200 is the slow test below) is enough for L <= 6
    hits, worst = _oracle(OGAParams(population=80, generations=60))
    assert hits >= 27 and worst <= 0.05


@pytest.mark.slow
def test_oga_paper_config_finds_the_brute_force_optimum_on_tiny_farms():
    hits, worst = _oracle(OGAParams())
    assert hits >= 27 and worst <= 0.05
