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
  (all :math:`2^M - 1` subsets up to :data:`MAX_SUBSET_MACHINES` machines;
  beyond, one LP over all machines with :math:`\min(h, 0)`, still valid).

Beside these, three direct terms (with :math:`W = \sum_i l_i`,
:math:`s_{out} = \min_{j,f} d_{0 j 0 f}`, :math:`s_{in} = \min_{i,e} d_{i 0 e 0}`):
time :math:`t_P \ge W / \sum_k a_k` (machine k works at most :math:`a_k t_P` metres) and
:math:`t_P \ge \max_i \min_k [\rho_i / b_k + l_i / a_k]` with :math:`\rho_i` the
shortest idle round trip through line i (someone serves it), taken over the closure of d in
which crossing any line costs no idle metres (a route may reach line i by working other lines,
whose time is not counted here; the direct legs :math:`d_{0i0e} + d_{i0\bar e0}` alone are not a
bound: working a line across a field can be shorter than driving round it); fuel
:math:`c_P \ge W \min_k c^w_k / a_k + (s_{out} + s_{in}) \min_k c^v_k / b_k`;
distance :math:`s_P \ge s_{out} + s_{in}`. :func:`lower_bound` returns the largest.

Nothing here assumes the triangle inequality. Every objective is >= 0, so the
bound is clipped at 0.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.optimize import linprog

from instances.instance import Instance
from instances.objectives import parse_objective

#: Enumerate machine subsets for time and fuel up to this fleet size.
MAX_SUBSET_MACHINES = 10

__all__ = ["lower_bound", "direct_bound", "route_terms", "idle_round_trips", "MAX_SUBSET_MACHINES",
           "EXACT_TRIP_LINES"]


def route_terms(instance: Instance) -> tuple[float, np.ndarray]:
    """``(h, g)``: the per-route idle constant h and per-line transition minima g (metres)."""
    d = instance.distance
    L = instance.n_lines
    o = d[0, 1:, 0, :].min(axis=1)  # (L,)
    iota = float(d[1:, 0, :, 0].min())
    if L == 1:
        g = np.zeros(1)
    else:
        into = d[1:, 1:].min(axis=(2, 3)).astype(float)  # (L, L): min over exits x, entrances f
        np.fill_diagonal(into, np.inf)
        g = into.min(axis=0)
    h = float((o - g).min()) + iota
    return h, g


def _time_lp(c: np.ndarray, delta: np.ndarray) -> float:
    """min T s.t. sum_i x_ik c_ik <= T - delta_k, sum_k x_ik = 1, x >= 0 (c: (L, K))."""
    L, K = c.shape
    n = L * K + 1  # x (row-major i, k), then T
    obj = np.zeros(n)
    obj[-1] = 1.0
    A_ub = np.zeros((K, n))
    for k in range(K):
        A_ub[k, k:L * K:K] = c[:, k]
    A_ub[:, -1] = -1.0
    A_eq = np.zeros((L, n))
    for i in range(L):
        A_eq[i, i * K:(i + 1) * K] = 1.0
    res = linprog(obj, A_ub=A_ub, b_ub=-delta, A_eq=A_eq, b_eq=np.ones(L),
                  bounds=[(0, None)] * (n - 1) + [(None, None)], method="highs")
    if res.status != 0:  # cannot happen for this always-feasible LP; stay valid anyway
        return 0.0
    # HiGHS' LP optimum is exact to its tolerance; shave a relative 1e-9 so rounding
    # never lifts the bound above the optimum
    return float(res.fun) * (1 - 1e-9)


#: Up to this many lines the round trip of each line is taken with only the *other* lines crossable
#: for free (one closure per line); beyond, one closure with every line crossable (weaker, still valid).
EXACT_TRIP_LINES = 100


def _closure(D: np.ndarray) -> np.ndarray:
    for y in range(D.shape[0]):
        D = np.minimum(D, D[:, y:y + 1] + D[y:y + 1, :])
    return D


