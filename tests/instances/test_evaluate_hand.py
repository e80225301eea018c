"""The paper's formulas on a hand-computed example (see hand_example.py)."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import batch_evaluate, evaluate, route_idle
from instances.solution import Solution
from models.brute import solve_brute
from tests.instances.hand_example import hand_instance


def test_plan_a_one_machine_does_both_lines():
    inst = hand_instance()
    sol = Solution([[(1, 0), (2, 1)], []])
    ev = evaluate(inst, sol)
    # M1: O->1a 10, across line 1 to 1b, 1b->2b 5, across line 2 to 2a, 2a->O 20
    # s1 = 35, w1 = 150, t1 = 35/5 + 150/2 = 7 + 75 = 82
    # c1 = 7 * 0.004 + 75 * 0.01 = 0.028 + 0.75 = 0.778 ; M2 stays home: 0
    assert ev.idle.tolist() == pytest.approx([35.0, 0.0])
    assert ev.work.tolist() == pytest.approx([150.0, 0.0])
    assert ev.time.tolist() == pytest.approx([82.0, 0.0])
    assert ev.fuel.tolist() == pytest.approx([0.778, 0.0])
    assert ev.values == pytest.approx({"distance": 35.0, "time": 82.0, "fuel": 0.778})


def test_plan_b_each_machine_one_line():
    inst = hand_instance()
    sol = Solution([[(2, 0)], [(1, 1)]])
    ev = evaluate(inst, sol)
    # M1: O->2a 20, leaves at 2b, 2b->O 40: s1 = 60, w1 = 50
    #     t1 = 60/5 + 50/2 = 12 + 25 = 37, c1 = 12*0.004 + 25*0.01 = 0.298
    # M2: O->1b 30, leaves at 1a, 1a->O 10: s2 = 40, w2 = 100
    #     t2 = 40/4 + 100/1 = 10 + 100 = 110, c2 = 10*0.005 + 100*0.008 = 0.85
    assert ev.idle.tolist() == pytest.approx([60.0, 40.0])
    assert ev.time.tolist() == pytest.approx([37.0, 110.0])
    assert ev.fuel.tolist() == pytest.approx([0.298, 0.85])
    # s_P = 100, t_P = max(37, 110) = 110, c_P = 1.148
    assert ev.values == pytest.approx({"distance": 100.0, "time": 110.0, "fuel": 1.148})
    batch = batch_evaluate(inst, [[2, 1]], [[0, 1]], [[1]])
    assert batch[0].tolist() == pytest.approx([100.0, 110.0, 1.148], rel=1e-12)


def test_route_idle_by_hand():
    inst = hand_instance()
    # (2,0),(1,1): O->2a 20, 2b->1b 5, 1a->O 10 = 35
    assert route_idle(inst, [(2, 0), (1, 1)]) == pytest.approx(35.0)
    # (1,1),(2,1): O->1b 30, 1a->2b 25, 2a->O 20 = 75
    assert route_idle(inst, [(1, 1), (2, 1)]) == pytest.approx(75.0)
    assert route_idle(inst, []) == 0.0


def test_brute_optimum_by_hand():
    """Optima worked out by hand over all plans of the example.

    distance: the best single tours are (1,0),(2,1) and (2,0),(1,1) with 35;
      any split costs 40 + 60 = 100, so s* = 35.
    time: M1 alone 82, M2 alone 35/4 + 150 = 158.75; M1 line 1 (40/5 + 100/2 = 58)
      with M2 line 2 (60/4 + 50 = 65) gives 65; the other split gives 110: t* = 65.
    fuel: M1 alone 0.778; M2 alone 35/4*0.005 + 150*0.008 = 1.24375;
      splits 0.532 + 0.475 = 1.007 and 0.298 + 0.85 = 1.148: c* = 0.778.
    """
    inst = hand_instance()
    assert solve_brute(inst, "distance").values["distance"] == pytest.approx(35.0)
    t = solve_brute(inst, "time")
    assert t.values["time"] == pytest.approx(65.0)
    assert [[p for p, _ in r] for r in t.routes] == [[1], [2]]
    f = solve_brute(inst, "fuel")
    assert f.values["fuel"] == pytest.approx(0.778)
    assert f.routes[1] == () and sorted(p for p, _ in f.routes[0]) == [1, 2]


def test_hand_instance_d_conventions():
    inst = hand_instance()
    d = inst.distance
    assert d[0, 1, 0, 1] == 30 and d[0, 1, 1, 1] == 30  # depot: both entrances one point
    assert d[1, 2, 1, 1] == 5 and d[2, 1, 1, 1] == 5
    D = inst.flat_distance
    assert D[2 * 1 + 1, 2 * 2 + 1] == 5 and D[0, 2 * 2 + 0] == 20
    assert np.array_equal(d, d.transpose(1, 0, 3, 2))
