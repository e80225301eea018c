"""models.mip.separation: the one whole-line subtour separator (components, then min cuts by max flow)."""

from __future__ import annotations

import numpy as np

from instances.generate.random_matrix import random_matrix_instance
from models.mip.endpoints import EndpointGraph
from models.mip.separation import integer_components, line_support, support_components, whole_line_cuts


def test_line_support_contracts_edges_to_lines():
    W = line_support(3, np.array([0, 1, 2, 2]), np.array([1, 2, 2, 3]), np.array([1.0, 0.5, 9.0, 0.25]))
    assert W.shape == (4, 4) and np.array_equal(W, W.T)
    assert (W[0, 1], W[1, 2], W[2, 3], W[2, 2]) == (1.0, 0.5, 0.25, 0.0)  # the loop on line 2 dropped


def test_separation_finds_the_subtours_of_integer_and_fractional_points() -> None:
    inst = random_matrix_instance(np.random.default_rng(9), 4, 1)
    g = EndpointGraph.of(inst)
    need = np.r_[0.0, np.full(4, 2.0)]
    # endpoints: (i, a) -> 2i + a - 1. Depot - line 1 - line 2 - depot, and a cycle lines 3-4.
    z = np.zeros(g.n_edges)
    for x, y in [(0, 1), (2, 3), (4, 0), (5, 7), (6, 8)]:
        z[g.index[tuple(sorted((x, y)))]] = 1.0
    assert integer_components(g.support(z, 0.5), need > 0) == [frozenset({3, 4})]
    assert support_components(g.support(z), need) == [(frozenset({3, 4}), 3)]
    assert [S for S, _ in whole_line_cuts(g.support(z), need)] == [frozenset({3, 4})]
    # connected but fractional: half a tour through every line, half the point above;
    # lines {3, 4} are then joined to the rest by a cut of weight 1 < 2
    y = 0.5 * (g.route_edges([(1, 0), (2, 0), (3, 0), (4, 0)]) + z)
    assert support_components(g.support(y), need) == []  # the support is connected: a min cut finds it
    cuts = whole_line_cuts(g.support(y), need)
    assert frozenset({3, 4}) in [S for S, _ in cuts] and all(t in S for S, t in cuts)


def test_a_tour_has_nothing_to_cut() -> None:
    inst = random_matrix_instance(np.random.default_rng(3), 6, 1)
    g = EndpointGraph.of(inst)
    z = g.route_edges([(p, p % 2) for p in range(1, 7)])
    need = np.r_[0.0, np.full(6, 2.0)]
    assert whole_line_cuts(g.support(z), need) == []
    assert integer_components(g.support(z, 0.5), need > 0) == []


def test_demand_decides_which_lines_a_cut_is_for() -> None:
    # a vehicle of the fleet model serves lines 1, 2 only: the stray cycle 3-4 belongs to no line it serves
    W = np.zeros((5, 5))
    W[0, 1] = W[1, 0] = W[1, 2] = W[2, 1] = W[2, 0] = W[0, 2] = 1.0
    W[3, 4] = W[4, 3] = 2.0
    assert whole_line_cuts(W, np.array([0.0, 2.0, 2.0, 0.0, 0.0])) == []
    assert whole_line_cuts(W, np.array([0.0, 2.0, 2.0, 0.0, 2.0])) == [(frozenset({4}), 4)]
