"""instances.plans.residual: a plan run to time T, the residual instance, the carry-over and the merge.

The invariant of issue 15: every line of the original instance is served exactly once across the done,
committed and new parts, on random instances (yards, ready times, broken triangles), plans, times and
unavailable machines.
"""

from __future__ import annotations

import numpy as np
import pytest

from instances.errors import EdvrpError, InvalidSolution
from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.plans.residual import carry_over, merge, residual_instance, residual_of, same_residual, simulate
from instances.solution import Solution
from models.brute import solve_brute
from tests.helpers import random_plan


def _case(seed: int):
    rng = np.random.default_rng(seed)
    L, M = int(rng.integers(2, 9)), int(rng.integers(1, 5))
    inst = random_matrix_instance(rng, L, M, break_triangle=bool(seed % 2), yards=int(rng.integers(0, 3)),
                                  ready=float(rng.choice([0.0, 80.0])))
    plan = random_plan(rng, inst)
    T = float(rng.uniform(0, 1.1 * evaluate(inst, plan).makespan))
    off = [int(k) for k in range(M) if rng.random() < 0.3]
    return rng, inst, plan, T, off


def _parts(snap):
    return snap.lines("done") + snap.lines("committed"), list(snap.pool)


@pytest.mark.parametrize("seed", range(60))
def test_every_line_is_served_exactly_once_across_done_committed_and_new(seed):
    rng, inst, plan, T, off = _case(seed)
    snap = simulate(inst, plan, T, off)
    taken, pool = _parts(snap)
    assert sorted(taken + pool) == list(range(1, inst.n_lines + 1))  # a partition of the lines
    assert set(snap.lines("dropped")) <= set(pool)
    if not pool or len(off) == inst.n_machines:
        with pytest.raises(EdvrpError, match="nothing left to re-plan|every machine is unavailable"):
            residual_instance(inst, snap)
        return
    res = residual_instance(inst, snap)
    r = res.instance
    assert r.n_lines == len(pool) and list(res.lines) == pool and r.line_ids.tolist() == pool
    assert r.n_machines == inst.n_machines - len(off) and (r.ready_s >= 0).all()
    # a new plan: the carry-over, a random plan and (small residuals) the optimum
    plans = [carry_over(inst, snap, res), random_plan(rng, r)]
    if r.n_lines <= 6 and r.n_machines <= 4:
        plans.append(solve_brute(r, "time").solution)
    for new in plans:
        c = merge(inst, snap, res, new)
        served = [p for route in c.routes for p, _ in route]
        assert sorted(served) == list(range(1, inst.n_lines + 1))
        for k, s in enumerate(snap.machines):  # each machine's route starts with its done and committed steps
            assert c.routes[k][: len(s.done) + len(s.committed)] == s.done + s.committed
            if not s.available:
                assert c.routes[k] == s.done
        assert c.values["time"] >= T - 1e-9 or not snap.available  # nothing new ends before T


@pytest.mark.parametrize("seed", range(30))
def test_without_a_breakdown_the_combined_values_are_the_evaluators(seed):
    """No unavailable machine: the merged plan on the original instance scores what merge says, for any
    new plan; the carry-over gives back the original plan and its values."""
    rng, inst, plan, T, _ = _case(100 + seed)
    snap = simulate(inst, plan, T)
    if not snap.pool:
        return
    res = residual_instance(inst, snap)
    for new in (carry_over(inst, snap, res), random_plan(rng, res.instance)):
        c = merge(inst, snap, res, new)
        ev = evaluate(inst, Solution(c.routes))
        rev = evaluate(res.instance, new)
        for k, s in enumerate(snap.machines):
            new_steps = c.routes[k][len(s.done) + len(s.committed):]
            went_home = s.started and not s.committed and not s.planned  # drove its way home by T
            if went_home and new_steps:  # it drove home, and comes out again for its new lines
                j = res.machines.index(k)
                assert c.idle[k] == pytest.approx(s.idle_m + rev.idle[j], rel=1e-9)
                continue
            assert c.idle[k] == pytest.approx(ev.idle[k], rel=1e-9, abs=1e-9)
            assert c.fuel[k] == pytest.approx(ev.fuel[k], rel=1e-9, abs=1e-12)
            if s.free_s >= T or not new_steps:
                assert c.time[k] == pytest.approx(ev.time[k], rel=1e-9)
            else:  # it finished before T: its new work starts at T, not earlier
                assert c.time[k] > ev.time[k]
    c = merge(inst, snap, res, carry_over(inst, snap, res))
    full = tuple(tuple(r) for r in plan.routes) + ((),) * (inst.n_machines - len(plan.routes))
    assert c.routes == full
    assert c.values == pytest.approx(evaluate(inst, plan).values, rel=1e-9)


