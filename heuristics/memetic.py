r"""A memetic search for the EDVRP: giant tours, an exact split, granular local search.

The recipe of the strongest vehicle- and arc-routing heuristics (HGS-CARP,
Vidal 2017; the min-max mTSP hybrid GA with a DP split, Mahmoudinazlou & Kwon
2024), on the 2x2 segment algebra of :mod:`instances.plans.segments`:

1. **Representation.** An individual is a *giant tour*, an order of all lines.
   Directions are never stored: every route is scored with its optimal
   entrances. A tour becomes a plan by the **exact split**
   (:func:`instances.plans.split.optimal_split`, compiled as
   :func:`heuristics.memetic_kernels.split_types`): optimal cut points *and*
   assignment of pieces to the heterogeneous machines, for sums (distance,
   fuel) and the makespan. With too many distinct machines for that DP the
   split is exact for the machine order of the parent plan
   (:func:`~heuristics.memetic_kernels.split_order`).
2. **Education (local search).** First-improvement descent over granular
   neighbourhoods (each line u against its ``neighbours`` nearest lines v):
   relocation of chains of 1-3 lines starting or ending at u, and of u's
   field block (or its part before or after u), next to v (or-opt, inside a
   route or to another one), exchange of chains of 1-2 lines (swap,
   cross-exchange), 2-opt inside a route, the four 2-opt* end exchanges
   between routes, moving a chain or block to an idle machine or splitting a
   route there, and machines exchanging routes. Every move is scored in O(1)
   with optimal directions built in (a long inner segment by an upper bound
   that keeps its inner directions, see :mod:`heuristics.memetic_kernels`).
   For the makespan the acceptance is lexicographic (largest machine time,
   then the total), and when the granular moves are exhausted every chain
   and block of the critical machine is tried at every place of every other
   route. After the
   descent the routes are concatenated into a tour and split again
   (**rebalancing**: the split can move the boundaries between neighbouring
   routes and re-assign machines); while that improves, the descent resumes.
3. **Population** (HGS): a first population of educated constructive tours
   (:func:`initial_tours`); order crossover (OX) of two parents chosen by binary
   tournament on the *biased fitness* (rank of the value plus a weighted rank
   of the diversity contribution, the mean broken-pairs distance to the
   ``close`` nearest individuals); survivors: when the population reaches
   ``population + offspring``, clones and then the worst biased fitness are
   removed down to ``population``; after ``max_no_improve`` offspring without
   a new best, the population restarts around the best plan.

**Capacity** (HGS-CARP's loads in the split and in the local search, Vidal
2017). On a capacitated instance every route is priced with its optimal refill
stops and entrances, the programme of :mod:`instances.plans.refill` compiled
as :func:`heuristics.memetic_kernels.refill_scan`: the split's piece costs are
that programme (one prefix scan per piece start prices every piece, O(n^2 T)
for trips of at most T lines, :func:`~heuristics.memetic_kernels.split_types_cap`);
in the local search each move is first scored without stops in O(1) against
the routes' costs *with* stops, plus a predicted refill surcharge per new route
(the fewest stops its load needs, ceil((load + u_k) / Q_k) - 1, times the
machine's current surcharge per stop,
:data:`heuristics.memetic_kernels.SURCHARGE_SHARE` of it): a filter, not a
bound. Each route keeps its prefix loads, so a move's new loads cost O(1) per
piece and a move the filter rejects is never built. A move that passes is
priced exactly by the programme on the routes it touches (the stops and
entrances optimal together), each resuming its machine's stored programme
after the first lines it keeps (a prefix's rows do not depend on what follows),
and, where every leg through a site is no shorter than the direct leg, the
second route is not priced when the first one's exact cost and the second's
cost without stops (then a lower bound) cannot improve; it is applied only if
the exact costs improve. Measured
on 40-line farms with 2-4 stops per machine, the filter makes an offspring
about 4 times cheaper than with the surcharge left out (the lower bound
filter) and its plans 0-2 % worse at the same offspring count
(``reports/benchmarks/bench_capacity_speed.py`` times it). Machines of different capacity, start load or
stop time are different types. The plan is built by
:func:`instances.plans.refill.refill_plan` (the same programme), so it carries
its stops and its value is the one the search priced. Penalised excess load
(HGS's other option) would price routes without their detours, which here
are part of every objective, so it is not used.

**Trips** (the classic CARP's case, :func:`trip_mode`: one machine, one refill
site where it starts and ends empty, distance or fuel). The machine's cost with
its optimal stops is then the sum of its trips' costs, so the search runs on
trips as HGS-CARP does: one kernel route per trip (from the site back to it),
every move between trips scored in O(1) with optimal directions like a move
between routes, a move that makes a trip's load exceed Q rejected in O(pieces)
(the kernels' trip mode), and the split cuts the giant tour into trips
(:meth:`_Engine.trip_split`, Ulusoy's split). Trips are nearly full on the
classic sets (gdb13: 5.98 loads of demand in its 6 trips), so few moves keep
every trip within Q; as in HGS the education allows excess load at a penalty
per unit, adapted towards some 20 % feasible educations, and then repairs
(:meth:`_Engine.descend_trips`). The general scheme above scores a move inside
the machine's one route by its cost without stops, which there ignores where the
trips end: at 1000 offspring (seeds 1, 2) it stayed at gdb9 308-311, gdb13 544,
gdb23 235 (optima 303, 536, 233); trip mode reaches the optima there at the
same budget. The plan is the trips one after another with their stops placed
again by :func:`instances.plans.refill.refill_plan` (no worse).

**Distance profiles** (machines that turn differently drive different d,
:meth:`~instances.instance.Instance.machine_distance`). Every route is priced on
its machine's own profile: the split's piece tables are built per (start, end,
profile) and the machine types include the profile, and the local search keeps
each route's head and tail vectors on every profile, so a piece of one route
placed into another machine's route is still scored in O(1) on that machine's
d (:mod:`heuristics.memetic_kernels`). A route rebuild then costs P times the
vectors of one profile; a move costs the same. With one profile everything is
as without profiles (the same plans for the same seed).

Stopping: ``params.iterations`` offspring (reproducible), the
:class:`~instances.stopping.Deadline` (polled between local-search chunks of
``CHUNK`` move evaluations, well under 0.1 s each), or an interrupt. The same
seed and iteration budget give the same plan. A warm start is educated and
joins the first population; the result is never worse than it.

The compiled kernels are cached on disk by numba. When they are not (a
first-ever run: compiling takes some 40 s of CPU) and a time limit is set,
the same code runs interpreted (:func:`heuristics.memetic_kernels.interpreted`,
with the numpy split of :mod:`instances.plans.split`), much slower but within the
limit; without a time limit they are compiled first; :func:`compile_kernels`
compiles them ahead. With ``NUMBA_DISABLE_JIT=1`` (or without numba) the
kernels always run as plain Python; with an iteration budget and no time
limit that run is step for step the compiled one (same seed, same plan, same
counters), only some 100 times slower.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from dataclasses import dataclass

import numpy as np

from heuristics import memetic_kernels as mk
from heuristics.params import MemeticParams
from instances import compiled
from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.plans.construct import nearest_tour
from instances.plans.refill import refill_plan
from instances.plans.split import machine_types, machine_weights, split_pieces
from instances.result import Result, Status, stopped_status
from instances.solution import Solution
from instances.stopping import Deadline
from instances.validate import validate

log = logging.getLogger(__name__)

#: Move evaluations per local-search call between two deadline polls (compiled: about 2 ms;
#: interpreted: a few ms too).
CHUNK = 20_000
CHUNK_INTERPRETED = 300
#: Largest states x types x n^2 / 2 for the exact split inside the search loop.
SPLIT_WORK = 4_000_000
#: Relative improvement that counts (below it, a change is rounding).
EPS = 1e-10


@dataclass(frozen=True)
class MemeticStats:
    """What one run did.

    Attributes
    ----------
    iterations : int
        Offspring generated (crossover + education).
    educations : int
        Local searches run (initial individuals, offspring, warm start).
    evaluations : int
        Moves scored by the local search.
    restarts : int
        Population restarts after ``max_no_improve``.
    best_iteration : int
        Offspring count when the best plan was found (0: in the first population).
    time_to_best_s, time_to_first_s : float
        Seconds from the call to the best plan and to the first plan.
    compiled : bool
        Whether the compiled kernels ran (False: the interpreted fallback).
    exact_split : bool
        Whether the split inside the loop was the exact DP over machine assignments.
    score_mismatches : int
        Applied moves whose O(1) score differed from the recomputed route
        costs (a self-check of the move scoring: always 0 unless there is a bug).
    progress : tuple of (float, float)
        Every improvement of the best plan: (seconds from the call, value).
    """

    iterations: int
    educations: int
    evaluations: int
    restarts: int
    best_iteration: int
    time_to_best_s: float
    time_to_first_s: float
    compiled: bool
    exact_split: bool
    score_mismatches: int
    progress: tuple[tuple[float, float], ...] = ()

    @property
    def first_plan_s(self) -> float:
        """Seconds to the first plan (the benchmarks' common name for :attr:`time_to_first_s`)."""
        return self.time_to_first_s


# --------------------------------------------------------------------------- compiled or not
def kernels_ready() -> bool:
    """True when the compiled kernels run without compiling: loaded, or cached on disk
    (:func:`instances.compiled.ready`; False when they are not compiled at all)."""
    return mk.AVAILABLE and compiled.ready(getattr(mk, n) for n in mk.ENTRY_POINTS)


def load_kernels(K=mk) -> None:
    """Call every entry point of the kernels once on a tiny state, with the argument types the search
    uses: compiles them, or loads them from numba's cache (what a first call in a process does)."""
    L, M = 4, 2
    rng = np.random.default_rng(0)
    D = rng.uniform(1.0, 10.0, (2 * L + 2, 2 * L + 2))
    D[1] = D[0]
    D[:, 1] = D[:, 0]
    length = np.r_[0.0, np.ones(L)]
    alpha, beta = np.ones(M), np.full(M, 0.5)
    off, em, node = np.zeros(M), np.zeros(M), np.zeros((M, 3), np.int64)
    tour = np.arange(1, L + 1, dtype=np.int64)
    K.route_entrances(tour, D, 0, 0)
    D3 = D[None]  # the kernels' (P, 2N, 2N) distances, one profile here (the same compiled types as P > 1)
    node = np.zeros((M, 4), np.int64)
    K.piece_tables(tour, D3, node, np.arange(M, dtype=np.int64))  # also called from Python-free code: load it here
    pieces, _ = K.split_types(tour, D3, length, alpha, beta, off, em, node, np.array([[0, 1]], np.int64),
                              np.array([2], np.int64), True)
    K.split_order(tour, D3, length, alpha, beta, off, em, node, np.arange(M, dtype=np.int64), False)
    cap = (np.full(M, 2.0), np.zeros(M), np.zeros(M), np.r_[0.0, np.ones(L)], np.zeros(1, np.int64))
    K.split_types_cap(tour, D3, length, alpha, beta, off, em, node, *cap, np.array([[0, 1]], np.int64),
                      np.array([2], np.int64), True)
    K.split_order_cap(tour, D3, length, alpha, beta, off, em, node, *cap, np.arange(M, dtype=np.int64), False)
    K.refill_cost(tour, tour, False, D, cap[4], cap[3], 2.0, 0.0, 1.0, 0.0, 0, 0)
    S, WS = K.new_state(L, M, D3, length, alpha, beta, np.arange(-1, L, dtype=np.int64), off, em, node)
    K.load_routes(pieces, tour, S)
    K.update_route(0, S)
    neigh = np.array([[-1, -1]] + [[v for v in range(1, L + 1) if v != u][:2] for u in range(1, L + 1)], np.int64)
    K.local_search(tour.copy(), neigh, 10, S, WS, 1e-9, True, 10 ** 6)


def kernels_loaded() -> bool:
    """True when every entry point is already compiled or loaded in this process."""
    return mk.AVAILABLE and all(compiled.loaded(getattr(mk, n)) for n in mk.ENTRY_POINTS)


def compile_kernels() -> float:
    """Compile (or load from the cache) every kernel (:func:`load_kernels`); returns the seconds it took.

    Some 40-60 s of CPU the first time after installation or a change of
    :mod:`heuristics.memetic_kernels`; afterwards loading the cache takes some
    0.3-0.6 s in a new process.
    """
    t = time.perf_counter()
    load_kernels(mk)
    return time.perf_counter() - t


def _numpy_plan(instance: Instance, objective: str) -> Solution:
    """The nearest tour split by the numpy reference (a first plan that needs no compiled kernel)."""
    from instances.plans.segments import optimal_entrances

    tour = [p for p, _ in nearest_tour(instance)]
    pieces, _, _ = split_pieces(instance, tour, objective, order_search=False)
    routes = [()] * instance.n_machines
    for k, (a, b) in pieces.items():
        routes[k] = tuple(optimal_entrances(instance, tour[a:b], k)[0])
    return refill_plan(instance, Solution(tuple(routes)), objective)


#: Above this many lines the first plan while the kernels load is the sweep baseline (O(L log L)), not the
#: nearest tour's numpy split (O(M L^2): 4 s CPU at 2000 lines and 20 machines, past a short time limit)
QUICK_FIRST_LINES = 300


def _first_plan(instance: Instance, objective: str) -> Solution:
    """A first plan without compiled kernels: :func:`_numpy_plan`, or on a large farm the sweep baseline
    (:func:`heuristics.simple.simple_plan`, with its stops on a capacitated instance)."""
    if instance.n_lines <= QUICK_FIRST_LINES:
        return _numpy_plan(instance, objective)
    from heuristics.simple import simple_plan
    from instances.plans.refill import fit_capacities

    plan = Solution(simple_plan(instance.without_capacity()).routes)  # its stops come next
    if instance.capacitated:
        plan = refill_plan(instance, fit_capacities(instance, plan), objective)
    return plan


@dataclass(frozen=True)
class KernelMachines:
    """The fleet as the kernels see it (:func:`heuristics.memetic_kernels.new_state`).

    Machine k costs ``off[k] + alpha[k] idle + beta[k] work`` (``off`` the
    ready time for the makespan, else 0); its empty route drives ``em[k]``
    idle metres; ``node[k] = (start node, end node, type, distance profile)``;
    ``members[t, :counts[t]]`` are the machines of type t (interchangeable:
    equal weights, offset, start, end and profile). In the paper's case off,
    em and the nodes are 0.
    """

    alpha: np.ndarray
    beta: np.ndarray
    off: np.ndarray
    em: np.ndarray
    node: np.ndarray
    members: np.ndarray
    counts: np.ndarray


def stop_cost(instance: Instance, objective: str) -> np.ndarray:
    r"""(M,) cost of one refill stop in the kernels' machine cost: :math:`\tau_k` for the makespan, else 0
    (detours are idle metres; a stopped machine burns no fuel)."""
    if instance.capacitated and parse_objective(objective) == "time":
        return np.array(instance.refill_time, float)
    return np.zeros(instance.n_machines)


def capacity_columns(instance: Instance, objective: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(capacity, start load, stop cost) per machine: what else two machines must share to be
    interchangeable on a capacitated instance (constant columns otherwise)."""
    if not instance.capacitated:
        M = instance.n_machines
        return np.full(M, np.inf), np.zeros(M), np.zeros(M)
    return (np.array(instance.capacity, float), np.array(instance.start_load, float),
            stop_cost(instance, objective))


def trip_mode(instance: Instance, objective: str) -> bool:
    r"""Whether the search runs on trips (the classic CARP's structure): a capacitated instance with one
    machine, one refill site where it starts and ends with an empty load (``start_load`` 0), and a sum
    objective (distance or fuel: a stop costs nothing but its detour).

    Then the machine's cost with stops is the sum of its trips' costs, each trip driven from the site
    back to it with optimal entrances, and every trip's load is at most Q: the local search keeps one
    route per trip (the kernels' trip mode, :data:`heuristics.memetic_kernels.CAP_TRIPS`), so that moves
    between trips are scored in O(1) like moves between routes, a move that overloads a trip is
    rejected, and the split cuts the giant tour into trips (:meth:`_Engine.trip_split`)."""
    if not instance.capacitated or instance.n_machines != 1 or parse_objective(objective) == "time":
        return False
    sites = instance.sites
    return (len(sites) == 1 and int(instance.start_node[0]) == sites[0] == int(instance.end_node[0])
            and float(instance.start_load[0]) == 0.0 and bool(np.isfinite(instance.capacity[0])))


def kernel_machines(instance: Instance, objective: str) -> KernelMachines:
    """The per-machine arrays of the kernels for ``objective`` (see :class:`KernelMachines`)."""
    objective = parse_objective(objective)
    M = instance.n_machines
    alpha, beta = machine_weights(instance, objective)
    off = np.array(instance.ready_s, float) if objective == "time" else np.zeros(M)
    em = np.array(instance.empty_idle, float)
    of, groups = machine_types(alpha, beta, off, em, instance.start_node, instance.end_node,
                               *capacity_columns(instance, objective), instance.profiles)
    node = np.stack([instance.start_node, instance.end_node, of, instance.profiles], axis=1).astype(np.int64)
    members = np.full((len(groups), max(len(m) for m in groups)), -1, np.int64)
    for t, m in enumerate(groups):
        members[t, :len(m)] = m
    return KernelMachines(alpha, beta, off, em, node, members, np.array([len(m) for m in groups], np.int64))


# --------------------------------------------------------------------------- individuals
@dataclass
class _Individual:
    tour: np.ndarray          # giant tour (routes concatenated in the order ``order``)
    routes: list[np.ndarray]  # lines of each machine's route
    value: float              # objective value
    total: float              # sum of machine costs (the makespan's tie-break)
    succ: np.ndarray          # successor of each line in its route (0 = depot)
    pred: np.ndarray          # predecessor of each line in its route
    order: np.ndarray         # machines in tour order (idle machines last)

    def key(self) -> tuple[float, float]:
        return (self.value, self.total)


def _broken_pairs(a: _Individual, b: _Individual) -> float:
    """HGS's broken-pairs distance: share of lines whose neighbours in a are not neighbours in b."""
    sa, pa, sb, pb = a.succ[1:], a.pred[1:], b.succ[1:], b.pred[1:]
    diff = (sa != sb) & (sa != pb)
    diff2 = (pa == 0) & (pb != 0) & (sb != 0)
    return float(diff.sum() + diff2.sum()) / max(sa.size, 1)


class _Engine:
    """The state shared by one run: instance arrays, kernels, the local-search state and counters."""

    def __init__(self, instance: Instance, objective: str, params: MemeticParams, K, deadline: Deadline,
                 rng: np.random.Generator) -> None:
        self.inst = instance
        self.params = params
        self.K = K
        self.deadline = deadline
        self.rng = rng
        self.L, self.M = instance.n_lines, instance.n_machines
        self.objective = objective
        self.is_max = objective == "time"
        # interpreted, the search differs from the compiled one only under a time limit (where the clock
        # decides anyway): shorter chunks between deadline polls and the numpy split (see split)
        self.fast_interpreted = not K.AVAILABLE and deadline.time_limit is not None and not instance.capacitated
        self.chunk = CHUNK_INTERPRETED if self.fast_interpreted else CHUNK
        # what building the final plan takes: stop this much before the deadline
        self.margin = (1e-2 if K.AVAILABLE else 2.5e-2) + 4e-5 * instance.n_lines
        # the longest split so far (s): a split polls no deadline (0.8 s at 1012 lines with tanks), so none starts
        # with less time left (:meth:`no_time_to_split`)
        self.split_s = 0.0
        km = kernel_machines(instance, objective)
        # trip mode (:func:`trip_mode`): one kernel route per trip of the one machine, L of them (enough for
        # any split), each from the site back to it
        self.trips = trip_mode(instance, objective)
        self.capacitated = instance.capacitated
        cap: dict = {}
        if self.trips:
            site = int(instance.sites[0])
            self.M = max(self.L, 1)
            km = KernelMachines(np.full(self.M, km.alpha[0]), np.full(self.M, km.beta[0]), np.zeros(self.M),
                                np.zeros(self.M), np.tile(np.array([site, site, 0, km.node[0, 3]], np.int64),
                                                          (self.M, 1)),
                                np.arange(self.M, dtype=np.int64)[None], np.array([self.M], np.int64))
            cap = dict(capacity=np.full(self.M, float(instance.capacity[0])), start_load=np.zeros(self.M),
                       gamma=np.zeros(self.M), demand=np.array(instance.demand, float),
                       sites=np.array(instance.sites, np.int64), trips=True)
        alpha, beta = km.alpha, km.beta
        self.alpha, self.beta = alpha, beta
        if self.capacitated and not self.trips:
            qcap, used, gamma = capacity_columns(instance, objective)
            cap = dict(capacity=qcap, start_load=used, gamma=gamma, demand=np.array(instance.demand, float),
                       sites=np.array(instance.sites, np.int64))
        # (P, 2N, 2N): every profile's flat distances, one writable copy (the type the kernels are compiled for;
        # not OGA's cached read-only stack, which would stay alive with the instance)
        D = np.stack([instance.profile_flat(p) for p in range(instance.n_profiles)])
        self.S, self.WS = K.new_state(self.L, self.M, D,
                                      np.array(instance.line_length), alpha, beta, instance.line_field,
                                      km.off, km.em, km.node, **cap)
        # first calls load a kernel from numba's cache (a few ms each): the one the final plan needs
        # is loaded now, so that it cannot delay the end past the deadline
        K.route_entrances(np.zeros(0, np.int64), self.S[mk.DIST][0], 0, 0)
        self.members, self.counts = km.members, km.counts
        states = int(np.prod(self.counts + 1))
        self.exact_split = self.trips or states * len(self.counts) * (self.L + 1) ** 2 / 2 <= SPLIT_WORK
        self.neigh = self._neighbours(min(params.neighbours, self.L - 1))
        self.window = int(params.window)
        # 1D position of each line along the nearest tour: orders routes inside a giant tour
        self.rank = np.zeros(self.L + 1)
        self.rank[[p for p, _ in nearest_tour(instance)]] = np.arange(self.L)
        self.educations = 0
        self.evaluations = 0
        D = self.S[mk.DIST]
        scale = max(float(D.max()), -float(D.min())) * max(float(alpha.max()), 1e-300)  # max |d|, no temporary
        self.eps = EPS * max(scale, 1e-12) + 1e-12
        # trip mode: the penalty per unit of excess load starts at HGS's max distance / max demand (times
        # the cost per idle metre), adapted within 1e-3 .. 1e3 times that (descend_trips)
        q = float(np.max(instance.demand)) if self.trips else 0.0
        base = scale / q if q > 0 else 1.0
        self.penalty = base
        self.penalty_range = (1e-3 * base, 1e3 * base)
        self.feasible: list[bool] = []

    def _neighbours(self, G: int) -> np.ndarray:
        """The G nearest lines of each line by the shortest leg between them (either way)."""
        L = self.L
        D = self.inst.flat_distance
        if G <= 0:
            return np.full((L + 1, 1), -1, np.int64)
        blocks = D[2:2 * L + 2, 2:2 * L + 2].reshape(L, 2, L, 2).min(axis=(1, 3))
        c = np.minimum(blocks, blocks.T)
        np.fill_diagonal(c, np.inf)
        out = np.full((L + 1, G), -1, np.int64)
        out[1:] = np.argsort(c, axis=1, kind="stable")[:, :G] + 1
        return out

    # -- split and local search -------------------------------------------------
    def trip_split(self, tour: np.ndarray) -> tuple[np.ndarray, float]:
        r"""Trip mode: the giant tour cut into trips optimally (Ulusoy's split; Beullens et al. 2003, Lacomme
        et al. 2004 for the CARP), each trip's entrances optimal.

        With :math:`c(a, b) = \alpha\, s(a, b) + \beta\, w(a, b)` the cost of the trip
        ``tour[a:b]`` (idle :math:`s` from the site back to it, the kernels' piece table; work
        :math:`w`) and :math:`q(a, b)` its demand,

        .. math::

            V(0) = 0, \qquad V(b) = \min_{a < b,\ q(a, b) \le Q} V(a) + c(a, b),

        O(n^2); the value is :math:`V(n)`. Returns the kernels' pieces (trip t = ``tour[pieces[t, 0]:
        pieces[t, 1]]``, unused rows empty) and the value.
        """
        S = self.S
        n = tour.size
        pieces = np.zeros((self.M, 2), np.int64)
        if n == 0:
            return pieces, 0.0
        tables, _ = self.K.piece_tables(tour, S[mk.DIST], S[mk.NODE][:1], np.zeros(1, np.int64))
        idle = tables[0]
        work = np.r_[0.0, np.cumsum(S[mk.LENGTH][tour])]
        load = np.r_[0.0, np.cumsum(S[mk.DEMAND][tour])]
        limit = float(S[mk.QCAP][0]) * (1 + 1e-9)
        alpha, beta = float(self.alpha[0]), float(self.beta[0])
        V = np.full(n + 1, np.inf)
        V[0] = 0.0
        cut = np.zeros(n + 1, np.int64)
        lo = 0
        for b in range(1, n + 1):
            while load[b] - load[lo] > limit:  # the first start of a trip ending at b that fits
                lo += 1
            c = V[lo:b] + alpha * idle[lo:b, b] + beta * (work[b] - work[lo:b])
            i = int(np.argmin(c))
            V[b] = c[i]
            cut[b] = lo + i
        b, t = n, []
        while b > 0:
            t.append((int(cut[b]), b))
            b = int(cut[b])
        for r, ab in enumerate(reversed(t)):
            pieces[r] = ab
        return pieces, float(V[n])

    def split(self, tour: np.ndarray, order: np.ndarray | None) -> tuple[np.ndarray, float]:
        t0 = time.perf_counter()
        out = self._split(tour, order)
        self.split_s = max(self.split_s, time.perf_counter() - t0)
        return out

    def _split(self, tour: np.ndarray, order: np.ndarray | None) -> tuple[np.ndarray, float]:
        S = self.S
        if self.trips:
            return self.trip_split(tour)
        if self.fast_interpreted:  # interpreted: the vectorised numpy split is far faster (ties may differ)
            found, value, _ = split_pieces(self.inst, tour, self.objective, order_search=False)
            pieces = np.zeros((self.M, 2), np.int64)
            for k, ab in found.items():
                pieces[k] = ab
            return pieces, value
        if self.exact_split:
            if self.capacitated:
                return self.K.split_types_cap(tour, *mk.split_args_cap(S), self.members, self.counts, self.is_max)
            return self.K.split_types(tour, *mk.split_args(S), self.members, self.counts, self.is_max)
        if order is None:
            order = np.argsort(-self.inst.work_speed, kind="stable").astype(np.int64)
        if self.capacitated:
            return self.K.split_order_cap(tour, *mk.split_args_cap(S), order, self.is_max)
        return self.K.split_order(tour, *mk.split_args(S), order, self.is_max)

    def value(self) -> tuple[float, float]:
        c = self.S[mk.RC][:, mk.COST]
        total = float(c.sum())
        return (float(c.max()) if self.is_max else total), total

    def expired(self) -> bool:
        """Time to stop: the deadline passed, or so little is left that the final plan could overrun it."""
        return self.deadline.expired() or self.deadline.remaining() < self.margin

    def no_time_to_split(self) -> bool:
        """:meth:`expired`, or too little time left for a split as long as the longest so far."""
        return self.expired() or self.deadline.remaining() < self.margin + self.split_s

    def descend(self) -> None:
        """Local search from the current state to a local optimum (or until the deadline); in trip mode
        with penalised excess load, then repaired (:meth:`descend_trips`)."""
        if self.trips:
            self.descend_trips()
        else:
            self._descend()

    def overloaded(self) -> np.ndarray:
        """Trip mode: the routes whose load exceeds the capacity."""
        S = self.S
        load = S[mk.LCUM][np.arange(self.M), S[mk.RLEN]]
        return np.flatnonzero(load > S[mk.QCAP] * (1 + 1e-9))

    def set_penalty(self, penalty: float) -> None:
        """Trip mode: the cost per unit of excess load, each overloaded route re-priced with it."""
        self.S[mk.PENALTY][0] = penalty
        for r in self.overloaded():
            self.K.update_route(int(r), self.S)

    def descend_trips(self) -> None:
        r"""Trip mode (HGS's penalised excess load): descend with the current penalty :math:`\omega` per
        unit of load above Q, then while a trip is overloaded with :math:`10\,\omega` and
        :math:`100\,\omega` (repair); a plan still overloaded is split again from its trips' order (every
        trip within Q) and descended with overloads forbidden. When the repaired plan is worse than the
        (feasible) plan the descent started from, that one is restored and descended with overloads
        forbidden instead (an education never makes a plan worse). Every 100 educations :math:`\omega` is
        raised by 20 % when fewer than 15 % of them ended feasible before the repair, lowered by 15 % when
        more than 25 % did (HGS's target of about 20 % feasible educations)."""
        start = self.snapshot() if self.overloaded().size == 0 else None
        self.set_penalty(self.penalty)
        self._descend()
        feasible = self.overloaded().size == 0
        self.feasible.append(feasible)
        if len(self.feasible) >= 100:
            share = float(np.mean(self.feasible))
            if share < 0.15:
                self.penalty = min(self.penalty * 1.2, self.penalty_range[1])
            elif share > 0.25:
                self.penalty = max(self.penalty * 0.85, self.penalty_range[0])
            self.feasible.clear()
        for factor in (10.0, 100.0):
            if feasible or self.expired():
                break
            self.set_penalty(self.penalty * factor)
            self._descend()
            feasible = self.overloaded().size == 0
        if not feasible:
            tour = self.snapshot().tour
            pieces, _ = self.trip_split(tour)
            self.S[mk.PENALTY][0] = np.inf
            self.K.load_routes(pieces, tour, self.S)
            if not self.expired():
                self._descend()
        if start is not None and self.value()[0] > start.value + self.eps:
            self.S[mk.PENALTY][0] = np.inf
            self.load(start.routes)
            if not self.expired():
                self._descend()

    def load(self, routes: list[np.ndarray]) -> None:
        """Set the kernel state to these routes (route r of kernel route r; the others empty)."""
        S = self.S
        for r in range(self.M):
            lines = routes[r] if r < len(routes) else np.zeros(0, np.int64)
            S[mk.SEQ][r, 1:lines.size + 1] = lines
            S[mk.RLEN][r] = lines.size
            self.K.update_route(r, S)

    def _descend(self) -> None:
        """Local search from the current state to a local optimum (or until the deadline)."""
        K, S = self.K, self.S
        order = self.rng.permutation(np.arange(1, self.L + 1)).astype(np.int64)
        self.educations += 1
        WS = self.WS
        WS[mk.RESUME][:] = 0
        WS[mk.MODIFIED][:] = 0
        WS[mk.TESTED][:] = -1
        WS[mk.STEP][:] = 0
        while True:
            S[mk.COUNTER][mk.EVALUATIONS] = 0
            done = K.local_search(order, self.neigh, self.window, S, WS, self.eps, self.is_max, self.chunk)
            self.evaluations += int(S[mk.COUNTER][mk.EVALUATIONS])
            if done or self.expired():
                return

    def educate_tour(self, tour: np.ndarray, order: np.ndarray | None = None, on_split=None) -> _Individual:
        """Split ``tour``, descend, rebalance; ``on_split(individual)`` sees the plan of the bare split."""
        pieces, _ = self.split(tour, order)
        self.K.load_routes(pieces, tour, self.S)
        if on_split is not None:
            on_split(self.snapshot())
        return self._improve()

    def educate_routes(self, routes: list[np.ndarray]) -> _Individual:
        if self.trips:  # the machine's route as a giant tour: the split's trips are at least as good as its stops
            return self.educate_tour(np.concatenate([np.zeros(0, np.int64)] + list(routes)).astype(np.int64))
        self.load(routes)
        return self._improve()

    def _improve(self) -> _Individual:
        self.descend()
        ind = self.snapshot()
        for _ in range(self.params.rebalance):
            if self.no_time_to_split():
                break
            pieces, val = self.split(ind.tour, ind.order)
            if not val < ind.value - self.eps:
                break
            self.K.load_routes(pieces, ind.tour, self.S)
            self.descend()
            new = self.snapshot()
            if new.key() >= ind.key():
                break
            ind = new
        return ind

    def snapshot(self) -> _Individual:
        """The current state as an individual (routes ordered along the nearest tour)."""
        S = self.S
        routes = [S[mk.SEQ][r, 1:S[mk.RLEN][r] + 1].copy() for r in range(self.M)]
        used = [r for r in range(self.M) if routes[r].size]
        used.sort(key=lambda r: float(self.rank[routes[r]].mean()))
        order = np.array(used + [r for r in range(self.M) if not routes[r].size], np.int64)
        tour = np.concatenate([routes[r] for r in used]) if used else np.zeros(0, np.int64)
        succ = np.zeros(self.L + 1, np.int64)
        pred = np.zeros(self.L + 1, np.int64)
        for r in used:
            x = routes[r]
            succ[x[:-1]] = x[1:]
            pred[x[1:]] = x[:-1]
        value, total = self.value()
        return _Individual(tour.astype(np.int64), routes, value, total, succ, pred, order)

    def solution(self, ind: _Individual) -> Solution:
        if self.trips:  # the trips one after another, the stops placed again (no worse than the trips' cuts)
            return refill_plan(self.inst, Solution((tuple((int(p), 0) for p in ind.tour),)), self.objective)
        if self.capacitated:  # each route's optimal refill stops and entrances (the programme the search priced)
            return refill_plan(self.inst, Solution(tuple(tuple((int(p), 0) for p in r) for r in ind.routes)),
                               self.objective)
        D, node = self.S[mk.DIST], self.S[mk.NODE]
        routes = []
        for k, lines in enumerate(ind.routes):
            ent, _ = self.K.route_entrances(lines, D[node[k, mk.PROFILE]], node[k, mk.START], node[k, mk.END])
            routes.append(tuple(zip(lines.tolist(), ent.tolist())))
        return Solution(tuple(routes))


# --------------------------------------------------------------------------- population
class _Population:
    """HGS survivor management: biased fitness = value rank + diversity rank."""

    def __init__(self, params: MemeticParams) -> None:
        self.params = params
        self.members: list[_Individual] = []
        cap = params.population + params.offspring + 1
        self.dist = np.zeros((cap, cap))  # broken-pairs distances of the members (first n rows)

    def add(self, ind: _Individual) -> None:
        n = len(self.members)
        row = np.array([_broken_pairs(ind, o) for o in self.members])
        self.dist[n, :n] = row
        self.dist[:n, n] = row
        self.dist[n, n] = 0.0
        self.members.append(ind)
        if len(self.members) >= self.params.population + self.params.offspring:
            self.survivors()

    def remove(self, i: int) -> None:
        n = len(self.members)
        keep = np.r_[0:i, i + 1:n]
        self.dist[:n - 1, :n - 1] = self.dist[np.ix_(keep, keep)]
        del self.members[i]

    def biased_fitness(self) -> np.ndarray:
        n = len(self.members)
        if n == 1:
            return np.zeros(1)
        keys = [m.key() for m in self.members]
        by_value = sorted(range(n), key=lambda i: keys[i])
        rank_v = np.empty(n)
        rank_v[by_value] = np.arange(n) / (n - 1)
        close = min(self.params.close, n - 1)
        dist = self.dist[:n, :n].copy()
        np.fill_diagonal(dist, np.inf)
        contrib = np.sort(dist, axis=1)[:, :close].mean(axis=1)
        by_div = np.argsort(-contrib, kind="stable")
        rank_d = np.empty(n)
        rank_d[by_div] = np.arange(n) / (n - 1)
        elite = min(self.params.elite, n)
        return rank_v + (1.0 - elite / n) * rank_d

    def survivors(self) -> None:
        while len(self.members) > self.params.population:
            n = len(self.members)
            keys = np.array([m.key() for m in self.members])
            # a clone: same plan structure as another member that is at least as good
            same = self.dist[:n, :n] == 0.0
            np.fill_diagonal(same, False)
            no_better = (keys[:, None, 0] > keys[None, :, 0]) | (
                (keys[:, None, 0] == keys[None, :, 0]) & (keys[:, None, 1] >= keys[None, :, 1]))
            clones = np.flatnonzero((same & no_better).any(axis=1))
            fit = self.biased_fitness()
            worst = int(clones[np.argmax(fit[clones])]) if clones.size else int(np.argmax(fit))
            self.remove(worst)

    def tournament(self, rng: np.random.Generator) -> _Individual:
        fit = self.biased_fitness()
        a, b = rng.integers(len(self.members), size=2)
        return self.members[a if fit[a] <= fit[b] else b]


def randomised_nearest_tour(instance: Instance, rng: np.random.Generator, k: int = 3) -> np.ndarray:
    """A nearest-neighbour tour that goes to one of the ``k`` nearest open entrances at random."""
    D = instance.flat_distance
    L = instance.n_lines
    todo = np.zeros(D.shape[0], dtype=bool)
    todo[2:2 * L + 2] = True
    at, out = 0, np.empty(L, np.int64)
    for i in range(L):
        cand = np.where(todo, D[at], np.inf)
        m = min(k, 2 * (L - i))
        near = np.argpartition(cand, m - 1)[:m]
        near = near[np.isfinite(cand[near])]
        node = int(near[rng.integers(near.size)])
        p = node // 2
        out[i] = p
        todo[2 * p: 2 * p + 2] = False
        at = 2 * p + 1 - node % 2
    return out


def random_field_sweep(instance: Instance, rng: np.random.Generator) -> np.ndarray:
    """Fields in random order, each swept across (by ``line_rank``) in a random direction."""
    ids = np.arange(1, instance.n_lines + 1)
    fields = instance.line_field[1:]
    out = []
    for f in rng.permutation(np.unique(fields)):
        block = ids[fields == f]
        block = block[np.argsort(instance.line_rank[block], kind="stable")]
        out.append(block[::-1] if rng.integers(2) else block)
    return np.concatenate(out).astype(np.int64)


def initial_tours(instance: Instance, rng: np.random.Generator, n: int):
    """The first population's giant tours (generated lazily): the nearest tour, the field sweep
    (:func:`heuristics.simple.sweep_order`), then in turn a randomised nearest tour, a random
    field sweep and a random permutation (diversity)."""
    from heuristics.simple import sweep_order

    L = instance.n_lines
    yield np.array([p for p, _ in nearest_tour(instance)], np.int64)
    if n > 1:
        yield sweep_order(instance).astype(np.int64)
    for i in range(n - 2):
        kind = i % 3
        if kind == 0:
            yield randomised_nearest_tour(instance, rng)
        elif kind == 1:
            yield random_field_sweep(instance, rng)
        else:
            yield rng.permutation(np.arange(1, L + 1)).astype(np.int64)


def order_crossover(rng: np.random.Generator, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """OX: a random slice of parent a kept in place, the other lines in parent b's order after it."""
    L = a.size
    if L < 2:
        return a.copy()
    i, j = sorted(rng.integers(L, size=2).tolist())
    child = np.empty(L, np.int64)
    child[i:j + 1] = a[i:j + 1]
    keep = np.zeros(int(max(a.max(), b.max())) + 1, bool)
    keep[a[i:j + 1]] = True
    rolled = np.roll(b, -(j + 1))
    rest = rolled[~keep[rolled]]
    pos = (j + 1 + np.arange(rest.size)) % L
    child[pos] = rest
    return child


# --------------------------------------------------------------------------- the solve
def solve_memetic(instance: Instance, objective: str, params: MemeticParams | None = None, *,
                  seed: int = 0, deadline: Deadline | None = None, warm_start: Solution | None = None,
                  _kernels=None) -> Result[MemeticStats]:
    """Run the memetic search (module docstring) and return the best plan as a :class:`Result`.

    Parameters
    ----------
    instance, objective
        The problem and one of distance, time, fuel (or an alias).
    params : MemeticParams, optional
    seed : int
        Seeds the run's one ``numpy.random.Generator`` (``numpy.random.default_rng(seed)``);
        reported as the result's seed. The same seed and iteration budget give the same plan.
    deadline : Deadline, optional
        Wall-clock limit and interrupt; without one, ``params.iterations``
        must be set.
    warm_start : Solution, optional
        Any valid plan: educated first and kept unless something better is found.

    Returns
    -------
    Result
        Method ``memetic``; status ``feasible`` (iteration budget done),
        ``time_limit`` or ``interrupted``; ``stats`` a :class:`MemeticStats`.
    """
    t0 = time.perf_counter()
    objective = parse_objective(objective)
    params = params or MemeticParams()
    seed = int(seed)
    rng = np.random.default_rng(seed)
    if deadline is None:
        if params.iterations is None:
            raise EdvrpError("iterations: give an iteration budget or a deadline (time limit)")
        deadline = Deadline(None)
    start_plan = None
    if warm_start is not None:
        validate(instance, warm_start)
        start_plan = Solution(tuple(warm_start.routes) + ((),) * (instance.n_machines - len(warm_start.routes)),
                              refills=warm_start.refills)  # a capacitated start keeps its stops
    K = _kernels
    if K is None:
        K = mk
        if not mk.AVAILABLE:
            K = mk.interpreted()
        elif not (kernels_loaded() or kernels_ready()):  # loaded here, or loadable from the cache
            if deadline.time_limit is None:
                log.info("memetic: compiling the kernels (once; cached on disk)")
                compile_kernels()
            else:
                K = mk.interpreted()
                log.warning("memetic: compiled kernels are not cached yet; running interpreted under the time "
                            "limit (heuristics.memetic.compile_kernels() compiles them once)")
    fallback = start_plan  # returned if the search ends worse (only by rounding, or cut short)
    first_progress: tuple[float, float] | None = None
    if K is mk and deadline.time_limit is not None and not kernels_loaded():
        # a first call in this process loads each kernel from numba's cache (0.3-0.6 s in all, more
        # on a busy machine): do it in the background while numpy builds a first plan, and return
        # that plan if the loading does not finish in time
        loader = threading.Thread(target=load_kernels, name="memetic-kernels", daemon=True)
        loader.start()
        first = start_plan if start_plan is not None else _first_plan(instance, objective)
        t_first = time.perf_counter() - t0
        while loader.is_alive() and deadline.remaining() > 0.01:
            loader.join(timeout=min(0.02, deadline.remaining()))
        v_first = evaluate(instance, first).value(objective)
        first_progress = (t_first, v_first)
        fallback = first
        if loader.is_alive():
            log.warning("memetic: loading the compiled kernels took the whole time limit; returning the "
                        "nearest tour's split")
            stats = MemeticStats(0, 0, 0, 0, 0, t_first, t_first, False, False, 0, (first_progress,))
            return Result.of(instance, first, objective, status=stopped_status(deadline, Status.TIME_LIMIT),
                             method="memetic", runtime_s=time.perf_counter() - t0, seed=seed,
                             warm_start_accepted=None if start_plan is None else True, stats=stats)
    eng = _Engine(instance, objective, params, K, deadline, rng)

    best: _Individual | None = None
    progress: list[tuple[float, float]] = [first_progress] if first_progress else []
    best_time = first_time = math.nan if first_progress is None else first_progress[0]
    best_iter = 0
    it = 0

    def consider(ind: _Individual) -> bool:
        nonlocal best, best_time, best_iter, first_time
        if math.isnan(first_time):
            first_time = time.perf_counter() - t0
        if best is None or ind.key() < best.key():
            if best is None or ind.value < best.value - eng.eps or ind.total < best.total - eng.eps:
                best_iter = it
            best = ind
            deadline.report(value=ind.value)
            best_time = time.perf_counter() - t0
            if not progress or ind.value < progress[-1][1]:
                progress.append((best_time, ind.value))
            return True
        return False

    L = instance.n_lines
    pop = _Population(params)
    # first population: the warm start, the nearest tour, random tours
    if start_plan is not None:
        ind = eng.educate_routes([np.array([p for p, _ in r], np.int64) for r in start_plan.routes])
        consider(ind)
        pop.add(ind)
    n_init = params.initial if params.initial is not None else 2 * params.population
    for tour in initial_tours(instance, rng, n_init):
        if best is not None and eng.no_time_to_split():
            break
        # the very first split is already a plan: the first plan is ready before any descent
        ind = eng.educate_tour(tour, on_split=consider if best is None else None)
        consider(ind)
        pop.add(ind)
    restarts = 0
    since = 0
    while not eng.no_time_to_split() and (params.iterations is None or it < params.iterations) and L > 1:
        p1 = pop.tournament(rng)
        p2 = pop.tournament(rng)
        child = order_crossover(rng, p1.tour, p2.tour)
        it += 1
        ind = eng.educate_tour(child, p1.order)
        if consider(ind):
            since = 0
        else:
            since += 1
        pop.add(ind)
        if since >= params.max_no_improve:
            restarts += 1
            since = 0
            pop = _Population(params)
            pop.add(best)
            for _ in range(n_init - 1):
                if eng.no_time_to_split():
                    break
                ind = eng.educate_tour(rng.permutation(np.arange(1, L + 1)).astype(np.int64))
                consider(ind)
                pop.add(ind)

    assert best is not None
    plan = eng.solution(best)
    accepted = None if start_plan is None else True
    if fallback is not None and (evaluate(instance, plan).value(objective)
                                 > evaluate(instance, fallback).value(objective)):
        plan = fallback  # never worse than the start (rounding in the search's sums) or the numpy plan
    stats = MemeticStats(iterations=it, educations=eng.educations, evaluations=eng.evaluations,
                         restarts=restarts, best_iteration=best_iter, time_to_best_s=best_time,
                         time_to_first_s=first_time, compiled=K is mk and mk.AVAILABLE,
                         exact_split=eng.exact_split, score_mismatches=int(eng.S[mk.COUNTER][mk.MISMATCHES]),
                         progress=tuple(progress))
    if not deadline.interrupted() and L > 1 and (params.iterations is None or it < params.iterations):
        status = Status.TIME_LIMIT  # stopped by the clock (maybe a hair before it, see _Engine.expired)
    else:
        status = stopped_status(deadline, Status.FEASIBLE)
    return Result.of(instance, plan, objective, status=status, method="memetic",
                     runtime_s=time.perf_counter() - t0, seed=seed, warm_start_accepted=accepted, stats=stats)


__all__ = ["solve_memetic", "MemeticParams", "MemeticStats", "order_crossover", "compile_kernels",
           "kernels_ready", "trip_mode"]
