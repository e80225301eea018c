r"""Cheap combinatorial lower bounds on the optimum of each objective.

A MIP's bound under a short time limit can be far from the optimum (the
makespan model's root LP is hard on paper-size farms), so a certificate takes
the larger of the MIP's bound and this one. Both are valid lower bounds.

Ingredients (d the distance tensor, a_k = v_w, b_k = v_v of machine k, l_i the
line lengths):

* :math:`o_i = \min_e d[0, i, 0, e]`: idle from the depot into line i;
* :math:`\iota = \min_{i, x} d[i, 0, x, 0]`: idle from any line end home;
* :math:`g_i = \min_{j \ne i, x, f} d[j, i, x, f]`: idle into line i from
  another line (0 when L = 1).

A non-empty route :math:`(p_1, \dots, p_n)` has idle distance
:math:`s \ge o_{p_1} + \sum_{j \ge 2} g_{p_j} + \iota
= (o_{p_1} - g_{p_1}) + \iota + \sum_{i \in R} g_i \ge h + \sum_{i \in R} g_i`
with :math:`h = \min_i (o_i - g_i) + \iota`. Hence, for the set S of machines
that work and any assignment of lines to them,

* distance: :math:`s_P \ge |S| h + \sum_i g_i`, minimised over |S| in 1..M;
* fuel: :math:`c_P \ge \sum_{k \in S} h\, c^v_k / b_k + \sum_i \min_{k \in S}
  (g_i c^v_k / b_k + l_i c^w_k / a_k)`, minimised over S;
* time: :math:`t_P \ge t_k \ge h / b_k + \sum_{i \in R_k} (g_i / b_k + l_i / a_k)`
  for every k in S; letting lines split between machines gives the LP
  :math:`\min T` s.t. :math:`\sum_i x_{ik} c_{ik} \le T - h/b_k` (k in S),
  :math:`\sum_{k \in S} x_{ik} = 1`, :math:`x \ge 0`, minimised over S
  (all :math:`2^M - 1` subsets up to :data:`MAX_SUBSET_MACHINES` machines and
  :math:`L\,2^M \le` :data:`MAX_SUBSET_WORK`; beyond, one LP over all machines with
  :math:`\min(h, 0)`, still valid).

Beside these, three direct terms (with :math:`W = \sum_i l_i`,
:math:`s_{out} = \min_{j,f} d_{0 j 0 f}`, :math:`s_{in} = \min_{i,e} d_{i 0 e 0}`):
time :math:`t_P \ge W / \sum_k a_k` (machine k works at most :math:`a_k t_P` metres) and
:math:`t_P \ge \max_i \min_k [\tau_{ki} / b_k + l_i / a_k]` with :math:`\tau_{ki}` the
shortest round trip through line i of machine k, crossings of lines charged their work time
(someone serves it; :func:`machine_round_trips`); fuel
:math:`c_P \ge W \min_k c^w_k / a_k + (s_{out} + s_{in}) \min_k c^v_k / b_k`;
distance :math:`s_P \ge s_{out} + s_{in}`. :func:`lower_bound` returns the largest.

**Machines at yards, with ready times** (not the paper's case). Machine k
leaves :math:`\sigma_k` at :math:`r_k` and ends at :math:`\omega_k`; an empty
route idles :math:`E_k = d[\sigma_k, \omega_k, 0, 0]` (0 when they coincide).
The terms become per machine: :math:`o_{ki} = \min_e d[\sigma_k, i, 0, e]`,
:math:`\iota_k = \min_{i,x} d[i, \omega_k, x, 0]`,
:math:`h_k = \min_i (o_{ki} - g_i) + \iota_k` (:func:`machine_route_terms`), and
a machine outside S pays its empty route: distance
:math:`\min_{S \ne \emptyset} \sum_{k \in S} h_k + \sum_{k \notin S} E_k + \sum_i g_i`;
fuel the same with the fuel rates; time the LP with
:math:`T - r_k - h_k / b_k` on the right and :math:`T \ge r_k + E_k / b_k` for
:math:`k \notin S` (beyond :data:`MAX_SUBSET_MACHINES` or :data:`MAX_SUBSET_WORK`: every machine in S with
:math:`\min(h_k, E_k)`). Direct terms: distance and fuel charge each machine
either its empty route or, if it works, at least its cheapest first plus last
leg and its shortest start-to-end trip crossing lines for free, at least one
machine working; time :math:`\sum_k a_k \max(0, t_P - r_k) \ge W`,
:math:`t_P \ge \max_i \min_k [r_k + \tau_{ki} / b_k + l_i / a_k]` (:math:`\tau_{ki}`
from k's start through i to its end) and :math:`t_P \ge \max_k (r_k + \tau_{k0} / b_k)`
(every machine drives from its start to its end). In the paper's case these
are the terms above, and the paper's case is computed exactly as before.

**Capacity** (:attr:`Instance.capacitated`; :mod:`instances.plans.refill`). A
stop at site r between lines replaces the leg exit -> enter by
exit -> r -> enter. With a non-metric d that detour can be *shorter* than the
direct leg, so an uncapacitated bound is a bound of the capacitated problem
only when no leg through a site is shorter than the direct one
(:func:`site_shortcut_free`: :math:`D[u, 2r] + D[2r, v] \ge D[u, v]` for every
u, v and site r; then dropping a plan's stops gives a plan of
:meth:`Instance.without_capacity` that is no worse in any objective). For every
d, :func:`capacity_bound` counts a route's legs one by one: every line's
*in-leg* (from the line before it or from a site), the last leg home, and
every stop's *into-site* leg. With

* :math:`g'_i = \min(\min_{j \ne i, x, f} d[j, i, x, f], \min_{r, f} d[r, i, 0, f])`,
* :math:`o'_{ki} = \min(\min_f d[\sigma_k, i, 0, f], \min_{r, f} d[r, i, 0, f])`
  (the first line's in-leg, from the start or, after a stop before it, a site),
* :math:`h'_k = \min_i (o'_{ki} - g'_i) + \iota_k`,
  :math:`\lambda = \min_{i, x, r} d[i, r, x, 0]` (into a site after a line) and
  :math:`\mu_k = \min_r d[\sigma_k, r, 0, 0]` (into a site from the start),

a working route of machine k with :math:`n_k` stops after lines and
:math:`z_k \in \{0, 1\}` stops before its first line idles at least
:math:`h'_k + \sum_{i \in R_k} g'_i + \lambda n_k + \mu_k z_k`, and takes
:math:`\tau_k (n_k + z_k)` seconds of stops. Its trips carry at most
:math:`Q_k - u_k + n_k Q_k + z_k u_k` (the first trip starts with u_k used,
each later one full; a stop before the first line gives the first trip's room
back), so for the working machines S and the part-loaded ones z among them that
stop first, the stops after lines number at least

.. math::

    N(S, z) = \Big\lceil \frac{q(L) - \sum_{k \in S} (Q_k - u_k) - \sum_{k \in z} u_k}
        {\max_{k \in S} Q_k} \Big\rceil^+

(every stop adds at most the largest capacity; 0 when a machine of S has no
capacity). Then

* distance: :math:`\min_{S, z} \sum_{k \in S} h'_k + \sum_{k \notin S} E_k +
  \sum_i g'_i + \lambda N(S, z) + \sum_{k \in z} \mu_k`;
* fuel: the same with machine k's idle rate :math:`\rho_k = c^v_k / b_k` on
  its own terms, each line charged :math:`\min_{k \in S} (g'_i \rho_k + l_i c^w_k / a_k)`
  and the stops :math:`\lambda N(S, z) \min_{k \in S} \rho_k`;
* time: the LP above per S with integer stop variables :math:`n_k \in \mathbb{Z}_{\ge 0}`,
  :math:`z_k \in \{0, 1\}` (part-loaded machines; a small MIP, x stays fractional; continuous above
  :data:`CAPACITY_MIP_MAX_CELLS` lines x machines), the row
  :math:`\sum_i x_{ik} c'_{ik} + n_k (\lambda / b_k + \tau_k) + z_k (\mu_k / b_k + \tau_k)
  \le T - r_k - h'_k / b_k`, the load row :math:`\sum_i q_i x_{ik} \le Q_k - u_k +
  n_k Q_k + z_k u_k` and :math:`\sum_{k \in S} n_k \ge N(S, S)`.

(S, z) are enumerated as the subsets above (beyond: S
all machines charged :math:`\min(h'_k, E_k)`, z all part-loaded ones). The
direct terms stay valid with two changes: a route may reach its first line
through a site (the first-leg minima become :math:`\min(\text{direct},
\min_r d[\sigma, r] + d[r, \cdot])`), and the round trips already walk through
any node. The per-leg terms charge a far field's trips only their in-legs; the
*reach bound* (:func:`reach_idle`, :func:`reach_bound`) charges every trip its way
out to its farthest line and back. :func:`lower_bound` of a capacitated instance
is the largest of these, and of the relaxation's bound when :func:`site_shortcut_free`.
Capacities are read with the validator's slack
(:data:`instances.validate.LOAD_TOL`).

Nothing here assumes the triangle inequality. Every objective is >= 0, so the
bound is clipped at 0.
"""

