"""The instance: the distance tensor's conventions, the flat matrix, the machine vectors."""

from __future__ import annotations

import numpy as np

from instances.generate.random_matrix import random_matrix_instance


def test_hand_instance_d_conventions(hand):
    d = hand.distance
    assert d[0, 1, 0, 1] == 30 and d[0, 1, 1, 1] == 30  # depot: both entrances one point
    assert d[1, 2, 1, 1] == 5 and d[2, 1, 1, 1] == 5
    D = hand.flat_distance
    assert D[2 * 1 + 1, 2 * 2 + 1] == 5 and D[0, 2 * 2 + 0] == 20
    assert np.array_equal(d, d.transpose(1, 0, 3, 2))


def test_flat_distance_and_machine_vectors():
    inst = random_matrix_instance(np.random.default_rng(0), 9, 3)
    D = inst.flat_distance
    i, j, a, b = 3, 7, 1, 0
    assert D[2 * i + a, 2 * j + b] == inst.distance[i, j, a, b]
    assert inst.work_speed.tolist() == [m.work_speed for m in inst.machines]
    assert inst.idle_fuel.tolist() == [m.idle_fuel for m in inst.machines]
    one = inst.with_machines(inst.machines[:1])
    assert one.n_machines == 1 and np.array_equal(one.distance, inst.distance)


def test_without_capacity_is_the_instance_itself_when_it_has_none():
    from instances.generate.random_matrix import tiny_capacity_instance

    plain = random_matrix_instance(np.random.default_rng(3), 6, 2)
    assert plain.without_capacity() is plain  # no copy of d
    cap = tiny_capacity_instance(2)
    relaxed = cap.without_capacity()
    assert cap.capacitated and not relaxed.capacitated and relaxed is not cap
    assert relaxed.line_demand is None and relaxed.refill_sites is None
    assert all(m.capacity is None and m.refill_s == 0.0 and m.start_load == 0.0 for m in relaxed.machines)
    assert relaxed.without_capacity() is relaxed
