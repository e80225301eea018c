r"""Optimal entrances of a fixed line order and the 2x2 min-plus segment algebra.

A route serves lines :math:`x_1 .. x_n` in this order; only the direction of
each line is free (entered at :math:`e_i \in \{0, 1\}`, left at
:math:`1 - e_i`). With the flat matrix D of
:attr:`~instances.instance.Instance.flat_distance` (entrance a of line i is
node 2i + a), the leg from line u driven in direction x to line v driven in
direction y costs

.. math:: T_{uv}[x, y] = D[2u + 1 - x,\; 2v + y]

(the depot is "line" 0, both of whose entrances are the same point, so
:math:`T_{0v}[x, y] = D[0, 2v + y]` for either x).

**Segment matrices.** For a segment :math:`x_a .. x_b` of a route let
:math:`S[a', b']` be the smallest idle distance *inside* the segment (the legs
between its lines) over all directions with the first line driven in
direction a' and the last in direction b'. One line is the min-plus identity
:math:`I = \begin{pmatrix} 0 & \infty \\ \infty & 0 \end{pmatrix}`, and
concatenation is a min-plus product with the connecting leg,

.. math:: S_{AB} = S_A \otimes T_{\mathrm{last}(A)\, \mathrm{first}(B)} \otimes S_B,
          \qquad (A \otimes B)[a, b] = \min_c A[a, c] + B[c, b],

which is associative, so any route is the product of its legs and any move
that rearranges segments is scored from the segments' matrices in O(1). The
route's idle distance with optimal directions closes the product with the
depot legs, :math:`\min_{a,b} D[0, 2x_1 + a] + S[a, b] + D[2x_n + 1 - b, 0]`;
for machine k the legs are from its start :math:`s_k` and to its end
:math:`z_k` (flat nodes ``Instance.start_flat``/``end_flat``: the depot, or a
yard, both of whose entrances are one point):
:math:`\min_{a,b} D[s_k, 2x_1 + a] + S[a, b] + D[2x_n + 1 - b, z_k]`.

**Optimal entrances** (:func:`optimal_entrances`) is the same product
evaluated left to right as a two-state dynamic programme with back pointers,
O(n): :math:`g_1[y] = D[0, 2x_1 + y]`,
:math:`g_{i+1}[y] = \min_x g_i[x] + T_{x_i x_{i+1}}[x, y]`, idle
:math:`= \min_x g_n[x] + D[2x_n + 1 - x, 0]`. It is exact for any d (no
triangle inequality, no symmetry needed).

These numpy functions are the reference; the memetic search uses compiled
twins (:mod:`heuristics.memetic_kernels`) that the tests check against them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from instances.instance import Instance
from instances.solution import Solution

INF = np.inf
#: The segment matrix of one line (and the min-plus identity).
IDENTITY = np.array([[0.0, INF], [INF, 0.0]])


def leg_matrix(D: np.ndarray, u: int, v: int) -> np.ndarray:
    """T_uv: ``T[x, y]`` = idle distance from line u driven in direction x to line v entered at y."""
    out = np.array([2 * u + 1, 2 * u])  # exit of u in direction x = 0, 1
    return D[np.ix_(out, [2 * v, 2 * v + 1])]


def minplus(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Min-plus product ``(A (x) B)[a, b] = min_c A[a, c] + B[c, b]`` of 2x2 matrices (or stacks of them)."""
    return np.min(A[..., :, :, None] + B[..., None, :, :], axis=-2)


def flat_of(instance: Instance, machine: int | None) -> np.ndarray:
    """The flat d that ``machine`` drives (its profile's; None: :attr:`Instance.flat_distance`)."""
    return instance.flat_distance if machine is None else instance.machine_flat(machine)


def segment_matrix(instance: Instance, lines: Sequence[int], machine: int | None = None) -> np.ndarray:
    """S of the segment ``lines`` (non-empty): smallest inside idle by (first direction, last direction),
    driven by ``machine`` (its profile's d; None: :attr:`Instance.distance`)."""
    D = flat_of(instance, machine)
    lines = [int(x) for x in lines]
    S = IDENTITY.copy()
    for u, v in zip(lines[:-1], lines[1:]):
        S = minplus(S, leg_matrix(D, u, v))
    return S


def concat(instance: Instance, A: np.ndarray, last_a: int, B: np.ndarray, first_b: int,
           machine: int | None = None) -> np.ndarray:
    """Matrix of segment A followed by segment B: ``A (x) T[last_a, first_b] (x) B`` (``machine``'s d)."""
    return minplus(minplus(A, leg_matrix(flat_of(instance, machine), last_a, first_b)), B)


