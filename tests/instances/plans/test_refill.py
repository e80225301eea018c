"""The refill programme and the capacitated core: against enumeration and a step-by-step simulation."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from instances.errors import EdvrpError, InvalidSolution
from instances.evaluate import evaluate, route_idle
from instances.formats.io import (
    instance_from_matrix_dict,
    instance_to_matrix_dict,
    solution_from_dict,
    solution_to_dict,
)
from instances.generate.random_matrix import random_matrix_instance, tiny_capacity_instance
from instances.instance import Instance
from instances.machines import Machine
from instances.plans.construct import nearest_fleet
from instances.plans.refill import place_refills, refill_plan, route_weights
from instances.solution import Solution
from instances.validate import check_loads, validate
from tests.helpers import capacitated_optimum

OBJECTIVES = ("distance", "time", "fuel")


def _alone(inst: Instance, k: int, route, stops) -> Solution:
    routes = [()] * inst.n_machines
    refills = [()] * inst.n_machines
    routes[k], refills[k] = tuple(route), tuple(stops)
    return Solution(tuple(routes), refills=tuple(refills))


def _loads_ok(inst: Instance, sol: Solution) -> bool:
    try:
        check_loads(inst, sol)
    except InvalidSolution:
        return False
    return True


def _enumerated(inst: Instance, route, objective: str, k: int, free: bool) -> float:
    """Least alpha s + beta n over every stop set, site and (if free) every entrance choice."""
    alpha, beta = route_weights(inst, objective, k)
    n = len(route)
    best = math.inf
    choices = itertools.product((0, 1), repeat=n) if free else [tuple(e for _, e in route)]
    for ent in choices:
        steps = tuple((p, e) for (p, _), e in zip(route, ent))
        for mask in itertools.product([None, *inst.sites], repeat=n):
            stops = tuple((i, s) for i, s in enumerate(mask) if s is not None)
            if _loads_ok(inst, _alone(inst, k, steps, stops)):
                best = min(best, alpha * route_idle(inst, steps, k, stops) + beta * len(stops))
    return best


@pytest.mark.parametrize("seed", range(40))
def test_refill_programme_equals_enumeration(seed: int) -> None:
    inst = tiny_capacity_instance(seed)
    rng = np.random.default_rng(seed)
    k = int(rng.integers(inst.n_machines))
    lines = rng.permutation(np.arange(1, inst.n_lines + 1))[:5]
    route = [(int(p), int(rng.integers(2))) for p in lines]
    for objective in OBJECTIVES:
        for free in (True, False):
            got = place_refills(inst, route, objective, k, free)
            want = _enumerated(inst, route, objective, k, free)
            assert got is not None and want < math.inf
            assert got.cost == pytest.approx(want, rel=1e-9, abs=1e-9)
            assert _loads_ok(inst, _alone(inst, k, got.route, got.stops))
            alpha, beta = route_weights(inst, objective, k)
            assert alpha * got.idle + beta * len(got.stops) == pytest.approx(got.cost, rel=1e-9)
            if not free:
                assert [e for _, e in got.route] == [e for _, e in route]


def _simulate(inst: Instance, sol: Solution) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Drive each machine step by step: position, tank, clock and fuel, leg by leg."""
    D = inst.flat_distance
    M = inst.n_machines
    idle, time, fuel = np.zeros(M), np.zeros(M), np.zeros(M)
    for k in range(M):
        route = sol.routes[k] if k < len(sol.routes) else ()
        stops = dict(sol.stops(k)) if k < len(sol.routes) else {}
        at = int(inst.start_flat[k])
        clock = float(inst.ready_s[k])
        used = float(inst.start_load[k])
        burnt = 0.0
        for i, (p, e) in enumerate(route):
            if i in stops:
                site = 2 * stops[i]
                clock += D[at, site] / inst.idle_speed[k] + inst.refill_time[k]
                burnt += D[at, site] / inst.idle_speed[k] * inst.idle_fuel[k]
                idle[k] += D[at, site]
                at, used = site, 0.0
            leg = D[at, 2 * p + e]
            idle[k] += leg
            clock += leg / inst.idle_speed[k] + inst.line_length[p] / inst.work_speed[k]
            burnt += leg / inst.idle_speed[k] * inst.idle_fuel[k]
            burnt += inst.line_length[p] / inst.work_speed[k] * inst.work_fuel[k]
            used += inst.demand[p]
            assert used <= inst.capacity[k] * (1 + 1e-9), "the simulation ran a tank dry"
            at = 2 * p + 1 - e
        leg = D[at, int(inst.end_flat[k])] if route or inst.start_node[k] != inst.end_node[k] else 0.0
        idle[k] += leg
        clock += leg / inst.idle_speed[k]
        burnt += leg / inst.idle_speed[k] * inst.idle_fuel[k]
        time[k], fuel[k] = clock, burnt
    return idle, time, fuel


