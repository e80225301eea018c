"""The :class:`Instance`: what every solver sees.

An instance holds the line lengths l_0..l_L (l_0 = 0 is the depot), the
distance tensor d of shape (N, N, 2, 2), N = L+1+Y, with ``d[i, j, a, b]`` the
shortest passable distance from entrance a of node i to entrance b of node j,
and the fleet. Node 0 is the depot, nodes 1..L the working lines and nodes
L+1..L+Y the *yards* (Y >= 0): points where machines start or end. The depot
and every yard are one point each (their two entrances coincide, checked).
Line lengths are in (0, 1e7] m and distances in [0, 1e7] m
(:data:`instances.formats.numbers.LENGTH_MAX`).

Every machine k leaves ``start_node[k]`` (0 or a yard) at ``ready_s[k]`` and
ends at ``end_node[k]``; the paper's case (:attr:`Instance.paper_case`: no
yard, every start and end 0, no ready time) is what the fast paths of the
solvers assume. An empty route of machine k idles ``empty_idle[k]`` =
``d[start_k][end_k][0][0]`` (0 when start_k = end_k: ``d[i][i]`` is never used).

Optional per-line data help heuristics but never change the objective:
``line_field`` (field id of each line; -1 for the depot) and ``line_rank``
(position of the line across its field, used by intra-group sorting). Without
them every line is its own field. ``line_ids`` (optional, L integers) is the
original id of each line 1..L when the instance was cut out of another one
(a residual instance of :mod:`instances.plans.residual`). ``farm`` holds the
geometry when the instance came from a farm (for rendering and export).

Capacity (optional; :mod:`instances.plans.refill`): ``line_demand`` q_0..q_L
(q_0 = 0, depot first, like ``line_length``; q_i >= 0 is what working line i
consumes or collects) and ``refill_sites``, the nodes where a machine refills
or unloads (the depot 0 and/or yards; default: the depot). The instance is
*capacitated* (:attr:`Instance.capacitated`) when it has demands and at least
one machine has a capacity Q_k (:class:`~instances.machines.Machine`); every
line must fit some machine (q_i <= max_k Q_k). Without demands every value is
the uncapacitated one.

Distance profiles (optional; :mod:`instances.geometry.turns`): machines that turn
differently drive different distances. ``profile_distance`` (P, N, N, 2, 2) holds P >= 2
tensors d^p and ``machine_profile`` (M,) the profile p_k of each machine; machine k's
legs cost ``d^{p_k}`` (:meth:`Instance.machine_distance`). :attr:`Instance.distance` is
then the elementwise minimum min_p d^p, the relaxation :meth:`Instance.without_profiles`
every method without its own profile support is run on (every plan costs no more there,
for every objective). With one profile both fields are None and every value is as
without them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from instances.errors import EdvrpError
from instances.formats.numbers import DEMAND_MAX, INT_MAX, LENGTH_MAX, check_upper
from instances.machines import Machine, machine_arrays


def _int_vector(values: Any, name: str, order: str = "depot first") -> np.ndarray:
    """``values`` as a 1-D int64 array; anything else is bad input naming ``name``."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise EdvrpError(f"{name}: must be a list of integers ({order})") from None
    if (arr.ndim != 1 or not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr))
            or np.any(np.abs(arr) > INT_MAX)):
        raise EdvrpError(f"{name}: must be a list of integers ({order})")
    return arr.astype(np.int64)


def _check_distance(d: np.ndarray, name: str, n: int, N: int) -> None:
    """One distance tensor's checks: shape (N, N, 2, 2), numbers >= 0, finite, one point per depot and yard."""
    if d.shape != (N, N, 2, 2):
        raise EdvrpError(f"{name}: shape {d.shape} should be ({N}, {N}, 2, 2) for {n - 1} lines "
                         f"and {N - n} yards")
    if np.isnan(d).any():
        i, j, a, b = np.argwhere(np.isnan(d))[0]
        raise EdvrpError(f"{name}[{i}][{j}][{a}][{b}]: not a number")
    if (d < 0).any():
        i, j, a, b = np.argwhere(d < 0)[0]
        raise EdvrpError(f"{name}[{i}][{j}][{a}][{b}]: negative distance {d[i, j, a, b]}")
    if np.isinf(d).any():
        i, j, a, b = np.argwhere(np.isinf(d))[0]
        raise EdvrpError(
            f"{name}[{i}][{j}][{a}][{b}]: no passable path "
            f"(entrance {a} of node {i} to entrance {b} of node {j}); the graph is disconnected"
        )
    check_upper(d, name, LENGTH_MAX, "distance")
    for i in [0, *range(n, N)]:
        if not np.array_equal(d[i, :, 0, :], d[i, :, 1, :]) or not np.array_equal(d[:, i, :, 0], d[:, i, :, 1]):
            what = "the depot's" if i == 0 else f"yard {i}'s"
            raise EdvrpError(f"{name}[{i}]: {what} two entrances must be the same point "
                             f"(d[{i}][j][0][b] == d[{i}][j][1][b] and d[j][{i}][a][0] == d[j][{i}][a][1])")