def _ends(instance: Instance, machine: int | None) -> tuple[int, int]:
    """Flat start and end node of ``machine`` (None: the depot's, the paper's route)."""
    if machine is None:
        return 0, 0
    return int(instance.start_flat[machine]), int(instance.end_flat[machine])


def close_route(instance: Instance, S: np.ndarray, first: int, last: int, machine: int | None = None) -> float:
    """Idle distance of a route with segment matrix S (first and last line given), with the legs from
    ``machine``'s start and to its end (None: the depot), on its d."""
    D = flat_of(instance, machine)
    s0, z0 = _ends(instance, machine)
    start = D[s0, [2 * first, 2 * first + 1]]
    end = D[[2 * last + 1, 2 * last], z0]
    return float(np.min(start[:, None] + S + end[None, :]))


def optimal_entrances(instance: Instance, lines: Sequence[int],
                      machine: int | None = None) -> tuple[list[tuple[int, int]], float]:
    """Best directions for the line order ``lines``: the route's steps and its idle distance (see module docstring).

    Driven by ``machine`` from its start to its end (None: from and back to
    the depot). Ties go to entrance 0. An empty order is the empty route
    (idle :attr:`Instance.empty_idle`, 0 at the depot).
    """
    D = flat_of(instance, machine)
    lines = [int(x) for x in lines]
    n = len(lines)
    s0, z0 = _ends(instance, machine)
    if n == 0:
        return [], 0.0 if machine is None else float(instance.empty_idle[machine])
    g = D[s0, [2 * lines[0], 2 * lines[0] + 1]].astype(float)
    back = np.zeros((n, 2), dtype=np.int64)
    for i in range(1, n):
        cand = g[:, None] + leg_matrix(D, lines[i - 1], lines[i])  # cand[x, y]
        back[i] = cand.argmin(axis=0)
        g = cand.min(axis=0)
    total = g + D[[2 * lines[-1] + 1, 2 * lines[-1]], z0]
    e = int(total.argmin())
    idle = float(total[e])
    ent = [0] * n
    for i in range(n - 1, -1, -1):
        ent[i] = e
        e = int(back[i, e])
    return list(zip(lines, ent)), idle


def plan_entrances(instance: Instance, plan: Solution) -> Solution:
    """``plan`` with every route's entrances re-chosen for its machine's own d (:func:`optimal_entrances`;
    order and assignment kept). No route gets longer, so no objective gets worse."""
    routes = tuple(tuple(optimal_entrances(instance, [p for p, _ in r], k)[0]) if r else tuple(r)
                   for k, r in enumerate(plan.routes))
    return plan.replace(routes=routes)


def piece_idle(instance: Instance, lines: Sequence[int], machine: int | None = None) -> np.ndarray:
    """Idle distance with optimal directions of every piece ``lines[a:b]`` as a route: (n+1, n+1).

    Each piece is driven by ``machine`` from its start to its end (None: from
    and back to the depot). Entry [a, a] is the empty route's idle
    (:attr:`Instance.empty_idle`, 0 at the depot) and [a, b] = +inf for a > b.
    All pieces of one length are extended together by one leg (a stack of
    segment matrices), O(n^2).
    """
    D = flat_of(instance, machine)
    x = np.asarray([int(v) for v in lines], dtype=np.int64)
    n = x.size
    s0, z0 = _ends(instance, machine)
    out = np.full((n + 1, n + 1), INF)
    np.fill_diagonal(out, 0.0 if machine is None else float(instance.empty_idle[machine]))
    if n == 0:
        return out
    start = D[s0][np.stack([2 * x, 2 * x + 1], axis=1)]  # (n, 2): start -> line x_a in direction a'
    end = D[np.stack([2 * x + 1, 2 * x], axis=1), z0]  # (n, 2): line x_b in direction b' -> end
    # legs between consecutive lines: (n-1, 2, 2)
    ex = np.stack([2 * x[:-1] + 1, 2 * x[:-1]], axis=1)
    en = np.stack([2 * x[1:], 2 * x[1:] + 1], axis=1)
    legs = D[ex[:, :, None], en[:, None, :]]
    S = np.broadcast_to(IDENTITY, (n, 2, 2)).copy()  # S[a] = matrix of lines[a .. a + ell - 1]
    a = np.arange(n)
    for ell in range(1, n + 1):
        m = n - ell + 1
        b = a[:m] + ell - 1  # last index of each piece
        val = np.min(start[:m, :, None] + S[:m] + end[b][:, None, :], axis=(1, 2))
        out[a[:m], b + 1] = val
        if ell < n:
            S = minplus(S[: m - 1], legs[ell - 1: ell - 1 + m - 1])
    return out


__all__ = ["IDENTITY", "flat_of", "leg_matrix", "minplus", "segment_matrix", "concat", "close_route",
           "optimal_entrances", "plan_entrances", "piece_idle"]
