"""models.brute: the subset DPs against a naive enumeration of every plan (L <= 4) and by hand."""

from __future__ import annotations

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.evaluate import batch_evaluate, evaluate
from instances.generate.random_matrix import random_matrix_instance
from instances.objectives import OBJECTIVES, objective_index
from instances.result import Status
from instances.stopping import Deadline
from instances.validate import validate
from models.brute import BruteStats, solve_brute
from tests.helpers import naive_optimum

CASES = [(L, M, bt) for L in (1, 2, 3, 4) for M in (1, 2, 3, 4) for bt in (False, True)]


@pytest.mark.parametrize("L,M,break_triangle", CASES)
def test_brute_matches_naive_enumeration(L, M, break_triangle):
    rng = np.random.default_rng(1000 * L + 10 * M + break_triangle)
    inst = random_matrix_instance(rng, L, M, break_triangle=break_triangle)
    if break_triangle and L >= 3:
        assert not inst.obeys_triangle()  # the case the matrix format must handle
    for obj in OBJECTIVES:
        res = solve_brute(inst, obj)
        validate(inst, res.solution)
        want, _ = naive_optimum(inst, obj)
        got = evaluate(inst, res.solution).value(obj)
        assert got == pytest.approx(want, rel=1e-9), (obj, res.routes)
        assert res.value == res.values[obj] == pytest.approx(got, rel=1e-12)
        assert res.status == Status.OPTIMAL
        assert res.bound == pytest.approx(want, rel=1e-9) and res.bound == res.value and res.gap == 0.0
        assert isinstance(res.stats, BruteStats) and res.stats.dp_value == pytest.approx(got, rel=1e-9)
        assert res.objective == obj and res.method == "brute" and res.solution.method == "brute"
        assert res.warm_start_accepted is None
        assert len(res.routes) == M


YARD_CASES = [(L, M, bt, Y) for L in (1, 2, 3, 4) for M in (1, 2, 3) for bt in (False, True) for Y in (1, 3)]


@pytest.mark.parametrize("L,M,break_triangle,yards", YARD_CASES)
def test_brute_matches_naive_enumeration_with_yards_and_ready_times(L, M, break_triangle, yards):
    """Held-Karp per (start, end) pair: machines at random yards with random ready times."""
    rng = np.random.default_rng(5000 + 1000 * L + 10 * M + 2 * yards + break_triangle)
    inst = random_matrix_instance(rng, L, M, break_triangle=break_triangle, yards=yards, ready=200.0)
    assert not inst.paper_case
    for obj in OBJECTIVES:
        res = solve_brute(inst, obj)
        want, _ = naive_optimum(inst, obj)
        got = evaluate(inst, res.solution).value(obj)
        assert got == pytest.approx(want, rel=1e-9), (obj, res.routes)
        assert res.stats.dp_value == pytest.approx(got, rel=1e-9)
        assert res.status == Status.OPTIMAL and res.bound == res.value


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


def test_brute_takes_the_common_keywords_and_refuses_a_warm_start_or_params():
    inst = random_matrix_instance(np.random.default_rng(0), 4, 2)
    res = solve_brute(inst, "time", seed=3, deadline=Deadline(60.0))
    assert res.value == solve_brute(inst, "time").value and res.status == Status.OPTIMAL
    with pytest.raises(EdvrpError, match="warm_start: method 'brute' does not use a warm start"):
        solve_brute(inst, "time", warm_start=res.solution)
    with pytest.raises(EdvrpError, match="params: brute force takes no parameters"):
        solve_brute(inst, "time", object())


def test_brute_limit_size_runs_and_is_no_worse_than_a_random_plan():
    rng = np.random.default_rng(11)
    inst = random_matrix_instance(rng, 8, 4, break_triangle=True)
    lines = np.stack([rng.permutation(np.arange(1, 9)) for _ in range(2000)])
    ents = rng.integers(0, 2, (2000, 8))
    cuts = np.sort(rng.integers(0, 9, (2000, 3)), axis=1)
    rand = batch_evaluate(inst, lines, ents, cuts)
    for obj in OBJECTIVES:
        sol = solve_brute(inst, obj)
        validate(inst, sol.solution)
        assert sol.values[obj] <= rand[:, objective_index(obj)].min() * (1 + 1e-12)


def test_brute_optimum_by_hand(hand):
    """Optima worked out by hand over all plans of the hand example (tests.helpers.hand_instance).

    distance: the best single tours are (1,0),(2,1) and (2,0),(1,1) with 35;
      any split costs 40 + 60 = 100, so s* = 35.
    time: M1 alone 82, M2 alone 35/4 + 150 = 158.75; M1 line 1 (40/5 + 100/2 = 58)
      with M2 line 2 (60/4 + 50 = 65) gives 65; the other split gives 110: t* = 65.
    fuel: M1 alone 0.778; M2 alone 35/4*0.005 + 150*0.008 = 1.24375;
      splits 0.532 + 0.475 = 1.007 and 0.298 + 0.85 = 1.148: c* = 0.778.
    """
    assert solve_brute(hand, "distance").values["distance"] == pytest.approx(35.0)
    t = solve_brute(hand, "time")
    assert t.values["time"] == pytest.approx(65.0)
    assert [[p for p, _ in r] for r in t.routes] == [[1], [2]]
    f = solve_brute(hand, "fuel")
    assert f.values["fuel"] == pytest.approx(0.778)
    assert f.routes[1] == () and sorted(p for p, _ in f.routes[0]) == [1, 2]
