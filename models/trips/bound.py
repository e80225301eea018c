r"""A lower bound for capacitated distance, fuel and makespan: the trip covering LP by column generation.

Every plan of a capacitated instance is a set of trips (runs of lines between the
start, refill stops and the end), each of a machine k, serving at most :math:`Q_k` of
demand. For the distance and fuel objectives a plan's value is the sum of its trips'
costs (plus the empty routes' idle, >= 0), where trip r of machine k costs
:math:`\alpha_k s(r) + \sum_{i \in r} w_{ki}` (distance: :math:`\alpha = 1, w = 0`;
fuel: :math:`\alpha_k = c^v_k / v^v_k`, :math:`w_{ki} = l_i c^w_k / v^w_k`). Relaxing each
trip's two ends to the cheapest origin and destination its machine could use (its
start or a site; its end or a site) only lowers the costs, so

.. math::

    z^* \ge \min \sum_{c, r} \mathrm{cost}_{cr} x_{cr}
    \quad\text{s.t.}\quad \sum_{c, r} a_{ir} x_{cr} = 1 \;\forall i, \qquad
    \sum_{c, r} x_{cr} \ge K = \lceil \textstyle\sum_i q_i / \max_k Q_k \rceil, \qquad x \ge 0,

over machine classes c (machines with the same capacity, weights and ends) and their
q-routes r (:mod:`models.trips.pricing`; :math:`a_{ir}` = visits of line i), is a lower
bound on the optimum: a plan's trips are a feasible 0/1 solution. Columns are added
while the pricing finds a negative reduced cost; the LP's value is a bound only when
the pricing proves none is left. Before that, with :math:`\bar c` the least reduced cost
of a class and at most L trips in any plan (each serves a line),
:math:`\sum_i \pi_i + \min_{N \in \{K, L\}} N (\min_c \bar c_c + \sigma)` is a bound
(Lagrangian, with :math:`\sigma` the trip-count row's dual: a plan serves every line exactly
once and has K..L trips; a branch on the count narrows the range, and its end points replace K
and L), so a stopped run still returns one. The line
rows are equalities: with :math:`\ge` a walk that passes a line again would "serve" it
again at no idle cost, which for the distance objective (where service costs nothing)
makes the LP worthless.

**Cuts** (:func:`separate_capacity_cuts`, after the pricing converges, up to
``cut_rounds`` rounds). For a set S of the lines' nodes (no start, end or site in it) let
:math:`a_r(S)` be the number of side changes along trip r's node sequence (origin, each
line's entrance and exit, destination). Every trip starts and ends outside S, so it changes
side an even number of times, and at least twice if it touches S; a line with one node in S
changes side while it is worked. Hence every plan meets

.. math::

    \sum_{c, r} a_r(S) x_{cr} \ge \max\Big(2 \Big\lceil \frac{q(S)}{Q_{max}} \Big\rceil,\;
    |\delta_R(S)| + (|\delta_R(S)| \bmod 2)\Big)

(:func:`cut_rhs`; q(S) the demand of the lines touching S, :math:`\delta_R(S)` the lines with one
node in S): the rounded capacity and odd-cut inequalities of Belenguer and Benavent (1998) in
terms of trips. They are robust: :math:`a_r(S)` is a sum over the trip's legs, so a cut's dual
:math:`\mu_S \ge 0` only lowers the legs' costs in the pricing (:func:`_cut_costs`), and the
Lagrangian bound adds :math:`\sum_S \mu_S \mathrm{rhs}_S`. On gdb they take the mean root gap
from 3.9 % to 0.2 % (reports/external.md).

Demands are converted to integer units per class: :math:`\delta = \min(Q_c / U_{max}, \min_i q_i)`
(or 1 when every demand and capacity is an integer no larger than :data:`MAX_UNITS`; no bound when
that makes more than :data:`MAX_UNITS_CAP` units a load),
:math:`u_i = \lfloor q_i / \delta \rfloor` and :math:`U_c = \lfloor Q_c / \delta \rfloor`
rounded so that every real trip still fits (a relaxation). A line whose demand is 0
makes the programme unbounded (a walk could repeat it), so then no bound is given.

**Real loads** (:attr:`TripBoundParams.real_load`, on by default). The units round every demand
down, so a trip up to one unit per line over :math:`Q_c` passes them; on the sprayer farms a whole
field of 502 L passed a 500 L tank and carried the LP. Once the pricing on the units converges (with
its ng-sets and cuts), the master's trips above the real capacity are fixed at 0 and the pricing
goes on with the real loads (:func:`~models.trips.pricing.price_ng` with the class's ``demand`` and
``limit``) until it converges again: the LP over the real trips. Classes whose units are their
demands (integers up to :data:`MAX_UNITS`, as in CARPLIB) skip this phase.

**The makespan** (``objective="time"``). Class c's trips cost their time :math:`t_r` (idle metres at
:math:`v^v_c`, work at :math:`v^w_c`, :func:`trip_classes` without the dominated-class rule: every class has
its own time row). Each of its :math:`m_c` machines works from :math:`r_c` and makes a stop of
:math:`\tau_c` between two trips, so a working machine's time is at least :math:`r_c + \sum (t_r + \tau_c) -
\tau_c` over its trips and an idle one's at least :math:`r_c \ge 0`. With :math:`w_c` the working machines
(at most its trips: each works at least one) every plan meets, for :math:`\tau_c \ge r_c`,

.. math::

    \sum_{r \in c} (t_r + \tau_c) x_r - (\tau_c - r_c) w_c - m_c T \le 0, \qquad
    w_c \le \sum_{r \in c} x_r, \qquad 0 \le w_c \le m_c

(for :math:`\tau_c < r_c`: :math:`w_c = 0` and the right-hand side :math:`m_c (\tau_c - r_c)`, the sum over
its machines of :math:`\text{time} \ge r_c + \ldots - \tau_c`, also for an idle one), and the master minimises
T (from ``floor``, a known bound such as the combinatorial one) over the line, count, cut and branching rows
above. Without :math:`w_c` a class with less than one trip in the LP would gain :math:`\tau_c` of time. A
trip's reduced cost is :math:`\beta_c (t_r + \tau_c) - \gamma_c -` its rows' duals (:math:`\beta_c, \gamma_c \ge
0` of the two class rows): the pricing scales the class's legs and work by :math:`\beta_c`. The Lagrangian
bound takes T at ``floor`` with its coefficient :math:`1 - s`, :math:`s = \sum_c m_c \beta_c` (for s > 1 all
multipliers scaled by 1/s) and :math:`w_c` at its cheaper end. On the sprayer farms this bound follows the
real detours to the refill site, which the makespan column generation (:mod:`models.makespan`) charges at
their least; its weak point is a class's fractional number of trips (a fraction of a stop), so
:func:`trip_branch_and_bound` splits the makespan on a class's trips (:class:`ClassRow`) first. A master at
its floor prices nothing (no trip takes T lower: the LP over every trip is at the floor too); only cuts and
the real loads can raise it, so a node that cannot beat the known bound costs one LP. A node's floor is the
combinatorial bound of its plans: :func:`models.bounds.capacity_bound` with its classes' trip ranges (each
working machine's stops + 1), infinite when no plan meets them.

**ng-routes in the master** (:attr:`TripBoundParams.drop_non_ng`, off by default: many more
rounds on gdb11). A column that is no ng-route of its class's current ng-sets (a q-route of an
overflowed labelling, or any column once the dynamic ng-sets grew) is then fixed at 0: no plan
needs it, and left in the master it keeps the LP below the ng-route LP (gdb1 without cuts:
288 -> 289).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from instances.instance import Instance
from instances.objectives import parse_objective
from instances.stopping import Deadline
from models.bounds import capacity_bound
from models.highs import configured_highs
from models.trips.pricing import (
    NO_WORK_LIMIT,
    LabellingMeter,
    PricedTrip,
    TripClass,
    grow_ng_sets,
    is_ng_route,
    ng_sets,
    price,
    price_ng,
    trip_cost,
)

#: Load units of a class's capacity (the programme's work grows with them) ...
MAX_UNITS = 200
#: ... or more, up to this many, when a line's demand is smaller than Q / MAX_UNITS (no bound beyond it).
MAX_UNITS_CAP = 2000


@dataclass(frozen=True)
class TripBoundParams:
    """Settings of :func:`trip_bound`: columns per pricing call and the largest number of rounds."""

    columns_per_round: int = 30
    max_rounds: int = 2000
    #: ng-set size of the pricing's ng-routes (0: q-routes with 2-cycle elimination, :func:`price`)
    ng: int = 8
    #: grow the ng-sets by the cycles of the LP's trips until they are elementary (or the sets are full)
    dynamic_ng: bool = True
    #: rounds of rounded capacity cut separation after the pricing converges (0: none)
    cut_rounds: int = 30
    #: most cuts added per separation round
    cuts_per_round: int = 20
    #: once the rounded units converge, price with the real demands and capacity (the units round every
    #: demand down: a trip up to a line's unit over the capacity passes them)
    real_load: bool = True
    #: fix at 0 the master's trips that are no ng-routes of the grown ng-sets: a higher LP (gdb1 without cuts
    #: 288 -> 289), but many more rounds (gdb11's root: > 70 CPU s against ~10), so off by default
    drop_non_ng: bool = False
    #: labels of the pricing's first, heuristic pass (0: none; :func:`~models.trips.pricing.price_ng`)
    heuristic_labels: int = 0


@dataclass(frozen=True)
class TripBound:
    """What :func:`trip_bound` found.

    ``bound`` is a valid lower bound (None when none was proven), ``lp`` the master's last
    value, ``converged`` whether the pricing proved no column is left, ``rounds`` and
    ``columns`` the work done.
    """

    bound: float | None
    lp: float | None
    converged: bool
    rounds: int
    columns: int
    trips: list[tuple[int, tuple[tuple[int, int], ...], float]] = field(default_factory=list)
    #: the master's last primal values, one per entry of ``trips``
    values: list[float] = field(default_factory=list)
    #: rounded capacity cuts in the master
    cuts: int = 0
    #: the cuts themselves (valid for every plan: they may seed another master)
    cut_list: list[CapacityCut] = field(default_factory=list)
    #: the ng-sets per class at the end (grown by the dynamic ng-routes; they may seed another master)
    ng_sets: list[np.ndarray] = field(default_factory=list)
    #: whether the pricing ran with the real loads at the end (:attr:`TripBoundParams.real_load`)
    real_load: bool = False


def _units(instance: Instance, k_ids: list[int]) -> tuple[np.ndarray, int] | None:
    """Integer demand units of the lines and the capacity in units for machines ``k_ids`` (one capacity)."""
    q = instance.demand[1:]
    Q = float(instance.capacity[k_ids[0]])
    if not math.isfinite(Q):
        Q = float(q.sum())
    integral = bool(np.all(q == np.round(q))) and Q == round(Q)
    if integral and Q <= MAX_UNITS:
        units = q.astype(np.int64)
        cap = int(Q)
    else:
        # a unit no larger than the smallest demand (every line >= 1 unit), at most MAX_UNITS_CAP units a load
        positive = q[q > 0]
        delta = min(Q / MAX_UNITS, float(positive.min()) if positive.size else Q)
        if Q / delta > MAX_UNITS_CAP:
            return None
        units = np.floor(q / delta + 1e-12).astype(np.int64)
        cap = int(math.floor(Q / delta + 1e-9))
    if (units <= 0).any():
        return None
    return units, cap


def trip_classes(instance: Instance, objective: str) -> list[TripClass] | None:
    """The pricing data of every machine class (None when some line has a demand of 0 units).

    A class is machines with the same capacity, weights, ends and distance profile: its legs are on
    that profile's d (:meth:`~instances.instance.Instance.machine_flat`), so with profiles each
    trip is priced on the distances its machine drives.
    """
    obj = parse_objective(objective)
    L = instance.n_lines
    sites = [2 * s for s in instance.sites] if instance.capacitated else []
    groups: dict[tuple, list[int]] = {}
    for k in range(instance.n_machines):
        if obj == "time":  # seconds: idle metres at the idle speed, work at the work speed
            alpha, wf = 1.0 / float(instance.idle_speed[k]), 1.0 / float(instance.work_speed[k])
        else:
            alpha = 1.0 if obj == "distance" else float(instance.idle_fuel[k] / instance.idle_speed[k])
            wf = 0.0 if obj == "distance" else float(instance.work_fuel[k] / instance.work_speed[k])
        key: tuple = (float(instance.capacity[k]), alpha, wf, int(instance.start_flat[k]), int(instance.end_flat[k]),
               instance.profile_of(k))
        if obj == "time":  # each machine's time is its own row: its stop time and ready time go with it
            key += (float(instance.refill_time[k]), float(instance.ready_s[k]))
        groups.setdefault(key, []).append(k)
    # a class no cheaper in idle and work than another with the same ends and profile and no less capacity
    # prices every trip higher than it: the LP never needs it (its rows count only a trip's steps). Not for the
    # makespan, where every class's time is bounded on its own row: the cheaper class cannot take every trip
    def dominated(a: tuple, b: tuple) -> bool:
        return (a != b and a[3:] == b[3:] and b[0] >= a[0] and b[1] <= a[1] and b[2] <= a[2])

    if obj != "time":
        groups = {a: ks for a, ks in groups.items() if not any(dominated(a, b) for b in groups)}
    out = []
    enter = np.arange(2, 2 * L + 2)  # step t = 2(i-1) + e enters flat node 2i + e
    leave = enter ^ 1
    for (_, alpha, wf, s, z, _p, *_), ks in groups.items():
        D = instance.machine_flat(ks[0])
        got = _units(instance, ks)
        if got is None:
            return None
        units, U = got
        Q = float(instance.capacity[ks[0]])
        q = instance.demand[1:].astype(float)
        # the units are the demands themselves (integral, see _units): no real loads needed
        exact = bool(np.all(q == np.round(q))) and Q == round(Q) and math.isfinite(Q) and Q <= MAX_UNITS
        origins = [s, *sites]
        ends = [z, *sites]
        start = alpha * D[np.ix_(origins, enter)].min(axis=0)
        back = alpha * D[np.ix_(leave, ends)].min(axis=1)
        C = alpha * D[np.ix_(leave, enter)]
        work = wf * instance.line_length[1:]
        out.append(TripClass(tuple(ks), units, U, C, start, back, work, alpha, None if exact else q,
                             Q if math.isfinite(Q) else float(instance.demand.sum())))
    return out


def _with_duals(cls: TripClass, sigma: float, cut_start: np.ndarray | None, cut_leg: np.ndarray | None,
                cut_back: np.ndarray | None) -> TripClass:
    """``cls`` with the trip-count row's dual and the capacity cuts' duals taken off its legs (reduced costs)."""
    from dataclasses import replace

    if cut_start is None or cut_leg is None or cut_back is None:
        return replace(cls, start=cls.start - sigma) if sigma else cls
    return replace(cls, start=cls.start - sigma - cut_start, C=cls.C - cut_leg, back=cls.back - cut_back)


@dataclass(frozen=True)
class CapacityCut:
    r"""A rounded capacity cut :math:`\sum_r a_r(S) x_r \ge 2 \lceil q(S) / Q_{max} \rceil` over a set S of nodes.

    ``inside[n]`` tells whether flat node n is in S (never a start, end or site), ``rhs`` the
    right-hand side; :math:`a_r(S)` counts the side changes along trip r's node sequence.
    """

    inside: np.ndarray
    rhs: float


def crossings(inside: np.ndarray, steps: tuple[tuple[int, int], ...]) -> int:
    r"""How often a trip's node sequence o, enter(p_1), exit(p_1), .., exit(p_n), z changes side of S.

    The origin o and destination z are outside S; a walk that changes side crosses the
    boundary at least once, so every real trip touching S crosses it at least twice.
    """
    seq = [False]
    for p, e in steps:
        seq += [bool(inside[2 * p + e]), bool(inside[2 * p + 1 - e])]
    seq.append(False)
    return sum(a != b for a, b in zip(seq[:-1], seq[1:]))


def cut_rhs(instance: Instance, inside: np.ndarray) -> float:
    r"""The right-hand side of the cut over node set S (``inside``, no start, end or site in it).

    Every trip starts and ends outside S, so it changes side an even number of times, at
    least twice when it touches S; a line with exactly one node in S changes side while it
    is worked. So any plan changes side at least
    :math:`\max(2 \lceil q(S) / Q_{max} \rceil, |\delta_R(S)| + (|\delta_R(S)| \bmod 2))`
    times, with q(S) the demand of the lines touching S and :math:`\delta_R(S)` the lines
    with one node in S (the capacity and the odd-cut inequalities of Belenguer and Benavent).
    """
    q_lines = instance.demand[1:]
    q_total = float(q_lines.sum())
    top = float(np.max(np.where(np.isfinite(instance.capacity), instance.capacity, q_total)))
    a, b = inside[2:2 * instance.n_lines + 2:2], inside[3:2 * instance.n_lines + 2:2]
    odd = int((a != b).sum())
    k = math.ceil(float(q_lines[a | b].sum()) / top - 1e-9) if top > 0 else 0
    return float(max(2 * k, odd + odd % 2))


def _cut_costs(cuts: list[CapacityCut], mu: np.ndarray, L: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""The cuts' duals per first leg, leg between steps and last leg (service legs folded into the next step).

    Step t enters node t + 2 and leaves node (t + 2) xor 1; with :math:`s_n = [n \in S]`,
    the first leg earns :math:`\mu (s_{in(t)} + [s_{in(t)} \ne s_{out(t)}])`, a leg t' -> t
    :math:`\mu ([s_{out(t')} \ne s_{in(t)}] + [s_{in(t)} \ne s_{out(t)}])`, the last :math:`\mu s_{out(t)}`.
    """
    S = 2 * L
    enter = np.arange(2, S + 2)
    leave = enter ^ 1
    cs, cl, cb = np.zeros(S), np.zeros((S, S)), np.zeros(S)
    for cut, m in zip(cuts, mu):
        if m <= 0:
            continue
        si, so = cut.inside[enter].astype(float), cut.inside[leave].astype(float)
        serve = np.abs(si - so)
        cs += m * (si + serve)
        cl += m * (np.abs(so[:, None] - si[None, :]) + serve[None, :])
        cb += m * so
    return cs, cl, cb


