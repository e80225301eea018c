r"""Makespan lower bound from a set-partitioning LP over machine routes (column generation).

For a time T let :math:`R_k(T)` be the routes machine k can drive within T.
A plan with makespan at most T picks at most one route per machine covering
every line, so the LP

.. math::

    z(T) = \min \sum_i s_i \quad\text{s.t.}\quad
    \sum_k \sum_{r \in R_k(T)} a_{ir} \lambda_r + s_i \ge 1 \ (\text{lines } i), \qquad
    \sum_{r \in R_k(T)} \lambda_r \le 1 \ (\text{machines } k), \qquad \lambda, s \ge 0

(a Dantzig-Wolfe reformulation of the fleet model with T fixed; :math:`a_{ir}`
how often r serves i) has :math:`z(T) = 0` whenever such a plan exists. So
:math:`z(T) > 0` proves :math:`t^* > T`. Its dual gives the certificate used
here: for any :math:`\pi \in [0, 1]^L`,

.. math::

    z(T) \ge \sum_i \pi_i - \sum_k \max\bigl(0, OP_k(\pi, T)\bigr)

(weak duality with :math:`\sigma_k = OP_k`, the orienteering optimum of
:mod:`models.makespan.pricing`; any upper bound on :math:`OP_k` -- ng-routes -- keeps
it valid, and enlarging :math:`R_k(T)` by non-elementary ng-routes only
lowers z). A positive right-hand side at the LP duals is a proof; it is
checked after every exact pricing round (Lagrangian / Farley bound), so a
proof may come before the column generation converges.

:math:`z(T)` is non-increasing in T, so the LP bound
:math:`T^*_{LP} = \inf\{T : z(T) = 0\}` is found by bisection between a
proven T (``lo``, the bound) and a T where the restricted master is already
feasible (``hi``; no pricing needed there). Columns are kept across the
bisection (a route is a column of every machine whose time allows it). A T
that could not be settled in time is an upper end too: while time is left the
bisection goes on halfway between it and ``lo`` (a lower T has a larger z,
so a weaker pricing bound may prove it). The certificate holds for any duals
and any budget, so a proof of T does not end at T: the same duals are read
above it (each machine priced once more with a larger horizon, the certificate
read on a grid of budgets up to about :math:`\theta - 1` above, theta the
master's value there) and
the bound is the largest T' they prove (``ColgenPolicy.up_rounds``); without
that, a proof at the bisection's first T, ``window`` below the plan, left
exactly that gap whenever the next T was not settled in time.

Machines at yards, with ready times: a route r of machine k runs from k's
start to k's end, :math:`t_k(r) = r_k + s_k(r) / v^v_k + W(r) / v^w_k`
(:func:`route_times`, the evaluator's formula), and the pricing of machine k
works on the budget :math:`T - r_k` from its start to its end. A machine
with no route in the LP (:math:`\sum_r \lambda_r = 0`) is not charged its
empty route: a relaxation, so z(T) and the bound stay valid (the
combinatorial bound the bisection starts from already holds
:math:`t^* \ge r_k + \tau_{k0} / v^v_k`, :func:`models.bounds.direct_bound`);
the plans of :func:`plan_from_columns` do charge it.

Capacitated instances: a route's time in the LP (:func:`route_times`, and
the pricing's) is its time without stops plus the least time of the stops its
demand needs (:class:`models.makespan.pricing.StopTerms`); as that is at most
its time with any stops, every plan within T is still a choice of columns
within T, and z(T) > 0 still proves :math:`t^* > T`. The LP's "feasible" and
the plans of :func:`plan_from_columns` and branch-and-price are then only
orders and assignments: :func:`models.makespan.bounds.makespan_bound` gives
them their stops before the evaluator scores them.
"""

from __future__ import annotations

import logging
import math
import time
from collections import deque
from dataclasses import dataclass, field, replace

import numpy as np

from instances.errors import EdvrpError
from instances.instance import Instance
from instances.stopping import Deadline, DeadlineReached, hard_stop
from models.highs import configured_highs, run
from models.makespan.pricing import EXACT, FULL, Pricer, PricingOutcome, PricingParams, Route, stop_terms

log = logging.getLogger(__name__)

