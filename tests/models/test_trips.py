"""The capacitated trip bound: never above the optimum, its pricing against enumeration of trips."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from instances.formats.carp import read_carp
from instances.generate.random_matrix import tiny_capacity_instance
from models.trips import TripBoundParams, trip_bound
from models.trips.bound import trip_classes
from models.trips.pricing import price, price_ng, trip_cost
from tests.helpers import CARP, capacitated_optimum

SEEDS = [s for s in range(40) if tiny_capacity_instance(s).n_lines <= 5]


@pytest.mark.parametrize("objective", ["distance", "fuel"])
@pytest.mark.parametrize("ng", [8, 0])
def test_the_trip_bound_is_never_above_the_optimum(objective: str, ng: int) -> None:
    gaps = []
    for seed in SEEDS:
        inst = tiny_capacity_instance(seed)
        got = trip_bound(inst, objective, params=TripBoundParams(ng=ng))
        best = capacitated_optimum(inst, objective)
        assert got.converged and got.bound is not None
        assert got.bound <= best * (1 + 1e-9) + 1e-9
        gaps.append((best - got.bound) / best)
    assert len(gaps) >= 25
    assert float(np.mean(gaps)) < 0.2  # the bound is not trivial (0.05 measured with ng = 8)


def _elementary_trips(cls, L: int):
    """Every elementary trip of a class (lines in any order and direction) within its capacity."""
    for n in range(1, L + 1):
        for lines in itertools.permutations(range(1, L + 1), n):
            if sum(int(cls.units[p - 1]) for p in lines) > cls.capacity:
                continue
            for ent in itertools.product((0, 1), repeat=n):
                yield tuple(zip(lines, ent))


@pytest.mark.parametrize("seed", SEEDS[:12])
def test_pricing_is_a_relaxation_of_the_elementary_trips(seed: int) -> None:
    inst = tiny_capacity_instance(seed)
    rng = np.random.default_rng(seed)
    pi = rng.uniform(0, 2, inst.n_lines) * float(inst.flat_distance.max())
    for cls in trip_classes(inst, "fuel"):
        want = min(trip_cost(cls, t) - sum(pi[p - 1] for p, _ in t) for t in _elementary_trips(cls, inst.n_lines))
        ng_all, _ = price_ng(cls, pi, ng=inst.n_lines)  # memory of every line: exactly the elementary trips
        assert ng_all == pytest.approx(want, rel=1e-9, abs=1e-9)
        ng2, trips = price_ng(cls, pi, ng=2)
        q, _ = price(cls, pi)
        assert q <= ng_all + 1e-9 and ng2 <= ng_all + 1e-9  # both relax the elementary trips
        for t in trips:
            assert t.reduced_cost == pytest.approx(t.cost - sum(pi[p - 1] for p, _ in t.steps), rel=1e-9, abs=1e-9)


def test_gdb1_bound_stands_below_its_known_optimum() -> None:
    """gdb1 (CARPLIB; optimum 316 = required cost 252 + idle 64): the bound is valid and not weak."""
    inst = read_carp(CARP / "gdb1.dat", capacitated=True)
    got = trip_bound(inst, "distance")
    assert got.converged
    total = got.bound + float(inst.line_length[1:].sum())
    assert 280 <= total <= 316
