"""models.flow_bound: the arc-flow LP bound is never above the optimum (brute force on tiny random instances)."""

from __future__ import annotations

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.generate.random_matrix import (
    random_matrix_instance,
    tiny_capacity_instance,
    tiny_profile_instance,
    tiny_yards_instance,
)
from instances.stopping import Deadline
from models.bounds import few_working_time, idle_time_bound, lower_bound
from models.brute import solve_brute
from models.flow_bound import FlowParams, flow_bound, flow_classes, makespan_flow_bound
from tests.helpers import capacitated_optimum, capacitated_plans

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


def _tiny(seed: int):
    inst = _family(seed)
    if inst.n_lines > 5:  # the reference enumerates every order and assignment
        inst = random_matrix_instance(np.random.default_rng(seed), 5, 2, break_triangle=bool(seed % 2), yards=1,
                                      ready=60.0)
    return inst


def _check(seed: int, objective: str) -> None:
    inst = _tiny(seed)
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


def _working(plan) -> int:
    return sum(1 for r in plan.routes if r)


@pytest.mark.parametrize("seed", range(12))
def test_min_routes_bounds_the_idle_of_plans_with_that_many_working_machines(seed):
    """flow_bound(..., min_routes=m) is at most the least idle distance of the plans with m or more working
    machines (every plan enumerated), and it rises with m where it is not exact."""
    inst = _tiny(seed)
    evs = [(plan, evaluate(inst, plan)) for plan in capacitated_plans(inst, "distance")]
    prev = 0.0
    for m in range(1, min(inst.n_machines, inst.n_lines) + 1):
        least = min(e.distance_total for p, e in evs if _working(p) >= m)
        fb = flow_bound(inst, "distance", min_routes=m)
        assert fb.status == "optimal" and fb.bound is not None
        assert fb.bound <= least * (1 + 1e-9) + 1e-9, (seed, m, fb.bound, least)
        assert fb.bound >= prev * (1 - 1e-9) - 1e-9  # more routes asked: a smaller set of plans
        prev = fb.bound


@pytest.mark.parametrize("seed", range(12))
def test_idle_and_few_machine_time_bounds_hold_for_every_plan(seed):
    """idle_time_bound(I) with I a plan's own idle distance, and few_working_time(w) with w its working machines,
    are at most that plan's makespan, for every plan of the instance."""
    inst = _tiny(seed)
    for plan in capacitated_plans(inst, "time"):
        e = evaluate(inst, plan)
        assert idle_time_bound(inst, e.distance_total, _working(plan)) <= e.makespan * (1 + 1e-9) + 1e-9
        assert few_working_time(inst, _working(plan)) <= e.makespan * (1 + 1e-9) + 1e-9
    assert few_working_time(inst, 0) == float("inf")


def test_makespan_flow_bound_is_never_above_the_optimum_and_raises_the_combinatorial_one():
    """40 tiny instances (the paper's case, yards and ready times, profiles), with no upper value, the optimum and
    5 % above it: never above the optimum; above the combinatorial bound on most of them."""
    raised = 0
    for seed in range(40):
        inst = _tiny(seed)
        opt = capacitated_optimum(inst, "time")
        for upper in (None, opt, 1.05 * opt):
            b = makespan_flow_bound(inst, upper=upper).bound
            assert b is not None and b <= opt * (1 + 1e-9) + 1e-9, (seed, upper, b, opt)
        raised += makespan_flow_bound(inst, upper=opt).bound > lower_bound(inst, "time") * (1 + 1e-6)
    assert raised >= 20


def test_min_routes_outside_the_fleet_is_refused():
    inst = random_matrix_instance(np.random.default_rng(5), 2, 3)
    for bad in (0, 3):
        with pytest.raises(EdvrpError, match="min_routes"):
            flow_bound(inst, "distance", min_routes=bad)
    assert makespan_flow_bound(tiny_capacity_instance(0)).status == "skipped"


def test_makespan_flow_bound_without_time_is_skipped():
    """No time left: no flow LP, no bound (certify keeps the combinatorial one)."""
    inst = random_matrix_instance(np.random.default_rng(6), 5, 2)
    got = makespan_flow_bound(inst, Deadline(0.0))
    assert got.status == "skipped" and got.bound is None


def test_time_lps_are_the_same_dense_and_sparse(monkeypatch):
    """The time LPs (combinatorial and with the idle row) give the same value built dense and sparse."""
    import models.bounds as bounds_module

    insts = [_tiny(seed) for seed in range(6)]
    dense = [v for i in insts for v in (lower_bound(i, "time"), idle_time_bound(i, 50.0, 1))]
    monkeypatch.setattr(bounds_module, "DENSE_LP_ENTRIES", 0)
    bounds_module._MEMO.clear()
    sparse = [v for i in insts for v in (lower_bound(i, "time"), idle_time_bound(i, 50.0, 1))]
    bounds_module._MEMO.clear()
    assert sparse == pytest.approx(dense, rel=1e-9, abs=1e-9)
