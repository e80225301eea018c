"""The reach bound of capacitated plans (`models.bounds.reach_idle`, `reach_bound`) and the time LP with stops
(`idle_time_bound` on a capacitated instance): against every plan of tiny instances, and exact on a built one."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generate.random_matrix import tiny_capacity_instance, tiny_profile_instance
from instances.instance import Instance
from instances.machines import Machine
from models.bounds import (
    capacity_bound,
    capacity_terms,
    idle_time_bound,
    least_trips,
    lower_bound,
    reach_bound,
    reach_idle,
)
from tests.helpers import capacitated_plans

OBJECTIVES = ("distance", "time", "fuel")


def _family(seed: int) -> Instance:
    """Tiny capacitated instances of at most 5 lines (the enumeration's limit): the capacity family (the
    paper's case, yards with ready times, sites at yards with stop times, part-loaded machines; metric and
    not), every third one with two distance profiles."""
    for s in range(seed, seed + 400, 40):
        inst = tiny_profile_instance(s, capacity=True) if seed % 3 == 2 else tiny_capacity_instance(s)
        if inst.n_lines <= 5 and inst.capacitated:
            return inst
    raise AssertionError(f"no enumerable instance from seed {seed}")


def _trips(plan, k: int) -> int:
    """Trips with lines of machine k's route: its stops between two of its lines, plus one (0: no lines)."""
    n = len(plan.routes[k])
    return 0 if n == 0 else 1 + sum(1 for after, _ in plan.stops(k) if 1 <= after < n)


def _check(seed: int) -> None:
    inst = _family(seed)
    reach = reach_idle(inst)
    K = least_trips(capacity_terms(inst))
    for objective in OBJECTIVES:
        evs = [(p, evaluate(inst, p)) for p in capacitated_plans(inst, objective)]
        assert evs
        best = min(e.value(objective) for _, e in evs)
        assert reach_bound(inst, objective) <= best * (1 + 1e-9) + 1e-9, (seed, objective)
        assert lower_bound(inst, objective) <= best * (1 + 1e-9) + 1e-9, (seed, objective)
        for plan, ev in evs:
            assert reach <= ev.distance_total * (1 + 1e-9) + 1e-9, (seed, plan)
            if objective != "time":
                continue  # the LP below is the makespan's (its plans carry the makespan's stops)
            working = sum(1 for r in plan.routes if r)
            trips = sum(_trips(plan, k) for k in range(inst.n_machines))
            assert trips >= K, (seed, plan)  # least_trips holds for every plan
            # the time LP with the plan's own idle, working machines and trips has the plan as a point
            got = idle_time_bound(inst, ev.distance_total, working, trips=trips)
            assert got <= ev.makespan * (1 + 1e-9) + 1e-9, (seed, plan, got, ev.makespan)


@pytest.mark.parametrize("seed", range(10))
def test_reach_bound_is_never_above_any_plan(seed):
    _check(seed)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(10, 40))
def test_reach_bound_is_never_above_any_plan_many_seeds(seed):
    _check(seed)


def test_the_family_has_what_the_checks_need():
    insts = [_family(s) for s in range(40)]
    assert any(not i.obeys_triangle() for i in insts) and any(i.obeys_triangle() for i in insts)
    assert any(not i.at_depot for i in insts) and any(i.ready_s.any() for i in insts)
    assert any(i.start_load.any() for i in insts) and any(i.refill_time.any() for i in insts)
    assert any(len(i.sites) > 1 for i in insts) and any(i.has_profiles for i in insts)
    assert sum(reach_idle(i) > 0 for i in insts) >= 20  # the bound says something on most of them


def _far_lines(refill_s: float = 0.0) -> Instance:
    """Two lines 1000 m from the depot (every end), 10 m apart, 100 m long, demand 1 each, one machine with a
    tank of 1: each line is a trip of its own, out 1000 m and back 1000 m."""
    N = 3
    d = np.full((N, N, 2, 2), 1000.0)
    d[1, 2] = d[2, 1] = 10.0
    d[1, 1] = d[2, 2] = 0.0  # never used
    d[0, 0] = 0.0
    m = Machine("m", work_speed=1.0, idle_speed=2.0, work_fuel=0.5, idle_fuel=0.25, capacity=1.0,
                refill_s=refill_s)
    return Instance("far", np.array([0.0, 100.0, 100.0]), d, (m,), line_demand=np.array([0.0, 1.0, 1.0]))


def test_reach_is_exact_where_every_trip_drives_out_and_back():
    """Each of the two trips drives 2000 m: the reach bound is the optimum (4000 m) in every objective, where the
    per-leg capacity bound charges the second trip only its way home and the stop's leg (3010 m)."""
    inst = _far_lines(refill_s=30.0)
    assert reach_idle(inst) == pytest.approx(4000.0)
    assert capacity_bound(inst, "distance") == pytest.approx(3010.0)
    assert least_trips(capacity_terms(inst)) == 2
    opt = {o: min(evaluate(inst, p).value(o) for p in capacitated_plans(inst, o)) for o in OBJECTIVES}
    assert opt["distance"] == pytest.approx(4000.0)
    assert lower_bound(inst, "distance") == pytest.approx(4000.0)
    # fuel: 200 m of work at 0.5 L/s over 1 m/s, 4000 m idle at 0.25 L/s over 2 m/s
    assert reach_bound(inst, "fuel") == pytest.approx(200 * 0.5 + 4000 * 0.125)
    assert reach_bound(inst, "fuel") == pytest.approx(opt["fuel"])
    # time: 200 s of work, 2000 s idle and the one stop's 30 s
    assert reach_bound(inst, "time") == pytest.approx(2230.0, rel=1e-6)
    assert opt["time"] == pytest.approx(2230.0)


def test_no_capacity_no_reach():
    inst = _far_lines()
    plain = Instance("plain", inst.line_length, inst.distance, (inst.machines[0].replace(capacity=None),),
                     line_demand=inst.line_demand)
    assert not plain.capacitated and reach_idle(plain) == 0.0 and reach_bound(plain, "time") == 0.0