@dataclass(frozen=True)
class ColgenPolicy:
    """The tuning of the column generation (frozen; bad values raise :class:`EdvrpError` naming the field).

    None of these changes what a proof means (every bound stays valid); they decide where the time goes.
    Shares are fractions of a deadline's time left (or, for ``final_share``, of the time a T started with).

    Attributes
    ----------
    proof_tol : float
        A Lagrangian certificate proves T only when it exceeds 1 by this much (relative, > 0); the proof
        attempts also aim their thresholds this far above the duals.
    smoothing : float
        Wentges dual smoothing: the weight of the earlier duals in the duals the heuristic prices at,
        in [0, 1) (0: no smoothing, the master's own duals only).
    proof_every : int
        While the heuristic still feeds the master, a (periodic) proof attempt every this many iterations
        (>= 1) ...
    proof_margin : float
        ... but only while theta is at least 1 + this (>= 0): then the cheap relaxation alone may prove T.
    heuristic_share : float
        Share of the time left one heuristic pricing call may use, in (0, 1].
    exact_share : float
        Share of the time left one machine's exact pricing may use in a non-final proof attempt, in (0, 1]
        (an attempt that runs out proves nothing but costs no more).
    final_share : float
        When this share of the time a T started with is left (or earlier, at a stall), the final proof
        attempt gets all of it, spread over the machines; in [0, 1] (0: only a stall triggers it, 1: every
        attempt is the final one). The bisection's T only; branch-and-price nodes have no final attempt.
    lower_share : float
        After a failed early final attempt, while more than this share of the deadline is left the T is
        left unknown and the bisection goes on below it; in [0, 1] (1: never, the T is worked on further).
    deep_cap : int
        A stalled master gets one heuristic round with this many times the heuristic's label cap
        (:attr:`models.makespan.pricing.PricingParams.heuristic_label_cap`), >= 1.
    partial : int
        Partial pricing: a heuristic round stops once this many machines gave columns (>= 1).
    grid : int
        Budgets T' in [lo, T] at which each proof attempt reads its certificate (>= 2; the last is T).
    grid_width_min, grid_width_max : float
        The grid spans T (1 - w) to T with w = 2 (theta - 1) clipped to [min, max] (a share of T;
        0 < min <= max < 1): a narrow grid keeps the pricing's pruning sharp.
    tail_gain, tail_iters : float, int
        Theta down by less than ``tail_gain`` (a share of theta, in [0, 1]) in ``tail_iters`` iterations
        (>= 1) is tailing off: a stall, the final attempt then.
    label_close : float
        A labelling that overflowed at this T runs again once the relaxation's bound is within this share
        above the threshold (>= 0; near convergence the completion bound prunes most labels).
    slack_cost : float
        Cost of a line's slack column in the master (> 1; far above any theta, so the LP stays feasible
        below the trip bound without a slack being cheaper than a route).
    up_rounds : int
        After a proof of T, at most this many readings of the same duals above T (>= 0; 0: none): each prices
        every machine once more with a larger horizon and reads the certificate on a grid from the largest T'
        proven so far up to :math:`T' (1 + w)`, w = theta - 1 clipped to [``grid_width_min``,
        ``grid_width_max``] (theta the master's value at T); the next reading starts where the last one
        proved its whole grid. Without it a proof ends at the T tried (the bisection's first T is ``window``
        below the plan: exactly that gap whenever the next T is not settled in time).
    up_share : float
        Share of the time left one reading above T may use, spread over the machines, in (0, 1].
    up_margin : float
        A reading above T only when theta exceeds 1 by at least this (>= 0), and while more than
        ``lower_share`` of the deadline is left.
    """

    proof_tol: float = 1e-6
    smoothing: float = 0.8
    proof_every: int = 15
    proof_margin: float = 2e-2
    heuristic_share: float = 0.1
    exact_share: float = 0.15
    final_share: float = 0.3
    lower_share: float = 0.1
    deep_cap: int = 10
    partial: int = 1
    grid: int = 32
    grid_width_min: float = 2e-3
    grid_width_max: float = 5e-2
    tail_gain: float = 2e-3
    tail_iters: int = 20
    label_close: float = 0.05
    slack_cost: float = 1e3
    up_rounds: int = 3
    up_share: float = 0.3
    up_margin: float = 1e-3

    def __post_init__(self) -> None:
        for name, low in (("proof_every", 1), ("deep_cap", 1), ("partial", 1), ("grid", 2), ("tail_iters", 1),
                          ("up_rounds", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise EdvrpError(f"{name}: must be an integer >= {low}, got {v!r}")
        # (name, low, high, low open, high open)
        ranges = (("proof_tol", 0.0, math.inf, True, True), ("smoothing", 0.0, 1.0, False, True),
                  ("proof_margin", 0.0, math.inf, False, True), ("heuristic_share", 0.0, 1.0, True, False),
                  ("exact_share", 0.0, 1.0, True, False), ("final_share", 0.0, 1.0, False, False),
                  ("lower_share", 0.0, 1.0, False, False), ("grid_width_min", 0.0, 1.0, True, True),
                  ("grid_width_max", 0.0, 1.0, True, True), ("tail_gain", 0.0, 1.0, False, False),
                  ("label_close", 0.0, math.inf, False, True), ("slack_cost", 1.0, math.inf, True, True),
                  ("up_share", 0.0, 1.0, True, False), ("up_margin", 0.0, math.inf, False, True))
        for name, low, high, low_open, high_open in ranges:
            v = getattr(self, name)
            number = not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
            if not number or (v <= low if low_open else v < low) or (v >= high if high_open else v > high):
                span = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
                raise EdvrpError(f"{name}: must be a finite number in {span}, got {v!r}")
            object.__setattr__(self, name, float(v))
        if self.grid_width_min > self.grid_width_max:
            raise EdvrpError(f"grid_width_min: must be at most grid_width_max ({self.grid_width_max:g}), "
                             f"got {self.grid_width_min:g}")


def route_times(instance: Instance, route: Route) -> np.ndarray:
    r"""Time of one route for every machine (the evaluator's formula), shape (M,).

    :math:`t_k = r_k + s_k / v^v_k + W / v^w_k` with :math:`s_k` the idle metres from machine k's
    start through the route to its end (the empty route: ``empty_idle[k]``), on machine k's own d
    (its distance profile's).

    Capacitated instances: the route has no stops here, and the time returned is the lower bound of
    :class:`models.makespan.pricing.StopTerms` on the time of the same order and entrances with any stops,
    :math:`t_k + \min(c^0_k + c_k n_k(D), c_k n_k(u_k + D))` for its demand D (:meth:`StopTerms.cost`, what the
    labelling charges; inf for a machine that cannot take one of its lines); the empty route makes no stop.
    """
    if not route:
        return instance.ready_s + instance.empty_idle / instance.idle_speed
    w = float(sum(instance.line_length[p] for p, _ in route))
    p0, e0 = route[0]
    s_k = np.empty(instance.n_machines)
    for q in range(instance.n_profiles):
        D = instance.profile_flat(q)
        s = 0.0
        prev = -1
        for p, e in route:
            if prev >= 0:
                s += D[prev, 2 * p + e]
            prev = 2 * p + 1 - e
        mine = instance.profiles == q
        s_k[mine] = s + D[instance.start_flat[mine], 2 * p0 + e0] + D[prev, instance.end_flat[mine]]
    t = instance.ready_s + s_k / instance.idle_speed + w / instance.work_speed
    stops = stop_terms(instance)
    if stops is not None:
        lines = [p for p, _ in route]
        load = float(instance.demand[lines].sum())
        t = t + np.array([float(stops.cost(load, k)) for k in range(instance.n_machines)])
        t[stops.banned[:, lines].any(axis=1)] = math.inf
    return t


@dataclass
class RoutePool:
    """Every route generated so far, with its per-machine times and coverage."""

    instance: Instance
    routes: list[Route] = field(default_factory=list)
    times: list[np.ndarray] = field(default_factory=list)
    index: dict[Route, int] = field(default_factory=dict)

    def add(self, route: Route) -> int:
        """Index of the route (added when new)."""
        route = tuple((int(p), int(e)) for p, e in route)
        i = self.index.get(route)
        if i is None:
            i = len(self.routes)
            self.index[route] = i
            self.routes.append(route)
            self.times.append(route_times(self.instance, route))
        return i

    def elementary(self, i: int) -> bool:
        r = self.routes[i]
        return len({p for p, _ in r}) == len(r)


class Master:
    """The restricted master LP (HiGHS): coverage rows, machine rows, slacks, route columns."""

    def __init__(self, instance: Instance, pool: RoutePool, seed: int = 0,
                 slack_cost: float = ColgenPolicy.slack_cost) -> None:
        import highspy

        self.instance = instance
        self.pool = pool
        self.L, self.M = instance.n_lines, instance.n_machines
        self.h, _ = configured_highs(False, 1, seed, None, None)
        h = self.h
        inf = highspy.kHighsInf
        L, M = self.L, self.M
        empty_i, empty_v = np.array([], np.int32), np.array([])
        h.addRows(L, np.ones(L), np.full(L, inf), 0, empty_i, empty_i, empty_v)
        h.addRows(M, np.zeros(M), np.full(M, inf), 0, empty_i, empty_i, empty_v)  # theta - sum lambda_k >= 0
        # theta, then a costly slack per line (keeps the LP feasible below the trip bound)
        h.addCol(1.0, 0.0, inf, M, np.arange(L, L + M, dtype=np.int32), np.ones(M))
        for i in range(L):
            h.addCol(slack_cost, 0.0, inf, 1, np.array([i], np.int32), np.array([1.0]))
        self.first = L + 1  # index of the first route column
        self.col_route: list[int] = []
        self.col_machine: list[int] = []
        self.col_time: list[float] = []
        self.in_master: set[int] = set()
        self.T = math.inf
        #: branching: forbidden[k, i] = machine k may not serve line i+1 (None: no branching)
        self.forbidden: np.ndarray | None = None
        #: branch-and-price: only elementary routes are usable columns
        self.elementary_only = False

    def _allowed(self, ridx: int, k: int) -> bool:
        if self.elementary_only and not self.pool.elementary(ridx):
            return False
        if self.forbidden is None:
            return True
        return not any(self.forbidden[k, p - 1] for p, _ in self.pool.routes[ridx])

    def add(self, ridx: int) -> int:
        """Add route ``ridx`` as a column of every machine; returns how many are usable at the current T."""
        if ridx in self.in_master:
            return 0
        self.in_master.add(ridx)
        route = self.pool.routes[ridx]
        counts: dict[int, int] = {}
        for p, _ in route:
            counts[p - 1] = counts.get(p - 1, 0) + 1
        rows = np.array(list(counts), np.int32)
        vals = np.array([float(v) for v in counts.values()])
        usable = 0
        for k in range(self.M):
            t = float(self.pool.times[ridx][k])
            ub = 1.0 if t <= self.T and self._allowed(ridx, k) else 0.0
            usable += ub > 0
            self.h.addCol(0.0, 0.0, ub, rows.size + 1, np.append(rows, self.L + k).astype(np.int32),
                          np.append(vals, -1.0))
            self.col_route.append(ridx)
            self.col_machine.append(k)
            self.col_time.append(t)
        return usable

    def set_T(self, T: float, forbidden: np.ndarray | None = None) -> None:
        """Columns usable at time T (and under the branching decisions ``forbidden``)."""
        self.T = T
        self.forbidden = forbidden
        n = len(self.col_time)
        if n:
            ok = np.asarray(self.col_time) <= T
            if (forbidden is not None and forbidden.any()) or self.elementary_only:
                bad_route = {}
                for c in np.flatnonzero(ok):
                    key = (self.col_route[c], self.col_machine[c])
                    if key not in bad_route:
                        bad_route[key] = not self._allowed(*key)
                    if bad_route[key]:
                        ok[c] = False
            idx = np.arange(self.first, self.first + n, dtype=np.int32)
            self.h.changeColsBounds(n, idx, np.zeros(n), ok.astype(float))

    def coverage(self, x: np.ndarray) -> np.ndarray:
        """x_ik = how much of line i machine k covers in the master solution x, shape (M, L)."""
        out = np.zeros((self.M, self.L))
        for c in np.flatnonzero(x > 1e-9):
            k = self.col_machine[c]
            for p, _ in self.pool.routes[self.col_route[c]]:
                out[k, p - 1] += x[c]
        return out

    def solve(self) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """(theta, pi >= 0, sigma >= 0, route-column values)."""
        h = self.h
        h.run()
        z = float(h.getInfo().objective_function_value)
        sol = h.getSolution()
        rd = np.asarray(sol.row_dual)
        pi = np.maximum(rd[:self.L], 0.0)
        sigma = np.maximum(rd[self.L:], 0.0)
        x = np.asarray(sol.col_value)[self.first:]
        self.last_x = x
        return z, pi, sigma, x

    def trimmed(self, T: float) -> list[Route]:
        """Warm start at a smaller T: the last solution's routes that no longer fit, shortened from either
        end until they fit their machine."""
        x = getattr(self, "last_x", None)
        out: list[Route] = []
        if x is None:
            return out
        for c in np.flatnonzero(x[:len(self.col_time)] > 1e-9):
            if self.col_time[c] <= T:
                continue
            k = self.col_machine[c]
            r = self.pool.routes[self.col_route[c]]
            for cut in (lambda q: q[:-1], lambda q: q[1:]):
                q = r
                while q and float(route_times(self.instance, q)[k]) > T:
                    q = cut(q)
                if q:
                    out.append(q)
        return out


@dataclass(frozen=True)
class ColgenParams:
    """Settings of :func:`lp_bound` (frozen; bad values raise :class:`EdvrpError` naming the field).

    What is asked of the bisection is here; how the column generation at each T spends its time is
    ``policy`` (:class:`ColgenPolicy`).
    """

    pricing: PricingParams = PricingParams()
    rel_tol: float = 1e-4        #: stop the bisection when hi - lo <= rel_tol * hi
    try_optimal: bool = True     #: first try to prove t* > hi (1 - opt_tol), i.e. that the start is optimal
    opt_tol: float = 1e-6
    trial_share: float = 0.15    #: share of the time left the optimality trial may use
    window: float = 3e-2         #: first bisection step below hi, as a share of hi (doubles while feasible)
    qroute: bool = True          #: proofs also from the bucketed ng relaxation (:meth:`Pricer.relaxed`)
    seed: int = 0
    policy: ColgenPolicy = ColgenPolicy()  #: the column generation's tuning (:class:`ColgenPolicy`)

    def __post_init__(self) -> None:
        for name, cls in (("pricing", PricingParams), ("policy", ColgenPolicy)):
            if not isinstance(getattr(self, name), cls):
                raise EdvrpError(f"{name}: must be a {cls.__name__}, got {getattr(self, name)!r}")
        for name in ("try_optimal", "qroute"):
            if not isinstance(getattr(self, name), bool):
                raise EdvrpError(f"{name}: must be true or false, got {getattr(self, name)!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise EdvrpError(f"seed: must be an integer, got {self.seed!r}")
        # (name, valid): the shares of hi and of the time that make sense
        for name, ok in (("rel_tol", lambda v: 0.0 <= v <= 1.0), ("opt_tol", lambda v: 0.0 <= v < 1.0),
                         ("trial_share", lambda v: 0.0 < v <= 1.0), ("window", lambda v: 0.0 < v < math.inf)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not ok(v):
                span = {"rel_tol": "[0, 1]", "opt_tol": "[0, 1)", "trial_share": "(0, 1]", "window": "(0, inf)"}[name]
                raise EdvrpError(f"{name}: must be a number in {span}, got {v!r}")


@dataclass(frozen=True)
class ColgenStats:
    """What :func:`lp_bound` did."""

    t_points: int
    iterations: int
    heuristic_rounds: int
    exact_rounds: int
    lagrangian_proofs: int
    relaxed_pricings: int         #: bucketed relaxations run in proof attempts
    columns: int
    routes: int
    max_labels: int
    pricing_cpu_s: float
    master_cpu_s: float


@dataclass(frozen=True)
class ColgenBound:
    """The LP bound: ``bound`` proven (t* > bound, or the ``lo`` it started from), ``lp_feasible_at`` the
    smallest T at which the restricted master was feasible (the LP bound is at most that)."""

    bound: float
    lp_feasible_at: float
    converged: bool
    stats: ColgenStats


class _Counters:
    def __init__(self) -> None:
        self.t_points = self.iterations = self.heur = self.exact = self.proofs = self.relaxed = 0
        self.overflowed: set[int] = set()  # machines whose exact labelling has overflowed
        self.max_labels = 0
        self.pricing = self.master = 0.0


def _feed(master: Master, routes: list[Route], pi: np.ndarray, sigma_k: float) -> int:
    """Add the routes that improve the master at its duals (prize above the machine's convexity dual); returns how
    many columns became usable."""
    return sum(master.add(master.pool.add(r)) for r in routes if sum(pi[p - 1] for p, _ in r) > sigma_k + 1e-9)


def _time_for_a_lower_T(deadline: Deadline, policy: ColgenPolicy) -> bool:
    """More than ``policy.lower_share`` of a finite deadline is left: an unsettled T leaves the rest to a lower
    one."""
    return deadline.time_limit is not None and deadline.remaining() > policy.lower_share * deadline.time_limit


@dataclass
class _ProofAttempt:
    """One proof attempt's reading: ``ok[j]`` when the duals prove :math:`t^* >` ``grid[j]``."""

    grid: np.ndarray
    ok: np.ndarray
    certificate: float  #: sum(pi) / sum_k max(thr_k, OP_k) at T (0 when a machine's pricing failed)
    new: int            #: columns the exact pricing added
    failed: bool        #: some machine's bound was not exact (overflow or out of time)
    coarse: bool = False  #: some machine's bound is a coarser one (a re-pricing ran out, or the relaxation)

    @property
    def converging(self) -> bool:
        """Every machine priced exactly and improving columns found: the master is short of columns, not of
        pricing power (so more column generation at this T can still prove it)."""
        return not self.failed and not self.coarse and self.new > 0


#: What the column generation at one T concluded: ``('feasible', theta, proven)``, ``('infeasible', certificate,
#: T)`` or ``('unknown', nan, proven)``, with ``proven`` the largest T' its proof attempts proved (-inf if none).
HorizonOutcome = tuple[str, float, float]


@dataclass
class HorizonState:
    """Where the column generation at one T stands: what its steps read and set between iterations."""

    lo: float                #: the largest T' known proven (each proof attempt's grid of budgets starts there)
    available: float         #: seconds this T started with (the final attempt's share is of it)
    thetas: deque[float]     #: the last ``tail_iters + 1`` master values (tailing off)
    proven: float = -math.inf  #: the largest T' the proof attempts proved on the way
    rot: int = 0             #: partial pricing starts from this machine
    since_proof: int = 0     #: iterations since the last proof attempt
    #: machines whose labelling overflowed at this T: the relaxation alone
    ng_failed: set[int] = field(default_factory=set)
    final_done: bool = False  #: the final proof attempt was made (until the column generation goes on)
    stalled: bool = False    #: no columns from any pricing, or theta tails off: the final attempt at once
    deep_done: bool = False  #: the thorough heuristic after a stall ran (once per T)
    last_cert: float = 0.0   #: the certificate before the last refinement of the relaxation
    #: the smoothed duals (pi, sigma) the heuristic prices at (None before the first iteration)
    smooth: tuple[np.ndarray, np.ndarray] | None = None

    def resume(self) -> None:
        """The column generation goes on at this T: the next stall or the clock brings another final attempt."""
        self.final_done = self.stalled = False
        self.thetas.clear()


class ColgenAtHorizon:
    """The column generation at one makespan target T: a plan within T, or a proof that there is none.

    Every route must fit T (the horizon); :meth:`run` iterates master and pricing until the master is
    feasible at T, a proof attempt proves :math:`t^* > T`, or T is left unknown. The master, the pricer
    and their columns are shared across the T of a bisection (and the nodes of branch-and-price).

    The policy (its numbers: ``params.policy``, :class:`ColgenPolicy`): heuristic pricing while it feeds the
    master; a periodic proof attempt every ``proof_every`` iterations while theta is well above 1
    (relaxation alone); the final attempt (labelling first, its time spread over the machines) when
    ``final_share`` of the time at this T is left, or earlier when the master stalls or theta tails off;
    after a failed early final attempt, ``'unknown'`` while ``lower_share`` of the deadline is left (the
    bisection then tries a lower T), unless every machine was priced exactly and columns came back (the
    master was short of columns, not the pricing of power: the column generation goes on, and the next stall
    brings another final attempt). A machine's bound in an attempt is the smaller of the labelling's and the
    relaxation's whenever both ran (two bounds of one :math:`OP_k`).

    Parameters
    ----------
    T : float
        The makespan target (seconds).
    master, pricer : Master, Pricer
        The restricted master and the pricing (shared across T).
    params : ColgenParams
    deadline : Deadline
        The time for this T.
    c : _Counters
        What the calls did (added to).
    forbidden : ndarray of bool, shape (M, L), optional
        ``forbidden[k, i]``: machine k may not serve line i+1 (branching).
    lo : float
        A T' already proven (the proof attempts' grids start there).
    final_share : float, optional
        When that share of the time at this T is left, or earlier when the master stalls or theta tails off,
        one proof attempt gets that share (labelling first); an early one that fails returns ``'unknown'``
        while ``policy.lower_share`` of the deadline is left, for the bisection to go lower. None: no final
        attempt (branch-and-price nodes).
    up_to : float
        After a proof of T, the same duals are read above T up to this T' (``policy.up_rounds``, each reading
        proving :math:`t^* > T'` on its own grid): the bisection's upper end (a plan's makespan). The default
        -inf: no reading above T (branch-and-price nodes).
    """

    def __init__(self, T: float, master: Master, pricer: Pricer, params: ColgenParams, deadline: Deadline,
                 c: _Counters, forbidden: np.ndarray | None = None, lo: float = 0.0,
                 final_share: float | None = None, up_to: float = -math.inf) -> None:
        self.T, self.master, self.pricer, self.params = T, master, pricer, params
        self.deadline, self.c, self.forbidden = deadline, c, forbidden
        self.final_share = final_share
        self.up_to = up_to
        self.policy = params.policy
        self.state = HorizonState(lo=lo, available=deadline.remaining(),
                                  thetas=deque(maxlen=params.policy.tail_iters + 1))

    def _forbidden(self, k: int) -> np.ndarray | None:
        return None if self.forbidden is None else self.forbidden[k]

    def _stoppable(self, pricing, *args, grid: np.ndarray | None = None, **kwargs) -> PricingOutcome:
        """``pricing(*args, grid=grid, **kwargs)`` (the pricer's ``price`` or ``relaxed``) stopped at this T's
        deadline wherever it is: its set-up (the zero-prize closure, a numpy loop over the lines: seconds at
        700 lines) polls no clock, and ran the column generation seconds past its time. A stopped pricing found
        nothing and proved nothing (an inexact outcome without routes: no bound is claimed from it); it only
        touches the pricer's ng-neighbourhoods and rates, which any partial update leaves valid.

        From :data:`models.bounds.TIMED_FROM_LINES` lines only, as the toolkit's other timers: below, the
        set-up takes milliseconds, and a timer landing in numba's first loading of the compiled kernels (a
        SystemError caused by the stop) would leave them to be loaded again."""
        from models.bounds import timed

        d = self.deadline
        stopped = PricingOutcome(0.0, [], False, 0, 0, None if grid is None else np.full(len(grid), -1.0))
        try:
            with hard_stop(d, isinstance(d, Deadline) and timed(self.master.instance)):
                return pricing(*args, grid=grid, **kwargs)
        except DeadlineReached:
            return stopped
        except SystemError as exc:  # the stop raised inside a compiled kernel's call
            if isinstance(exc.__cause__, DeadlineReached):
                return stopped
            raise

    def run(self) -> HorizonOutcome:
        """Iterate until T is settled or the time is out (:data:`HorizonOutcome`)."""
        self._warm_start()
        while not self.deadline.expired():
            outcome = self._iteration()
            if outcome is not None:
                return outcome
        return self._unknown()

    def _unknown(self) -> HorizonOutcome:
        return "unknown", math.nan, self.state.proven

    def _warm_start(self) -> None:
        """The master at T, with the routes of its last solution that no longer fit trimmed to fit."""
        master = self.master
        warm = master.trimmed(self.T)
        master.set_T(self.T, self.forbidden)
        for r in warm:
            master.add(master.pool.add(r))

    def _iteration(self) -> HorizonOutcome | None:
        """One master solve and heuristic round, and a proof attempt when one is due; None: go on at this T."""
        T, c, s, deadline = self.T, self.c, self.state, self.deadline
        z, pi, sigma = self._solve_master()
        if z <= 1.0 + 1e-9:
            return "feasible", z, s.proven
        self._observe(z)
        smooth = self._smoothed(pi, sigma)
        t0 = time.process_time()
        new = self._heuristic_round(pi, sigma, smooth)
        c.pricing += time.process_time() - t0
        s.since_proof += 1
        final = self._final_due()
        if new and not final and not self._periodic_due(z):
            log.debug("T=%.6g it %d: theta=%.6f, %d columns", T, c.iterations, z, new)
            return None
        s.since_proof = 0
        if final:
            log.debug("T=%.6g: the final proof attempt (%s, %.3g s left)", T, "stalled" if s.stalled
                      else "time", deadline.remaining())
        s.final_done = s.final_done or final
        if deadline.expired():
            return self._unknown()
        attempt = self._proof_attempt(z, pi, sigma, final=final, periodic=new > 0 and not final)
        new += attempt.new
        log.debug("T=%.6g: theta=%.6g certificate=%.6g new=%d", T, z, attempt.certificate, new)
        return self._after_attempt(attempt, new, pi, sigma, final)

    def _solve_master(self) -> tuple[float, np.ndarray, np.ndarray]:
        """The restricted master at T: (theta, pi, sigma)."""
        self.c.iterations += 1
        t0 = time.process_time()
        z, pi, sigma, _ = self.master.solve()
        self.c.master += time.process_time() - t0
        return z, pi, sigma

    def _smoothed(self, pi: np.ndarray, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wentges-style smoothing: the heuristic prices at a convex combination of these and the earlier duals
        (less oscillation); only columns that improve the master at its own duals are kept."""
        s, a = self.state, self.policy.smoothing
        s.smooth = (pi, sigma) if s.smooth is None else (a * s.smooth[0] + (1 - a) * pi,
                                                         a * s.smooth[1] + (1 - a) * sigma)
        return s.smooth

    def _grid(self, z: float) -> np.ndarray:
        """The budgets a proof attempt at theta ``z`` reads its certificate at: from the largest T' proven (or
        T (1 - w), w = 2 (z - 1) clipped to the policy's widths, if higher) to T."""
        T, policy, lo = self.T, self.policy, self.state.lo
        width = min(policy.grid_width_max, max(policy.grid_width_min, 2.0 * (z - 1.0)))
        return np.linspace(max(lo, T * (1.0 - width)), T, policy.grid) if lo < T else np.array([T])

    def _thresholds(self, pi: np.ndarray, sigma: np.ndarray) -> np.ndarray:
        r"""Each machine's proof threshold :math:`thr_k = \sigma_k \sum\pi / ((1 + 2\,tol) \sum\sigma)`."""
        scale = float(pi.sum()) / (1.0 + 2 * self.policy.proof_tol)
        return sigma * scale / max(float(sigma.sum()), 1e-300)

    def _periodic_due(self, z: float) -> bool:
        """A periodic proof attempt while the heuristic still feeds the master: every ``proof_every`` iterations
        while theta is well above 1 (the cheap relaxation may prove T then)."""
        return self.state.since_proof >= self.policy.proof_every and z >= 1.0 + self.policy.proof_margin

    def _after_attempt(self, attempt: _ProofAttempt, new: int, pi: np.ndarray, sigma: np.ndarray,
                       final: bool) -> HorizonOutcome | None:
        """What a proof attempt that found ``new`` columns settles: T proven, or left unknown, or (None) the
        column generation goes on at T."""
        T, s = self.T, self.state
        if attempt.ok[-1]:
            self.c.proofs += 1
            return "infeasible", attempt.certificate, max(T, self._upward(pi, sigma))
        if attempt.ok.any():
            # the same duals prove a smaller T' (OP_k(pi, T') <= the threshold there)
            s.lo = max(s.lo, float(attempt.grid[np.flatnonzero(attempt.ok)[-1]]))
            s.proven = max(s.proven, s.lo)
            log.debug("T=%.6g: the duals prove T'=%.6g", T, s.lo)
        if final and attempt.converging:
            # every machine priced exactly and the labelling found improving columns: the stall was the
            # heuristic's, not the bound's; go on at this T (another final attempt at the next stall)
            log.debug("T=%.6g: the exact pricing gave %d columns: the column generation goes on", T, attempt.new)
            s.resume()
            return None
        if final and _time_for_a_lower_T(self.deadline, self.policy):
            # an early final attempt (a stall) did not prove T: the time left is better spent on a lower T,
            # where theta is higher and the relaxation may suffice, than on more attempts at the same duals
            return self._unknown()
        if self._refined(attempt, new):
            return None  # the relaxation's walks gave nothing new: its merged labels were too coarse
        return self._after_no_proof(new, pi, sigma)

    def _refined(self, attempt: _ProofAttempt, new: int) -> bool:
        """A finer relaxation, while it tightens the certificate and the attempt gave no columns (past its slot
        limit a finer one is the same): whether it was refined."""
        s = self.state
        # (refine() last: it changes the pricer)
        if (not new and s.ng_failed and not attempt.failed
                and attempt.certificate > s.last_cert * (1.0 + 1e-9) and self.pricer.refine()):
            s.last_cert = attempt.certificate
            log.debug("T=%.6g: finer relaxation (ng %d, %d buckets)", self.T, self.pricer.relax_ng,
                      self.pricer.buckets)
            return True
        return False

    def _after_no_proof(self, new: int, pi: np.ndarray, sigma: np.ndarray) -> HorizonOutcome | None:
        """No proof and no refinement: go on while columns come (the thorough heuristic round once, when the
        attempt gave none), the final attempt at an early stall, else T is left unknown."""
        s, deadline = self.state, self.deadline
        if not new and not s.deep_done and not deadline.expired():
            new += self._deep_round(pi, sigma)
        if not new and self.final_share is not None and not s.final_done and not deadline.expired():
            # the master stalled early: the duals will not get better, so the final attempt now (returning
            # without one would give up this T untried)
            s.stalled = True
            return None
        if not new:
            return self._unknown()  # out of time or labels, or a numerical corner
        return None

    def _observe(self, z: float) -> None:
        """Record theta; tailing off (down by less than ``tail_gain`` in ``tail_iters`` iterations) is a stall
        too: the heuristic's columns no longer move the duals, so the final attempt gets the time the tail would
        take."""
        n = self.policy.tail_iters
        self.state.thetas.append(z)
        tailing = len(self.state.thetas) > n and z > (1.0 - self.policy.tail_gain) * self.state.thetas[-1 - n]
        self.state.stalled = self.state.stalled or tailing

    def _final_due(self) -> bool:
        """The last share of the time (or a stall): one proof attempt now, with that share spread over the
        machines (near the end the duals are the best they will be; a share of the time left each would starve
        them)."""
        s = self.state
        return (self.final_share is not None and not s.final_done and self.deadline.time_limit is not None
                and (s.stalled or self.deadline.remaining() <= self.final_share * s.available))

    def _heuristic_round(self, pi: np.ndarray, sigma: np.ndarray,
                         smooth: tuple[np.ndarray, np.ndarray]) -> int:
        """Heuristic pricing at the smoothed duals, then (when they gave nothing) at the master's own; partial
        pricing from a rotating machine, stopping once ``partial`` machines fed the master. Returns the number
        of usable columns added."""
        M = self.master.M
        new = 0
        for duals in ((smooth, (pi, sigma)) if self.policy.smoothing > 0 else ((pi, sigma),)):
            self.c.heur += 1
            fed = 0
            for j in range(M):
                k = (self.state.rot + j) % M
                out = self._stoppable(self.pricer.price, k, duals[0], float(duals[1][k]), self.T, FULL,
                                      self._forbidden(k),
                                      max_seconds=self.policy.heuristic_share * self.deadline.remaining())
                got = _feed(self.master, out.routes, pi, float(sigma[k]))
                new += got
                fed += got > 0
                if fed >= self.policy.partial:
                    break
            self.state.rot += 1
            if new:
                break
        return new

    def _deep_round(self, pi: np.ndarray, sigma: np.ndarray) -> int:
        """The master stalled: one thorough heuristic round (``deep_cap`` times the labels) for every machine, the
        usual pricing having missed improving columns the exact one could not afford to find."""
        self.state.deep_done = True
        new = 0
        for k in range(self.master.M):
            out = self._stoppable(self.pricer.price, k, pi, float(sigma[k]), self.T, FULL, self._forbidden(k),
                                  max_seconds=self.policy.heuristic_share * self.deadline.remaining(),
                                    label_cap=self.policy.deep_cap * self.pricer.params.heuristic_label_cap)
            new += _feed(self.master, out.routes, pi, float(sigma[k]))
        log.debug("T=%.6g: stalled, the thorough heuristic gave %d columns", self.T, new)
        return new

    def _proof_attempt(self, z: float, pi: np.ndarray, sigma: np.ndarray, final: bool,
                       periodic: bool, upward: np.ndarray | None = None) -> _ProofAttempt:
        r"""Bound every machine's orienteering value at the duals, on a grid of budgets just below T (or, with
        ``upward``, on that grid above T: each machine priced with its last budget as the horizon, the time
        ``policy.up_share`` of what is left, spread over the machines).

        :math:`\theta^* \ge \sum \pi / \sum_k OP_k(\pi)` and :math:`\sum \pi = \theta_{RMP}`, so it suffices
        that no route of machine k beats :math:`\sigma_k \theta_{RMP} / (1 + 2\,tol)`: a raised threshold
        prunes far more labels than :math:`\sigma_k`; a route above it is an improving column instead.
        """
        M, c, deadline, policy = self.master.M, self.c, self.deadline, self.policy
        t0 = time.process_time()
        c.exact += 1
        # budgets just below T (a narrow grid keeps the pricing's join pruning sharp)
        grid = self._grid(z) if upward is None else upward
        thresholds = self._thresholds(pi, sigma)
        totals = np.zeros(grid.size)
        failed = coarse = False
        new = 0
        # the final attempt's time: the final share of the deadline (an early one leaves the rest to a lower T)
        if upward is not None:
            left = deadline.sub(policy.up_share)
        elif final and self.final_share is not None:
            left = deadline.sub(1.0, seconds=self.final_share * self.state.available)
        else:
            left = deadline
        for n_done, k in enumerate(np.argsort(sigma, kind="stable")):
            k = int(k)
            thr = float(thresholds[k])
            share = 1.0 / (M - n_done) if (final or upward is not None) else policy.exact_share
            out, precise = self._machine_bound(k, pi, thr, grid, share, left, final, periodic)
            if not out.exact or deadline.expired() or out.front is None:
                failed = True
                break
            for r in out.routes:
                new += self.master.add(self.master.pool.add(r))
            coarse = coarse or not precise
            totals += np.maximum(max(thr, 0.0), out.front)
        c.pricing += time.process_time() - t0
        ok = np.zeros(grid.size, dtype=bool) if failed else float(pi.sum()) > (1.0 + policy.proof_tol) * totals
        cert = float(pi.sum()) / totals[-1] if (not failed and totals[-1] > 0) else 0.0
        return _ProofAttempt(grid, ok, cert, new, failed, coarse)

    def _upward(self, pi: np.ndarray, sigma: np.ndarray) -> float:
        r"""T is proven: read the same duals above it; returns the largest T' proven (T when none above).

        The certificate holds for any :math:`\pi \ge 0` and any budget: with :math:`\sigma'_k = \max(thr_k,
        OP_k(\pi, T'))` the pair :math:`(\pi, \sigma')` is dual feasible for the LP at T', so
        :math:`\theta^*(T') \ge \sum \pi / \sum_k \sigma'_k` and a ratio above 1 proves :math:`t^* > T'`.
        The proof of T says no route of machine k within T beats :math:`thr_k = \sigma_k \theta / (1 + 2\,tol)`
        (:math:`\theta = \sum\pi` the master's value) while its columns reach :math:`\sigma_k`: a margin of
        :math:`\theta - 1`, and with prizes roughly proportional to the budget the same duals may prove up to
        about :math:`T\theta`. So each machine is priced once more with the horizon
        :math:`T' (1 + w)`, w = :math:`\theta - 1` clipped to [``grid_width_min``, ``grid_width_max``], and its
        front read on a grid from the largest T' proven (columns longer than T are kept in the pool for a
        larger T); up to ``policy.up_rounds`` readings while each proves its whole grid, the margin is at least
        ``policy.up_margin`` and more than ``policy.lower_share`` of the deadline is left.
        """
        policy, proven, theta = self.policy, self.T, float(pi.sum())
        width = min(policy.grid_width_max, max(policy.grid_width_min, theta - 1.0))
        for _ in range(policy.up_rounds):
            top = min(self.up_to, proven * (1.0 + width))
            # a margin below up_margin lifts the bound by no more than about that: not worth a round of exact
            # pricing, nor is the last share of the deadline (the bisection's next T has it)
            if (theta - 1.0 < policy.up_margin or top <= proven * (1.0 + 1e-9) or self.deadline.expired()
                    or (self.deadline.time_limit is not None and not _time_for_a_lower_T(self.deadline, policy))):
                break
            grid = np.linspace(proven, top, policy.grid)
            attempt = self._proof_attempt(theta, pi, sigma, final=False, periodic=False, upward=grid)
            if attempt.ok.any():
                proven = max(proven, float(grid[np.flatnonzero(attempt.ok)[-1]]))
            log.debug("T=%.10g: read above it up to %.10g: proven %.10g (theta %.6g)", self.T, top, proven, theta)
            if not attempt.ok[-1]:
                break
        return proven

    def _machine_bound(self, k: int, pi: np.ndarray, thr: float, grid: np.ndarray, share: float,
                       left: Deadline, final: bool, periodic: bool) -> tuple[PricingOutcome, bool]:
        """An upper bound on machine k's best prize above ``thr`` on ``grid`` (exact unless it failed), and
        whether it is the labelling's own (not the relaxation's nor a re-pricing's that ran out).

        The ng labelling, and where it overflows the bucketed relaxation (never overflows, weaker, and slower
        than a labelling that does not overflow); for a machine whose labelling has overflowed before the
        relaxation goes first (when it leaves nothing above the threshold the labelling could not do better),
        and after an overflow at this T the relaxation alone. A periodic attempt (the heuristic still feeds the
        master) uses the relaxation alone too: at duals far from converged the labelling runs out of work, and
        the time it took (half the column generation's on F6M3) is better spent converging; the labelling runs
        at a stall and in the final attempt (there first). The labelling gets ``share`` of ``left``.
        """
        c, pricer, fk = self.c, self.pricer, self._forbidden(k)
        horizon = max(self.T, float(grid[-1]))  # above T when the grid is (a reading above a proven T)
        out = None
        precise = False
        w0 = time.perf_counter()
        if self.params.qroute and (k in c.overflowed or periodic) and not final:
            out = self._stoppable(pricer.relaxed, k, pi, thr, horizon, fk, grid=grid)
            c.relaxed += 1
        w1 = time.perf_counter()
        # ... and a labelling that overflowed at this T is tried again once the relaxation is close to the
        # threshold: near convergence the completion bound prunes most labels
        rel = out.front[-1] if (out is not None and out.exact and out.front is not None) else None
        close = rel is not None and rel <= (1.0 + self.policy.label_close) * max(thr, 0.0)
        if out is None or not out.exact or (out.front is not None and out.front[-1] >= 0 and not periodic
                                            and (k not in self.state.ng_failed or close or final)):
            # the completion table only for machines whose labelling has overflowed (elsewhere it costs more
            # than it saves)
            ng = self._stoppable(pricer.price, k, pi, thr, horizon, EXACT, fk, max_seconds=share * left.remaining(),
                                 grid=grid, completion=k in c.overflowed or final)
            c.max_labels = max(c.max_labels, ng.labels)
            log.debug("T=%.6g machine %d: relaxed %.2f s, labelling %.2f s (%s, %d labels)", self.T, k, w1 - w0,
                      time.perf_counter() - w1, "overflow" if not ng.exact else "ran out" if ng.ran_out else "exact",
                      ng.labels)
            if not ng.exact or ng.ran_out:  # a re-pricing that ran out: a bound, but a coarser one
                c.overflowed.add(k)
                self.state.ng_failed.add(k)
                if out is None and self.params.qroute and not self.deadline.expired():
                    out = self._stoppable(pricer.relaxed, k, pi, thr, horizon, fk, grid=grid)
                    c.relaxed += 1
            precise = ng.exact and not ng.ran_out
            if ng.exact and out is not None and out.exact:
                out = ng.tightened(out)  # two bounds of one OP_k: the smaller holds
            elif ng.exact or out is None or not out.exact:
                out = ng
        return out, precise


class MakespanLP:
    """The set-partitioning LP of one instance: route pool, master, pricer; bisections reuse the columns."""

    def __init__(self, instance: Instance, params: ColgenParams = ColgenParams(),
                 symmetric: bool | None = None) -> None:
        if symmetric is None:
            from models.mip.endpoints import is_symmetric  # the one symmetry check

            symmetric = is_symmetric(instance)
        self.instance = instance
        self.params = params
        self.pool = RoutePool(instance)
        self.master = Master(instance, self.pool, params.seed, params.policy.slack_cost)
        self.pricer = Pricer(instance, symmetric, params.pricing)
        self.exact_pricer: Pricer | None = None
        self.counters = _Counters()
        for i in range(1, instance.n_lines + 1):  # single-line routes keep every line coverable
            for e in (0, 1):
                self.master.add(self.pool.add(((i, e),)))

    def add_routes(self, routes: list[Route]) -> None:
        """Add columns (e.g. a plan's routes)."""
        for r in routes:
            if r:
                self.master.add(self.pool.add(tuple(r)))

    def stats(self) -> ColgenStats:
        c = self.counters
        return ColgenStats(c.t_points, c.iterations, c.heur, c.exact, c.proofs, c.relaxed, len(self.master.col_time),
                           len(self.pool.routes), c.max_labels, round(c.pricing, 3), round(c.master, 3))

    def bisect(self, lo: float, hi: float, deadline: Deadline) -> ColgenBound:
        """Bisect on T between ``lo`` (a valid bound) and ``hi`` (a T at which the master is feasible,
        e.g. a plan's makespan once its routes are columns); see :func:`lp_bound`."""
        params = self.params
        c = self.counters
        converged = False
        # first the optimality proof just below hi when asked (cheap to refute: the start plan is almost
        # feasible there), then bisection with a window below hi that doubles after each feasible T
        trial = hi * (1.0 - 0.5 * params.opt_tol) if params.try_optimal else None
        window = params.window * hi
        cap = math.inf  # the smallest T left unknown: the next T stays below it
        while not deadline.expired():
            if trial is not None and trial > lo:
                T, trial = trial, None
            elif hi - lo <= params.rel_tol * hi:
                converged = True
                break
            elif cap - lo <= params.rel_tol * hi:
                break
            else:
                T = min(max(0.5 * (lo + hi), hi - window), 0.5 * (lo + cap))
            c.t_points += 1
            # the optimality trial gets a small share: on large instances it is rarely provable
            is_trial = T >= hi * (1.0 - params.opt_tol)
            dl = deadline.sub(params.trial_share) if is_trial else deadline
            status, cert, below = ColgenAtHorizon(T, self.master, self.pricer, params, dl, c, lo=lo,
                                                   final_share=params.policy.final_share, up_to=hi).run()
            lo = max(lo, below)
            log.info("colgen T=%.6g: %s (certificate %.3g), bracket [%.6g, %.6g], %d routes", T, status, cert, lo,
                     hi, len(self.pool.routes))
            if status == "feasible":
                if T < hi - 0.5 * window:
                    window *= 2.0
                hi = T
            elif status == "infeasible":
                lo = max(lo, T)  # (and the readings above T: ``below`` then is the largest T' proven)
            elif not is_trial:
                if not _time_for_a_lower_T(deadline, params.policy):
                    break
                cap = T  # time is left (an early final attempt failed): halfway down to the bound
        return ColgenBound(lo, hi, converged, self.stats())

    def branch_and_price(self, T: float, deadline: Deadline, max_nodes: int = 100_000
                         ) -> tuple[str, tuple[Route, ...] | None, int]:
        r"""Is there a plan with makespan at most T? Depth-first branch-and-price on the machine of a line.

        Each node is the LP at T with some lines forbidden to some machines
        (pricing and columns both obey it). A node whose LP is proven
        infeasible (:math:`\theta^* > 1`) is pruned; otherwise the master's
        point gives :math:`x_{ik}` (how much of line i machine k covers):
        integral with one elementary route per machine is a plan; else the
        most fractional :math:`x_{ik}` is branched on (child 1: only k may
        serve i, explored first; child 2: k may not).

        Returns
        -------
        (status, routes, nodes)
            ``infeasible`` (proof: t* > T), ``feasible`` (routes: a plan with
            makespan <= T by the evaluator's formula), or ``unknown`` (out of
            time or nodes, or a node the branching cannot split).
        """
        M, L = self.master.M, self.master.L
        stack = [np.zeros((M, L), dtype=bool)]
        nodes = 0
        if self.exact_pricer is None:  # elementary routes only: an integral master point is then a plan
            self.exact_pricer = Pricer(self.instance, self.pricer.symmetric,
                                       replace(self.params.pricing, elementary=True))
        pricer = self.exact_pricer
        self.master.elementary_only = True
        try:
            while stack:
                if deadline.expired() or nodes >= max_nodes:
                    return "unknown", None, nodes
                F = stack.pop()
                nodes += 1
                if F.all(axis=0).any():
                    continue  # some line has no machine left
                at_T = ColgenAtHorizon(T, self.master, pricer, self.params, deadline, self.counters, F, lo=T)
                status, _, _ = at_T.run()
                if status == "infeasible":
                    continue
                if status != "feasible":
                    return "unknown", None, nodes
                _, _, _, x = self.master.solve()
                plan = self._integral_plan(x, T)
                if plan is not None:
                    return "feasible", plan, nodes
                cov = self.master.coverage(x)
                frac = np.where(F, -1.0, np.minimum(cov, 1.0) * (1.0 - np.minimum(cov, 1.0)))
                k, i = np.unravel_index(int(np.argmax(frac)), frac.shape)
                if frac[k, i] <= 1e-9:
                    # integral coverage without a plan: a repeated line (ng column) or a double cover;
                    # branch on a machine that covers a doubly covered line, else give up
                    dbl = np.flatnonzero(cov.sum(axis=0) > 1.0 + 1e-6)
                    if dbl.size == 0:
                        return "unknown", None, nodes
                    i = int(dbl[0])
                    k = int(np.flatnonzero(cov[:, i] > 1e-9)[0])
                forbid = F.copy()
                forbid[k, i] = True
                assign = F.copy()
                others = np.ones(M, dtype=bool)
                others[k] = False
                assign[others, i] = True
                stack.append(forbid)
                stack.append(assign)
            return "infeasible", None, nodes
        finally:
            self.master.elementary_only = False
            self.master.set_T(self.master.T, None)

    def _integral_plan(self, x: np.ndarray, T: float) -> tuple[Route, ...] | None:
        """One elementary route per machine covering every line once, each within T; else None."""
        m = self.master
        routes: list[Route] = [()] * m.M
        seen = np.zeros(m.L, dtype=int)
        for c in np.flatnonzero(x > 1e-6):
            if x[c] < 1 - 1e-6:
                return None
            k = m.col_machine[c]
            if routes[k]:
                return None
            ridx = m.col_route[c]
            if not self.pool.elementary(ridx) or m.col_time[c] > T * (1 + 1e-12):
                return None
            routes[k] = self.pool.routes[ridx]
            for p, _ in routes[k]:
                seen[p - 1] += 1
        if (seen != 1).any():
            return None
        return tuple(routes)


def lp_bound(instance: Instance, lo: float, hi: float, start_routes: list[Route], deadline: Deadline,
             params: ColgenParams = ColgenParams(), symmetric: bool | None = None) -> tuple[ColgenBound, MakespanLP]:
    """Bisect on T for the LP bound between ``lo`` (a valid bound) and ``hi`` (a plan's makespan).

    Parameters
    ----------
    lo : float
        A valid lower bound (the search never reports less).
    hi : float
        The makespan of the plan whose routes are ``start_routes`` (the
        master is feasible there).
    start_routes : list of routes
        Initial columns (a plan's routes; more are welcome).
    deadline : Deadline
        Stops the search; the bound proven so far is returned.

    Returns
    -------
    (ColgenBound, MakespanLP)
        ``bound`` >= lo, valid; ``lp_feasible_at`` <= hi; the LP object (its
        pool for price-and-branch, or another bisection).
    """
    lp = MakespanLP(instance, params, symmetric)
    lp.master.set_T(hi)
    lp.add_routes(start_routes)
    return lp.bisect(lo, hi, deadline), lp


@dataclass(frozen=True)
class ColumnPlan:
    """A plan read from the column MIP: one route per machine and its makespan (the evaluator's formula)."""

    routes: tuple[Route, ...]
    value: float
    optimal: bool          #: optimal among the pool's columns (not a proof for the instance)
    columns: int


def plan_from_columns(instance: Instance, pool: RoutePool, ub: float, deadline: Deadline,
                      lb: float = 0.0, seed: int = 0) -> ColumnPlan | None:
    r"""Price-and-branch: the best plan made of the pool's elementary routes (HiGHS MIP).

    .. math::

        \min T \quad\text{s.t.}\quad \sum_{k, r \ni i} x_{rk} = 1 \ (i), \qquad
        \sum_r x_{rk} \le 1 \ (k), \qquad T \ge \sum_r t_k(r) x_{rk} \ (k), \qquad
        \text{lb} \le T \le \text{ub},

    over routes r of the pool with :math:`t_k(r) \le` ub. Returns None when
    no plan within ub is found in time.
    """
    import highspy

    L, M = instance.n_lines, instance.n_machines
    cols: list[tuple[int, int, float]] = []
    for i, r in enumerate(pool.routes):
        if not r or not pool.elementary(i):
            continue
        for k in range(M):
            t = float(pool.times[i][k])
            if t <= ub:
                cols.append((i, k, t))
    if not cols or deadline.remaining() <= 0.05:
        return None
    h, _ = configured_highs(False, 1, seed, 1e-6, None)
    inf = highspy.kHighsInf
    empty_i, empty_v = np.array([], np.int32), np.array([])
    h.addRows(L, np.ones(L), np.ones(L), 0, empty_i, empty_i, empty_v)
    h.addRows(M, np.full(M, -inf), np.ones(M), 0, empty_i, empty_i, empty_v)
    empty_t = route_times(instance, ())
    # T - sum_r (t - E_k) x >= E_k: a machine without a route still drives its empty route
    h.addRows(M, empty_t, np.full(M, inf), 0, empty_i, empty_i, empty_v)
    h.addCol(1.0, max(0.0, lb), ub, M, np.arange(L + M, L + 2 * M, dtype=np.int32), np.ones(M))
    for i, k, t in cols:
        rows = [p - 1 for p, _ in pool.routes[i]] + [L + k, L + M + k]
        vals = [1.0] * len(pool.routes[i]) + [1.0, -(t - float(empty_t[k]))]
        h.addCol(0.0, 0.0, 1.0, len(rows), np.array(rows, np.int32), np.array(vals))
    n = len(cols)
    h.changeColsIntegrality(n, np.arange(1, n + 1, dtype=np.int32), np.full(n, highspy.HighsVarType.kInteger))
    left = deadline.remaining()  # (works for any Deadline look-alike, e.g. a CPU-second one)
    if left <= 0:
        return None
    if math.isfinite(left):
        h.setOptionValue("time_limit", max(0.05, 0.9 * left))
    if not run(h):
        return None  # abandoned after an interrupt (h must not be used again)
    info = h.getInfo()
    if info.primal_solution_status != 2:
        return None
    x = np.asarray(h.getSolution().col_value)
    routes: list[Route] = [()] * M
    for c, (i, k, _) in enumerate(cols):
        if x[c + 1] > 0.5:
            routes[k] = pool.routes[i]
    value = max(float(route_times(instance, r)[k]) for k, r in enumerate(routes))
    return ColumnPlan(tuple(routes), value, h.getModelStatus() == highspy.HighsModelStatus.kOptimal, n)


__all__ = ["lp_bound", "MakespanLP", "plan_from_columns", "ColumnPlan", "ColgenParams", "ColgenStats", "ColgenBound",
           "ColgenPolicy", "RoutePool", "Master", "route_times"]
