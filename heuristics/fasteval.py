r"""A population evaluator specialised for the GA loop.

It computes exactly the formulas of :mod:`instances.evaluate` (and is tested to
agree with :func:`instances.evaluate.batch_evaluate`), but sums each machine's
legs with a running sum along the row instead of a bincount over P*M keys,
which is several times faster for GA-sized populations. Plans OGA returns are
still re-scored by the one evaluator.

With enter node :math:`2p+e` and leave node :math:`2p+1-e = (2p+e) \oplus 1`,
the leg into position j is ``D[leave_{j-1}, enter_j]`` (``D[start_k, enter_j]``
at a machine's first position; the depot, 0, in the paper's case) and the last
position of a machine adds ``D[leave_j, end_k]``; an empty machine idles
:attr:`~instances.instance.Instance.empty_idle` and every machine's time starts
at its ready time. The paper's case keeps its original, cheaper path. With
distance profiles machine k's legs are those of its profile's flat matrix
(:meth:`~instances.instance.Instance.machine_flat`).

On a capacitated instance a chromosome is decoded with its refill stops
placed by the refill programme (:func:`instances.plans.refill.place_refills`
for its fixed order and entrances, an extension of the paper's decoding): its
score is the value of :func:`decoded_solution`, computed by the compiled
:func:`heuristics.kernels.objective_rows_cap` (plain Python without numba).
"""

from __future__ import annotations

import numpy as np

from heuristics import kernels
from heuristics.chromosome import bounds, machine_of, take, to_solution
from instances.instance import Instance
from instances.objectives import objective_index
from instances.plans.refill import refill_plan
from instances.solution import Solution


def population_values(instance: Instance, lines: np.ndarray, ent: np.ndarray,
                      cuts: np.ndarray) -> np.ndarray:
    """(s_P, t_P, c_P) of P chromosomes as a (P, 3) array."""
    return np.stack([population_objective(instance, lines, ent, cuts, o)
                     for o in ("distance", "time", "fuel")], axis=1)


def population_objective(instance: Instance, lines: np.ndarray, ent: np.ndarray,
                         cuts: np.ndarray, objective: str, mach: np.ndarray | None = None
                         ) -> np.ndarray:
    """One objective of P chromosomes as a (P,) array (``mach``: machine_of(cuts), if known)."""
    which = objective_index(objective)
    if instance.capacitated:
        return capacitated_objective(instance, lines, ent, cuts, which)
    if not instance.paper_case or instance.has_profiles:
        return _placed_objective(instance, lines, ent, cuts, which, mach)
    P, L = lines.shape
    D = instance.flat_distance
    N = D.shape[0]
    Dr = D.ravel()
    enter = 2 * lines + ent
    leave = enter ^ 1
    prev = np.zeros((P, L), dtype=np.int64)
    prev[:, 1:] = leave[:, :-1]
    starts, ends = bounds(cuts, L)
    if cuts.shape[1]:
        m = machine_of(cuts, L) if mach is None else mach
        prev[:, 1:] *= m[:, 1:] == m[:, :-1]  # a machine's first leg starts at the depot
    legs = Dr[prev * N + enter]
    back = Dr[leave * N]  # leave -> depot
    if which == 0:
        # sum of legs + return legs at each non-empty machine's last position
        last = ends - 1
        nonempty = ends > starts
        ret = np.where(nonempty, take(back, np.maximum(last, 0)), 0.0)
        return legs.sum(axis=1) + ret.sum(axis=1)
    # per-machine idle and work distance from running sums along the row
    cs = np.zeros((P, L + 1))
    np.cumsum(legs, axis=1, out=cs[:, 1:])
    cw = np.zeros((P, L + 1))
    np.cumsum(instance.line_length[lines], axis=1, out=cw[:, 1:])
    nonempty = ends > starts
    idle = take(cs, ends) - take(cs, starts)
    idle = idle + np.where(nonempty, take(back, np.maximum(ends - 1, 0)), 0.0)
    work = take(cw, ends) - take(cw, starts)
    t_idle = idle / instance.idle_speed
    t_work = work / instance.work_speed
    if which == 1:
        return (t_idle + t_work).max(axis=1)
    return (t_idle * instance.idle_fuel + t_work * instance.work_fuel).sum(axis=1)


