"""heuristics.oga: the run (history, budgets, deadline, interrupt, warm start), roulette, quality vs brute force."""

from __future__ import annotations

import numpy as np
import pytest

from heuristics.baselines import oga_evaluations
from heuristics.chromosome import random_population
from heuristics.oga import OGAStats, roulette, solve_oga
from heuristics.params import OGAParams
from instances.evaluate import batch_evaluate, evaluate
from instances.generate.generator import generate_instance
from instances.objectives import OBJECTIVES
from instances.result import Status
from instances.stopping import Deadline, clear_interrupt, request_interrupt
from instances.validate import validate
from models.brute import solve_brute

SMALL = OGAParams(population=30, generations=15)


@pytest.fixture(scope="module")
def farm():
    return generate_instance(fields=4, machines=5, seed=3)


def test_same_seed_same_plan_and_the_seed_is_reported(farm):
    a = solve_oga(farm, "time", SMALL, seed=5)
    b = solve_oga(farm, "time", SMALL, seed=5)
    assert a.routes == b.routes and a.seed == b.seed == 5
    assert a.method == "oga" and a.status == Status.FEASIBLE and a.bound is None and a.gap is None
    assert solve_oga(farm, "time", SMALL).seed == 0  # the default seed


def test_history_is_monotone_and_ends_at_the_returned_value(farm):
    res = solve_oga(farm, "distance", OGAParams(population=40, generations=30), seed=1)
    assert isinstance(res.stats, OGAStats)
    h = np.array(res.stats.history)
    assert h.size == 31 and res.stats.generations == 30
    assert (np.diff(h) <= 1e-9).all()
    assert h[-1] == pytest.approx(res.values["distance"])
    assert h[-1] < h[0]
    assert res.stats.evaluations == oga_evaluations(OGAParams(population=40, generations=30))
    assert res.status == Status.FEASIBLE and res.warm_start_accepted is None


def test_zero_generations_is_best_of_initial_population(farm):
    res = solve_oga(farm, "time", OGAParams(population=50, generations=0), seed=4)
    lines, ent, cuts = random_population(np.random.default_rng(4), 50, farm.n_lines, farm.n_machines)
    assert res.values["time"] == pytest.approx(batch_evaluate(farm, lines, ent, cuts)[:, 1].min())
    assert res.stats.history == (pytest.approx(res.value),) and res.stats.generations == 0


def test_time_limit_bounds_the_run(farm):
    res = solve_oga(farm, "time", OGAParams(generations=10_000), seed=0, deadline=Deadline(0.2))
    assert res.stats.generations < 10_000 and len(res.stats.history) == res.stats.generations + 1
    assert res.status == Status.TIME_LIMIT
    validate(farm, res.solution)


def test_an_interrupt_stops_at_the_next_generation_with_the_best_plan(farm):
    request_interrupt()
    try:
        res = solve_oga(farm, "fuel", SMALL, seed=0)
    finally:
        clear_interrupt()
    assert res.status == Status.INTERRUPTED and res.stats.generations == 0
    validate(farm, res.solution)
    assert res.value == pytest.approx(res.stats.history[0])


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_warm_start_is_never_lost(objective):
    inst = generate_instance(lines=6, machines=3, seed=8)
    opt = solve_brute(inst, objective)
    for params in (OGAParams(population=10, generations=0), OGAParams(population=10, generations=5)):
        res = solve_oga(inst, objective, params, seed=1, warm_start=opt.solution)
        assert res.warm_start_accepted is True
        assert res.value == pytest.approx(opt.value, rel=1e-12)  # elitism keeps the optimum
    # a short warm start (fewer routes than machines) is padded with machines that stay home
    short = opt.solution.replace(routes=tuple(r for r in opt.routes if r))
    res = solve_oga(inst, objective, OGAParams(population=10, generations=2), seed=2, warm_start=short)
    assert res.value <= evaluate(inst, short).value(objective) * (1 + 1e-12)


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
        got = solve_oga(inst, objective, params, seed=k).values[objective]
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


def test_oga_and_its_numpy_path_with_yards_and_ready_times_against_brute_force():
    """Machines at yards with ready times: OGA's plans are re-scored by the one evaluator, never beat brute
    force, and reach its optimum on most tiny instances.

    Measured while writing (population 80, 60 generations): 19/24 (the five misses within 5 %; the
    paper's 200 x 200 misses 2); the same instances without yards: 22/24.
    """
    from heuristics.baselines import solve_rand
    from heuristics.params import RandParams
    from instances.generate.random_matrix import random_matrix_instance

    params = OGAParams(population=80, generations=60)
    hits, n = 0, 24
    for k in range(n):
        rng = np.random.default_rng(900 + k)
        inst = random_matrix_instance(rng, 3 + k % 4, 1 + (k // 4) % 3, break_triangle=bool(k % 2),
                                      yards=1 + k % 3, ready=150.0)
        objective = OBJECTIVES[k % 3]
        best = solve_brute(inst, objective).values[objective]
        for fast in (True, False):
            res = solve_oga(inst, objective, params, seed=k, fast=fast)
            assert res.values == evaluate(inst, res.solution).values
            assert res.value >= best - 1e-9 * max(best, 1.0)
            hits += fast and res.value <= best * (1 + 1e-9)
        r = solve_rand(inst, objective, RandParams(plans=500), seed=k)
        assert r.values == evaluate(inst, r.solution).values and r.value >= best - 1e-9 * max(best, 1.0)
    assert hits >= 17, f"optimum on {hits}/{n}"


def test_a_time_limit_too_short_to_load_the_kernels_runs_the_numpy_operators():
    """In a fresh process OGA's first call loads its kernels from numba's cache (0.3-0.6 s, scored before the
    deadline is first read): with less than KERNEL_LOAD_S left it runs its numpy operators instead (a 1 s
    certify gave OGA 0.25 s and it ended after 0.62 s), with more it loads them."""
    import subprocess
    import sys

    from heuristics import kernels
    from instances import compiled

    if not compiled.AVAILABLE:
        pytest.skip("numba is disabled: OGA never loads compiled kernels")
    inst = generate_instance(lines=8, machines=2, seed=3)
    assert solve_oga(inst, "time", OGAParams(generations=1)).stats.compiled  # compiled and cached, if not yet
    assert kernels.loads_quickly()
    code = ("from heuristics.oga import solve_oga, KERNEL_LOAD_S; from instances.stopping import Deadline; "
            "from edvrp import generate_instance; inst = generate_instance(lines=8, machines=2, seed=3); "
            "print([solve_oga(inst, 'time', deadline=Deadline(t)).stats.compiled "
            "for t in (0.5 * KERNEL_LOAD_S, 3 * KERNEL_LOAD_S)])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[False, True]"