@pytest.mark.parametrize("seed", range(40))
def test_evaluator_equals_a_step_by_step_simulation(seed: int) -> None:
    inst = tiny_capacity_instance(seed)
    for objective in OBJECTIVES:
        plan = refill_plan(inst, Solution(tuple(nearest_fleet(inst, objective))), objective)
        ev = evaluate(inst, plan)
        idle, time, fuel = _simulate(inst, plan)
        assert ev.idle == pytest.approx(idle, rel=1e-12)
        assert ev.time == pytest.approx(time, rel=1e-12)
        assert ev.fuel == pytest.approx(fuel, rel=1e-12)
        assert int(ev.stops.sum()) == plan.n_stops


@pytest.mark.parametrize("seed", range(0, 40, 3))
def test_refilled_plans_are_optimal_for_their_order(seed: int) -> None:
    """No plan with the same orders beats the programme's (the enumeration optimum bounds it from below)."""
    inst = tiny_capacity_instance(seed)
    if inst.n_lines > 5:
        pytest.skip("enumeration of every plan is for <= 5 lines")
    for objective in OBJECTIVES:
        best = capacitated_optimum(inst, objective)
        plan = refill_plan(inst, Solution(tuple(nearest_fleet(inst, objective))), objective)
        assert evaluate(inst, plan).value(objective) >= best - 1e-9 * max(1.0, best)


def test_formats_round_trip_with_demands_sites_and_stops() -> None:
    for seed in range(8):
        inst = tiny_capacity_instance(seed)
        d = json.loads(json.dumps(instance_to_matrix_dict(inst)))
        assert d["format"] == "edvrp-matrix/2"
        back = instance_from_matrix_dict(d)
        assert np.array_equal(back.demand, inst.demand) and back.sites == inst.sites
        assert np.array_equal(back.capacity, inst.capacity) and np.array_equal(back.start_load, inst.start_load)
        plan = refill_plan(inst, Solution(tuple(nearest_fleet(inst, "time"))), "time")
        text = json.loads(json.dumps(solution_to_dict(plan)))
        again = solution_from_dict(text)
        assert again.routes == plan.routes and again.refills == plan.refills
        assert evaluate(back, again).values == evaluate(inst, plan).values


def _two_lines(capacity: float | None = 10.0, demand=(0, 6, 6), sites=None) -> Instance:
    inst = random_matrix_instance(np.random.default_rng(0), 2, 1)
    m = Machine("T", 2.0, 4.0, 0.01, 0.005, capacity=capacity, refill_s=30.0)
    return Instance("two", inst.line_length, inst.distance, (m,), line_demand=np.array(demand, float),
                    refill_sites=sites)


