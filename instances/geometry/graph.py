"""The passable graph and the shortest-path distances d* over it.

A :class:`PassableGraph` is an undirected weighted graph whose nodes may carry
2-D coordinates (farm roads, headland links, connectors) or not (external
benchmark graphs). Shortest paths use :func:`scipy.sparse.csgraph.dijkstra`
(imported when first needed: a farm whose d* is cached never loads scipy).
:func:`distance_tensor` turns it into the instance tensor
``d[i, j, a, b]`` for the lines' entrance nodes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from instances.errors import EdvrpError

if TYPE_CHECKING:
    from scipy.sparse import csr_matrix


@dataclass
class PassableGraph:
    """Undirected graph; edge weight defaults to the Euclidean length.

    ``kinds`` records what each edge is (``road``, ``headland``,
    ``connector``, ``line`` ...) for rendering and checks.
    """

    points: list[tuple[float, float] | None] = field(default_factory=list)
    edges: dict[tuple[int, int], float] = field(default_factory=dict)
    kinds: dict[tuple[int, int], str] = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return len(self.points)

    def add_node(self, xy: tuple[float, float] | None = None) -> int:
        self.points.append(None if xy is None else (float(xy[0]), float(xy[1])))
        return len(self.points) - 1

    def add_edge(self, u: int, v: int, weight: float | None = None, kind: str = "road") -> None:
        """Add edge {u, v}; a parallel edge keeps the smaller weight."""
        if u == v:
            return
        if weight is None:
            pu, pv = self.points[u], self.points[v]
            if pu is None or pv is None:
                raise EdvrpError(f"graph: edge ({u}, {v}) needs a weight (its nodes have no coordinates)")
            weight = float(np.hypot(pu[0] - pv[0], pu[1] - pv[1]))
        if not weight >= 0:
            raise EdvrpError(f"graph: edge ({u}, {v}) has negative weight {weight}")
        key = (min(u, v), max(u, v))
        if key not in self.edges or weight < self.edges[key]:
            self.edges[key] = float(weight)
            self.kinds[key] = kind

    def matrix(self) -> csr_matrix:
        """Symmetric sparse adjacency matrix (explicit zeros kept as tiny weights)."""
        from scipy.sparse import csr_matrix

        n = self.n_nodes
        if not self.edges:
            return csr_matrix((n, n))
        uv = np.array(list(self.edges.keys()), dtype=np.int64)
        w = np.array(list(self.edges.values()), dtype=float)
        # csgraph treats stored zeros in sparse input as missing edges
        w = np.where(w == 0, 1e-12, w)
        rows = np.concatenate([uv[:, 0], uv[:, 1]])
        cols = np.concatenate([uv[:, 1], uv[:, 0]])
        return csr_matrix((np.concatenate([w, w]), (rows, cols)), shape=(n, n))

    def shortest(self, sources: np.ndarray | list[int]) -> tuple[np.ndarray, np.ndarray]:
        """Distances and predecessors from each source to every node."""
        from scipy.sparse.csgraph import dijkstra

        dist, pred = dijkstra(self.matrix(), directed=False, indices=np.asarray(sources),
                              return_predecessors=True)
        return dist, pred

    def path(self, u: int, v: int) -> list[int]:
        """Node ids of one shortest path from u to v (inclusive)."""
        dist, pred = self.shortest([u])
        if not np.isfinite(dist[0, v]):
            raise EdvrpError(f"graph: no passable path from node {u} to node {v}")
        out = [v]
        while out[-1] != u:
            out.append(int(pred[0, out[-1]]))
        return out[::-1]


def distance_tensor(graph: PassableGraph, entrance_nodes: np.ndarray) -> np.ndarray:
    """``d[i, j, a, b]`` = shortest distance from entrance a of i to entrance b of j.

    Parameters
    ----------
    entrance_nodes : (L+1, 2) int array
        Graph node of entrance a of node i; row 0 is the depot (both columns
        the same node).

    Raises
    ------
    EdvrpError
        When some entrance has no path to the depot (a disconnected graph).
    """
    en = np.asarray(entrance_nodes, dtype=np.int64)
    n = en.shape[0]
    uniq, inv = np.unique(en.ravel(), return_inverse=True)
    dist, _ = graph.shortest(uniq)
    sub = dist[:, uniq][inv][:, inv]  # (2n, 2n) in (i, a) order
    sub = np.where(sub <= 1e-9, 0.0, sub)  # undo the tiny weights of zero-length edges
    unreachable = ~np.isfinite(sub[0])
    if unreachable.any():
        k = int(np.flatnonzero(unreachable)[0])
        raise EdvrpError(
            f"graph: entrance {k % 2} of line {k // 2} has no passable path to the depot (disconnected graph)"
        )
    return sub.reshape(n, 2, n, 2).transpose(0, 2, 1, 3).copy()
