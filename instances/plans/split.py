r"""Optimal split of a giant tour into one route per machine, for a heterogeneous fleet.

A *giant tour* is an order :math:`x_1 .. x_n` of the lines. A split cuts it
into consecutive pieces and gives each piece to a different machine (a machine
may get nothing and stay home); every piece is driven from the machine's start
to its end (the depot, or its yards) with its optimal directions
(:func:`instances.plans.segments.piece_idle`). Machine k's cost for a piece of idle
distance s and work length w is linear,

.. math:: c_k = o_k + \alpha_k s + \beta_k w, \qquad
   (\alpha_k, \beta_k) = (1, 0),\ (1/v^v_k, 1/v^w_k),\ (c^v_k/v^v_k, c^w_k/v^w_k)

for distance, time and fuel (:func:`machine_weights`; :math:`o_k` the ready
time for the makespan, else 0), an empty piece (machine k stays home) costs its
empty route, :math:`o_k + \alpha_k d[\mathrm{start}_k][\mathrm{end}_k]`
(:func:`instances.plans.construct.machine_piece_cost` gives all of these), and the
plan's value combines the pieces with :math:`\oplus` = + (distance, fuel) or
max (time).

**Exact split** (:func:`optimal_split`): optimal over the cut points *and* the
assignment of pieces to machines. Machines with equal weights, ready time,
start and end are interchangeable, so the state is how many machines of each
type are used
(:math:`\prod_t (m_t + 1)` states; :math:`2^M` when all differ, M + 1 when all
are equal, as for distance). With :math:`f_\sigma(b)` the best value of
serving :math:`x_1..x_b` with the machines counted by :math:`\sigma`,

.. math:: f_{\sigma + e_t}(b) = \min\Big(f_{\sigma+e_t}(b),\;
          \min_{a \le b} f_\sigma(a) \oplus c_t(a, b)\Big), \qquad f_0 = (0, \infty, \dots),

where :math:`c_t(a, a)` is the empty route's cost (0 in the paper's case), so the value is
:math:`f_{\text{all}}(n)`. Cost :math:`O(\#\text{states} \cdot \#\text{types} \cdot n^2)`,
vectorised over (a, b).

When there are too many states (many distinct machines on a long tour) the
split is exact only for a machine *order*: the DP of
:func:`instances.plans.construct.split_tour` (:func:`~instances.plans.construct.order_dp`) over pieces in that
order, tried for a few orders and improved by swapping two machines of the order while that
helps; :attr:`Split.exact` says which case applied.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from instances.instance import Instance
from instances.objectives import parse_objective
from instances.plans.construct import machine_piece_cost, order_dp
from instances.plans.segments import optimal_entrances, piece_idle

Step = tuple[int, int]
Route = list[Step]

#: Largest states x types x (n+1)^2 for which the exact (type-count) DP is used.
MAX_EXACT_WORK = 40_000_000


@dataclass(frozen=True)
class Split:
    """A split plan: one route per instance machine, its value, and whether it is exact over machine orders."""

    routes: list[Route]
    value: float
    exact: bool


def machine_weights(instance: Instance, objective: str) -> tuple[np.ndarray, np.ndarray]:
    """(alpha, beta) per machine: machine k's cost is alpha_k * idle + beta_k * work (module docstring)."""
    objective = parse_objective(objective)
    M = instance.n_machines
    if objective == "distance":
        return np.ones(M), np.zeros(M)
    if objective == "time":
        return 1.0 / instance.idle_speed, 1.0 / instance.work_speed
    return instance.idle_fuel / instance.idle_speed, instance.work_fuel / instance.work_speed


def machine_types(*columns: np.ndarray) -> tuple[np.ndarray, list[list[int]]]:
    """Group machines equal in every column (e.g. alpha, beta, ready, start, end): the type of each
    machine and the machines of each type."""
    keys: dict[tuple, int] = {}
    of = np.empty(len(columns[0]), dtype=np.int64)
    members: list[list[int]] = []
    for k, key in enumerate(zip(*(np.asarray(c).tolist() for c in columns))):
        if key not in keys:
            keys[key] = len(members)
            members.append([])
        of[k] = keys[key]
        members[of[k]].append(k)
    return of, members


def _line_ids(lines: Sequence) -> list[int]:
    """Line ids of a giant tour given as line ids or as (line, entrance) steps."""
    out = []
    for x in lines:
        out.append(int(x[0]) if isinstance(x, (tuple, list, np.ndarray)) else int(x))
    return out


def optimal_split(instance: Instance, lines: Sequence, objective: str, *,
                  max_work: int = MAX_EXACT_WORK) -> Split:
    """The best split of the giant tour ``lines`` (line ids or steps; entrances are re-optimised).

    Parameters
    ----------
    instance, objective
        The problem and one of distance, time, fuel.
    lines : sequence
        The giant tour: every line to split, in order (each once; a subset of
        the lines is allowed, e.g. for a partial plan).
    max_work : int
        Use the exact type-count DP while states x types x (n+1)^2 is at most
        this; above it, the order heuristic of the module docstring.

    Returns
    -------
    Split
        ``routes`` (one per machine, in machine order, each with optimal
        entrances), ``value`` (the objective value, as the evaluator computes
        it up to rounding) and ``exact`` (True: optimal over cuts and machine
        assignment; False: optimal for the best machine order found).
    """
    objective = parse_objective(objective)
    x = _line_ids(lines)
    routes: list[Route] = [[] for _ in range(instance.n_machines)]
    pieces, value, exact = split_pieces(instance, x, objective, max_work=max_work)
    for k, (a, b) in pieces.items():
        routes[k] = optimal_entrances(instance, x[a:b], k)[0]
    return Split(routes, value, exact)


