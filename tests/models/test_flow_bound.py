"""models.flow_bound: the arc-flow LP bound is never above the optimum (brute force on tiny random instances)."""

from __future__ import annotations

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.generate.random_matrix import (
    random_matrix_instance,
    tiny_capacity_instance,
    tiny_profile_instance,
    tiny_yards_instance,
)
from instances.stopping import Deadline
from models.brute import solve_brute
from models.flow_bound import FlowParams, flow_bound, flow_classes
from tests.helpers import capacitated_optimum

OBJECTIVES = ("distance", "fuel")


def _family(seed: int):
    """Seeds cycle: the paper's case (metric or not), yards with ready times and mixed fleets, two profiles."""
    if seed % 3 == 0:
        rng = np.random.default_rng([seed, 28])
        return random_matrix_instance(rng, int(rng.integers(2, 6)), int(rng.integers(1, 4)),
                                      break_triangle=bool(seed % 2))
    if seed % 3 == 1:
        return tiny_yards_instance(seed)
    return tiny_profile_instance(seed)


def _check(seed: int, objective: str) -> None:
    inst = _family(seed)
    if inst.n_lines > 5:  # the reference enumerates every order and assignment
        inst = random_matrix_instance(np.random.default_rng(seed), 5, 2, break_triangle=bool(seed % 2), yards=1,
                                      ready=60.0)
    opt = capacitated_optimum(inst, objective)
    fb = flow_bound(inst, objective)
    assert fb.status == "optimal" and fb.bound is not None
    assert fb.bound <= opt * (1 + 1e-9) + 1e-9, (seed, objective, fb, opt)
    assert fb.lp == pytest.approx(fb.bound, rel=1e-6, abs=1e-6)  # pricing ended: the bound is the LP's value
    # a round cut short is still a bound (the Lagrangian one)
    early = flow_bound(inst, objective, params=FlowParams(max_rounds=1, neighbours=1))
    assert early.bound is None or early.bound <= fb.bound * (1 + 1e-9) + 1e-9


@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("seed", range(8))
def test_flow_bound_is_never_above_the_optimum(seed, objective):
    _check(seed, objective)


@pytest.mark.slow
@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("seed", range(8, 40))
def test_flow_bound_is_never_above_the_optimum_many_seeds(seed, objective):
    _check(seed, objective)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_one_line_is_exact(objective):
    """One line: the LP's only route is the optimum (the line, each way, and the cheapest machine)."""
    inst = random_matrix_instance(np.random.default_rng(3), 1, 3, yards=2, ready=10.0)
    fb = flow_bound(inst, objective)
    assert fb.bound == pytest.approx(solve_brute(inst, objective).value, rel=1e-6)


def test_cuts_lift_the_bound_and_stay_below_the_optimum():
    """Twelve lines, one machine: the subtour cuts raise the LP above the bare assignment relaxation."""
    inst = random_matrix_instance(np.random.default_rng(12), 12, 1)
    bare = flow_bound(inst, "distance", params=FlowParams(cuts=False))
    cut = flow_bound(inst, "distance")
    assert cut.cuts > 0 and cut.bound > bare.bound
    assert bare.status == cut.status == "optimal"
    from heuristics.memetic import solve_memetic

    assert cut.bound <= solve_memetic(inst, "distance", deadline=Deadline(2.0)).value * (1 + 1e-9)


def test_classes_are_a_relaxation():
    """Fuel: a machine's class has rates no larger than its own; distance: one class per start, end, profile."""
    inst = tiny_profile_instance(3)
    for fc in flow_classes(inst, "fuel", max_classes=1):
        for k in fc.machines:
            assert fc.idle_rate <= inst.idle_fuel[k] / inst.idle_speed[k] * (1 + 1e-12)
            assert fc.work_rate <= inst.work_fuel[k] / inst.work_speed[k] * (1 + 1e-12)
            assert (fc.start, fc.end, fc.profile) == (inst.start_flat[k], inst.end_flat[k], inst.profile_of(k))
    dist = flow_classes(inst, "distance")
    assert sorted(k for fc in dist for k in fc.machines) == list(range(inst.n_machines))
    assert len({(fc.start, fc.end, fc.profile) for fc in dist}) == len(dist)


def test_skips_and_bad_input():
    inst = random_matrix_instance(np.random.default_rng(4), 4, 2)
    with pytest.raises(EdvrpError, match="objective"):
        flow_bound(inst, "time")
    assert flow_bound(inst, "distance", deadline=Deadline(0.0)).bound is None
    assert flow_bound(tiny_capacity_instance(1), "distance").status == "skipped"
    with pytest.raises(EdvrpError, match="neighbours"):
        FlowParams(neighbours=0)
