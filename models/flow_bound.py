r"""Distance and fuel lower bounds that scale: the arc-flow LP of the routing problem by column generation.

The MIPs of :mod:`models.mip` cannot even be built in a certify's time on farms of hundreds of lines, and the
combinatorial :func:`models.bounds.lower_bound` charges each line only its cheapest in-leg. This module solves
the LP relaxation of an arc-flow formulation with HiGHS, pricing its :math:`4 L^2` arcs exactly with numpy, and
tightens it with subtour-elimination cuts.

**Machine classes.** Machines with the same start :math:`\sigma`, end :math:`\omega` and distance profile p
form a class c with :math:`n_c` machines, idle cost :math:`\rho_c` per metre and work cost :math:`w_c` per
metre: distance :math:`\rho = 1, w = 0`; fuel :math:`\rho_k = c^v_k / v^v_k`, :math:`w_k = c^w_k / v^w_k`.
Within a (start, end, profile) group, a machine whose rates are both at least another's gets that machine's
rates (a plan costs no more with them: a relaxation), so only the Pareto front of rates remains; above
:attr:`FlowParams.max_classes` classes a group's neighbours (sorted by :math:`\rho`) are merged with the
elementwise least rates (again a relaxation). Where machines drive different distances (profiles), each
class drives its own profile's d: the bound is native to profiles.

**The LP.** Line i (0-based here) has flat entrance nodes 2(i+1)+a; entered at a it is left from
2(i+1)+1-a. Variables (all :math:`\ge 0`) for class c: source arcs :math:`x^c_{\sigma v}` into every
entrance v, sink arcs :math:`x^c_{u \omega}` from every exit u, line arcs :math:`x^c_{uv}` between exits
and entrances of different lines. With :math:`\mathrm{in}_c(v)` and :math:`\mathrm{out}_c(u)` the class-c
flows into and out of a flat node,

.. math::

    \min \sum_c \Big[\sum_{u, v} (\rho_c d^c_{uv} + w_c l_{j(v)}) x^c_{uv}
        + \rho_c E_c (n_c - \textstyle\sum_v x^c_{\sigma v})\Big]

    \mathrm{in}_c(2(i+1)+a) = \mathrm{out}_c(2(i+1)+1-a) \quad \forall c, i, a \qquad \text{(drive through)}

    \sum_c \sum_a \mathrm{in}_c(2(i+1)+a) = 1 \quad \forall i \qquad \text{(every line once)}

    \sum_v x^c_{\sigma v} = \sum_u x^c_{u \omega} \le n_c, \qquad \sum_{c, v} x^c_{\sigma v} \ge 1

    \sum_c \sum_{i \ne j \in S} x^c_{ij} \le |S| - 1 \quad \text{(subtour elimination, separated)}

with :math:`E_c` the class's empty-route idle metres (0 when start = end) and :math:`x^c_{ij}` the arcs
from line i's exits to line j's entrances. Every plan (its routes driven on each machine's own d) is a
0-1 point of it with the plan's value, so the LP's optimum is a lower bound on the optimum; nothing
assumes the triangle inequality.

**Column generation.** The restricted LP starts with every source and sink arc, each exit's
:attr:`FlowParams.neighbours` cheapest line arcs per class, a chain through the lines in index order (so
it is feasible) and the arcs of a given plan. With the row duals y, a line arc's reduced cost is

.. math::

    \bar c^c_{uv} = \rho_c d^c_{uv} + w_c l_j - y^F_{c, j, b} + y^F_{c, i, 1-a} - y^{COV}_j
        - \sum_{S \ni i, j} y^S

(u = 2(i+1)+a, v = 2(j+1)+b): one dense (2L, 2L) numpy expression per class. The arcs with the least
reduced cost into every entrance and out of every exit join the LP, until none is negative. **Every
round gives a valid bound** (Lagrangian): every line is entered at most once, so

.. math::

    z^* \ge z_{RMP} + \sum_j \min\big(0, \min_{c, u, b} \bar c^c_{u, 2(j+1)+b}\big),

which equals the LP's value once pricing finds nothing. :attr:`FlowBound.bound` is the best over the rounds.

**Cuts.** Once pricing ends, the support of the line arcs (summed over classes and directions) is split
into connected components at a few thresholds (:attr:`FlowParams.thresholds`); each component S with
:math:`x(S) > |S| - 1` gives a subtour cut. *Odd-set cuts*: every line end is met by exactly one idle
leg of a plan (into it or out of it), so the legs match the line ends and for every odd set U of line
ends :math:`x(\delta(U)) \ge 1` (the blossom inequalities of the perfect matching polytope; a leg from
or to a start or an end crosses); they are tried on the odd components of the fractional legs and of
the support. Without either, a minimum cut from the starts and ends to every line (max-flow) finds the
remaining subtour cuts. Pricing resumes with the cuts' duals; it stops when no cut is found, after
:attr:`FlowParams.max_rounds` rounds or at the deadline. (On paper-size farms the odd-set cuts closed
the gap to the proven optimum on most farms: one 41-line farm went from 22.7 % below it to 0.)

**At least m routes.** ``min_routes`` = m raises the row :math:`\sum_{c, v} x^c_{\sigma v} \ge 1` to m: a bound
over the plans in which at least m machines work. :func:`makespan_flow_bound` uses it for the makespan on large
farms: the least idle distance of the plans that can reach a given makespan, charged in the combinatorial time LP
(:func:`models.bounds.idle_time_bound`).

Capacitated instances (refill stops) are left to :mod:`models.trips`; the makespan on paper-size farms to
:mod:`models.makespan`: :func:`flow_bound` handles distance and fuel without capacity.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from instances.errors import EdvrpError
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.solution import Solution
from instances.stopping import Deadline

log = logging.getLogger(__name__)

__all__ = ["FlowParams", "FlowBound", "FlowClass", "flow_bound", "flow_classes", "makespan_flow_bound"]


@dataclass(frozen=True)
class FlowParams:
    """Settings of :func:`flow_bound`.

    Attributes
    ----------
    neighbours : int
        Initial line arcs per exit and class: its cheapest ones.
    max_rounds : int
        LP solves at most (pricing and cut rounds together).
    cuts : bool
        Separate subtour-elimination cuts once pricing ends.
    thresholds : tuple of float
        Support thresholds at which connected components are tried as cuts.
    max_classes : int
        Machine classes at most (more are merged with their least rates: a relaxation).
    exact_cuts : bool
        When the components give no cut: minimum cuts from the root to every line (max-flow).
    max_cuts : int
        Cuts at most per exact separation round (and odd-set cuts per round).
    odd_cuts : bool
        Separate odd-set (blossom) cuts on the line ends (module docstring).
    tol : float
        Reduced cost below ``-tol`` prices an arc in; cut violation above ``tol`` adds a cut.
    """

    neighbours: int = 6
    max_rounds: int = 400
    cuts: bool = True
    thresholds: tuple[float, ...] = (1e-6, 0.3, 0.5, 0.7, 0.9)
    max_classes: int = 4
    exact_cuts: bool = True
    max_cuts: int = 400
    odd_cuts: bool = True
    tol: float = 1e-7

    def __post_init__(self) -> None:
        if self.neighbours < 1:
            raise EdvrpError(f"neighbours: must be at least 1, got {self.neighbours}")
        if self.max_rounds < 1:
            raise EdvrpError(f"max_rounds: must be at least 1, got {self.max_rounds}")
        if self.max_classes < 1:
            raise EdvrpError(f"max_classes: must be at least 1, got {self.max_classes}")


@dataclass(frozen=True)
class FlowClass:
    """Machines that share a start, an end, a distance profile and (after the relaxation) cost rates.

    Attributes
    ----------
    machines : tuple of int
        The machines of the class.
    start, end : int
        Flat nodes of their start and end.
    profile : int
        Their distance profile.
    idle_rate, work_rate : float
        Cost per idle and per work metre (:math:`\\rho_c`, :math:`w_c`).
    empty : float
        Idle metres of one empty route (0 when start = end).
    """

    machines: tuple[int, ...]
    start: int
    end: int
    profile: int
    idle_rate: float
    work_rate: float
    empty: float


@dataclass(frozen=True)
class FlowBound:
    """What :func:`flow_bound` proved.

    Attributes
    ----------
    bound : float or None
        A valid lower bound on the optimum (the best Lagrangian bound of the rounds; None when no LP was solved).
    lp : float or None
        The last restricted LP's value (equal to ``bound`` when pricing ended).
    status : str
        ``optimal`` (no arc prices in, no cut is found), ``rounds`` (``max_rounds`` reached),
        ``time_limit``, or ``skipped`` (capacitated instance or no time).
    rounds, columns, cuts : int
        LP solves, line-arc columns and cuts at the end.
    classes : int
        Machine classes of the LP.
    seconds : float
        Wall time of the call.
    """

    bound: float | None
    lp: float | None
    status: str
    rounds: int = 0
    columns: int = 0
    cuts: int = 0
    classes: int = 0
    seconds: float = 0.0


def flow_classes(instance: Instance, objective: str, max_classes: int = 4) -> list[FlowClass]:
    """The machine classes of the LP (module docstring): Pareto-pruned rates per (start, end, profile)."""
    objective = parse_objective(objective)
    if objective == "time":
        raise EdvrpError("objective: the flow bound is for distance and fuel (the makespan has models.makespan)")
    groups: dict[tuple[int, int, int], list[int]] = {}
    for k in range(instance.n_machines):
        key = (int(instance.start_flat[k]), int(instance.end_flat[k]), instance.profile_of(k))
        groups.setdefault(key, []).append(k)
    out: list[FlowClass] = []
    for (s, t, p), ks in groups.items():
        empty = float(instance.empty_idle[ks[0]])
        if objective == "distance":
            out.append(FlowClass(tuple(ks), s, t, p, 1.0, 0.0, empty))
            continue
        rho = {k: float(instance.idle_fuel[k] / instance.idle_speed[k]) for k in ks}
        wr = {k: float(instance.work_fuel[k] / instance.work_speed[k]) for k in ks}
        # each machine takes the rates of a front machine that is no worse in both (a relaxation)
        front = [k for k in ks if not any((rho[j] <= rho[k] and wr[j] <= wr[k]) and (rho[j] < rho[k] or wr[j] < wr[k]
                                                                                     or j < k) for j in ks if j != k)]
        front.sort(key=lambda k: (rho[k], wr[k]))
        members: dict[int, list[int]] = {f: [] for f in front}
        for k in ks:
            dom = [f for f in front if rho[f] <= rho[k] and wr[f] <= wr[k]]
            members[dom[0]].append(k)
        # merge neighbours along the front down to max_classes, with the least rates of each merged run
        n_parts = min(len(front), max_classes)
        for part in np.array_split(np.arange(len(front)), n_parts):
            fs = [front[i] for i in part]
            ms = tuple(sorted(m for f in fs for m in members[f]))
            out.append(FlowClass(ms, s, t, p, min(rho[f] for f in fs), min(wr[f] for f in fs), empty))
    return out


@dataclass
class _Model:
    """The restricted LP and what its columns and rows mean (state of one :func:`flow_bound` call)."""

    h: Any
    L: int
    classes: list[FlowClass]
    #: per column: class, exit (lines' flat index 0..2L-1, -1 = the class's source), entrance (-1 = sink)
    col_c: list[np.ndarray] = field(default_factory=list)
    col_u: list[np.ndarray] = field(default_factory=list)
    col_v: list[np.ndarray] = field(default_factory=list)
    n_cols: int = 0
    #: arcs already in the LP, per class: a boolean (2L, 2L) would cost 4 L^2 bytes per class: a set of keys
    seen: list[set[int]] = field(default_factory=list)
    cuts: list[np.ndarray] = field(default_factory=list)
    member: np.ndarray | None = None  # (cuts, L) bool
    cut_rows: list[int] = field(default_factory=list)
    #: odd-set cuts: endpoint sets U (lines' flat indices), their rows and membership (odd cuts, 2L) bool
    odd: list[np.ndarray] = field(default_factory=list)
    odd_member: np.ndarray | None = None
    odd_rows: list[int] = field(default_factory=list)
    n_rows: int = 0
    const: float = 0.0

    # row offsets
    def f_row(self, c: int) -> int:
        return 2 * self.L * c

    @property
    def cov_row(self) -> int:
        return 2 * self.L * len(self.classes)

    def src_row(self, c: int) -> int:
        return self.cov_row + self.L + 2 * c

    def bal_row(self, c: int) -> int:
        return self.src_row(c) + 1

    @property
    def any_row(self) -> int:
        return self.cov_row + self.L + 2 * len(self.classes)

    @property
    def cut_row0(self) -> int:
        return self.any_row + 1


def _line_flat(instance: Instance, p: int) -> np.ndarray:
    """The (2L, 2L) block of profile p's flat d between the lines' entrance nodes."""
    L = instance.n_lines
    return instance.profile_flat(p)[2:2 * L + 2, 2:2 * L + 2]


def _work(instance: Instance, fc: FlowClass) -> np.ndarray:
    """(2L,) cost of the work of the line each entrance belongs to, for class fc."""
    return np.repeat(fc.work_rate * instance.line_length[1:], 2)


def _add_line_arcs(m: _Model, instance: Instance, c: int, u: np.ndarray, v: np.ndarray) -> int:
    """Add class c's line arcs u -> v (lines' flat indices) not yet in the LP; returns how many were added."""
    L = m.L
    keys = u.astype(np.int64) * (2 * L) + v
    keys, first = np.unique(keys, return_index=True)
    u, v = u[first], v[first]
    seen = m.seen[c]
    fresh = np.fromiter((int(k) not in seen for k in keys), dtype=bool, count=keys.size)
    u, v, keys = u[fresh], v[fresh], keys[fresh]
    if not u.size:
        return 0
    seen.update(int(k) for k in keys)
    fc = m.classes[c]
    D = _line_flat(instance, fc.profile)
    cost = fc.idle_rate * D[u, v] + fc.work_rate * instance.line_length[1 + v // 2]
    i, a = u // 2, u % 2
    j = v // 2
    n = u.size
    rows = [m.f_row(c) + 2 * i + (1 - a), m.f_row(c) + v, m.cov_row + j]
    vals = [np.full(n, -1.0), np.ones(n), np.ones(n)]
    if m.cuts or m.odd:
        col_rows = [np.stack(rows, axis=1)]  # (n, 3)
        extra: list[list[int]] = [[] for _ in range(n)]
        if m.member is not None:
            cr, cc = np.nonzero(m.member[:, i] & m.member[:, j])  # subtour cuts with both lines inside
            for r, col in zip(cr, cc):
                extra[col].append(m.cut_rows[int(r)])
        if m.odd_member is not None:
            cr, cc = np.nonzero(m.odd_member[:, u] ^ m.odd_member[:, v])  # odd sets the arc crosses
            for r, col in zip(cr, cc):
                extra[col].append(m.odd_rows[int(r)])
        starts, idx, val = [], [], []
        pos = 0
        base = col_rows[0]
        for t in range(n):
            starts.append(pos)
            rr = list(base[t]) + extra[t]
            idx.extend(rr)
            val.extend([-1.0, 1.0, 1.0] + [1.0] * len(extra[t]))
            pos += len(rr)
        starts_a = np.array(starts, dtype=np.int32)
        idx_a = np.array(idx, dtype=np.int32)
        val_a = np.array(val, dtype=float)
    else:
        starts_a = (3 * np.arange(n)).astype(np.int32)
        idx_a = np.stack(rows, axis=1).ravel().astype(np.int32)
        val_a = np.stack(vals, axis=1).ravel()
    m.h.addCols(n, cost, np.zeros(n), np.full(n, math.inf), idx_a.size, starts_a, idx_a, val_a)
    m.col_c.append(np.full(n, c, dtype=np.int32))
    m.col_u.append(u.astype(np.int64))
    m.col_v.append(v.astype(np.int64))
    m.n_cols += n
    return n


def _add_end_arcs(m: _Model, instance: Instance, c: int) -> None:
    """Class c's source arcs (into every entrance) and sink arcs (out of every exit)."""
    L = m.L
    fc = m.classes[c]
    F = instance.profile_flat(fc.profile)
    ent = np.arange(2 * L)
    flat = 2 + ent
    # source: cost of the first leg and the line's work, minus the empty route the machine no longer drives
    cost = fc.idle_rate * F[fc.start, flat] + _work(instance, fc) - fc.idle_rate * fc.empty
    j = ent // 2
    idx = np.stack([m.f_row(c) + ent, m.cov_row + j, np.full(2 * L, m.src_row(c)), np.full(2 * L, m.bal_row(c)),
                    np.full(2 * L, m.any_row)], axis=1).ravel().astype(np.int32)
    m.h.addCols(2 * L, cost, np.zeros(2 * L), np.full(2 * L, math.inf), idx.size,
                (5 * np.arange(2 * L)).astype(np.int32), idx, np.ones(idx.size))
    m.col_c.append(np.full(2 * L, c, dtype=np.int32))
    m.col_u.append(np.full(2 * L, -1, dtype=np.int64))
    m.col_v.append(ent.astype(np.int64))
    # sink: the last leg from exit u = 2i + a (line i entered at 1 - a)
    cost = fc.idle_rate * F[flat, fc.end]
    i, a = ent // 2, ent % 2
    idx = np.stack([m.f_row(c) + 2 * i + (1 - a), np.full(2 * L, m.bal_row(c))], axis=1).ravel().astype(np.int32)
    val = np.tile([-1.0, -1.0], 2 * L)
    m.h.addCols(2 * L, cost, np.zeros(2 * L), np.full(2 * L, math.inf), idx.size,
                (2 * np.arange(2 * L)).astype(np.int32), idx, val)
    m.col_c.append(np.full(2 * L, c, dtype=np.int32))
    m.col_u.append(ent.astype(np.int64))
    m.col_v.append(np.full(2 * L, -1, dtype=np.int64))
    m.n_cols += 4 * L
    m.const += fc.idle_rate * fc.empty * len(fc.machines)


