"""instances.plans.timeline: the evaluator's timeline of a plan and each machine's position at time t.

Per machine the events' times end at the evaluator's t_k (yards, ready times, refill stops), their metres
sum to its idle and work metres, and the positions agree with the farm's geometry and with
:func:`instances.plans.residual.simulate` (where a stopped machine is at T).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance, tiny_capacity_instance
from instances.plans.refill import refill_plan
from instances.plans.residual import carry_over, merge, residual_instance, simulate
from instances.plans.timeline import IDLE, REFILL, WORK, point_along, replan_timeline, timeline
from instances.solution import Solution
from tests.helpers import random_plan


def _check_against_evaluator(inst, plan) -> None:
    ev = evaluate(inst, plan)
    tl = timeline(inst, plan)
    assert tl.makespan == pytest.approx(ev.makespan, rel=1e-12, abs=1e-9)
    for k, mt in enumerate(tl.machines):
        assert mt.finish_s == ev.time[k]
        end = mt.events[-1].end_s if mt.events else (0.0 if inst.paper_case else inst.ready_s[k])
        assert end == pytest.approx(ev.time[k], rel=1e-12, abs=1e-9)
        idle = sum(e.metres for e in mt.events if e.kind == IDLE)
        work = sum(e.metres for e in mt.events if e.kind == WORK)
        assert idle == pytest.approx(ev.idle[k], rel=1e-12, abs=1e-9)
        assert work == pytest.approx(ev.work[k], rel=1e-12, abs=1e-9)
        assert sum(e.kind == REFILL for e in mt.events) == len(plan.stops(k)) == mt.stops
        assert [e.line for e in mt.events if e.kind == WORK] == [p for p, _ in plan.routes[k]]
        if mt.events:  # they follow one another from the ready time, each from where the last ended
            assert mt.events[0].start_s == pytest.approx(inst.ready_s[k])
            assert mt.events[0].src == (inst.machines[k].start, 0)
            assert mt.events[-1].dst == (inst.machines[k].end, 0)
            for a, b in zip(mt.events[:-1], mt.events[1:]):
                assert b.start_s == a.end_s and b.src == a.dst
        for e in mt.events:
            speed = {IDLE: inst.idle_speed[k], WORK: inst.work_speed[k]}.get(e.kind)
            expect = inst.refill_time[k] if speed is None else e.metres / speed
            assert e.duration_s == pytest.approx(expect, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("seed", range(40))
def test_times_are_the_evaluators_with_yards_and_ready_times(seed):
    rng = np.random.default_rng(seed)
    inst = random_matrix_instance(rng, int(rng.integers(1, 9)), int(rng.integers(1, 5)),
                                  break_triangle=bool(seed % 2), yards=int(rng.integers(0, 3)),
                                  ready=float(rng.choice([0.0, 80.0])))
    _check_against_evaluator(inst, random_plan(rng, inst))


@pytest.mark.parametrize("seed", range(30))
def test_times_are_the_evaluators_with_refill_stops(seed):
    inst = tiny_capacity_instance(seed)
    plan = refill_plan(inst, random_plan(np.random.default_rng(500 + seed), inst), "time")
    assert inst.capacitated
    _check_against_evaluator(inst, plan)


def test_a_hand_made_timeline():
    """Two lines of 100 m at 2 m/s work and 5 m/s idle, a refill of 30 s between them, ready at 10 s."""
    from instances.instance import Instance
    from instances.machines import Machine

    d = np.zeros((3, 3, 2, 2))
    d[0, 1] = d[1, 0] = 50.0
    d[0, 2] = d[2, 0] = 20.0
    d[1, 2] = d[2, 1] = 40.0
    m = Machine("A", work_speed=2.0, idle_speed=5.0, work_fuel=0.01, idle_fuel=0.005, capacity=10.0, refill_s=30.0,
                ready_s=10.0)
    inst = Instance("hand", np.array([0.0, 100.0, 100.0]), d, (m,), line_demand=np.array([0.0, 8.0, 8.0]))
    plan = Solution([[(1, 0), (2, 1)]], refills=[[(1, 0)]])
    tl = timeline(inst, plan)
    got = [(e.kind, e.start_s, e.end_s, e.line, e.site) for e in tl.machines[0].events]
    assert got == [(IDLE, 10.0, 20.0, 1, None), (WORK, 20.0, 70.0, 1, None), (IDLE, 70.0, 80.0, None, 0),
                   (REFILL, 80.0, 110.0, None, 0), (IDLE, 110.0, 114.0, 2, None), (WORK, 114.0, 164.0, 2, None),
                   (IDLE, 164.0, 168.0, None, None)]
    assert evaluate(inst, plan).time[0] == 168.0 == tl.makespan
    with pytest.raises(EdvrpError, match="positions need a farm"):
        tl.machines[0].position(50.0)
    assert not tl.geometry


def test_point_along_a_polyline():
    path = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 30.0]])
    assert point_along(path, 0.0) == (0.0, 0.0)
    assert point_along(path, 0.25) == (10.0, 0.0)
    assert point_along(path, 0.5) == (10.0, 10.0)
    assert point_along(path, 1.0) == point_along(path, 7.0) == (10.0, 30.0)
    assert point_along(np.array([[3.0, 4.0]]), 0.5) == (3.0, 4.0)


@cache
def _yard_farm(radius: float = 0.0):
    """A 2-field farm whose second machine starts and ends at a yard (a refill site) at 30 s; sprayer loads;
    the first machine with a turning radius ``radius``."""
    from instances.formats.farmio import instance_from_farm_dict, instance_to_farm_dict

    d = instance_to_farm_dict(generate_instance(fields=2, machines=3, seed=4, preset="sprayer", capacity=300.0,
                                                rate=60.0))
    x, y = d["fields"][0]["outline"][2]
    d["yards"] = [{"name": "barn", "point": [x + 20.0, y + 20.0], "refill": True}]
    d["machines"][1].update(start="barn", end="barn", ready_s=30.0)
    if radius:
        d["machines"][0]["turning_radius"] = radius
    return instance_from_farm_dict(d, "yard-farm")


def _farm_plan(seed: int, radius: float = 0.0):
    inst = _yard_farm(radius)
    return inst, refill_plan(inst, random_plan(np.random.default_rng(seed), inst), "time")


def _turn(m) -> tuple[float, bool]:
    return float(m.turning_radius), bool(m.reverse)


@pytest.mark.parametrize("seed,radius", [(0, 0.0), (1, 0.0), (2, 6.0), (3, 6.0)])
def test_a_farm_timeline_with_a_yard_and_refills(seed, radius):
    inst, plan = _farm_plan(seed, radius)
    assert inst.capacitated and inst.n_yards == 1
    _check_against_evaluator(inst, plan)
    tl = timeline(inst, plan)
    farm = inst.farm
    for k, mt in enumerate(tl.machines):
        m = inst.machines[k]
        assert mt.position(0.0) == farm.entrance_xy(m.start, 0)
        assert mt.position(tl.makespan + 100.0) == pytest.approx(farm.entrance_xy(m.end, 0))
        for e in mt.events:
            a = mt.position(e.start_s + 1e-9 * max(1.0, e.start_s)) if e.duration_s > 0 else None
            if e.kind == WORK:  # along the line: its entrance, half-way, its other end
                p0, p1 = np.array(farm.entrance_xy(*e.src)), np.array(farm.entrance_xy(*e.dst))
                assert a == pytest.approx(tuple(p0), abs=1e-3)
                assert mt.position(e.start_s + e.duration_s / 2) == pytest.approx(tuple((p0 + p1) / 2), abs=1e-6)
            elif e.kind == REFILL:
                assert mt.position(e.start_s + e.duration_s / 2) == pytest.approx(farm.entrance_xy(e.site, 0))
            elif a is not None:  # an idle leg along its drawn path
                assert a == pytest.approx(farm.entrance_xy(*e.src), abs=1e-3)
                assert tuple(e.path[0]) == pytest.approx(farm.entrance_xy(*e.src))
                assert tuple(e.path[-1]) == pytest.approx(farm.entrance_xy(*e.dst))


@pytest.mark.parametrize("seed,radius", [(0, 0.0), (1, 0.0), (2, 6.0), (3, 6.0)])
def test_where_a_stopped_machine_is_at_T_is_where_simulate_stops_it(seed, radius):
    from instances.plotting.render import _stop_xy

    inst, plan = _farm_plan(seed, radius)
    tl = timeline(inst, plan)
    rng = np.random.default_rng(70 + seed)
    for T in rng.uniform(0, tl.makespan, 6):
        snap = simulate(inst, plan, float(T), range(inst.n_machines))
        for s, mt in zip(snap.machines, tl.machines):
            done = [e.line for e in mt.events if e.kind == WORK and e.end_s <= T]
            assert done == [p for p, _ in s.done]
            if s.stop is not None:
                want = _stop_xy(inst.farm, s.stop, _turn(inst.machines[s.machine]))
                assert mt.position(float(T)) == pytest.approx(want, abs=1e-6)


def _replan(inst, plan, T, off):
    snap = simulate(inst, plan, T, off)
    res = residual_instance(inst, snap)
    new = carry_over(inst, snap, res, "time")
    return snap, res, new


@pytest.mark.parametrize("seed", range(6))
def test_a_replan_timeline_ends_at_the_combined_times(seed):
    inst, plan = _farm_plan(seed, 6.0 if seed >= 4 else 0.0)
    rng = np.random.default_rng(30 + seed)
    T = float(rng.uniform(0.1, 0.7) * evaluate(inst, plan).makespan)
    off = [int(rng.integers(0, inst.n_machines))] if seed % 2 else []
    snap, res, new = _replan(inst, plan, T, off)
    comb = merge(inst, snap, res, new)
    tl = replan_timeline(inst, plan, snap, res, new)
    assert tl.at == T
    for k, mt in enumerate(tl.machines):
        assert mt.finish_s == comb.time[k]
        works = [e.line for e in mt.events if e.kind == WORK]
        if k in off:  # stopped at T: where simulate stopped it, and stays there
            assert mt.stopped_s == T and (not mt.events or mt.events[-1].end_s <= T)
            if snap.machines[k].stop is not None:
                from instances.plotting.render import _stop_xy

                x = _stop_xy(inst.farm, snap.machines[k].stop, _turn(inst.machines[k]))
                assert mt.position(T) == pytest.approx(x, abs=1e-6)
                assert mt.position(T + 500.0) == pytest.approx(x, abs=1e-6)
        else:
            assert works == [p for p, _ in comb.routes[k]]
            idle = sum(e.metres for e in mt.events if e.kind == IDLE)
            assert idle == pytest.approx(comb.idle[k], rel=1e-9)
            if mt.events:
                assert mt.events[-1].end_s == pytest.approx(comb.time[k], rel=1e-12)
                for a, b in zip(mt.events[:-1], mt.events[1:]):
                    assert b.src == a.dst and b.start_s >= a.end_s - 1e-9
    if not off:  # no breakdown: the merged plan's own timeline on the original
        whole = timeline(inst, comb.solution())
        for a, b in zip(whole.machines, tl.machines):
            assert [(e.kind, e.line, e.site) for e in a.events] == [(e.kind, e.line, e.site) for e in b.events]
            for t in np.linspace(0, whole.makespan, 7):
                assert a.position(float(t)) == pytest.approx(b.position(float(t)), abs=1e-6)