def test_the_timing_is_the_evaluators():
    """Each available machine is free at its ready time plus its done and committed legs and lines."""
    for seed in range(20):
        _, inst, plan, T, off = _case(200 + seed)
        snap = simulate(inst, plan, T, off)
        for s in snap.machines:
            m = inst.machines[s.machine]
            if s.available and s.started:
                assert s.free_s == pytest.approx(m.ready_s + s.idle_m / m.idle_speed + s.work_m / m.work_speed)
                assert s.free_s >= T - 1e-9 or not s.planned
            assert s.fuel_l == pytest.approx(s.idle_m / m.idle_speed * m.idle_fuel
                                             + s.work_m / m.work_speed * m.work_fuel)
            if not s.available and s.started:
                assert s.free_s <= T + 1e-9
                assert s.stop is None or 0.0 <= s.stop.fraction <= 1.0


def test_residual_distances_are_copied_from_the_line_ends(hand):
    """M1 drives [(1, 0), (2, 1)]: at T = 60 s it works line 1 (10 m at 5 m/s, then 100 m at 2 m/s until
    52 s), drives to line 2 (5 m, 1 s) and works it until 78 s: line 1 done, line 2 committed."""
    inst = hand
    plan = Solution([[(1, 0), (2, 1)], []])
    snap = simulate(inst, plan, 60.0)
    s1, s2 = snap.machines
    assert s1.done == ((1, 0),) and s1.committed == ((2, 1),) and s1.free_s == pytest.approx(78.0)
    assert s1.position == (2, 0) and snap.pool == ()
    with pytest.raises(EdvrpError, match="nothing left to re-plan"):
        residual_instance(inst, snap)
    # at 30 s (on line 1) with M1 broken down: both lines go to M2, at the depot
    snap = simulate(inst, plan, 30.0, [0])
    s1, s2 = snap.machines
    assert s1.done == () and s1.dropped == 1 and s1.stop.kind == "work"
    assert s1.stop.fraction == pytest.approx((30 - 2) / 50) and s1.idle_m == pytest.approx(10.0)
    assert s1.work_m == pytest.approx(2.0 * 28) and snap.pool == (1, 2)
    res = residual_instance(inst, snap)
    assert res.instance.n_yards == 0 and res.instance.machines[0].name == "M2"
    assert np.array_equal(res.instance.distance, inst.distance)
    # at 20 s M1 (available) works line 1: committed, free at its exit 1b at 52 s; line 2 to re-plan
    snap = simulate(inst, Solution([[(1, 0), (2, 1)], []]), 20.0)
    assert snap.machines[0].committed == ((1, 0),) and snap.pool == (2,)
    res = residual_instance(inst, snap)
    r = res.instance
    assert res.yards == ((1, 1),) and r.start_node.tolist() == [2, 0] and r.end_node.tolist() == [0, 0]
    assert r.ready_s.tolist() == pytest.approx([52.0 - 20.0, 0.0])
    d, dd = inst.distance, r.distance
    assert dd[2, 1, 0, 0] == d[1, 2, 1, 0] == dd[2, 1, 1, 0]  # from 1b into line 2 (new line 1)
    assert dd[1, 2, 1, 0] == d[2, 1, 1, 1] and dd[2, 0, 0, 0] == d[1, 0, 1, 0]
    assert r.line_ids.tolist() == [2] and r.meta["residual"]["yards"] == [[1, 1]]


def test_before_the_ready_time_a_machine_waits_at_its_start():
    inst = random_matrix_instance(np.random.default_rng(5), 4, 2, yards=1, ready=0.0)
    fleet = (inst.machines[0].replace(ready_s=500.0), inst.machines[1])
    inst = inst.with_machines(fleet)
    plan = Solution([[(1, 0), (2, 0)], [(3, 1), (4, 0)]])
    snap = simulate(inst, plan, 100.0)
    s = snap.machines[0]
    assert not s.started and s.done == s.committed == () and s.planned == ((1, 0), (2, 0))
    res = residual_instance(inst, snap)
    m0 = res.instance.machines[0]
    assert m0.ready_s == pytest.approx(400.0) and res.point(m0.start) == (fleet[0].start, 0)


def test_a_replan_of_a_replan_keeps_the_original_line_ids():
    inst = generate_instance(lines=8, machines=3, seed=2)
    plan = solve_brute(inst, "time").solution
    T = evaluate(inst, plan).makespan / 3
    snap = simulate(inst, plan, T, [0])
    res = residual_instance(inst, snap)
    new = carry_over(inst, snap, res)
    snap2 = simulate(res.instance, new, T / 2, [])
    res2 = residual_instance(res.instance, snap2)
    assert set(res2.instance.line_ids.tolist()) <= set(res.instance.line_ids.tolist())
    assert all(res.lines[p - 1] == res.instance.line_ids[p - 1] for p in res2.lines)


