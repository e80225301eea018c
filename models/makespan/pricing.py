r"""Route pricing for the makespan set-partitioning LP: compiled (numba) labelling.

The pricing problem of :mod:`models.makespan.colgen` for machine k at a time budget T
and line prizes :math:`\pi_i \ge 0` (the LP duals) is an orienteering problem:

.. math::

    OP_k(\pi, T) = \max_{r} \sum_{i \in r} \pi_i
    \quad\text{s.t.}\quad t_k(r) = \frac{s(r)}{v^v_k} + \frac{W(r)}{v^w_k} \le T,

over routes r = depot, (p_1, e_1), ..., (p_n, e_n), depot (s the idle
distance, W the work length; the evaluator's formulas), and 0 for the empty
route. Every quantity below is in seconds of machine k.

Machines at yards, with ready times: "depot" below is machine k's start
(first legs) and its end (last legs), and the budget is :math:`T - r_k`
(:meth:`Pricer.price` shifts T and the grid); the one-labelling shortcut of a
symmetric d needs k to end where it starts (else two labellings run).

Graph. Only lines with :math:`\pi_i > 0` are nodes; lines with zero prize are
folded into the arc costs: :math:`c(u, v)` is the fastest way from point u to
point v that either drives idle (d) or serves zero-prize lines on the way
(a shortest path over the line traversals, :func:`zero_prize_closure`). A
route over the positive-prize lines with these costs is a real route that also
serves the folded lines, so nothing is lost (the maximum is the same).

Steps q = 2c + e (candidate line c entered at entrance e, left at 1 - e):
``start[q]`` = depot to q and its work, ``trans[q', q]`` = exit of q' to q
and its work, ``back[q]`` = exit of q to the depot.

Labels. A label is a path from the depot: (last step q, time t, prize p,
memory set :math:`\Pi`). Extending by a step of line j is allowed when
:math:`j \notin \Pi` and :math:`t + c + \text{back} \le T`. The memory is

* elementary: :math:`\Pi' = \Pi \cup \{j\}` (exact orienteering);
* ng-route (Baldacci, Mingozzi and Roberti 2011): :math:`\Pi' = (\Pi \cap N_j) \cup \{j\}`
  with :math:`N_j` the ``ng`` nearest lines of j. ng-routes may revisit a
  line (collecting its prize again), so their maximum is an *upper bound* on
  :math:`OP_k`: a relaxation, which is all a lower bound needs.

Label A dominates B at the same step when :math:`t_A \le t_B`,
:math:`p_A \ge p_B` and :math:`\Pi_A \subseteq \Pi_B` (every extension of B
is one of A, no worse). Labels are expanded in increasing t (a binary heap),
so a label's dominators exist before it is expanded.

Completion bound. From a label (t, p) any completion adds lines j, each
costing at least :math:`w_j` (its cheapest way in plus its work) and then at
least the cheapest way home :math:`b_{min}`; so the prize is at most
:math:`p + \mathrm{KP}(T - t - b_{min})`, the fractional knapsack over the
candidate lines (weights w, values :math:`\pi`). A label whose bound is not
above the threshold (the machine's convexity dual :math:`\sigma_k`: only
routes with :math:`\pi(r) > \sigma_k` price out) is dropped. The same bound
holds for ng completions of an elementary route (each line of an elementary
completion is counted once), so exactness is kept.

A second, much tighter completion bound (``PricingParams.completion``) is the
bucketed ng relaxation of :meth:`Pricer.relaxed` run backwards from the depot
once per call (:func:`_ng_completion`): :math:`U[b, q, m]` bounds the prize
of every ng-walk after step q that starts with memory m (over q's
``completion_ng`` nearest lines) and gets home within :math:`(b+1)\delta`
(its own memory and buckets: a refined relaxation is not a better table,
its larger memory leaves room for fewer buckets). A label
at step q with time t, prize p and memory :math:`\Pi` is dropped when
:math:`p + U[\lceil (T - t)/\delta\rceil - 1, q, \Pi \cap N_q] \le` threshold.
It is valid for the same reason as the knapsack: an elementary completion
avoids every line of :math:`\Pi`, so it is one of the walks U bounds, and a
label's dominator has a smaller memory and more time left, so a bound that
keeps the label keeps its dominator. Near the LP optimum (thresholds close to
:math:`OP_k`) it cut the labels of a proof attempt 7-66 fold on two 3-machine
farms of 42-53 lines, where the knapsack alone lets the labelling overflow.

Bidirectional (exact pricing). Forward labels are created up to T/2;
backward labels (a route's suffix, built from the depot backwards) are
created from parents with :math:`t \le T/2`. Every route, split after its
last step finishing by T/2, is a forward label F, an arc and a backward label
B; :func:`_join` takes the best :math:`p_F + p_B` over pairs with
:math:`t_F + c + t_B \le T` and :math:`\Pi_F \cap \Pi_B = \emptyset` (true
for every elementary route, so again a relaxation). On a symmetric d the
backward labels are the forward ones with every step reversed, so one
labelling serves both.

The heuristic pricing (columns only, no bound) is one forward elementary
labelling with dominance on (t, p) alone and each step extended only to its
nearest few successors.

Capacity (:class:`StopTerms`, issue 26). On a capacitated instance a route
of machine k with demand D makes at least :math:`n_k` refill stops, each
costing at least :math:`c_k` seconds (the stop time and the least detour
through a site), so :math:`t_k(r) \ge` its time without stops +
:math:`\mathrm{cost}_k(D)` (:meth:`StopTerms.cost`, non-decreasing in D). The
labelling carries the load D of each label (the sum of its lines' demands):
a label fits when :math:`t + \mathrm{cost}_k(D) + \text{back} \le T`, the
completion bounds get the time left after :math:`\mathrm{cost}_k(D)` (the
whole route's stops cost at least that), A dominates B only when also
:math:`D_A \le D_B`, and the join charges each pair the cost of its whole load
(:func:`_stop_cost`). Lines folded into the arcs (zero prize) add no load: a
relaxation, so their routes may come back longer than T (the master then
leaves them out). The bucketed relaxation (:meth:`Pricer.relaxed`) has no load
axis: it charges the linear relaxation of the cost, line by line
(``StopTerms.extra``, ``offset``), which is never above it. Every bound stays
an upper bound on :math:`OP_k` over the routes that fit T with their stops.
Without capacity the stop cost is 0 and the loads are 0: everything is as
before.
"""

from __future__ import annotations

import logging
import math
import time
import weakref
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from instances.compiled import jit
from instances.instance import Instance

Route = tuple[tuple[int, int], ...]

log = logging.getLogger(__name__)

#: No work limit.
_MAX_EXT = np.iinfo(np.int64).max // 2


# --------------------------------------------------------------------------- named bundles
# The compiled kernels keep their positional signatures; the Python side names what it passes: these
# bundles (unpacked in the kernels' order) and the keyword wrappers _labelling and _join_labels.
class Steps(NamedTuple):
    """Machine k's pricing graph over the candidate lines (:meth:`Pricer._arrays`), in seconds of machine k.

    Step q = 2c + e is candidate c entered at its entrance e (left at 1 - e).
    """

    cand: np.ndarray   #: the candidate lines (0-based; positive prize, not forbidden)
    C: np.ndarray      #: zero-prize closure (:func:`zero_prize_closure`): cheapest idle-equivalent metres
    via: np.ndarray    #: its pivots, to serve the folded lines (:func:`expand`)
    start: np.ndarray  #: ``start[q]``: machine k's start to step q, and q's work
    trans: np.ndarray  #: ``trans[q', q]``: exit of q' to step q, and q's work (inf inside one line)
    back: np.ndarray   #: ``back[q]``: exit of q to machine k's end
    link: np.ndarray   #: ``link[q', q]``: idle time from the exit of q' to the entry of q
    work: np.ndarray   #: ``work[q]``: q's work time
    dem: np.ndarray    #: ``dem[c]``: candidate c's demand (zeros without capacity)
    sp: np.ndarray     #: machine k's stop parameters (c, c0, Q', u) of :func:`_stop_cost` (no cost: (0, 0, inf, 0))


class Knapsack(NamedTuple):
    """The fractional knapsack of the completion bound (:meth:`Pricer._knapsack`, :func:`_knap`): lines by
    prize per second, cumulative weights and prizes from 0, and the sorted weights and prizes."""

    cw: np.ndarray
    cp: np.ndarray
    w_sorted: np.ndarray
    p_sorted: np.ndarray


class CompletionTable(NamedTuple):
    """The labelling's completion bound (:func:`_ng_completion`): ``comp[bucket, step, memory]`` (none when its
    first axis is empty), bucket width ``delta``, the memories over ``nbr[c]`` (each candidate's neighbours)."""

    comp: np.ndarray
    delta: float
    nbr: np.ndarray


class Labels(NamedTuple):
    """Every label a labelling run (:func:`_label`) created: last step, time, prize, parent label (-1: none),
    memory bit set, whether it is alive (not dominated); whether the run overflowed; its work units."""

    q: np.ndarray
    t: np.ndarray
    p: np.ndarray
    parent: np.ndarray
    memory: np.ndarray
    alive: np.ndarray
    overflow: bool
    extensions: int
    load: np.ndarray


class Joined(NamedTuple):
    """What :func:`_join` returns: the best prize, the kept pairs (forward label, backward label; -1: none),
    the front per grid budget, whether it overflowed, its pair checks."""

    best: float
    cols_f: np.ndarray
    cols_b: np.ndarray
    front: np.ndarray
    overflow: bool
    work: int


