"""The makespan column generation on capacitated instances: its stop terms bound every route's time with its
stops, its bound is never above brute force, its plans are real (stops placed, validated), and without capacity
nothing changes."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generate.random_matrix import tiny_capacity_instance, tiny_profile_instance
from instances.plans.refill import place_refills
from instances.solution import Solution
from models.makespan.colgen import route_times
from models.makespan.pricing import stop_terms
from tests.helpers import capacitated_optimum
from tests.models.makespan.test_bounds import checked_bound


def family(seed: int):
    """The two capacitated tiny families, each with even (metric) and odd (non-metric) seeds (L <= 5: brute
    force)."""
    return tiny_capacity_instance(seed) if seed % 4 < 2 else tiny_profile_instance(seed, capacity=True)


SEEDS = [s for s in range(120) if family(s).n_lines <= 5]


def check(inst, limit: float = 5.0) -> tuple[float, float, bool]:
    """(bound, optimum, whether the column generation ran) after the validity checks."""
    opt = capacitated_optimum(inst, "time")
    res = checked_bound(inst, opt, limit)
    return res.bound, opt, res.stats.colgen is not None


def test_route_times_bound_every_order_with_its_best_stops() -> None:
    # route_times (the master's column times and the pricing's) is at most the route's time with its optimal
    # stops and entrances, for every order of every subset of lines, every machine
    checked = 0
    for seed in SEEDS[:16]:
        inst = family(seed)
        stops = stop_terms(inst)
        if not stops.valid:
            continue
        L = inst.n_lines
        for n in range(1, min(L, 4) + 1):
            for order in itertools.permutations(range(1, L + 1), n):
                for k in range(inst.n_machines):
                    got = place_refills(inst, [(p, 0) for p in order], "time", k)
                    if got is None:
                        assert route_times(inst, tuple((p, 0) for p in order))[k] == np.inf
                        continue
                    lb = route_times(inst, tuple(got.route))  # the same order and entrances, no stops
                    sol = Solution(tuple(got.route if j == k else () for j in range(inst.n_machines)),
                                   refills=tuple(got.stops if j == k else () for j in range(inst.n_machines)))
                    t = evaluate(inst, sol, check=False).time[k]
                    assert lb[k] <= t * (1 + 1e-9) + 1e-9, (inst.name, order, k, lb[k], t)
                    checked += 1
    assert checked > 200


def test_stop_terms_only_on_capacitated_instances() -> None:
    inst = tiny_capacity_instance(0)
    assert stop_terms(inst.without_capacity()) is None
    st = stop_terms(inst)
    assert st is not None and (st.offset <= 0).all() and (st.extra >= 0).all()
    assert (st.extra[:, 0] == 0).all()


def test_bound_never_above_brute_force_on_tiny_capacitated_instances() -> None:
    ran = sum(check(family(s))[2] for s in SEEDS[:8])
    assert ran >= 3  # the column generation ran (valid stop terms) on several of them


@pytest.mark.slow
def test_bound_never_above_brute_force_on_many_tiny_capacitated_instances() -> None:
    results = [check(family(s)) for s in SEEDS[:40]]
    assert len(results) >= 30
    assert sum(r[2] for r in results) >= 15