def test_a_bad_new_plan_is_refused(hand):
    plan = Solution([[(1, 0), (2, 1)], []])
    snap = simulate(hand, plan, 30.0, [0])
    res = residual_instance(hand, snap)
    with pytest.raises(InvalidSolution, match="line 2 is never served"):
        merge(hand, snap, res, Solution([[(1, 0)]]))


def test_residual_of_finds_the_unavailable_machines_and_refuses_another_time():
    """A residual read back (e.g. from R.json) is recognised: the machines it lacks are the unavailable
    ones; the residual of another time or plan is an EdvrpError naming both."""
    for seed in range(20):
        rng, inst, plan, T, off = _case(seed)
        snap = simulate(inst, plan, T, off)
        try:
            res = residual_instance(inst, snap)
        except EdvrpError:  # nothing left, or nobody available
            continue
        again, res2 = residual_of(inst, plan, T, res.instance)
        assert again.unavailable == snap.unavailable and same_residual(res2.instance, res.instance)
        later = T + 0.5 * (evaluate(inst, plan).makespan - T) + 1.0
        try:
            other = residual_instance(inst, simulate(inst, plan, later, off)).instance
        except EdvrpError:
            continue
        if not same_residual(other, res.instance):
            with pytest.raises(EdvrpError, match="R.json: is not the residual of P.json at --at"):
                residual_of(inst, plan, later, res.instance, where="R.json", plan_name="P.json")


# -- capacity: loads at T, the residual's demands and sites, stops in the merged plan -----------------------
def _capacity_case(seed: int, objective: str = "time"):
    from instances.generate.random_matrix import tiny_capacity_instance
    from instances.plans.refill import refill_plan

    inst = tiny_capacity_instance(seed)
    rng = np.random.default_rng(900 + seed)
    plan = refill_plan(inst, random_plan(rng, inst), objective)
    T = float(rng.uniform(0, 1.1 * evaluate(inst, plan).makespan))
    off = [int(k) for k in range(inst.n_machines) if rng.random() < 0.3]
    return rng, inst, plan, T, off


def _new_plan(rng, r):
    from instances.plans.refill import refill_plan

    return refill_plan(r, random_plan(rng, r), "distance")


@pytest.mark.parametrize("seed", range(40))
def test_capacitated_loads_at_T_and_the_residual_keep_demands_capacities_and_sites(seed):
    from instances.validate import validate

    rng, inst, plan, T, off = _capacity_case(seed)
    snap = simulate(inst, plan, T, off)
    for s in snap.machines:  # the load: demand since the last stop of the done + committed part (or the start)
        steps = s.done + s.committed
        last = max((a for a, _ in s.refills), default=None)
        since = steps[last:] if last is not None else steps
        used = 0.0 if last is not None else float(inst.start_load[s.machine])
        if s.available:
            assert s.load == pytest.approx(used + sum(inst.demand[p] for p, _ in since), abs=1e-9)
            assert s.load <= inst.capacity[s.machine] * (1 + 1e-9)
        assert list(s.refills) == [st for st in plan.stops(s.machine) if st[0] < len(steps)]
    if not snap.pool or len(off) == inst.n_machines:
        return
    res = residual_instance(inst, snap)
    r = res.instance
    assert r.capacitated and r.demand[1:].tolist() == [inst.demand[p] for p in res.lines]
    assert r.capacity.tolist() == [inst.capacity[k] for k in res.machines]
    assert r.refill_time.tolist() == [inst.refill_time[k] for k in res.machines]
    assert r.start_load.tolist() == pytest.approx([snap.machines[k].load for k in res.machines])
    assert [res.point(v)[0] for v in r.sites] == list(inst.sites)  # site nodes remapped like yards
    for new in (carry_over(inst, snap, res, "distance"), _new_plan(rng, r)):
        validate(r, new)
        c = merge(inst, snap, res, new)
        merged = c.solution()
        served = sorted(p for route in merged.routes for p, _ in route)
        assert served == list(range(1, inst.n_lines + 1))
        for k, s in enumerate(snap.machines):  # the stops before T are kept, the new ones follow
            assert merged.stops(k)[: len(s.refills)] == s.refills
        if not off:
            validate(inst, merged)


