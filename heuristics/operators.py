r"""OGA's crossover and six mutation operators, on whole populations.

Every operator is split into

* a **deterministic part** ``*_pop`` that takes the population arrays (see
  :mod:`heuristics.chromosome`) and explicit per-row choices (positions,
  machines, uniform keys) and returns the new arrays, and
* a **draw** ``draw_*`` that turns a ``numpy.random.Generator`` into those
  choices for every row.

Single-chromosome wrappers (``local_inversion(lines, ent, i, j)`` ...) call the
population code with P = 1, so tests on a hand-made chromosome exercise the
very code OGA runs. A choice of ``-1`` for a machine, or ``i == j`` for
positions, means "leave this row unchanged" (e.g. a one-machine plan has no
inter-group exchange). Inputs are never modified in place. Functions taking
``mach`` accept the machine of every position (:func:`~heuristics.chromosome.machine_of`
of ``cuts``) when the caller already has it.

Operators (paper Sec. 2.2; the first three from Wang et al.'s MGGA)
-------------------------------------------------------------------
local inversion
    reverse the segment ``T[i..j]`` (lines keep their entrances; the cut points
    stay, so lines may change machine).
inter-group exchange
    swap the steps at positions i and j, which lie in different machines.
inter-group transfer
    move the step at position i into machine k at index q of k's sequence.
entrance inversion
    flip the entrance of every line of machine k.
intra-group sorting
    in machine k, every maximal run of consecutive lines of one field is sorted
    by ``line_rank`` (the order across the field) with alternating entrances.
    Direction: ascending if the run's first line has a rank <= its last line's,
    else descending, so the run keeps its overall direction; the first line of
    the sorted run takes the entrance the run's first line had, so the machine
    still enters the field from the same headland.
greedy path
    every machine, from where it starts on (the depot in the paper; its yard
    when it has one), enters each line at the entrance nearer the exit it has
    just left: ``e_1 = argmin_e d[start, p_1, 0, e]``, then
    ``e_{i+1} = argmin_e d[p_i, p_{i+1}, 1 - e_i, e]`` (ties keep the entrance).
crossover
    see :func:`crossover_pop`.
"""

from __future__ import annotations

import numpy as np

from heuristics.chromosome import bounds, machine_of, put, take

Arrays = tuple[np.ndarray, np.ndarray, np.ndarray]


# --------------------------------------------------------------------------------------
# helpers
def _rows(P: int) -> np.ndarray:
    return np.arange(P)[:, None]