def split_pieces(instance: Instance, lines: Sequence[int], objective: str, *,
                 max_work: int = MAX_EXACT_WORK,
                 order_search: bool = True) -> tuple[dict[int, tuple[int, int]], float, bool]:
    """The pieces of :func:`optimal_split`: {machine: (a, b)} (machine serves ``lines[a:b]``; machines
    left out stay home), the value, and whether the split is exact over machine assignments.

    ``order_search=False`` skips the pairwise swaps of the machine order when
    the exact DP is too large (a few orders only: cheaper, for time-critical callers).
    """
    objective = parse_objective(objective)
    x = [int(v) for v in lines]
    n = len(x)
    if n == 0 and instance.paper_case:
        return {}, 0.0, True
    alpha, beta = machine_weights(instance, objective)
    is_max = objective == "time"
    work_cum = np.r_[0.0, np.cumsum(instance.line_length[x])]
    work = np.maximum(work_cum[None, :] - work_cum[:, None], 0.0)  # a > b: idle is inf already
    tables: dict[tuple[int, int, int], np.ndarray] = {}  # piece idle per (start, end, profile)

    depot_routes = instance.paper_case and not instance.has_profiles

    def cost(k: int) -> np.ndarray:
        place = (int(instance.start_node[k]), int(instance.end_node[k]), instance.profile_of(k))
        if place not in tables:
            tables[place] = piece_idle(instance, x, None if depot_routes else k)
        return machine_piece_cost(instance, objective, k, tables[place], work)

    ready = instance.ready_s if is_max else np.zeros(instance.n_machines)
    of, members = machine_types(alpha, beta, ready, instance.start_node, instance.end_node, instance.profiles)
    counts = [len(m) for m in members]
    n_states = int(np.prod([c + 1 for c in counts]))
    if n_states * len(counts) * (n + 1) ** 2 <= max_work:
        pieces, value = _type_dp([cost(m[0]) for m in members], members, is_max)
        return pieces, value, True
    pieces, value = _order_search([cost(k) for k in range(instance.n_machines)], alpha, beta, is_max, order_search)
    return pieces, value, False


def _type_dp(cost: list[np.ndarray], members: list[list[int]],
             is_max: bool) -> tuple[dict[int, tuple[int, int]], float]:
    """The exact type-count DP over the piece-cost table of each type: pieces {machine: (a, b)} and the value."""
    n = cost[0].shape[0] - 1
    T = len(members)
    counts = [len(m) for m in members]
    radix = np.cumprod([1] + [c + 1 for c in counts[:-1]])
    n_states = int(np.prod([c + 1 for c in counts]))
    combine = np.maximum if is_max else np.add
    f = np.full((n_states, n + 1), np.inf)
    f[0, 0] = 0.0
    from_type = np.full((n_states, n + 1), -1, dtype=np.int64)
    from_a = np.zeros((n_states, n + 1), dtype=np.int64)
    cols = np.arange(n + 1)
    for s in range(n_states):
        if not np.isfinite(f[s]).any():
            continue
        used = [(s // int(radix[t])) % (counts[t] + 1) for t in range(T)]
        for t in range(T):
            if used[t] == counts[t]:
                continue
            s2 = s + int(radix[t])
            cand = combine(f[s][:, None], cost[t])
            arg = cand.argmin(axis=0)
            val = cand[arg, cols]
            better = val < f[s2]
            f[s2] = np.where(better, val, f[s2])
            from_type[s2] = np.where(better, t, from_type[s2])
            from_a[s2] = np.where(better, arg, from_a[s2])
    s, b = n_states - 1, n
    value = float(f[s, b])
    pieces: dict[int, tuple[int, int]] = {}
    next_member = [0] * T
    while s != 0:
        t = int(from_type[s, b])
        a = int(from_a[s, b])
        k = members[t][next_member[t]]
        next_member[t] += 1
        if b > a:
            pieces[k] = (a, b)
        s -= int(radix[t])
        b = a
    return pieces, value


def _order_search(cost: list[np.ndarray], alpha: np.ndarray, beta: np.ndarray,
                  is_max: bool, swaps: bool = True) -> tuple[dict[int, tuple[int, int]], float]:
    """Exact split for the best machine order found (``cost[k]``: machine k's piece-cost table):
    a few orders, then pairwise swaps while improving."""
    M = alpha.size
    orders = [list(range(M)), [int(k) for k in np.argsort(beta, kind="stable")],
              [int(k) for k in np.argsort(alpha + beta, kind="stable")]]
    best_val, best_order, best_pieces = np.inf, orders[0], None
    for order in orders:
        val, pieces = order_dp([cost[k] for k in order], is_max)
        if val < best_val:
            best_val, best_order, best_pieces = val, order, pieces
    improved = swaps
    while improved:
        improved = False
        for i, j in itertools.combinations(range(M), 2):
            order = list(best_order)
            order[i], order[j] = order[j], order[i]
            val, pieces = order_dp([cost[k] for k in order], is_max)
            if val < best_val * (1 - 1e-12) - 1e-12:
                best_val, best_order, best_pieces = val, order, pieces
                improved = True
    assert best_pieces is not None
    return {k: ab for k, ab in zip(best_order, best_pieces) if ab[1] > ab[0]}, float(best_val)


__all__ = ["Split", "optimal_split", "split_pieces", "machine_weights", "machine_types", "MAX_EXACT_WORK"]