from __future__ import annotations

import itertools
import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from instances.instance import Instance
from instances.objectives import parse_objective
from models.highs import solve_lp

#: Enumerate machine subsets for time and fuel up to this fleet size ...
MAX_SUBSET_MACHINES = 10
#: ... and while lines x 2^M stays at most this (each subset is an LP over its lines x machines): at 510 lines
#: and 10 machines the 1023 LPs did not finish in a 60 s certify, so it had no makespan bound at all
MAX_SUBSET_WORK = 200_000


def _enumerates_subsets(instance: Instance) -> bool:
    """Whether the time and fuel bounds enumerate every machine subset (else one set of all machines)."""
    M = instance.n_machines
    return M <= MAX_SUBSET_MACHINES and instance.n_lines * 2 ** M <= MAX_SUBSET_WORK
#: machine_round_trips: above this many (distinct speed ratios x lines), one search with the smallest ratio
ROUND_TRIP_SEARCHES = 400

__all__ = ["TIMED_FROM_LINES", "timed", "lower_bound", "idle_time_bound", "few_working_time", "IdleRow",
           "direct_bound", "route_terms", "machine_route_terms",
           "round_trips", "machine_round_trips", "MAX_SUBSET_MACHINES", "MAX_SUBSET_WORK", "capacity_bound",
           "capacity_terms",
           "CapacityTerms", "site_shortcut_free", "stops_needed", "reach_idle",
           "reach_bound", "least_trips", "StopRows",
           "CAPACITY_MIP_MAX_CELLS"]


def _line_graph(instance: Instance, crossing: np.ndarray, skip: int = 0):
    """The flat distance matrix with an edge across every line j (both ways) of cost ``crossing[j]``,
    line ``skip``'s left out (inf = no edge). ``d[i][i]`` is never used by a plan (and need not
    mean anything in a matrix file), so the only edge between a line's two ends is its crossing."""
    D = instance.flat_distance.copy()
    lines = np.arange(1, instance.n_lines + 1)
    idx = 2 * lines
    D[idx, idx + 1] = crossing[lines]
    D[idx + 1, idx] = crossing[lines]
    if skip:
        D[2 * skip, 2 * skip + 1] = D[2 * skip + 1, 2 * skip] = np.inf
    return D


def _searches(D: np.ndarray, start: int, end: int) -> tuple[np.ndarray, np.ndarray]:
    """Shortest paths from flat node ``start`` and to flat node ``end`` in the dense graph D (zero-cost edges
    are edges)."""
    from scipy.sparse.csgraph import csgraph_from_dense, dijkstra

    G = csgraph_from_dense(D, null_value=np.inf)  # a dense 0 would otherwise mean "no edge"
    return dijkstra(G, directed=True, indices=start), dijkstra(G.T.tocsr(), directed=True, indices=end)


