"""The simple constructive baseline (heuristics/simple.py)."""

from __future__ import annotations

import numpy as np
import pytest

from heuristics.simple import simple_plan, split_by_work_speed, sweep_order
from instances.evaluate import evaluate
from instances.generate.random_matrix import random_matrix_instance
from instances.instance import Instance
from instances.machines import Machine
from instances.validate import validate
from models.brute import solve_brute


def parallel_lines(n: int, machines) -> Instance:
    """n vertical lines x = 10 i, y from 0 (entrance 0) to 100 (entrance 1), depot at (0, 0);
    Euclidean distances (no crop rule needed for this check)."""
    pts = [(0.0, 0.0), (0.0, 0.0)] + [(10.0 * i, y) for i in range(1, n + 1) for y in (0.0, 100.0)]
    P = np.array(pts)
    D = np.linalg.norm(P[:, None] - P[None, :], axis=2)
    d = D.reshape(n + 1, 2, n + 1, 2).transpose(0, 2, 1, 3)
    return Instance("par", np.r_[0.0, np.full(n, 100.0)], d, tuple(machines),
                    line_field=np.r_[-1, np.zeros(n, int)], line_rank=np.r_[0, np.arange(n)[::-1]])


def test_sweep_boustrophedon_on_parallel_lines():
    inst = parallel_lines(6, [Machine("A", 2, 5, 0.01, 0.005)])
    sol = simple_plan(inst)
    # rank runs backwards, so the sweep goes 6, 5, .., 1; entrances alternate from the near end
    assert [p for p, _ in sol.routes[0]] == [6, 5, 4, 3, 2, 1]
    assert [e for _, e in sol.routes[0]] == [0, 1, 0, 1, 0, 1]
    # idle: depot -> (60, 0) = 60, five 10 m hops along the ends, line 1 entered at
    # the top so it is left at (10, 0): 10 back to the depot
    assert sol.values["distance"] == pytest.approx(60 + 50 + 10)


def test_split_follows_work_speed():
    fast, slow = Machine("fast", 3, 5, 0.01, 0.005), Machine("slow", 1, 5, 0.01, 0.005)
    inst = parallel_lines(8, [fast, slow])
    order = sweep_order(inst)
    assert split_by_work_speed(inst, order).tolist() == [6]  # 3/4 of 8 equal lines
    sol = simple_plan(inst)
    assert [len(r) for r in sol.routes] == [6, 2]


@pytest.mark.parametrize("L,M", [(1, 3), (2, 4), (7, 3), (30, 5)])
def test_simple_plan_is_valid_and_scored(L, M):
    inst = random_matrix_instance(np.random.default_rng(L + M), L, M)
    sol = simple_plan(inst)
    validate(inst, sol)
    assert len(sol.routes) == M and sol.method == "simple"
    assert evaluate(inst, sol).values == pytest.approx(sol.values, rel=1e-12)
    if L <= 8 and M <= 4:
        for obj in ("distance", "time", "fuel"):
            assert solve_brute(inst, obj).values[obj] <= sol.values[obj] * (1 + 1e-12)
