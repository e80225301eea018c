"""heuristics.baselines: rand and OGA's ablation variants -- valid re-scored plans, reproducibility,
budgets, quality against OGA."""

from __future__ import annotations

import numpy as np
import pytest

from heuristics.baselines import RandStats, oga_evaluations, solve_rand, solve_variant
from heuristics.oga import OGAStats, solve_oga
from heuristics.params import OGAParams, RandParams
from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.objectives import OBJECTIVES
from instances.result import Status
from instances.stopping import Deadline
from instances.validate import validate

SMALL = OGAParams(population=30, generations=15)
METHODS = ("oga", "ga-no-order", "oga-greedy", "oga-sort", "rand")


def run(method, inst, objective, seed=0, params=SMALL):
    if method == "rand":
        return solve_rand(inst, objective, RandParams(plans=500), seed=seed)
    return solve_variant(inst, objective, method, params, seed=seed)


@pytest.fixture(scope="module")
def farm():
    return generate_instance(fields=4, machines=5, seed=3)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("shape", [(1, 1), (2, 1), (5, 1), (3, 5), (6, 3)])
def test_valid_plans_on_tiny_instances(method, shape):
    L, M = shape
    inst = random_matrix_instance(np.random.default_rng(L * 10 + M), L, M, break_triangle=L > 3)
    for objective in OBJECTIVES:
        res = run(method, inst, objective)
        validate(inst, res.solution)
        assert len(res.routes) == M
        assert res.values == evaluate(inst, res.solution).values
        assert res.objective == objective and res.method == method and res.solution.method == method
        assert res.status == Status.FEASIBLE and res.bound is None and res.gap is None
        assert isinstance(res.stats, RandStats if method == "rand" else OGAStats)


@pytest.mark.parametrize("method", METHODS)
def test_valid_plans_on_paper_size_farm(method, farm):
    for objective in OBJECTIVES:
        res = run(method, farm, objective)
        validate(farm, res.solution)
        assert res.values == pytest.approx(evaluate(farm, res.solution).values)


def test_more_machines_than_lines_on_a_generated_farm():
    inst = generate_instance(lines=3, machines=6, seed=1)
    for method in METHODS:
        res = run(method, inst, "time")
        validate(inst, res.solution)
        assert sum(1 for r in res.routes if r) <= 3


@pytest.mark.parametrize("method", METHODS)
def test_same_seed_same_plan(method, farm):
    a = run(method, farm, "fuel", seed=7)
    b = run(method, farm, "fuel", seed=7)
    c = run(method, farm, "fuel", seed=8)
    assert a.routes == b.routes and a.values == b.values and a.seed == b.seed == 7
    assert a.routes != c.routes
    if method != "rand":
        assert a.stats.history == b.stats.history


def test_variant_is_oga_with_its_switches(farm):
    for name, params in (("oga", SMALL), ("oga-sort", SMALL.replace(use_sorting=True, use_greedy=False))):
        a = solve_variant(farm, "time", name, SMALL, seed=3)
        b = solve_oga(farm, "time", params, seed=3)
        assert a.routes == b.routes and a.method == name
    # the variant's switches win over those of the given parameters
    assert solve_variant(farm, "time", "ga-no-order", SMALL, seed=3).method == "ga-no-order"


def test_oga_beats_rand_on_every_objective(farm):
    params = OGAParams(population=100, generations=60)
    for objective in OBJECTIVES:
        oga = solve_oga(farm, objective, params, seed=0).values[objective]
        rnd = solve_rand(farm, objective, RandParams(plans=oga_evaluations(params)), seed=0).values[objective]
        assert oga < rnd


def test_rand_budgets_and_errors(farm):
    res = solve_rand(farm, "time", RandParams(plans=2500), seed=1)
    assert res.stats.plans == 2500 and res.status == Status.FEASIBLE and res.method == "rand"
    more = solve_rand(farm, "time", RandParams(plans=5000), seed=1)
    assert more.values["time"] <= res.values["time"]  # same stream, longer: never worse
    timed = solve_rand(farm, "time", RandParams(plans=None), seed=1, deadline=Deadline(0.0))
    assert timed.stats.plans >= 1 and timed.status == Status.TIME_LIMIT
    validate(farm, timed.solution)
    # both budgets: the plan budget when it is reached first
    both = solve_rand(farm, "time", RandParams(plans=300), seed=1, deadline=Deadline(60.0))
    assert both.stats.plans == 300 and both.status == Status.FEASIBLE
    with pytest.raises(EdvrpError, match="budget"):
        solve_rand(farm, "time", RandParams(plans=None))
    with pytest.raises(EdvrpError, match="plans"):
        RandParams(plans=0)
    with pytest.raises(EdvrpError, match="variant"):
        solve_variant(farm, "time", "oga-plus")
    with pytest.raises(EdvrpError, match="warm_start: method 'rand' does not use a warm start"):
        solve_rand(farm, "time", RandParams(plans=10), warm_start=res.solution)


def test_default_rand_budget_is_ogas_paper_budget():
    assert RandParams().plans == oga_evaluations(OGAParams()) == 40_200