def test_validation_names_the_trip_the_site_and_the_order() -> None:
    inst = _two_lines()
    with pytest.raises(InvalidSolution, match=r"machine 1, trip 1 .*load 12 is more than its capacity 10"):
        validate(inst, Solution((((1, 0), (2, 0)),)))
    validate(inst, Solution((((1, 0), (2, 0)),), refills=(((1, 0),),)))
    with pytest.raises(InvalidSolution, match="node 3 is not a refill site"):
        validate(inst, Solution((((1, 0), (2, 0)),), refills=(((1, 3),),)))
    with pytest.raises(InvalidSolution, match="increasing order"):
        validate(inst, Solution((((1, 0), (2, 0)),), refills=(((2, 0),),)))
    plain = random_matrix_instance(np.random.default_rng(0), 2, 1)
    with pytest.raises(InvalidSolution, match="no refill site"):
        validate(plain, Solution((((1, 0), (2, 0)),), refills=(((1, 0),),)))


def test_bad_capacity_input_is_one_clear_error() -> None:
    with pytest.raises(EdvrpError, match=r"line_demand\[2\]: line 2 needs 12 but the largest machine capacity is 10"):
        _two_lines(demand=(0, 6, 12))
    with pytest.raises(EdvrpError, match=r"line_demand\[1\]: -1.0 is not a demand"):
        _two_lines(demand=(0, -1, 6))
    with pytest.raises(EdvrpError, match="line_demand: needs 3 entries"):
        _two_lines(demand=(0, 6))
    with pytest.raises(EdvrpError, match="refill_sites: node 2 is not the depot 0"):
        _two_lines(sites=(0, 2))
    with pytest.raises(EdvrpError, match="capacity = 0 must be"):
        Machine("T", 2.0, 4.0, 0.01, 0.005, capacity=0.0)
    with pytest.raises(EdvrpError, match="start_load = 11 must be"):
        Machine("T", 2.0, 4.0, 0.01, 0.005, capacity=10.0, start_load=11.0)
    with pytest.raises(EdvrpError, match="start_load = 1 needs a capacity"):
        Machine("T", 2.0, 4.0, 0.01, 0.005, start_load=1.0)


def test_without_capacity_every_value_is_as_before() -> None:
    inst = _two_lines(capacity=None)
    assert not inst.capacitated
    plan = Solution((((1, 0), (2, 1)),))
    assert refill_plan(inst, plan, "time") is plan
    base = random_matrix_instance(np.random.default_rng(0), 2, 1, machines=(Machine("T", 2.0, 4.0, 0.01, 0.005),))
    assert evaluate(inst, plan).values == evaluate(base, plan).values
    assert instance_to_matrix_dict(base)["format"] == "edvrp-matrix/1"
    assert "refills" not in json.dumps(solution_to_dict(plan)) and "refill" not in json.dumps(solution_to_dict(plan))


def test_a_stop_costs_its_time_and_no_fuel() -> None:
    inst = _two_lines()
    plan = Solution((((1, 0), (2, 0)),), refills=(((1, 0),),))
    ev = evaluate(inst, plan)
    D = inst.flat_distance
    idle = D[0, 2] + D[3, 0] + D[0, 4] + D[5, 0]
    assert ev.idle[0] == pytest.approx(idle)
    work = inst.line_length[1] + inst.line_length[2]
    assert ev.time[0] == pytest.approx(idle / 4.0 + work / 2.0 + 30.0)
    assert ev.fuel[0] == pytest.approx(idle / 4.0 * 0.005 + work / 2.0 * 0.01)


def test_a_part_loaded_machine_may_refill_before_its_first_line() -> None:
    inst = random_matrix_instance(np.random.default_rng(3), 1, 1)
    m = Machine("T", 2.0, 4.0, 0.01, 0.005, capacity=10.0, start_load=6.0)
    inst = Instance("one", inst.line_length, inst.distance, (m,), line_demand=np.array([0.0, 5.0]))
    got = place_refills(inst, [(1, 0)], "distance", 0)
    assert got is not None and got.stops == ((0, 0),)
    assert got.idle == pytest.approx(route_idle(inst, got.route, 0, ((0, 0),)))
