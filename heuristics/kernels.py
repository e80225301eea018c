"""Compiled (numba) twins of the heaviest deterministic operators and of the evaluator.

Why: in numpy every operator is some 20-70 whole-array operations on small
(200 x 40) arrays, so a generation costs a few milliseconds of per-call
overhead and OGA's 200 x 200 run takes about 0.5 s of CPU on this machine
(profile in the issue note); a row loop compiled with numba does the same work
in a fraction of that. The numpy versions in :mod:`heuristics.operators` stay
the reference: these kernels take the *same* explicit choices (the random
draws are still made with numpy from the one Generator) and return the same
arrays, which the tests check row for row. The scores agree with the numpy
evaluator to the last few bits only (another summation order); generated farms
have many exactly tied plans, so a last-bit difference can break a tie
another way and the two paths may then follow different (each reproducible)
trajectories. Functions are compiled on first use and cached on disk
(``cache=True``), so later processes load them in well under a second.

If numba is missing or ``NUMBA_DISABLE_JIT=1``, :data:`AVAILABLE` is False, OGA uses
the numpy code, and the functions here are plain Python (same results; the
tests call them either way).

Distance profiles: the kernels take ``D`` as (P, 2N, 2N), the flat distances of
every profile (:func:`profile_flats`), and ``prof[k]``, machine k's profile: machine
k's legs are ``D[prof[k]]`` (P = 1 and ``prof`` zeros without profiles: the same sums).
"""

from __future__ import annotations

import numpy as np

from heuristics.memetic_kernels import refill_end, refill_scan
from instances import compiled
from instances.compiled import jit

#: True when the kernels are compiled (numba present and not ``NUMBA_DISABLE_JIT=1``); else plain Python.
AVAILABLE = compiled.AVAILABLE


@jit
def crossover_rows(la, ea, ma, lb, eb, mb, from_b, u, M):  # pragma: no cover - compiled
    """:func:`heuristics.operators.crossover_pop` row by row (same inputs, same outputs)."""
    P, L = la.shape
    lines = np.empty((P, L), np.int64)
    ent = np.empty((P, L), np.int64)
    cuts = np.empty((P, M - 1), np.int64)
    kl = np.empty(L, np.int64)
    ke = np.empty(L, np.int64)
    km = np.empty(L, np.int64)
    used = np.zeros(L + 1, np.bool_)
    ent_a = np.empty(L + 1, np.int64)
    miss = np.empty(L, np.int64)
    keys = np.empty(L, np.float64)
    counts = np.empty(M, np.int64)
    for p in range(P):
        used[:] = False
        n = 0
        for k in range(M):
            # machine k's sequence comes from parent b or parent a
            src_l, src_e, src_m = (lb, eb, mb) if from_b[p, k] else (la, ea, ma)
            for j in range(L):
                if src_m[p, j] == k:
                    x = src_l[p, j]
                    if not used[x]:
                        used[x] = True
                        kl[n] = x
                        ke[n] = src_e[p, j]
                        km[n] = k
                        n += 1
        for j in range(L):
            ent_a[la[p, j]] = ea[p, j]
        nm = 0
        for x in range(1, L + 1):
            if not used[x]:
                miss[nm] = x
                keys[nm] = u[p, x]
                nm += 1
        order = np.argsort(keys[:nm])
        counts[:] = 0
        out = 0
        mi = 0
        for c in range(n + 1):
            while mi < nm:
                x = miss[order[mi]]
                s = min(int(np.floor(u[p, x] * (n + 1))), n)
                if s != c:
                    break
                if n == 0:
                    lab = min(int(u[p, x] * M), M - 1)
                elif c < n:
                    lab = km[c]
                else:
                    lab = km[n - 1]
                lines[p, out] = x
                ent[p, out] = ent_a[x]
                counts[lab] += 1
                out += 1
                mi += 1
            if c < n:
                lines[p, out] = kl[c]
                ent[p, out] = ke[c]
                counts[km[c]] += 1
                out += 1
        acc = 0
        for k in range(M - 1):
            acc += counts[k]
            cuts[p, k] = acc
    return lines, ent, cuts


@jit
def transfer_rows(lines, ent, cuts, i, k, q):  # pragma: no cover - compiled
    """:func:`heuristics.operators.transfer_pop` row by row."""
    P, L = lines.shape
    C = cuts.shape[1]
    nl = lines.copy()
    ne = ent.copy()
    nc = cuts.copy()
    for p in range(P):
        m = 0
        for c in range(C):
            if cuts[p, c] <= i[p]:
                m += 1
        kk = k[p]
        if kk < 0 or kk == m:
            continue
        sk = 0 if kk == 0 else cuts[p, kk - 1]
        t = sk - 1 + q[p] if kk > m else sk + q[p]
        x, e = lines[p, i[p]], ent[p, i[p]]
        if t > i[p]:
            for j in range(i[p], t):
                nl[p, j] = lines[p, j + 1]
                ne[p, j] = ent[p, j + 1]
        else:
            for j in range(i[p], t, -1):
                nl[p, j] = lines[p, j - 1]
                ne[p, j] = ent[p, j - 1]
        nl[p, t] = x
        ne[p, t] = e
        if kk > m:
            for c in range(m, kk):
                nc[p, c] -= 1
        else:
            for c in range(kk, m):
                nc[p, c] += 1
    return nl, ne, nc