def _pick_nonempty_machine(u: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Machine index uniform among the non-empty machines of each row (u in [0, 1))."""
    nonempty = ends > starts
    count = nonempty.sum(axis=1)
    r = np.minimum((u * count).astype(np.int64), count - 1)
    csum = np.cumsum(nonempty, axis=1)
    return (csum <= r[:, None]).sum(axis=1)


def _uniform_below(u: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Integer uniform in 0..n-1 from u in [0, 1) (0 where n <= 0)."""
    return np.minimum((u * np.maximum(n, 0)).astype(np.int64), np.maximum(n - 1, 0))


# --------------------------------------------------------------------------------------
# local inversion
def inversion_pop(lines: np.ndarray, ent: np.ndarray, i: np.ndarray, j: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Reverse positions ``min(i,j)..max(i,j)`` of T in every row."""
    lo = np.minimum(i, j)[:, None]
    hi = np.maximum(i, j)[:, None]
    pos = np.arange(lines.shape[1])[None, :]
    idx = np.where((pos >= lo) & (pos <= hi), lo + hi - pos, pos)
    return take(lines, idx), take(ent, idx)


def draw_inversion(rng: np.random.Generator, P: int, L: int) -> tuple[np.ndarray, np.ndarray]:
    """Two uniform positions per row (equal positions leave the row unchanged)."""
    ij = rng.integers(0, L, (2, P))
    return ij[0], ij[1]


def local_inversion(lines, ent, i: int, j: int) -> tuple[np.ndarray, np.ndarray]:
    """Reverse ``T[i..j]`` of one chromosome (lines keep their entrances)."""
    a, b = inversion_pop(np.atleast_2d(lines), np.atleast_2d(ent), np.array([i]), np.array([j]))
    return a[0], b[0]


# --------------------------------------------------------------------------------------
# inter-group exchange
def exchange_pop(lines: np.ndarray, ent: np.ndarray, i: np.ndarray, j: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Swap the steps at positions i and j in every row."""
    r = np.arange(lines.shape[0])
    lines = lines.copy()
    ent = ent.copy()
    lines[r, i], lines[r, j] = lines[r, j], lines[r, i]
    ent[r, i], ent[r, j] = ent[r, j], ent[r, i]
    return lines, ent


def draw_exchange(rng: np.random.Generator, cuts: np.ndarray, L: int,
                  mach: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Position i uniform; j uniform among the positions of the *other* machines.

    Rows whose lines all sit on one machine get j = i (no change).
    """
    P = cuts.shape[0]
    u = rng.random((2, P))
    i = _uniform_below(u[0], np.full(P, L))
    starts, ends = bounds(cuts, L)
    m = (machine_of(cuts, L) if mach is None else mach)[np.arange(P), i]
    s = starts[np.arange(P), m]
    n = ends[np.arange(P), m] - s
    r = _uniform_below(u[1], L - n)
    j = np.where(r < s, r, r + n)
    j = np.where(L - n > 0, j, i)
    return i, j


def inter_group_exchange(lines, ent, i: int, j: int) -> tuple[np.ndarray, np.ndarray]:
    """Swap steps i and j of one chromosome."""
    a, b = exchange_pop(np.atleast_2d(lines), np.atleast_2d(ent), np.array([i]), np.array([j]))
    return a[0], b[0]


# --------------------------------------------------------------------------------------
# inter-group transfer
def transfer_pop(lines: np.ndarray, ent: np.ndarray, cuts: np.ndarray, i: np.ndarray,
                 k: np.ndarray, q: np.ndarray, mach: np.ndarray | None = None) -> Arrays:
    """Move the step at position i into machine k, at index q of k's sequence.

    ``q`` counts positions in k's sequence as it was (0 = first, len_k = after
    the last). Rows with k == -1 or k equal to i's machine are unchanged.
    """
    P, L = lines.shape
    r = np.arange(P)
    m = (machine_of(cuts, L) if mach is None else mach)[r, i]
    starts, _ = bounds(cuts, L)
    active = (k >= 0) & (k != m)
    kk = np.where(active, k, m)
    sk = starts[r, kk]
    t = np.where(kk > m, sk - 1 + q, sk + q)
    t = np.where(active, t, i)
    pos = np.arange(L)[None, :]
    i2, t2 = i[:, None], t[:, None]
    idx = np.where((t2 > i2) & (pos >= i2) & (pos < t2), pos + 1,
                   np.where((t2 < i2) & (pos > t2) & (pos <= i2), pos - 1, pos))
    idx = np.where(pos == t2, i2, idx)
    c = np.arange(cuts.shape[1])[None, :]
    m2, k2 = m[:, None], kk[:, None]
    shift = np.where((k2 > m2) & (c >= m2) & (c < k2), -1,
                     np.where((k2 < m2) & (c >= k2) & (c < m2), 1, 0))
    return take(lines, idx), take(ent, idx), cuts + shift


def draw_transfer(rng: np.random.Generator, cuts: np.ndarray, L: int, M: int,
                  mach: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position i uniform, k uniform among the other machines, q uniform in 0..len_k."""
    P = cuts.shape[0]
    u = rng.random((3, P))
    i = _uniform_below(u[0], np.full(P, L))
    if M < 2:
        return i, np.full(P, -1), np.zeros(P, dtype=np.int64)
    m = (machine_of(cuts, L) if mach is None else mach)[np.arange(P), i]
    r = _uniform_below(u[1], np.full(P, M - 1))
    k = np.where(r < m, r, r + 1)
    starts, ends = bounds(cuts, L)
    n = ends[np.arange(P), k] - starts[np.arange(P), k]
    q = _uniform_below(u[2], n + 1)
    return i, k, q


def inter_group_transfer(lines, ent, cuts, i: int, k: int, q: int) -> Arrays:
    """Move step i of one chromosome into machine k at index q (see :func:`transfer_pop`)."""
    a, b, c = transfer_pop(np.atleast_2d(lines), np.atleast_2d(ent),
                           np.asarray(cuts, dtype=np.int64).reshape(1, -1),
                           np.array([i]), np.array([k]), np.array([q]))
    return a[0], b[0], c[0]


# --------------------------------------------------------------------------------------
# entrance inversion
def entrance_inversion_pop(ent: np.ndarray, cuts: np.ndarray, k: np.ndarray,
                           mach: np.ndarray | None = None) -> np.ndarray:
    """Flip the entrances of every line of machine k (k = -1: unchanged)."""
    m = machine_of(cuts, ent.shape[1]) if mach is None else mach
    return np.where(m == k[:, None], 1 - ent, ent)


def draw_machine(rng: np.random.Generator, cuts: np.ndarray, L: int) -> np.ndarray:
    """A machine uniform among each row's non-empty machines."""
    starts, ends = bounds(cuts, L)
    return _pick_nonempty_machine(rng.random(cuts.shape[0]), starts, ends)


def entrance_inversion(ent, cuts, k: int) -> np.ndarray:
    """Flip the entrances of machine k's lines in one chromosome."""
    return entrance_inversion_pop(np.atleast_2d(ent), np.asarray(cuts, dtype=np.int64).reshape(1, -1),
                                  np.array([k]))[0]


# --------------------------------------------------------------------------------------
# intra-group sorting
def sorting_pop(lines: np.ndarray, ent: np.ndarray, cuts: np.ndarray, line_field: np.ndarray,
                line_rank: np.ndarray, k: np.ndarray, mach: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """Sort every run of same-field lines of machine k by rank, alternating entrances.

    See the module docstring for the direction and first-entrance rule.
    ``k = -1`` leaves the row unchanged.
    """
    P, L = lines.shape
    pos = np.arange(L)[None, :]
    m = machine_of(cuts, L) if mach is None else mach
    target = m == k[:, None]
    field = line_field[lines]
    rank = line_rank[lines]
    new_run = np.ones((P, L), dtype=bool)
    new_run[:, 1:] = (field[:, 1:] != field[:, :-1]) | (m[:, 1:] != m[:, :-1])
    new_run |= ~target
    run_end = np.ones((P, L), dtype=bool)
    run_end[:, :-1] = new_run[:, 1:]
    rs = np.maximum.accumulate(np.where(new_run, pos, 0), axis=1)
    re = np.minimum.accumulate(np.where(run_end, pos, L)[:, ::-1], axis=1)[:, ::-1]
    r_first = take(rank, rs)
    r_last = take(rank, re)
    lo = int(line_rank.min())
    top = int(line_rank.max()) - lo
    key_in = np.where(r_first <= r_last, rank - lo, top - (rank - lo))
    # unique keys (ties broken by position), so the fast unstable sort is exact
    key = (rs * (top + 1) + key_in) * L + pos
    order = np.argsort(key, axis=1)
    e0 = take(ent, rs)
    new_ent = np.where(target, e0 ^ ((pos - rs) & 1), ent)
    return take(lines, order), new_ent


def intra_group_sort(lines, ent, cuts, line_field, line_rank, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Intra-group sorting of machine k in one chromosome."""
    a, b = sorting_pop(np.atleast_2d(lines), np.atleast_2d(ent),
                       np.asarray(cuts, dtype=np.int64).reshape(1, -1),
                       np.asarray(line_field), np.asarray(line_rank), np.array([k]))
    return a[0], b[0]


# --------------------------------------------------------------------------------------
# greedy path
def greedy_delta(flat_distance: np.ndarray) -> np.ndarray:
    """``delta[x * (L+1) + p] = D[x, 2p+1] - D[x, 2p]`` (raveled), for :func:`greedy_pop`; for stacked
    profiles (P, 2N, 2N) one such block per profile."""
    D = np.asarray(flat_distance)
    return (D[..., 1::2] - D[..., 0::2]).ravel()


def greedy_pop(lines: np.ndarray, ent: np.ndarray, cuts: np.ndarray, flat_distance: np.ndarray,
               delta: np.ndarray | None = None, mach: np.ndarray | None = None,
               start: np.ndarray | None = None, profile: np.ndarray | None = None) -> np.ndarray:
    r"""Greedy entrances for every machine of every row (see module docstring).

    ``start`` (optional, per machine) is the flat node each machine leaves from
    (:attr:`~instances.instance.Instance.start_flat`; default the depot, 0):
    the greedy path starts where the machine is. With ``profile`` (per machine)
    ``flat_distance`` is the stack (P, 2N, 2N) of every profile's flat d and
    machine k compares entrances on ``flat_distance[profile[k]]``.

    Computed without a loop over positions. With :math:`\delta[x, p] = D[x, 2p+1]
    - D[x, 2p]`, the greedy entrance at position j is a function of the entrance
    x at j-1 only: :math:`g_j(x) = [\delta(\text{exit}(x), p_j) < 0]` (the
    current entrance on a tie), a constant at a machine's first position. Each
    :math:`g_j` is a constant, the identity or the negation, i.e.
    :math:`g_j(x) = (x \wedge k_j) \oplus f_j`, so along a row
    :math:`e_j = f_{r} \oplus \dots \oplus f_j` from the last position
    :math:`r \le j` with :math:`k_r = 0`: a running parity.
    """
    P, L = lines.shape
    n = np.asarray(flat_distance).shape[-1] // 2
    if delta is None:
        delta = greedy_delta(flat_distance)
    first = np.zeros((P, L), dtype=bool)
    first[:, 0] = True
    m = None
    if cuts.shape[1]:
        m = machine_of(cuts, L) if mach is None else mach
        first[:, 1:] = m[:, 1:] != m[:, :-1]
    home: np.ndarray | int = 0
    if start is not None and np.any(start):
        st = np.asarray(start, dtype=np.int64)
        home = st[m] if m is not None else np.full((P, L), st[0], dtype=np.int64)
    prev = np.zeros((P, L), dtype=np.int64)
    prev[:, 1:] = lines[:, :-1]
    # exit node after the previous line when it was entered at 0 (x0) or at 1 (x1)
    x0 = np.where(first, home, 2 * prev + 1)
    x1 = np.where(first, home, 2 * prev)
    if profile is not None:  # machine k's block of delta: its profile's
        prof = np.asarray(profile, dtype=np.int64)
        block = (prof[m] if m is not None else np.full((P, L), prof[0], dtype=np.int64)) * (2 * n * n)
        x0 = x0 + block // n
        x1 = x1 + block // n
    d0 = delta[x0 * n + lines]
    d1 = delta[x1 * n + lines]
    cur = ent.astype(bool)
    g0 = (d0 < 0) | ((d0 == 0) & cur)
    g1 = (d1 < 0) | ((d1 == 0) & cur)
    keep = g0 != g1
    par = np.cumsum(g0, axis=1, dtype=np.int64) & 1
    pos = np.arange(L)[None, :]
    r = np.maximum.accumulate(np.where(keep, 0, pos), axis=1)
    par_pad = np.concatenate([np.zeros((P, 1), dtype=np.int64), par], axis=1)
    before = take(par_pad, r)  # parity of f_0..f_{r-1}
    return (par ^ before).astype(ent.dtype)


def greedy_path(lines, ent, cuts, flat_distance, start=None) -> np.ndarray:
    """Greedy entrances of one chromosome (``start``: per-machine flat start nodes, default the depot)."""
    return greedy_pop(np.atleast_2d(lines), np.atleast_2d(ent),
                      np.asarray(cuts, dtype=np.int64).reshape(1, -1), flat_distance, start=start)[0]


# --------------------------------------------------------------------------------------
# crossover
def crossover_pop(la: np.ndarray, ea: np.ndarray, ca: np.ndarray, lb: np.ndarray,
                  eb: np.ndarray, cb: np.ndarray, from_b: np.ndarray, u: np.ndarray,
                  ma: np.ndarray | None = None, mb: np.ndarray | None = None) -> Arrays:
    r"""Machine-wise crossover of parent rows A and B into one child per row.

    Parameters
    ----------
    la, ea, ca, lb, eb, cb : parent populations (P, L), (P, L), (P, M-1)
    from_b : (P, M) bool
        Machine k of the child takes parent B's sequence for machine k where
        True, parent A's where False.
    u : (P, L+1) floats in [0, 1), indexed by line id (column 0 unused)
        Insertion keys of the lines that end up missing.

    Notes
    -----
    1. The child's T is the chosen sequences in machine order (machine 0
       first), each in its parent's order.
    2. A line chosen twice (once from each parent) is kept at its first
       occurrence in that order; the later copy is dropped.
    3. With n lines kept, a missing line x goes into slot
       :math:`s = \lfloor u_x (n+1) \rfloor`, i.e. just before the s-th kept
       step (after the last when s = n), in order of :math:`u_x` within a
       slot, with its entrance from parent A. It joins the machine of the kept
       step after it (of the last kept step when s = n; machine
       :math:`\lfloor u_x M \rfloor` when nothing was kept), so insertion lands
       in a machine in proportion to its length, as a uniform position in T.
    """
    P, L = la.shape
    M = ca.shape[1] + 1
    R = _rows(P)
    pos = np.arange(L)[None, :]
    sa, enda = bounds(ca, L)
    sb, endb = bounds(cb, L)
    chosen_len = np.where(from_b, endb - sb, enda - sa)
    off = np.cumsum(chosen_len, axis=1) - chosen_len  # child offset of each machine's sequence
    ma = machine_of(ca, L) if ma is None else ma
    mb = machine_of(cb, L) if mb is None else mb
    sel_a = ~take(from_b, ma)
    sel_b = take(from_b, mb)
    big = 2 * L
    # position of every chosen step in the child before duplicates are dropped
    rank_a = np.where(sel_a, take(off, ma) + pos - take(sa, ma), big)
    rank_b = np.where(sel_b, take(off, mb) + pos - take(sb, mb), big)
    ra = np.empty((P, L + 1), dtype=np.int64)
    rb = np.empty((P, L + 1), dtype=np.int64)
    put(ra, la, rank_a)
    put(rb, lb, rank_b)
    kept_a = rank_a < take(rb, la)  # the earlier of a line's two copies (False if not chosen)
    kept_b = rank_b < take(ra, lb)
    # sequence number c among the kept steps
    flag = np.zeros((P, big + 1), dtype=np.int64)
    put(flag, np.where(kept_a, rank_a, big), 1)
    put(flag, np.where(kept_b, rank_b, big), 1)
    csum = np.cumsum(flag[:, :big], axis=1)
    n_kept = csum[:, -1] if big else np.zeros(P, dtype=np.int64)
    c_a = take(csum, np.minimum(rank_a, big - 1)) - 1
    c_b = take(csum, np.minimum(rank_b, big - 1)) - 1
    # missing lines (column x-1 is line x): slot s, rank among the missing
    have = np.zeros((P, L + 1), dtype=bool)
    put(have, np.where(kept_a, la, 0), True)
    put(have, np.where(kept_b, lb, 0), True)
    missing = ~have[:, 1:]
    slots = u[:, 1:] * (n_kept[:, None] + 1)
    s = np.minimum(np.floor(slots).astype(np.int64), n_kept[:, None])
    m_order = np.argsort(np.where(missing, slots, np.inf), axis=1)
    m_rank = np.empty((P, L), dtype=np.int64)
    put(m_rank, m_order, pos)
    n_row = L + 1
    cnt = np.bincount((np.where(missing, s, L) + R * n_row).ravel(), minlength=P * n_row).reshape(P, n_row)
    cnt[:, L] = 0
    cum = np.cumsum(cnt, axis=1)  # missing steps with slot <= c
    fin_a = np.where(kept_a, c_a + take(cum, np.maximum(c_a, 0)), L)
    fin_b = np.where(kept_b, c_b + take(cum, np.maximum(c_b, 0)), L)
    fin_m = np.where(missing, s + m_rank, L)
    # machine of each kept step, by sequence number; a missing step joins the machine of
    # the kept step after it (of the last kept step when s = n)
    kmach = np.zeros((P, L + 1), dtype=np.int64)
    put(kmach, np.where(kept_a, c_a, L), ma)
    put(kmach, np.where(kept_b, c_b, L), mb)
    lab_m = take(kmach, np.clip(np.minimum(s, n_kept[:, None] - 1), 0, L))
    fallback = np.minimum((u[:, 1:] * M).astype(np.int64), M - 1)
    lab_m = np.where(n_kept[:, None] > 0, lab_m, fallback)
    ebl = np.empty((P, L + 1), dtype=np.int64)
    put(ebl, la, ea)
    idx = np.concatenate([fin_a, fin_b, fin_m], axis=1)
    lines = np.empty((P, L + 1), dtype=np.int64)
    ent = np.empty((P, L + 1), dtype=np.int64)
    lab = np.empty((P, L + 1), dtype=np.int64)
    put(lines, idx, np.concatenate([la, lb, np.broadcast_to(pos + 1, (P, L))], axis=1))
    put(ent, idx, np.concatenate([ea, eb, ebl[:, 1:]], axis=1))
    put(lab, idx, np.concatenate([ma, mb, lab_m], axis=1))
    lines, ent, lab = lines[:, :L], ent[:, :L], lab[:, :L]
    counts = np.bincount((lab + R * M).ravel(), minlength=P * M).reshape(P, M)
    cuts = np.cumsum(counts[:, :-1], axis=1)
    return lines, ent, cuts


def draw_crossover(rng: np.random.Generator, P: int, L: int, M: int) -> tuple[np.ndarray, np.ndarray]:
    """Parent choice per machine (fair coin) and insertion keys per line."""
    return rng.random((P, M)) < 0.5, rng.random((P, L + 1))


def crossover(parent_a: Arrays, parent_b: Arrays, from_b, u) -> Arrays:
    """Crossover of two single chromosomes (see :func:`crossover_pop`)."""
    la, ea, ca = (np.atleast_2d(np.asarray(x, dtype=np.int64)) for x in parent_a)
    lb, eb, cb = (np.atleast_2d(np.asarray(x, dtype=np.int64)) for x in parent_b)
    ca = ca.reshape(1, -1)
    cb = cb.reshape(1, -1)
    a, b, c = crossover_pop(la, ea, ca, lb, eb, cb, np.atleast_2d(np.asarray(from_b, dtype=bool)),
                            np.atleast_2d(np.asarray(u, dtype=float)))
    return a[0], b[0], c[0]
