r"""A lower bound for capacitated distance and fuel: the trip covering LP by column generation.

Every plan of a capacitated instance is a set of trips (runs of lines between the
start, refill stops and the end), each of a machine k, serving at most :math:`Q_k` of
demand. For the distance and fuel objectives a plan's value is the sum of its trips'
costs (plus the empty routes' idle, >= 0), where trip r of machine k costs
:math:`\alpha_k s(r) + \sum_{i \in r} w_{ki}` (distance: :math:`\alpha = 1, w = 0`;
fuel: :math:`\alpha_k = c^v_k / v^v_k`, :math:`w_{ki} = l_i c^w_k / v^w_k`). Relaxing each
trip's two ends to the cheapest origin and destination its machine could use (its
start or a site; its end or a site) only lowers the costs, so

.. math::

    z^* = \min \sum_{c, r} \mathrm{cost}_{cr} x_{cr}
    \quad\text{s.t.}\quad \sum_{c, r} a_{ir} x_{cr} = 1 \;\forall i, \qquad
    \sum_{c, r} x_{cr} \ge K = \lceil \textstyle\sum_i q_i / \max_k Q_k \rceil, \qquad x \ge 0,

over machine classes c (machines with the same capacity, weights and ends) and their
q-routes r (:mod:`models.trips.pricing`; :math:`a_{ir}` = visits of line i), is a lower
bound on the optimum: a plan's trips are a feasible 0/1 solution. Columns are added
while the pricing finds a negative reduced cost; the LP's value is a bound only when
the pricing proves none is left. Before that, with :math:`\bar c` the least reduced cost
of a class and at most L trips in any plan (each serves a line),
:math:`\sum_i \pi_i + \min_{N \in \{K, L\}} N (\min_c \bar c_c + \sigma)` is a bound
(Lagrangian, with :math:`\sigma \ge 0` the trip-count row's dual: a plan serves every
line exactly once and has K..L trips), so a stopped run still returns one. The line
rows are equalities: with :math:`\ge` a walk that passes a line again would "serve" it
again at no idle cost, which for the distance objective (where service costs nothing)
makes the LP worthless.

Demands are converted to integer units per class: :math:`\delta = \min(Q_c / U_{max}, \min_i q_i)`
(or 1 when every demand and capacity is an integer no larger than :data:`MAX_UNITS`; no bound when
that makes more than :data:`MAX_UNITS_CAP` units a load),
:math:`u_i = \lfloor q_i / \delta \rfloor` and :math:`U_c = \lfloor Q_c / \delta \rfloor`
rounded so that every real trip still fits (a relaxation). A line whose demand is 0
makes the programme unbounded (a walk could repeat it), so then no bound is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from instances.instance import Instance
from instances.objectives import parse_objective
from instances.stopping import Deadline
from models.highs import configured_highs
from models.trips.pricing import PricedTrip, TripClass, price, price_ng, trip_cost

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
    """The pricing data of every machine class (None when some line has a demand of 0 units)."""
    obj = parse_objective(objective)
    D = instance.flat_distance
    L = instance.n_lines
    sites = [2 * s for s in instance.sites] if instance.capacitated else []
    groups: dict[tuple, list[int]] = {}
    for k in range(instance.n_machines):
        alpha = 1.0 if obj == "distance" else float(instance.idle_fuel[k] / instance.idle_speed[k])
        wf = 0.0 if obj == "distance" else float(instance.work_fuel[k] / instance.work_speed[k])
        key = (float(instance.capacity[k]), alpha, wf, int(instance.start_flat[k]), int(instance.end_flat[k]))
        groups.setdefault(key, []).append(k)
    out = []
    enter = np.arange(2, 2 * L + 2)  # step t = 2(i-1) + e enters flat node 2i + e
    leave = enter ^ 1
    for (_, alpha, wf, s, z), ks in groups.items():
        got = _units(instance, ks)
        if got is None:
            return None
        units, U = got
        origins = [s, *sites]
        ends = [z, *sites]
        start = alpha * D[np.ix_(origins, enter)].min(axis=0)
        back = alpha * D[np.ix_(leave, ends)].min(axis=1)
        C = alpha * D[np.ix_(leave, enter)]
        work = wf * instance.line_length[1:]
        out.append(TripClass(tuple(ks), units, U, C, start, back, work, alpha))
    return out


def _with_sigma(cls: TripClass, sigma: float) -> TripClass:
    """``cls`` with the trip-count row's dual taken off every trip's first leg (reduced costs)."""
    from dataclasses import replace

    return replace(cls, start=cls.start - sigma) if sigma else cls


def trip_bound(instance: Instance, objective: str, deadline: Deadline | None = None,
               params: TripBoundParams = TripBoundParams(),
               start_trips: list[tuple[int, tuple[tuple[int, int], ...]]] | None = None) -> TripBound:
    """The trip LP bound of a capacitated instance for ``distance`` or ``fuel`` (module docstring).

    ``start_trips`` (class index, steps) seed the master (e.g. a heuristic plan's trips);
    single-line trips always do. Stops at ``deadline`` with the Lagrangian bound.
    """
    import highspy

    obj = parse_objective(objective)
    if obj == "time":
        raise ValueError("trip_bound: the trip LP bounds distance and fuel, not the makespan")
    deadline = deadline or Deadline(None)
    classes = trip_classes(instance, obj)
    L = instance.n_lines
    if classes is None:
        return TripBound(None, None, False, 0, 0)
    h, _ = configured_highs(False, 1, 0, None, None)
    inf = highspy.kHighsInf
    e = np.array([], np.int32)
    h.addRows(L, np.ones(L), np.ones(L), 0, e, e, np.array([]))  # each line served exactly once
    # every trip carries at most the largest capacity: at least K = ceil(total demand / Q_max) trips
    q_total = float(instance.demand.sum())
    top = float(np.max(np.where(np.isfinite(instance.capacity), instance.capacity, q_total)))
    K = max(1, math.ceil(q_total / top * (1 - 1e-12))) if top > 0 else 1
    h.addRows(1, np.array([float(K)]), np.array([inf]), 0, e, e, np.array([]))
    cols: list[tuple[int, tuple[tuple[int, int], ...], float]] = []
    keys: set[tuple[int, tuple[tuple[int, int], ...]]] = set()

    def add(c: int, steps: tuple[tuple[int, int], ...], cost: float) -> None:
        if (c, steps) in keys:
            return
        keys.add((c, steps))
        counts: dict[int, int] = {}
        for p, _ in steps:
            counts[p - 1] = counts.get(p - 1, 0) + 1
        counts[L] = 1  # the trip-count row
        h.addCol(cost, 0.0, inf, len(counts), np.array(list(counts), np.int32),
                 np.array([float(v) for v in counts.values()]))
        cols.append((c, steps, cost))

    for c, cls in enumerate(classes):
        for i in range(L):
            if cls.units[i] <= cls.capacity:
                for ent in (0, 1):
                    add(c, ((i + 1, ent),), trip_cost(cls, ((i + 1, ent),)))
    for c, steps in start_trips or []:
        if sum(int(classes[c].units[p - 1]) for p, _ in steps) <= classes[c].capacity:
            add(c, steps, trip_cost(classes[c], steps))
    best_bound: float | None = None
    z = None
    for rounds in range(1, params.max_rounds + 1):
        h.run()
        z = float(h.getInfo().objective_function_value)
        duals = np.asarray(h.getSolution().row_dual, dtype=float)
        pi, sigma = duals[:L], max(float(duals[L]), 0.0)
        rc_min = 0.0
        new: list[tuple[int, PricedTrip]] = []
        for c, cls in enumerate(classes):
            if deadline.expired():
                break
            if params.ng > 0:
                rc, trips = price_ng(_with_sigma(cls, sigma), pi, params.columns_per_round, params.ng)
            else:
                rc, trips = price(_with_sigma(cls, sigma), pi, params.columns_per_round)
            rc_min = min(rc_min, rc)
            new += [(c, t) for t in trips]
        else:
            # a plan of N trips, K <= N <= L, costs >= sum(pi) + N (rc_min + sigma)
            lagrange = float(pi.sum()) + min(K * (rc_min + sigma), L * (rc_min + sigma))
            best_bound = lagrange if best_bound is None else max(best_bound, lagrange)
            if not new:  # no trip prices out: the LP is solved, and the Lagrangian bound is its value
                return TripBound(best_bound, z, True, rounds, len(cols), cols)
            for c, t in new:
                add(c, t.steps, trip_cost(classes[c], t.steps))
            continue
        break  # the deadline passed inside the pricing: the last complete round's bound stands
    return TripBound(best_bound, z, False, rounds, len(cols), cols)


__all__ = ["TripBound", "TripBoundParams", "trip_bound", "trip_classes", "MAX_UNITS"]