@jit
def sorting_rows(lines, ent, cuts, line_field, line_rank, k):  # pragma: no cover - compiled
    """:func:`heuristics.operators.sorting_pop` row by row."""
    P, L = lines.shape
    nl = lines.copy()
    ne = ent.copy()
    keys = np.empty(L, np.int64)
    for p in range(P):
        kk = k[p]
        if kk < 0:
            continue
        s = 0 if kk == 0 else cuts[p, kk - 1]
        e = L if kk == cuts.shape[1] else cuts[p, kk]
        a = s
        while a < e:
            b = a + 1
            f = line_field[lines[p, a]]
            while b < e and line_field[lines[p, b]] == f:
                b += 1
            if b - a >= 2:
                asc = line_rank[lines[p, a]] <= line_rank[lines[p, b - 1]]
                for j in range(a, b):
                    r = line_rank[lines[p, j]]
                    keys[j - a] = r if asc else -r
                order = np.argsort(keys[: b - a], kind="mergesort")
                e0 = ent[p, a]
                for t in range(b - a):
                    nl[p, a + t] = lines[p, a + order[t]]
                    ne[p, a + t] = e0 ^ (t & 1)
            a = b
    return nl, ne


@jit
def greedy_rows(lines, ent, cuts, D, prof, start):  # pragma: no cover - compiled
    """:func:`heuristics.operators.greedy_pop` row by row (plain loop, ties keep the entrance).

    ``start[k]`` is machine k's flat start node (all 0 in the paper's case); machine k compares
    the distances ``D[prof[k]]`` of its profile.
    """
    P, L = lines.shape
    C = cuts.shape[1]
    out = ent.copy()
    for p in range(P):
        c = 0
        prev = 0
        for j in range(L):
            first = j == 0
            while c < C and cuts[p, c] <= j:
                c += 1
                first = True
            if first:
                prev = start[c]
            x = lines[p, j]
            d0 = D[prof[c], prev, 2 * x]
            d1 = D[prof[c], prev, 2 * x + 1]
            e = 1 if d1 < d0 else (0 if d0 < d1 else ent[p, j])
            out[p, j] = e
            prev = 2 * x + 1 - e
    return out


@jit
def objective_rows(lines, ent, cuts, D, prof, length, idle_speed, work_speed, idle_fuel, work_fuel, start, end,
                   ready, empty, which):  # pragma: no cover - compiled
    """One objective (0 distance, 1 time, 2 fuel) of every row, as in :mod:`instances.evaluate`.

    ``start``, ``end`` (flat nodes), ``ready`` and ``empty`` (idle metres of an
    empty route) are per machine; zeros in the paper's case, where the sums
    are bit for bit those without them. Machine k drives ``D[prof[k]]``.
    """
    P, L = lines.shape
    M = cuts.shape[1] + 1
    vals = np.empty(P)
    for p in range(P):
        total = 0.0
        for k in range(M):
            s = 0 if k == 0 else cuts[p, k - 1]
            e = L if k == M - 1 else cuts[p, k]
            idle = 0.0
            work = 0.0
            if e <= s:
                idle = empty[k]
            else:
                Dk = D[prof[k]]
                prev = start[k]
                for j in range(s, e):
                    x = lines[p, j]
                    enter = 2 * x + ent[p, j]
                    idle += Dk[prev, enter]
                    work += length[x]
                    prev = enter ^ 1
                idle += Dk[prev, end[k]]
            if which == 0:
                total += idle
            else:
                ti = idle / idle_speed[k]
                tw = work / work_speed[k]
                if which == 1:
                    total = max(total, ready[k] + ti + tw)
                else:
                    total += ti * idle_fuel[k] + tw * work_fuel[k]
        vals[p] = total
    return vals