@dataclass(frozen=True, eq=False)
class StopTerms:
    r"""Machine k's refill stops as a linear term of its route time (:func:`stop_terms`; seconds of machine k).

    A route r of machine k serving lines of total demand :math:`D` after leaving its start with
    :math:`u_k` of its capacity :math:`Q_k` used (:math:`Q'_k = Q_k (1 + 10^{-9})`, the validator's slack)
    makes its stops either between lines (each replaces a leg, a line's exit u to the next line's entry v,
    by u -> site r -> v) or at most one before its first line (the start s_k -> site -> entry). Each stop
    costs :math:`\tau_k` and its detour, so at least

    .. math::
        c_k = \tau_k + \frac{1}{v^v_k} \min_{u, v, r} \bigl(D_k[u, 2r] + D_k[2r, v] - D_k[u, v]\bigr)
        \ \text{(between lines)}, \qquad
        c^0_k = \tau_k + \frac{1}{v^v_k} \min_{v, r} \bigl(D_k[s_k, 2r] + D_k[2r, v] - D_k[s_k, v]\bigr)
        \ \text{(first)},

    (negative without the triangle inequality). Without a first stop it needs
    :math:`n_k(u_k + D)` stops between lines, :math:`n_k(x) = \max(0, \lceil x / Q'_k \rceil - 1)`; with one,
    :math:`n_k(D)`. So, when :math:`c_k \ge 0`, its time is at least its time without stops plus

    .. math:: \min\bigl(c^0_k + c_k n_k(D),\ c_k n_k(u_k + D)\bigr)
        \ \ge\ c_k \Bigl(\frac{D}{Q'_k} - 1\Bigr) + \min\Bigl(c^0_k, c_k \frac{u_k}{Q'_k}\Bigr),

    whatever stops it makes (more stops than needed cost :math:`c_k \ge 0` each). The right-hand side is
    linear in the lines: ``extra[k, i]`` = :math:`c_k q_i / Q'_k` per line i served (a line's work made longer:
    the pricing's graph and the master's column times keep their form) and ``offset[k]`` =
    :math:`\min(c^0_k, c_k u_k / Q'_k) - c_k` once per route. The linear relaxation of :math:`n_k` loses up to
    one stop per route (its :math:`\max(0, \cdot)` and ceiling); every bound built on it stays valid. A
    machine without a capacity needs no stop: ``offset[k]`` = :math:`\min(0, c^0_k)`. ``valid`` is False when
    some :math:`c_k < 0` (a detour through a site between two lines saves more than a stop costs: a route with
    more stops than it needs may be faster, no bound of this form holds) or a first stop is the only drivable
    way to a line (:func:`models.makespan.bounds.makespan_bound` then keeps the combinatorial bound).

    Attributes
    ----------
    per_stop : ndarray, shape (M,)
        :math:`c_k` (0 for a machine without a capacity).
    extra : ndarray, shape (M, L+1)
        Seconds added to line i's work for machine k (``extra[:, 0] = 0``).
    offset : ndarray, shape (M,)
        Seconds added once to every non-empty route of machine k (<= 0).
    banned : ndarray of bool, shape (M, L+1)
        ``q_i > Q'_k``: machine k cannot take line i (its pricing never offers it, its columns with it have
        time inf).
    valid : bool
        The terms bound every machine's routes (see above).
    """

    per_stop: np.ndarray
    extra: np.ndarray
    offset: np.ndarray
    banned: np.ndarray
    valid: bool
    first: np.ndarray      #: (M,) :math:`c^0_k`
    cap: np.ndarray        #: (M,) :math:`Q'_k` (inf: no capacity)
    used: np.ndarray       #: (M,) :math:`u_k`

    def params(self, k: int) -> np.ndarray:
        """Machine k's (c, c0, Q', u) for the compiled :func:`_stop_cost`."""
        return np.array([self.per_stop[k], self.first[k], self.cap[k], self.used[k]], dtype=float)

    def cost(self, load: np.ndarray | float, k: int) -> np.ndarray:
        r"""The least time machine k's stops add to a route of demand ``load`` (exact in the load):
        :math:`\min(c^0_k + c_k n_k(D), c_k n_k(u_k + D))`, non-decreasing in D."""
        c, c0, cap, used = (float(x) for x in self.params(k))
        load = np.asarray(load, dtype=float)
        n0 = np.maximum(np.ceil(load / cap) - 1.0, 0.0)
        n1 = np.maximum(np.ceil((used + load) / cap) - 1.0, 0.0)
        return np.minimum(c0 + c * n0, c * n1)


_STOP_MEMO: weakref.WeakKeyDictionary[Instance, StopTerms | None] = weakref.WeakKeyDictionary()


def stop_terms(instance: Instance) -> StopTerms | None:
    """The :class:`StopTerms` of a capacitated instance (None without capacities); computed once per instance."""
    if not instance.capacitated:
        return None
    if instance in _STOP_MEMO:
        return _STOP_MEMO[instance]
    from instances.validate import LOAD_TOL

    L, M = instance.n_lines, instance.n_machines
    cap = instance.capacity * (1.0 + LOAD_TOL)
    q = instance.demand.astype(float)
    sites = np.asarray(instance.sites, dtype=np.int64)
    ends = np.arange(2, 2 * L + 2)
    line_of = ends // 2
    per_stop = np.zeros(M)
    first = np.zeros(M)
    extra = np.zeros((M, L + 1))
    offset = np.zeros(M)
    valid = True
    same = line_of[:, None] == line_of[None, :]  # no leg inside one line
    for k in range(M):
        D = instance.machine_flat(k).astype(float)
        tau, vv = float(instance.refill_time[k]), float(instance.idle_speed[k])
        s = int(instance.start_flat[k])
        delta_mid = delta_start = math.inf
        for r in sites:
            with np.errstate(invalid="ignore"):
                mid = D[ends, 2 * r][:, None] + D[2 * r, ends][None, :] - D[np.ix_(ends, ends)]
                first = D[s, 2 * r] + D[2 * r, ends] - D[s, ends]
            mid = np.where(same | np.isnan(mid), math.inf, mid)
            delta_mid = min(delta_mid, float(mid.min()) if mid.size else math.inf)
            delta_start = min(delta_start, float(np.where(np.isnan(first), math.inf, first).min()))
        # no drivable leg through a site: no such stop is possible, any term holds
        c_mid = tau + (0.0 if delta_mid == math.inf else delta_mid / vv)
        c_start = tau + (0.0 if delta_start == math.inf else delta_start / vv)
        if not c_mid >= 0 or not c_start > -math.inf:
            valid = False
            continue
        first[k] = c_start
        if math.isfinite(cap[k]):
            u = float(instance.start_load[k]) / cap[k]
            per_stop[k] = c_mid
            extra[k, 1:] = c_mid * q[1:] / cap[k]
            offset[k] = -c_mid + min(c_start, c_mid * u)
        else:  # it needs no stop; one before its first line may still pay (a shortcut through a site)
            offset[k] = min(0.0, c_start)
    banned = q[None, :] > cap[:, None]
    banned[:, 0] = False
    out = StopTerms(per_stop, extra, offset, banned, valid, first, cap.astype(float),
                    instance.start_load.astype(float).copy())
    _STOP_MEMO[instance] = out
    return out


#: The stop parameters of a machine that makes no stop (:func:`_stop_cost` is 0).
NO_STOPS = np.array([0.0, 0.0, math.inf, 0.0])

#: An empty completion table (the labelling then prunes by the knapsack bound alone).
_NO_TABLE = CompletionTable(np.zeros((0, 1, 1)), 1.0, np.zeros((1, 0), np.int64))

# --------------------------------------------------------------------------- kernels


@jit
def _knap(cap, cw, cp, w_sorted, p_sorted):  # pragma: no cover - compiled
    """Fractional knapsack value at capacity ``cap`` (items sorted by ratio; prefix sums cw, cp)."""
    if cap <= 0.0:
        return 0.0
    n = w_sorted.size
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if cw[mid] <= cap:
            lo = mid
        else:
            hi = mid - 1
    val = cp[lo]
    if lo < n:
        val += p_sorted[lo] * (cap - cw[lo]) / w_sorted[lo]
    return val


@jit
def _push(heap_t, heap_i, hn, t, i):  # pragma: no cover - compiled
    k = hn
    while k > 0:
        par = (k - 1) // 2
        if heap_t[par] <= t:
            break
        heap_t[k] = heap_t[par]
        heap_i[k] = heap_i[par]
        k = par
    heap_t[k] = t
    heap_i[k] = i
    return hn + 1


@jit
def _pop(heap_t, heap_i, hn):  # pragma: no cover - compiled
    a = heap_i[0]
    hn -= 1
    lt = heap_t[hn]
    li = heap_i[hn]
    k = 0
    while True:
        c1 = 2 * k + 1
        if c1 >= hn:
            break
        c = c1
        if c1 + 1 < hn and heap_t[c1 + 1] < heap_t[c1]:
            c = c1 + 1
        if heap_t[c] >= lt:
            break
        heap_t[k] = heap_t[c]
        heap_i[k] = heap_i[c]
        k = c
    if hn > 0:
        heap_t[k] = lt
        heap_i[k] = li
    return a, hn


