r"""The one evaluator: the paper's formulas, scalar and batched.

For machine k with start node :math:`\sigma_k`, end node :math:`\omega_k`
(0 = the depot, or a yard), ready time :math:`r_k` and steps
(p_1, e_1) .. (p_n, e_n):

.. math::

    s_k = d^*_{\sigma_k p_1 0 e_1} + \sum_{i<n} d^*_{p_i p_{i+1} \bar e_i e_{i+1}}
          + d^*_{p_n \omega_k \bar e_n 0}, \qquad w_k = \sum_i l_{p_i},

    t_k = r_k + s_k / v^v_k + w_k / v^w_k, \qquad
    c_k = (s_k / v^v_k) c^v_k + (w_k / v^w_k) c^w_k,

with :math:`\bar e = 1 - e` and :math:`d^*` machine k's own distances (its profile's,
:meth:`Instance.machine_distance`, when machines turn differently). An empty route idles
:math:`s_k = d^*_{\sigma_k \omega_k 0 0}` (0 when :math:`\sigma_k = \omega_k`;
the paper's case: an empty route costs nothing) and takes :math:`t_k = r_k + s_k / v^v_k`.
With refill stops (a capacitated instance, :attr:`Solution.refills`), a stop at
site r after line :math:`p_i` replaces the leg :math:`p_i \to p_{i+1}` by
:math:`d^*_{p_i r \bar e_i 0} + d^*_{r p_{i+1} 0 e_{i+1}}` (a stop before the first
line: start :math:`\to r \to p_1`), and each of the :math:`n^r_k` stops takes
:math:`\tau_k` seconds: :math:`t_k` gains :math:`n^r_k \tau_k`; a stopped machine
burns no fuel (its engine is off while it refills or unloads), so
:math:`c_k` gains only the detours' idle fuel.

The objectives are s_P = sum_k s_k, t_P = max_k t_k and c_P = sum_k c_k. Every
method's output is re-scored here; no solver's own objective value is reported.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from instances.instance import Instance
from instances.objectives import OBJECTIVES, objective_index, parse_objective
from instances.solution import Solution, Step, Stop
from instances.validate import validate


@dataclass(frozen=True)
class Evaluation:
    """Per-machine idle distance, work distance, time and fuel of a plan (and its refill stops)."""

    idle: np.ndarray
    work: np.ndarray
    time: np.ndarray
    fuel: np.ndarray
    stops: np.ndarray | None = None

    @property
    def distance_total(self) -> float:
        """s_P, total idle distance (m)."""
        return float(self.idle.sum())

    @property
    def makespan(self) -> float:
        """t_P, the largest machine time (s)."""
        return float(self.time.max()) if self.time.size else 0.0

    @property
    def fuel_total(self) -> float:
        """c_P, total fuel (L)."""
        return float(self.fuel.sum())

    @property
    def values(self) -> dict[str, float]:
        """{"distance": s_P, "time": t_P, "fuel": c_P}."""
        return {"distance": self.distance_total, "time": self.makespan, "fuel": self.fuel_total}

    def value(self, objective: str) -> float:
        """The value of one objective."""
        return self.values[parse_objective(objective)]


def route_idle(instance: Instance, route: Sequence[Step], machine: int | None = None,
               stops: Sequence[Stop] = ()) -> float:
    """Idle distance s_k of one route (list of (line, entrance)) driven by ``machine``.

    The route leaves the machine's start node and ends at its end node
    (``machine=None``: from and back to the depot, the paper's route, on :attr:`Instance.distance`;
    a machine drives its own profile's d, :meth:`Instance.machine_distance`). This is
    also the cost of any *piece* of a plan for a machine. ``stops`` are its
    refill stops (after, site): each replaces one leg by the detour through the site.
    """
    if machine is None:
        a = b = 0
        empty = 0.0
    else:
        a, b = int(instance.start_node[machine]), int(instance.end_node[machine])
        empty = float(instance.empty_idle[machine])
    if not route:
        return empty
    d = instance.distance if machine is None else instance.machine_distance(machine)
    via = dict(stops)
    p0, e0 = route[0]
    s = d[a, p0, 0, e0] if 0 not in via else d[a, via[0], 0, 0] + d[via[0], p0, 0, e0]
    for i, ((p, e), (q, f)) in enumerate(zip(route[:-1], route[1:]), start=1):
        r = via.get(i)
        s += d[p, q, 1 - e, f] if r is None else d[p, r, 1 - e, 0] + d[r, q, 0, f]
    pn, en = route[-1]
    return float(s + d[pn, b, 1 - en, 0])


_Metres = TypeVar("_Metres", float, np.ndarray)  # idle and work metres: numbers, or arrays of them


def machine_values(instance: Instance, k: int, idle: _Metres, work: _Metres) -> tuple[_Metres, _Metres]:
    """Machine k's (time, fuel) for idle and work metres (scalars or arrays): t_k with its ready time."""
    t_idle = idle / instance.idle_speed[k]
    t_work = work / instance.work_speed[k]
    return instance.ready_s[k] + t_idle + t_work, t_idle * instance.idle_fuel[k] + t_work * instance.work_fuel[k]


def evaluate(instance: Instance, solution: Solution, check: bool = True) -> Evaluation:
    """Score a plan exactly as the paper defines it (validates it first)."""
    if check:
        validate(instance, solution)
    M = instance.n_machines
    paper = instance.paper_case
    idle = np.zeros(M) if paper else instance.empty_idle.copy()  # machines without a route stay put
    work = np.zeros(M)
    stops = np.zeros(M)
    for k, route in enumerate(solution.routes):
        idle[k] = route_idle(instance, route, k, solution.stops(k))
        work[k] = float(sum(instance.line_length[p] for p, _ in route))
        stops[k] = len(solution.stops(k))
    t_idle = idle / instance.idle_speed
    t_work = work / instance.work_speed
    time = t_idle + t_work if paper else instance.ready_s + t_idle + t_work
    if solution.refills:
        time = time + stops * instance.refill_time
    fuel = t_idle * instance.idle_fuel + t_work * instance.work_fuel
    return Evaluation(idle, work, time, fuel, stops.astype(np.int64))


def score(instance: Instance, solution: Solution) -> Solution:
    """``solution`` validated, with ``values`` filled in by the evaluator and ``instance`` the instance's name.

    The one way a plan read from outside (a file, a warm start) is checked and re-scored: a plan that
    fails validation raises :class:`~instances.errors.InvalidSolution`. (A solver's plan becomes a
    :class:`~instances.result.Result` through ``Result.of``, which does the same.)
    """
    return solution.replace(values=evaluate(instance, solution).values, instance=instance.name)


def batch_machine_totals(instance: Instance, lines: np.ndarray, entrances: np.ndarray,
                         cuts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-machine idle and work distance for P chromosomes at once.

    Parameters
    ----------
    lines, entrances : (P, L) int arrays
        The permutations T: line ids 1..L and their entrances.
    cuts : (P, M-1) int array
        Sorted cut points; machine k serves positions cuts[k-1] .. cuts[k]-1.

    Returns
    -------
    idle, work : (P, M) float arrays
    """
    lines = np.asarray(lines, dtype=np.int64)
    entrances = np.asarray(entrances, dtype=np.int64)
    P, L = lines.shape
    M = instance.n_machines
    cuts = np.asarray(cuts, dtype=np.int64).reshape(P, M - 1)
    pos = np.arange(L)
    # machine of each position = number of cut points <= position
    mach = (cuts[:, None, :] <= pos[None, :, None]).sum(axis=2)
    enter = 2 * lines + entrances
    leave = 2 * lines + 1 - entrances
    first = np.ones((P, L), dtype=bool)
    first[:, 1:] = mach[:, 1:] != mach[:, :-1]
    last = np.ones((P, L), dtype=bool)
    last[:, :-1] = first[:, 1:]
    prev = np.zeros((P, L), dtype=np.int64)
    prev[:, 1:] = leave[:, :-1]
    # a machine's first leg leaves its start, its last one ends at its end (both the depot, 0, in the paper)
    prev[first] = instance.start_flat[mach[first]]
    home = instance.end_flat[mach]
    if instance.has_profiles:  # each machine drives its own profile's d
        D3 = instance.profile_flats
        prof = instance.profiles[mach]
        legs = D3[prof, prev, enter] + np.where(last, D3[prof, leave, home], 0.0)
    else:
        D = instance.flat_distance
        legs = D[prev, enter] + np.where(last, D[leave, home], 0.0)
    key = (np.arange(P)[:, None] * M + mach).ravel()
    idle = np.bincount(key, weights=legs.ravel(), minlength=P * M).reshape(P, M)
    work = np.bincount(key, weights=instance.line_length[lines].ravel(), minlength=P * M).reshape(P, M)
    if not instance.paper_case:
        empty = np.bincount(key, minlength=P * M).reshape(P, M) == 0
        idle = np.where(empty, instance.empty_idle[None, :], idle)
    return idle, work


def batch_evaluate(instance: Instance, lines: np.ndarray, entrances: np.ndarray,
                   cuts: np.ndarray) -> np.ndarray:
    """(s_P, t_P, c_P) of P chromosomes as a (P, 3) array (see :func:`batch_machine_totals`)."""
    idle, work = batch_machine_totals(instance, lines, entrances, cuts)
    t_idle = idle / instance.idle_speed
    t_work = work / instance.work_speed
    time = t_idle + t_work if instance.paper_case else instance.ready_s + t_idle + t_work
    fuel = t_idle * instance.idle_fuel + t_work * instance.work_fuel
    return np.stack([idle.sum(axis=1), time.max(axis=1), fuel.sum(axis=1)], axis=1)


def batch_objective(instance: Instance, lines: np.ndarray, entrances: np.ndarray,
                    cuts: np.ndarray, objective: str) -> np.ndarray:
    """One objective of P chromosomes as a (P,) array."""
    return batch_evaluate(instance, lines, entrances, cuts)[:, objective_index(objective)]


__all__ = ["Evaluation", "evaluate", "score", "route_idle", "machine_values", "batch_evaluate",
           "batch_objective", "batch_machine_totals", "OBJECTIVES"]