#: work per second of the ng-route labelling before any is measured: below this machine's (1.25-2.1e8 in
#: the labellings above 0.2 s on spray-f3-s2604, where single ones took 20-51 s uncapped), so the first cap
#: errs towards stopping early
DEFAULT_WORK_RATE = 3e7
#: the share of the time left one labelling may take (the round's other classes and the LP need the rest)
LABELLING_SHARE = 0.5


def work_cap(meter: LabellingMeter, deadline: Deadline) -> int:
    r"""The work one labelling may do in :data:`LABELLING_SHARE` of the time ``deadline`` has left.

    :math:`\text{cap} = \text{share} \cdot t_{left} \cdot \rho`, with :math:`\rho` the rate measured by
    ``meter`` (work per second of the labellings so far, once they took 0.05 s) or
    :data:`DEFAULT_WORK_RATE`; no cap without a time limit. A compiled labelling cannot be stopped by
    the clock: with the cap it ends as on an overflow, and the q-route pricing answers (a valid bound).
    """
    if deadline.time_limit is None:
        return NO_WORK_LIMIT
    rate = meter.work / meter.seconds if meter.seconds >= 0.05 and meter.work > 0 else DEFAULT_WORK_RATE
    return max(1, int(LABELLING_SHARE * deadline.remaining() * rate))