@jit
def _ng_completion(trans, back, prize, delta, n_buckets, nxt):  # pragma: no cover - compiled
    r"""Completion bound of the labelling: the bucketed ng relaxation run backwards from the depot.

    ``U[b, q, m]`` is at least the prize of any ng-walk (memory as in
    :func:`_ng_table`) that follows step q, starting with memory m there, and
    gets home within :math:`(b + 1)\,\delta` seconds (-inf: none). By
    induction over b (every step takes at least ``delta``, so it lands in an
    earlier bucket):

    .. math::

        U[b, q, m] = \max\bigl(0 \text{ if } back_q \le (b+1)\delta,\;
        \max_{q'} \pi_{q'} + U[b - \lfloor c_{qq'} / \delta \rfloor, q', m']\bigr),

    rounding the time left up, so the bound is never below the truth. An
    elementary completion that avoids the lines remembered in m is such a walk.
    """
    n2 = back.size
    nm = nxt.shape[2]
    U = np.full((n_buckets, n2, nm), -np.inf)
    # a step of c seconds from a budget of (b + 1) delta leaves at most (b - floor(c / delta) + 1) delta
    jump = np.full((n2, n2), -1, np.int64)
    for q in range(n2):
        for q2 in range(n2):
            c = trans[q, q2]
            if c < np.inf:
                jump[q, q2] = max(1, int(math.floor(c / delta)))  # >= 1: delta is below every step time
    best = np.empty(nm)
    for b in range(n_buckets):
        cap = (b + 1) * delta * (1.0 + 1e-9)
        for q in range(n2):
            jq = q // 2
            base = 0.0 if back[q] <= cap else -np.inf
            for m in range(nm):
                best[m] = base
            for q2 in range(n2):
                s = jump[q, q2]
                if s < 0 or not trans[q, q2] <= cap:
                    continue
                j2 = q2 // 2
                p2 = prize[j2]
                if s > b:  # (rounding) no time is left after the step: only the way home, if it takes none
                    if back[q2] <= cap - trans[q, q2]:
                        for m in range(nm):
                            if nxt[jq, j2, m] >= 0 and p2 > best[m]:
                                best[m] = p2
                    continue
                b2 = b - s
                for m in range(nm):
                    m2 = nxt[jq, j2, m]
                    if m2 < 0:
                        continue
                    v = U[b2, q2, m2]
                    if v > -np.inf and v + p2 > best[m]:
                        best[m] = v + p2
            for m in range(nm):
                U[b, q, m] = best[m]
    return U


@jit
def _completion_at(comp, delta, nbr, left, q, mem):  # pragma: no cover - compiled
    """``comp`` read for a label at step q with ``left`` seconds and memory bit set ``mem`` (candidate bits)."""
    nb = comp.shape[0]
    b = int(math.ceil(left / delta)) - 1
    if b < 0:
        b = 0
    if b >= nb:
        return np.inf  # beyond the table (not expected): no pruning
    j = q // 2
    m = 0
    for i in range(nbr.shape[1]):
        x = nbr[j, i]
        if x >= 0 and (mem[x >> 6] >> np.uint64(x & 63)) & np.uint64(1):
            m |= 1 << i
    return comp[b, q, m]


@jit
def _stop_cost(load, sp):  # pragma: no cover - compiled
    """Least time the refill stops of a route with demand ``load`` add (:meth:`StopTerms.cost`; ``sp`` =
    (c, c0, Q', u): per stop between lines, a first stop, the capacity, the start load)."""
    c, c0, cap, used = sp[0], sp[1], sp[2], sp[3]
    n0 = math.ceil(load / cap) - 1.0
    n1 = math.ceil((used + load) / cap) - 1.0
    a = c0 + c * (n0 if n0 > 0.0 else 0.0)
    b = c * (n1 if n1 > 0.0 else 0.0)
    return a if a < b else b


@jit
def _label(start, trans, back, prize, ngmask, budget, half, create, thr, elementary, relax_dom,
           cap, cw, cp, w_sorted, p_sorted, minback, succ, max_ext, comp, comp_delta,
           comp_nbr, dem, sp):  # pragma: no cover - compiled
    """One labelling run (see the module docstring); returns every label created.

    Labels with t <= ``half`` are extended, extensions with t <= ``create``
    are created. ``succ[q]`` lists the steps q may be extended to (-1 ends).
    More than ``cap`` labels or ``max_ext`` units of work (extensions and dominance checks) stops the run
    (``overflow``: the labels are then incomplete and prove nothing).
    ``comp`` (shape (buckets, steps, memories); none when its first axis is empty) is the completion
    bound of :func:`_ng_completion` over the memories of ``comp_nbr``, bucket width ``comp_delta``.
    Capacity: ``dem[j]`` candidate j's demand, a label's load the sum over its lines; a label fits when
    t + :func:`_stop_cost` (load) + back <= budget, the completion bounds get the time left after that
    (the stops of the whole route cost at least the label's), and A dominates B only with load_A <= load_B
    too (the stop cost is non-decreasing in the load). Without capacity ``sp`` = (0, 0, inf, 0): no cost.
    Returns (q, t, p, parent, set, alive, overflow, extensions, load).
    """
    n2 = start.size
    W = ngmask.shape[1]
    eps = 1e-9
    lab_q = np.empty(cap, np.int32)
    lab_t = np.empty(cap, np.float64)
    lab_p = np.empty(cap, np.float64)
    lab_par = np.empty(cap, np.int32)
    lab_l = np.empty(cap, np.float64)
    lab_set = np.zeros((cap, W), np.uint64)
    alive = np.zeros(cap, np.bool_)
    nxt = np.full(cap, -1, np.int32)
    head = np.full(n2, -1, np.int32)
    heap_t = np.empty(cap, np.float64)
    heap_i = np.empty(cap, np.int32)
    hn = 0
    nl = 0
    overflow = False
    tmp = np.empty(W, np.uint64)
    budget_t = budget * (1.0 + 1e-9)
    n_ext = 0
    one = np.uint64(1)
    nbc = comp.shape[0]
    for q in range(n2):
        j = q // 2
        t = start[q]
        ld = dem[j]
        ts = t + _stop_cost(ld, sp)
        if ts + back[q] > budget_t or t > create:
            continue
        p = prize[j]
        if p + _knap(budget_t - ts - minback, cw, cp, w_sorted, p_sorted) <= thr + eps:
            continue
        for w in range(W):
            tmp[w] = 0
        tmp[j >> 6] |= one << np.uint64(j & 63)
        if nbc > 0 and p + _completion_at(comp, comp_delta, comp_nbr, budget_t - ts, q, tmp) <= thr + eps:
            continue
        if nl >= cap:
            overflow = True
            break
        i = nl
        nl += 1
        lab_q[i] = q
        lab_t[i] = t
        lab_p[i] = p
        lab_l[i] = ld
        lab_par[i] = -1
        for w in range(W):
            lab_set[i, w] = 0
        lab_set[i, j >> 6] |= one << np.uint64(j & 63)
        alive[i] = True
        nxt[i] = head[q]
        head[q] = i
        hn = _push(heap_t, heap_i, hn, t, i)
    while hn > 0 and not overflow:
        if n_ext > max_ext:
            overflow = True
            break
        a, hn = _pop(heap_t, heap_i, hn)
        if not alive[a]:
            continue
        ta = lab_t[a]
        if ta > half:
            continue
        qa = lab_q[a]
        pa = lab_p[a]
        la = lab_l[a]
        ja = qa // 2
        for qi in range(succ.shape[1]):
            q = succ[qa, qi]
            if q < 0:
                break
            j = q // 2
            if j == ja:
                continue
            if (lab_set[a, j >> 6] >> np.uint64(j & 63)) & one:
                continue
            t = ta + trans[qa, q]
            ld = la + dem[j]
            ts = t + _stop_cost(ld, sp)
            if ts + back[q] > budget_t or t > create:
                continue
            p = pa + prize[j]
            n_ext += 1
            if p + _knap(budget_t - ts - minback, cw, cp, w_sorted, p_sorted) <= thr + eps:
                continue
            for w in range(W):
                if elementary:
                    tmp[w] = lab_set[a, w]
                else:
                    tmp[w] = lab_set[a, w] & ngmask[j, w]
            tmp[j >> 6] |= one << np.uint64(j & 63)
            if nbc > 0 and p + _completion_at(comp, comp_delta, comp_nbr, budget_t - ts, q, tmp) <= thr + eps:
                continue
            dominated = False
            prev = -1
            b = head[q]
            while b >= 0:
                n_ext += 1  # work: dominance checks count (long lists make an extension costly)
                nb = nxt[b]
                if not alive[b]:
                    if prev < 0:
                        head[q] = nb
                    else:
                        nxt[prev] = nb
                    b = nb
                    continue
                if lab_t[b] <= t and lab_p[b] >= p and lab_l[b] <= ld:
                    sub = True
                    if not relax_dom:
                        for w in range(W):
                            if lab_set[b, w] & ~tmp[w]:
                                sub = False
                                break
                    if sub:
                        dominated = True
                        break
                if t <= lab_t[b] and p >= lab_p[b] and ld <= lab_l[b]:
                    sub = True
                    if not relax_dom:
                        for w in range(W):
                            if tmp[w] & ~lab_set[b, w]:
                                sub = False
                                break
                    if sub:
                        alive[b] = False
                        if prev < 0:
                            head[q] = nb
                        else:
                            nxt[prev] = nb
                        b = nb
                        continue
                prev = b
                b = nb
            if dominated:
                continue
            if nl >= cap:
                overflow = True
                break
            i = nl
            nl += 1
            lab_q[i] = q
            lab_t[i] = t
            lab_p[i] = p
            lab_l[i] = ld
            lab_par[i] = a
            for w in range(W):
                lab_set[i, w] = tmp[w]
            alive[i] = True
            nxt[i] = head[q]
            head[q] = i
            hn = _push(heap_t, heap_i, hn, t, i)
    return (lab_q[:nl].copy(), lab_t[:nl].copy(), lab_p[:nl].copy(), lab_par[:nl].copy(),
            lab_set[:nl].copy(), alive[:nl].copy(), overflow, n_ext, lab_l[:nl].copy())