@dataclass(frozen=True, eq=False)
class Instance:
    """An EDVRP instance (see module docstring for the conventions)."""

    name: str
    line_length: np.ndarray
    distance: np.ndarray
    machines: tuple[Machine, ...]
    line_field: np.ndarray | None = None
    line_rank: np.ndarray | None = None
    farm: Any = None
    meta: dict[str, Any] = field(default_factory=dict)
    line_ids: np.ndarray | None = None
    line_demand: np.ndarray | None = None
    refill_sites: tuple[int, ...] | None = None
    profile_distance: np.ndarray | None = None
    machine_profile: np.ndarray | None = None
    # derived in __post_init__ (read-only arrays behind the properties below): not arguments
    _work_speed: np.ndarray = field(init=False, repr=False, compare=False)
    _idle_speed: np.ndarray = field(init=False, repr=False, compare=False)
    _work_fuel: np.ndarray = field(init=False, repr=False, compare=False)
    _idle_fuel: np.ndarray = field(init=False, repr=False, compare=False)
    _flat: np.ndarray = field(init=False, repr=False, compare=False)
    _start_node: np.ndarray = field(init=False, repr=False, compare=False)
    _end_node: np.ndarray = field(init=False, repr=False, compare=False)
    _ready_s: np.ndarray = field(init=False, repr=False, compare=False)
    #: properties of d computed once (the triangle check is O(N^3))
    _memo: dict[Any, Any] = field(init=False, repr=False, compare=False, default_factory=dict)
    _empty_idle: np.ndarray = field(init=False, repr=False, compare=False)
    _at_depot: bool = field(init=False, repr=False, compare=False)
    _paper: bool = field(init=False, repr=False, compare=False)
    _capacity: np.ndarray = field(init=False, repr=False, compare=False)
    _refill_s: np.ndarray = field(init=False, repr=False, compare=False)
    _start_load: np.ndarray = field(init=False, repr=False, compare=False)
    _demand: np.ndarray = field(init=False, repr=False, compare=False)
    _capacitated: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        ll = np.asarray(self.line_length, dtype=float)
        d = np.asarray(self.distance, dtype=float)
        if ll.ndim != 1 or ll.size < 2:
            raise EdvrpError("line_length: needs [0, l_1, .., l_L] with at least one line")
        n = ll.size
        N = d.shape[0] if d.ndim == 4 and d.shape[0] >= n else n  # lines + depot + yards
        if ll[0] != 0:
            raise EdvrpError(f"line_length[0]: the depot has length 0, got {ll[0]}")
        bad = np.flatnonzero(~np.isfinite(ll[1:]) | (ll[1:] <= 0))
        if bad.size:
            raise EdvrpError(f"line_length: line {bad[0] + 1} has non-positive length {ll[bad[0] + 1]}")
        check_upper(ll, "line_length", LENGTH_MAX, "length")
        prof = None
        if self.profile_distance is not None:
            prof = np.asarray(self.profile_distance, dtype=float)
            if prof.ndim == 5 and prof.shape[1] >= n:
                N = prof.shape[1]
            if prof.ndim != 5 or prof.shape[1:] != (N, N, 2, 2) or prof.shape[0] < 1:
                raise EdvrpError(f"profile_distance: shape {prof.shape} should be (P, {N}, {N}, 2, 2) for "
                                 f"{n - 1} lines and {N - n} yards")
            for p in range(prof.shape[0]):
                _check_distance(prof[p], f"profile_distance[{p}]", n, N)
            d = prof[0].copy() if prof.shape[0] == 1 else prof.min(axis=0)
        else:
            _check_distance(d, "distance", n, N)
        if not self.machines:
            raise EdvrpError("machines: at least one machine is needed")
        prof, mp = self._profiles(prof)
        L = n - 1
        ends = f"0 (the depot) or a yard {n}..{N - 1}" if N > n else "0 (the depot; the instance has no yard)"
        for k, m in enumerate(self.machines):
            if not isinstance(m, Machine):
                raise EdvrpError(f"machines[{k}]: not a Machine")
            for key in ("start", "end"):
                v = getattr(m, key)
                if v != 0 and not n <= v < N:
                    what = f"line {v}" if 1 <= v <= L else f"node {v}"
                    raise EdvrpError(f"machines[{k}]: {key} = {v} is {what}; it must be {ends}")
        ids = None
        if self.line_ids is not None:
            ids = _int_vector(self.line_ids, "line_ids", "lines 1..L, no depot")
            if ids.shape != (L,):
                raise EdvrpError(f"line_ids: needs {L} entries (lines 1..{L}, no depot), got {ids.size}")
            if ids.size and ids.min() < 1:
                raise EdvrpError(f"line_ids: {int(ids.min())} is not a line id (ids are >= 1)")
            if np.unique(ids).size != ids.size:
                u, c = np.unique(ids, return_counts=True)
                raise EdvrpError(f"line_ids: {int(u[c > 1][0])} appears twice")
            ids.setflags(write=False)
        object.__setattr__(self, "line_ids", ids)
        lf = np.arange(-1, L, dtype=np.int64) if self.line_field is None else _int_vector(self.line_field, "line_field")
        lr = np.zeros(n, dtype=np.int64) if self.line_rank is None else _int_vector(self.line_rank, "line_rank")
        if lf.shape != (n,):
            raise EdvrpError(f"line_field: needs {n} entries (depot first), got {lf.shape[0] if lf.ndim else 0}")
        if lr.shape != (n,):
            raise EdvrpError(f"line_rank: needs {n} entries (depot first), got {lr.shape[0] if lr.ndim else 0}")
        ll.setflags(write=False)
        d.setflags(write=False)
        lf.setflags(write=False)
        lr.setflags(write=False)
        object.__setattr__(self, "line_length", ll)
        object.__setattr__(self, "distance", d)
        object.__setattr__(self, "machines", tuple(self.machines))
        object.__setattr__(self, "line_field", lf)
        object.__setattr__(self, "line_rank", lr)
        arr = machine_arrays(self.machines)
        for key, v in arr.items():
            v.setflags(write=False)
            object.__setattr__(self, "_" + key, v)
        flat = d.transpose(0, 2, 1, 3).reshape(2 * N, 2 * N).copy()
        flat.setflags(write=False)
        object.__setattr__(self, "_flat", flat)
        start = np.array([m.start for m in self.machines], dtype=np.int64)
        end = np.array([m.end for m in self.machines], dtype=np.int64)
        ready = np.array([m.ready_s for m in self.machines], dtype=float)
        dk = d[start, end, 0, 0] if prof is None else prof[mp, start, end, 0, 0]
        empty = np.where(start == end, 0.0, dk)
        for key, v in (("start_node", start), ("end_node", end), ("ready_s", ready), ("empty_idle", empty)):
            v.setflags(write=False)
            object.__setattr__(self, "_" + key, v)
        object.__setattr__(self, "_at_depot", bool(not start.any() and not end.any()))
        object.__setattr__(self, "_paper", bool(self._at_depot and N == n and not ready.any()))
        self._set_capacity(n, N)

    def _profiles(self, prof: np.ndarray | None) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Check and store ``profile_distance`` and ``machine_profile`` (one profile: both None)."""
        M = len(self.machines)
        mp = None
        if self.machine_profile is not None:
            mp = _int_vector(self.machine_profile, "machine_profile", "one profile per machine")
            if mp.shape != (M,):
                raise EdvrpError(f"machine_profile: needs {M} entries (one per machine), got {mp.size}")
        P = 1 if prof is None else prof.shape[0]
        if mp is not None:
            bad = np.flatnonzero((mp < 0) | (mp >= P))
            if bad.size:
                raise EdvrpError(f"machine_profile[{bad[0]}]: {int(mp[bad[0]])} is not a profile (0..{P - 1})")
        elif P > 1:
            raise EdvrpError(f"machine_profile: needed with {P} distance profiles (one profile per machine)")
        if P == 1:  # one profile is today's instance, exactly
            prof = mp = None
        else:
            assert prof is not None and mp is not None
            prof.setflags(write=False)
            mp.setflags(write=False)
        object.__setattr__(self, "profile_distance", prof)
        object.__setattr__(self, "machine_profile", mp)
        return prof, mp

    def _set_capacity(self, n: int, N: int) -> None:
        """Check and store ``line_demand``, ``refill_sites`` and the machines' capacity vectors."""
        cap = np.array([np.inf if m.capacity is None else m.capacity for m in self.machines], dtype=float)
        tau = np.array([m.refill_s for m in self.machines], dtype=float)
        used = np.array([m.start_load for m in self.machines], dtype=float)
        q = np.zeros(n)
        if self.line_demand is not None:
            try:
                q = np.array(self.line_demand, dtype=float)
            except (TypeError, ValueError):
                raise EdvrpError("line_demand: must be a list of numbers [0, q_1, .., q_L] (depot first)") from None
            if q.shape != (n,):
                raise EdvrpError(f"line_demand: needs {n} entries (depot first), got {q.size}")
            bad = np.flatnonzero(~np.isfinite(q) | (q < 0))
            if bad.size:
                raise EdvrpError(f"line_demand[{bad[0]}]: {q[bad[0]]} is not a demand (a number >= 0)")
            check_upper(q, "line_demand", DEMAND_MAX, "demand", unit="")
            if q[0] != 0:
                raise EdvrpError(f"line_demand[0]: the depot has demand 0, got {q[0]:g}")
            too_big = np.flatnonzero(q > cap.max())
            if too_big.size:
                i = int(too_big[0])
                raise EdvrpError(f"line_demand[{i}]: line {i} needs {q[i]:g} but the largest machine capacity "
                                 f"is {cap.max():g}; no machine can work it in one load")
        sites: tuple[int, ...] = (0,)
        if self.refill_sites is not None:
            arr = _int_vector(list(self.refill_sites), "refill_sites", "nodes: 0 and/or yards")
            for v in arr.tolist():
                if v != 0 and not n <= v < N:
                    raise EdvrpError(f"refill_sites: node {v} is not the depot 0 or a yard "
                                     f"({n}..{N - 1})" if N > n else f"refill_sites: node {v} is not the depot 0 "
                                     "(the instance has no yard)")
            if np.unique(arr).size != arr.size:
                raise EdvrpError("refill_sites: a site is listed twice")
            sites = tuple(int(v) for v in arr)
        object.__setattr__(self, "refill_sites", sites if self.line_demand is not None or
                           self.refill_sites is not None else None)
        q.setflags(write=False)
        for key, v in (("capacity", cap), ("refill_s", tau), ("start_load", used), ("demand", q)):
            v.setflags(write=False)
            object.__setattr__(self, "_" + key, v)
        if self.line_demand is not None:
            object.__setattr__(self, "line_demand", q)
        object.__setattr__(self, "_capacitated", bool(self.line_demand is not None and np.isfinite(cap).any()))

    # -- sizes -------------------------------------------------------------
    @property
    def n_lines(self) -> int:
        """Number of working lines L."""
        return self.line_length.size - 1

    @property
    def n_machines(self) -> int:
        """Number of machines M."""
        return len(self.machines)

    @property
    def n_yards(self) -> int:
        """Number of yards Y (nodes L+1..L+Y)."""
        return self.distance.shape[0] - self.line_length.size

    @property
    def n_nodes(self) -> int:
        """Nodes of d: L+1+Y (depot, lines, yards)."""
        return self.distance.shape[0]

    def is_yard(self, node: int) -> bool:
        """True for a yard node L+1..L+Y."""
        return self.line_length.size <= node < self.distance.shape[0]

    # -- where the machines are -------------------------------------------
    @property
    def paper_case(self) -> bool:
        """The paper's case: no yard, every machine starts and ends at the depot, no ready time.

        The solvers keep their original fast paths when this holds.
        """
        return self._paper

    @property
    def at_depot(self) -> bool:
        """Every machine starts and ends at the depot (ready times and unused yards allowed)."""
        return self._at_depot

    @property
    def start_node(self) -> np.ndarray:
        """(M,) int: node each machine leaves from (0 = depot, or a yard)."""
        return self._start_node

    @property
    def end_node(self) -> np.ndarray:
        """(M,) int: node each machine ends at."""
        return self._end_node

    @property
    def start_flat(self) -> np.ndarray:
        """(M,) int: flat node (:attr:`flat_distance`) of each machine's start, ``2 start_node``."""
        return 2 * self._start_node

    @property
    def end_flat(self) -> np.ndarray:
        """(M,) int: flat node of each machine's end, ``2 end_node``."""
        return 2 * self._end_node

    @property
    def ready_s(self) -> np.ndarray:
        """(M,) float: the time (s) at which each machine can leave its start."""
        return self._ready_s

    @property
    def empty_idle(self) -> np.ndarray:
        """(M,) float: idle metres of each machine's empty route, ``d[start][end][0][0]`` (0 if start = end)."""
        return self._empty_idle

    # -- capacity ------------------------------------------------------------
    @property
    def capacitated(self) -> bool:
        """True when lines have demands and some machine has a capacity: plans need refill stops."""
        return self._capacitated

    @property
    def demand(self) -> np.ndarray:
        """(L+1,) float: q_0 = 0, q_1..q_L (zeros without ``line_demand``)."""
        return self._demand

    @property
    def capacity(self) -> np.ndarray:
        """(M,) float: Q_k (inf for a machine without a capacity)."""
        return self._capacity

    @property
    def refill_time(self) -> np.ndarray:
        """(M,) float: tau_k, seconds per refill or unload stop."""
        return self._refill_s

    @property
    def start_load(self) -> np.ndarray:
        """(M,) float: capacity already used when each machine leaves its start."""
        return self._start_load

    @property
    def sites(self) -> tuple[int, ...]:
        """The refill (or unload) sites: nodes 0 and/or yards (the depot when none are given)."""
        return self.refill_sites if self.refill_sites is not None else (0,)

    # -- distance profiles -------------------------------------------------
    @property
    def n_profiles(self) -> int:
        """Number P of distance profiles (1: one d for every machine, the paper's case)."""
        return 1 if self.profile_distance is None else int(self.profile_distance.shape[0])

    @property
    def has_profiles(self) -> bool:
        """True when machines drive different distances (P >= 2 profiles)."""
        return self.profile_distance is not None

    def profile_of(self, k: int) -> int:
        """The profile of machine k (0 with one profile)."""
        return 0 if self.machine_profile is None else int(self.machine_profile[k])

    @property
    def profiles(self) -> np.ndarray:
        """(M,) int: the profile of each machine (zeros with one profile)."""
        return np.zeros(len(self.machines), dtype=np.int64) if self.machine_profile is None else self.machine_profile

    def profile_d(self, p: int) -> np.ndarray:
        """d of profile p, (N, N, 2, 2) (:attr:`distance` with one profile)."""
        return self.distance if self.profile_distance is None else self.profile_distance[p]

    def machine_distance(self, k: int) -> np.ndarray:
        """d of machine k, (N, N, 2, 2): its profile's distances."""
        return self.profile_d(self.profile_of(k))

    @property
    def profile_flats(self) -> np.ndarray:
        """(P, 2N, 2N), read-only: :attr:`flat_distance` of every profile, built once (without profiles a view
        of :attr:`flat_distance`)."""
        if self.profile_distance is None:
            return self._flat[None]
        if "profile_flats" not in self._memo:
            P, N = self.n_profiles, self.n_nodes
            flats = self.profile_distance.transpose(0, 1, 3, 2, 4).reshape(P, 2 * N, 2 * N).copy()
            flats.setflags(write=False)
            self._memo["profile_flats"] = flats
        return self._memo["profile_flats"]

    def profile_flat(self, p: int) -> np.ndarray:
        """:attr:`flat_distance` of profile p (a view of :attr:`profile_flats`)."""
        return self._flat if self.profile_distance is None else self.profile_flats[p]

    def machine_flat(self, k: int) -> np.ndarray:
        """:attr:`flat_distance` of machine k's profile."""
        return self.profile_flat(self.profile_of(k))

    def without_profiles(self) -> Instance:
        """The relaxation with one d, the elementwise minimum over profiles (:attr:`distance`): every plan
        costs at most as much there, for every objective, as on the instance."""
        if self.profile_distance is None:
            return self
        return dataclasses.replace(self, meta=dict(self.meta), profile_distance=None, machine_profile=None)

    # -- per-machine vectors ----------------------------------------------
    @property
    def work_speed(self) -> np.ndarray:
        return self._work_speed

    @property
    def idle_speed(self) -> np.ndarray:
        return self._idle_speed

    @property
    def work_fuel(self) -> np.ndarray:
        return self._work_fuel

    @property
    def idle_fuel(self) -> np.ndarray:
        return self._idle_fuel

    @property
    def flat_distance(self) -> np.ndarray:
        """d as a 2(L+1+Y) x 2(L+1+Y) matrix: ``D[2i+a, 2j+b] = d[i, j, a, b]``.

        Entrance a of line i is node ``2i+a``; when a line is entered at e the
        machine leaves it from node ``2i + 1 - e``. The depot is node 0 (= 1),
        yard y (node L+y) is ``2(L+y)`` (= ``2(L+y)+1``).
        """
        return self._flat

    # -- properties of d ---------------------------------------------------
    def triangle_violation(self, tol: float = 1e-9) -> float:
        """Largest relative violation of d(x,z) <= d(x,y) + d(y,z) over entrance points (and profiles).

        Checked on the flat matrix over all pairs through every intermediate
        entrance point; 0 means d is a metric closure (shortest-path distances).
        """
        key = ("triangle_violation", tol)
        if key in self._memo:
            return self._memo[key]
        out = 0.0
        for p in range(self.n_profiles):
            D = self.profile_flat(p)
            worst = 0.0
            for y in range(D.shape[0]):
                via = D[:, y : y + 1] + D[y : y + 1, :]
                excess = D - via
                m = float(excess.max())
                if m > worst:
                    worst = m
            scale = max(float(D.max()), 1.0)
            out = max(out, worst / scale if worst > tol * scale else 0.0)
        # O(N^3): minutes at 2000 lines, so computed once per instance (its arrays are read-only)
        self._memo[key] = out
        return out

    def obeys_triangle(self, tol: float = 1e-9) -> bool:
        """True when d satisfies the triangle inequality (to relative ``tol``)."""
        return self.triangle_violation(tol) == 0.0

    def with_machines(self, machines: tuple[Machine, ...], machine_profile: Any = None) -> Instance:
        """A copy with another fleet (with profiles: ``machine_profile`` gives the new machines' profiles).

        A farm instance whose new fleet turns differently (:attr:`Machine.turn_key`) is rebuilt from its farm,
        so its distances are the new machines' drivable ones."""
        machines = tuple(machines)
        if self.farm is not None and machine_profile is None and (
                self.has_profiles or [m.turn_key for m in machines] != [m.turn_key for m in self.machines]):
            return self.farm.to_instance(machines, name=self.name, meta=dict(self.meta))
        if self.profile_distance is not None and machine_profile is None:
            raise EdvrpError("machine_profile: needed for a new fleet of an instance with distance profiles")
        return dataclasses.replace(self, machines=tuple(machines), meta=dict(self.meta),
                                   machine_profile=None if self.profile_distance is None else machine_profile)

    def without_capacity(self) -> Instance:
        """The uncapacitated relaxation: no demands, no capacities, no refill sites (every plan of the
        instance, without its stops, is a plan of the relaxation). An instance that has none of them is
        its own relaxation (no copy: at 2000 lines a copy is 0.65 s of re-checked distances)."""
        if self.line_demand is None and self.refill_sites is None and all(
                m.capacity is None and m.refill_s == 0.0 and m.start_load == 0.0 for m in self.machines):
            return self
        fleet = tuple(m.replace(capacity=None, refill_s=0.0, start_load=0.0) for m in self.machines)
        return dataclasses.replace(self, machines=fleet, meta=dict(self.meta), line_demand=None, refill_sites=None)

    def original_line(self, p: int) -> int:
        """The original id of line p (``line_ids[p-1]``; p itself without ``line_ids``)."""
        return int(p) if self.line_ids is None else int(self.line_ids[p - 1])
