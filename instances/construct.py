r"""Constructive plans shared by every method: nearest tour, exact split, cheapest insertion.

These are pure functions of an :class:`~instances.instance.Instance`, so the
exact models (MIP start, routing start, report starts) and the heuristics use
the same code (``heuristics`` and ``models`` never import each other).

Flat nodes: entrance a of line i is ``2i + a`` of
:attr:`Instance.flat_distance` D; a step (p, e) enters at ``2p + e`` and leaves
at ``2p + 1 - e``; the depot is node 0.

* :func:`nearest_tour` -- from the depot, repeatedly the nearest entrance of
  a line not yet served; O(L^2).
* :func:`split_tour` -- the optimal cut of a fixed step sequence into
  consecutive routes, machine ``order[0]`` taking the first (possibly empty)
  piece, ``order[1]`` the next, ...; exact for that order by the DP

  .. math::

      f_{r+1}(b) = \min_{a \le b} f_r(a) \oplus c_{k_r}(a, b), \qquad f_0 = (0, \infty, \dots)

  with :math:`\oplus` = + (distance, fuel) or max (time) and
  :math:`c_k(a, b)` the cost of machine k serving steps a..b-1 from and back
  to the depot (0 for an empty piece); O(M L^2), vectorised.
* :func:`insert_lines` -- cheapest insertion of lines into a plan (both
  entrances, every position of every route), the repair of an incomplete plan.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from instances.instance import Instance
from instances.objectives import parse_objective

Step = tuple[int, int]
Route = list[Step]


def nearest_tour(instance: Instance) -> Route:
    """A nearest-neighbour tour of all lines from the depot, as (line, entrance) steps.

    From the current exit point go to the closest entrance of a line not yet
    served (ties: the lowest flat node).
    """
    D = instance.flat_distance
    L = instance.n_lines
    todo = np.ones(2 * L + 2, dtype=bool)
    todo[:2] = False
    at, steps = 0, []
    for _ in range(L):
        cand = np.where(todo, D[at], np.inf)
        node = int(cand.argmin())
        p, e = node // 2, node % 2
        steps.append((p, e))
        todo[2 * p: 2 * p + 2] = False
        at = 2 * p + 1 - e
    return steps


def piece_costs(instance: Instance, steps: Sequence[Step]) -> tuple[np.ndarray, np.ndarray]:
    """Idle and work metres of every consecutive piece a..b-1 of ``steps``: two (n+1, n+1) arrays.

    Entry [a, b] is the piece a..b-1 driven from and back to the depot (0 for
    a == b, +inf for a > b).
    """
    D = instance.flat_distance
    n = len(steps)
    if n == 0:
        return np.zeros((1, 1)), np.zeros((1, 1))
    enter = np.array([2 * p + e for p, e in steps])
    leave = np.array([2 * p + 1 - e for p, e in steps])
    inner = np.r_[0.0, np.cumsum(D[leave[:-1], enter[1:]])]  # idle from step 0 to step i
    work = np.r_[0.0, np.cumsum(instance.line_length[[p for p, _ in steps]])]
    A = np.arange(n + 1)[:, None]
    B = np.arange(n + 1)[None, :]
    lo, hi = np.minimum(A, n - 1), np.maximum(B - 1, 0)
    idle = D[0, enter[lo]] + inner[hi] - inner[lo] + D[leave[hi], 0]
    w = np.broadcast_to(work[B] - work[A], idle.shape)
    idle = np.where(B > A, idle, np.where(B == A, 0.0, np.inf))
    w = np.where(B > A, w, np.where(B == A, 0.0, np.inf))
    return idle, w


def machine_piece_cost(instance: Instance, objective: str, k: int, idle: np.ndarray, work: np.ndarray) -> np.ndarray:
    """Machine k's objective contribution for idle and work metres (elementwise)."""
    objective = parse_objective(objective)
    if objective == "distance":
        return idle
    with np.errstate(invalid="ignore"):
        t_idle = idle / instance.idle_speed[k]
        t_work = work / instance.work_speed[k]
        if objective == "time":
            return t_idle + t_work
        return t_idle * instance.idle_fuel[k] + t_work * instance.work_fuel[k]


def split_tour(instance: Instance, steps: Sequence[Step], objective: str,
               order: Sequence[int] | None = None) -> tuple[list[Route], float]:
    """The best cut of ``steps`` into consecutive routes for a fixed machine order (see the module docstring).

    Returns one route per instance machine (machine ``order[r]`` gets the r-th
    piece; machines outside ``order`` stay home) and the objective value of
    that plan (as the evaluator computes it).
    """
    objective = parse_objective(objective)
    M = instance.n_machines
    order = list(range(M)) if order is None else [int(k) for k in order]
    steps = list(steps)
    n = len(steps)
    routes: list[Route] = [[] for _ in range(M)]
    if n == 0:
        return routes, 0.0
    idle, work = piece_costs(instance, steps)
    combine = np.maximum if objective == "time" else np.add
    f = np.full(n + 1, np.inf)
    f[0] = 0.0
    choice = []
    for k in order:
        c = machine_piece_cost(instance, objective, k, idle, work)
        cand = combine(f[:, None], c)
        arg = cand.argmin(axis=0)
        f = cand[arg, np.arange(n + 1)]
        choice.append(arg)
    b = n
    for r in range(len(order) - 1, -1, -1):
        a = int(choice[r][b])
        routes[order[r]] = steps[a:b]
        b = a
    return routes, float(f[n])


def best_split(instance: Instance, steps: Sequence[Step], objective: str) -> tuple[list[Route], float]:
    """:func:`split_tour` over two machine orders (index order; fastest work speed first), the better."""
    best: tuple[list[Route], float] | None = None
    orders = [list(range(instance.n_machines)),
              [int(k) for k in np.argsort(-instance.work_speed, kind="stable")]]
    for order in orders:
        routes, val = split_tour(instance, steps, objective, order)
        if best is None or val < best[1]:
            best = (routes, val)
    assert best is not None
    return best


def insert_lines(instance: Instance, routes: Sequence[Sequence[Step]], lines: Sequence[int],
                 open_routes: int | None = None) -> list[Route]:
    """Insert ``lines`` one by one at their cheapest place by idle metres (both entrances, every gap).

    ``open_routes`` (default: the number of machines) caps how many non-empty
    routes the plan may have; while fewer are used a line may also start a new
    route on an empty machine.
    """
    D = instance.flat_distance
    out = [list(r) for r in routes] + [[] for _ in range(instance.n_machines - len(routes))]
    cap = instance.n_machines if open_routes is None else open_routes
    for p in lines:
        best = (math.inf, 0, 0, 0)
        used = sum(1 for r in out if r)
        for ri, r in enumerate(out):
            if not r and used >= cap:
                continue
            for g in range(len(r) + 1):
                lv = 0 if g == 0 else 2 * r[g - 1][0] + 1 - r[g - 1][1]
                en = 0 if g == len(r) else 2 * r[g][0] + r[g][1]
                for e in (0, 1):
                    delta = D[lv, 2 * p + e] + D[2 * p + 1 - e, en] - D[lv, en]
                    if delta < best[0]:
                        best = (delta, ri, g, e)
        _, ri, g, e = best
        out[ri].insert(g, (int(p), int(e)))
    return out


__all__ = ["nearest_tour", "split_tour", "best_split", "piece_costs", "machine_piece_cost", "insert_lines"]
