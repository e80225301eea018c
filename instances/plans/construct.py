r"""Constructive plans shared by every method: nearest tour, exact split, cheapest insertion.

These are pure functions of an :class:`~instances.instance.Instance`, so the
exact models (MIP start, routing start, report starts) and the heuristics use
the same code (``heuristics`` and ``models`` never import each other).

Flat nodes: entrance a of line i is ``2i + a`` of
:attr:`Instance.flat_distance` D; a step (p, e) enters at ``2p + e`` and leaves
at ``2p + 1 - e``; the depot is node 0, machine k starts at
``Instance.start_flat[k]`` and ends at ``Instance.end_flat[k]`` (both 0 in the
paper's case).

* :func:`nearest_tour` -- from the depot (or a given start), repeatedly the
  nearest entrance of a line not yet served; O(L^2).
* :func:`piece_costs` -- idle and work metres of every consecutive piece a..b-1
  of a step sequence driven by machine k (from its start to its end): **the
  one helper for "the cost of machine k driving a piece"**, with
  :func:`machine_piece_cost` turning metres into k's objective contribution
  (its ready time included for the makespan).
* :func:`split_tour` -- the optimal cut of a fixed step sequence into
  consecutive routes, machine ``order[0]`` taking the first (possibly empty)
  piece, ``order[1]`` the next, ...; exact for that order by the DP

  .. math::

      f_{r+1}(b) = \min_{a \le b} f_r(a) \oplus c_{k_r}(a, b), \qquad f_0 = (0, \infty, \dots)

  with :math:`\oplus` = + (distance, fuel) or max (time) and
  :math:`c_k(a, b)` the cost of machine k serving steps a..b-1 from its start
  to its end (its empty route's cost for a = b); O(M L^2), vectorised.
* :func:`insert_lines` -- cheapest insertion of lines into a plan (both
  entrances, every position of every route), the repair of an incomplete plan.
* :func:`nearest_fleet` -- every machine grows its own route from where it is
  (the next step is the one that raises the objective least); a start for
  instances whose machines are spread over yards.
* :func:`start_plan` -- the constructive plan of the exact solvers: the best
  of the split nearest tour and, when machines are not all at the depot,
  :func:`nearest_fleet`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from instances.instance import Instance
from instances.objectives import parse_objective
from instances.plans.segments import flat_of

Step = tuple[int, int]
Route = list[Step]


def nearest_tour(instance: Instance, start: int = 0) -> Route:
    """A nearest-neighbour tour of all lines from flat node ``start`` (the depot), as (line, entrance) steps.

    From the current exit point go to the closest entrance of a line not yet
    served (ties: the lowest flat node).
    """
    D = instance.flat_distance
    L = instance.n_lines
    todo = np.zeros(D.shape[0], dtype=bool)
    todo[2: 2 * L + 2] = True
    at, steps = int(start), []
    for _ in range(L):
        cand = np.where(todo, D[at], np.inf)
        node = int(cand.argmin())
        p, e = node // 2, node % 2
        steps.append((p, e))
        todo[2 * p: 2 * p + 2] = False
        at = 2 * p + 1 - e
    return steps


def piece_costs(instance: Instance, steps: Sequence[Step], machine: int | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """Idle and work metres of every consecutive piece a..b-1 of ``steps``: two (n+1, n+1) arrays.

    Entry [a, b] is the piece a..b-1 driven by ``machine`` from its start to
    its end (``None``: from and back to the depot, the paper's route); [a, a]
    is that machine's empty route (:attr:`Instance.empty_idle`, 0 for the
    depot) and [a, b] = +inf for a > b. Idle metres are exactly what
    :func:`instances.evaluate.route_idle` gives the piece (on the machine's own d).
    """
    D = flat_of(instance, machine)
    n = len(steps)
    s0 = e0 = 0
    empty = 0.0
    if machine is not None:
        s0, e0 = int(instance.start_flat[machine]), int(instance.end_flat[machine])
        empty = float(instance.empty_idle[machine])
    if n == 0:
        return np.full((1, 1), empty), np.zeros((1, 1))
    enter = np.array([2 * p + e for p, e in steps])
    leave = np.array([2 * p + 1 - e for p, e in steps])
    inner = np.r_[0.0, np.cumsum(D[leave[:-1], enter[1:]])]  # idle from step 0 to step i
    work = np.r_[0.0, np.cumsum(instance.line_length[[p for p, _ in steps]])]
    A = np.arange(n + 1)[:, None]
    B = np.arange(n + 1)[None, :]
    lo, hi = np.minimum(A, n - 1), np.maximum(B - 1, 0)
    idle = D[s0, enter[lo]] + inner[hi] - inner[lo] + D[leave[hi], e0]
    w = np.broadcast_to(work[B] - work[A], idle.shape)
    idle = np.where(B > A, idle, np.where(B == A, empty, np.inf))
    w = np.where(B > A, w, np.where(B == A, 0.0, np.inf))
    return idle, w


def machine_piece_cost(instance: Instance, objective: str, k: int, idle: np.ndarray, work: np.ndarray) -> np.ndarray:
    """Machine k's objective contribution for idle and work metres (elementwise).

    distance: idle; time: ready_k + idle / v_v + work / v_w; fuel:
    (idle / v_v) c_v + (work / v_w) c_w (the one evaluator's formulas).
    """
    objective = parse_objective(objective)
    if objective == "distance":
        return idle
    with np.errstate(invalid="ignore"):
        t_idle = idle / instance.idle_speed[k]
        t_work = work / instance.work_speed[k]
        if objective == "time":
            return t_idle + t_work if not instance.ready_s[k] else instance.ready_s[k] + t_idle + t_work
        return t_idle * instance.idle_fuel[k] + t_work * instance.work_fuel[k]


def split_tour(instance: Instance, steps: Sequence[Step], objective: str,
               order: Sequence[int] | None = None) -> tuple[list[Route], float]:
    """The best cut of ``steps`` into consecutive routes for a fixed machine order (see the module docstring).

    Returns one route per instance machine (machine ``order[r]`` gets the r-th
    piece; machines outside ``order`` stay home) and the objective value of
    that plan (as the evaluator computes it). Each piece is priced for its
    own machine (:func:`piece_costs`), so the DP is exact for the order even
    when machines start and end at different yards or have ready times.
    """
    objective = parse_objective(objective)
    M = instance.n_machines
    order = list(range(M)) if order is None else [int(k) for k in order]
    steps = list(steps)
    n = len(steps)
    routes: list[Route] = [[] for _ in range(M)]
    combine = np.maximum if objective == "time" else np.add
    paper = instance.paper_case
    rest = 0.0  # machines outside the order stay home at their empty route's cost
    if not paper:
        for k in set(range(M)) - set(order):
            e = np.array([instance.empty_idle[k]])
            rest = float(combine(rest, machine_piece_cost(instance, objective, k, e, np.zeros(1))[0]))
    if n == 0:
        if paper:
            return routes, 0.0
        for k in order:
            e = np.array([instance.empty_idle[k]])
            rest = float(combine(rest, machine_piece_cost(instance, objective, k, e, np.zeros(1))[0]))
        return routes, rest
    shared = piece_costs(instance, steps) if paper and not instance.has_profiles else None
    costs = []
    for k in order:
        idle, work = shared if shared is not None else piece_costs(instance, steps, k)
        costs.append(machine_piece_cost(instance, objective, k, idle, work))
    value, pieces = order_dp(costs, objective == "time")
    for k, (a, b) in zip(order, pieces):
        routes[k] = steps[a:b]
    return routes, value if paper else float(combine(value, rest))


def order_dp(costs: Sequence[np.ndarray], is_max: bool) -> tuple[float, list[tuple[int, int]]]:
    r"""The split DP of the module docstring over given piece-cost tables, one per order position.

    ``costs[r][a, b]`` is the cost of the r-th machine of the order serving
    pieces a..b-1 ([a, a]: its empty route; +inf for a > b). Returns the
    optimal value :math:`f_R(n)` and the piece (a, b) of every position;
    O(R n^2), vectorised over (a, b). The one DP behind :func:`split_tour`
    and :func:`instances.plans.split.optimal_split`'s order search.
    """
    n = costs[0].shape[0] - 1
    combine = np.maximum if is_max else np.add
    f = np.full(n + 1, np.inf)
    f[0] = 0.0
    choice = []
    for c in costs:
        cand = combine(f[:, None], c)
        arg = cand.argmin(axis=0)
        f = cand[arg, np.arange(n + 1)]
        choice.append(arg)
    pieces = [(0, 0)] * len(costs)
    b = n
    for r in range(len(costs) - 1, -1, -1):
        a = int(choice[r][b])
        pieces[r] = (a, b)
        b = a
    return float(f[n]), pieces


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
                 open_routes: int | None = None, machines: Sequence[int] | None = None) -> list[Route]:
    """Insert ``lines`` one by one at their cheapest place by idle metres (both entrances, every gap).

    ``open_routes`` (default: the number of machines) caps how many non-empty
    routes the plan may have; while fewer are used a line may also start a new
    route on an empty machine. Route ``ri`` is driven by machine
    ``machines[ri]`` (default: machine ri; the plan is then padded to one
    route per machine), from its start to its end; with ``machines=None`` on a
    plan of depot routes (the paper's case) every route is from and back to
    the depot.
    """
    if machines is None:
        out = [list(r) for r in routes] + [[] for _ in range(instance.n_machines - len(routes))]
        who = list(range(len(out)))
    else:
        out = [list(r) for r in routes]
        who = [int(k) for k in machines]
    cap = instance.n_machines if open_routes is None else open_routes
    # a plan of more routes than machines (the machine-free distance model) is made of depot routes
    placed = not instance.paper_case and all(k < instance.n_machines for k in who)
    first = [int(instance.start_flat[k]) if placed else 0 for k in who]
    last = [int(instance.end_flat[k]) if placed else 0 for k in who]
    own = [flat_of(instance, k if k < instance.n_machines else None) for k in who]  # each route's own d
    for p in lines:
        best = (math.inf, 0, 0, 0)
        used = sum(1 for r in out if r)
        for ri, r in enumerate(out):
            if not r and used >= cap:
                continue
            D = own[ri]
            for g in range(len(r) + 1):
                lv = first[ri] if g == 0 else 2 * r[g - 1][0] + 1 - r[g - 1][1]
                en = last[ri] if g == len(r) else 2 * r[g][0] + r[g][1]
                for e in (0, 1):
                    # an empty route's own cost is d[start][end] (0 when start = end: d[i][i] is never used)
                    base = D[lv, en] if (r or lv != en) else 0.0
                    delta = D[lv, 2 * p + e] + D[2 * p + 1 - e, en] - base
                    if delta < best[0]:
                        best = (delta, ri, g, e)
        _, ri, g, e = best
        out[ri].insert(g, (int(p), int(e)))
    return out


def nearest_fleet(instance: Instance, objective: str) -> list[Route]:
    """Every machine grows its own route from its start; each step is the cheapest growth.

    At each step, over every machine k and every line p not yet served and
    entrance e, append (p, e) to k's route; the objective of the plan
    (:func:`machine_piece_cost`: the makespan, or the sum for distance and
    fuel, each route closed at its machine's end) after the best such append
    is taken (ties: the lowest machine, line, entrance). O(L^2 M). A start for
    instances whose machines are spread over yards, where one tour from the
    depot split in machine order serves the wrong machines.
    """
    objective = parse_objective(objective)
    Dk = [instance.machine_flat(k) for k in range(instance.n_machines)]
    L, M = instance.n_lines, instance.n_machines
    routes: list[Route] = [[] for _ in range(M)]
    at = instance.start_flat.astype(np.int64).copy()
    idle = np.zeros(M)  # idle metres so far, without the way to the end
    work = np.zeros(M)
    ends = instance.end_flat
    todo = np.ones(L + 1, dtype=bool)
    todo[0] = False
    cand_p = np.repeat(np.arange(1, L + 1), 2)
    cand_e = np.tile([0, 1], L)
    closed = instance.empty_idle.astype(float)

    def cost(k: int, i: np.ndarray, w: np.ndarray) -> np.ndarray:
        return machine_piece_cost(instance, objective, k, i, w)

    current = np.array([cost(k, np.array([closed[k]]), np.zeros(1))[0] for k in range(M)])
    for _ in range(L):
        best = (math.inf, 0, 0, 0)
        live = todo[cand_p]
        p, e = cand_p[live], cand_e[live]
        for k in range(M):
            D = Dk[k]
            ni = idle[k] + D[at[k], 2 * p + e]
            nw = work[k] + instance.line_length[p]
            new = cost(k, ni + D[2 * p + 1 - e, ends[k]], nw)
            if objective == "time":
                others = np.delete(current, k).max() if M > 1 else 0.0
                total = np.maximum(new, others)
                total = total + 1e-9 * new  # among equal makespans, the cheaper machine time
            else:
                total = new - current[k]
            j = int(np.argmin(total))
            if total[j] < best[0]:
                best = (float(total[j]), k, int(p[j]), int(e[j]))
        _, k, q, f = best
        D = Dk[k]
        routes[k].append((q, f))
        idle[k] += D[at[k], 2 * q + f]
        work[k] += instance.line_length[q]
        at[k] = 2 * q + 1 - f
        todo[q] = False
        current[k] = cost(k, np.array([idle[k] + D[at[k], ends[k]]]), np.array([work[k]]))[0]
    return routes


def start_plan(instance: Instance, objective: str) -> list[Route]:
    """The constructive start of the exact solvers: :func:`best_split` of the :func:`nearest_tour`,
    and when the machines are not all at the depot also :func:`nearest_fleet`; the better by the evaluator."""
    from instances.evaluate import evaluate
    from instances.solution import Solution

    routes, _ = best_split(instance, nearest_tour(instance), objective)
    if instance.at_depot:
        return routes
    fleet = nearest_fleet(instance, objective)
    value = evaluate(instance, Solution(routes), check=False).value(objective)
    if evaluate(instance, Solution(fleet), check=False).value(objective) < value:
        return fleet
    return routes


__all__ = ["nearest_tour", "split_tour", "order_dp", "best_split", "piece_costs", "machine_piece_cost", "insert_lines",
           "nearest_fleet", "start_plan"]
