r"""Optimal refill stops (and entrances) of a fixed line order: a dynamic programme.

A capacitated machine k (capacity :math:`Q_k`, stop time :math:`\tau_k`, start load
:math:`u_k`) serves lines :math:`x_1 .. x_n` in this order. Between two lines, or
before the first, it may drive to a refill site r (the depot or a yard that is a
site) and refill or unload; a *trip* is the run of lines between two stops, and
its demands add up to at most :math:`Q_k` (the first trip to at most
:math:`Q_k - u_k`). Over the stop positions and, optionally, the entrances, the
programme minimises the route's cost for one objective, which for one route is
linear in its idle metres s and its number of stops n:

.. math::

    \mathrm{cost} = \alpha_k s + \beta_k n, \qquad (\alpha_k, \beta_k) =
    \begin{cases} (1, 0) & \text{distance} \\ (1 / v^v_k, \tau_k) & \text{time} \\
    (c^v_k / v^v_k, 0) & \text{fuel} \end{cases}

(the work terms are constant for a fixed order; a stopped machine burns no fuel).
Time is the machine's own time :math:`t_k`; minimising each route's time minimises
the makespan for a fixed assignment.

**The programme.** With the flat matrix D (entrance a of line i is node 2i + a;
the leg out of line j driven in direction b leaves node :math:`2x_j + 1 - b`), the
leg through the best site is

.. math:: R(u, v) = \min_{r \in \text{sites}} D[u, 2r] + D[2r, v].

Let :math:`H_j[b]` be the least cost of lines 1..j with line j driven in direction
b and a trip ending after j, and :math:`E_i[a]` the least cost of being at the
start of a new trip that enters line i+1 in direction a:

.. math::

    E_0[a] = \alpha D[s_k, 2x_1 + a], \qquad
    E_i[a] = \min_b H_i[b] + \alpha R(2x_i + 1 - b, 2x_{i+1} + a) + \beta,

    H_j[b] = \min_{i < j,\; q(x_{i+1..j}) \le \mathrm{cap}_i} \min_a E_i[a] + \alpha S_{i+1..j}[a, b],

with S the segments' min-plus matrices of :mod:`instances.plans.segments` and
:math:`\mathrm{cap}_0 = Q_k - u_k` (:math:`Q_k` for a trip after a stop). A machine
that starts part-loaded may also stop before its first line
(:math:`E_0[a]` through a site, :math:`\mathrm{cap}_0 = Q_k`; also offered to a full
machine, since with a non-metric d the way through a site can be the shorter one). The route costs
:math:`\min_b H_n[b] + \alpha D[2x_n + 1 - b, z_k]`. For each j the scan over i
stops as soon as the trip's demand exceeds the capacity, so the work is
O(n T) for trips of at most T lines; it is exact for any d (metric or not).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from instances.errors import EdvrpError
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.solution import Route, Solution, Step, Stop

INF = math.inf


@dataclass(frozen=True)
class RefilledRoute:
    """One route with its refill stops, as the programme placed them.

    ``cost`` is :math:`\\alpha s + \\beta n` for the objective it was placed for,
    ``idle`` its idle metres s (detours included) and ``stops`` the (after, site) pairs.
    """

    route: Route
    stops: tuple[Stop, ...]
    idle: float
    cost: float


def route_weights(instance: Instance, objective: str, k: int) -> tuple[float, float]:
    r"""(alpha, beta) of the route cost :math:`\alpha s + \beta n` of machine k for ``objective``."""
    obj = parse_objective(objective)
    if obj == "distance":
        return 1.0, 0.0
    vv = float(instance.idle_speed[k])
    if obj == "time":
        return 1.0 / vv, float(instance.refill_time[k])
    return float(instance.idle_fuel[k]) / vv, 0.0


def site_leg(instance: Instance, u: int, v: int, machine: int | None = None) -> tuple[float, int]:
    """``R(u, v)`` and its site: the shortest leg from flat node u to flat node v through a refill site
    (on ``machine``'s d; None: :attr:`Instance.distance`)."""
    D = instance.flat_distance if machine is None else instance.machine_flat(machine)
    sites = np.asarray(instance.sites, dtype=np.int64)
    via = D[u, 2 * sites] + D[2 * sites, v]
    best = int(np.argmin(via))
    return float(via[best]), int(sites[best])


def _leg(D: np.ndarray, u: int, b: int, v: int, a: int) -> float:
    """Plain leg from line u driven in direction b to line v entered at a."""
    return float(D[2 * u + 1 - b, 2 * v + a])


def place_refills(instance: Instance, route: Sequence[Step], objective: str, machine: int,
                  free_entrances: bool = True) -> RefilledRoute | None:
    """Optimal refill stops of ``route`` for ``machine`` (and entrances unless ``free_entrances`` is False).

    Returns None when no placement fits the capacity (a line needs more than the
    machine's capacity, or the instance has no refill site and the lines need more
    than one load). On an uncapacitated machine it returns the route (with optimal
    entrances if asked) and no stops. See the module docstring for the programme.
    """
    from instances.evaluate import route_idle

    k = machine
    lines = [int(p) for p, _ in route]
    given = [int(e) for _, e in route]
    n = len(lines)
    D = instance.machine_flat(k)
    s_node, z_node = int(instance.start_flat[k]), int(instance.end_flat[k])
    alpha, beta = route_weights(instance, objective, k)
    if n == 0:
        idle = float(instance.empty_idle[k])
        return RefilledRoute((), (), idle, alpha * idle)
    cap = float(instance.capacity[k]) if instance.capacitated else INF
    used = float(instance.start_load[k]) if instance.capacitated else 0.0
    tol = cap * 1e-9 if math.isfinite(cap) else 0.0
    q = [float(instance.demand[p]) for p in lines]
    dirs = [(0, 1) if free_entrances else (given[j],) for j in range(n)]
    # E[i][a]: a new trip enters line i+1 at a; at i = 0 either straight from the start (room cap - used)
    # or, for a part-loaded machine, through a site first (room cap, one stop)
    E = [[INF, INF] for _ in range(n)]
    E_from: list[list[tuple[int, int]]] = [[(-1, -1), (-1, -1)] for _ in range(n)]
    E0_site, E0_via = [INF, INF], [-1, -1]
    for a in dirs[0]:
        E[0][a] = alpha * float(D[s_node, 2 * lines[0] + a])
        if math.isfinite(cap):  # part-loaded, or a non-metric d where start -> site -> line is shorter
            c, E0_via[a] = site_leg(instance, s_node, 2 * lines[0] + a, k)
            E0_site[a] = alpha * c + beta
    # H[j][b]: lines 1..j, line j in direction b, a trip ends after j; back pointer (i, a, through a site at 0)
    H = [[INF, INF] for _ in range(n + 1)]
    H_from: list[list[tuple[int, int, bool]]] = [[(-1, -1, False), (-1, -1, False)] for _ in range(n + 1)]
    for j in range(1, n + 1):
        load = 0.0
        S = [[0.0, INF], [INF, 0.0]]  # S_{i+1..j}, grown by left products as i decreases
        for i in range(j - 1, -1, -1):
            load += q[i]
            if load > cap + tol:
                break
            if i < j - 1:
                T = [[_leg(D, lines[i], x, lines[i + 1], y) if x in dirs[i] and y in dirs[i + 1] else INF
                      for y in (0, 1)] for x in (0, 1)]
                S = [[min(T[x][0] + S[0][y], T[x][1] + S[1][y]) for y in (0, 1)] for x in (0, 1)]
            starts: list[tuple[list[float], bool]]
            if i == 0:
                starts = [(E0_site, True)] + ([(E[0], False)] if load <= cap - used + tol else [])
            else:
                starts = [(E[i], False)]
            for e_row, via in starts:
                for a in dirs[i]:
                    if e_row[a] == INF:
                        continue
                    for b in dirs[j - 1]:
                        c = e_row[a] + alpha * S[a][b]
                        if c < H[j][b]:
                            H[j][b], H_from[j][b] = c, (i, a, via)
        if j < n and instance.capacitated:  # a stop after line j, into line j+1 (none without capacities)
            for b in dirs[j - 1]:
                if H[j][b] == INF:
                    continue
                for a in dirs[j]:
                    c, site = site_leg(instance, 2 * lines[j - 1] + 1 - b, 2 * lines[j] + a, k)
                    c = H[j][b] + alpha * c + beta
                    if c < E[j][a]:
                        E[j][a], E_from[j][a] = c, (b, site)
    best, b_end = INF, -1
    for b in dirs[n - 1]:
        c = H[n][b] + alpha * float(D[2 * lines[n - 1] + 1 - b, z_node])
        if c < best:
            best, b_end = c, b
    if best == INF:
        return None
    ent = [0] * n
    stops: list[Stop] = []
    j, b = n, b_end
    while j > 0:  # back to front: each trip, its end directions, then the directions inside it
        i, a, via = H_from[j][b]
        ent[i:j] = _segment_directions(D, lines[i:j], dirs[i:j], a, b)
        if i == 0:
            if via:
                stops.append((0, E0_via[a]))
            break
        b, site = E_from[i][a]
        stops.append((i, site))
        j = i
    stops.reverse()
    out = tuple(zip(lines, ent))
    return RefilledRoute(out, tuple(stops), route_idle(instance, out, k, stops), best)


def _segment_directions(D: np.ndarray, lines: Sequence[int], dirs: Sequence[tuple[int, ...]], a: int,
                        b: int) -> list[int]:
    """Directions of ``lines`` (each among its ``dirs``) with the first driven in a and the last in b,
    least idle between them."""
    n = len(lines)
    if n == 1:
        return [a]
    g = [[INF, INF] for _ in range(n)]
    back = [[0, 0] for _ in range(n)]
    g[0][a] = 0.0
    for t in range(1, n):
        for y in dirs[t]:
            for x in dirs[t - 1]:
                c = g[t - 1][x] + _leg(D, lines[t - 1], x, lines[t], y)
                if c < g[t][y]:
                    g[t][y], back[t][y] = c, x
    out = [0] * n
    out[-1] = b
    for t in range(n - 1, 0, -1):
        out[t - 1] = back[t][out[t]]
    return out


def fit_capacities(instance: Instance, plan: Solution) -> Solution:
    """``plan`` with every line that exceeds its machine's capacity moved to a machine that can take it.

    Each such line (q_i > Q_k) is taken out and inserted where it adds the least idle
    distance (either entrance, any position) among the machines with Q >= q_i; the
    plan's stops are dropped (place them again with :func:`refill_plan`). A plan
    whose lines all fit comes back unchanged.
    """
    from instances.evaluate import route_idle

    if not instance.capacitated:
        return plan
    q, cap = instance.demand, instance.capacity
    routes = [list(r) for r in plan.routes] + [[] for _ in range(instance.n_machines - len(plan.routes))]
    moved = [(k, s) for k, r in enumerate(routes) for s in r if q[s[0]] > cap[k] * (1 + 1e-9)]
    if not moved:
        return plan
    for k, s in moved:
        routes[k].remove(s)
    for _, (p, _) in moved:
        best: tuple[float, int, int, int] | None = None
        for k, r in enumerate(routes):
            if q[p] > cap[k] * (1 + 1e-9):
                continue
            base = route_idle(instance, r, k)
            for pos in range(len(r) + 1):
                for e in (0, 1):
                    extra = route_idle(instance, r[:pos] + [(p, e)] + r[pos:], k) - base
                    if best is None or extra < best[0]:
                        best = (extra, k, pos, e)
        assert best is not None  # the instance checked that some machine can take every line
        _, k, pos, e = best
        routes[k].insert(pos, (p, e))
    return plan.replace(routes=tuple(tuple(r) for r in routes), refills=())


def refill_plan(instance: Instance, plan: Solution, objective: str, free_entrances: bool = True) -> Solution:
    """``plan`` with optimal refill stops on every route (its order and assignment kept).

    On an uncapacitated instance the plan comes back unchanged. Raises
    :class:`~instances.errors.EdvrpError` when a route cannot be made to fit (a
    line goes to a machine whose capacity it exceeds).
    """
    if not instance.capacitated:
        return plan
    routes, refills = [], []
    for k, route in enumerate(plan.routes):
        got = place_refills(instance, route, objective, k, free_entrances)
        if got is None:
            big = max(route, key=lambda s: instance.demand[s[0]])[0]
            raise EdvrpError(f"machine {k + 1}: its lines cannot be served within its capacity "
                             f"{instance.capacity[k]:g} (line {big} needs {instance.demand[big]:g})")
        routes.append(got.route)
        refills.append(got.stops)
    return plan.replace(routes=tuple(routes), refills=tuple(refills))


__all__ = ["RefilledRoute", "place_refills", "refill_plan", "fit_capacities", "route_weights", "site_leg"]