@jit
def objective_rows_cap(lines, ent, cuts, D, prof, length, idle_speed, work_speed, idle_fuel, work_fuel, start, end,
                       ready, empty, capacity, start_load, refill_time, demand, sites,
                       which):  # pragma: no cover - compiled
    r""":func:`objective_rows` on a capacitated instance: every route with its optimal refill stops for
    its fixed order and entrances (the refill programme :func:`heuristics.memetic_kernels.refill_scan`,
    twin of :func:`instances.plans.refill.place_refills` with ``free_entrances=False``).

    Machine k's route costs :math:`\alpha_k s + \beta_k n` (idle metres with the
    detours, stops) with the weights of :func:`instances.plans.refill.route_weights`;
    its time adds the ready time and the work, its fuel the work's fuel. A row
    whose route does not fit a machine's capacity scores inf. Machine k drives ``D[prof[k]]``.
    """
    P, L = lines.shape
    M = cuts.shape[1] + 1
    vals = np.empty(P)
    W = np.empty((L + 1, 6))
    for p in range(P):
        total = 0.0
        for k in range(M):
            s = 0 if k == 0 else cuts[p, k - 1]
            e = L if k == M - 1 else cuts[p, k]
            if e <= s:
                c = empty[k] if which == 0 else empty[k] / idle_speed[k] * (1.0 if which == 1 else idle_fuel[k])
                work = 0.0
            else:
                if which == 0:
                    al = 1.0
                    ga = 0.0
                elif which == 1:
                    al = 1.0 / idle_speed[k]
                    ga = refill_time[k]
                else:
                    al = idle_fuel[k] / idle_speed[k]
                    ga = 0.0
                Dk = D[prof[k]]
                refill_scan(lines, p, s, e - s, True, ent, Dk, sites, demand, capacity[k], start_load[k], al, ga,
                            start[k] // 2, W, 0)
                c = refill_end(lines, p, s, e - s, Dk, al, end[k] // 2, W)
                work = 0.0
                for j in range(s, e):
                    work += length[lines[p, j]]
            if which == 0:
                total += c
            elif which == 1:
                total = max(total, ready[k] + c + work / work_speed[k])
            else:
                total += c + work / work_speed[k] * work_fuel[k]
        vals[p] = total
    return vals


def capacity_rows():
    """:func:`objective_rows_cap` when it is compiled or loads quickly (loaded, or cached on disk), else its
    plain-Python body (the same values; it calls the refill programme, compiled with the memetic kernels):
    a first-ever compilation inside a time limit would break it. ``make install`` compiles it
    (:func:`compile_capacity_rows`)."""
    fn = objective_rows_cap
    if compiled.is_compiled(fn) and not compiled.ready([fn]):
        return fn.py_func
    return fn


def compile_capacity_rows() -> float:
    """Compile :func:`objective_rows_cap` once (cached on disk) on a tiny capacitated instance; seconds taken."""
    import time

    from instances.generate.random_matrix import tiny_capacity_instance

    t = time.perf_counter()
    inst = tiny_capacity_instance(0)
    L, M = inst.n_lines, inst.n_machines
    lines = np.arange(1, L + 1, dtype=np.int64)[None, :]
    ent = np.zeros((1, L), dtype=np.int64)
    cuts = np.full((1, M - 1), L, dtype=np.int64)
    objective_rows_cap(lines, ent, cuts, *profile_args(inst), inst.line_length, inst.idle_speed, inst.work_speed,
                       inst.idle_fuel, inst.work_fuel, *placement(inst), *capacity_args(inst), 0)
    return time.perf_counter() - t


def profile_flats(instance) -> np.ndarray:
    """The kernels' ``D``: :attr:`~instances.instance.Instance.profile_flats` (P, 2N, 2N), built once per
    instance (without profiles a view of :attr:`~instances.instance.Instance.flat_distance`, no copy)."""
    return instance.profile_flats


def profile_args(instance) -> tuple[np.ndarray, np.ndarray]:
    """(D, prof) of the kernels: :func:`profile_flats` and each machine's profile."""
    return profile_flats(instance), np.array(instance.profiles, dtype=np.int64)


def capacity_args(instance) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(capacity, start load, refill time, demand, sites) arrays of :func:`objective_rows_cap`."""
    return (np.ascontiguousarray(instance.capacity, dtype=np.float64),
            np.ascontiguousarray(instance.start_load, dtype=np.float64),
            np.ascontiguousarray(instance.refill_time, dtype=np.float64),
            np.ascontiguousarray(instance.demand, dtype=np.float64),
            np.ascontiguousarray(instance.sites, dtype=np.int64))


def placement(instance) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(start, end, ready, empty) arrays of :func:`objective_rows` for an instance."""
    return (np.ascontiguousarray(instance.start_flat, dtype=np.int64),
            np.ascontiguousarray(instance.end_flat, dtype=np.int64),
            np.ascontiguousarray(instance.ready_s, dtype=np.float64),
            np.ascontiguousarray(instance.empty_idle, dtype=np.float64))


_KERNELS = ("crossover_rows", "transfer_rows", "sorting_rows", "greedy_rows", "objective_rows")


def loads_quickly() -> bool:
    """True when OGA's kernels need no compiling: loaded in this process, or cached on disk.

    OGA under a time limit uses the numpy path when this is False, because a
    first-ever compilation (10-30 s) would blow the limit.
    """
    return compiled.ready(globals()[n] for n in _KERNELS)


def loaded_now() -> bool:
    """True when OGA's kernels are loaded in this process already (their first call costs nothing more)."""
    return all(compiled.loaded(globals()[n]) for n in _KERNELS)
