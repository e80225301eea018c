"""models.mip.vehicles: model vehicles per objective, the fuel reduction, plans mapped onto vehicles."""

from __future__ import annotations

import numpy as np
import pytest

from instances.generate.random_matrix import random_matrix_instance
from instances.machines import Machine
from models.mip.vehicles import fuel_dominators, machine_plan, make_vehicles, vehicle_routes

GOOD = Machine("good", 3.0, 6.0, 0.007, 0.005)
BAD = Machine("bad", 2.0, 4.0, 0.009, 0.007)  # more fuel per metre, working and idle
ODD = Machine("odd", 1.0, 8.0, 0.020, 0.001)  # worse working, better idle: not dominated


def _inst(*machines, L=5):
    return random_matrix_instance(np.random.default_rng(1), L, len(machines), machines=tuple(machines))


def test_distance_vehicles():
    inst = _inst(GOOD, BAD, ODD)
    (v,), note = make_vehicles(inst, "distance", True)
    assert (v.alpha, v.beta, v.capacity, v.machine) == (1.0, 0.0, 1, None) and "one route" in note
    (v,), note = make_vehicles(inst, "distance", False)
    assert v.capacity == 3 and v.machine is None and "up to 3 routes" in note
    (v,), _ = make_vehicles(_inst(GOOD, BAD, ODD, L=2), "distance", False)
    assert v.capacity == 2  # min(M, L)


def test_fuel_rates_and_the_reduction():
    inst = _inst(BAD, GOOD, ODD)
    assert fuel_dominators(inst) == [1, 1, 2]
    vs, note = make_vehicles(inst, "fuel", True)
    assert [v.machine for v in vs] == [1, 2] and "2 of 3 machines" in note
    assert vs[0].alpha == pytest.approx(GOOD.idle_fuel / GOOD.idle_speed)
    assert vs[0].beta == pytest.approx(GOOD.work_fuel / GOOD.work_speed)
    vs, _ = make_vehicles(inst, "fuel", False)  # without the triangle inequality every machine is kept
    assert [v.machine for v in vs] == [0, 1, 2]


def test_time_rates_and_identical_groups():
    inst = _inst(GOOD, BAD, GOOD, GOOD)
    vs, note = make_vehicles(inst, "time", True)
    assert [v.machine for v in vs] == [0, 1, 2, 3] and note == "time: all machines"
    assert [(v.group, v.rank) for v in vs] == [(0, 0), (1, 0), (0, 1), (0, 2)]
    assert vs[1].alpha == pytest.approx(1 / BAD.idle_speed) and vs[1].beta == pytest.approx(1 / BAD.work_speed)


def test_vehicle_routes_hand_dropped_routes_over_and_order_identical_ones():
    inst = _inst(BAD, GOOD, ODD)
    vs, _ = make_vehicles(inst, "fuel", True)
    # the dropped machine 0 hands its route to its dominator, machine 1 (joined in machine order)
    vr = vehicle_routes(inst, "fuel", vs, [[(1, 0)], [(2, 1), (3, 0)], [(4, 0), (5, 1)]])
    assert vr == [[(1, 0), (2, 1), (3, 0)], [(4, 0), (5, 1)]]
    assert machine_plan(inst, vs, vr) == [[], [(1, 0), (2, 1), (3, 0)], [(4, 0), (5, 1)]]
    same = _inst(GOOD, GOOD, GOOD)
    vs, _ = make_vehicles(same, "time", True)
    vr = vehicle_routes(same, "time", vs, [[(5, 0)], [], [(3, 0), (1, 1)]])
    assert vr == [[(3, 0), (1, 1)], [(5, 0)], []]  # by lowest line, empty last
    flipped = vehicle_routes(same, "time", vs, [[(5, 0)], [], [(3, 0), (1, 1)]],
                             orient=lambda r: [(p, 1 - e) for p, e in reversed(r)])
    assert flipped[0] == [(1, 0), (3, 1)]