def _positions(instance: Instance) -> tuple[np.ndarray, np.ndarray]:
    """Clusters of the lines' flat nodes at distance 0 both ways (a graph vertex in CARP files); -1: a site's.

    Returns (cluster of each flat node, -1 for starts, ends, sites and nodes at distance 0 of them;
    the clusters' count as a 0-d array).
    """
    D = instance.flat_distance
    L = instance.n_lines
    n = D.shape[0]
    fixed = {int(v) for v in instance.start_flat} | {int(v) for v in instance.end_flat}
    fixed |= {2 * s for s in instance.sites}
    fixed |= {v ^ 1 for v in fixed}
    zero = (D == 0) & (D.T == 0)
    label = np.full(n, -2, np.int64)
    for v in fixed:
        label[v] = -1
    nodes = list(range(2, 2 * L + 2))
    for v in nodes:
        if any(zero[v, f] for f in fixed):
            label[v] = -1
    count = 0
    for v in nodes:
        if label[v] != -2:
            continue
        group = [u for u in nodes if label[u] == -2 and zero[v, u]]
        for u in group:
            label[u] = count
        count += 1
    label[label == -2] = -1
    return label, np.array(count)


def separate_capacity_cuts(instance: Instance, cols: list[tuple[int, tuple[tuple[int, int], ...], float]],
                           x: list[float], known: set[bytes], max_cuts: int = 20,
                           tol: float = 1e-4, deadline: Deadline | None = None,
                           max_size: int = 60) -> list[CapacityCut]:
    r"""Violated rounded capacity cuts at the master's solution ``x`` (greedy growth from every cluster).

    The LP's flow between node clusters (:func:`_positions`) is aggregated; from each cluster
    S grows by the neighbour that most lowers :math:`x(\delta(S)) - 2 \lceil q(S)/Q_{max} \rceil`,
    and every S with a negative value (a violated cut) is kept, the most violated first; S grows
    to at most ``max_size`` clusters, and the seeds stop at ``deadline``. ``known`` holds the sets
    already in the master (as bytes of their cluster masks) and gets the new ones.
    """
    label, count_arr = _positions(instance)
    P = int(count_arr)
    if P == 0:
        return []
    L = instance.n_lines
    q_lines = instance.demand[1:]
    q_total = float(q_lines.sum())
    top = float(np.max(np.where(np.isfinite(instance.capacity), instance.capacity, q_total)))
    if top <= 0:
        return []
    # flow between positions (index P: outside, the sites)
    W = np.zeros((P + 1, P + 1))
    for (a, b), v in _flows(label, P, cols, x).items():
        W[a, b] = W[b, a] = v
    touch = np.zeros((P, L), bool)  # cluster -> lines with a node in it
    # one end of line i in cluster v (both ends there: no side change): adding v to S flips line i's parity
    one_end = np.zeros((P, L), np.int64)
    for i in range(L):
        for node in (2 * i + 2, 2 * i + 3):
            if label[node] >= 0:
                touch[label[node], i] = True
                one_end[label[node], i] += 1
    one_end %= 2
    touch_q = touch * q_lines[None, :]
    deg = W.sum(axis=1)
    found: dict[bytes, tuple[float, np.ndarray]] = {}
    deadline = deadline or Deadline(None)
    for seed in range(P):
        if deadline.expired():
            break
        inS = np.zeros(P, bool)
        inS[seed] = True
        lines = touch[seed].copy()
        q_in = float(q_lines[lines].sum())
        odd_line = one_end[seed].astype(bool)  # the lines changing side in S = {seed}
        cut = deg[seed]
        toS = W[:P, seed].copy()
        for _ in range(min(P - 1, max_size)):
            n_odd = int(odd_line.sum())
            rhs = float(max(2 * math.ceil(q_in / top - 1e-9), n_odd + n_odd % 2))
            if cut - rhs < -tol:
                key = inS.tobytes()
                if key not in known and key not in found:
                    found[key] = (cut - rhs, inS.copy())
            cand = np.flatnonzero(~inS) if P <= 80 else np.flatnonzero(~inS & (toS > 1e-9))
            if cand.size == 0:
                break
            # every candidate's S + v at once: its new demand, parity count and cut value (cut_rhs of S + v)
            q_new = q_in + touch_q[cand] @ (~lines).astype(float)
            odd_new = n_odd + one_end[cand] @ (1 - 2 * odd_line.astype(np.int64))
            rhs_new = np.maximum(2 * np.ceil(q_new / top - 1e-9), odd_new + odd_new % 2)
            vals = cut + deg[cand] - 2 * toS[cand] - rhs_new
            best_v = int(cand[int(np.argmin(vals))])
            inS[best_v] = True
            q_in += float(q_lines[touch[best_v] & ~lines].sum())
            lines |= touch[best_v]
            odd_line ^= one_end[best_v].astype(bool)
            cut += deg[best_v] - 2 * toS[best_v]
            toS += W[:P, best_v]
    out = []
    for key, (_viol, inS) in sorted(found.items(), key=lambda kv: kv[1][0])[:max_cuts]:
        known.add(key)
        inside = np.zeros(instance.flat_distance.shape[0], bool)
        nodes = np.flatnonzero(label >= 0)
        inside[nodes] = inS[label[nodes]]
        out.append(CapacityCut(inside, cut_rhs(instance, inside)))
    return out


