r"""The EDVRP as an OR-Tools routing model, entrances duplicated via disjunctions.

Nodes
-----
Routing node 0 is the depot; line i (1..L) has two *direction nodes*
``2i-1`` = (i, 0) (entered at entrance 0, left at 1) and ``2i`` = (i, 1)
(entered at 1, left at 0). Each pair forms one ``AddDisjunction`` without a
penalty, which OR-Tools makes mandatory with max_cardinality 1: exactly one
direction of every line is visited. One vehicle per machine, all starting and
ending at the depot; a vehicle that goes straight from start to end is a
machine that stays home (cost 0).

Machines at yards: yard y (node L+y of the instance) is routing node
``2L + y``; vehicle k starts at the routing node of its start and ends at
that of its end (``RoutingIndexManager`` with per-vehicle starts and ends), a
vehicle going straight from start to end costs its empty route
:math:`d_{\sigma_k \omega_k 0 0}`, and a depot or yard that is no vehicle's
start or end is switched off (never visited). Ready times fix each vehicle's
start cumul of the time dimension to :math:`r_k`, so its end cumul is
:math:`t_k`.

Arcs
----
The idle distance of arc (i, e) -> (j, f) is :math:`a_{uv} = d_{i j \bar e f}`
(with the depot's single point for i = 0 or j = 0), so a route's arc sum is
exactly the evaluator's :math:`s_k`. The work on line j is folded into the
arcs *entering* (j, f) where the objective depends on the machine:

* distance: cost :math:`a_{uv}` (work is constant and left out);
* fuel: per-vehicle cost :math:`a_{uv} c^v_k / v^v_k + l_j c^w_k / v^w_k`;
* time (makespan): a dimension with per-vehicle transits
  :math:`a_{uv} / v^v_k + l_j / v^w_k`, slack 0, start cumul fixed to 0, so
  the vehicle's end cumul is :math:`t_k`; ``SetGlobalSpanCostCoefficient``
  charges :math:`\max_k t_k`. Arc costs carry a small idle-distance
  tie-breaker (guided local search works on arc costs; span alone stalls).

With distance profiles (:attr:`Instance.has_profiles`) every vehicle's arcs use its own
profile's :math:`d^{p_k}`: per-vehicle arc costs (one matrix per profile for distance) and
per-vehicle transits; the makespan's tie-breaker uses the minimum over profiles.

Integer scaling
---------------
OR-Tools costs are int64. Each quantity is divided by a resolution ``q`` and
rounded: by default 1 mm for distance, 1 ms for time, 1 µL for fuel, coarsened
by powers of ten only when the largest possible plan value over ``q`` would
exceed :data:`MAX_SCALED` (1e12), and refined by powers of ten (within that
headroom) while the median positive cost spans fewer than :data:`MIN_UNITS`
units (an instance in sub-millimetre units). The rounding error of one plan is
at most (L + M) q / 2. Every returned plan is re-scored in floats by
:func:`instances.evaluate.evaluate`; the model's integer objective is never
reported as a value.

Status ``optimal`` is reported only when it holds for the instance as given:
OR-Tools said ``ROUTING_OPTIMAL`` (a proof about its integer problem) and
either the scaling is exact (every scaled cost an integer, no makespan
tie-breaker) or the combinatorial lower bound meets the plan's value;
otherwise the status is ``feasible``.

Capacity
--------
On a capacitated instance (``instance.capacitated``) the model plans the refill
stops itself. Each refill site r (:attr:`~instances.instance.Instance.sites`: the
depot and/or yards) gets :func:`refill_copies` optional *refill nodes*
(routing nodes ``2L+1+Y+c``, at the site's point, each in a disjunction with
penalty 0): per site :math:`\min(L, 2 \lceil \sum_i q_i / \min_k Q_k \rceil + M)`,
and at least as many as the start plan stops there. A copy costs its legs
:math:`d(\text{exit}, r) + d(r, \text{enter})` like any node (distance, fuel: a
stopped machine burns nothing) and, in the makespan's transits, the machine's
stop time :math:`\tau_k`. A load dimension (the reload pattern of OR-Tools'
``cvrp_reload`` example) counts each vehicle's load in its own units,
:math:`Q_k = N` units (:data:`LOAD_UNITS` = 1e9): line i adds
:math:`\lceil q_i N / Q_k \rceil`, a copy adds -N with a slack of 0..N (0 at every
other node), so the load after it may drop to 0; every cumul is at most N, and the
start cumul is the start load :math:`\lceil u_k N / Q_k \rceil` (``start_load``,
rounded up). Demands round up and capacities are exact, so **every plan of the
integer model is feasible for the instance** (:func:`load_units`); the converse can
fail by less than :math:`Q_k / N` per line of a trip. One load transit matrix is
registered per distinct capacity (a unary transit vector with the copies' negative
values made OR-Tools 9.15 find no solution).

A solution is decoded with its stops (:meth:`RoutingModel.read_solution`: a copy
before line j of a route is the stop (j, r); of copies in a row the last is kept,
copies after the last line are dropped); since its order is then fixed,
:func:`instances.plans.refill.refill_plan` (exact for a fixed order, stops and
entrances) replaces its stops when that is better (``RoutingStats.restopped``). The
search always starts from a plan with stops: the constructive plan (or the
makespan split) with its lines fitted to the capacities
(:func:`~instances.plans.refill.fit_capacities`) and optimal stops, or a warm start
with stops, read as routes with a copy before each stop's line. The rounding makes
the integer problem a restriction of the instance, so ``ROUTING_OPTIMAL`` proves
nothing here: status ``optimal`` only when the capacitated lower bound meets the
value. Without capacities the model, its plans and values are exactly those of the
uncapacitated model above.

Warm start
----------
``CloseModelWithParameters`` then ``ReadAssignmentFromRoutes`` from any plan
(step (p, e) -> direction node ``2p-1+e``) then
``SolveFromAssignmentWithParameters``. The search starts from the better of
the warm start and the constructive plan, so a warm start never makes the
result worse than the cold start the same run would have had; a rejected
start is reported in ``warm_start_accepted`` (False) and the search starts
from the first-solution strategy. The returned plan is never worse (by the
evaluator) than its start (``RoutingStats.kept_start``).

Makespan start
--------------
Without a warm start the makespan search starts from :func:`makespan_start`
(the nearest-neighbour tour cut into one segment per machine by the exact DP
of :mod:`instances.plans.construct`, ``RoutingStats.start == "split"``) rather than
PATH_CHEAPEST_ARC, which puts every line on one vehicle and leaves guided
local search several seconds of spreading work on 5-7 machines.

Stopping
--------
Guided local search never stops on its own: the time limit (of the
:class:`~instances.stopping.Deadline`) is OR-Tools' limit, set from what is
left after the model is built; an interrupt stops the search at once through a
``CustomLimit`` search monitor, and the best plan so far is returned. Building
registers one (2L+1+Y+C)^2 matrix per machine (makespan, fuel; C refill copies) and
one per distinct capacity (the loads): when even a low
estimate of that (:func:`build_seconds`) exceeds :data:`BUILD_SHARE` of the
time left (from :data:`models.bounds.TIMED_FROM_LINES` lines), OR-Tools is
not started and the start plan (the warm start or the constructive plan) is
returned with status ``feasible``; a matrix that the time left cannot cover
at the rate of those before is not started either (one C++ call that no timer
stops): the start plan, status ``time_limit``.

Progress
--------
With ``record_progress`` an ``AddAtSolutionCallback`` reads every solution
whose model cost beats the best so far, scores its plan with the evaluator,
and ``RoutingStats.progress`` lists the improvements of the evaluated value
as ``(seconds since the call began, event, value)`` (``start`` for the start,
``solution`` for the search's plans).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from ortools.constraint_solver import pywrapcp, routing_enums_pb2

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.plans.construct import best_split, nearest_tour
from instances.plans.construct import start_plan as constructive_plan
from instances.plans.refill import fit_capacities, refill_plan
from instances.result import Result, Status, stopped_status
from instances.solution import Solution
from instances.stopping import Deadline, DeadlineReached, hard_stop
from instances.validate import validate
from models.routing_params import DEFAULT_TIE_BREAK, DEFAULT_TIME_LIMIT, RoutingParams

log = logging.getLogger(__name__)

#: Largest scaled value of a plan we allow (leaves int64 headroom for penalties).
MAX_SCALED = 1e12
#: Finest resolutions: metres, seconds, litres per integer unit.
BASE_RESOLUTION = {"distance": 1e-3, "time": 1e-3, "fuel": 1e-6}
#: Guided local search lambda per objective. OR-Tools' default 0.1 stalls on
#: the makespan (penalties act on the small tie-breaker arc costs); 10 reached
#: the brute-force optimum far more often on tiny instances.
DEFAULT_GLS_LAMBDA = {"distance": 0.1, "time": 10.0, "fuel": 0.1}

FIRST_SOLUTION = routing_enums_pb2.FirstSolutionStrategy.Value
METAHEURISTIC = routing_enums_pb2.LocalSearchMetaheuristic.Value
_STATUS = {v: k for k, v in routing_enums_pb2.RoutingSearchStatus.Value.items()}


def direction_node(line: int, entrance: int) -> int:
    """Routing node of line ``line`` entered at ``entrance``: ``2 line - 1 + entrance``."""
    return 2 * line - 1 + entrance


def node_step(node: int) -> tuple[int, int]:
    """Inverse of :func:`direction_node`: (line, entrance) of a direction node."""
    return (node + 1) // 2, (node + 1) % 2


def yard_node(instance: Instance, node: int) -> int:
    """Routing node of instance node ``node`` (0 = the depot, or a yard L+y -> ``2L + y``)."""
    return 0 if node == 0 else 2 * instance.n_lines + node - instance.n_lines


def idle_matrix(instance: Instance, copies: Sequence[int] = (), profile: int | None = None) -> np.ndarray:
    """Idle distance a[u, v] between routing nodes, shape (N, N) with N = 2L+1+Y+C, in metres, on distance
    profile ``profile`` (None: :attr:`Instance.flat_distance`, the minimum over profiles).

    a[u, v] = D[leave(u), enter(v)] on the flat matrix, with enter(i, e) = 2i+e,
    leave(i, e) = 2i+1-e and both = 0 for the depot, 2(L+y) for yard y
    (routing node 2L+y) and 2r for the refill copy of site r (routing node 2L+1+Y+c, ``copies[c] = r``);
    a[u, u] = 0 for the depot and the yards (d[i][i] is never used).
    """
    L, Y = instance.n_lines, instance.n_yards
    nodes = np.arange(1, 2 * L + 1)
    line = (nodes + 1) // 2
    ent = (nodes + 1) % 2
    yards = 2 * (L + np.arange(1, Y + 1))
    sites = 2 * np.asarray(copies, dtype=np.int64)
    enter = np.r_[0, 2 * line + ent, yards, sites]
    leave = np.r_[0, 2 * line + 1 - ent, yards, sites]
    D = instance.flat_distance if profile is None else instance.profile_flat(profile)
    a = D[leave[:, None], enter[None, :]].copy()
    a[0, 0] = 0.0
    ends = np.r_[2 * L + np.arange(1, Y + 1), 2 * L + 1 + Y + np.arange(len(copies))].astype(np.int64)
    a[ends, ends] = 0.0
    return a


def work_vector(instance: Instance, n_copies: int = 0) -> np.ndarray:
    """Work length of each routing node (0 for the depot, the yards and the refill copies), shape (N,)."""
    return np.r_[0.0, np.repeat(instance.line_length[1:], 2), np.zeros(instance.n_yards + n_copies)]


#: Most refill copies per site (beyond it a plan needing more stops at one site is read with more, see
#: :func:`refill_copies`)
MAX_COPIES_PER_SITE = 500


def refill_copies(instance: Instance, at_least: dict[int, int] | None = None) -> tuple[int, ...]:
    r"""The site of each optional refill node of a capacitated model (empty without capacities).

    Per site :math:`\min(L, 2 \lceil \sum_i q_i / \min_k Q_k \rceil + M)` copies (at most one stop before
    each line is ever useful; the fleet needs at least the ceiling, more when trips are not full, and a
    part-loaded machine one more; twice the ceiling leaves the search room to try plans with more stops),
    capped at :data:`MAX_COPIES_PER_SITE`, and at least ``at_least[site]`` (the stops of a start plan).
    """
    if not instance.capacitated:
        return ()
    L, M = instance.n_lines, instance.n_machines
    caps = [float(c) for c in instance.capacity if math.isfinite(float(c)) and float(c) > 0]
    total = float(np.sum(instance.demand))
    need = math.ceil(total / min(caps)) if caps else 0
    per = max(1, min(L, 2 * need + M, MAX_COPIES_PER_SITE))
    at_least = at_least or {}
    out: list[int] = []
    for r in instance.sites:
        out += [int(r)] * max(per, at_least.get(int(r), 0))
    return tuple(out)


def plan_site_uses(solution: Solution) -> dict[int, int]:
    """How many stops ``solution`` makes at each site."""
    uses: dict[int, int] = {}
    for stops in solution.refills:
        for _, r in stops:
            uses[int(r)] = uses.get(int(r), 0) + 1
    return uses


#: Relative tolerance of the load rounding (well below the validator's ``LOAD_TOL`` = 1e-9 over a trip)
LOAD_ROUND_TOL = 1e-11
#: Integer units of every vehicle's capacity in the load dimension
LOAD_UNITS = 10**9


@dataclass(frozen=True)
class LoadUnits:
    r"""The integer loads of a capacitated model: per vehicle k a unit :math:`Q_k / N` (N = :attr:`units`).

    Attributes
    ----------
    units : int
        N, every vehicle's capacity in its own units (:data:`LOAD_UNITS`).
    demand : tuple of tuple of int
        ``demand[k][i]`` = :math:`\lceil q_i N / Q_k \rceil` (0 for i = 0 and for a machine of unlimited
        capacity).
    start : tuple of int
        :math:`\min(N, \lceil u_k N / Q_k \rceil)`, the start load :math:`u_k` rounded up.
    """

    units: int
    demand: tuple[tuple[int, ...], ...]
    start: tuple[int, ...]


def load_units(instance: Instance) -> LoadUnits:
    r"""The load dimension's integers (:class:`LoadUnits`) of a capacitated instance.

    Demands and start loads are rounded up and each capacity is exactly N units of its vehicle, so a trip whose
    units fit fits in reals: :math:`\sum_i q_i \le \frac{Q_k}{N} \sum_i \lceil q_i N / Q_k \rceil \le Q_k`.
    Every plan of the integer model is feasible for the instance (the ceilings forgive
    :data:`LOAD_ROUND_TOL` relative float noise, far within the validator's tolerance; a line whose demand
    equals the capacity gets exactly N units). The converse may fail by less than one unit (:math:`Q_k / N`)
    per line of a trip.
    """
    N = LOAD_UNITS
    q = np.asarray(instance.demand, dtype=float)

    def up(x: float, cap: float) -> int:
        y = x * N / cap
        return max(0, int(math.ceil(y - LOAD_ROUND_TOL * max(1.0, y))))

    demand, start = [], []
    for k in range(instance.n_machines):
        cap = float(instance.capacity[k])
        if not math.isfinite(cap):
            demand.append((0,) * q.size)
            start.append(0)
            continue
        demand.append(tuple(up(float(x), cap) for x in q))
        start.append(min(N, up(float(instance.start_load[k]), cap)))
    return LoadUnits(N, tuple(demand), tuple(start))


#: Fewest integer units a typical (median positive) cost should span: below it the resolution is
#: refined (an instance in sub-millimetre units would otherwise round most of its costs to 0)
MIN_UNITS = 100.0


def integer_resolution(base: float, upper: float, typical: float = math.inf) -> float:
    """``base`` coarsened by powers of ten until ``upper / q <= MAX_SCALED``, or refined while the
    typical cost spans fewer than :data:`MIN_UNITS` units and ``upper`` leaves room."""
    q = base
    if upper > 0 and upper / q > MAX_SCALED:
        q = base * 10.0 ** math.ceil(math.log10(upper / q / MAX_SCALED))
    while typical / q < MIN_UNITS and upper / q * 10.0 <= MAX_SCALED:
        q /= 10.0
    return q


def typical_positive(*arrays: np.ndarray) -> float:
    """The median positive entry over the arrays (inf if none)."""
    pos = np.concatenate([np.asarray(x, dtype=float).ravel() for x in arrays])
    pos = pos[pos > 0]
    return float(np.median(pos)) if pos.size else math.inf


def _resolution_of(base: float, upper: float, per, M: int) -> float:
    """``integer_resolution(base, upper, typical_positive(per(0), .., per(M-1)))`` without holding the M
    matrices at once (at 2000 lines each is 128 MB).

    Every ``per(k)`` is positive at the same entries (a / v + w / v' with positive speeds), so the median of
    their union lies between the smallest lower middle and the largest upper middle of their own; the
    resolution grows with the typical cost, so when both give the same resolution it is the union's too, and
    only otherwise are the matrices held together, as before."""
    lows, highs = [], []
    for k in range(M):
        x = per(k)
        pos = x[x > 0]
        if not pos.size:
            return integer_resolution(base, upper, math.inf)  # no positive entry anywhere (same set for all k)
        lows.append(float(np.quantile(pos, 0.5, method="lower")))
        highs.append(float(np.quantile(pos, 0.5, method="higher")))
    q_lo, q_hi = (integer_resolution(base, upper, t) for t in (min(lows), max(highs)))
    if q_lo == q_hi:
        return q_lo
    return integer_resolution(base, upper, typical_positive(*[per(k) for k in range(M)]))


def _is_integral(x: np.ndarray, q: float) -> bool:
    """Whether ``x / q`` is an integer array up to float noise: the scaled problem is then exact."""
    y = np.asarray(x, dtype=float) / q
    return bool(np.all(np.abs(y - np.rint(y)) <= 1e-9 * np.maximum(1.0, np.abs(y))))


def _to_int(x: np.ndarray, q: float) -> list[list[int]]:
    return np.rint(x / q).astype(np.int64).tolist()


#: the share of the time left that the model's estimated build time (:func:`build_seconds`) may take, or
#: :func:`solve_routing` returns its start plan without starting OR-Tools (closing the model, reading the
#: start and the search need the rest)
BUILD_SHARE = 0.5
#: seconds per matrix entry handed to OR-Tools (``RegisterTransitMatrix`` from Python lists), a low
#: estimate (0.2 µs measured on a loaded 2-core machine): a model that would take longer than the time left
#: even at this rate is not started (:func:`build_seconds`)
BUILD_S_PER_ENTRY = 1e-7


def model_matrices(instance: Instance, objective: str, tie_break: float = DEFAULT_TIE_BREAK) -> int:
    """How many (2L+1+Y+C)^2 matrices (C refill copies, :func:`refill_copies`) :func:`build_model` registers:
    one per distance profile for distance, one per machine for fuel, one per machine (and the tie-breaker's) for
    the makespan, and with capacities one per distinct load transit (:func:`_add_loads`)."""
    objective = parse_objective(objective)
    loads = len(set(load_units(instance).demand)) if instance.capacitated else 0  # the load transits
    if objective == "distance":
        return instance.n_profiles + loads
    return instance.n_machines + (1 if objective == "time" and tie_break > 0 else 0) + loads


def build_seconds(instance: Instance, objective: str, tie_break: float = DEFAULT_TIE_BREAK,
                  per_entry: float | None = None) -> float:
    """A low estimate of :func:`build_model`'s time: its matrices' entries at ``per_entry`` seconds each
    (default :data:`BUILD_S_PER_ENTRY`; 2000 lines and 20 machines: 336 million entries, half a minute
    even at the low rate)."""
    n = 2 * instance.n_lines + 1 + instance.n_yards + len(refill_copies(instance))
    rate = BUILD_S_PER_ENTRY if per_entry is None else per_entry
    return n * n * model_matrices(instance, objective, tie_break) * rate


class _Register:
    """Hands integer matrices to OR-Tools one at a time, and stops (:class:`DeadlineReached`) before one that
    cannot be registered in the time left: ``RegisterTransitMatrix`` is one C++ call (seconds at 2000 lines)
    that no timer interrupts. The rate is :data:`BUILD_S_PER_ENTRY` until the first matrix measured it."""

    def __init__(self, routing: pywrapcp.RoutingModel, deadline: Deadline | None) -> None:
        self.routing, self.deadline = routing, deadline
        self.rate = BUILD_S_PER_ENTRY

    def __call__(self, x: np.ndarray, q: float) -> int:
        d = self.deadline
        if d is not None and d.time_limit is not None and x.size * self.rate > d.remaining():
            raise DeadlineReached(f"the time limit ({d.time_limit:g} s) leaves too little to register a "
                                  f"{x.shape[0]} x {x.shape[1]} matrix")
        t = time.perf_counter()
        cb = self.routing.RegisterTransitMatrix(_to_int(x, q))
        self.rate = max(BUILD_S_PER_ENTRY, (time.perf_counter() - t) / max(1, x.size))
        return cb


@dataclass
class RoutingModel:
    """A built (not yet solved) routing model and what is needed to read it."""

    instance: Instance
    objective: str
    manager: pywrapcp.RoutingIndexManager
    routing: pywrapcp.RoutingModel
    resolution: dict[str, float] = field(default_factory=dict)
    span_coefficient: int = 0
    #: the integer objective is the instance's objective over the resolution, with no rounding and no
    #: tie-breaker: only then does OR-Tools' ROUTING_OPTIMAL say anything about the instance as given
    exact: bool = False
    #: the site of each refill copy (routing node ``2L+1+Y+c``); empty without capacities
    copies: tuple[int, ...] = ()

    @property
    def first_copy(self) -> int:
        """Routing node of the first refill copy: 2L+1+Y."""
        return 2 * self.instance.n_lines + 1 + self.instance.n_yards

    def index_routes(self, solution: Solution) -> list[list[int]]:
        """A plan as routing variable indices per vehicle (for ReadAssignmentFromRoutes); a stop (after, r)
        is a refill copy of site r before the route's line number ``after`` (each copy used once)."""
        routes = [list(r) for r in solution.routes]
        routes += [[] for _ in range(self.instance.n_machines - len(routes))]
        free: dict[int, list[int]] = {}
        for c, r in enumerate(self.copies):
            free.setdefault(r, []).append(self.first_copy + c)
        out = []
        for k, r in enumerate(routes):
            before = {a: site for a, site in solution.stops(k)}
            nodes = []
            for j, (p, e) in enumerate(r):
                if j in before:
                    pool = free.get(before[j])
                    if not pool:
                        raise EdvrpError(f"machine {k + 1}: no refill copy of site {before[j]} left for its stop")
                    nodes.append(pool.pop(0))
                nodes.append(direction_node(p, e))
            out.append([self.manager.NodeToIndex(v) for v in nodes])
        return out

    def read_nodes(self, assignment) -> list[list[int]]:
        """The routing nodes each vehicle visits between its start and its end."""
        routes = []
        for v in range(self.instance.n_machines):
            idx = self.routing.Start(v)
            nodes = []
            idx = assignment.Value(self.routing.NextVar(idx))
            while not self.routing.IsEnd(idx):
                nodes.append(self.manager.IndexToNode(idx))
                idx = assignment.Value(self.routing.NextVar(idx))
            routes.append(nodes)
        return routes

    def read_plan(self, assignment) -> tuple[tuple[tuple[int, int], ...], ...]:
        """The plan encoded by an assignment, one route per machine (lines only, refill copies skipped)."""
        return tuple(tuple(node_step(u) for u in r if u < self.first_copy) for r in self.read_nodes(assignment))

    def solution(self, assignment) -> Solution:
        """The plan of an assignment: :meth:`read_solution` with refill copies, else the lines only."""
        return self.read_solution(assignment) if self.copies else Solution(self.read_plan(assignment))

    def read_solution(self, assignment) -> Solution:
        """The plan with its refill stops: a copy of site r before line number j of its route is the stop
        (j, r); of copies in a row the last is kept, and copies after the route's last line are dropped (the
        trips are the model's, so their loads fit)."""
        routes, refills = [], []
        for r in self.read_nodes(assignment):
            steps: list[tuple[int, int]] = []
            stops: list[tuple[int, int]] = []
            pending = None
            for u in r:
                if u >= self.first_copy:
                    pending = self.copies[u - self.first_copy]
                    continue
                if pending is not None:
                    stops.append((len(steps), pending))
                    pending = None
                steps.append(node_step(u))
            routes.append(tuple(steps))
            refills.append(tuple(stops))
        return Solution(tuple(routes), refills=tuple(refills))


def build_model(instance: Instance, objective: str, tie_break: float = DEFAULT_TIE_BREAK,
                deadline: Deadline | None = None, copies: Sequence[int] | None = None) -> RoutingModel:
    """Build the routing model of ``instance`` for ``objective`` (see module docstring).

    Parameters
    ----------
    tie_break : float
        Makespan only: weight of the total idle *time* (idle distance over the
        fastest idle speed) added to the makespan, as a tie-breaker and a
        handle for guided local search. 0 disables it.
    deadline : Deadline, optional
        Raise :class:`~instances.stopping.DeadlineReached` rather than start registering a matrix that
        the time left cannot cover (at the rate the ones before took).
    copies : sequence of int, optional
        Capacitated instances: the site of each optional refill node (default :func:`refill_copies`).
    """
    objective = parse_objective(objective)
    if not tie_break >= 0 or not math.isfinite(tie_break):
        raise EdvrpError(f"tie_break: must be a finite number >= 0, got {tie_break}")
    L, M = instance.n_lines, instance.n_machines
    copies = tuple(refill_copies(instance) if copies is None else (int(r) for r in copies))
    if copies and not instance.capacitated:
        raise EdvrpError("copies: refill nodes need a capacitated instance")
    C = len(copies)
    n = 2 * L + 1 + instance.n_yards + C
    a = idle_matrix(instance, copies)  # the minimum over profiles (the only one without profiles)
    # each vehicle's own idle matrix: its profile's (per-vehicle arc costs and transits)
    own = [idle_matrix(instance, copies, p) for p in range(instance.n_profiles)] if instance.has_profiles else [a]
    prof = instance.profiles
    w = work_vector(instance, C)
    # stop time at each routing node: tau_k at a refill copy (the makespan's transits; distance and fuel: 0)
    at_copy = np.r_[np.zeros(n - C), np.ones(C)]
    if instance.paper_case:
        manager = pywrapcp.RoutingIndexManager(n, M, 0)
        terminals = {0}
    else:
        starts = [yard_node(instance, int(s)) for s in instance.start_node]
        ends = [yard_node(instance, int(e)) for e in instance.end_node]
        manager = pywrapcp.RoutingIndexManager(n, M, starts, ends)
        terminals = set(starts) | set(ends)
    routing = pywrapcp.RoutingModel(manager)
    register = _Register(routing, deadline)
    if not instance.paper_case:
        for k in range(M):
            if instance.start_node[k] != instance.end_node[k]:
                # OR-Tools charges an empty vehicle nothing unless told: its drive from start to end counts
                routing.SetVehicleUsedWhenEmpty(True, k)
    arcs = L + M + C  # at most this many arcs carry cost in a plan
    res: dict[str, float] = {}
    span_coef = 0
    exact = False

    if objective == "distance":
        q = res["distance"] = integer_resolution(BASE_RESOLUTION["distance"], arcs * max(float(x.max()) for x in own),
                                                 typical_positive(*own))
        exact = all(_is_integral(x, q) for x in own)
        if len(own) == 1:
            routing.SetArcCostEvaluatorOfAllVehicles(register(a, q))
        else:
            cbs = [register(x, q) for x in own]
            for k in range(M):
                routing.SetArcCostEvaluatorOfVehicle(cbs[int(prof[k])], k)
    elif objective == "fuel":
        per = [own[int(prof[k])] * (instance.idle_fuel[k] / instance.idle_speed[k])
               + w[None, :] * (instance.work_fuel[k] / instance.work_speed[k]) for k in range(M)]
        q = res["fuel"] = integer_resolution(BASE_RESOLUTION["fuel"], arcs * max(float(p.max()) for p in per),
                                             typical_positive(*per))
        exact = all(_is_integral(p, q) for p in per)
        for k in range(M):
            routing.SetArcCostEvaluatorOfVehicle(register(per[k], q), k)
    else:
        iv, ww = instance.idle_speed, instance.work_speed
        tau = instance.refill_time if C else np.zeros(M)

        def per(k: int) -> np.ndarray:  # machine k's transit seconds, one machine's matrix at a time in memory
            ak = own[int(prof[k])]
            if C:
                return ak / iv[k] + (w / ww[k] + tau[k] * at_copy)[None, :]
            return ak / iv[k] + w[None, :] / ww[k]

        # any route's time is at most the sum over nodes of the dearest arc into it (after its ready time);
        # a / v is monotone in a, so the column maxima are a's over the speed
        ready = instance.ready_s
        amax = [x.max(axis=0) for x in own]
        upper = max(float(np.max([(amax[int(prof[k])] / iv[k] + w / ww[k] + tau[k] * at_copy).sum()
                                  for k in range(M)]))
                    + float(ready.max()), 1.0)
        q = res["time"] = _resolution_of(BASE_RESOLUTION["time"], upper, per, M)
        exact = tie_break == 0 and all(_is_integral(per(k), q) for k in range(M)) and _is_integral(ready, q)
        transits = [register(per(k), q) for k in range(M)]
        cap = int(math.ceil(upper / q)) + n
        timed = bool(ready.any())
        routing.AddDimensionWithVehicleTransits(transits, 0, cap, not timed, "time")
        dim = routing.GetDimensionOrDie("time")
        if timed:  # each vehicle leaves at its ready time: its end cumul is t_k
            for k in range(M):
                dim.CumulVar(routing.Start(k)).SetValue(int(np.rint(ready[k] / q)))
        if tie_break > 0:
            # tie-breaker in time ticks: idle distance at the fastest idle speed,
            # times tie_break; the span is multiplied so both stay integers.
            tb = a / float(instance.idle_speed.max()) * tie_break
            span_coef = 1000
            tq = q / span_coef
            cb = register(tb, tq)
            routing.SetArcCostEvaluatorOfAllVehicles(cb)
            res["tie_break"] = tq
        else:
            span_coef = 1
        dim.SetGlobalSpanCostCoefficient(span_coef)

    for i in range(1, L + 1):
        # no penalty: mandatory, exactly one of the two directions (max_cardinality 1)
        routing.AddDisjunction([manager.NodeToIndex(direction_node(i, 0)),
                                manager.NodeToIndex(direction_node(i, 1))])
    for node in sorted({0, *range(2 * L + 1, n - C)} - terminals):
        # a depot or yard that is no vehicle's start or end: never visited
        index = manager.NodeToIndex(node)
        routing.AddDisjunction([index], 0)
        routing.ActiveVar(index).SetValue(0)
    if instance.capacitated:
        exact = False  # the loads are rounded (a restriction of the instance): OR-Tools' proofs are not ours
        _add_loads(instance, manager, routing, register, n - C, copies)
    return RoutingModel(instance, objective, manager, routing, res, span_coef, exact, copies)


def _add_loads(instance: Instance, manager: pywrapcp.RoutingIndexManager, routing: pywrapcp.RoutingModel,
               register: _Register, first_copy: int, copies: Sequence[int]) -> None:
    r"""The load dimension of a capacitated model and its optional refill copies (the reload pattern of
    OR-Tools' ``cvrp_reload`` example).

    Cumul at a node is the load on arrival, in vehicle k's units (:func:`load_units`): a direction node of
    line i adds :math:`\lceil q_i N / Q_k \rceil`, a refill copy adds -N and its slack (0..N, 0 at every
    other node) lets the cumul after it be anything from 0 to the load on arrival; every cumul is at most N,
    and the start cumul is the machine's start load. Each copy is an optional node (a disjunction with
    penalty 0)."""
    lu = load_units(instance)
    N = lu.units
    n = first_copy + len(copies)
    # the transit of arc (u, v) is the demand of u, as a matrix: a unary callback (RegisterUnaryTransitVector)
    # with the copies' negative values made the model infeasible in OR-Tools 9.15; one matrix per distinct
    # demand vector (machines of one capacity share it)
    made: dict[tuple[int, ...], int] = {}
    transits = []
    for k in range(instance.n_machines):
        if lu.demand[k] not in made:
            values = np.zeros(n, dtype=np.int64)
            nodes = np.arange(1, 2 * instance.n_lines + 1)
            values[nodes] = np.asarray(lu.demand[k], dtype=np.int64)[(nodes + 1) // 2]
            values[first_copy:] = -N
            made[lu.demand[k]] = register(np.repeat(values[:, None].astype(float), n, axis=1), 1.0)
        transits.append(made[lu.demand[k]])
    routing.AddDimensionWithVehicleTransitAndCapacity(transits, N, [N] * instance.n_machines, False, "load")
    dim = routing.GetDimensionOrDie("load")
    copy_index = {manager.NodeToIndex(first_copy + c) for c in range(len(copies))}
    for index in range(routing.Size()):
        if index not in copy_index:
            dim.SlackVar(index).SetValue(0)
    for k in range(instance.n_machines):
        dim.CumulVar(routing.Start(k)).SetValue(lu.start[k])
    for index in sorted(copy_index):
        routing.AddDisjunction([index], 0)


def search_parameters(time_limit: float | None, first_solution: str = "PATH_CHEAPEST_ARC",
                      metaheuristic: str = "GUIDED_LOCAL_SEARCH", gls_lambda: float | None = None,
                      log_search: bool = False,
                      solution_limit: int | None = None) -> pywrapcp.DefaultRoutingSearchParameters:
    """Routing search parameters; ``time_limit`` in seconds (None: no limit).

    ``gls_lambda`` is OR-Tools' ``guided_local_search_lambda_coefficient``
    (None keeps its default, 0.1); ``solution_limit`` stops the search after
    that many solutions (a reproducible budget: the search is deterministic).
    """
    try:
        fs = FIRST_SOLUTION.Value(first_solution.upper())
    except ValueError:
        raise EdvrpError(f"first_solution: {first_solution!r} is not one of "
                         f"{', '.join(FIRST_SOLUTION.keys()[1:])}") from None
    try:
        mh = METAHEURISTIC.Value(metaheuristic.upper())
    except ValueError:
        raise EdvrpError(f"metaheuristic: {metaheuristic!r} is not one of "
                         f"{', '.join(METAHEURISTIC.keys()[1:])}") from None
    if solution_limit is not None and (isinstance(solution_limit, bool) or not isinstance(solution_limit, int)
                                       or solution_limit < 1):
        raise EdvrpError(f"solution_limit: must be an integer >= 1, got {solution_limit!r}")
    if time_limit is None and solution_limit is None and mh != METAHEURISTIC.GREEDY_DESCENT:
        raise EdvrpError(f"time_limit: {metaheuristic} never stops on its own; give a time limit in seconds "
                         f"(or a solution_limit)")
    p = pywrapcp.DefaultRoutingSearchParameters()
    if solution_limit is not None:
        p.solution_limit = int(solution_limit)
    p.first_solution_strategy = fs
    p.local_search_metaheuristic = mh
    if time_limit is not None:
        p.time_limit.FromMilliseconds(max(1, int(time_limit * 1000)))
    if gls_lambda is not None:
        if not math.isfinite(gls_lambda) or gls_lambda <= 0:
            raise EdvrpError(f"gls_lambda: must be a positive number, got {gls_lambda}")
        p.guided_local_search_lambda_coefficient = float(gls_lambda)
    p.log_search = log_search
    return p


def makespan_start(instance: Instance) -> Solution:
    """A start for the makespan search: the nearest-neighbour tour, optimally split
    (:func:`instances.plans.construct.best_split`). Guided local search from
    PATH_CHEAPEST_ARC, which puts every line on one machine, needs several seconds
    to spread the work on 5-7 machines; from this start it is good within 1 s."""
    routes = constructive_plan(instance, "time") if not instance.at_depot else best_split(
        instance, nearest_tour(instance), "time")[0]
    return Solution(tuple(tuple(r) for r in routes))


def _status(code: int) -> str:
    """Our status word for a routing search status (routing proves nothing but trivial cases)."""
    name = _STATUS.get(code, str(code))
    if name == "ROUTING_OPTIMAL":
        return "optimal"
    if name in ("ROUTING_SUCCESS", "ROUTING_PARTIAL_SUCCESS_LOCAL_OPTIMUM_NOT_REACHED"):
        return "feasible"
    if name == "ROUTING_FAIL_TIMEOUT":
        return "time_limit"
    return "error"


def _proven(model: RoutingModel, solution: Solution) -> bool:
    """Whether a plan OR-Tools calls optimal is optimal for the instance as given.

    OR-Tools proves optimality of its integer problem only (typically when the cost reaches its
    trivial bound 0). That is the instance's problem when the scaling is exact
    (:attr:`RoutingModel.exact`); otherwise the plan is optimal only if the combinatorial lower
    bound (:func:`models.bounds.lower_bound`) meets its value.
    """
    if model.exact:
        return True
    from models.bounds import lower_bound

    value = evaluate(model.instance, solution).value(model.objective)
    return lower_bound(model.instance, model.objective) >= value - 1e-9 * max(1.0, abs(value))


class _Current:
    """The solution the search is on, read through the variables (inside a solution callback)."""

    @staticmethod
    def Value(var):  # noqa: N802 - the Assignment interface read_plan expects
        return var.Value()


def _watch_solutions(model: RoutingModel, objective: str, t0: float, progress: list) -> None:
    """Append ``[t, "solution", value]`` for each solution whose cost beats the best so far."""
    best = [math.inf]
    routing = model.routing

    def on_solution() -> None:
        cost = routing.CostVar().Value()
        if cost >= best[0]:
            return
        best[0] = cost
        plan = model.solution(_Current())
        progress.append((time.perf_counter() - t0, "solution", evaluate(model.instance, plan).value(objective)))

    routing.AddAtSolutionCallback(on_solution)


@dataclass(frozen=True)
class RoutingStats:
    """What a routing run did (``Result.stats`` of :func:`solve_routing`).

    Attributes
    ----------
    routing_status : str
        OR-Tools' raw search status name; ``NOT_STARTED`` when the model would not have been built in the
        time left (:data:`BUILD_SHARE`: the start plan is returned, status ``feasible``) and ``NOT_BUILT``
        when the time ran out while building it (the start plan, status ``time_limit``).
    start : str
        ``warm_start``, ``split`` (the makespan start), ``greedy`` (the
        constructive plan, when it beat a warm start) or ``first_solution``.
    kept_start : bool
        The search ended no better than its start, which was returned.
    fallback : bool
        No plan was found in time: every line on machine 1 (entrance 0) was returned.
    first_solution, metaheuristic : str
    gls_lambda : float
    time_limit : float or None
    resolution : tuple of (str, float)
        Units per integer step of the scaled costs.
    progress : tuple or None
        With ``record_progress``: ``(seconds, event, value)`` improvements of the
        evaluated value (``start``, ``solution``).
    first_plan_s : float or None
    restopped : bool
        Capacities: the search's plan got better refill stops (and entrances) from
        :func:`instances.plans.refill.refill_plan` than the model's own.
    """

    routing_status: str
    start: str
    kept_start: bool
    fallback: bool
    first_solution: str
    metaheuristic: str
    gls_lambda: float
    time_limit: float | None
    resolution: tuple[tuple[str, float], ...]
    progress: tuple[tuple[float, str, float], ...] | None = None
    first_plan_s: float | None = None
    restopped: bool = False


def solve_routing(instance: Instance, objective: str, params: RoutingParams | None = None, *, seed: int = 0,
                  deadline: Deadline | None = None, warm_start: Solution | None = None) -> Result[RoutingStats]:
    """Solve with the OR-Tools routing model; the time limit bounds the whole call.

    Parameters
    ----------
    instance, objective
        The problem and one of distance, time, fuel.
    params : RoutingParams, optional
    seed : int
        Unused: the search is deterministic (taken so every solver has the same keywords).
    deadline : Deadline, optional
        The time limit of the whole solve including the model build, and the
        interrupt: an interrupt stops the search at once (a ``CustomLimit``
        search monitor) and returns the best plan so far. Default
        ``Deadline(DEFAULT_TIME_LIMIT)`` (10 s); ``Deadline()`` (no limit)
        needs ``params.solution_limit`` or the GREEDY_DESCENT metaheuristic,
        which stops at a local optimum.
    warm_start : Solution, optional
        Any valid plan, read with ``ReadAssignmentFromRoutes`` (its refill stops as
        refill copies). The search starts from the better of it and the constructive
        plan (:func:`instances.plans.construct.best_split` of the nearest tour; with
        capacities with its optimal stops), and the returned plan is never worse than
        that start.

    Returns
    -------
    Result
        Status ``feasible`` ('optimal' only when OR-Tools proves it,
        ``interrupted``, ``time_limit`` or ``error`` when no plan was found);
        ``stats`` a :class:`RoutingStats`.
    """
    params = RoutingParams() if params is None else params
    deadline = Deadline(DEFAULT_TIME_LIMIT) if deadline is None else deadline
    t0 = deadline.start
    objective = parse_objective(objective)
    if deadline.time_limit is None and params.solution_limit is None and params.metaheuristic.upper() != \
            "GREEDY_DESCENT":
        raise EdvrpError(f"time_limit: {params.metaheuristic} never stops on its own; give a time limit in seconds "
                         f"(or RoutingParams.solution_limit)")
    gls_lambda = DEFAULT_GLS_LAMBDA[objective] if params.gls_lambda is None else params.gls_lambda
    capacitated = instance.capacitated

    def with_stops(plan: Solution) -> Solution:
        """With capacities: lines moved to machines that can take them, optimal stops for the order."""
        return refill_plan(instance, fit_capacities(instance, plan), objective) if capacitated else plan

    def own_plan() -> Solution:
        return with_stops(Solution(tuple(tuple(r) for r in constructive_plan(instance, objective))))

    start_plan, start_val, start_kind = None, math.inf, "first_solution"
    if warm_start is not None:
        validate(instance, warm_start)
        start_plan, start_kind = warm_start, "warm_start"
        start_val = evaluate(instance, warm_start).value(objective)
        own = own_plan()
        own_val = evaluate(instance, own).value(objective)
        if own_val < start_val:
            start_plan, start_val, start_kind = own, own_val, "greedy"
    elif objective == "time" and params.split_start:
        start_plan, start_kind = with_stops(makespan_start(instance)), "split"
        start_val = evaluate(instance, start_plan).value(objective)
    elif (params.split_start and not instance.at_depot) or capacitated:
        # machines at yards: the first-solution strategies put every line on one vehicle, and moving a
        # whole route to a better-placed machine takes guided local search many steps; start from ours.
        # With capacities always: a first solution must also place the refill copies
        start_plan, start_kind = own_plan(), "greedy"
        start_val = evaluate(instance, start_plan).value(objective)
    from models.bounds import timed

    def without_search(raw: str, finished: Status) -> Result[RoutingStats]:
        plan = start_plan
        if plan is None:
            plan = own_plan()
        stats = RoutingStats(raw, start_kind, True, False, params.first_solution.upper(),
                             params.metaheuristic.upper(), float(gls_lambda), deadline.time_limit, (), None, None)
        return Result.of(instance, plan, objective, status=stopped_status(deadline, finished),
                         method="routing", runtime_s=time.perf_counter() - t0,
                         warm_start_accepted=False if warm_start is not None else None, stats=stats)

    if deadline.time_limit is not None and timed(instance) and \
            build_seconds(instance, objective, params.tie_break) > BUILD_SHARE * deadline.remaining():
        # even at a low estimate of its rate the model would not be built and closed in time (2000 lines,
        # 20 machines: 336 million matrix entries): the start plan, the search not started
        log.warning("routing: building the model would take about %.0f s or more of the %.1f s left; returning "
                    "the start plan", build_seconds(instance, objective, params.tie_break), deadline.remaining())
        return without_search("NOT_STARTED", Status.FEASIBLE)
    try:
        # building polls no deadline (at 2000 lines its matrices are lists of 16M integers per vehicle):
        # from models.bounds.TIMED_FROM_LINES lines a timer stops it at the deadline, and the start returns;
        # a matrix the time left cannot cover is not started (one C++ call the timer cannot stop)
        with hard_stop(deadline, timed(instance)):
            model = build_model(instance, objective, params.tie_break, deadline=deadline if timed(instance) else None,
                                copies=refill_copies(instance, plan_site_uses(start_plan)) if start_plan else None)
    except DeadlineReached:
        log.warning("routing: the time limit ran out while building the model; returning the start plan")
        return without_search("NOT_BUILT", Status.TIME_LIMIT)
    routing = model.routing
    progress: list[tuple[float, str, float]] = []
    if params.record_progress:
        if start_plan is not None:  # returned if nothing better is found, so known from now on
            progress.append((time.perf_counter() - t0, "start", start_val))
        _watch_solutions(model, objective, t0, progress)
    # an interrupt stops the search at its next check (the assignment found so far is kept); the
    # limit applies to the search only, not to ReadAssignmentFromRoutes, which checks the start with
    # the same solver (an interrupt pending before the search must not make it reject the start)
    searching = [False]
    routing.AddSearchMonitor(routing.solver().CustomLimit(lambda: searching[0] and deadline.interrupted()))
    # the clock's time left, not remaining(): that is 0 once an interrupt is pending, and a 1 ms limit then made
    # ReadAssignmentFromRoutes reject the start on a busy machine (the trivial plan came back)
    search = search_parameters(max(deadline.at - time.perf_counter(), 1e-3) if deadline.time_limit is not None
                               else None,
                               params.first_solution, params.metaheuristic, gls_lambda, params.verbose,
                               params.solution_limit)
    routing.CloseModelWithParameters(search)

    accepted = None
    start_assignment = None
    if start_plan is not None:
        start_assignment = routing.ReadAssignmentFromRoutes(model.index_routes(start_plan), True)
        if start_assignment is None:
            log.warning("routing: the %s plan was rejected by ReadAssignmentFromRoutes", start_kind)
            if start_kind != "warm_start":
                start_plan, start_val, start_kind = None, math.inf, "first_solution"
        if warm_start is not None:
            # the warm start is used when it is the start and OR-Tools read it
            accepted = start_kind == "warm_start" and start_assignment is not None
        if deadline.time_limit is not None:  # reading the start costs time too
            search.time_limit.FromMilliseconds(max(1, int(max(deadline.remaining(), 1e-3) * 1000)))
    searching[0] = True
    if deadline.interrupted():
        assignment = None
    elif start_assignment is not None:
        assignment = routing.SolveFromAssignmentWithParameters(start_assignment, search)
    else:
        assignment = routing.SolveWithParameters(search)
    code = routing.status()
    raw = _STATUS.get(code, str(code))
    status = _status(code)

    kept = fallback = restopped = False
    if assignment is not None:
        sol = model.solution(assignment)
        if capacitated:  # the refill programme is exact for the search's order: never worse than its stops
            dp = refill_plan(instance, sol, objective)
            if evaluate(instance, dp).value(objective) < evaluate(instance, sol).value(objective):
                sol, restopped = dp, True
        if start_plan is not None and evaluate(instance, sol).value(objective) > start_val:
            sol, kept = start_plan, True
    elif start_plan is not None:
        sol, kept = start_plan, True
        status = "feasible"
    elif capacitated:
        log.warning("routing: no plan found (%s); returning the constructive plan", raw)
        sol, fallback = own_plan(), True
    else:
        # no plan found in time: every line on machine 1, entrance 0
        log.warning("routing: no plan found (%s); returning the trivial plan", raw)
        sol, fallback = Solution((tuple((p, 0) for p in range(1, instance.n_lines + 1)),)), True
    if status == "optimal" and not _proven(model, sol):
        status = "feasible"
    if deadline.interrupted():
        status = "interrupted"
    if params.record_progress:
        progress = [e for i, e in enumerate(progress) if not any(f[2] <= e[2] for f in progress[:i])]
    stats = RoutingStats(raw, start_kind, kept, fallback, params.first_solution.upper(),
                         params.metaheuristic.upper(), float(gls_lambda), deadline.time_limit,
                         tuple(sorted(model.resolution.items())),
                         tuple(progress) if params.record_progress else None,
                         progress[0][0] if params.record_progress and progress else None, restopped)
    return Result.of(instance, sol, objective, status=Status(status), method="routing",
                     runtime_s=time.perf_counter() - t0, warm_start_accepted=accepted, stats=stats)


__all__ = ["solve_routing", "RoutingStats", "build_model", "build_seconds", "model_matrices", "BUILD_SHARE",
           "BUILD_S_PER_ENTRY", "search_parameters", "RoutingModel",
           "direction_node", "node_step", "yard_node", "idle_matrix", "work_vector", "makespan_start", "MAX_SCALED",
           "BASE_RESOLUTION", "MIN_UNITS", "integer_resolution", "typical_positive", "DEFAULT_GLS_LAMBDA"]