def _from_depot(D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shortest paths from the depot (node 0) and to it in the dense graph D."""
    return _searches(D, 0, 0)


def _trip_through(instance: Instance, D: np.ndarray, i: int, start: int = 0, end: int = 0) -> float:
    """min_e (shortest start -> (i, e)) + (shortest (i, 1-e) -> end) in the dense graph D."""
    out, back = _searches(D, start, end)
    return float(min(out[2 * i + e] + back[2 * i + 1 - e] for e in (0, 1)))


def round_trips(instance: Instance, start: int = 0, end: int = 0) -> np.ndarray:
    r"""Shortest idle trip :math:`\rho_i` start -> line i -> end when other lines are crossed for free;
    shape (L+1,), ``rt[0] = 0``; ``start`` and ``end`` are flat nodes (default the depot, 0: a round trip).

    A route that serves line i may reach it through lines it also serves; in
    idle metres those crossings cost nothing (their work is counted apart), so
    :math:`\rho_i` is the shortest start-(i, e) plus (i, 1-e)-end path on the
    direction-node graph with a zero-cost edge across every *other* line (valid
    without the triangle inequality). Every route of a machine from ``start``
    to ``end`` serving i idles at least :math:`\rho_i`; with the route's whole
    work added (as the MIPs' rows do) it bounds the route's time. One pair of
    Dijkstra searches per line.
    """
    L = instance.n_lines
    free = np.zeros(L + 1)
    rt = np.zeros(L + 1)
    for i in range(1, L + 1):
        rt[i] = _trip_through(instance, _line_graph(instance, free, skip=i), i, start, end)
    return rt


def machine_round_trips(instance: Instance) -> np.ndarray:
    r"""Per machine k, the shortest trip :math:`\tau_{ki}` from its start through line i to its end *in
    time-equivalent idle metres*; shape (M, L+1), column 0: the shortest trip from start to end itself.

    Crossing any line j (line i included) costs :math:`l_j v^v_k / v^w_k` idle
    metres: the time machine k spends working j, counted in idle metres. So a
    route of machine k that serves i and only the lines it crosses takes at least
    :math:`\tau_{ki} / v^v_k + l_i / v^w_k` seconds after its ready time,
    whatever d is (the makespan term of :func:`direct_bound`); and any route of
    k, an empty one included, takes at least :math:`\tau_{k0} / v^v_k` (0 at the
    depot). Computed with two Dijkstra searches per distinct (speed ratio,
    start, end); on large instances (more than :data:`ROUND_TRIP_SEARCHES`
    line-searches) with the smallest ratio for every machine (cheaper crossings
    only shorten the trips, so it stays valid).
    """
    L, M = instance.n_lines, instance.n_machines
    out = np.zeros((M, L + 1))
    cache: dict[tuple[float, int, int], np.ndarray] = {}
    graphs: dict[float, np.ndarray] = {}
    lines = np.arange(1, L + 1)
    ratios = instance.idle_speed / instance.work_speed
    one = len(set(ratios.tolist())) * L > ROUND_TRIP_SEARCHES
    for k in range(M):
        ratio = float(ratios.min() if one else ratios[k])
        s0, e0 = int(instance.start_flat[k]), int(instance.end_flat[k])
        key = (ratio, s0, e0)
        if key not in cache:
            if ratio not in graphs:
                graphs[ratio] = _line_graph(instance, np.r_[0.0, instance.line_length[1:] * ratio])
            f, b = _searches(graphs[ratio], s0, e0)
            row = np.zeros(L + 1)
            row[1:] = np.minimum(f[2 * lines] + b[2 * lines + 1], f[2 * lines + 1] + b[2 * lines])
            row[0] = 0.0 if s0 == e0 else f[e0]
            cache[key] = row
        out[k] = cache[key]
    return out


def machine_route_terms(instance: Instance) -> tuple[np.ndarray, np.ndarray]:
    """``(h, g)`` per machine: h (M,) the per-route idle constant of each machine from its start to its end
    (:func:`route_terms` at the depot), g (L,) the per-line transition minima (metres)."""
    d = instance.distance
    L = instance.n_lines
    lines = slice(1, L + 1)
    _, g = route_terms(instance)
    o = d[instance.start_node][:, lines][:, :, 0, :].min(axis=2)  # (M, L): from each start into each line
    iota = d[lines][:, instance.end_node][..., 0].min(axis=(0, 2))  # (M,): from any line end to each end
    return (o - g[None, :]).min(axis=1) + iota, g


def route_terms(instance: Instance) -> tuple[float, np.ndarray]:
    """``(h, g)``: the per-route idle constant h of a depot route and per-line transition minima g (metres)."""
    d = instance.distance
    L = instance.n_lines
    lines = slice(1, L + 1)
    o = d[0, lines, 0, :].min(axis=1)  # (L,)
    iota = float(d[lines, 0, :, 0].min())
    if L == 1:
        g = np.zeros(1)
    else:
        into = d[lines, lines].min(axis=(2, 3)).astype(float)  # (L, L): min over exits x, entrances f
        np.fill_diagonal(into, np.inf)
        g = into.min(axis=0)
    h = float((o - g).min()) + iota
    return h, g


@dataclass(frozen=True)
class IdleRow:
    r"""The time LP's idle terms (:func:`idle_time_bound`).

    Machine k works to the degree :math:`w_k \in [0, 1]` (:math:`\sum_k w_k \ge` ``working``), then idles at
    least ``route`` :math:`= h_k - E_k` more than its empty route, and :math:`z_k \ge 0` beyond its least;
    both cost it their metres over :math:`b_k` (``idle_speed``); the row
    :math:`\sum_{i,k} x_{ik} g_i + \sum_k (z_k + (h_k - E_k) w_k) \ge` ``need`` holds the total.

    With ``stops`` (a :class:`StopRows`), machine k also makes :math:`n_k \ge 0` stops after lines, each
    ``stop_s`` seconds: its lines' demand :math:`\sum_i q_i x_{ik} \le Q_k (n_k + w_k)` (every trip at most
    full), and :math:`\sum_k (n_k + w_k) \ge` ``trips`` (a working machine drives its stops plus one trips)."""

    g: np.ndarray
    idle_speed: np.ndarray
    route: np.ndarray
    need: float
    working: int
    stops: StopRows | None = None


@dataclass(frozen=True)
class StopRows:
    """The stop terms of an :class:`IdleRow`: seconds per stop, capacities (inf: none), demands, least trips."""

    stop_s: np.ndarray
    cap: np.ndarray
    demand: np.ndarray
    trips: int


#: the capacitated time programme counts stops whole (a MIP) while lines x machines is at most this, else its LP
#: stands: at 510 lines and 10 machines the MIP took 8.8 s (32384.9 s against the LP's 32124.6 s), at 1012 lines
#: and 20 machines more than 195 s (the LP 4.9 s), and HiGHS runs it where no deadline timer can stop it
CAPACITY_MIP_MAX_CELLS = 4000

#: a time LP's matrices are dense up to this many entries, sparse beyond (a paper farm's 127 subset LPs ran 40 %
#: slower sparse; at 1881 lines x 20 machines the dense equality block alone was 567 MB)
DENSE_LP_ENTRIES = 2_000_000


def _matrix(vals: np.ndarray, rows: np.ndarray, cols: np.ndarray, shape: tuple[int, int]) -> Any:
    """The matrix with ``vals`` at (``rows``, ``cols``) (no repeats): dense when small, scipy sparse beyond."""
    if shape[0] * shape[1] <= DENSE_LP_ENTRIES:
        out = np.zeros(shape)
        out[rows, cols] = vals
        return out
    import scipy.sparse as sp

    return sp.csr_matrix((vals, (rows, cols)), shape=shape)


def _time_lp(c: np.ndarray, delta: np.ndarray, floor: float | None = None, idle: IdleRow | None = None,
             until: float | None = None) -> float:
    """min T s.t. sum_i x_ik c_ik (+ z_k / b_k) <= T - delta_k, sum_k x_ik = 1, x >= 0 (c: (L, K)), T >= ``floor``
    (and the idle row: :class:`IdleRow`); 0 (still a bound) when stopped at ``until`` (a ``perf_counter`` value)."""
    L, K = c.shape
    st = idle.stops if idle is not None else None
    nz = (2 * K if idle is not None else 0) + (K if st is not None else 0)
    n = L * K + nz + 1  # x (row-major i, k), the idle slacks z, work degrees w and stops n, then T
    obj = np.zeros(n)
    obj[-1] = 1.0
    x = np.arange(L * K)
    rows = [x % K, np.arange(K)]  # machine rows: the x of its lines, -T
    cols = [x, np.full(K, n - 1)]
    vals = [np.asarray(c, dtype=float).ravel(), -np.ones(K)]
    b_ub = -np.asarray(delta, dtype=float)
    upper = np.full(n, np.inf)
    if idle is not None:
        z, w = L * K + np.arange(K), L * K + K + np.arange(K)
        rows += [np.arange(K), np.arange(K), np.full(L * K, K), np.full(K, K), np.full(K, K), np.full(K, K + 1)]
        cols += [z, w, x, z, w, w]
        vals += [1.0 / idle.idle_speed, idle.route / idle.idle_speed, -np.repeat(idle.g, K), -np.ones(K),
                 -idle.route, -np.ones(K)]
        b_ub = np.append(b_ub, [-idle.need, -float(idle.working)])
        upper[w] = 1.0
        if st is not None:
            ns = L * K + 2 * K + np.arange(K)
            fin = np.flatnonzero(np.isfinite(st.cap))  # a machine without capacity needs no stop
            m = len(b_ub)
            load = m + np.searchsorted(fin, x % K)  # load row of x's machine (those of fin only)
            on = np.isin(x % K, fin)
            rows += [np.arange(K), load[on], m + np.arange(fin.size), m + np.arange(fin.size),
                     np.full(K, m + fin.size), np.full(K, m + fin.size)]
            cols += [ns, x[on], ns[fin], w[fin], ns, w]
            vals += [np.asarray(st.stop_s, dtype=float), np.repeat(st.demand, K)[on], -st.cap[fin], -st.cap[fin],
                     -np.ones(K), -np.ones(K)]
            b_ub = np.append(b_ub, np.zeros(fin.size + 1))
            b_ub[-1] = -float(st.trips)
    A_ub = _matrix(np.concatenate(vals), np.concatenate(rows), np.concatenate(cols), (len(b_ub), n))
    A_eq = _matrix(np.ones(L * K), x // K, x, (L, n))
    lower = np.zeros(n)
    lower[-1] = -np.inf if floor is None else floor
    value = solve_lp(obj, A_ub, b_ub, A_eq, np.ones(L), lower, upper, until=until)
    if value is None:  # stopped by ``until`` (the LP is always feasible); stay valid
        return 0.0
    # HiGHS' LP optimum is exact to its tolerance; shave a relative 1e-9 so rounding
    # never lifts the bound above the optimum
    return value * (1 - 1e-9)


def _one_works(work: np.ndarray, rest: np.ndarray) -> float:
    """min over non-empty machine sets S of sum_{k in S} work_k + sum_{k not in S} rest_k."""
    base = np.minimum(work, rest)
    return float(base.sum() + max(0.0, float((work - base).min())))


def _placed_terms(instance: Instance) -> tuple[np.ndarray, np.ndarray]:
    """(w, E): idle metres at least of a working route of each machine (first and last leg, and its shortest
    start-end trip crossing lines for free) and of its empty route."""
    d = instance.distance
    L = instance.n_lines
    lines = slice(1, L + 1)
    out = _first_legs(instance)  # (M,)
    back = d[lines][:, instance.end_node][..., 0].min(axis=(0, 2))  # (M,)
    w = out + back
    empty = instance.empty_idle
    if not instance.at_depot:
        free = _line_graph(instance, np.zeros(L + 1))
        for k in range(instance.n_machines):
            s0, e0 = int(instance.start_flat[k]), int(instance.end_flat[k])
            if s0 != e0:
                f, _ = _searches(free, s0, e0)
                w[k] = max(w[k], float(f[e0]))
    return w, empty


def _first_legs(instance: Instance) -> np.ndarray:
    """(M,) idle metres at least of each machine's first leg into a line: direct, or (capacitated) through a
    site where it stops before its first line."""
    d = instance.distance
    L = instance.n_lines
    lines = slice(1, L + 1)
    out = d[instance.start_node][:, lines][:, :, 0, :].min(axis=(1, 2))  # (M,)
    if instance.capacitated:
        sites = np.asarray(instance.sites)
        via = d[instance.start_node][:, sites, 0, 0] + d[sites][:, lines][:, :, 0, :].min(axis=(1, 2))[None, :]
        out = np.minimum(out, via.min(axis=1))
    return out


def _ready_capacity(work: float, speeds: np.ndarray, ready: np.ndarray) -> float:
    """The least T with sum_k a_k max(0, T - r_k) >= work (machine k works at most a_k (T - r_k) metres)."""
    order = np.argsort(ready, kind="stable")
    r, a = ready[order], speeds[order]
    rate, done = 0.0, 0.0
    for j in range(r.size):
        rate += a[j]
        nxt = r[j + 1] if j + 1 < r.size else np.inf
        # with machines 0..j working from their ready times: done + rate (T - r_j) reaches work before nxt?
        t = r[j] + (work - done) / rate
        if t <= nxt:
            return float(t)
        done += rate * (nxt - r[j])
    return float(r[-1])  # pragma: no cover - the last segment always reaches


def direct_bound(instance: Instance, objective: str) -> float:
    """The direct terms of the module docstring (work / speed, round trips, depot legs)."""
    objective = parse_objective(objective)
    d = instance.distance
    ll = instance.line_length[1:]
    W = float(ll.sum())
    vw, vv = instance.work_speed, instance.idle_speed
    if instance.paper_case:
        s_out = float(_first_legs(instance)[0])
        s_in = float(d[1:, 0, :, 0].min())
        if objective == "distance":
            return s_out + s_in
        if objective == "fuel":
            return W * float((instance.work_fuel / vw).min()) + (s_out + s_in) * float((instance.idle_fuel / vv).min())
        trip = machine_round_trips(instance)[:, 1:]  # (M, L)
        single = (trip / vv[:, None] + ll[None, :] / vw[:, None]).min(axis=0).max()
        return max(W / float(vw.sum()), float(single))
    w, empty = _placed_terms(instance)
    if objective == "distance":
        return _one_works(w, empty)
    if objective == "fuel":
        rate = instance.idle_fuel / vv
        return W * float((instance.work_fuel / vw).min()) + _one_works(w * rate, empty * rate)
    r = instance.ready_s
    tau = machine_round_trips(instance)  # (M, L+1)
    single = (r[:, None] + tau[:, 1:] / vv[:, None] + ll[None, :] / vw[:, None]).min(axis=0).max()
    own = float((r + tau[:, 0] / vv).max())  # every machine drives from its start to its end
    return max(_ready_capacity(W, vw, r), float(single), own)


#: lower_bound per instance and objective, computed once (an instance's arrays are read-only): certify, the
#: makespan bound and the MIP each ask for it, and it takes 0.28 s on a 52-line, 7-machine farm
_MEMO: weakref.WeakKeyDictionary[Instance, dict[str, float]] = weakref.WeakKeyDictionary()


#: lines from which the combinatorial bound (and the MIP's model choice, an O(N^3) triangle check) run under
#: the caller's deadline timer: below, they take well under a second (0.28 s at 52 lines and 7 machines) and
#: always run to the end, so a time limit of 0 still gives the bound; at 600 lines and 10 machines they take a
#: minute, at 2000 lines many
TIMED_FROM_LINES = 120


def timed(instance: Instance) -> bool:
    """Whether ``instance`` is large enough for :data:`TIMED_FROM_LINES`."""
    return instance.n_lines >= TIMED_FROM_LINES


def lower_bound(instance: Instance, objective: str) -> float:
    """A valid lower bound on the optimal value of ``objective`` (see the module docstring)."""
    objective = parse_objective(objective)
    memo = _MEMO.setdefault(instance, {})
    if objective not in memo:
        if instance.capacitated:
            value = max(capacity_bound(instance, objective), direct_bound(instance, objective),
                        reach_bound(instance, objective))
            if site_shortcut_free(instance):
                value = max(value, lower_bound(instance.without_capacity(), objective))
            memo[objective] = value
        else:
            memo[objective] = max(_route_bound(instance, objective), direct_bound(instance, objective))
    return memo[objective]


def site_shortcut_free(instance: Instance, tol: float = 1e-9) -> bool:
    """True when no leg through a refill site is shorter than the direct leg:
    :math:`D[u, 2r] + D[2r, v] \\ge D[u, v]` for all flat nodes u, v and sites r (to relative ``tol``).
    Then an uncapacitated bound is a bound of the capacitated instance (module docstring)."""
    D = instance.flat_distance
    scale = max(float(D.max()), 1.0)
    for r in instance.sites:
        via = D[:, 2 * r:2 * r + 1] + D[2 * r:2 * r + 1, :]
        if float((D - via).max()) > tol * scale:
            return False
    return True


@dataclass(frozen=True)
class CapacityTerms:
    """The per-line and per-machine terms of :func:`capacity_bound` (metres; module docstring).

    ``g`` (L,) in-legs g'_i, ``h`` (M,) route constants h'_k, ``lam`` the least into-site leg after a line,
    ``mu`` (M,) the least into-site leg from each start, ``E`` (M,) the empty routes, ``cap`` (M,) the
    capacities with the validator's slack (inf: none), ``used`` (M,) the start loads, ``q`` the total demand.
    """

    g: np.ndarray
    h: np.ndarray
    lam: float
    mu: np.ndarray
    E: np.ndarray
    cap: np.ndarray
    used: np.ndarray
    q: float


def capacity_terms(instance: Instance) -> CapacityTerms:
    """The terms of :func:`capacity_bound` for ``instance`` (capacitated or not: no capacity, no stops)."""
    from instances.validate import LOAD_TOL

    d = instance.distance
    L = instance.n_lines
    lines = slice(1, L + 1)
    sites = np.asarray(instance.sites)
    into = d[lines, lines].min(axis=(2, 3)).astype(float)  # (L, L): min over exits x, entrances f
    np.fill_diagonal(into, np.inf)
    from_site = d[sites][:, lines][:, :, 0, :].min(axis=(0, 2))  # (L,): a site into each line
    g = np.minimum(into.min(axis=0), from_site)
    o = np.minimum(d[instance.start_node][:, lines][:, :, 0, :].min(axis=2), from_site[None, :])  # (M, L)
    iota = d[lines][:, instance.end_node][..., 0].min(axis=(0, 2))  # (M,)
    h = (o - g[None, :]).min(axis=1) + iota
    lam = float(d[lines][:, sites][:, :, :, 0].min())
    mu = d[instance.start_node][:, sites, 0, 0].min(axis=1)
    cap = instance.capacity * (1 + LOAD_TOL)
    return CapacityTerms(g, h, lam, mu, instance.empty_idle.astype(float), cap, instance.start_load.astype(float),
                         float(instance.demand.sum()))


def stops_needed(t: CapacityTerms, working: Sequence[int], first: Sequence[int] = ()) -> int:
    """N(S, z): the least number of stops after lines when the machines ``working`` serve every line and those
    of ``first`` also stop before their first line (module docstring)."""
    S = list(working)
    if not S or not np.isfinite(t.cap[S]).all():
        return 0
    room = float((t.cap[S] - t.used[S]).sum() + t.used[list(first)].sum())
    need = (t.q - room) / float(t.cap[S].max())
    return max(0, math.ceil(need - 1e-9))


def _subsets(M: int) -> list[tuple[int, ...]]:
    return [s for r in range(1, M + 1) for s in itertools.combinations(range(M), r)]


def reach_idle(instance: Instance) -> float:
    r"""A lower bound on the idle metres of every plan of a capacitated instance: each trip drives out to its
    farthest line and back (the radial bound of the capacitated VRP, with the lines it works as shortcuts).

    A *trip* is a run of lines between two of the route's boundaries: the machine's start, a stop at a site,
    its end. Let :math:`\pi(u)` be the shortest idle path into flat node u from any site or start and
    :math:`\psi(u)` the shortest from u to any site or end, over the legs of d (between different nodes: the
    elementwise minimum over profiles; no triangle inequality assumed). Along a trip
    :math:`s \to a_1 \to b_1 \to \dots \to b_n \to s'` (line i entered at :math:`a_i`, left at :math:`b_i`)
    every idle leg u -> v has :math:`\pi(v) \le \pi(u) + d(u, v)`, and working line i changes
    :math:`\pi` by at most :math:`\delta_i = \max(|\pi(a_i) - \pi(b_i)|, |\psi(a_i) - \psi(b_i)|)`. So for
    each line j of the trip its idle is at least

    .. math::

        \pi(a_j) + \psi(b_j) - \sum_{i \ne j} \delta_i \ge c_j - \Delta_t, \qquad
        c_j = \min_{\text{orientation}} (\pi(a_j) + \psi(b_j)) + \delta_j, \quad
        \Delta_t = \sum_{i \in t} \delta_i,

    and the plan idles at least :math:`\sum_t \max_{j \in t} c_j - \sum_i \delta_i`. A trip carries at most
    :math:`Q = \max_k Q_k` of demand. With the lines sorted by c descending and :math:`c(x)` the c of the line
    that holds demand position x, the lines of c above a trip's largest lie in the trips before it in that
    order, so the m-th largest trip maximum is at least :math:`c((m - 1) Q^+)`, and there are at least
    :math:`K = \lceil q(L) / Q \rceil` trips:

    .. math::

        s_P \ge \sum_{m=1}^{K} c\big((m - 1) Q^+\big) - \sum_i \delta_i.

    0 without capacity, without demand, or when it is negative. Two shortest-path searches: 0.6 s at 510 lines,
    1.2 s at 1012.
    """
    if not instance.capacitated:
        return 0.0
    from scipy.sparse.csgraph import csgraph_from_dense, dijkstra

    t = capacity_terms(instance)
    q = instance.demand[1:].astype(float)
    if not q.sum() > 0:
        return 0.0
    L, N = instance.n_lines, instance.n_nodes
    D = np.array(instance.flat_distance, dtype=float)
    nodes = np.arange(N)
    D.reshape(N, 2, N, 2)[nodes, :, nodes, :] = np.inf  # a node's own entries are no leg (d[i][i] is never used)
    G = csgraph_from_dense(D, null_value=np.inf)  # zero-length legs are edges
    sites = [2 * int(r) for r in instance.sites]
    sources = sorted(set(sites) | set(instance.start_flat.tolist()))
    sinks = sorted(set(sites) | set(instance.end_flat.tolist()))
    into = dijkstra(G, directed=True, indices=sources, min_only=True)
    out = dijkstra(G.T.tocsr(), directed=True, indices=sinks, min_only=True)
    a = 2 * np.arange(1, L + 1)
    b = a + 1
    delta = np.maximum(np.abs(into[a] - into[b]), np.abs(out[a] - out[b]))
    c = np.minimum(into[a] + out[b], into[b] + out[a]) + delta
    if not np.isfinite(c).all():
        return 0.0  # a line no trip can reach: the validator refuses such plans, the bound says nothing
    Q = float(t.cap.max())
    order = np.argsort(-c, kind="stable")
    held = np.cumsum(q[order])
    first = np.searchsorted(held, np.arange(least_trips(t)) * (Q if np.isfinite(Q) else 0.0), side="right")
    return max(0.0, float(c[order[np.minimum(first, L - 1)]].sum() - delta.sum()))


def least_trips(t: CapacityTerms) -> int:
    r"""K = :math:`\lceil q(L) / \max_k Q_k \rceil`: trips with lines that every plan drives (1 without
    capacity, 0 without demand)."""
    if not t.q > 0:
        return 0
    Q = float(t.cap.max())
    return 1 if not np.isfinite(Q) else max(1, math.ceil(t.q / Q - 1e-9))


def reach_bound(instance: Instance, objective: str) -> float:
    r""":func:`reach_idle` as a bound of each objective: distance the idle metres I themselves; fuel
    :math:`\sum_i l_i \min_k c^w_k / a_k + I \min_k c^v_k / b_k` (a stop burns nothing); time
    :func:`idle_time_bound` with at least I idle metres (0 when I is)."""
    objective = parse_objective(objective)
    idle = reach_idle(instance)
    if idle <= 0.0:
        return 0.0
    if objective == "distance":
        return idle
    a, b = instance.work_speed.astype(float), instance.idle_speed.astype(float)
    if objective == "fuel":
        work = float(instance.line_length[1:].sum()) * float((instance.work_fuel / a).min())
        return work + idle * float((instance.idle_fuel / b).min())
    return idle_time_bound(instance, idle, trips=least_trips(capacity_terms(instance)))


def capacity_bound(instance: Instance, objective: str,
                   trip_ranges: Sequence[tuple[Sequence[int], float, float]] = ()) -> float:
    r"""The capacity-aware route bound of the module docstring (valid for any d, with or without capacity).

    ``trip_ranges`` (the makespan; ignored elsewhere) restricts the plans: each (machines, lo, hi) says that
    those machines together drive lo..hi trips with lines (a working machine k drives :math:`n_k + 1`,
    its stops after lines plus one), as a node of :func:`models.trips.trip_branch_and_bound` does. Each
    subset S of working machines then meets :math:`lo \le \sum_{k \in S \cap G} (n_k + 1) \le hi`, and a
    subset that cannot is left out (inf when none can). Without every subset enumerated the ranges are
    not used (a machine of the one set may stay put).
    """
    objective = parse_objective(objective)
    t = capacity_terms(instance)
    M = instance.n_machines
    paper = instance.paper_case
    lengths = instance.line_length[1:].astype(float)
    a, b = instance.work_speed.astype(float), instance.idle_speed.astype(float)
    loaded = {k for k in range(M) if t.used[k] > 0 and np.isfinite(t.cap[k])}
    every = _enumerates_subsets(instance)  # every machine subset, or one set of all machines
    if every:
        subsets, hh = _subsets(M), t.h
    else:  # one set of every machine: each may still stay put, so charge it the cheaper of both
        subsets, hh = [tuple(range(M))], np.minimum(t.h, t.E)
    E = np.zeros(M) if paper else t.E
    if objective in ("distance", "fuel"):
        rho = np.ones(M) if objective == "distance" else instance.idle_fuel / b
        if objective == "distance":
            per_line = np.broadcast_to(t.g[:, None], (t.g.size, M))
        else:
            per_line = t.g[:, None] * rho[None, :] + lengths[:, None] * (instance.work_fuel / a)[None, :]
        best = math.inf
        for s in subsets:
            idx = list(s)
            base = float((hh[idx] * rho[idx]).sum() + (E * rho).sum() - (E[idx] * rho[idx]).sum()
                         + per_line[:, idx].min(axis=1).sum())
            if not every:
                firsts: list[tuple[int, ...]] = [tuple(sorted(loaded))]
                mu = np.zeros(M)
            else:
                cand = [k for k in idx if k in loaded]
                firsts = [z for r in range(len(cand) + 1) for z in itertools.combinations(cand, r)]
                mu = t.mu * rho
            stop_rate = float(rho[idx].min()) * t.lam
            for z in firsts:
                v = base + stop_rate * stops_needed(t, idx, z) + float(mu[list(z)].sum())
                best = min(best, v)
        return max(0.0, best)
    # time
    c = t.g[:, None] / b[None, :] + lengths[:, None] / a[None, :]  # (L, M)
    r = instance.ready_s
    delta = r + hh / b
    stay = r + E / b
    tau = instance.refill_time.astype(float)
    stop_c = t.lam / b + tau
    first_c = (t.mu / b + tau) if every else np.zeros(M)
    q = instance.demand[1:].astype(float)
    programmes = []  # per subset: its LP value (continuous stop counts) and the arguments of its programme
    for s in subsets:
        idx = list(s)
        ranges = _stop_ranges(idx, trip_ranges) if every else []
        if ranges is None:
            continue  # no plan with these working machines drives the trips asked for
        floor = None
        if not paper and len(idx) < M:
            floor = float(np.delete(stay, idx).max())
        part = np.array([k in loaded for k in idx])
        need = stops_needed(t, idx, [k for k in idx if k in loaded])
        args = (c[:, idx], delta[idx], stop_c[idx], first_c[idx], part, q, t.cap[idx], t.used[idx], need, floor,
                ranges)
        programmes.append((_capacity_time_lp(*args, whole=False), args))
    # whole stop counts (a MIP each) in the order of the LP values, which bound them from below: a subset
    # whose LP is no lower than the best whole-stop value so far cannot lower it (270 lines and 8 machines:
    # 255 MIPs took 56 s, the LPs 3.4 s)
    best = math.inf
    for lp, args in sorted(programmes, key=lambda p: p[0]):
        if lp >= best:
            break
        if args[0].size > CAPACITY_MIP_MAX_CELLS:
            best = min(best, lp)  # too large for whole stop counts: the LP relaxation stands
            continue
        best = min(best, max(lp, _capacity_time_lp(*args, whole=True)))
    return max(0.0, best)


def _stop_ranges(idx: list[int], trip_ranges: Sequence[tuple[Sequence[int], float, float]]
                 ) -> list[tuple[np.ndarray, float, float]] | None:
    r""":func:`capacity_bound`'s trip ranges for the working machines ``idx`` as ranges of their stop counts:
    (mask over idx, lo, hi) for :math:`lo \le \sum n_k \le hi`; None when no stop counts meet them."""
    out = []
    for machines, lo, hi in trip_ranges:
        mask = np.isin(np.asarray(idx), np.asarray(list(machines), dtype=np.int64))
        working = int(mask.sum())
        n_lo, n_hi = lo - working, hi - working  # each working machine drives its stops + 1 trips
        if n_hi < -1e-9 or (working == 0 and lo > 1e-9):
            return None
        out.append((mask, max(0.0, n_lo), n_hi))
    return out


def _capacity_time_lp(c: np.ndarray, delta: np.ndarray, stop_c: np.ndarray, first_c: np.ndarray, part: np.ndarray,
                      q: np.ndarray, cap: np.ndarray, used: np.ndarray, need: int, floor: float | None,
                      ranges: Sequence[tuple[np.ndarray, float, float]] = (), *, whole: bool = True) -> float:
    r"""The time programme of the module docstring's capacity part: variables x (L K), n (K), z (K), T; with
    ``whole`` the stop counts n and z are integers (a small MIP), else continuous (its LP relaxation).
    ``ranges`` (mask, lo, hi) add :math:`lo \le \sum_{k \in mask} n_k \le hi` (:func:`_stop_ranges`)."""
    L, K = c.shape
    nx = L * K
    n = nx + 2 * K + 1
    obj = np.zeros(n)
    obj[-1] = 1.0
    rows, rhs = [], []
    for k in range(K):
        row = np.zeros(n)
        row[k:nx:K] = c[:, k]
        row[nx + k] = stop_c[k]
        row[nx + K + k] = first_c[k]
        row[-1] = -1.0
        rows.append(row)
        rhs.append(-delta[k])
        if np.isfinite(cap[k]):
            row = np.zeros(n)
            row[k:nx:K] = q
            row[nx + k] = -cap[k]
            row[nx + K + k] = -used[k]
            rows.append(row)
            rhs.append(cap[k] - used[k])
    if need > 0:
        row = np.zeros(n)
        row[nx:nx + K] = -1.0
        rows.append(row)
        rhs.append(-float(need))
    for mask, lo, hi in ranges:
        row = np.zeros(n)
        row[nx:nx + K] = mask.astype(float)
        if lo > 0:
            rows.append(-row)
            rhs.append(-float(lo))
        if math.isfinite(hi):
            rows.append(row)
            rhs.append(float(hi))
    x = np.arange(nx)
    A_eq = _matrix(np.ones(nx), x // K, x, (L, n))
    lower = np.zeros(n)
    lower[-1] = -np.inf if floor is None else floor
    upper = np.concatenate([np.full(nx + K, np.inf), np.where(np.asarray(part, dtype=bool), 1.0, 0.0), [np.inf]])
    # the stop counts n and z are integers (x stays fractional): a continuous n charged a machine with 2.3 loads
    # of work 1.3 stops, where any plan makes 2, and at 600 s a stop that rounding was 15-25 % of the makespan
    integer = np.zeros(n, dtype=bool)
    integer[nx:nx + 2 * K] = whole
    # without ranges the programme is always feasible; with them, no plan of these machines when it is not
    value = solve_lp(obj, np.array(rows), np.array(rhs), A_eq, np.ones(L), lower, upper, integer,
                     infeasible=math.inf if len(ranges) else None)
    if value is None:  # HiGHS ended without an answer: stay valid
        return 0.0
    # the LP optimum (a MIP's dual bound) is exact to HiGHS' tolerances: shave a relative 1e-9 (1e-7)
    return value * (1 - (1e-7 if whole else 1e-9))


def idle_time_bound(instance: Instance, idle: float, working: int = 1, until: float | None = None,
                    trips: int = 0) -> float:
    r"""A makespan bound over the plans in which at least ``working`` machines work and that idle at least
    ``idle`` metres in all (their distance objective).

    The time LP of the module docstring over every machine, where machine k works to the degree
    :math:`w_k \in [0, 1]` and idles at least :math:`E_k + (h_k - E_k) w_k + \sum_i x_{ik} g_i`, and
    :math:`z_k \ge 0` beyond that:

    .. math::

        \min T \quad\text{s.t.}\quad \sum_i x_{ik} c_{ik} + \frac{z_k + (h_k - E_k) w_k}{b_k}
        \le T - r_k - \frac{E_k}{b_k}, \quad \sum_k x_{ik} = 1, \quad \sum_k w_k \ge \text{working},

        \sum_k \Big(E_k + (h_k - E_k) w_k + \sum_i x_{ik} g_i + z_k\Big) \ge \text{idle}.

    A plan with at least ``working`` working machines is a point of it (x its assignment, :math:`w_k` 1 for its
    working machines, :math:`z_k` their idle above the least), so with ``idle`` a lower bound on the idle
    distance of those plans (e.g. :func:`models.flow_bound.flow_bound` for distance with ``min_routes``), its
    optimum bounds their makespan. With capacity, g and h are :func:`capacity_bound`'s :math:`g'_i` and
    :math:`h'_k` (a route's stops only add idle metres, which are in :math:`z_k`), and each machine's stops after
    lines take their service time (:class:`StopRows`; a stop before the first line is left out); the plans have
    at least ``trips`` trips with lines. Stopped at ``until`` (a ``perf_counter`` value), it returns 0.
    """
    M = instance.n_machines
    stops = None
    if instance.capacitated:
        t = capacity_terms(instance)
        h, g = t.h, t.g
        stops = StopRows(instance.refill_time.astype(float), t.cap, instance.demand[1:].astype(float), int(trips))
    elif instance.paper_case:
        h0, g = route_terms(instance)
        h = np.full(M, h0)
    else:
        h, g = machine_route_terms(instance)
    E = instance.empty_idle.astype(float)
    lengths = instance.line_length[1:].astype(float)
    a, b = instance.work_speed.astype(float), instance.idle_speed.astype(float)
    c = g[:, None] / b[None, :] + lengths[:, None] / a[None, :]
    row = IdleRow(g.astype(float), b, h - E, float(idle) - float(E.sum()), int(working), stops)
    return max(0.0, _time_lp(c, instance.ready_s + E / b, idle=row, until=until))


def few_working_time(instance: Instance, working: int) -> float:
    r"""A makespan bound over the plans in which at most ``working`` machines work (inf for 0).

    Machine k works at most :math:`a_k \max(0, T - r_k)` metres by T, so T is at least the least T at which
    the ``working`` largest of these reach the total line length W (a bisection, to the lower end).
    """
    if working <= 0:
        return math.inf
    a, r = instance.work_speed.astype(float), instance.ready_s.astype(float)
    W = float(instance.line_length[1:].sum())

    def reach(t: float) -> float:
        return float(np.sort(a * np.maximum(0.0, t - r))[::-1][:working].sum())

    lo, hi = 0.0, float(r.max()) + W / float(np.sort(a)[::-1][:working].sum()) + 1.0
    for _ in range(200):
        if hi - lo <= 1e-12 * hi:
            break
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if reach(mid) < W else (lo, mid)
    return lo


def _route_bound(instance: Instance, objective: str) -> float:
    """The per-route bounds (h, g) of the module docstring, per machine where machines are placed."""
    objective = parse_objective(objective)
    M = instance.n_machines
    paper = instance.paper_case
    if paper:
        h0, g = route_terms(instance)
        h = np.full(M, h0)
    else:
        h, g = machine_route_terms(instance)
    E = instance.empty_idle
    lengths = instance.line_length[1:].astype(float)
    a, b = instance.work_speed.astype(float), instance.idle_speed.astype(float)
    if objective == "distance":
        if paper:
            best = min(m * h0 for m in range(1, M + 1)) + float(g.sum())
        else:
            best = _one_works(h, E) + float(g.sum())
        return max(0.0, best)
    subsets: list[tuple[int, ...]]
    if _enumerates_subsets(instance):
        subsets = [s for r in range(1, M + 1) for s in itertools.combinations(range(M), r)]
        hh = h
    else:  # one set of every machine: each may still stay put, so charge it the cheaper of both
        subsets, hh = [tuple(range(M))], np.minimum(h, E)
    if objective == "fuel":
        cv, cw = instance.idle_fuel.astype(float), instance.work_fuel.astype(float)
        per_line = g[:, None] * (cv / b)[None, :] + lengths[:, None] * (cw / a)[None, :]  # (L, M)
        fixed = hh * cv / b
        stay = E * cv / b
        best = math.inf
        for s in subsets:
            idx = list(s)
            rest = stay.sum() - stay[idx].sum() if not paper else 0.0
            best = min(best, float(fixed[idx].sum() + per_line[:, idx].min(axis=1).sum() + rest))
        return max(0.0, best)
    # time
    c = g[:, None] / b[None, :] + lengths[:, None] / a[None, :]  # (L, M)
    r = instance.ready_s
    delta = r + hh / b
    stay = r + E / b
    best = math.inf
    for s in subsets:
        idx = list(s)
        floor = None
        if not paper and len(idx) < M:
            floor = float(np.delete(stay, idx).max())
        best = min(best, _time_lp(c[:, idx], delta[idx], floor))
    return max(0.0, best)