@dataclass(frozen=True)
class FlowRow:
    r"""A branching row :math:`lo \le \sum_r f_r(a, b) x_r \le hi`: the legs between node clusters a and b.

    ``label`` maps flat nodes to their cluster (:func:`_positions`; -1, and the trips' origins
    and destinations, are cluster ``outside``); :math:`f_r(a, b)` counts the consecutive nodes of
    trip r's sequence (origin, entrance, exit, .., destination) in clusters {a, b}. Every plan has
    integer flows, so ``hi = floor(v)`` and ``lo = ceil(v)`` split the plans at a fractional v.
    """

    label: np.ndarray
    outside: int
    a: int
    b: int
    lo: float
    hi: float


@dataclass(frozen=True)
class ClassRow:
    r"""A branching row :math:`lo \le \sum_{r \in c} x_r \le hi`: the trips of class ``cls``. Every plan has a
    whole number of them, so ``hi = floor(v)`` and ``lo = ceil(v)`` split the plans at a fractional v."""

    cls: int
    lo: float
    hi: float


BranchRow = FlowRow | ClassRow


def _row_count(row: BranchRow, c: int, steps: tuple[tuple[int, int], ...]) -> int:
    """A trip's coefficient in a branching row: its flow (:class:`FlowRow`), or 1 in its class's row."""
    return flow_count(row, steps) if isinstance(row, FlowRow) else int(row.cls == c)


def flow_count(row: FlowRow, steps: tuple[tuple[int, int], ...]) -> int:
    """:math:`f_r(a, b)` of a trip (:class:`FlowRow`)."""
    seq = [row.outside]
    for p, e in steps:
        seq += [int(row.label[2 * p + e]), int(row.label[2 * p + 1 - e])]
    seq.append(row.outside)
    seq = [row.outside if v < 0 else v for v in seq]
    pair = {row.a, row.b}
    return sum(1 for u, v in zip(seq[:-1], seq[1:]) if u != v and {u, v} == pair)


