r"""The one whole-line subtour separator of every MIP (directed, endpoint tour, endpoint fleet).

All three models forbid a route that does not reach the depot through a cut
over *whole lines*: for a set S of lines (both direction nodes / both
endpoints of each), the weight of the (fractional) solution crossing
:math:`\delta(V(S))` must be at least the line's demand,

.. math:: x(\delta(V(S))) \ge r_t \qquad \forall S \ni t,

with :math:`r_t = 2` when every line is served by the model's one route set
(directed and tour models: in- and out-degree 1 per line) and
:math:`r_t = 2 a_{tk}` for vehicle k of the fleet model. The solution is
contracted to a graph on the depot 0 and the lines 1..L (:func:`line_support`);
then

1. every connected component of its support that misses the depot gives
   S = its lines with positive demand (cut weight 0), cut for its line of
   largest demand;
2. if the support is connected, for every line t (largest demand first, not
   yet in a found set) a minimum 0-t cut by max flow (scipy, capacities scaled
   to integers) below :math:`r_t` gives S = the sink side (an interrupt ends
   this loop early; the cuts found so far are valid).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components, maximum_flow

from instances.stopping import interrupt_requested

#: Max-flow capacities are the weights times this, rounded (scipy's max flow is integral).
FLOW_SCALE = 1e6


def line_support(n_lines: int, a_line: np.ndarray, b_line: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Symmetric (L+1, L+1) weights between the depot 0 and the lines: w summed over edges a-b, loops dropped."""
    W = np.zeros((n_lines + 1, n_lines + 1))
    keep = a_line != b_line
    np.add.at(W, (a_line[keep], b_line[keep]), w[keep])
    return W + W.T


def support_components(W: np.ndarray, need: np.ndarray, tol: float = 1e-6) -> list[tuple[frozenset[int], int]]:
    """Components of ``W > tol`` without the depot, as (lines with demand > tol, line of largest demand)."""
    n, lab = connected_components(csr_matrix(W > tol), directed=False)
    out = []
    for c in range(n):
        if c == lab[0]:
            continue
        members = np.flatnonzero((lab == c) & (need > tol))
        if members.size:
            t = int(members[np.argmax(need[members])])
            out.append((frozenset(int(p) for p in members), t))
    return out


def min_cut_sets(W: np.ndarray, need: np.ndarray, min_need: float = 1e-3) -> list[tuple[frozenset[int], int]]:
    """For each line t (largest demand first, not yet covered) a 0-t cut of weight below need[t]: (sink side, t)."""
    C = csr_matrix(np.round(W * FLOW_SCALE).astype(np.int64))
    found: dict[frozenset[int], int] = {}
    covered: set[int] = set()
    for t in np.argsort(-need[1:], kind="stable") + 1:
        t = int(t)
        if interrupt_requested():  # the cuts found so far are valid; the caller stops
            break
        if need[t] < min_need or t in covered:
            continue
        res = maximum_flow(C, 0, t)
        if res.flow_value >= (need[t] - 1e-4) * FLOW_SCALE:
            continue
        R = C - res.flow  # residual capacities (flow is antisymmetric)
        R.data = np.where(R.data > 0, 1, 0)
        R.eliminate_zeros()
        reach = breadth_first_order(R, 0, directed=True, return_predecessors=False)
        inside = np.ones(W.shape[0], dtype=bool)
        inside[reach] = False
        S = frozenset(int(p) for p in np.flatnonzero(inside))
        if t in S and S not in found:
            found[S] = t
            covered |= S
    return list(found.items())


def whole_line_cuts(W: np.ndarray, need: np.ndarray, tol: float = 1e-6) -> list[tuple[frozenset[int], int]]:
    """Violated whole-line cuts of a contracted solution (see the module docstring): (S, t) pairs."""
    comps = support_components(W, need, tol)
    if comps:
        return [(S, t) for S, t in comps if need[t] > 1e-4]
    return min_cut_sets(W, need)


def integer_components(W: np.ndarray, served: np.ndarray) -> list[frozenset[int]]:
    """Line sets of the subtours of an integer solution: components of ``W > 0.5`` without the depot."""
    need = served.astype(float)
    return [S for S, _ in support_components(W, need, 0.5)]


__all__ = ["line_support", "support_components", "min_cut_sets", "whole_line_cuts", "integer_components",
           "FLOW_SCALE"]
