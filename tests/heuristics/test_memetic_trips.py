"""The memetic search's trip mode (the classic CARP's structure), against enumeration.

A capacitated instance with one machine, one refill site where it starts and ends empty, and a
sum objective is searched on trips (:func:`heuristics.memetic.trip_mode`). References: the
refill programme :func:`instances.plans.refill.place_refills` on the whole giant tour (through
:func:`tests.helpers.split_by_enumeration`: with one machine the best cut of a tour into trips
is the best placement of its stops) for the split, and :func:`tests.helpers.capacitated_optimum`
(every order, each with its optimal stops) for the search, on tiny random CARP-like instances,
metric and not.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from heuristics import memetic_kernels as mk
from heuristics.memetic import MemeticParams, _Engine, solve_memetic, trip_mode
from instances.evaluate import evaluate
from instances.generate.random_matrix import random_matrix_instance, tiny_capacity_instance, with_capacity
from instances.stopping import Deadline
from instances.validate import validate
from tests.helpers import capacitated_optimum, split_by_enumeration

SUMS = ("distance", "fuel")
SEEDS = range(30)
MEMETIC = MemeticParams(iterations=30, population=8, offspring=8)


@functools.cache
def carp(seed: int, n_lines: int | None = None):
    """A tiny classic-CARP-like instance: one machine at the depot, the depot the one refill site, 1.5-3.5
    loads of work; odd seeds break the triangle inequality."""
    rng = np.random.default_rng(9000 + seed)
    L = n_lines if n_lines is not None else int(rng.integers(2, 6))
    inst = random_matrix_instance(rng, L, 1, break_triangle=bool(seed % 2), name=f"carp{seed}")
    return with_capacity(rng, inst, float(rng.uniform(1.5, 3.5)), sites="depot")


@functools.cache
def optimum(seed: int, objective: str) -> float:
    return capacitated_optimum(carp(seed), objective)


def test_trip_mode_is_the_classic_carp_case_only():
    assert trip_mode(carp(0), "distance") and trip_mode(carp(0), "fuel")
    assert not trip_mode(carp(0), "time")  # the makespan adds a stop time per trip: not a sum of trips
    assert not trip_mode(carp(0).without_capacity(), "distance")
    for s in range(12):  # the capacity family's yards, several machines, part loads: the general search
        inst = tiny_capacity_instance(s)
        if trip_mode(inst, "distance"):
            assert inst.n_machines == 1 and inst.sites == (0,) and inst.start_load[0] == 0.0


@pytest.mark.parametrize("objective", SUMS)
def test_trip_split_equals_the_best_stops_of_the_tour(objective):
    """The trip split of random tours (3-7 lines) equals the refill programme's optimum on the whole tour,
    and the kernel state it loads has one trip per route, each within the capacity, costing that value."""
    for seed in SEEDS:
        inst = carp(seed, 3 + seed % 5)
        eng = _Engine(inst, objective, MEMETIC, mk, Deadline(None), np.random.default_rng(seed))
        tour = np.random.default_rng(seed).permutation(np.arange(1, inst.n_lines + 1)).astype(np.int64)
        pieces, value = eng.trip_split(tour)
        want = split_by_enumeration(inst, tour, objective)
        assert value == pytest.approx(want, rel=1e-9, abs=1e-9), (seed, objective)
        mk.load_routes(pieces, tour, eng.S)
        S = eng.S
        assert S[mk.RC][:, mk.COST].sum() == pytest.approx(value, rel=1e-9, abs=1e-9)
        loads = [inst.demand[S[mk.SEQ][r, 1:S[mk.RLEN][r] + 1]].sum() for r in range(eng.M)]
        assert max(loads) <= inst.capacity[0] * (1 + 1e-9)
        # the plan built from the trips is no worse than the trips (its stops placed again)
        ind = eng.snapshot()
        plan = eng.solution(ind)
        validate(inst, plan)
        assert evaluate(inst, plan).value(objective) <= value + 1e-9 * max(1.0, value)


@pytest.mark.parametrize("objective", SUMS)
def test_memetic_trip_mode_reaches_the_optimum_on_30_tiny_carp_instances(objective):
    """Valid plans with their stops, values the evaluator's, never below the optimum, every move scored
    exactly (no mismatch), and optimal on all 30 (as measured)."""
    hits = 0
    for seed in SEEDS:
        inst = carp(seed)
        res = solve_memetic(inst, objective, MEMETIC, seed=seed)
        validate(inst, res.solution)
        assert res.stats.score_mismatches == 0
        got = evaluate(inst, res.solution).value(objective)
        assert got == pytest.approx(res.value, rel=1e-9, abs=1e-9)
        opt = optimum(seed, objective)
        assert got >= opt - 1e-9 * max(1.0, opt)
        hits += got <= opt + 1e-9 * max(1.0, opt)
    assert hits == len(SEEDS)


def test_trip_mode_moves_never_overload_a_trip():
    """On a 30-line instance with about 6 loads, every trip of the searched plan fits the tank, and the
    search keeps its counters honest (no score mismatch)."""
    inst = carp(3, 30)
    res = solve_memetic(inst, "distance", MemeticParams(iterations=20, population=6, offspring=6), seed=3)
    validate(inst, res.solution)
    assert res.stats.score_mismatches == 0
    ev = evaluate(inst, res.solution)
    assert ev.stops is not None and int(ev.stops.sum()) >= 1