def _flow_costs(rows: list[FlowRow], nu: np.ndarray, L: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The branching rows' duals per first leg, leg between steps and last leg (as :func:`_cut_costs`)."""
    S = 2 * L
    enter = np.arange(2, S + 2)
    leave = enter ^ 1
    cs, cl, cb = np.zeros(S), np.zeros((S, S)), np.zeros(S)
    for row, m in zip(rows, nu):
        if m == 0:
            continue
        lab = np.where(row.label < 0, row.outside, row.label)
        li, lo_ = lab[enter], lab[leave]

        def match(u: np.ndarray, v: np.ndarray, a: int = row.a, b: int = row.b) -> np.ndarray:
            return (((u == a) & (v == b)) | ((u == b) & (v == a))).astype(float)

        serve = match(li, lo_)
        cs += m * (match(np.full(S, row.outside), li) + serve)
        cl += m * (match(lo_[:, None], li[None, :]) + serve[None, :])
        cb += m * match(lo_, np.full(S, row.outside))
    return cs, cl, cb


def _no_trip(cls: TripClass, nbr: np.ndarray | None, steps: tuple[tuple[int, int], ...], real: bool) -> bool:
    """Whether no plan has the trip ``steps``: it is no ng-route of the sets ``nbr``, or (``real``) it carries
    more than the class's real capacity."""
    if nbr is not None and not is_ng_route(nbr, steps):
        return True
    if real and cls.demand is not None:
        return float(sum(cls.demand[p - 1] for p, _ in steps)) > cls.limit * (1 + 1e-9)
    return False


def _drop_non_ng(h: object, B: int, cols: list[tuple[int, tuple[tuple[int, int], ...], float]],
                 x: list[float] | None, nbrs: list[np.ndarray], dropped: set[int], classes: list[TripClass],
                 real: bool) -> bool:
    """Fix at 0 the master's columns that no plan has (:func:`_no_trip`; no ng-route of the sets ``nbrs``,
    or above the real capacity when ``real``).

    With ``x`` only when one of them is used there; returns whether a used one was fixed (the LP changes).
    ``dropped`` holds the columns fixed so far (and gets the new ones).
    """
    bad = [j for j, (c, steps, _) in enumerate(cols)
           if j not in dropped and _no_trip(classes[c], nbrs[c] if nbrs else None, steps, real)]
    if x is not None and not any(x[j] > 1e-9 for j in bad):
        return False
    for j in bad:
        h.changeColBounds(B + j, 0.0, 0.0)  # type: ignore[attr-defined]
        dropped.add(j)
    return any(x[j] > 1e-9 for j in bad) if x is not None else bool(bad)


def trip_bound(instance: Instance, objective: str, deadline: Deadline | None = None,
               params: TripBoundParams = TripBoundParams(),
               start_trips: list[tuple[int, tuple[tuple[int, int], ...]]] | None = None,
               start_cuts: list[CapacityCut] | None = None,
               branch: list[BranchRow] | None = None, start_ng: list[np.ndarray] | None = None,
               start_real: bool = False, trip_count: tuple[float, float] | None = None,
               floor: float = 0.0, prune: float | None = None) -> TripBound:
    r"""The trip LP bound of a capacitated instance for ``distance``, ``fuel`` or ``time`` (module docstring).

    ``start_trips`` (class index, steps) seed the master (e.g. a heuristic plan's trips);
    single-line trips always do. ``start_cuts`` enter the master from the start (valid for every
    plan), ``branch`` restricts it to the plans meeting those rows (a node of
    :func:`trip_branch_and_bound`), ``start_ng`` gives the ng-sets per class (another master's
    :attr:`TripBound.ng_sets`). With :attr:`TripBoundParams.drop_non_ng` a master's trip that is no
    ng-route (a seed, or a column after its class's sets grew) is fixed at 0, as no plan needs it.
    With :attr:`TripBoundParams.real_load` the pricing first runs on the rounded units and, once they
    converge, on the real loads (``start_real``: from the start), the master's trips above the real
    capacity then fixed at 0. ``trip_count`` (lo, hi) restricts the number of trips to
    :math:`lo \le N \le hi` (a node of the branching on it; every plan has an integer N).
    Stops at ``deadline`` with the Lagrangian bound, and as soon as that bound reaches ``prune`` (a node of
    :func:`trip_branch_and_bound` whose bound reaches a plan's value: it is pruned, whatever the LP's
    value). For the makespan (``time``) ``floor`` is a known lower bound of it (e.g.
    :func:`models.bounds.lower_bound`), the least T of the master.
    """
    import highspy

    obj = parse_objective(objective)
    makespan = obj == "time"
    deadline = deadline or Deadline(None)
    classes = trip_classes(instance, obj)
    L = instance.n_lines
    if classes is None:
        return TripBound(None, None, False, 0, 0)
    nbrs = [ng_sets(cls.C, L, params.ng) for cls in classes] if params.ng > 0 else []
    if start_ng is not None and len(start_ng) == len(nbrs):
        nbrs = list(start_ng)
    h, _ = configured_highs(False, 1, 0, None, None)
    inf = highspy.kHighsInf
    e = np.array([], np.int32)
    h.addRows(L, np.ones(L), np.ones(L), 0, e, e, np.array([]))  # each line served exactly once
    # every trip carries at most the largest capacity: at least K = ceil(total demand / Q_max) trips
    q_total = float(instance.demand.sum())
    top = float(np.max(np.where(np.isfinite(instance.capacity), instance.capacity, q_total)))
    K = max(1, math.ceil(q_total / top * (1 - 1e-12))) if top > 0 else 1
    # N in [n_lo, n_hi] in every plan considered: K..L trips, within a count branch's range
    n_lo = float(max(K, math.ceil(trip_count[0] - 1e-9))) if trip_count else float(K)
    n_hi = float(min(L, math.floor(trip_count[1] + 1e-9))) if trip_count and math.isfinite(trip_count[1]) else None
    if n_hi is not None and n_hi < n_lo:
        return TripBound(math.inf, math.inf, True, 0, 0)  # no plan has so many (or so few) trips
    h.addRows(1, np.array([n_lo]), np.array([inf if n_hi is None else n_hi]), 0, e, e, np.array([]))
    cols: list[tuple[int, tuple[tuple[int, int], ...], float]] = []
    keys: set[tuple[int, tuple[tuple[int, int], ...]]] = set()
    cuts: list[CapacityCut] = []
    known_cuts: set[bytes] = set()
    rows = list(branch or [])
    for row in rows:
        h.addRows(1, np.array([row.lo]), np.array([row.hi if math.isfinite(row.hi) else inf]), 0, e, e,
                  np.array([]))
    B = len(rows)
    P = len(classes) if makespan else 0
    # the makespan (module docstring): per class c a time row sum_r (t_r + tau_c) x_r - (tau_c - r_c) w_c - m_c T
    # <= rhs_c and a working row w_c <= sum_r x_r, w_c in [0, m_c] its working machines (rhs_c = 0); where
    # tau_c < r_c, w_c = 0 and rhs_c = m_c (tau_c - r_c)
    tau = np.array([float(instance.refill_time[cls.machines[0]]) for cls in classes]) if makespan else np.zeros(0)
    ready = np.array([float(instance.ready_s[cls.machines[0]]) for cls in classes]) if makespan else np.zeros(0)
    size = np.array([float(len(cls.machines)) for cls in classes]) if makespan else np.zeros(0)
    w_max = np.where(tau >= ready, size, 0.0)
    rhs = np.where(tau >= ready, 0.0, size * (tau - ready))
    if makespan:
        h.addRows(P, np.full(P, -inf), rhs, 0, e, e, np.array([]))
        h.addRows(P, np.full(P, -inf), np.zeros(P), 0, e, e, np.array([]))
    first_cut = L + 1 + B + 2 * P  # the cuts' rows come last
    n_art = B + (n_hi is not None) + (1 + P) * makespan  # the artificial columns, T and w: first in the master
    if B or n_hi is not None:
        # an artificial column per branching row (cost big_m): the master stays feasible, and relaxed
        big_m = 10.0 * (1.0 + sum(max(trip_cost(cls, ((i + 1, 0),)), trip_cost(cls, ((i + 1, 1),)))
                                  for cls in classes for i in range(L)))
        for n, row in enumerate(rows):
            h.addCol(big_m, 0.0, inf, 1, np.array([L + 1 + n], np.int32), np.array([1.0 if row.lo > 0 else -1.0]))
        if n_hi is not None:  # the start's single-line trips exceed n_hi: relaxed the same way
            h.addCol(big_m, 0.0, inf, 1, np.array([L], np.int32), np.array([-1.0]))
    if makespan:  # T, the objective, and each class's working machines w_c
        h.addCol(1.0, max(0.0, floor), inf, P, np.arange(L + 1 + B, L + 1 + B + P, dtype=np.int32), -size)
        for c in range(P):
            h.addCol(0.0, 0.0, float(w_max[c]), 2, np.array([L + 1 + B + c, L + 1 + B + P + c], np.int32),
                     np.array([-(tau[c] - ready[c]), 1.0]))
    for cut in start_cuts or []:
        h.addRows(1, np.array([cut.rhs]), np.array([inf]), 0, e, e, np.array([]))
        cuts.append(cut)
        known_cuts.add(cut.inside.tobytes())

    def add(c: int, steps: tuple[tuple[int, int], ...], cost: float) -> bool:
        if (c, steps) in keys:
            return False
        keys.add((c, steps))
        counts: dict[int, float] = {}
        for p, _ in steps:
            counts[p - 1] = counts.get(p - 1, 0) + 1
        counts[L] = 1  # the trip-count row
        for n, row in enumerate(rows):
            f = _row_count(row, c, steps)
            if f:
                counts[L + 1 + n] = float(f)
        if makespan:
            counts[L + 1 + B + c] = cost + float(tau[c])
            counts[L + 1 + B + P + c] = -1.0
        for n, cut in enumerate(cuts):
            a = crossings(cut.inside, steps)
            if a:
                counts[first_cut + n] = float(a)
        h.addCol(0.0 if makespan else cost, 0.0, inf, len(counts), np.array(list(counts), np.int32),
                 np.array([float(v) for v in counts.values()]))
        cols.append((c, steps, cost))
        return True

    for c, cls in enumerate(classes):
        for i in range(L):
            if cls.units[i] <= cls.capacity and (cls.demand is None or cls.demand[i] <= cls.limit * (1 + 1e-9)):
                for ent in (0, 1):
                    add(c, ((i + 1, ent),), trip_cost(cls, ((i + 1, ent),)))
    for c, steps in start_trips or []:
        if sum(int(classes[c].units[p - 1]) for p, _ in steps) <= classes[c].capacity:
            add(c, steps, trip_cost(classes[c], steps))
    dropped: set[int] = set()
    meter = LabellingMeter()
    real = bool(params.real_load and start_real)
    ng_drop = nbrs if params.drop_non_ng else []  # the ng-sets the master's trips are checked against
    best_bound: float | None = None
    z = None
    cut_rounds = 0
    rounds = 0
    converged = False
    while rounds < params.max_rounds:
        rounds += 1
        h.run()
        z = float(h.getInfo().objective_function_value)
        duals = np.asarray(h.getSolution().row_dual, dtype=float)
        # the count row's dual: >= 0 for a lower limit alone, of either sign with an upper one
        pi, sigma = duals[:L], float(duals[L]) if n_hi is not None else max(float(duals[L]), 0.0)
        nu = duals[L + 1:L + 1 + B]
        beta = np.maximum(-duals[L + 1 + B:L + 1 + B + P], 0.0)  # the time rows' (<=) duals, >= 0
        gamma = np.maximum(-duals[L + 1 + B + P:first_cut], 0.0)  # the working rows' (<=) duals, >= 0
        mu = np.maximum(duals[first_cut:], 0.0)
        legs = _cut_costs(cuts, mu, L) if cuts else (None, None, None)
        flows = [(row, v) for row, v in zip(rows, nu) if isinstance(row, FlowRow)]
        if flows:
            fs, fl, fb = _flow_costs([r for r, _ in flows], np.array([v for _, v in flows]), L)
            legs = (fs, fl, fb) if legs[0] is None else (legs[0] + fs, legs[1] + fl, legs[2] + fb)
        # a class row's dual is a constant of each of its class's trips, as the count row's (and the working row's)
        per_class = gamma.copy() if makespan else np.zeros(len(classes))
        for row, v in zip(rows, nu):
            if isinstance(row, ClassRow):
                per_class[row.cls] += float(v)
        # the makespan's master at its floor (a known bound): no trip takes T lower, so the LP over every trip is
        # at the floor too; the pricing is skipped, and only cuts (or the real loads) can raise it
        at_floor = makespan and floor > 0 and z <= floor + 1e-9 * max(1.0, floor)
        if at_floor:
            best_bound = floor if best_bound is None else max(best_bound, floor)
        else:
            rc_min = 0.0
            new: list[tuple[int, PricedTrip]] = []
            stopped = False
            for c, cls in enumerate(classes):
                if deadline.expired():
                    stopped = True
                    break
                base = cls if real else replace(cls, demand=None)
                if makespan:  # a trip's reduced cost: beta_c (t_r + tau_c) - its rows' duals
                    base = replace(base, C=beta[c] * base.C, start=beta[c] * (base.start + tau[c]),
                                   back=beta[c] * base.back, work=beta[c] * base.work)
                priced = _with_duals(base, sigma + per_class[c], *legs)
                if params.ng > 0:
                    rc, trips = price_ng(priced, pi, params.columns_per_round, params.ng, nbr=nbrs[c],
                                         heuristic_labels=params.heuristic_labels if real else 0,
                                         max_work=work_cap(meter, deadline), meter=meter)
                else:
                    rc, trips = price(priced, pi, params.columns_per_round)
                rc_min = min(rc_min, rc)
                new += [(c, t) for t in trips]
            if stopped:
                break  # the deadline passed inside the pricing: the last complete round's bound stands
            # a plan of N trips, n_lo <= N <= n_hi (K..L), meeting every cut, costs
            # >= sum(pi) + mu.rhs + N (rc_min + sigma)
            lagrange = float(pi.sum()) + sum(float(m) * cut.rhs for m, cut in zip(mu, cuts))
            lagrange += sum(float(v) * (row.lo if v > 0 else row.hi) for v, row in zip(nu, rows) if v != 0)
            lagrange += min(n_lo * (rc_min + sigma), (L if n_hi is None else n_hi) * (rc_min + sigma))
            if makespan:
                # T's coefficient 1 - s (s = sum_c m_c beta_c, 1 at the optimum) at T = floor, and w_c at its
                # cheaper end; for s > 1 every multiplier scaled by 1 / s (the terms but T's are linear in them)
                s_beta = float(size @ beta)
                spare = np.minimum(0.0, gamma - beta * (tau - ready))  # w_c's coefficient, at w_c = w_max or 0
                core = lagrange - float(beta @ rhs) + float((w_max * spare).sum())
                lagrange = core + (1.0 - s_beta) * max(0.0, floor) if s_beta <= 1.0 else core / s_beta
            best_bound = lagrange if best_bound is None else max(best_bound, lagrange)
            if prune is not None and best_bound >= prune:
                break  # the node is pruned on this bound: its LP's value would change nothing
            if new:
                added = [add(c, t.steps, trip_cost(classes[c], t.steps)) for c, t in new]
                if any(added):
                    continue
                break  # only known q-routes (the labelling overflowed) price out: the Lagrangian bound stands
        x = [float(v) for v in h.getSolution().col_value][n_art:]
        if params.real_load and not real and any(cls.demand is not None for cls in classes) and not deadline.expired():
            real = True  # the rounded units converged: on with the real loads
            _drop_non_ng(h, n_art, cols, None, ng_drop, dropped, classes, real)
            continue
        if (ng_drop or real) and _drop_non_ng(h, n_art, cols, x, ng_drop, dropped, classes, real):
            continue  # the LP used trips no plan has (q-routes of an overflowed labelling): without them
        # no trip prices out: the LP over these cuts is solved
        converged = True
        if params.ng > 0 and params.dynamic_ng and not deadline.expired() and not at_floor:
            # a used trip that visits a line twice: remember that line along the cycle, and price again
            grown = False
            for c in range(len(classes)):
                cycles = []
                for (cc, steps, _), v in zip(cols, x):
                    if cc != c or v <= 1e-9:
                        continue
                    seq = [p - 1 for p, _ in steps]
                    last: dict[int, int] = {}
                    for k, line in enumerate(seq):
                        if line in last:
                            cycles.append(seq[last[line]:k + 1])
                        last[line] = k
                got = grow_ng_sets(nbrs[c], cycles) if cycles else None
                if got is not None:
                    nbrs[c] = got
                    grown = True
            if grown:
                if params.drop_non_ng:
                    _drop_non_ng(h, n_art, cols, None, nbrs, dropped, classes, real)  # the trips no plan has leave
                converged = False
                continue
        if cut_rounds >= params.cut_rounds or deadline.expired():
            break
        found = separate_capacity_cuts(instance, cols, x, known_cuts, params.cuts_per_round, deadline=deadline)
        if not found:
            break
        cut_rounds += 1
        converged = False
        for cut in found:
            idx = [j for j, (_, steps, _) in enumerate(cols) if crossings(cut.inside, steps)]
            vals = [float(crossings(cut.inside, cols[j][1])) for j in idx]
            idx = [n_art + j for j in idx]  # the artificial columns come first
            h.addRow(cut.rhs, inf, len(idx), np.array(idx, np.int32), np.array(vals))
            cuts.append(cut)
    x = [float(v) for v in h.getSolution().col_value][n_art:]  # the artificial columns come first
    return TripBound(best_bound, z, converged, rounds, len(cols), cols, x, len(cuts), cuts, nbrs, real)


@dataclass(frozen=True)
class TripBranch:
    """What :func:`trip_branch_and_bound` found: ``bound`` (valid), the ``root`` bound, ``nodes`` solved,
    ``open`` nodes left, and whether the bound reached ``upper`` (``proven``)."""

    bound: float | None
    root: float | None
    nodes: int
    open: int
    proven: bool
    #: nodes split on the number of trips, on a field's crossings, and on a cluster or node flow
    count_splits: int = 0
    field_splits: int = 0
    flow_splits: int = 0
    #: nodes split on one class's number of trips (the makespan)
    class_splits: int = 0


def _parity_labels(instance: Instance) -> list[np.ndarray]:
    """Node sets to split on by parity, as labels (1 inside, -1 elsewhere: outside = 0): per field of two or
    more lines its lines' nodes, and each of its two ends (the lines' first nodes, their second nodes)."""
    if instance.line_field is None:
        return []
    L = instance.n_lines
    fields = np.asarray(instance.line_field)[1:]  # depot first
    n = int(instance.flat_distance.shape[0])
    out = []
    for f in np.unique(fields):
        lines = np.flatnonzero(fields == f) + 1
        if len(lines) < 2:
            continue
        sets = [np.concatenate([2 * lines, 2 * lines + 1])] if len(lines) < L else []  # the whole field
        for nodes in [*sets, 2 * lines, 2 * lines + 1]:  # then each end
            label = np.full(n, -1, np.int64)
            label[nodes] = 1
            out.append(label)
    return out


def _flows(label: np.ndarray, P: int, cols: list[tuple[int, tuple[tuple[int, int], ...], float]],
           x: list[float]) -> dict[tuple[int, int], float]:
    """The master's flow on every cluster pair (a < b; P is the origins' and destinations' cluster)."""
    out: dict[tuple[int, int], float] = {}
    for (_, steps, _), v in zip(cols, x):
        if v <= 1e-9:
            continue
        seq = [P]
        for p, e in steps:
            seq += [int(label[2 * p + e]), int(label[2 * p + 1 - e])]
        seq.append(P)
        seq = [P if u < 0 else u for u in seq]
        for u, w in zip(seq[:-1], seq[1:]):
            if u != w:
                key = (min(u, w), max(u, w))
                out[key] = out.get(key, 0.0) + v
    return out


def trip_branch_and_bound(instance: Instance, objective: str, deadline: Deadline | None = None,
                          upper: float | None = None, integral: bool = False,
                          params: TripBoundParams = TripBoundParams(), max_nodes: int = 100_000,
                          aggregate_branching: bool = True, floor: float = 0.0) -> TripBranch:
    r"""Branch and price on the trip LP: a lower bound at least the root's, up to the optimum of the trip model.

    Best-first over nodes; a node is the trip LP (:func:`trip_bound`, with the cuts found so far:
    they hold for every plan) restricted by :class:`FlowRow` rows and a range of the number of
    trips. With ``aggregate_branching``, at a node whose LP uses a fractional number of trips n the
    plans split into :math:`N \le \lfloor n \rfloor` and :math:`N \ge \lceil n \rceil` (for the makespan,
    before that, on the fractional trips of one class: :class:`ClassRow`, the one nearest to 1/2); else, at a
    node set S (per field of ``line_field``: its lines' nodes, and the nodes at each of its ends) whose
    crossings :math:`c = \sum_r a_r(S) x_r` (side changes in and out of S, :func:`crossings`) are no
    even integer (the one nearest to an odd one), into :math:`c \le 2\lfloor c/2 \rfloor`
    and :math:`c \ge 2\lfloor c/2 \rfloor + 2`: every trip starts and ends outside S, so
    every plan's c is even. Else, at a fractional flow v on a cluster pair (the one nearest to 1/2), the
    plans split into :math:`f \le \lfloor v \rfloor` and :math:`f \ge \lceil v \rceil`; when every cluster flow is
    integral, on a pair of single nodes (a line's exit and another's entrance). A node is pruned when its
    bound reaches ``upper`` (a plan's value; with ``integral`` costs, its bound rounded up does);
    a node without a fractional flow is not split and keeps its bound. The returned bound is the
    least bound over the leaves and the open nodes (each valid for its part of the plans), so it
    is valid whatever ``upper`` is; ``proven`` says it reached ``upper``. ``floor`` goes to every node's
    :func:`trip_bound` (the makespan's known bound).
    """
    import heapq

    deadline = deadline or Deadline(None)

    # the least bound that prunes a node (its LP stops there: its value changes nothing): upper to a relative
    # 1e-9; with integral costs any bound that rounds up (after 1e-6) to it
    prune = None
    if upper is not None:
        top = upper - 1e-9 * max(1.0, abs(upper))
        prune = math.nextafter(math.ceil(top) - 1 + 1e-6, math.inf) if integral else top

    def done(b: float) -> bool:
        return prune is not None and b >= prune
    root = trip_bound(instance, objective, deadline, params, floor=floor, prune=prune)
    if root.bound is None or not root.converged:
        return TripBranch(root.bound, root.bound, 1, 0, root.bound is not None and done(root.bound))
    label, clusters = _positions(instance)
    P = int(clusters)
    n_nodes = int(instance.flat_distance.shape[0])
    node_label = np.where(label < 0, -1, np.arange(n_nodes))

    cuts = list(root.cut_list)
    field_labels = _parity_labels(instance) if aggregate_branching else []
    makespan = parse_objective(objective) == "time"
    groups = [cls.machines for cls in trip_classes(instance, objective) or []] if makespan else []

    def node_floor(rows: list[BranchRow]) -> float:
        """The makespan node's floor: the combinatorial bound of the plans with its classes' trips (a class's
        rows met together), never below ``floor``."""
        ranges: dict[int, tuple[float, float]] = {}
        for row in rows:
            if isinstance(row, ClassRow):
                lo, hi = ranges.get(row.cls, (0.0, math.inf))
                ranges[row.cls] = (max(lo, row.lo), min(hi, row.hi))
        if not ranges:
            return floor
        got = capacity_bound(instance, "time", [(groups[c], lo, hi) for c, (lo, hi) in ranges.items()])
        return max(floor, got)

    closed: list[float] = []  # bounds of pruned and unsplittable leaves
    everything = (0.0, math.inf)  # the trip-count range of the root
    heap: list[tuple[float, int, list[BranchRow], tuple[float, float], TripBound]] = [(root.bound, 0, [], everything,
                                                                                      root)]
    nodes, tick = 1, 1
    splits = {"count": 0, "class": 0, "field": 0, "flow": 0}
    while heap and nodes < max_nodes and not deadline.expired():
        b, _, rows, count, lp = heapq.heappop(heap)
        if done(b):
            closed.append(b)
            continue
        # the number of trips first (one row, as the vehicles in CVRP branch-and-price), the fields, then the flows;
        # for the makespan each class's trips before all (their sum is then whole too): with tau_c per trip on
        # its time row, a fractional count pays a fraction of a stop
        n = float(sum(lp.values))
        branches: list[tuple[list[BranchRow], tuple[float, float]]] = []
        if makespan:
            per: dict[int, float] = {}
            for (cc, _, _), v in zip(lp.trips, lp.values):
                per[cc] = per.get(cc, 0.0) + v
            split = [(abs(v - math.floor(v) - 0.5), cc, v) for cc, v in per.items()
                     if 1e-6 < v - math.floor(v) < 1 - 1e-6]
            if split:
                _, cc, v = min(split)
                branches = [([*rows, ClassRow(cc, 0.0, float(math.floor(v)))], count),
                            ([*rows, ClassRow(cc, float(math.ceil(v)), math.inf)], count)]
                splits["class"] += 1
        if not branches and aggregate_branching and 1e-6 < n - math.floor(n) < 1 - 1e-6:
            branches = [(rows, (count[0], float(math.floor(n)))), (rows, (float(math.ceil(n)), count[1]))]
            splits["count"] += 1
        if not branches and field_labels:
            # a field's crossings: even in every trip (it starts and ends outside), so the split at a value
            # that is no even integer leaves out the LP's point on both sides, odd integers included
            odd = []
            for lab in field_labels:
                v = _flows(lab, 0, lp.trips, lp.values).get((0, 1), 0.0)
                r = v - 2.0 * math.floor(v / 2.0 + 1e-9)  # in [0, 2): 0 means even
                if 1e-6 < r < 2.0 - 1e-6:
                    odd.append((abs(r - 1.0), lab, v))
            if odd:
                _, lab, v = min(odd, key=lambda t: t[0])
                low = 2.0 * math.floor(v / 2.0 + 1e-9)
                branches = [([*rows, FlowRow(lab, 0, 0, 1, 0.0, low)], count),
                            ([*rows, FlowRow(lab, 0, 0, 1, low + 2.0, math.inf)], count)]
                splits["field"] += 1
        if not branches:
            for lab, out in ((label, P), (node_label, n_nodes)):  # clusters first, then single nodes
                flows = _flows(lab, out, lp.trips, lp.values)
                frac = {k: v for k, v in flows.items() if 1e-6 < v - math.floor(v) < 1 - 1e-6}
                if frac:
                    break
            if frac:
                (a, c), v = min(frac.items(), key=lambda kv: abs(kv[1] - math.floor(kv[1]) - 0.5))
                branches = [([*rows, FlowRow(lab, out, a, c, 0.0, float(math.floor(v)))], count),
                            ([*rows, FlowRow(lab, out, a, c, float(math.ceil(v)), math.inf)], count)]
                splits["flow"] += 1
        if not branches:
            closed.append(b)
            continue
        for child_rows, child_count in branches:
            if deadline.expired():
                heapq.heappush(heap, (b, tick, rows, count, lp))  # unsolved: the parent's bound stands for it
                tick += 1
                continue
            child_floor = node_floor(child_rows) if makespan else floor
            if math.isinf(child_floor) or done(child_floor):
                closed.append(child_floor)  # no plan has those trips, or none of them beats upper
                nodes += 1
                continue
            got = trip_bound(instance, objective, deadline, replace(params, cut_rounds=min(params.cut_rounds, 5)),
                             start_trips=[(cc, steps) for cc, steps, _ in lp.trips], start_cuts=cuts,
                             branch=child_rows, start_ng=lp.ng_sets or None, start_real=lp.real_load,
                             trip_count=None if child_count == everything else child_count, floor=child_floor,
                             prune=prune)
            nodes += 1
            b_child = max(b, child_floor) if makespan else b  # the parent's bound and the child's floor hold
            # the child's bound holds converged or not (a stopped LP's is its Lagrangian bound)
            nb = b_child if got.bound is None else max(b_child, got.bound)
            if got.converged:
                for cut in got.cut_list[len(cuts):]:
                    cuts.append(cut)
            if done(nb) or math.isinf(nb):
                closed.append(nb)  # pruned, or no plan has that many trips
            elif not got.converged:
                heapq.heappush(heap, (nb, tick, child_rows, child_count, lp))  # stopped: the parent's LP
            else:
                heapq.heappush(heap, (nb, tick, child_rows, child_count, got))
            tick += 1
    bounds = closed + [h[0] for h in heap]
    bound = min(bounds) if bounds else root.bound
    return TripBranch(bound, root.bound, nodes, len(heap), upper is not None and done(bound),
                      splits["count"], splits["field"], splits["flow"], splits["class"])


__all__ = ["TripBound", "TripBoundParams", "trip_bound", "trip_classes", "MAX_UNITS", "CapacityCut", "FlowRow",
           "TripBranch", "trip_branch_and_bound", "cut_rhs", "crossings", "separate_capacity_cuts"]