def _nearest(instance: Instance, fc: FlowClass, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Each exit's k cheapest line arcs for class fc (other lines only)."""
    L = instance.n_lines
    u_all, v_all = [], []
    W = _work(instance, fc)
    k = min(k, 2 * L - 2)
    if k <= 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    D = _line_flat(instance, fc.profile)
    for lo in range(0, 2 * L, 1024):
        hi = min(2 * L, lo + 1024)
        block = fc.idle_rate * D[lo:hi] + W[None, :]
        rows = np.arange(lo, hi)
        block[np.arange(hi - lo), rows] = np.inf
        block[np.arange(hi - lo), rows ^ 1] = np.inf
        part = np.argpartition(block, k - 1, axis=1)[:, :k]
        u_all.append(np.repeat(rows, k))
        v_all.append(part.ravel())
    return np.concatenate(u_all), np.concatenate(v_all)


def _plan_arcs(instance: Instance, classes: list[FlowClass], plan: Solution) -> dict[int, tuple[list[int], list[int]]]:
    """The line arcs of a plan's routes, by class of their machine."""
    of = {k: c for c, fc in enumerate(classes) for k in fc.machines}
    out: dict[int, tuple[list[int], list[int]]] = {}
    for k, route in enumerate(plan.routes):
        us, vs = out.setdefault(of[k], ([], []))
        for (p, e), (q, f) in zip(route[:-1], route[1:]):
            us.append(2 * (p - 1) + 1 - e)
            vs.append(2 * (q - 1) + f)
    return out


def _build(instance: Instance, classes: list[FlowClass], params: FlowParams, plan: Solution | None,
           min_routes: int = 1) -> _Model:
    import highspy

    from models.highs import configured_highs

    L = instance.n_lines
    h, _ = configured_highs(threads=1)
    h.setOptionValue("output_flag", False)
    C = len(classes)
    m = _Model(h, L, classes, seen=[set() for _ in classes])
    n_rows = m.cut_row0
    lo = np.zeros(n_rows)
    up = np.zeros(n_rows)
    lo[m.cov_row:m.cov_row + L] = up[m.cov_row:m.cov_row + L] = 1.0
    for c, fc in enumerate(classes):
        lo[m.src_row(c)], up[m.src_row(c)] = -highspy.kHighsInf, float(len(fc.machines))
    lo[m.any_row], up[m.any_row] = float(min_routes), highspy.kHighsInf
    h.addRows(n_rows, lo, up, 0, np.zeros(n_rows, dtype=np.int32), np.zeros(0, dtype=np.int32), np.zeros(0))
    m.n_rows = n_rows
    for c in range(C):
        _add_end_arcs(m, instance, c)
        u, v = _nearest(instance, classes[c], params.neighbours)
        _add_line_arcs(m, instance, c, u, v)
    # a chain through the lines in index order (any direction) for the first class: the LP is feasible
    i = np.arange(L - 1)
    u = np.concatenate([2 * i + a for a in (0, 1) for _ in (0, 1)])
    v = np.concatenate([2 * (i + 1) + b for _ in (0, 1) for b in (0, 1)])
    _add_line_arcs(m, instance, 0, u, v)
    if plan is not None:
        for c, (us, vs) in _plan_arcs(instance, classes, plan).items():
            if us:
                _add_line_arcs(m, instance, c, np.array(us, dtype=np.int64), np.array(vs, dtype=np.int64))
    return m


def _price(m: _Model, instance: Instance, row_dual: np.ndarray, tol: float
           ) -> tuple[float, list[tuple[int, np.ndarray, np.ndarray]]]:
    """The Lagrangian term :math:`\\sum_j \\min(0, \\min \\bar c)` and each class's arcs to add."""
    L = m.L
    best_in = np.zeros(L)
    y_cov = np.repeat(row_dual[m.cov_row:m.cov_row + L], 2)
    active = [(s, float(row_dual[r])) for s, r in zip(m.cuts, m.cut_rows) if abs(row_dual[r]) > 1e-12]
    odd = [(U, float(row_dual[r])) for U, r in zip(m.odd, m.odd_rows) if abs(row_dual[r]) > 1e-12]
    new: list[tuple[int, np.ndarray, np.ndarray]] = []
    rows = np.arange(2 * L)
    for c, fc in enumerate(m.classes):
        yF = row_dual[m.f_row(c):m.f_row(c) + 2 * L]
        A = yF.reshape(L, 2)[:, ::-1].ravel()  # exit u = 2i + a: its row is (i, 1 - a)
        B = yF + y_cov
        rc = fc.idle_rate * _line_flat(instance, fc.profile)
        rc += (_work(instance, fc) - B)[None, :]
        rc += A[:, None]
        for s, y in active:
            ex = np.concatenate([2 * s, 2 * s + 1])
            rc[np.ix_(ex, ex)] -= y
        for U, y in odd:  # an arc crossing U (one end inside) has coefficient 1
            rc[U, :] -= y
            rc[:, U] -= y
            rc[np.ix_(U, U)] += 2 * y
        rc[rows, rows] = np.inf
        rc[rows, rows ^ 1] = np.inf
        col_arg = rc.argmin(axis=0)
        col_min = rc[col_arg, rows]
        best_in = np.minimum(best_in, col_min.reshape(L, 2).min(axis=1))
        row_arg = rc.argmin(axis=1)
        row_min = rc[rows, row_arg]
        vin = np.flatnonzero(col_min < -tol)
        uout = np.flatnonzero(row_min < -tol)
        u = np.concatenate([col_arg[vin], uout])
        v = np.concatenate([vin, row_arg[uout]])
        if u.size:
            new.append((c, u, v))
        del rc
    return float(np.minimum(best_in, 0.0).sum()), new


def _separate(m: _Model, x: np.ndarray, params: FlowParams) -> list[np.ndarray]:
    """Subtour cuts violated by the LP point: connected components of its line-arc support at thresholds."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    L = m.L
    cu = np.concatenate(m.col_u)
    cv = np.concatenate(m.col_v)
    line = (cu >= 0) & (cv >= 0) & (x > 1e-9)
    i, j, w = cu[line] // 2, cv[line] // 2, x[line]
    W = coo_matrix((w, (i, j)), shape=(L, L)).tocsr()
    W = (W + W.T).tocsr()  # undirected weights (each arc once in each direction)
    found: list[np.ndarray] = []
    keys: set[bytes] = set()
    for th in params.thresholds:
        G = W.copy()
        G.data[G.data <= th] = 0.0
        G.eliminate_zeros()
        n, lab = connected_components(G, directed=False)
        order = np.argsort(lab, kind="stable")
        bounds = np.searchsorted(lab[order], np.arange(n + 1))
        for comp in range(n):
            S = order[bounds[comp]:bounds[comp + 1]]
            if S.size < 2 or S.size == L and th <= params.thresholds[0]:
                continue
            mask = np.zeros(L, dtype=bool)
            mask[S] = True
            inside = float(w[mask[i] & mask[j]].sum())
            if inside > S.size - 1 + params.tol:
                key = np.sort(S).tobytes()
                if key not in keys:
                    keys.add(key)
                    found.append(np.sort(S))
    return found


#: max-flow capacities are integers: the LP's flows in units of 1e-6
_SCALE = 1_000_000


def _mincut(m: _Model, x: np.ndarray, params: FlowParams, deadline: Deadline) -> list[np.ndarray]:
    """Exact subtour separation: for each line t a minimum root -> t cut of the LP's flows.

    Node 0 is every start and end (the root), node j + 1 line j; an arc carries the flow summed over classes
    and directions. Each line is entered once, so a line set S without the root has
    :math:`x(S) = |S| - \\mathrm{inflow}(S)`: a cut below 1 is a violated subtour elimination constraint.
    Lines inside a cut already found are not tried again; stops at :attr:`FlowParams.max_cuts` cuts or the
    deadline.
    """
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import breadth_first_order, maximum_flow

    L = m.L
    cu = np.concatenate(m.col_u)
    cv = np.concatenate(m.col_v)
    pos = x > 1e-9
    a = np.where(cu[pos] >= 0, cu[pos] // 2 + 1, 0)
    b = np.where(cv[pos] >= 0, cv[pos] // 2 + 1, 0)
    w = x[pos]
    keep = a != b
    cap = csr_matrix((np.rint(w[keep] * _SCALE), (a[keep], b[keep])), shape=(L + 1, L + 1))
    cap.sum_duplicates()
    cap = csr_matrix(cap.astype(np.int64))
    both = (cap + cap.T).tocsr()
    # the max-flow needs each reverse arc present (capacity 0 where none): the union pattern
    pattern = csr_matrix((np.ones(both.nnz), both.indices, both.indptr), shape=both.shape)
    capacity = (cap + 0 * pattern).astype(np.int32).tocsr()
    capacity.sort_indices()
    limit = _SCALE - int(params.tol * _SCALE) - 1
    line = (a > 0) & (b > 0) & keep
    la, lb, lw = a[line], b[line], w[line]
    done = np.zeros(L + 1, dtype=bool)
    found: list[np.ndarray] = []
    for t in range(1, L + 1):
        if done[t] or len(found) >= params.max_cuts or deadline.expired():
            continue
        res = maximum_flow(capacity, 0, t)
        if res.flow_value >= limit:
            continue
        resid = (capacity - res.flow).tocsr()
        resid.data = (resid.data > 0).astype(np.int8)
        resid.eliminate_zeros()
        reach = breadth_first_order(resid, 0, directed=True, return_predecessors=False)
        side = np.ones(L + 1, dtype=bool)
        side[reach] = False
        S = np.flatnonzero(side[1:])
        if S.size < 2:
            continue
        done[S + 1] = True
        if float(lw[side[la] & side[lb]].sum()) > S.size - 1 + params.tol:  # x(S) from the LP's own values
            found.append(S)
    return found


def _add_cuts(m: _Model, cuts: list[np.ndarray]) -> None:
    import highspy

    L = m.L
    cu = np.concatenate(m.col_u)
    cv = np.concatenate(m.col_v)
    line = (cu >= 0) & (cv >= 0)
    starts, idx = [], []
    pos = 0
    rows = np.zeros((len(cuts), L), dtype=bool)
    for r, S in enumerate(cuts):
        rows[r, S] = True
        cols = np.flatnonzero(line & rows[r][np.maximum(cu, 0) // 2] & rows[r][np.maximum(cv, 0) // 2])
        starts.append(pos)
        idx.append(cols.astype(np.int32))
        pos += cols.size
    idx_a = np.concatenate(idx) if idx else np.zeros(0, dtype=np.int32)
    n = len(cuts)
    m.h.addRows(n, np.full(n, -highspy.kHighsInf), np.array([S.size - 1.0 for S in cuts]), idx_a.size,
                np.array(starts, dtype=np.int32), idx_a, np.ones(idx_a.size))
    m.cuts.extend(cuts)
    m.cut_rows.extend(range(m.n_rows, m.n_rows + n))
    m.n_rows += n
    m.member = rows if m.member is None else np.vstack([m.member, rows])


def _separate_odd(m: _Model, x: np.ndarray, params: FlowParams) -> list[np.ndarray]:
    r"""Odd-set cuts violated by the LP point.

    Every line end is met by exactly one idle leg (into it or out of it, from another line end, a start or
    an end): the idle legs of a plan match the line ends. So for an odd set U of line ends,
    :math:`x(\delta(U)) \ge 1` (blossom inequalities of the perfect matching polytope). Tried: the odd
    connected components of the LP's fractional legs and of its support at the thresholds; each end meets
    legs of total 1, so :math:`x(\delta(U)) = |U| - 2 x(E(U))`.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    L = m.L
    cu = np.concatenate(m.col_u)
    cv = np.concatenate(m.col_v)
    line = (cu >= 0) & (cv >= 0) & (x > 1e-9)
    u, v, w = cu[line], cv[line], x[line]
    W = coo_matrix((w, (u, v)), shape=(2 * L, 2 * L)).tocsr()
    W = (W + W.T).tocsr()
    found: list[np.ndarray] = []
    keys: set[bytes] = set()
    for frac, th in [(True, 1e-6), *((False, t) for t in params.thresholds)]:
        G = W.copy()
        keep = (G.data > th) & ((G.data < 1 - 1e-6) if frac else True)
        G.data = np.where(keep, G.data, 0.0)
        G.eliminate_zeros()
        n, lab = connected_components(G, directed=False)
        sizes = np.bincount(lab, minlength=n)
        inside = np.bincount(lab[u], weights=np.where(lab[u] == lab[v], w, 0.0), minlength=n)
        for comp in np.flatnonzero((sizes % 2 == 1) & (sizes >= 3)):
            if sizes[comp] - 2 * inside[comp] < 1 - params.tol:
                U = np.flatnonzero(lab == comp)
                key = U.tobytes()
                if key not in keys:
                    keys.add(key)
                    found.append(U)
        if len(found) >= params.max_cuts:
            break
    return found[:params.max_cuts]


def _add_odd(m: _Model, sets: list[np.ndarray]) -> None:
    import highspy

    L = m.L
    cu = np.concatenate(m.col_u)
    cv = np.concatenate(m.col_v)
    rows = np.zeros((len(sets), 2 * L), dtype=bool)
    starts, idx = [], []
    pos = 0
    for r, U in enumerate(sets):
        rows[r, U] = True
        mu = np.where(cu >= 0, rows[r][np.maximum(cu, 0)], False)
        mv = np.where(cv >= 0, rows[r][np.maximum(cv, 0)], False)
        cols = np.flatnonzero(mu ^ mv)  # source arcs into U, sink arcs out of U, line arcs across
        starts.append(pos)
        idx.append(cols.astype(np.int32))
        pos += cols.size
    idx_a = np.concatenate(idx) if idx else np.zeros(0, dtype=np.int32)
    n = len(sets)
    m.h.addRows(n, np.ones(n), np.full(n, highspy.kHighsInf), idx_a.size, np.array(starts, dtype=np.int32), idx_a,
                np.ones(idx_a.size))
    m.odd.extend(sets)
    m.odd_rows.extend(range(m.n_rows, m.n_rows + n))
    m.n_rows += n
    m.odd_member = rows if m.odd_member is None else np.vstack([m.odd_member, rows])


def flow_bound(instance: Instance, objective: str, deadline: Deadline | None = None,
               params: FlowParams | None = None, plan: Solution | None = None, min_routes: int = 1) -> FlowBound:
    r"""A lower bound on the distance or fuel optimum: the arc-flow LP with subtour cuts (module docstring).

    Parameters
    ----------
    instance : Instance
        Without capacity (a capacitated instance returns status ``skipped``: :mod:`models.trips` bounds it).
    objective : {"distance", "fuel"}
    deadline : Deadline, optional
        Every LP solve and pricing round stops by it; the bound of the last finished round stands.
    params : FlowParams, optional
    plan : Solution, optional
        A plan whose arcs start the LP (e.g. the heuristic's).
    min_routes : int
        A bound over the plans in which at least this many machines work (the row
        :math:`\sum_{c, v} x^c_{\sigma v} \ge` ``min_routes``); 1: over every plan.

    Returns
    -------
    FlowBound
    """
    from models.highs import run, set_time_limit

    objective = parse_objective(objective)
    params = FlowParams() if params is None else params
    deadline = Deadline() if deadline is None else deadline
    t0 = time.perf_counter()
    most = min(instance.n_machines, instance.n_lines)
    if not 1 <= min_routes <= most:
        raise EdvrpError(f"min_routes: must be 1 to {most} (the machines, at most one a line), got {min_routes}")
    if instance.capacitated:
        return FlowBound(None, None, "skipped")
    classes = flow_classes(instance, objective, params.max_classes)
    if deadline.expired():
        return FlowBound(None, None, "skipped", classes=len(classes))
    import highspy

    m = _build(instance, classes, params, plan, min_routes)
    best: float | None = None
    lp: float | None = None
    status = "rounds"
    rounds = 0
    while rounds < params.max_rounds:
        if deadline.expired() or not set_time_limit(m.h, deadline.at):
            status = "time_limit"
            break
        if not run(m.h):
            status = "time_limit"
            break
        rounds += 1
        if m.h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            log.debug("flow round %d: HiGHS ended %s", rounds, m.h.modelStatusToString(m.h.getModelStatus()))
            status = "time_limit"
            break
        sol = m.h.getSolution()
        lp = float(m.h.getInfo().objective_function_value) + m.const
        if deadline.expired():
            status = "time_limit"
            break
        lag, new = _price(m, instance, np.asarray(sol.row_dual), params.tol)
        cand = max(0.0, lp + lag - 1e-9 * max(1.0, abs(lp)))
        if best is None or cand > best:
            best = cand
            deadline.report(bound=best)
        added = sum(_add_line_arcs(m, instance, c, u, v) for c, u, v in new)
        log.debug("flow round %d: lp %.6g, lagrangian %.6g, %d arcs in, %d cuts", rounds, lp, lp + lag, added,
                  len(m.cuts))
        if added:
            continue
        if not params.cuts:
            status = "optimal"
            break
        if deadline.expired():
            status = "time_limit"
            break
        x = np.asarray(sol.col_value)
        cuts = _separate(m, x, params)
        odd = _separate_odd(m, x, params) if params.odd_cuts else []
        if not cuts and not odd and params.exact_cuts:
            cuts = _mincut(m, x, params, deadline)
        if not cuts and not odd:
            status = "optimal"
            break
        if cuts:
            _add_cuts(m, cuts)
        if odd:
            _add_odd(m, odd)
    return FlowBound(best, lp, status, rounds, m.n_cols - 4 * m.L * len(classes), len(m.cuts) + len(m.odd),
                     len(classes),
                     time.perf_counter() - t0)


def makespan_flow_bound(instance: Instance, deadline: Deadline | None = None, params: FlowParams | None = None,
                        plan: Solution | None = None, upper: float | None = None) -> FlowBound:
    r"""A makespan bound that scales: the flow LP's least idle distance, charged in the time LP.

    The combinatorial makespan bound charges each line only its least in-leg :math:`g_i`; the flow LP's
    distance bound is about twice their sum on large farms (510 lines: 23943 m against 12281 m). So:

    * m is the most machines such that a plan with fewer than m working machines cannot reach ``upper``
      (:func:`models.bounds.few_working_time`: their work speeds cannot cover the lines in time), 1 without
      ``upper``;
    * :func:`flow_bound` for distance with ``min_routes`` = m bounds the idle metres I of every plan in which
      at least m machines work;
    * :func:`models.bounds.idle_time_bound` (the time LP with the row "idle at least I" and at least m machines
      charged their least route) bounds their makespan.

    The optimum is then at least :math:`\min(\text{few\_working\_time}(m - 1), \text{idle\_time\_bound}(I))`,
    and wherever the flow LP stops its bound (a Lagrangian one) is valid, so is this. The time LP is solved
    once with I = 0 first: its time, twice over, is kept back from the flow LP for the last solve, and its
    value stands if that solve is stopped by the deadline (on 1881 lines and 20 machines it takes seconds).

    Returns
    -------
    FlowBound
        ``bound`` the makespan bound; ``lp`` the idle metres I; the rest is the distance flow bound's.
    """
    from models.bounds import few_working_time, idle_time_bound

    if instance.capacitated:
        return FlowBound(None, None, "skipped")
    deadline = Deadline() if deadline is None else deadline
    working = 1
    if upper is not None:
        while working < min(instance.n_machines, instance.n_lines) and few_working_time(instance, working) >= upper:
            working += 1
    t0 = time.perf_counter()
    alone = idle_time_bound(instance, 0.0, working, until=deadline.at)
    keep = 2.0 * (time.perf_counter() - t0) + 0.05
    if deadline.remaining() <= keep:
        return FlowBound(None, None, "skipped")
    sub = deadline.sub(1.0, seconds=deadline.remaining() - keep) if deadline.time_limit is not None else deadline
    fb = flow_bound(instance, "distance", sub, params, plan, min_routes=working)
    if fb.bound is None:
        return fb
    value = min(few_working_time(instance, working - 1),
                max(alone, idle_time_bound(instance, fb.bound, working, until=deadline.at)))
    log.debug("makespan flow bound %.6g: idle at least %.6g m with at least %d machines working", value, fb.bound,
              working)
    return dataclasses.replace(fb, bound=value, lp=fb.bound)
