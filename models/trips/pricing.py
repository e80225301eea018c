r"""Pricing of capacitated trips: q-routes with 2-cycle elimination, a dynamic programme over loads.

The trip LP of :mod:`models.trips.bound` covers the lines with *trips* of a machine
class c (capacity :math:`Q_c`, idle weight :math:`\alpha_c`, work costs
:math:`w_{ci}`). Its pricing problem at line duals :math:`\pi` (of either sign) is

.. math::

    \min_r \; \alpha_c s(r) + \sum_{i \in r} (w_{ci} - \pi_i)
    \quad\text{s.t.}\quad \sum_{i \in r} q_i \le Q_c,

over trips r = o, (p_1, e_1), .., (p_n, e_n), z from an origin o (the class's starts
and refill sites) to a destination z (its ends and sites), s the idle metres. Each end
is relaxed to its cheapest choice: ``start[t] = alpha min_o D[o, enter(t)]`` and
``back[t] = alpha min_z D[exit(t), z]``, which only lowers every trip's cost.

**q-routes** (Christofides, Mingozzi and Toth 1981). With demands in integer units
:math:`u_i \ge 1` (rounded *down* from :math:`q_i / \delta`, the capacity rounded
down to :math:`U = \lfloor Q_c / \delta \rfloor`... every real trip stays feasible,
so this too is a relaxation), let :math:`f[u, t]` be the least reduced cost of a walk
that ends with step t (line i entered at e) and has load u. Then

.. math::

    f[u_i, t] = \mathrm{start}[t] + w_{ci} - \pi_i, \qquad
    f[u, t] = \min_{t'} f[u - u_i, t'] + \alpha D[\mathrm{exit}(t'), \mathrm{enter}(t)] + w_{ci} - \pi_i,

a walk may serve a line more than once (its column then covers it more than once),
so the minimum is a lower bound on the elementary pricing problem: enough for a
valid LP bound. **2-cycle elimination** forbids i -> j -> i: each state keeps its
best value with the line before it, and the best value whose line before it is
another one; an extension to line j uses the second when the first came from j.

Work is O(U S^2) for S = 2L steps, in numpy per load level.

**ng-routes** (Baldacci, Mingozzi and Roberti 2011; :func:`price_ng`, the default): a
label (step t, load u, cost, memory :math:`\Pi`) may not extend to a line of
:math:`\Pi`, and :math:`\Pi' = (\Pi \cap N_j) \cup \{j\}` with :math:`N_j` the ``ng``
nearest lines of j (j included). Every elementary trip is an ng-route, so the least
reduced cost over ng-routes is again a lower bound on the elementary one, and a much
tighter one than over q-routes. Labels are expanded level by level in load (every step
adds at least one unit); at the same step and load a label is dropped when another has
no higher cost and a memory that is a subset of its own. Compiled (numba); when the
labels exceed ``max_labels`` the call gives up and the q-route programme answers.

**Real loads.** With the class's real demands (:attr:`TripClass.demand`, :attr:`TripClass.limit`)
a label also carries its real load, an extension above the real capacity is dropped and a label
dominates another only with no more real load. Its level is then its real load over a unit
:math:`\delta` no larger than the least demand (so every step goes up a level), and a new label
is also compared with the labels of its step up to :data:`WINDOW` levels below, which carry less.
This prices exactly the ng-routes within the real capacity (a relaxation of the elementary trips
again), whatever the units' rounding.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from instances.compiled import jit

INF = np.inf
#: levels below a new label that the real-load labelling searches for a label dominating it
WINDOW = 3
#: most real-load levels of the labelling (beyond, the units' levels with the real load checked beside them)
MAX_REAL_LEVELS = 2000
#: the labelling's work without a cap (:func:`price_ng`'s ``max_work``)
NO_WORK_LIMIT = 2 ** 62


@dataclass
class LabellingMeter:
    """The work (:func:`_ng_labelling`'s count) and wall seconds of the labellings run so far: a caller's
    measured rate of work per second, to turn the time it has left into a work cap."""

    work: int = 0
    seconds: float = 0.0


@dataclass(frozen=True)
class TripClass:
    """The pricing data of one machine class (machines with the same capacity, weights and ends).

    ``units`` are the lines' demands in units of the class (>= 1 each, 0-based over lines),
    ``capacity`` the class's capacity in those units, ``C[t', t]`` the leg between steps
    (alpha times metres), ``start``/``back`` the cheapest first and last legs,
    ``work[i]`` the work cost of line i + 1. ``machines`` are the machines of the class.
    """

    machines: tuple[int, ...]
    units: np.ndarray
    capacity: int
    C: np.ndarray
    start: np.ndarray
    back: np.ndarray
    work: np.ndarray
    alpha: float
    #: the lines' real demands (0-based over lines) and the class's real capacity: the ng-route labelling
    #: keeps a label's real load beside its units and drops a trip above ``limit`` (None: the units only)
    demand: np.ndarray | None = None
    limit: float = np.inf


@dataclass(frozen=True)
class PricedTrip:
    """A trip found by the pricing: its steps (line, entrance), reduced cost and real cost."""

    steps: tuple[tuple[int, int], ...]
    reduced_cost: float
    cost: float


def trip_cost(cls: TripClass, steps: tuple[tuple[int, int], ...]) -> float:
    """The relaxed cost of a trip in class ``cls``: cheapest origin and destination, legs, work."""
    ts = [2 * (p - 1) + e for p, e in steps]
    c = float(cls.start[ts[0]]) + float(cls.back[ts[-1]])
    c += sum(float(cls.C[a, b]) for a, b in zip(ts[:-1], ts[1:]))
    c += sum(float(cls.work[p - 1]) for p, _ in steps)
    return c


def price(cls: TripClass, pi: np.ndarray, n_best: int = 20, tol: float = 1e-9) -> tuple[float, list[PricedTrip]]:
    """The least reduced cost of a q-route of ``cls`` at duals ``pi`` (over lines 1..L, 0-based),
    and up to ``n_best`` trips with negative reduced cost (different last steps or loads).

    Returns (min reduced cost, trips). The minimum is over q-routes with 2-cycle
    elimination, a lower bound on every elementary trip's reduced cost.
    """
    L = cls.units.size
    S = 2 * L
    U = cls.capacity
    line_of = np.repeat(np.arange(L), 2)
    gain = np.repeat(cls.work - pi, 2)  # w_ci - pi_i of each step
    w = np.repeat(cls.units, 2)
    # best[u, t], its predecessor line (-1 = start) and back pointer; second best with another predecessor line
    f1 = np.full((U + 1, S), INF)
    f2 = np.full((U + 1, S), INF)
    l1 = np.full((U + 1, S), -2, dtype=np.int64)
    b1 = np.full((U + 1, S), -1, dtype=np.int64)  # predecessor step (-1: start); its level is u - w[t]
    b2 = np.full((U + 1, S), -1, dtype=np.int64)
    k1 = np.zeros((U + 1, S), dtype=np.int8)  # which of the predecessor's two values the path used
    k2 = np.zeros((U + 1, S), dtype=np.int8)
    ok = w <= U
    first = np.flatnonzero(ok)
    f1[w[first], first] = cls.start[first] + gain[first]
    l1[w[first], first] = -1
    same = line_of[:, None] == line_of[None, :]
    for u in range(1, U + 1):
        row1, row2 = f1[u], f2[u]
        if not np.isfinite(row1).any():
            continue
        # value of extending (u, t') to t: the best unless it came from t's line, then the second
        src = np.where(l1[u][:, None] == line_of[None, :], row2[:, None], row1[:, None])
        which = (l1[u][:, None] == line_of[None, :]).astype(np.int8)
        cand = src + cls.C + gain[None, :]
        cand[same] = INF
        tgt = u + w
        valid = ok & (tgt <= U)
        if not valid.any():
            continue
        cols = np.flatnonzero(valid)
        sub = cand[:, cols]
        a1 = np.argmin(sub, axis=0)
        v1 = sub[a1, np.arange(cols.size)]
        # second best over predecessors on a different line than a1's
        mask = line_of[:, None] == line_of[a1][None, :]
        sub2 = np.where(mask, INF, sub)
        a2 = np.argmin(sub2, axis=0)
        v2 = sub2[a2, np.arange(cols.size)]
        for n, t in enumerate(cols):
            tu = int(tgt[t])
            for v, a in ((v1[n], a1[n]), (v2[n], a2[n])):
                if not np.isfinite(v):
                    continue
                la = int(line_of[a])
                if v < f1[tu, t]:
                    if la != l1[tu, t]:  # the old best moves to second place
                        f2[tu, t], b2[tu, t], k2[tu, t] = f1[tu, t], b1[tu, t], k1[tu, t]
                    f1[tu, t], l1[tu, t], b1[tu, t], k1[tu, t] = v, la, a, which[a, t]
                elif la != l1[tu, t] and v < f2[tu, t]:
                    f2[tu, t], b2[tu, t], k2[tu, t] = v, a, which[a, t]
    total = f1 + cls.back[None, :]
    best = float(total.min()) if np.isfinite(total).any() else INF
    trips: list[PricedTrip] = []
    if best < -tol:
        order = np.argsort(total, axis=None)[: 4 * n_best]
        seen: set[tuple[tuple[int, int], ...]] = set()
        for flat in order:
            u, t = divmod(int(flat), S)
            rc = float(total[u, t])
            if rc >= -tol or len(trips) >= n_best:
                break
            steps = _walk(u, t, 0, w, b1, b2, k1, k2)
            if steps in seen:
                continue
            seen.add(steps)
            trips.append(PricedTrip(steps, rc, trip_cost(cls, steps)))
    return best, trips


def grow_ng_sets(nbr: np.ndarray, cycles: list[list[int]], max_size: int = 62) -> np.ndarray | None:
    """The ng-sets with each cycle's line added to the sets of the lines visited inside it.

    ``cycles`` are runs of lines (0-based) i, j_1, .., j_m, i of an ng-route; with i in every
    N_(j_k) the labelling remembers i along the run and the cycle is no ng-route any more
    (Roberti and Mingozzi's dynamic ng-routes). Sets stop at ``max_size``; None when nothing grew.
    """
    sets = [[int(v) for v in row if v >= 0] for row in nbr]
    grew = False
    for cyc in cycles:
        i = cyc[0]
        for j in cyc[1:-1]:
            if i not in sets[j] and len(sets[j]) < max_size:
                sets[j].append(i)
                grew = True
    if not grew:
        return None
    width = max(len(r) for r in sets)
    out = np.full((len(sets), width), -1, dtype=np.int64)
    for j, r in enumerate(sets):
        out[j, :len(r)] = r
    return out


def is_ng_route(nbr: np.ndarray, steps: tuple[tuple[int, int], ...]) -> bool:
    r"""Whether the trip ``steps`` is an ng-route for the ng-sets ``nbr`` (row i: :math:`N_i`, padded with -1).

    With memory :math:`\Pi = \{p_1\}` and :math:`\Pi' = (\Pi \cap N_j) \cup \{j\}` at each next line j, it is
    one when no line is met while remembered. Every elementary trip is an ng-route for any sets.
    """
    mem = {steps[0][0] - 1} if steps else set()
    for p, _ in steps[1:]:
        j = p - 1
        if j in mem:
            return False
        near = {int(v) for v in nbr[j] if v >= 0}
        mem = (mem & near) | {j}
    return True


def ng_sets(C: np.ndarray, L: int, ng: int) -> np.ndarray:
    """(L, ng') the ng nearest lines of each line (itself first), by the cheapest leg between their ends."""
    ng = max(1, min(ng, L))
    near = C.reshape(L, 2, L, 2).min(axis=(1, 3))
    near = np.minimum(near, near.T)
    np.fill_diagonal(near, -1.0)
    return np.argsort(near, axis=1, kind="stable")[:, :ng].astype(np.int64)


@jit
def _ng_labelling(C, start, back, gain, w, line_of, U, nbr, pos, max_labels, tol, qr, Qr, delta,
                  max_work):  # pragma: no cover
    """Forward ng-route labelling over load levels; returns (labels' step, load, cost, parent, count, best rc,
    work).

    ``nbr[i]`` lists N_i (i first), ``pos[i, n]`` is n's place in N_i (-1 when not in it); a
    memory is a bitmask over N_(its step's line). count = -n - 1 when the labels overflowed after n labels.
    ``qr[t]`` is step t's real demand and ``Qr`` the real capacity: a label also carries its real
    load, an extension above ``Qr`` is dropped, and a label dominates another only with no more
    real load (the units alone round every demand down: a relaxation of the capacity).
    With ``delta`` > 0 (at most the least demand) a label's level is its real load over delta (at
    least one above its parent's), and a new label is also checked against the labels of its step
    up to :data:`WINDOW` levels below (they carry less): dominance as with one level, fewer labels.
    ``work`` counts the extensions tried and the labels compared with (the time it takes); past
    ``max_work`` the labelling stops as if it had overflowed (count = -n - 1).
    """
    S = start.size
    work = 0
    ng = nbr.shape[1]
    cap = max(max_labels, S)  # room for the first labels, one per step
    l_step = np.empty(cap, np.int64)
    l_load = np.empty(cap, np.int64)
    l_cost = np.empty(cap, np.float64)
    l_mem = np.empty(cap, np.int64)
    l_par = np.empty(cap, np.int64)
    l_dead = np.zeros(cap, np.bool_)
    l_real = np.empty(cap, np.float64)
    qtol = 1e-9 * max(1.0, Qr)
    top = U + 1 if delta > 0 else U  # the real levels: one more for a load within the tolerance above Qr
    head = np.full((top + 1) * S, -1, np.int64)  # labels of (u, t), linked by nxt
    nxt = np.empty(cap, np.int64)
    n = 0
    best = np.inf
    for t in range(S):
        u = w[t]
        if delta > 0:
            u = min(max(1, int(qr[t] / delta)), top)
        if u > top or qr[t] > Qr + qtol:
            continue
        c = start[t] + gain[t]
        l_real[n] = qr[t]
        l_step[n] = t
        l_load[n] = u
        l_cost[n] = c
        l_mem[n] = 1  # the line itself, at position 0 of its own N
        l_par[n] = -1
        key = u * S + t
        nxt[n] = head[key]
        head[key] = n
        n += 1
    for u in range(1, top + 1):
        for t in range(S):
            a = head[u * S + t]
            while a != -1:
                if not l_dead[a]:
                    ca = l_cost[a]
                    rc = ca + back[t]
                    if rc < best:
                        best = rc
                    i = line_of[t]
                    mem = l_mem[a]
                    for t2 in range(S):
                        work += 1
                        if work > max_work:
                            return l_step, l_load, l_cost, l_par, -n - 1, best, work
                        j = line_of[t2]
                        r2 = l_real[a] + qr[t2]
                        if r2 > Qr + qtol:
                            continue  # above the real capacity
                        if delta > 0:
                            u2 = min(max(u + 1, int(r2 / delta)), top)
                        else:
                            u2 = u + w[t2]
                        if u2 > top or j == i:
                            continue
                        pj = pos[i, j]
                        if pj >= 0 and (mem >> pj) & 1:
                            continue  # j is remembered: an ng-route does not visit it again
                        c2 = ca + C[t, t2] + gain[t2]
                        # the new memory over N_j: j itself, and the remembered lines that are in N_j
                        m2 = 1
                        for q in range(1, ng):
                            n_line = nbr[j, q]
                            if n_line < 0:
                                break  # the padding after a short ng-set
                            pi_ = pos[i, n_line]
                            if n_line == i or (pi_ >= 0 and (mem >> pi_) & 1):
                                m2 |= 1 << q
                        key = u2 * S + t2
                        dominated = False
                        if delta > 0:
                            for lv in range(max(1, u2 - WINDOW), u2):  # lower levels: less load
                                b = head[lv * S + t2]
                                while b != -1:
                                    work += 1
                                    if (not l_dead[b] and l_cost[b] <= c2 + tol and (l_mem[b] & m2) == l_mem[b]
                                            and l_real[b] <= r2):
                                        dominated = True
                                        break
                                    b = nxt[b]
                                if dominated:
                                    break
                            if dominated:
                                continue
                        b = head[key]
                        while b != -1:
                            work += 1
                            if not l_dead[b]:
                                if l_cost[b] <= c2 + tol and (l_mem[b] & m2) == l_mem[b] and l_real[b] <= r2:
                                    dominated = True
                                    break
                                if c2 <= l_cost[b] + tol and (m2 & l_mem[b]) == m2 and r2 <= l_real[b]:
                                    l_dead[b] = True
                            b = nxt[b]
                        if dominated:
                            continue
                        if n >= cap:
                            return l_step, l_load, l_cost, l_par, -n - 1, best, work
                        l_step[n] = t2
                        l_load[n] = u2
                        l_real[n] = r2
                        l_cost[n] = c2
                        l_mem[n] = m2
                        l_par[n] = a
                        nxt[n] = head[key]
                        head[key] = n
                        n += 1
                a = nxt[a]
    return l_step, l_load, l_cost, l_par, n, best, work


def price_ng(cls: TripClass, pi: np.ndarray, n_best: int = 20, ng: int = 8, max_labels: int = 2_000_000,
             tol: float = 1e-9, nbr: np.ndarray | None = None,
             heuristic_labels: int = 0, max_work: int = NO_WORK_LIMIT,
             meter: LabellingMeter | None = None) -> tuple[float, list[PricedTrip]]:
    """Like :func:`price`, over ng-routes (module docstring); falls back to :func:`price` on overflow.

    With ``heuristic_labels`` > 0 the labelling first stops after that many labels: the negative trips
    among them are returned with the q-routes' least reduced cost (a lower bound on every trip's, so the
    caller's bound stays valid), and the full labelling runs only when they hold none.

    ``nbr`` gives the ng-sets (:func:`ng_sets`; by default those of ``cls.C``): row i lists N_i, i first,
    padded with -1 (at most 62 lines a set). ``max_work`` caps the labelling's work (:func:`_ng_labelling`):
    past it the q-route pricing answers, as on an overflow (a caller's way to keep a time limit, since
    a compiled call cannot be stopped by the clock); ``meter`` gets each labelling's work and seconds.
    """

    L = cls.units.size
    if nbr is None:
        nbr = ng_sets(cls.C, L, ng)
    pos = np.full((L, L), -1, dtype=np.int64)
    for i in range(L):
        have = nbr[i] >= 0
        pos[i, nbr[i][have]] = np.flatnonzero(have)
    line_of = np.repeat(np.arange(L), 2).astype(np.int64)
    gain = np.repeat(cls.work - pi, 2).astype(np.float64)
    w = np.repeat(cls.units, 2).astype(np.int64)
    U = int(cls.capacity)
    if cls.demand is None:
        qr, Qr, delta = np.zeros(2 * L), np.inf, 0.0
    else:
        qr, Qr = np.repeat(cls.demand, 2).astype(np.float64), float(cls.limit)
        # levels of real load: a unit no larger than the least demand, the capacity in cls.capacity of them
        delta = min(Qr / max(int(cls.capacity), 1), float(cls.demand.min()))
        U_real = int(Qr / delta)
        if U_real > MAX_REAL_LEVELS:
            delta = 0.0  # too many levels: the units' levels, the real load checked beside them
        else:
            U = U_real
    args = (np.ascontiguousarray(cls.C, dtype=np.float64), cls.start.astype(np.float64),
            cls.back.astype(np.float64), gain, w, line_of, int(U), nbr, pos)

    def labelling(labels: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, float]:
        t0 = time.perf_counter()
        step, load, cost, par, count, best, work = _ng_labelling(*args, int(labels), float(tol), qr, Qr, delta,
                                                                 int(max_work))
        if meter is not None:
            meter.work += int(work)
            meter.seconds += time.perf_counter() - t0
        return step, load, cost, par, int(count), float(best)

    if 0 < heuristic_labels < max_labels:
        step, load, cost, par, count, best = labelling(heuristic_labels)
        if count < 0:
            trips = _label_trips(cls, step, cost, par, -count - 1, n_best, tol)
            if trips:  # real trips of negative reduced cost; the q-routes' least reduced cost bounds all of them
                return min(price(cls, pi, 0, tol)[0], trips[0].reduced_cost), trips
    step, load, cost, par, count, best = labelling(max_labels)
    if count < 0:
        return price(cls, pi, n_best, tol)
    return best, (_label_trips(cls, step, cost, par, count, n_best, tol) if best < -tol else [])


def _label_trips(cls: TripClass, step: np.ndarray, cost: np.ndarray, par: np.ndarray, count: int, n_best: int,
                 tol: float) -> list[PricedTrip]:
    """Up to ``n_best`` different trips of negative reduced cost among the first ``count`` labels, least first."""
    trips: list[PricedTrip] = []
    rc = cost[:count] + cls.back[step[:count]]
    seen: set[tuple[tuple[int, int], ...]] = set()
    for a in np.argsort(rc, kind="stable")[: 4 * n_best]:
        if rc[a] >= -tol or len(trips) >= n_best:
            break
        steps: list[tuple[int, int]] = []
        b = int(a)
        while b >= 0:
            t = int(step[b])
            steps.append((t // 2 + 1, t % 2))
            b = int(par[b])
        key = tuple(reversed(steps))
        if key in seen:
            continue
        seen.add(key)
        trips.append(PricedTrip(key, float(rc[a]), trip_cost(cls, key)))
    return trips


def _walk(u: int, t: int, k: int, w: np.ndarray, b1: np.ndarray, b2: np.ndarray, k1: np.ndarray,
          k2: np.ndarray) -> tuple[tuple[int, int], ...]:
    """The steps of the path ending at state (u, t) through its best (k = 0) or second (k = 1) value."""
    out = []
    while t >= 0:
        out.append((t // 2 + 1, t % 2))
        prev = int(b1[u, t] if k == 0 else b2[u, t])
        nk = int(k1[u, t] if k == 0 else k2[u, t])
        u -= int(w[t])
        t, k = prev, nk
    out.reverse()
    return tuple(out)


__all__ = ["TripClass", "PricedTrip", "price", "price_ng", "ng_sets", "grow_ng_sets", "is_ng_route", "trip_cost",
           "LabellingMeter", "NO_WORK_LIMIT"]
