"""The passable graph and the distance tensor d* built from it (hand-checked)."""

from __future__ import annotations

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.geometry.graph import PassableGraph, distance_tensor
from instances.instance import Instance
from instances.machines import fleet
from tests.helpers import assert_metric


def small_graph() -> tuple[PassableGraph, np.ndarray]:
    """Depot 0 at (0,0); a road along y = 0 and y = 10; line 1 from (5,0) to (5,10),
    line 2 from (15,0) to (15,10). The lines themselves are not edges."""
    g = PassableGraph()
    pts = [(0, 0), (5, 0), (15, 0), (5, 10), (15, 10), (0, 10)]
    for p in pts:
        g.add_node(p)
    for u, v in [(0, 1), (1, 2), (0, 5), (5, 3), (3, 4)]:
        g.add_edge(u, v)
    en = np.array([[0, 0], [1, 3], [2, 4]])
    return g, en


def test_distance_tensor_from_graph_by_hand():
    g, en = small_graph()
    d = distance_tensor(g, en)
    # depot -> line 1 bottom 5; -> line 1 top 0->5->3: 10 + 5 = 15
    assert d[0, 1, 0, 0] == pytest.approx(5) and d[0, 1, 0, 1] == pytest.approx(15)
    # line 1 bottom -> line 2 bottom 10; line 1 top -> line 2 bottom: 3->5->0->1->2 = 5+10+5+10
    assert d[1, 2, 0, 0] == pytest.approx(10) and d[1, 2, 1, 0] == pytest.approx(30)
    # across line 1 without crossing the crop: bottom -> depot -> top = 5 + 10 + 5
    assert d[1, 1, 0, 1] == pytest.approx(20)
    inst = Instance("g", np.array([0.0, 10, 10]), d, fleet("paper4"))
    assert_metric(inst)


def test_disconnected_graph_is_refused():
    g, en = small_graph()
    lone = g.add_node((30, 0))
    en = np.vstack([en, [lone, 4]])
    with pytest.raises(EdvrpError, match="entrance 0 of line 3 has no passable path to the depot"):
        distance_tensor(g, en)
