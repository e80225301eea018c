r"""The endpoint graph shared by the endpoint tour and fleet models.

Nodes are the depot 0 and the 2L line endpoints; endpoint (i, a) is node
``2i + a - 1``. Each line's own edge {(i,0), (i,1)} is the work and is fixed
in every route; the variables are the *idle edges* between endpoints of
different lines (cost :math:`d_{ijab}`) and the depot edges (cost
:math:`d_{0i0a}`). The graph is undirected, so the models that use it need d
symmetric (:func:`is_symmetric`, :math:`d_{ijab} = d_{jiba}`): the direction a
route is driven in then does not matter.

A route is recovered by walking from the depot (:func:`walk`); a line's
entrance is the endpoint where the walk arrives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from instances.instance import Instance
from models.mip.separation import line_support

Route = list[tuple[int, int]]


def is_symmetric(instance: Instance, rtol: float = 1e-9) -> bool:
    """True when :math:`d_{ijab} = d_{jiba}` for every pair of endpoints of different lines and the depot
    (in every distance profile)."""
    L = instance.n_lines
    idx = np.array([0] + list(range(2, 2 * L + 2)))
    line = np.array([0] + [i for i in range(1, L + 1) for _ in (0, 1)])
    used = line[:, None] != line[None, :]
    for p in range(instance.n_profiles):
        S = instance.profile_flat(p)[np.ix_(idx, idx)]
        scale = max(1.0, float(np.abs(S[used]).max())) if used.any() else 1.0
        if not np.all(np.abs(S - S.T)[used] <= rtol * scale):
            return False
    return True


def node(p: int, e: int) -> int:
    """Endpoint node of entrance e of line p."""
    return 2 * p + e - 1


@dataclass
class EndpointGraph:
    """Idle edges of the endpoint graph: ``u[e] < v[e]`` with cost ``cost[e]`` (idle metres)."""

    n_lines: int
    u: np.ndarray
    v: np.ndarray
    cost: np.ndarray

    def __post_init__(self) -> None:
        L = self.n_lines
        self.line_of = np.concatenate([[0], np.repeat(np.arange(1, L + 1), 2)])
        self.index = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(self.u, self.v))}
        inc: list[list[int]] = [[] for _ in range(2 * L + 1)]
        for e, (a, b) in enumerate(zip(self.u, self.v)):
            inc[int(a)].append(e)
            inc[int(b)].append(e)
        self.incident = [np.array(x, dtype=np.int64) for x in inc]

    @property
    def n_edges(self) -> int:
        return int(self.u.size)

    @classmethod
    def of(cls, instance: Instance) -> EndpointGraph:
        """The idle edges and their costs (upper triangle of the flat matrix, both directions averaged)."""
        D = instance.flat_distance
        L = instance.n_lines
        flat = np.array([0] + list(range(2, 2 * L + 2)))  # node -> flat_distance index
        line = np.concatenate([[0], np.repeat(np.arange(1, L + 1), 2)])
        iu, ju = np.triu_indices(2 * L + 1, 1)
        keep = line[iu] != line[ju]
        iu, ju = iu[keep], ju[keep]
        # symmetric to tolerance: price an edge by the mean of its two directions
        cost = 0.5 * (D[flat[iu], flat[ju]] + D[flat[ju], flat[iu]])
        return cls(L, iu.astype(np.int64), ju.astype(np.int64), cost)

    def route_edges(self, route: Route) -> np.ndarray:
        """Edge counts of one route from and back to the depot (a one-line route uses both depot edges)."""
        z = np.zeros(self.n_edges)
        if not route:
            return z
        prev = 0
        for p, e in route:
            a, b = sorted((prev, node(p, e)))
            z[self.index[(a, b)]] += 1.0
            prev = node(p, 1 - e)
        a, b = sorted((prev, 0))
        z[self.index[(a, b)]] += 1.0
        return z

    def support(self, z: np.ndarray, tol: float = 1e-6) -> np.ndarray:
        """The edge weights contracted to lines (:func:`models.mip.separation.line_support`)."""
        m = z > tol
        return line_support(self.n_lines, self.line_of[self.u[m]], self.line_of[self.v[m]], z[m])

    def walk(self, z: np.ndarray) -> tuple[Route, list[list[int]]]:
        """The route through the depot and the lines of the other cycles of an integer z."""
        L = self.n_lines
        chosen = np.flatnonzero(z > 0.5)
        nbr: list[list[int]] = [[] for _ in range(2 * L + 1)]
        for k in chosen:
            a, b = int(self.u[k]), int(self.v[k])
            nbr[a].append(b)
            nbr[b].append(a)
        seen = np.zeros(L + 1, dtype=bool)
        seen[0] = True

        def cycle(start: int) -> Route:
            steps: Route = []
            at = start
            while True:
                p, e = (at + 1) // 2, (at + 1) % 2
                steps.append((p, e))
                seen[p] = True
                nxt = [w for w in nbr[node(p, 1 - e)] if w != 0 and not seen[(w + 1) // 2]]
                if not nxt:
                    return steps
                at = nxt[0]

        route = cycle(nbr[0][0]) if nbr[0] else []
        others = [[q for q, _ in cycle(node(p, 0))] for p in range(1, L + 1) if not seen[p]]
        return route, others


__all__ = ["EndpointGraph", "is_symmetric", "node"]
