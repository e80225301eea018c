"""models.mip.directed: the Pyomo model's vehicles, its MIP start encoding and the arc decomposition."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csc_matrix, csr_matrix

from instances.evaluate import evaluate
from instances.generate.random_matrix import random_matrix_instance
from instances.machines import Machine
from instances.solution import Solution
from models.highs import configured_highs
from models.mip.directed import DirectedModel, build_pyomo, decompose

OBJECTIVES = ("distance", "fuel", "time")


def _lp_matrices(h):
    """(A, row lower, row upper, col lower, col upper, cost, offset) of the model loaded into ``h``."""
    import highspy

    lp = h.getLp()
    a = lp.a_matrix_
    shape = (lp.num_row_, lp.num_col_)
    data = (np.asarray(a.value_), np.asarray(a.index_), np.asarray(a.start_))
    A = csr_matrix(data, shape=shape) if a.format_ == highspy.MatrixFormat.kRowwise else csc_matrix(data, shape=shape)
    return (A, np.asarray(lp.row_lower_), np.asarray(lp.row_upper_), np.asarray(lp.col_lower_),
            np.asarray(lp.col_upper_), np.asarray(lp.col_cost_), float(lp.offset_))


def test_identical_machines_are_ranked_in_one_group() -> None:
    m = Machine("same", 2.0, 4.0, 0.008, 0.006)
    inst = random_matrix_instance(np.random.default_rng(7), 6, 3, machines=(m, m, m))
    mm = build_pyomo(inst, "time")
    assert [v.rank for v in mm.vehicles] == [0, 1, 2] and len({v.group for v in mm.vehicles}) == 1


def test_fuel_drops_dominated_machines_only_under_triangle() -> None:
    good = Machine("good", 3.0, 6.0, 0.007, 0.005)
    bad = Machine("bad", 2.0, 4.0, 0.009, 0.007)  # more fuel per metre, working and idle
    inst = random_matrix_instance(np.random.default_rng(11), 6, 2, machines=(bad, good))
    assert [v.machine for v in build_pyomo(inst, "fuel").vehicles] == [1]
    broken = random_matrix_instance(np.random.default_rng(12), 6, 2, machines=(bad, good), break_triangle=True)
    assert len(build_pyomo(broken, "fuel").vehicles) == 2


@pytest.mark.parametrize("flow", [True, False])
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_start_encoding_is_consistent(objective: str, flow: bool) -> None:
    """Every column set from a plan: a feasible point whose model objective is the evaluator's value."""
    inst = random_matrix_instance(np.random.default_rng(9), 5, 3, break_triangle=True)
    plan = [[(1, 1), (2, 0)], [], [(3, 0), (4, 1), (5, 1)]]
    h, _ = configured_highs()
    dm = DirectedModel(inst, objective, h, flow=flow, triangle=inst.obeys_triangle())
    assert dm.complete is flow
    x = dm.start_columns(plan)
    A, rlo, rhi, clo, chi, c, offset = _lp_matrices(h)
    assert x.shape == (dm.n_cols,) == c.shape
    val = evaluate(inst, Solution(tuple(tuple(r) for r in plan))).value(objective)
    assert (c @ x + offset) / dm.scale == pytest.approx(val, rel=1e-9)
    ax = A @ x
    assert (ax >= rlo - 1e-7).all() and (ax <= rhi + 1e-7).all()
    assert (x >= clo - 1e-9).all() and (x <= chi + 1e-9).all()
    ints = dm.integer_columns()
    assert np.allclose(x[ints], np.round(x[ints]))
    # the plan is read back from its own columns, with no subtour to cut
    back, cuts = dm.read(x)
    assert cuts == [] and evaluate(inst, Solution(tuple(tuple(r) for r in back))).value(objective) == pytest.approx(val)


def test_one_route_distance_concatenates_the_plan() -> None:
    """Under the triangle inequality distance has one vehicle with one route: the start joins the routes."""
    inst = random_matrix_instance(np.random.default_rng(6), 4, 2)
    h, _ = configured_highs()
    dm = DirectedModel(inst, "distance", h, flow=False, triangle=True)
    assert len(dm.mm.vehicles) == 1 and dm.mm.vehicles[0].capacity == 1
    x = dm.start_columns([[(1, 0), (2, 0)], [(3, 1), (4, 0)]])
    used = sorted(dm.mm.arcs[a] for a in range(len(dm.mm.arcs)) if dm.xcol[0, a] >= 0 and x[dm.xcol[0, a]] > 0.5)
    nodes = [0, 2, 4, 7, 8, 0]  # depot, (1,0), (2,0), (3,1), (4,0), depot
    assert used == sorted(zip(nodes[:-1], nodes[1:]))


def test_decompose_routes_and_subtours() -> None:
    # route 0 -> (1,0) -> 0 plus subtour (2,0) -> (3,1) -> (4,0) -> (2,0)
    arcs = [(0, 2), (2, 0), (4, 7), (7, 8), (8, 4)]
    routes, subtours = decompose(arcs)
    assert routes == [[(1, 0)]]
    assert len(subtours) == 1 and sorted(p for p, _ in subtours[0]) == [2, 3, 4]


def test_an_integer_point_with_a_subtour_is_repaired_and_cut() -> None:
    inst = random_matrix_instance(np.random.default_rng(4), 4, 1, break_triangle=True)
    h, _ = configured_highs()
    dm = DirectedModel(inst, "time", h, flow=False, triangle=inst.obeys_triangle())
    x = np.zeros(dm.n_cols)
    for arc in [(0, 2), (2, 0), (4, 7), (7, 8), (8, 4)]:  # the point of test_decompose_routes_and_subtours
        x[dm.xcol[0, dm.arc_index[arc]]] = 1.0
    assert dm.subtour_cuts(x) == [frozenset({2, 3, 4})]
    plan, cuts = dm.read(x)
    assert cuts == [frozenset({2, 3, 4})]
    assert sorted(p for r in plan for p, _ in r) == [1, 2, 3, 4]  # the subtour's lines inserted into the route
    idx, val, lo, hi = dm.cut_row(frozenset({2, 3, 4}))
    assert hi == 2.0 and lo == -np.inf and (x[idx] * val).sum() == 3.0  # violated: 3 arcs inside, at most 2