@pytest.mark.parametrize("seed", range(40))
def test_capacitated_without_a_breakdown_the_merged_plan_scores_the_sum_of_its_parts(seed):
    rng, inst, plan, T, _ = _capacity_case(300 + seed, "distance")
    snap = simulate(inst, plan, T)
    if not snap.pool:
        return
    res = residual_instance(inst, snap)
    for new in (carry_over(inst, snap, res, "distance"), _new_plan(rng, res.instance)):
        c = merge(inst, snap, res, new)
        ev = evaluate(inst, c.solution())
        rev = evaluate(res.instance, new)
        for k, s in enumerate(snap.machines):
            new_steps = c.routes[k][len(s.done) + len(s.committed):]
            went_home = s.started and not s.committed and not s.planned
            if went_home and new_steps:
                j = res.machines.index(k)
                assert c.idle[k] == pytest.approx(s.idle_m + rev.idle[j], rel=1e-9)
                continue
            assert c.idle[k] == pytest.approx(ev.idle[k], rel=1e-9, abs=1e-9)
            assert c.fuel[k] == pytest.approx(ev.fuel[k], rel=1e-9, abs=1e-12)
            if s.free_s >= T or not new_steps:
                assert c.time[k] == pytest.approx(ev.time[k], rel=1e-9)
        assert int(ev.stops.sum()) == sum(len(s.refills) for s in snap.machines) + new.n_stops
    # the carry-over with optimal stops for the kept order: the original plan's distance (its stops were
    # optimal for the whole order, so for what is left of it too)
    c = merge(inst, snap, res, carry_over(inst, snap, res, "distance"))
    full = tuple(tuple(r) for r in plan.routes) + ((),) * (inst.n_machines - len(plan.routes))
    assert c.routes == full
    assert c.values["distance"] == pytest.approx(evaluate(inst, plan).distance_total, rel=1e-9)


def _hand_capacity():
    """One machine, lines 1 and 2 of 10 m at 1 m/s, a 1 m/s idle speed, a stop of 5 s at the depot between
    them; d = 10 between any two distinct points."""
    from instances.instance import Instance
    from instances.machines import Machine

    N = 3
    d = np.full((N, N, 2, 2), 10.0)
    for i in range(N):
        d[i, i] = [[0.0, 10.0], [10.0, 0.0]] if i else 0.0
    m = Machine("A", 1.0, 1.0, 0.1, 0.05, capacity=4.0, refill_s=5.0, start_load=1.0)
    inst = Instance("hand", np.array([0.0, 10.0, 10.0]), d, (m,), line_demand=np.array([0.0, 3.0, 3.0]))
    plan = Solution([[(1, 0), (2, 0)]], refills=[[(1, 0)]])
    # timeline: 0-10 to line 1, 10-20 work, 20-30 to the depot, 30-35 refill, 35-45 to line 2, 45-55 work
    return inst, plan


@pytest.mark.parametrize("T, kind, idle", [(25.0, "idle", 15.0), (32.0, "refill", 20.0), (40.0, "idle", 25.0)])
def test_a_machine_on_its_way_to_or_at_a_refill_site_at_T(T, kind, idle):
    inst, plan = _hand_capacity()
    evaluate(inst, plan)
    s = simulate(inst, plan, T).machines[0]  # available: completes the stop, the leg and line 2
    assert s.done == ((1, 0),) and s.committed == ((2, 0),) and s.refills == ((1, 0),)
    assert s.free_s == 55.0 and s.load == 3.0 and s.idle_m == 30.0
    u = simulate(inst, plan, T, [0]).machines[0]  # unavailable: stops where it is, line 2 back to the pool
    assert u.dropped == 2 and u.stop.kind == kind and u.idle_m == pytest.approx(idle) and u.refills == ()
    assert u.free_s == T and u.load == (0.0 if T >= 35 else 4.0)  # refilled, line 2 not worked
    snap = simulate(inst, plan, 15.0)  # working line 1 at T: commits it, the stop and line 2 are left
    s = snap.machines[0]
    assert s.committed == ((1, 0),) and s.load == 4.0 and s.refills == ()
    res = residual_instance(inst, snap)
    r = res.instance
    assert r.machines[0].start_load == 4.0 and r.sites == (0,) and r.demand.tolist() == [0.0, 3.0]
    new = carry_over(inst, snap, res, "time")
    assert new.refills == (((0, 0),),)  # full tank: it refills before line 2
    c = merge(inst, snap, res, new)
    assert c.refills == (((1, 0),),) and c.values == pytest.approx(evaluate(inst, plan).values)


def test_capacitated_residual_round_trip_through_its_file(tmp_path):
    from instances.formats.io import load_instance, save_instance

    for seed in range(8):
        _, inst, plan, T, off = _capacity_case(600 + seed)
        snap = simulate(inst, plan, T, off)
        if not snap.pool or len(off) == inst.n_machines:
            continue
        res = residual_instance(inst, snap)
        save_instance(res.instance, tmp_path / "r.json")
        back = load_instance(tmp_path / "r.json")
        assert same_residual(res.instance, back)
        residual_of(inst, plan, T, back)
        other = back.with_machines(tuple(m.replace(start_load=0.0) for m in back.machines))
        assert same_residual(res.instance, other) == bool((res.instance.start_load == 0).all())
