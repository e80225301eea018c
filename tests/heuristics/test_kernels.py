"""heuristics.kernels: the compiled kernels return exactly what the numpy reference operators return."""

from __future__ import annotations

import numpy as np
import pytest

from heuristics import kernels
from heuristics import operators as op
from heuristics.chromosome import machine_of, random_population
from heuristics.fasteval import population_objective
from heuristics.oga import next_generation, solve_oga
from heuristics.params import OGAParams
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.stopping import Deadline

# the kernels run compiled, or as plain Python (no numba, NUMBA_DISABLE_JIT=1): the same results either way
compiled_only = pytest.mark.skipif(not kernels.AVAILABLE, reason="kernels not compiled")


def cases(seed, n=25):
    """Random instances; every third with machines at random yards and ready times."""
    rng = np.random.default_rng(seed)
    for c in range(n):
        L, M = int(rng.integers(1, 13)), int(rng.integers(1, 7))
        inst = random_matrix_instance(rng, L, M, break_triangle=bool(rng.integers(2)),
                                      yards=int(rng.integers(1, 4)) if c % 3 == 2 else 0,
                                      ready=100.0 if c % 3 == 2 else 0.0)
        yield rng, inst, L, M, random_population(rng, 30, L, M)


def test_crossover_kernel_matches_numpy():
    for rng, _inst, L, M, (li, en, cu) in cases(1):
        l2, e2, c2 = random_population(rng, 30, L, M)
        fb, u = op.draw_crossover(rng, 30, L, M)
        ref = op.crossover_pop(li, en, cu, l2, e2, c2, fb, u)
        got = kernels.crossover_rows(li, en, machine_of(cu, L), l2, e2, machine_of(c2, L), fb, u, M)
        for a, b in zip(ref, got):
            assert np.array_equal(a, b)


def test_transfer_sorting_greedy_kernels_match_numpy():
    for rng, inst, L, M, (li, en, cu) in cases(2):
        i, k, q = op.draw_transfer(rng, cu, L, M)
        k = np.where(rng.random(30) < 0.7, k, -1)
        for a, b in zip(op.transfer_pop(li, en, cu, i, k, q), kernels.transfer_rows(li, en, cu, i, k, q)):
            assert np.array_equal(a, b)
        field = np.asarray(rng.integers(0, 3, L + 1))
        rank = np.asarray(rng.permutation(L + 1))
        km = np.where(rng.random(30) < 0.7, op.draw_machine(rng, cu, L), -1)
        for a, b in zip(op.sorting_pop(li, en, cu, field, rank, km),
                        kernels.sorting_rows(li, en, cu, field, rank, km)):
            assert np.array_equal(a, b)
        assert np.array_equal(op.greedy_pop(li, en, cu, inst.flat_distance, start=inst.start_flat),
                              kernels.greedy_rows(li, en, cu, *kernels.profile_args(inst), inst.start_flat))


def test_objective_kernel_matches_numpy():
    for _rng, inst, _L, _M, (li, en, cu) in cases(3):
        for which, obj in enumerate(("distance", "time", "fuel")):
            got = kernels.objective_rows(li, en, cu, *kernels.profile_args(inst), inst.line_length, inst.idle_speed,
                                         inst.work_speed, inst.idle_fuel, inst.work_fuel, *kernels.placement(inst),
                                         which)
            assert np.allclose(got, population_objective(inst, li, en, cu, obj), rtol=1e-12, atol=1e-9)


def test_one_generation_same_offspring_with_and_without_kernels():
    inst = generate_instance(fields=2, machines=3, seed=4)
    L, M = inst.n_lines, inst.n_machines
    lines, ent, cuts = random_population(np.random.default_rng(0), 60, L, M)
    values = population_objective(inst, lines, ent, cuts, "time")
    a = next_generation(np.random.default_rng(1), inst, OGAParams(), lines, ent, cuts, values, fast=True)
    b = next_generation(np.random.default_rng(1), inst, OGAParams(), lines, ent, cuts, values, fast=False)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)


def test_compiled_oga_reports_its_path():
    inst = generate_instance(fields=1, machines=3, seed=4)
    p = OGAParams(population=20, generations=3)
    fast, slow = solve_oga(inst, "time", p, seed=1, fast=True), solve_oga(inst, "time", p, seed=1, fast=False)
    assert fast.stats.compiled is kernels.AVAILABLE and not slow.stats.compiled
    # each path is reproducible on its own; both take the same random choices, so the plans agree
    assert solve_oga(inst, "time", p, seed=1, fast=True).routes == fast.routes
    assert fast.routes == slow.routes


@compiled_only
def test_loaded_kernels_are_used_under_a_time_limit():
    inst = generate_instance(fields=1, machines=3, seed=5)
    solve_oga(inst, "fuel", OGAParams(population=10, generations=1), seed=0, fast=True)  # loads them
    assert kernels.loads_quickly()
    res = solve_oga(inst, "fuel", OGAParams(population=10, generations=3), seed=0, deadline=Deadline(60.0))
    assert res.stats.compiled
