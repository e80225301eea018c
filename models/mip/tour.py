r"""One-route distance MIP on line endpoints: a symmetric TSP with fixed work edges.

When d obeys the triangle inequality one route is optimal for the distance
objective (merging two routes never adds idle metres); when d is also
symmetric the problem is a symmetric TSP on the endpoint graph
(:mod:`models.mip.endpoints`): binary idle edges :math:`z_e`,

.. math::

    \min \sum_e c_e z_e \quad\text{s.t.}\quad
    z(\delta(u)) = 1 \ \forall u \ne 0, \qquad z(\delta(0)) = 2,

    z(\delta(V(S))) \ge 2 \quad \forall S \subseteq \{1..L\}, S \ne \emptyset

with V(S) both endpoints of every line in S (a cut over whole lines; the
one-line route uses both depot edges of its line). A subtour constraint is
written in whichever of the equivalent forms :math:`z(\delta(V(S))) \ge 2`
or :math:`z(E(V(S))) \le |S| - 1` has fewer terms. The cuts are separated by
:mod:`models.mip.separation` in the rounds of :mod:`models.mip.cutloop`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix

from instances.instance import Instance
from instances.plans.construct import insert_lines
from models.mip.endpoints import EndpointGraph
from models.mip.separation import integer_components, whole_line_cuts

Route = list[tuple[int, int]]


class TourModel:
    """The one-route endpoint model loaded into HiGHS ``h`` (a :class:`~models.mip.cutloop.CutModel`)."""

    objective = "distance"
    scale = 1.0
    lp_share = 1.0
    complete = False

    def __init__(self, instance: Instance, h: Any) -> None:
        self.instance = instance
        self.graph = g = EndpointGraph.of(instance)
        L, E = instance.n_lines, g.n_edges
        self.max_lp_rounds = 500 if L >= 3 else 0
        self.note = "distance: one route (triangle inequality holds), symmetric endpoint tour"
        h.addCols(E, g.cost, np.zeros(E), np.ones(E), 0, np.array([], dtype=np.int32),
                  np.array([], dtype=np.int32), np.array([]))
        n_nodes = 2 * L + 1
        rows = np.concatenate([g.u, g.v])
        cols = np.concatenate([np.arange(E), np.arange(E)])
        A = csr_matrix((np.ones(2 * E), (rows, cols)), shape=(n_nodes, E))
        deg = np.ones(n_nodes)
        deg[0] = 2.0
        h.addRows(n_nodes, deg, deg, A.nnz, A.indptr[:-1].astype(np.int32), A.indices.astype(np.int32), A.data)
        self.n_cols = E
        self._need = np.r_[0.0, np.full(L, 2.0)]

    def integer_columns(self) -> np.ndarray:
        return np.arange(self.graph.n_edges)

    def start_columns(self, plan: Sequence[Route]) -> np.ndarray:
        return self.graph.route_edges([tuple(s) for r in plan for s in r])

    def separate(self, x: np.ndarray) -> list[frozenset[int]]:
        return [S for S, _ in whole_line_cuts(self.graph.support(x), self._need)]

    def subtour_cuts(self, x: np.ndarray) -> list[frozenset[int]]:
        return integer_components(self.graph.support(x, 0.5), self._need > 0)

    def read(self, x: np.ndarray) -> tuple[list[Route], list[frozenset[int]]]:
        route, others = self.graph.walk(x)
        if others:
            route = insert_lines(self.instance, [route], [p for c in others for p in c], open_routes=1)[0]
        plan = [route] + [[] for _ in range(self.instance.n_machines - 1)]
        return plan, self.subtour_cuts(x) if others else []

    def cut_row(self, S: frozenset[int]) -> tuple[np.ndarray, np.ndarray, float, float]:
        g = self.graph
        inS = np.zeros(self.instance.n_lines + 1, dtype=bool)
        inS[list(S)] = True
        iu, iv = inS[g.line_of[g.u]], inS[g.line_of[g.v]]
        inside = np.flatnonzero(iu & iv)
        cross = np.flatnonzero(iu ^ iv)
        if inside.size <= cross.size:
            return inside, np.ones(inside.size), -math.inf, float(len(S) - 1)
        return cross, np.ones(cross.size), 2.0, math.inf


__all__ = ["TourModel"]