def _placed_objective(instance: Instance, lines: np.ndarray, ent: np.ndarray, cuts: np.ndarray, which: int,
                      mach: np.ndarray | None) -> np.ndarray:
    """:func:`population_objective` with per-machine starts, ends, ready times, empty-route costs and
    distance profiles (machine k's legs in profile p_k's block of the stacked flat matrices)."""
    P, L = lines.shape
    M = cuts.shape[1] + 1
    D = instance.flat_distance
    N = D.shape[0]
    m = machine_of(cuts, L) if mach is None else mach
    if instance.has_profiles:
        Dr = kernels.profile_flats(instance).ravel()  # (P, 2N, 2N) contiguous: a view
        block = np.asarray(instance.profiles, dtype=np.int64)[m] * (N * N)
    else:
        Dr = D.ravel()
        block = 0
    enter = 2 * lines + ent
    leave = enter ^ 1
    prev = np.empty((P, L), dtype=np.int64)
    prev[:, 1:] = leave[:, :-1]
    first = np.ones((P, L), dtype=bool)
    first[:, 1:] = m[:, 1:] != m[:, :-1]
    prev[first] = instance.start_flat[m[first]]
    legs = Dr[block + prev * N + enter]
    back = Dr[block + leave * N + instance.end_flat[m]]  # leave -> that machine's end
    starts, ends = bounds(cuts, L)
    nonempty = ends > starts
    cs = np.zeros((P, L + 1))
    np.cumsum(legs, axis=1, out=cs[:, 1:])
    idle = take(cs, ends) - take(cs, starts)
    idle = np.where(nonempty, idle + take(back, np.maximum(ends - 1, 0)), instance.empty_idle[None, :M])
    if which == 0:
        return idle.sum(axis=1)
    cw = np.zeros((P, L + 1))
    np.cumsum(instance.line_length[lines], axis=1, out=cw[:, 1:])
    work = take(cw, ends) - take(cw, starts)
    t_idle = idle / instance.idle_speed
    t_work = work / instance.work_speed
    if which == 1:
        return (instance.ready_s + t_idle + t_work).max(axis=1)
    return (t_idle * instance.idle_fuel + t_work * instance.work_fuel).sum(axis=1)


def capacitated_objective(instance: Instance, lines: np.ndarray, ent: np.ndarray, cuts: np.ndarray,
                          which: int) -> np.ndarray:
    """One objective (index ``which``) of P chromosomes on a capacitated instance, each route with its
    optimal refill stops for its order and entrances (inf where a route exceeds its machine's capacity
    at some line)."""
    args = (*kernels.profile_args(instance), instance.line_length, instance.idle_speed, instance.work_speed,
            instance.idle_fuel, instance.work_fuel, *kernels.placement(instance), *kernels.capacity_args(instance))
    return kernels.capacity_rows()(np.ascontiguousarray(lines, dtype=np.int64),
                                      np.ascontiguousarray(ent, dtype=np.int64),
                                      np.ascontiguousarray(cuts, dtype=np.int64), *args, which)


def decoded_solution(instance: Instance, objective: str, lines: np.ndarray, ent: np.ndarray,
                     cuts: np.ndarray) -> Solution:
    """One chromosome (1-D arrays) as a plan; on a capacitated instance with its optimal refill stops for
    the chromosome's order and entrances (what :func:`capacitated_objective` scores)."""
    plan = to_solution(lines, ent, cuts)
    return refill_plan(instance, plan, objective, free_entrances=False)
