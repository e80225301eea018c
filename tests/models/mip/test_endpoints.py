"""models.mip.endpoints: the endpoint graph of the tour and fleet models, routes as edges and back."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.instance import Instance
from instances.solution import Solution
from models.mip.endpoints import EndpointGraph, is_symmetric, node


def test_graph_has_every_idle_edge_once():
    inst = random_matrix_instance(np.random.default_rng(2), 3, 1)
    g = EndpointGraph.of(inst)
    L = 3
    # depot-endpoint edges 2L, endpoint pairs of different lines 4 * L (L - 1) / 2; no line's own edge
    assert g.n_edges == 2 * L + 4 * L * (L - 1) // 2
    assert (g.u < g.v).all() and (g.line_of[g.u] != g.line_of[g.v]).all()
    assert node(2, 1) == 4 and g.cost[g.index[(0, node(2, 1))]] == pytest.approx(inst.distance[0, 2, 0, 1])


def test_route_edges_and_walk_round_trip() -> None:
    inst = random_matrix_instance(np.random.default_rng(8), 6, 1)
    g = EndpointGraph.of(inst)
    route = [(3, 1), (1, 0), (6, 1), (2, 0), (5, 0), (4, 1)]
    z = g.route_edges(route)
    assert z.sum() == 7  # L + 1 idle edges
    back, others = g.walk(z)
    assert others == []
    # the walk may leave the depot the other way round: same tour reversed
    reverse = [(p, 1 - e) for p, e in reversed(route)]
    assert back in (route, reverse)
    assert float(g.cost @ z) == pytest.approx(evaluate(inst, Solution((tuple(route),))).value("distance"))


def test_a_one_line_route_uses_both_depot_edges_of_the_line() -> None:
    inst = random_matrix_instance(np.random.default_rng(5), 1, 1)
    g = EndpointGraph.of(inst)
    z = g.route_edges([(1, 0)])
    assert z.tolist() == [1.0, 1.0] and g.walk(z)[0] in ([(1, 0)], [(1, 1)])
    assert g.route_edges([]).sum() == 0


def test_walk_finds_the_other_cycles() -> None:
    inst = random_matrix_instance(np.random.default_rng(9), 4, 1)
    g = EndpointGraph.of(inst)
    # endpoints: (i, a) -> 2i + a - 1. Depot - line 1 - line 2 - depot, and a cycle lines 3-4.
    z = np.zeros(g.n_edges)
    for x, y in [(0, 1), (2, 3), (4, 0), (5, 7), (6, 8)]:
        z[g.index[tuple(sorted((x, y)))]] = 1.0
    back, others = g.walk(z)
    assert sorted(p for p, _ in back) == [1, 2] and [sorted(c) for c in others] == [[3, 4]]
    W = g.support(z)
    assert W.shape == (5, 5) and np.array_equal(W, W.T)
    assert W[0, 1] == W[1, 2] == W[2, 0] == 1.0 and W[3, 4] == 2.0 and W[0, 3] == 0.0


def test_symmetry_check() -> None:
    assert is_symmetric(generate_instance(lines=4, machines=2, seed=0))
    rng = np.random.default_rng(17)
    base = random_matrix_instance(rng, 5, 2)
    assert is_symmetric(base)
    # a potential shift d'(u, v) = d(u, v) + p(v) - p(u) keeps the triangle inequality, breaks symmetry
    p = np.concatenate([[0.0, 0.0], rng.uniform(0.0, 0.5, 2 * base.n_lines)]).reshape(-1, 2)
    d = base.distance + p[None, :, None, :] - p[:, None, :, None]
    asym = Instance("asym", base.line_length, d, base.machines)
    assert asym.obeys_triangle() and not is_symmetric(asym)