def idle_round_trips(instance: Instance) -> np.ndarray:
    """Shortest idle metres depot -> through line i -> depot, shape (L+1,) with entry 0 = 0.

    Taken over the closure of the flat matrix in which crossing another line costs no idle
    metres (working it moves the machine across), so it bounds every route that serves line
    i, whatever else it serves on the way. Line i itself is crossed once, while served: with
    at most :data:`EXACT_TRIP_LINES` lines one closure per line keeps its own crossing out;
    beyond, one closure with every crossing free (a smaller, still valid value).
    """
    D0 = instance.flat_distance.astype(float)
    n = D0.shape[0]
    L = instance.n_lines
    idx = np.arange(2, n, 2)
    rt = np.zeros(L + 1)
    free = D0.copy()
    free[idx, idx + 1] = 0.0
    free[idx + 1, idx] = 0.0
    if L > EXACT_TRIP_LINES:
        C = _closure(free)
        for i in range(1, L + 1):
            rt[i] = min(C[0, 2 * i + e] + C[2 * i + 1 - e, 0] for e in (0, 1))
        return rt
    for i in range(1, L + 1):
        D = free.copy()
        D[2 * i, 2 * i + 1] = D0[2 * i, 2 * i + 1]
        D[2 * i + 1, 2 * i] = D0[2 * i + 1, 2 * i]
        C = _closure(D)
        rt[i] = min(C[0, 2 * i + e] + C[2 * i + 1 - e, 0] for e in (0, 1))
    return rt


def direct_bound(instance: Instance, objective: str) -> float:
    """The direct terms of the module docstring (work / speed, round trips, depot legs)."""
    objective = parse_objective(objective)
    d = instance.distance
    ll = instance.line_length[1:]
    W = float(ll.sum())
    s_out = float(d[0, 1:, 0, :].min())
    s_in = float(d[1:, 0, :, 0].min())
    vw, vv = instance.work_speed, instance.idle_speed
    if objective == "distance":
        return s_out + s_in
    if objective == "fuel":
        return W * float((instance.work_fuel / vw).min()) + (s_out + s_in) * float((instance.idle_fuel / vv).min())
    trip = idle_round_trips(instance)[1:]
    single = (trip[:, None] / vv[None, :] + ll[:, None] / vw[None, :]).min(axis=1).max()
    return max(W / float(vw.sum()), float(single))


def lower_bound(instance: Instance, objective: str) -> float:
    """A valid lower bound on the optimal value of ``objective`` (see the module docstring)."""
    return max(_route_bound(instance, objective), direct_bound(instance, objective))


def _route_bound(instance: Instance, objective: str) -> float:
    """The per-route bounds (h, g) of the module docstring."""
    objective = parse_objective(objective)
    h, g = route_terms(instance)
    M = instance.n_machines
    lengths = instance.line_length[1:].astype(float)
    a, b = instance.work_speed.astype(float), instance.idle_speed.astype(float)
    if objective == "distance":
        best = min(m * h for m in range(1, M + 1)) + float(g.sum())
        return max(0.0, best)
    subsets: list[tuple[int, ...]]
    if M <= MAX_SUBSET_MACHINES:
        subsets = [s for r in range(1, M + 1) for s in itertools.combinations(range(M), r)]
        hh = h
    else:
        subsets, hh = [tuple(range(M))], min(h, 0.0)
    if objective == "fuel":
        cv, cw = instance.idle_fuel.astype(float), instance.work_fuel.astype(float)
        per_line = g[:, None] * (cv / b)[None, :] + lengths[:, None] * (cw / a)[None, :]  # (L, M)
        fixed = hh * cv / b
        best = math.inf
        for s in subsets:
            idx = list(s)
            best = min(best, float(fixed[idx].sum() + per_line[:, idx].min(axis=1).sum()))
        return max(0.0, best)
    # time
    c = g[:, None] / b[None, :] + lengths[:, None] / a[None, :]  # (L, M)
    delta = hh / b
    best = math.inf
    for s in subsets:
        idx = list(s)
        best = min(best, _time_lp(c[:, idx], delta[idx]))
    return max(0.0, best)