@jit
def _keep(cols_f, cols_b, colp, nc, f, b, p):  # pragma: no cover - compiled
    """Keep (f, b) among the best ``len(colp)`` pairs by prize; returns the new count."""
    m = colp.size
    if nc < m:
        cols_f[nc] = f
        cols_b[nc] = b
        colp[nc] = p
        return nc + 1
    wst = 0
    for c in range(1, m):
        if colp[c] < colp[wst]:
            wst = c
    if p > colp[wst]:
        cols_f[wst] = f
        cols_b[wst] = b
        colp[wst] = p
    return nc


@jit
def _bucket(grid, t):  # pragma: no cover - compiled
    """Index of the first grid budget that admits time t (grid.size when none)."""
    lo, hi = 0, grid.size
    while lo < hi:
        mid = (lo + hi) // 2
        if grid[mid] * (1.0 + 1e-9) < t:
            lo = mid + 1
        else:
            hi = mid
    return lo


@jit
def _front(fpm, grid, t, p):  # pragma: no cover - compiled
    """Record a route of time t and prize p: fpm[g] = best prize of routes within grid[g] (a prefix max)."""
    g = _bucket(grid, t)
    while g < grid.size and p > fpm[g]:
        fpm[g] = p
        g += 1


@jit
def _join(fq, ft, fp, fset, falive, bq, bt, bp, bset, balive, link, back_f, back_b, budget, half,
          thr, max_cols, grid, max_work, fl, bl, sp):  # pragma: no cover - compiled
    """Best joins of forward labels (t <= half) with backward labels (see the module docstring).

    ``bq[b]`` is the first step (in forward orientation) of backward label b;
    ``link[q, q']`` the idle time from the exit of q to the entry of q'.
    Returns the best prize, up to ``max_cols`` pairs (f, b) with prize >
    ``thr`` (b = -1: F alone, f = -1: B alone) and, when ``grid`` (sorted
    budgets <= budget) is not empty, ``front[g]`` = the best prize above
    ``thr`` among routes of time <= grid[g] (-1 when none): then pairs are
    pruned by ``thr`` only, so the front is complete above ``thr``. More than
    ``max_work`` pair checks stops it (``overflow``: the result proves nothing).
    Capacity: ``fl``, ``bl`` the labels' loads; a route's time adds :func:`_stop_cost` of its whole load
    (the search over backward labels allows for the forward label's stops only: a superset, each pair then
    checked with its own).
    Returns (best, cols_f, cols_b, front, overflow, work).
    """
    n2 = back_f.size
    work = 0
    overflow = False
    W = fset.shape[1]
    eps = 1e-9
    budget_t = budget * (1.0 + 1e-9)
    nb = bq.size
    cnt = np.zeros(n2 + 1, np.int64)
    for b in range(nb):
        if balive[b]:
            cnt[bq[b] + 1] += 1
    for q in range(n2):
        cnt[q + 1] += cnt[q]
    order = np.empty(cnt[n2], np.int64)
    fill = cnt[:-1].copy()
    for b in range(nb):
        if balive[b]:
            order[fill[bq[b]]] = b
            fill[bq[b]] += 1
    for q in range(n2):
        blk = order[cnt[q]:cnt[q + 1]].copy()
        o = np.argsort(bt[blk])
        order[cnt[q]:cnt[q + 1]] = blk[o]
    bts = np.empty(order.size, np.float64)
    pmax = np.empty(order.size, np.float64)
    for q in range(n2):
        m = -1e300
        for x in range(cnt[q], cnt[q + 1]):
            bts[x] = bt[order[x]]
            if bp[order[x]] > m:
                m = bp[order[x]]
            pmax[x] = m
    best = 0.0
    cols_f = np.empty(max_cols, np.int64)
    cols_b = np.empty(max_cols, np.int64)
    colp = np.empty(max_cols, np.float64)
    nc = 0
    G = grid.size
    front = np.full(G, -1.0)
    use_best = G == 0
    for f in range(fq.size):
        tf = ft[f] + _stop_cost(fl[f], sp) + back_f[fq[f]]
        if falive[f] and ft[f] <= half and tf <= budget_t:
            p = fp[f]
            if p > best:
                best = p
            if p > thr + eps:
                nc = _keep(cols_f, cols_b, colp, nc, f, -1, p)
                _front(front, grid, tf, p)
    for b in range(nb):
        tb = bt[b] + _stop_cost(bl[b], sp) + back_b[bq[b]]
        if balive[b] and tb <= budget_t:
            p = bp[b]
            if p > best:
                best = p
            if p > thr + eps:
                nc = _keep(cols_f, cols_b, colp, nc, -1, b, p)
                _front(front, grid, tb, p)
    for f in range(fq.size):
        if not falive[f] or ft[f] > half:
            continue
        if work > max_work:
            overflow = True
            break
        qf = fq[f]
        jf = qf // 2
        pf = fp[f]
        lf = fl[f]
        sf = _stop_cost(lf, sp)
        work += n2
        for q in range(n2):
            if q // 2 == jf:
                continue
            lo = cnt[q]
            hi = cnt[q + 1]
            if lo == hi:
                continue
            rem = budget_t - ft[f] - sf - link[qf, q]
            a, c = lo, hi
            while a < c:
                mid = (a + c) // 2
                if bts[mid] <= rem:
                    a = mid + 1
                else:
                    c = mid
            if a == lo:
                continue
            if use_best:
                lim = thr if thr > best else best
            else:  # front: a pair helps only above the best route already within its budget
                g0 = _bucket(grid, ft[f] + sf + link[qf, q] + bts[lo])
                lim = thr
                if g0 < G and front[g0] > lim:
                    lim = front[g0]
            if pf + pmax[a - 1] <= lim + eps:
                continue
            for x in range(lo, a):
                work += 1
                b = order[x]
                p = pf + bp[b]
                if p <= thr + eps:
                    continue
                tfb = ft[f] + link[qf, q] + bts[x] + _stop_cost(lf + bl[b], sp)
                if tfb > budget_t:
                    continue
                if use_best:
                    if p <= best:
                        continue
                else:
                    g = _bucket(grid, tfb)
                    if g >= G or p <= front[g]:
                        continue
                ok = True
                for w in range(W):
                    if fset[f, w] & bset[b, w]:
                        ok = False
                        break
                if not ok:
                    continue
                if p > best:
                    best = p
                if p > thr + eps:
                    nc = _keep(cols_f, cols_b, colp, nc, f, b, p)
                    if G:
                        _front(front, grid, tfb, p)
    return best, cols_f[:nc].copy(), cols_b[:nc].copy(), front, overflow, work


@jit
def _ng_table(nbr):  # pragma: no cover - compiled
    """Memory transitions of the bucketed ng relaxation: ``nxt[j, j2, m]`` is the memory (a bit mask over
    ``nbr[j2]``) after moving from line j with memory m (a bit mask over ``nbr[j]``; j itself is always
    remembered) to line j2, or -1 when j2 is remembered (the move is not allowed)."""
    n, k = nbr.shape
    nm = 1 << k
    nxt = np.full((n, n, nm), -1, np.int32)
    mem = np.zeros(n, np.bool_)
    for j in range(n):
        for m in range(nm):
            mem[:] = False
            mem[j] = True
            for b in range(k):
                if (m >> b) & 1 and nbr[j, b] >= 0:
                    mem[nbr[j, b]] = True
            for j2 in range(n):
                if mem[j2]:
                    continue
                m2 = 0
                for b in range(k):
                    x = nbr[j2, b]
                    if x >= 0 and mem[x]:
                        m2 |= 1 << b
                nxt[j, j2, m] = m2
    return nxt


