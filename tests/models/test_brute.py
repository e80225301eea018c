"""Brute force (subset DPs) against a naive enumeration of every plan, L <= 4."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.evaluate import batch_evaluate, evaluate
from instances.objectives import OBJECTIVES, objective_index
from instances.random_matrix import random_matrix_instance
from instances.solution import Solution
from instances.validate import validate
from models.brute import solve_brute


def naive_optimum(instance, objective: str) -> tuple[float, Solution]:
    """Enumerate all permutations x entrance vectors x splits (empty routes allowed).

    Splits are the M-1 sorted cut points in 0..L with repetition (a repeated cut
    is an empty route). Scored with the batch evaluator; the best plan is
    re-scored with the scalar evaluator.
    """
    L, M = instance.n_lines, instance.n_machines
    perms = np.array(list(itertools.permutations(range(1, L + 1))), dtype=np.int64)
    ents = np.array(list(itertools.product((0, 1), repeat=L)), dtype=np.int64)
    cuts = np.array(list(itertools.combinations_with_replacement(range(L + 1), M - 1)),
                    dtype=np.int64).reshape(-1 if M > 1 else 1, M - 1)
    P = len(perms) * len(ents) * len(cuts)
    ip, ie, ic = np.unravel_index(np.arange(P), (len(perms), len(ents), len(cuts)))
    vals = batch_evaluate(instance, perms[ip], ents[ie], cuts[ic])[:, objective_index(objective)]
    b = int(vals.argmin())
    best = Solution.from_chromosome(perms[ip[b]], ents[ie[b]], cuts[ic[b]])
    assert np.isclose(evaluate(instance, best).value(objective), vals[b], rtol=1e-12)
    return float(vals[b]), best


CASES = [(L, M, bt) for L in (1, 2, 3, 4) for M in (1, 2, 3, 4) for bt in (False, True)]


@pytest.mark.parametrize("L,M,break_triangle", CASES)
def test_brute_matches_naive_enumeration(L, M, break_triangle):
    rng = np.random.default_rng(1000 * L + 10 * M + break_triangle)
    inst = random_matrix_instance(rng, L, M, break_triangle=break_triangle)
    if break_triangle and L >= 3:
        assert not inst.obeys_triangle()  # the case the matrix format must handle
    for obj in OBJECTIVES:
        sol = solve_brute(inst, obj)
        validate(inst, sol)
        want, _ = naive_optimum(inst, obj)
        got = evaluate(inst, sol).value(obj)
        assert got == pytest.approx(want, rel=1e-9), (obj, sol.routes)
        assert sol.values[obj] == pytest.approx(got, rel=1e-12)
        assert sol.extra["status"] == "optimal"
        assert sol.extra["bound"] == pytest.approx(want, rel=1e-9)
        assert sol.objective == obj and sol.method == "brute"
        assert len(sol.routes) == M


def test_brute_heterogeneous_fleets_many_seeds():
    """Random fleets where machine choice matters (time and fuel), L = 4, M = 2..3."""
    for seed in range(12):
        rng = np.random.default_rng(seed)
        inst = random_matrix_instance(rng, 4, 2 + seed % 2, break_triangle=bool(seed % 3 == 0))
        for obj in ("time", "fuel"):
            want, _ = naive_optimum(inst, obj)
            assert solve_brute(inst, obj).values[obj] == pytest.approx(want, rel=1e-9)


def test_brute_objectives_are_each_optimal_for_their_own_objective():
    rng = np.random.default_rng(7)
    inst = random_matrix_instance(rng, 6, 3)
    sols = {o: solve_brute(inst, o) for o in OBJECTIVES}
    for o in OBJECTIVES:
        for other in OBJECTIVES:
            assert sols[o].values[o] <= sols[other].values[o] * (1 + 1e-12)


def test_brute_distance_needs_one_tour_with_a_metric_and_time_spreads_work():
    """With a metric d, merging two tours through the depot never adds idle distance,
    so the fleet's optimum equals the one-machine optimum; makespan uses >= 2 machines."""
    rng = np.random.default_rng(3)
    inst = random_matrix_instance(rng, 6, 3)
    assert inst.obeys_triangle()
    d = solve_brute(inst, "distance")
    one = solve_brute(inst.with_machines(inst.machines[:1]), "distance")
    assert d.values["distance"] == pytest.approx(one.values["distance"], rel=1e-12)
    t = solve_brute(inst, "time")
    assert sum(1 for r in t.routes if r) >= 2
    assert t.values["time"] < one.values["time"]


@pytest.mark.parametrize("L,M,name", [(9, 2, "L = 9"), (4, 5, "M = 5")])
def test_brute_refuses_large_instances(L, M, name):
    inst = random_matrix_instance(np.random.default_rng(0), L, M)
    with pytest.raises(EdvrpError, match=name):
        solve_brute(inst, "distance")


def test_brute_limit_size_runs_and_is_no_worse_than_a_random_plan():
    rng = np.random.default_rng(11)
    inst = random_matrix_instance(rng, 8, 4, break_triangle=True)
    lines = np.stack([rng.permutation(np.arange(1, 9)) for _ in range(2000)])
    ents = rng.integers(0, 2, (2000, 8))
    cuts = np.sort(rng.integers(0, 9, (2000, 3)), axis=1)
    rand = batch_evaluate(inst, lines, ents, cuts)
    for obj in OBJECTIVES:
        sol = solve_brute(inst, obj)
        validate(inst, sol)
        assert sol.values[obj] <= rand[:, objective_index(obj)].min() * (1 + 1e-12)
