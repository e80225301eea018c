r"""Several routes on line endpoints: the endpoint fleet model for fuel and makespan.

The multi-machine sibling of :mod:`models.mip.tour`, for a symmetric d that
obeys the triangle inequality. Per model vehicle k (:mod:`models.mip.vehicles`):

* binary idle edges :math:`z^k_{uv}` of the endpoint graph
  (:mod:`models.mip.endpoints`) and depot edges :math:`z^k_{0u}`;
* assignment :math:`a_{ik}` (line i served by k), :math:`\sum_k a_{ik} = 1`;
* machine used :math:`o_k \ge a_{ik}`, :math:`o_k \le \sum_i a_{ik}`.

.. math::

    z^k(\delta(u)) = a_{ik} \ \ \forall u = (i, \cdot), \qquad
    z^k(\delta(0)) = 2 o_k, \qquad
    z^k(\delta(V(S))) \ge 2 a_{ik} \ \ \forall S \subseteq \{1..L\}, i \in S

(a one-line route uses both depot edges of its line). A connectivity cut is
written in whichever of the equivalent forms :math:`z^k(\delta(V(S))) \ge 2 a_{ik}`
or :math:`z^k(E(V(S))) \le \sum_{j \in S} a_{jk} - a_{ik}` has fewer terms
(the endpoint degrees make them equal); separated per vehicle by
:mod:`models.mip.separation` with demand :math:`2 a_{tk}`.

Objectives, with :math:`\alpha_k, \beta_k` the idle and work rates:

* fuel: :math:`\sum_k \alpha_k c \cdot z^k + \beta_k \sum_i l_i a_{ik}`;
  dominated machines are dropped (:func:`models.mip.vehicles.fuel_dominators`);
* time: :math:`\min T`, :math:`T \ge \alpha_k c \cdot z^k + \beta_k \sum_i l_i a_{ik}`,
  plus :math:`T \ge \alpha_k rt_i a_{ik} + \beta_k \sum_j l_j a_{jk}` (rt the
  shortest round trip to line i crossing other lines for free, :func:`models.bounds.round_trips`)
  and :math:`T \ge` the farthest line's round trip
  (:func:`models.bounds.machine_round_trips`).

The machines all start and end at the depot (:attr:`Instance.at_depot`); with
ready times :math:`r_k` the makespan rows read :math:`T \ge r_k + \dots` (an
idle vehicle: :math:`T \ge r_k`). Machines at yards take the directed model.

Both objectives are bounded below by ``static_bound`` (a valid bound, e.g.
:func:`models.bounds.lower_bound`, added as a row). ``idle_bound`` adds
:math:`\sum_k c \cdot z^k \ge` idle_bound: a proven lower bound on the idle
metres of one route serving every line (the distance optimum's bound) bounds
the total idle metres of any plan, since under the triangle inequality
joining depot routes never adds idle metres (the model runs only on a
metric d). Identical vehicles are
ordered by their lowest line (:math:`a_{ik} \le \sum_{j < i} a_{j,k-1}`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from instances.instance import Instance
from instances.objectives import parse_objective
from instances.plans.construct import insert_lines
from models.bounds import machine_round_trips, round_trips
from models.mip.endpoints import EndpointGraph
from models.mip.separation import integer_components, whole_line_cuts
from models.mip.vehicles import machine_plan, make_vehicles, vehicle_routes

Route = list[tuple[int, int]]
Cut = tuple[int, frozenset[int], int]  # (vehicle, lines S, line i in S)


class FleetModel:
    """The endpoint fleet model loaded into HiGHS ``h`` (a :class:`~models.mip.cutloop.CutModel`).

    Column layout: z[k] (E each), then a[k, i] (L each), then o[k], then T (time only).
    """

    scale = 1.0
    lp_share = 0.4
    complete = False

    def __init__(self, instance: Instance, objective: str, h: Any, static_bound: float = 0.0,
                 idle_bound: float = 0.0) -> None:
        self.instance = instance
        self.objective = obj = parse_objective(objective)
        if obj not in ("fuel", "time"):
            raise ValueError("FleetModel: objective must be fuel or time")
        self.graph = g = EndpointGraph.of(instance)
        self.vehicles, note = make_vehicles(instance, obj, True)
        self.note = f"{note}; symmetric endpoint fleet model"
        self.K, self.E, self.L = len(self.vehicles), g.n_edges, instance.n_lines
        self.max_lp_rounds = 200 if self.L >= 2 else 0
        K, E, L = self.K, self.E, self.L
        self.tcol = K * (E + L + 1)
        self.n_cols = self.tcol + (1 if obj == "time" else 0)
        n = self.n_cols
        c = np.zeros(n)
        if obj == "fuel":
            for k in range(K):
                c[self.zc(k)] = self.cost(k)
                c[self.acs(k)] = self.work(k)
        else:
            c[self.tcol] = 1.0
        ub = np.ones(n)
        if obj == "time":
            ub[self.tcol] = math.inf
        h.addCols(n, c, np.zeros(n), ub, 0, np.array([], dtype=np.int32), np.array([], dtype=np.int32),
                  np.array([]))
        if not instance.at_depot:
            raise ValueError("FleetModel: every machine must start and end at the depot")
        rows = _Rows()
        lengths = instance.line_length.astype(float)
        rt = round_trips(instance)
        for i in range(1, L + 1):  # assignment
            rows.add([self.ac(k, i) for k in range(K)], np.ones(K), 1.0, 1.0)
        for k in range(K):
            zc = self.zc(k)
            for u in range(1, 2 * L + 1):  # endpoint degree = a_ik
                inc = g.incident[u]
                rows.add(np.r_[zc[inc], self.ac(k, int(g.line_of[u]))], np.r_[np.ones(inc.size), -1.0], 0.0, 0.0)
            inc = g.incident[0]
            rows.add(np.r_[zc[inc], self.oc(k)], np.r_[np.ones(inc.size), -2.0], 0.0, 0.0)  # depot degree = 2 o_k
            for i in range(1, L + 1):
                rows.add([self.oc(k), self.ac(k, i)], [1.0, -1.0], 0.0, math.inf)
            rows.add(np.r_[self.oc(k), self.acs(k)], np.r_[1.0, -np.ones(L)], -math.inf, 0.0)
            if obj == "time":
                vk = self.vehicles[k]
                r = float(instance.ready_s[vk.machine])
                # T >= r_k + alpha_k idle_k + beta_k work_k
                rows.add(np.r_[self.tcol, zc, self.acs(k)], np.r_[1.0, -self.cost(k), -self.work(k)], r, math.inf)
                # T >= r_k + alpha_k rt_i a_ik + beta_k sum_j l_j a_jk
                for i in range(1, L + 1):
                    w = -self.work(k)
                    w[i - 1] -= vk.alpha * rt[i]
                    rows.add(np.r_[self.tcol, self.acs(k)], np.r_[1.0, w], r, math.inf)
        # symmetry among identical vehicles: ordered by lowest line
        for k, vk in enumerate(self.vehicles):
            if vk.rank == 0:
                continue
            prev = next(j for j, vj in enumerate(self.vehicles) if vj.group == vk.group and vj.rank == vk.rank - 1)
            for i in range(1, L + 1):
                rows.add([self.ac(k, i)] + [self.ac(prev, j) for j in range(1, i)], [1.0] + [-1.0] * (i - 1),
                         -math.inf, 0.0)
        self.trip = 0.0
        if obj == "time":
            tau = machine_round_trips(instance)
            self.trip = max(min(instance.ready_s[vk.machine] + vk.alpha * tau[vk.machine, i] + vk.beta * lengths[i]
                                for vk in self.vehicles) for i in range(1, L + 1))
            rows.add([self.tcol], [1.0], max(static_bound, self.trip), math.inf)
        else:
            rows.add(np.flatnonzero(c), c[c != 0], static_bound, math.inf)
        if idle_bound > 0:
            rows.add(np.concatenate([self.zc(k) for k in range(K)]), np.tile(g.cost.astype(float), K),
                     float(idle_bound), math.inf)
            self.note += f"; total idle >= {idle_bound:.6g} m (distance bound)"
        rows.load(h)
        self.static_bound = max(static_bound, self.trip)

    # -- columns ----------------------------------------------------------------
    def zc(self, k: int) -> np.ndarray:
        return k * self.E + np.arange(self.E)

    def ac(self, k: int, i: int) -> int:  # i in 1..L
        return self.K * self.E + k * self.L + (i - 1)

    def acs(self, k: int) -> np.ndarray:
        return self.K * self.E + k * self.L + np.arange(self.L)

    def oc(self, k: int) -> int:
        return self.K * (self.E + self.L) + k

    def cost(self, k: int) -> np.ndarray:
        return self.vehicles[k].alpha * self.graph.cost

    def work(self, k: int) -> np.ndarray:
        return self.vehicles[k].beta * self.instance.line_length[1:].astype(float)

    # -- the CutModel protocol --------------------------------------------------------
    def integer_columns(self) -> np.ndarray:
        return np.arange(self.tcol)

    def start_columns(self, plan: Sequence[Route]) -> np.ndarray:
        vroutes = vehicle_routes(self.instance, self.objective, self.vehicles, plan)
        x = np.zeros(self.n_cols)
        tk = [self.static_bound]
        for k, r in enumerate(vroutes):
            z = self.graph.route_edges(r)
            x[self.zc(k)] = z
            for p, _ in r:
                x[self.ac(k, p)] = 1.0
            if r:
                x[self.oc(k)] = 1.0
            ready = float(self.instance.ready_s[self.vehicles[k].machine]) if self.objective == "time" else 0.0
            tk.append(ready + float(self.cost(k) @ z + sum(self.work(k)[p - 1] for p, _ in r)))
        if self.objective == "time":
            x[self.tcol] = max(tk)
        return x

    def separate(self, x: np.ndarray) -> list[Cut]:
        cuts: list[Cut] = []
        for k in range(self.K):
            need = np.r_[0.0, 2.0 * x[self.acs(k)]]
            cuts.extend((k, S, t) for S, t in whole_line_cuts(self.graph.support(x[self.zc(k)]), need))
        return cuts

    def subtour_cuts(self, x: np.ndarray) -> list[Cut]:
        cuts: list[Cut] = []
        for k in range(self.K):
            served = np.r_[False, x[self.acs(k)] > 0.5]
            cuts.extend((k, S, min(S)) for S in integer_components(self.graph.support(x[self.zc(k)], 0.5), served))
        return cuts

    def read(self, x: np.ndarray) -> tuple[list[Route], list[Cut]]:
        vroutes: list[Route] = []
        for k in range(self.K):
            served = set(int(i) for i in np.flatnonzero(x[self.acs(k)] > 0.5) + 1)
            route, others = self.graph.walk(x[self.zc(k)])
            lost = [p for c in others if c[0] in served for p in c]
            if lost:
                route = insert_lines(self.instance, [route], lost, open_routes=1)[0]
            vroutes.append(route)
        return machine_plan(self.instance, self.vehicles, vroutes), self.subtour_cuts(x)

    def cut_row(self, cut: Cut) -> tuple[np.ndarray, np.ndarray, float, float]:
        k, S, i = cut
        g = self.graph
        inS = np.zeros(self.L + 1, dtype=bool)
        inS[list(S)] = True
        iu, iv = inS[g.line_of[g.u]], inS[g.line_of[g.v]]
        inside = np.flatnonzero(iu & iv)
        cross = np.flatnonzero(iu ^ iv)
        if inside.size + len(S) <= cross.size + 1:
            # z(E(V(S))) - sum_{j in S \ i} a_jk <= 0
            others = [self.ac(k, j) for j in sorted(S) if j != i]
            idx = np.concatenate([self.zc(k)[inside], np.array(others, dtype=np.int64)])
            val = np.concatenate([np.ones(inside.size), -np.ones(len(others))])
            return idx, val, -math.inf, 0.0
        idx = np.concatenate([self.zc(k)[cross], [self.ac(k, i)]])
        val = np.concatenate([np.ones(cross.size), [-2.0]])
        return idx, val, 0.0, math.inf


class _Rows:
    """Rows collected in Python and loaded into HiGHS in one ``addRows`` call."""

    def __init__(self) -> None:
        self.lo: list[float] = []
        self.hi: list[float] = []
        self.idx: list[np.ndarray] = []
        self.val: list[np.ndarray] = []

    def add(self, idx: Any, val: Any, lo: float, hi: float) -> None:
        self.idx.append(np.asarray(idx, dtype=np.int64))
        self.val.append(np.asarray(val, dtype=float))
        self.lo.append(lo)
        self.hi.append(hi)

    def load(self, h: Any) -> None:
        nnz = np.cumsum([0] + [x.size for x in self.idx])
        h.addRows(len(self.lo), np.array(self.lo), np.array(self.hi), int(nnz[-1]), nnz[:-1].astype(np.int32),
                  np.concatenate(self.idx).astype(np.int32), np.concatenate(self.val))


__all__ = ["FleetModel", "Cut"]