@jit
def _ng_buckets(start, trans, back, home, prize, budget, delta, n_buckets, nxt):  # pragma: no cover - compiled
    """Bucketed ng-route relaxation of the pricing (see :meth:`Pricer.relaxed`).

    Slot (bucket b, step q, memory m) is a *virtual* label: the smallest time
    and the largest prize of the walks merged into it, all with memory m
    (``nxt``: :func:`_ng_table`). Every ng-route is dominated by a slot at its
    last step with its memory (induction over the buckets, processed in
    increasing order: an extension always lands in a later bucket), so the
    largest prize over slots that fit the budget is an upper bound on the
    orienteering optimum. Beside each slot is the real walk of largest prize
    merged into it (``rt``, ``rp``, ``par``), to return as a column.
    Returns (slot time, slot prize, real time, real prize, parent) flattened
    as [(b * n2 + q) * nm + m], and ``overflow`` (a walk fell beyond the last
    bucket: no bound).
    """
    n2 = start.size
    nm = nxt.shape[2]
    S = n_buckets * n2 * nm
    vt = np.full(S, np.inf)
    vp = np.full(S, -np.inf)
    rt = np.full(S, np.inf)
    rp = np.full(S, -np.inf)
    par = np.full(S, -1, np.int64)
    budget_t = budget * (1.0 + 1e-9)
    overflow = False
    for q in range(n2):
        t = start[q]
        if t + home[q] > budget_t:
            continue
        b = int(t / delta)
        if b >= n_buckets:
            overflow = True
            continue
        x = (b * n2 + q) * nm
        p = prize[q // 2]
        if t < vt[x]:
            vt[x] = t
        if p > vp[x]:
            vp[x] = p
        if p > rp[x]:
            rp[x] = p
            rt[x] = t
    for b in range(n_buckets):
        for q in range(n2):
            jq = q // 2
            for m in range(nm):
                x = (b * n2 + q) * nm + m
                if vp[x] == -np.inf:
                    continue
                ta = vt[x]
                pa = vp[x]
                for q2 in range(n2):
                    j = q2 // 2
                    m2 = nxt[jq, j, m]
                    if m2 < 0:
                        continue
                    c = trans[q, q2]
                    t = ta + c
                    if t + home[q2] > budget_t:
                        continue
                    b2 = int(t / delta)
                    if b2 <= b:  # cannot happen when delta <= every step time (the caller's choice)
                        b2 = b + 1
                    if b2 >= n_buckets:
                        overflow = True
                        continue
                    p = pa + prize[j]
                    y = (b2 * n2 + q2) * nm + m2
                    if t < vt[y]:
                        vt[y] = t
                    if p > vp[y]:
                        vp[y] = p
                    if rp[x] > -np.inf:  # the real walk: the parent's real walk extended
                        tr = rt[x] + c
                        pr = rp[x] + prize[j]
                        if tr + home[q2] <= budget_t and pr > rp[y]:
                            rp[y] = pr
                            rt[y] = tr
                            par[y] = x
    return vt, vp, rt, rp, par, overflow


def _labelling(start: np.ndarray, trans: np.ndarray, home: np.ndarray, prize: np.ndarray, ngmask: np.ndarray, *,
               budget: float, half: float, create: float, thr: float, elementary: bool, relax_dom: bool, cap: int,
               knapsack: Knapsack, minback: float, succ: np.ndarray, max_ext: int,
               table: CompletionTable = _NO_TABLE, dem: np.ndarray | None = None,
               sp: np.ndarray | None = None) -> Labels:
    """:func:`_label` with named arguments: the step costs (``home[q]`` the fastest way home from q), the prizes
    and memories; labels with t <= ``half`` are extended, with t <= ``create`` created, within ``budget``;
    ``thr`` the threshold; the completion bounds ``knapsack`` (with ``minback`` the cheapest way home) and
    ``table``; ``succ`` the steps each step may be extended to; at most ``cap`` labels, ``max_ext`` work units;
    ``dem`` the candidates' demands and ``sp`` the stop parameters (None: no capacity)."""
    dem = np.zeros(prize.size) if dem is None else dem
    sp = NO_STOPS if sp is None else sp
    return Labels(*_label(start, trans, home, prize, ngmask, budget, half, create, thr, elementary, relax_dom, cap,
                          *knapsack, minback, succ, max_ext, *table, dem, sp))


def _join_labels(fwd: Labels, bwd: Labels, bq: np.ndarray, *, link: np.ndarray, back_f: np.ndarray,
                 back_b: np.ndarray, budget: float, half: float, thr: float, max_cols: int, grid: np.ndarray,
                 max_work: int, sp: np.ndarray | None = None) -> Joined:
    """:func:`_join` of the forward labels ``fwd`` with the backward ones ``bwd`` (``bq[b]``: backward label b's
    first step in forward orientation), with named arguments."""
    return Joined(*_join(fwd.q, fwd.t, fwd.p, fwd.memory, fwd.alive, bq, bwd.t, bwd.p, bwd.memory, bwd.alive, link,
                         back_f, back_b, budget, half, thr, max_cols, grid, max_work, fwd.load, bwd.load,
                         NO_STOPS if sp is None else sp))


# --------------------------------------------------------------------------- data


#: the labelling's compiled kernels that every pricing calls (the others are compiled into them); the
#: relaxation's (_ng_table, _ng_buckets, _ng_completion) run only on harder instances and may still
#: compile on their first use there
ENTRY_POINTS = ("_label", "_join")


def kernels_ready() -> bool:
    """True when every pricing kernel runs compiled without compiling first (loaded or cached on disk).

    A first-ever compilation takes tens of seconds of CPU; a time-limited caller asks this first
    (:func:`models.certify.certify_plan` then leaves the makespan bound to the combinatorial one).
    """
    from instances import compiled

    return compiled.ready(globals()[n] for n in ENTRY_POINTS)


def compile_kernels() -> float:
    """Compile (or load from the cache) the pricing kernels by bounding the makespan of tiny random
    instances without a time limit (at the depot, and with yards and ready times); returns the seconds."""
    import time

    from instances.generate.random_matrix import random_matrix_instance
    from models.makespan.bounds import makespan_bound

    t = time.perf_counter()
    for seed, yards in ((1, 0), (2, 2)):
        inst = random_matrix_instance(np.random.default_rng(seed), 9, 3, yards=yards, ready=30.0 * yards)
        makespan_bound(inst)
    return time.perf_counter() - t


def zero_prize_closure(D: np.ndarray, lengths: np.ndarray, rho: float, zero: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]:
    r"""Shortest paths on the flat matrix whose intermediate moves are traversals of zero-prize lines.

    Parameters
    ----------
    D : (2(L+1), 2(L+1)) array
        Idle metres (:attr:`Instance.flat_distance`).
    lengths : (L+1,) array
        Line lengths.
    rho : float
        :math:`v^v_k / v^w_k`: serving a line of length l costs :math:`\rho l`
        idle-equivalent metres of machine k.
    zero : int array
        The lines (1..L) that may be served on the way.

    Returns
    -------
    C, via
        ``C[u, v]`` the cheapest cost, ``via[u, v]`` the last line traversal
        pivot (2j + e for line j entered at e, -1 for the direct move), to
        rebuild the path (:func:`expand`). A Floyd-Warshall whose pivots are
        whole line traversals, so a path never stops at a line's endpoint
        without serving it (no triangle inequality is assumed).
    """
    C = D.astype(float).copy()
    via = np.full(C.shape, -1, dtype=np.int64)
    for j in zero:
        j = int(j)
        for e in (0, 1):
            a, b = 2 * j + e, 2 * j + 1 - e  # enter at a, leave at b
            cand = C[:, a:a + 1] + rho * lengths[j] + C[b:b + 1, :]
            better = cand < C - 1e-12
            if better.any():
                C = np.where(better, cand, C)
                via = np.where(better, 2 * j + e, via)
    return C, via


def expand(via: np.ndarray, u: int, v: int) -> list[tuple[int, int]]:
    """The zero-prize lines served, as (line, entrance) steps in order, on the closure path u -> v."""
    pv = int(via[u, v])
    if pv < 0:
        return []
    j, e = pv // 2, pv % 2
    return expand(via, u, 2 * j + e) + [(j, e)] + expand(via, 2 * j + 1 - e, v)


#: A labelling or join shorter than this (wall seconds) does not update the work rates (too short to time);
#: it must be short enough that the first budgets, at the initial rate, run longer: else the rate never learns.
RATE_MIN_SECONDS = 0.005


#: An exact labelling that ran out of work while more than RETRY_LEFT of its time was left, and ran faster than
#: RETRY_FASTER times the rate its budget assumed, runs once more at its own rate.
RETRY_FASTER, RETRY_LEFT = 1.5, 0.25


def _blend_rate(rate: float, measured: float) -> float:
    """A work rate's new estimate: a slower measurement at once (budgets stay safe), a faster one slowly."""
    return measured if measured < rate else 0.8 * rate + 0.2 * measured


#: Pricing levels: a fast heuristic, a thorough heuristic, the exact (bounding) labelling.
FAST, FULL, EXACT = 0, 1, 2


@dataclass(frozen=True)
class PricingParams:
    """Settings of the pricing calls."""

    ng_max: int = 64            #: largest ng-neighbourhood (lines besides the line itself)
    ng_start: int = 2           #: initial neighbourhood; grown on demand (dynamic ng) up to ng_max
    dynamic_ng: bool = True     #: grow neighbourhoods where priced routes revisit a line
    dssr_rounds: int = 20       #: exact: re-price after growing neighbourhoods, at most this often
    elementary: bool = False    #: exact elementary memory instead of ng (small instances)
    max_columns: int = 30       #: columns returned per call
    label_cap: int = 3_000_000  #: labels per labelling run (overflow = no proof)
    heuristic_label_cap: int = 100_000  #: labels per heuristic run (it then joins what it has)
    successors: int = 10        #: fast heuristic: steps each step may be extended to
    qroute_buckets: int = 600   #: relaxation (:meth:`Pricer.relaxed`): time buckets per budget
    relax_ng: int = 5           #: ... its ng-neighbourhood (nearest lines remembered; 0: q-routes)
    relax_ng_max: int = 7       #: ... grown up to this by :meth:`Pricer.refine`, then the buckets
    qroute_max_buckets: int = 12_000  #: ... at most (buckets are never wider than the shortest step)
    relax_max_slots: int = 2_000_000  #: ... buckets x steps x memories per call (about 48 bytes each)
    completion: bool = True     #: exact labelling also prunes by the relaxation run backwards (:func:`_ng_completion`)
    completion_ng: int = 4      #: ... its ng-neighbourhood (fixed: :meth:`Pricer.refine` tunes the relaxation only)
    completion_buckets: int = 1200  #: ... its time buckets per budget (within ``relax_max_slots``)


@dataclass
class PricingOutcome:
    """Result of one pricing call for one machine."""

    value: float              #: best prize found (EXACT: an upper bound on OP_k; heuristics: a lower one)
    routes: list[Route]       #: routes with prize > the threshold (real routes, zero-prize lines expanded)
    exact: bool               #: value is a proven upper bound on OP_k(pi, T)
    labels: int
    extensions: int
    front: np.ndarray | None = None  #: EXACT with a grid: best prize above the threshold per budget (-1: none)
    work_rate: float | None = None  #: the labelling's own work units per wall second (None: too short to time)
    ran_out: bool = False     #: EXACT: a re-pricing round ran out; value and front are the round's before it

    def tightened(self, other: PricingOutcome) -> PricingOutcome:
        """Two exact outcomes of the same pricing (e.g. the labelling and :meth:`Pricer.relaxed`): both bound
        :math:`OP_k` and its front, so their minimum does too; the routes of both."""
        front = (other.front if self.front is None else self.front if other.front is None
                 else np.minimum(self.front, other.front))
        return replace(self, value=min(self.value, other.value), routes=self.routes + other.routes, front=front,
                       labels=self.labels + other.labels, extensions=self.extensions + other.extensions)


class Pricer:
    """Pricing for every machine of one instance (symmetric-d shortcut when it applies).

    Holds the dynamic ng-neighbourhoods: ``ng[x, j]`` is True when line j
    (0-based) is remembered at line x; they start with the ``ng_start``
    nearest lines and grow, within the ``ng_max`` nearest, by the cycles of
    the routes the exact pricing returns (any neighbourhoods give a
    relaxation, so the bound stays valid while they grow).
    """

    def __init__(self, instance: Instance, symmetric: bool, params: PricingParams = PricingParams()) -> None:
        self.instance = instance
        self.params = params
        self.L = instance.n_lines
        self.D_profile = []  # each distance profile's flat d (one without profiles): machine k prices on its own
        for p in range(instance.n_profiles):
            D = instance.profile_flat(p).astype(float)
            for j in range(1, instance.n_lines + 1):  # d[j][j] is never used by a plan (and may mean nothing)
                D[2 * j:2 * j + 2, 2 * j:2 * j + 2] = np.inf
            self.D_profile.append(D)
        self.profile = instance.profiles.astype(np.int64)
        self.start_flat = instance.start_flat.astype(np.int64)
        self.end_flat = instance.end_flat.astype(np.int64)
        self.ready = instance.ready_s.astype(float)
        self.lengths = instance.line_length.astype(float)
        self.vv = instance.idle_speed.astype(float)
        self.vw = instance.work_speed.astype(float)
        #: capacity (:class:`StopTerms`): the labelling carries each label's load and adds the least time of
        #: its stops (exact in the load); the bucketed relaxation (:meth:`relaxed`) has no load: it prices with
        #: each line's work longer by its linear stop share (``lin_lengths[k]``, metres at machine k's work
        #: speed) and the budget shorter by ``offset[k]`` (``lin_ready``); no machine is offered a line it
        #: cannot take (``banned[k]``)
        self.stops = stop_terms(instance)
        self.demand = instance.demand[1:].astype(float)
        self.lin_ready = self.ready
        if self.stops is None:
            self.lin_lengths = np.broadcast_to(self.lengths, (instance.n_machines, self.L + 1))
            self.banned: np.ndarray | None = None
        else:
            self.lin_lengths = self.lengths[None, :] + self.stops.extra * self.vw[:, None]
            self.lin_ready = self.ready + self.stops.offset
            self.banned = self.stops.banned[:, 1:]
        self.symmetric = symmetric
        d = instance.distance
        near = d[1:self.L + 1, 1:self.L + 1].min(axis=(2, 3))
        near = near + near.T
        np.fill_diagonal(near, -1.0)
        self.ng_order = np.argsort(near, axis=1, kind="stable")  # row x: lines by closeness, x first
        L = self.L
        self.ng_allowed = np.zeros((L, L), dtype=bool)
        self.ng = np.zeros((L, L), dtype=bool)
        for x in range(L):
            self.ng_allowed[x, self.ng_order[x, :params.ng_max + 1]] = True
            self.ng[x, self.ng_order[x, :params.ng_start + 1]] = True
        #: time buckets and neighbourhood of the relaxation (:meth:`refine` makes them finer and larger)
        self.buckets = params.qroute_buckets
        self.relax_ng = params.relax_ng
        #: extensions per wall-clock second of the labelling, measured (work limits follow the deadlines, which
        #: are wall-clock: under load the rate drops and so do the budgets; kept on the low side: about 10^8 on
        #: the benchmark machine)
        self.rate = 1e7
        #: pair checks per wall-clock second of the join, measured likewise
        self.join_rate = 5e7

    def learn(self, route: Route) -> int:
        """Forbid the revisits of ``route`` in later pricing (dynamic ng); returns how many memberships were added."""
        lines = [p - 1 for p, _ in route]
        added = 0
        last: dict[int, int] = {}
        for pos, j in enumerate(lines):
            if j in last:
                between = lines[last[j] + 1:pos]
                if between and all(self.ng_allowed[x, j] for x in between):
                    for x in between:
                        if not self.ng[x, j]:
                            self.ng[x, j] = True
                            added += 1
            last[j] = pos
        return added

    # ---------------------------------------------------------------- arrays
    def _arrays(self, k: int, pi: np.ndarray, forbidden: np.ndarray | None, linear: bool = False) -> Steps:
        """Machine k's pricing graph at prizes ``pi``; ``linear``: with the linear stop share in every line's
        work (:meth:`relaxed`; ``sp`` then no stop cost), else plain with the stop parameters (the labelling)."""
        L = self.L
        rho = self.vv[k] / self.vw[k]
        cand = np.flatnonzero(pi > 1e-12)
        if self.banned is not None and self.banned[k].any():
            forbidden = self.banned[k] if forbidden is None else forbidden | self.banned[k]
        if forbidden is not None:
            cand = cand[~forbidden[cand]]
        zero = np.setdiff1d(np.arange(L), cand)
        if forbidden is not None:
            zero = zero[~forbidden[zero]]
        lengths = self.lin_lengths[k] if linear else self.lengths
        C, via = zero_prize_closure(self.D_profile[int(self.profile[k])], lengths, rho, zero + 1)
        lines = cand + 1
        n = cand.size
        ent = np.empty(2 * n, np.int64)
        lev = np.empty(2 * n, np.int64)
        ent[0::2], ent[1::2] = 2 * lines, 2 * lines + 1
        lev[0::2], lev[1::2] = 2 * lines + 1, 2 * lines
        vv, vw = self.vv[k], self.vw[k]
        work = np.repeat(lengths[lines] / vw, 2)
        link = C[np.ix_(lev, ent)] / vv  # idle time exit(q) -> entry(q')
        start = C[self.start_flat[k], ent] / vv + work  # from machine k's start ...
        trans = link + work[None, :]
        back = C[lev, self.end_flat[k]] / vv  # ... to its end
        for c in range(n):  # no move inside a line
            trans[2 * c:2 * c + 2, 2 * c:2 * c + 2] = np.inf
            link[2 * c:2 * c + 2, 2 * c:2 * c + 2] = np.inf
        sp = NO_STOPS if (self.stops is None or linear) else self.stops.params(k)
        return Steps(cand=cand, C=C, via=via, start=start, trans=trans, back=back, link=link, work=work,
                     dem=self.demand[cand] if self.stops is not None else np.zeros(n), sp=sp)

    @staticmethod
    def _way_home(back: np.ndarray, trans: np.ndarray) -> np.ndarray:
        """Fastest way home from each step, possibly through other lines (Bellman-Ford).

        Labels are kept only while this fits the budget; without the triangle
        inequality a detour can beat the direct leg ``back``.
        """
        R = back.copy()
        for _ in range(R.size):
            nxt = np.minimum(R, (trans + R[None, :]).min(axis=1))
            if np.array_equal(nxt, R):
                break
            R = nxt
        return R

    @staticmethod
    def _knapsack(start: np.ndarray, trans: np.ndarray, prize: np.ndarray) -> Knapsack:
        n = prize.size
        into = np.minimum(trans.min(axis=0), start) if n > 1 else start
        w = np.maximum(into.reshape(n, 2).min(axis=1), 1e-12)
        order = np.argsort(-prize / w, kind="stable")
        ws, ps = w[order], prize[order]
        return Knapsack(np.concatenate([[0.0], np.cumsum(ws)]), np.concatenate([[0.0], np.cumsum(ps)]), ws, ps)

    def _ngmask(self, cand: np.ndarray, elementary: bool) -> np.ndarray:
        """Bit masks over candidate indices: row c = the candidates remembered at candidate c."""
        n = cand.size
        W = max(1, (n + 63) // 64)
        ng = np.zeros((n, W), np.uint64)
        if elementary:
            return ng
        sub = self.ng[np.ix_(cand, cand)]
        for c in range(n):
            for b in np.flatnonzero(sub[c]):
                ng[c, b >> 6] |= np.uint64(1) << np.uint64(b & 63)
        return ng

    # ---------------------------------------------------------------- pricing
    def price(self, k: int, pi: np.ndarray, threshold: float, T: float, level: int = EXACT,
              forbidden: np.ndarray | None = None, max_seconds: float = math.inf,
              grid: np.ndarray | None = None, completion: bool = True,
              label_cap: int | None = None) -> PricingOutcome:
        r"""Routes of machine k with prize > ``threshold`` within time T.

        ``level`` FAST / FULL (heuristics: columns only) or EXACT (columns
        and an upper bound on :math:`OP_k`, unless it ran out of labels or of
        ``max_seconds``). ``forbidden`` marks lines machine k may not serve.
        EXACT with ``grid`` (sorted budgets <= T) also returns ``front``: the
        best prize above the threshold within each budget (-1: none, so
        :math:`OP_k(\pi, T') \le` threshold there). ``completion`` False: EXACT without the completion
        table of :func:`_ng_completion` even where ``PricingParams.completion`` is on (it costs about as much as
        one relaxation: worth it where the labelling would otherwise overflow). ``label_cap``: labels per run
        instead of the level's cap of :class:`PricingParams`.

        EXACT with ``dynamic_ng`` re-prices (at most ``dssr_rounds`` times) while every route above the threshold
        repeats a line, with the neighbourhoods grown by that route's cycles; a re-pricing that runs out of
        labels or time leaves the round before it standing (smaller neighbourhoods are a relaxation too), so
        the call is exact once one round was.
        """
        # machine k leaves its start at its ready time: its routes have T - r_k seconds (the evaluator's t_k)
        T = float(T) - float(self.ready[k])
        grid_arr = np.zeros(0) if grid is None else np.asarray(grid, dtype=float) - float(self.ready[k])
        params = self.params
        t_start = time.perf_counter()
        none = np.full(grid_arr.size, -1.0) if grid is not None else None
        if T < 0:  # not even the empty route fits: no route above any threshold >= 0
            return PricingOutcome(0.0, [], level == EXACT, 0, 0, none)
        steps = self._arrays(k, pi, forbidden)
        cand, via, start, trans, back = steps.cand, steps.via, steps.start, steps.trans, steps.back
        n = cand.size
        if n == 0:
            return PricingOutcome(0.0, [], level == EXACT, 0, 0, none)
        prize = pi[cand].astype(float)
        knapsack = self._knapsack(start, trans, prize)
        mb = float(back.min())
        cap = label_cap if label_cap is not None else (params.label_cap if level == EXACT
                                                       else params.heuristic_label_cap)
        if level == FAST:
            ng = self._ngmask(cand, True)
            K = min(params.successors, 2 * n)
            succ = np.argsort(trans, axis=1, kind="stable")[:, :K].astype(np.int64)
            succ[~np.isfinite(np.take_along_axis(trans, succ, 1))] = -1
            F = _labelling(start, trans, self._way_home(back, trans), prize, ng, budget=T, half=T, create=T,
                           thr=threshold, elementary=True, relax_dom=True, cap=cap, knapsack=knapsack, minback=mb,
                           succ=succ, max_ext=self._budget(max_seconds, t_start), dem=steps.dem, sp=steps.sp)
            lq, lt, lp, lpar = F.q, F.t, F.p, F.parent
            if self.stops is not None:
                lt = lt + self.stops.cost(F.load, k)
            ok = np.flatnonzero((lp > threshold + 1e-9) & (lt + back[lq] <= T * (1 + 1e-9)))
            ok = ok[np.argsort(-lp[ok], kind="stable")][:params.max_columns]
            ends = (int(self.start_flat[k]), int(self.end_flat[k]))
            routes = [self._route(cand, via, self._path(lq, lpar, int(c)), [], ends) for c in ok]
            best = float(lp[ok].max()) if ok.size else 0.0
            return PricingOutcome(best, routes, False, int(lq.size), int(F.extensions))
        exact = level == EXACT
        elementary = params.elementary or not exact
        relax = not exact  # FULL: dominance on (t, p) only, elementary labels and joins
        rounds = params.dssr_rounds if (exact and params.dynamic_ng and not params.elementary) else 0
        comp_cache: dict | None = {} if completion else None
        retried = False
        settled: PricingOutcome | None = None  # the last complete round (its neighbourhoods' bound)
        while True:
            max_ext = self._budget(max_seconds, t_start)
            ng = self._ngmask(cand, elementary)
            used_rate = self.rate
            out, best_route = self._bidirectional(steps, prize, ng, T=T, threshold=threshold, elementary=elementary,
                                                  relax=relax, cap=cap, knapsack=knapsack, mb=mb, max_ext=max_ext,
                                                  grid=grid_arr, symmetric=self._symmetric(k),
                                                  ends=(int(self.start_flat[k]), int(self.end_flat[k])),
                                                  max_seconds=max_seconds, t_start=t_start, comp_cache=comp_cache)
            if exact:
                log.debug("machine %d, %d re-pricings left: %s, %d labels, %.2f s, best %.4g (threshold %.4g)", k,
                          rounds, "complete" if out.exact else "ran out", out.labels, time.perf_counter() - t_start,
                          out.value, threshold)
            if (exact and not out.exact and not retried and math.isfinite(max_seconds) and out.labels < cap
                    and out.work_rate is not None and out.work_rate > RETRY_FASTER * used_rate
                    and max_seconds - (time.perf_counter() - t_start) > RETRY_LEFT * max_seconds):
                # the work ran out long before the time: this labelling is faster per unit of work than the rate
                # learned from the others (they differ by 3-10 times); once more, at its own rate
                retried = True
                self.rate = max(self.rate, 0.9 * out.work_rate)
                continue
            if exact and not out.exact and settled is not None:
                # a re-pricing round ran out: the round before it stands (its smaller neighbourhoods are a
                # relaxation too, so its value and front still bound OP_k; overflowing threw that bound away)
                out = replace(settled, ran_out=True)
                break
            # re-price only while every route above the threshold repeats a line (an elementary one
            # above it settles the question: the threshold is beaten)
            if (not exact or not out.exact or rounds <= 0 or best_route is None
                    or any(len({p for p, _ in r}) == len(r) for r in out.routes) or not self.learn(best_route)):
                break
            for r in out.routes:
                self.learn(r)
            settled = out
            rounds -= 1
        if exact and params.dynamic_ng:
            for r in out.routes:
                self.learn(r)
        return out

    def relaxed(self, k: int, pi: np.ndarray, threshold: float, T: float, forbidden: np.ndarray | None = None,
                grid: np.ndarray | None = None) -> PricingOutcome:
        r"""An upper bound on :math:`OP_k(\pi, T)` in pseudo-polynomial time: the bucketed ng relaxation.

        A dynamic programme over (time bucket, last step, memory) whose states
        are virtual labels (smallest time, largest prize of the walks in the
        bucket with that memory; :func:`_ng_buckets`). The memory is the
        ng-route one over the ``relax_ng`` nearest candidate lines of each line
        (a walk may revisit a line only after leaving its neighbourhood), so
        its maximum is at least the elementary one, and merging labels only
        loosens it by less than one bucket width per step. It never runs out
        of labels, so it bounds :math:`OP_k` where the labelling of
        :meth:`price` overflows (long routes: few machines, many lines).
        ``routes``: the best real walks above ``threshold`` that fit T and
        are elementary (columns: a walk that revisits a line would weaken the
        master's LP, which the labelling keeps at the ng-route bound);
        ``front`` as in :meth:`price`.
        """
        T = float(T) - float(self.lin_ready[k])
        grid_arr = np.zeros(0) if grid is None else np.asarray(grid, dtype=float) - float(self.lin_ready[k])
        none = np.full(grid_arr.size, -1.0) if grid is not None else None
        if T < 0:
            return PricingOutcome(0.0, [], True, 0, 0, none)
        steps = self._arrays(k, pi, forbidden, linear=True)
        cand, via, start, trans, back = steps.cand, steps.via, steps.start, steps.trans, steps.back
        n = cand.size
        if n == 0:
            return PricingOutcome(0.0, [], True, 0, 0, none)
        prize = pi[cand].astype(float)
        finite = trans[np.isfinite(trans)]
        shortest = float(min(finite.min() if finite.size else np.inf, start.min()))
        grid_b = self._relax_grid(T, shortest, n, self.relax_ng, self.buckets)
        if grid_b is None:
            return PricingOutcome(math.inf, [], False, 0, 0, None)
        delta, nb = grid_b
        nbr, nxt = self._relax_memory(cand, self.relax_ng)
        vt, vp, rt, rp, par, overflow = _ng_buckets(start, trans, back, self._way_home(back, trans), prize, T, delta,
                                                    nb, nxt)
        if overflow:
            return PricingOutcome(math.inf, [], False, 0, 0, None)
        nm = nxt.shape[2]
        q_of = (np.arange(vt.size) // nm) % (2 * n)
        fin = vt + back[q_of]
        used = np.isfinite(fin)
        fin, vpu = fin[used], vp[used]
        ok = fin <= T * (1 + 1e-9)
        best = max(0.0, float(vpu[ok].max()) if ok.any() else 0.0)
        front = None
        if grid is not None:
            front = np.full(grid_arr.size, -1.0)
            above = vpu > threshold + 1e-9  # only slots above the threshold matter (few)
            fa, pa = fin[above], vpu[above]
            for g, Tg in enumerate(grid_arr):
                sel = fa <= Tg * (1 + 1e-9)
                if sel.any():
                    front[g] = float(pa[sel].max())
        routes: list[Route] = []
        real = rt + back[q_of]
        fits = np.flatnonzero((real <= T * (1 + 1e-9)) & (rp > threshold + 1e-9))
        ends = (int(self.start_flat[k]), int(self.end_flat[k]))
        for x in fits[np.argsort(-rp[fits], kind="stable")][:self.params.max_columns]:
            steps = []
            y = int(x)
            while y >= 0:
                steps.append(int((y // nm) % (2 * n)))
                y = int(par[y])
            steps.reverse()
            r = self._route(cand, via, steps, [], ends)
            if len({p for p, _ in r}) == len(r):
                routes.append(r)
        return PricingOutcome(best, routes, True, int(used.sum()), int(used.sum()) * 2 * n, front)

    def _relax_grid(self, T: float, shortest: float, n: int, relax_ng: int, buckets: int
                    ) -> tuple[float, int] | None:
        """(bucket width, buckets) of a relaxation with ``relax_ng`` remembered lines at budget T: width at most
        the shortest step, ``buckets`` or as many as ``relax_max_slots`` allows; None when that is more than
        ``qroute_max_buckets``."""
        kng = max(0, min(relax_ng, n - 1))
        buckets = max(2, min(buckets, self.params.relax_max_slots // (2 * n << kng)))
        # strictly below the shortest step: every step then lands in a later bucket
        delta = min(T / buckets, shortest * (1.0 - 1e-9)) if T > 0 else 1.0
        if not delta > 0 or T / delta > self.params.qroute_max_buckets:
            return None
        return delta, int(T / delta) + 2

    def _relax_memory(self, cand: np.ndarray, relax_ng: int) -> tuple[np.ndarray, np.ndarray]:
        """Each candidate's ``relax_ng`` nearest candidates (the instance's ng order, restricted; -1 pads) and
        the memory transitions of :func:`_ng_table` over them."""
        n = cand.size
        kng = max(0, min(relax_ng, n - 1))
        pos = np.full(self.L, -1, np.int64)
        pos[cand] = np.arange(n)
        nbr = np.full((n, max(kng, 1)), -1, np.int64)
        for c, line in enumerate(cand):
            near = pos[self.ng_order[line]]
            near = near[(near >= 0) & (near != c)][:kng]
            nbr[c, :near.size] = near
        nbr = nbr[:, :kng] if kng else np.zeros((n, 0), np.int64)
        return nbr, _ng_table(nbr)

    def _completion_tables(self, cand: np.ndarray, prize: np.ndarray, T: float, fwd: tuple[np.ndarray, np.ndarray],
                           bwd: tuple[np.ndarray, np.ndarray] | None
                           ) -> tuple[CompletionTable, CompletionTable]:
        """The labelling's completion tables (:func:`_ng_completion`, ``completion_ng`` lines remembered,
        ``completion_buckets`` time buckets), for the forward legs ``fwd`` = (trans, back) and, unless None, the
        backward ones; an empty table (no pruning) where ``completion`` is off or the buckets would be too many."""
        n = cand.size
        if not self.params.completion or n <= 1:
            return _NO_TABLE, _NO_TABLE
        # its own neighbourhood and buckets, not the relaxation's: refining the relaxation's memory would take
        # buckets from the table (relax_max_slots), and coarse buckets prune far fewer labels
        nbr, nxt = self._relax_memory(cand, self.params.completion_ng)  # the same memory both ways

        def table(trans: np.ndarray, back: np.ndarray) -> CompletionTable:
            finite = trans[np.isfinite(trans)]
            grid_b = self._relax_grid(T, float(finite.min()) if finite.size else math.inf, n,
                                      self.params.completion_ng, self.params.completion_buckets)
            if grid_b is None:
                return _NO_TABLE
            delta, nb = grid_b
            return CompletionTable(_ng_completion(trans, back, prize, delta, nb, nxt), delta, nbr)

        return table(*fwd), (_NO_TABLE if bwd is None else table(*bwd))

    def refine(self) -> bool:
        """A tighter relaxation: one more line remembered (up to ``relax_ng_max``), then buckets half as wide;
        False when already at the finest."""
        if self.relax_ng < self.params.relax_ng_max:
            self.relax_ng += 1
            return True
        if 2 * self.buckets > self.params.qroute_max_buckets:
            return False
        self.buckets *= 2
        return True

    def _symmetric(self, k: int) -> bool:
        """Backward labels are reversed forward ones: d symmetric and machine k ends where it starts."""
        return bool(self.symmetric and self.start_flat[k] == self.end_flat[k])

    def _budget(self, max_seconds: float, t_start: float) -> int:
        """Extensions allowed in what is left of ``max_seconds`` (wall clock) at the measured rate."""
        if not math.isfinite(max_seconds):
            return int(_MAX_EXT)
        left = max_seconds - (time.perf_counter() - t_start)
        return int(max(0.0, left) * self.rate)

    def _bidirectional(self, steps: Steps, prize: np.ndarray, ng: np.ndarray, *, T: float, threshold: float,
                       elementary: bool, relax: bool, cap: int, knapsack: Knapsack, mb: float, max_ext: int,
                       grid: np.ndarray, symmetric: bool, ends: tuple[int, int], max_seconds: float = math.inf,
                       t_start: float = 0.0, comp_cache: dict | None = None):
        """The labelling from both ends and the join (``mb``: the cheapest way home; ``ends``: machine k's start
        and end flat nodes); returns the outcome and the best route (None when it proves nothing)."""
        cand, via, start, trans, back, link, work = (steps.cand, steps.via, steps.start, steps.trans, steps.back,
                                                     steps.link, steps.work)
        dem, sp = steps.dem, steps.sp
        n = cand.size
        succ = np.tile(np.arange(2 * n, dtype=np.int64), (2 * n, 1))
        half = 0.5 * T
        if not symmetric:
            start_b = back + work
            trans_b = trans.T - work[:, None] + work[None, :]
            back_b0 = start - work
        # completion tables: exact labelling only (comp_cache None: none), built once per pricing call (comp_cache
        # keeps them across its re-pricing rounds); their time is taken from the labelling's work budget
        comp_f = comp_b = _NO_TABLE
        if not relax and comp_cache is not None:
            t0 = time.perf_counter()
            if "tables" not in comp_cache:
                comp_cache["tables"] = self._completion_tables(cand, prize, T, (trans, back),
                                                               None if symmetric else (trans_b, back_b0))
            comp_f, comp_b = comp_cache["tables"]
            if math.isfinite(max_seconds):
                max_ext = max(0, max_ext - int((time.perf_counter() - t0) * self.rate))
        t0 = time.perf_counter()
        home = self._way_home(back, trans)
        if symmetric:
            F = _labelling(start, trans, home, prize, ng, budget=T, half=half, create=T, thr=threshold,
                           elementary=elementary, relax_dom=relax, cap=cap, knapsack=knapsack, minback=mb, succ=succ,
                           max_ext=max_ext, table=comp_f, dem=dem, sp=sp)
            B = F
            bq = F.q ^ 1  # a reversed label's first step, in forward orientation
            n_lab, n_ext = int(F.q.size), int(F.extensions)
            overflow = bool(F.overflow)
        else:
            F = _labelling(start, trans, home, prize, ng, budget=T, half=half, create=half, thr=threshold,
                           elementary=elementary, relax_dom=relax, cap=cap, knapsack=knapsack, minback=mb, succ=succ,
                           max_ext=max_ext, table=comp_f, dem=dem, sp=sp)
            B = _labelling(start_b, trans_b, self._way_home(back_b0, trans_b), prize, ng, budget=T, half=half,
                           create=T, thr=threshold, elementary=elementary, relax_dom=relax, cap=cap,
                           knapsack=self._knapsack(start_b, trans_b, prize), minback=float(back_b0.min()), succ=succ,
                           max_ext=max(0, max_ext - int(F.extensions)), table=comp_b, dem=dem, sp=sp)
            bq = B.q
            n_lab, n_ext = int(F.q.size + B.q.size), int(F.extensions + B.extensions)
            overflow = bool(F.overflow or B.overflow)
        spent = time.perf_counter() - t0
        rate = n_ext / spent if (n_ext > 10_000 and spent > RATE_MIN_SECONDS) else None
        if rate is not None:
            self.rate = _blend_rate(self.rate, rate)
        if overflow and not relax:
            return PricingOutcome(math.inf, [], False, n_lab, n_ext, work_rate=rate), None  # incomplete: proves nothing
        back_b = start - work
        # the join's work is bounded too (what is left of max_seconds, at least half of it, at its measured
        # rate): a deadline is a wall-clock promise, and joining 10^5 x 10^5 labels can take a minute
        if math.isfinite(max_seconds):
            left = max(max_seconds - (time.perf_counter() - t_start), 0.5 * max_seconds)
            max_work = int(left * self.join_rate)
        else:
            max_work = int(_MAX_EXT)
        t1 = time.perf_counter()
        best, cf, cb, front, join_over, join_work = _join_labels(F, B, bq, link=link, back_f=back, back_b=back_b,
                                                                 budget=T, half=half, thr=threshold,
                                                                 max_cols=self.params.max_columns, grid=grid,
                                                                 max_work=max_work, sp=sp)
        spent = time.perf_counter() - t1
        if join_work > 100_000 and spent > RATE_MIN_SECONDS:
            self.join_rate = _blend_rate(self.join_rate, join_work / spent)
        if join_over and not relax:
            return PricingOutcome(math.inf, [], False, n_lab, n_ext, work_rate=rate), None  # incomplete: proves nothing
        routes = []
        best_route = None
        best_p = -math.inf
        for f, b in zip(cf, cb):
            fwd = self._path(F.q, F.parent, int(f)) if f >= 0 else []
            bwd: list[int] = []
            x = int(b)
            while x >= 0:  # a backward label's parent chain is the suffix in forward order
                bwd.append(int(bq[x]))
                x = int(B.parent[x])
            r = self._route(cand, via, fwd, bwd, ends)
            routes.append(r)
            pr = float(sum(prize[q // 2] for q in fwd + bwd))
            if pr > best_p:
                best_p, best_route = pr, r
        return (PricingOutcome(float(best), routes, not relax, n_lab, n_ext, front if grid.size else None, rate),
                best_route)

    @staticmethod
    def _path(lq: np.ndarray, lpar: np.ndarray, x: int) -> list[int]:
        out = []
        while x >= 0:
            out.append(int(lq[x]))
            x = int(lpar[x])
        out.reverse()
        return out

    @staticmethod
    def _route(cand: np.ndarray, via: np.ndarray, fwd: list[int], bwd: list[int], ends: tuple[int, int]) -> Route:
        """Steps of candidate indices -> a real route with the folded zero-prize lines served (``ends``: the
        machine's start and end flat nodes)."""
        steps = [(int(cand[q // 2]) + 1, q % 2) for q in fwd + bwd]
        out: list[tuple[int, int]] = []
        prev = ends[0]
        for p, e in steps:
            out.extend(expand(via, prev, 2 * p + e))
            out.append((p, e))
            prev = 2 * p + 1 - e
        out.extend(expand(via, prev, ends[1]))
        return tuple(out)


__all__ = ["kernels_ready", "compile_kernels", "ENTRY_POINTS", "StopTerms", "stop_terms",
           "Pricer", "PricingParams", "PricingOutcome", "zero_prize_closure", "expand", "Route", "FAST", "FULL",
           "EXACT"]
