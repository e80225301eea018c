r"""One-route distance MIP on line endpoints: a symmetric TSP with fixed work edges (HiGHS).

When d obeys the triangle inequality one route is optimal for the distance
objective (merging two routes never adds idle metres); when d is also
symmetric, :math:`d_{ijab} = d_{jiba}`, the direction a route is driven in
does not matter, and the problem is a symmetric TSP:

* nodes: the depot 0 and the 2L line endpoints (i, a), a in {0, 1};
* each line's own edge {(i,0), (i,1)} is fixed in the tour (the work);
* binary idle edges :math:`z_{uv}` between endpoints of different lines, cost
  :math:`d_{ijab}`, and depot edges :math:`z_{0u}`, cost :math:`d_{0i0a}`.

.. math::

    \min \sum_e c_e z_e \quad\text{s.t.}\quad
    z(\delta(u)) = 1 \ \forall u \ne 0, \qquad z(\delta(0)) = 2,

    z(\delta(V(S))) \ge 2 \quad \forall S \subseteq \{1..L\}, S \ne \emptyset

with V(S) both endpoints of every line in S (a cut over whole lines; the one-line
route uses both depot edges of its line). The subtour constraints are written
in whichever of the equivalent forms :math:`z(\delta(V(S))) \ge 2` or
:math:`z(E(V(S))) \le |S| - 1` has fewer terms. They are separated first on the
LP relaxation (connected components, then a minimum depot-line cut by max flow
on the support graph with lines contracted to single nodes, scipy), then in
integer rounds (connected components of each integer solution HiGHS reports,
including its improving incumbents). HiGHS is driven directly through
``highspy``: one model, switched between LP and MIP, cuts appended as rows.

The route is recovered by walking from the depot; a line's entrance is the
endpoint where the walk arrives.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, maximum_flow

from instances.instance import Instance
from models.highs import configured_highs, end_status, run_mip, set_time_limit, start_accepted

log = logging.getLogger(__name__)

Route = list[tuple[int, int]]


def is_symmetric(instance: Instance, rtol: float = 1e-9) -> bool:
    """True when :math:`d_{ijab} = d_{jiba}` for every pair of endpoints of different lines and the depot."""
    D = instance.flat_distance
    L = instance.n_lines
    idx = np.array([0] + list(range(2, 2 * L + 2)))
    S = D[np.ix_(idx, idx)]
    line = np.array([0] + [i for i in range(1, L + 1) for _ in (0, 1)])
    used = line[:, None] != line[None, :]
    scale = max(1.0, float(np.abs(S[used]).max())) if used.any() else 1.0
    return bool(np.all(np.abs(S - S.T)[used] <= rtol * scale))


@dataclass
class TourModel:
    """Edges of the endpoint graph. Node 0 = depot, node 2i + a - 1 = endpoint (i, a) for i >= 1."""

    n_lines: int
    u: np.ndarray  # (E,) first node of each idle edge
    v: np.ndarray  # (E,) second node
    cost: np.ndarray  # (E,) idle metres
    cuts: list[frozenset[int]] = field(default_factory=list)

    @property
    def line_of(self) -> np.ndarray:
        """Line of every node (0 for the depot)."""
        return np.concatenate([[0], np.repeat(np.arange(1, self.n_lines + 1), 2)])


def build_tour(instance: Instance) -> TourModel:
    """The idle edges of the endpoint graph and their costs (upper triangle of the flat matrix)."""
    D = instance.flat_distance
    L = instance.n_lines
    flat = np.array([0] + list(range(2, 2 * L + 2)))  # node -> flat_distance index
    line = np.concatenate([[0], np.repeat(np.arange(1, L + 1), 2)])
    iu, ju = np.triu_indices(2 * L + 1, 1)
    keep = line[iu] != line[ju]
    iu, ju = iu[keep], ju[keep]
    # symmetric to tolerance: price an edge by the mean of its two directions
    cost = 0.5 * (D[flat[iu], flat[ju]] + D[flat[ju], flat[iu]])
    return TourModel(L, iu.astype(np.int64), ju.astype(np.int64), cost)


def _node(p: int, e: int) -> int:
    return 2 * p + e - 1


def route_edges(tm: TourModel, route: Route) -> np.ndarray:
    """0/1 edge vector of a single route visiting every line (the MIP start)."""
    pos = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(tm.u, tm.v))}
    z = np.zeros(tm.u.size)
    prev = 0
    for p, e in route:
        a, b = sorted((prev, _node(p, e)))
        z[pos[(a, b)]] = 1.0
        prev = _node(p, 1 - e)
    a, b = sorted((prev, 0))
    z[pos[(a, b)]] = 1.0
    return z


def walk(tm: TourModel, z: np.ndarray) -> tuple[Route, list[list[int]]]:
    """The route through the depot and the lines of the other cycles of an integer z."""
    L = tm.n_lines
    chosen = np.flatnonzero(z > 0.5)
    nbr: list[list[int]] = [[] for _ in range(2 * L + 1)]
    for k in chosen:
        a, b = int(tm.u[k]), int(tm.v[k])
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
            out = _node(p, 1 - e)
            nxt = [w for w in nbr[out] if w != 0 and not seen[(w + 1) // 2]]
            if not nxt:
                return steps
            at = nxt[0]

    route = cycle(nbr[0][0]) if nbr[0] else []
    others = []
    for p in range(1, L + 1):
        if not seen[p]:
            others.append([q for q, _ in cycle(_node(p, 0))])
    return route, others


def components(tm: TourModel, z: np.ndarray, tol: float = 1e-6) -> list[frozenset[int]]:
    """Line sets of the connected components of the support graph (lines contracted) without the depot."""
    L = tm.n_lines
    line = tm.line_of
    m = z > tol
    a, b = line[tm.u[m]], line[tm.v[m]]
    G = csr_matrix((np.ones(a.size), (a, b)), shape=(L + 1, L + 1))
    n, lab = connected_components(G, directed=False)
    if n == 1:
        return []
    return [frozenset(int(p) for p in np.flatnonzero(lab == c)) for c in range(n) if c != lab[0]]


def separate(tm: TourModel, z: np.ndarray, tol: float = 1e-6) -> list[frozenset[int]]:
    r"""Whole-line subtour cuts violated by a fractional z.

    First the components of the support graph; if it is connected, for every
    line t not yet in a cut, a minimum 0-t cut of the contracted graph
    (capacities :math:`w_{ij} = \sum z` over edges between lines i and j,
    scaled to integers for scipy's max flow); a cut below 2 gives S = the
    sink side.
    """
    comps = components(tm, z, tol)
    if comps:
        return comps
    L = tm.n_lines
    line = tm.line_of
    m = z > tol
    a, b, w = line[tm.u[m]], line[tm.v[m]], z[m]
    W = np.zeros((L + 1, L + 1))
    np.add.at(W, (a, b), w)
    W = W + W.T
    scale = 1e6
    C = csr_matrix(np.round(W * scale).astype(np.int64))
    found: dict[frozenset[int], None] = {}
    covered: set[int] = set()
    for t in range(1, L + 1):
        if t in covered:
            continue
        res = maximum_flow(C, 0, t)
        if res.flow_value >= (2.0 - 1e-4) * scale:
            continue
        # source side: nodes reachable from 0 in the residual graph
        F = res.flow.toarray() if hasattr(res.flow, "toarray") else np.asarray(res.flow)
        R = (C.toarray() - F) > 0
        reach = np.zeros(L + 1, dtype=bool)
        reach[0] = True
        stack = [0]
        while stack:
            x = stack.pop()
            for y in np.flatnonzero(R[x] & ~reach):
                reach[y] = True
                stack.append(int(y))
        S = frozenset(int(p) for p in np.flatnonzero(~reach))
        if S and S not in found:
            found[S] = None
            covered |= S
    return list(found)


def _cut_row(tm: TourModel, S: frozenset[int]) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Indices, coefficients and bounds of the sparser form of the subtour constraint for S."""
    line = tm.line_of
    inS = np.zeros(tm.n_lines + 1, dtype=bool)
    inS[list(S)] = True
    iu, iv = inS[line[tm.u]], inS[line[tm.v]]
    inside = np.flatnonzero(iu & iv)
    cross = np.flatnonzero(iu ^ iv)
    if inside.size <= cross.size:
        return inside, np.ones(inside.size), -math.inf, float(len(S) - 1)
    return cross, np.ones(cross.size), 2.0, math.inf


@dataclass
class TourResult:
    """What :func:`solve_tour` found: the best route, its model cost, the bound and the status."""

    route: Route | None
    value: float
    bound: float
    status: str
    lp_rounds: int
    cut_rounds: int
    n_cuts: int
    columns: int
    start_accepted: bool | None
    log_lines: list[str]


def _repair(instance: Instance, route: Route, others: list[list[int]]) -> Route:
    """Cheapest insertion of the lines of the other cycles into the route (a valid incumbent)."""
    D = instance.flat_distance
    route = list(route)
    for cyc in others:
        for p in cyc:
            best = (math.inf, 0, 0)
            for k in range(len(route) + 1):
                # gap k sits between the leave node of step k-1 (or depot) and the enter node of step k
                lv = 0 if k == 0 else 2 * route[k - 1][0] + 1 - route[k - 1][1]
                en = 0 if k == len(route) else 2 * route[k][0] + route[k][1]
                for e in (0, 1):
                    delta = D[lv, 2 * p + e] + D[2 * p + 1 - e, en] - D[lv, en]
                    if delta < best[0]:
                        best = (delta, k, e)
            _, k, e = best
            route.insert(k, (p, e))
    return route


def solve_tour(instance: Instance, deadline: float = math.inf, mip_gap: float | None = 1e-6,
               threads: int = 1, start: Route | None = None, verbose: bool = False, seed: int = 0,
               highs_options: dict[str, Any] | None = None, max_lp_rounds: int = 500) -> TourResult:
    """Solve the one-route distance problem on the endpoint graph.

    Parameters
    ----------
    instance : Instance
        Must be symmetric (:func:`is_symmetric`); the triangle inequality is
        the caller's reason for one route.
    deadline : float
        ``time.perf_counter()`` value by which the solve must end.
    start : list of (line, entrance), optional
        A single route over every line, handed to HiGHS as the MIP start.

    Returns
    -------
    TourResult
        ``value`` is the model's cost of ``route`` (the caller re-scores it);
        ``bound`` a valid lower bound on the optimum.
    """
    import highspy

    L = instance.n_lines
    tm = build_tour(instance)
    E = tm.u.size
    n_nodes = 2 * L + 1
    h, lines = configured_highs(verbose, threads, seed, mip_gap, highs_options)
    h.addCols(E, tm.cost, np.zeros(E), np.ones(E), 0, np.array([], dtype=np.int32),
              np.array([], dtype=np.int32), np.array([]))
    # degree rows: column-wise incidence -> row-wise
    rows = np.concatenate([tm.u, tm.v])
    cols = np.concatenate([np.arange(E), np.arange(E)])
    A = csr_matrix((np.ones(2 * E), (rows, cols)), shape=(n_nodes, E))
    deg = np.ones(n_nodes)
    deg[0] = 2.0
    h.addRows(n_nodes, deg, deg, A.nnz, A.indptr[:-1].astype(np.int32), A.indices.astype(np.int32), A.data)

    def add_cuts(cuts: list[frozenset[int]]) -> int:
        new = [S for S in cuts if S not in seen_cuts]
        for S in new:
            idx, val, lo, hi = _cut_row(tm, S)
            h.addRow(lo, hi, idx.size, idx.astype(np.int32), val)
            seen_cuts.add(S)
            tm.cuts.append(S)
        return len(new)

    seen_cuts: set[frozenset[int]] = set()
    best_route: Route | None = list(start) if start is not None else None
    best_val = math.inf
    if best_route is not None:
        best_val = float(tm.cost @ route_edges(tm, best_route))
    bound = -math.inf
    status = "time_limit"
    lp_rounds = cut_rounds = 0
    accepted: bool | None = None

    def set_limit() -> bool:
        return set_time_limit(h, deadline)

    # --- LP rounds ---------------------------------------------------------
    if L >= 3:
        while lp_rounds < max_lp_rounds and set_limit():
            h.run()
            if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
                break
            z = np.asarray(h.getSolution().col_value)
            bound = max(bound, float(h.getInfo().objective_function_value))
            cuts = separate(tm, z)
            if not add_cuts(cuts):
                break
            lp_rounds += 1
        log.info("tour LP: %d round(s), %d cut(s), bound %.6g", lp_rounds, len(tm.cuts), bound)

    # --- integer rounds ----------------------------------------------------
    h.changeColsIntegrality(E, np.arange(E, dtype=np.int32), np.full(E, highspy.HighsVarType.kInteger))
    pending: list[frozenset[int]] = []

    def on_solution(ev: Any) -> None:  # cuts from every integer solution HiGHS finds
        zz = np.asarray(ev.data_out.mip_solution)
        pending.extend(components(tm, zz, 0.5))

    h.cbMipImprovingSolution.subscribe(on_solution)
    first = True
    while set_limit():
        ms, stop, db = run_mip(h, None if best_route is None else route_edges(tm, best_route), lines)
        if first and start is not None:
            accepted = start_accepted(lines)
        first = False
        bound = max(bound, db)
        if stop is not None:
            status = stop
            break
        z = np.asarray(h.getSolution().col_value)
        route, others = walk(tm, z)
        if others:
            route = _repair(instance, route, others)
        val = float(tm.cost @ route_edges(tm, route))
        if best_route is None or val < best_val - 1e-9 * max(1.0, abs(best_val)):
            best_val, best_route = val, route
        cuts = components(tm, z, 0.5) + pending
        pending.clear()
        n_new = add_cuts(cuts)
        if not others:
            status = end_status(ms)
            break
        cut_rounds += 1
        log.info("tour round %d: %d new cut(s), bound %.6g, best %.6g", cut_rounds, n_new, bound, best_val)
        if ms not in (highspy.HighsModelStatus.kOptimal, highspy.HighsModelStatus.kTimeLimit):
            status = "error"
            break
    return TourResult(best_route, best_val, bound, status, lp_rounds, cut_rounds, len(tm.cuts), E,
                      accepted, lines)
