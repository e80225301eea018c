"""Random matrix instances (no geometry), for tests and property checks.

Points are drawn in a square; each line is a segment between two points and
d is the Euclidean distance between entrance points, so it obeys the triangle
inequality unless ``break_triangle`` scales some entries up.

With ``yards`` > 0 that many yard points are drawn too (nodes L+1..L+Y), and
each machine starts and ends at a uniformly drawn node of {depot, yards};
with ``ready`` > 0 each machine's ready time is drawn in [0, ready) s. These
draws come after all others, so the default instances are unchanged.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from instances.instance import Instance
from instances.machines import Machine, random_machines


def random_matrix_instance(rng: np.random.Generator, n_lines: int, n_machines: int,
                           size: float = 100.0, break_triangle: bool = False,
                           machines: tuple[Machine, ...] | None = None,
                           name: str = "random", yards: int = 0, ready: float = 0.0) -> Instance:
    """A random Euclidean instance with ``n_lines`` lines and ``n_machines`` machines.

    With ``break_triangle`` a third of the inter-line distances are multiplied
    by a factor in [1.5, 3) (symmetrically), so d violates the triangle
    inequality, as user-supplied matrices may.
    """
    depot = rng.uniform(0, size, 2)
    a = rng.uniform(0, size, (n_lines, 2))
    b = rng.uniform(0, size, (n_lines, 2))
    pts = np.empty((n_lines + 1, 2, 2))
    pts[0, 0] = pts[0, 1] = depot
    pts[1:, 0] = a
    pts[1:, 1] = b
    flat = pts.reshape(-1, 2)
    D = np.linalg.norm(flat[:, None, :] - flat[None, :, :], axis=2)
    d = D.reshape(n_lines + 1, 2, n_lines + 1, 2).transpose(0, 2, 1, 3).copy()
    if break_triangle:
        n = n_lines + 1
        mask = rng.random((n, n)) < 1 / 3
        mask = np.triu(mask, 1) & ~np.eye(n, dtype=bool)
        mask[0, :] = False
        f = rng.uniform(1.5, 3.0, (n, n, 2, 2))
        for i, j in zip(*np.nonzero(mask)):
            d[i, j] *= f[i, j]
            d[j, i] = d[i, j].T
    length = np.concatenate([[0.0], np.linalg.norm(a - b, axis=1)])
    length[1:] = np.maximum(length[1:], 1.0)
    fleet = tuple(machines if machines is not None else random_machines(rng, n_machines))
    if yards or ready:
        d, fleet = _place(rng, d, pts, fleet, n_lines, yards, ready, size)
    return Instance(name, length, d, fleet)


def tiny_yards_instance(seed: int) -> Instance:
    """A tiny instance with machines at yards, drawn from ``seed`` (the memetic tests' family).

    2-7 lines, 1-3 machines, 1-3 yards (machines start and end at the depot or a yard), ready times
    up to 150 s; odd seeds break the triangle inequality, and every third seed has identical
    machines plus one other (a mixed fleet of twins).
    """
    rng = np.random.default_rng(1000 + seed)
    L = int(rng.integers(2, 8))
    M = int(rng.integers(1, 4))
    kw = {"yards": int(rng.integers(1, 4)), "ready": 150.0, "break_triangle": bool(seed % 2)}
    if seed % 3 == 2:
        twin = Machine("A", 2.0, 5.0, 0.01, 0.005)
        return random_matrix_instance(rng, L, M + 1, machines=(twin,) * M + (Machine("B", 1.5, 4.0, 0.008, 0.006),),
                                      **kw)
    return random_matrix_instance(rng, L, M, **kw)


def with_capacity(rng: np.random.Generator, instance: Instance, trips: float = 2.5, sites: str = "depot",
                  refill_s: float = 0.0, part_loaded: bool = False) -> Instance:
    """``instance`` with line demands and machine capacities: about ``trips`` loads of work per machine.

    Demands are drawn in [1, 10) per line; each machine's capacity is the fleet's
    share of the total demand divided by ``trips``, scaled by a factor in [0.7, 1.3)
    (and never below the largest demand, so every line fits every machine).
    ``sites``: ``depot`` (refill at the depot only), ``yards`` (the depot and every
    yard) or ``mixed`` (the depot and half the yards). ``refill_s`` > 0 draws each
    stop time in [0, refill_s); ``part_loaded`` draws each machine's start load in
    [0, capacity / 2). These draws come after the instance's own. Twin machines
    (equal names) are renamed ``A1``, ``A2``, .. so that the instance can be written.
    """
    L, M = instance.n_lines, instance.n_machines
    q = np.concatenate([[0.0], rng.uniform(1.0, 10.0, L)])
    share = q.sum() / M / max(trips, 1e-9)
    fleet = []
    names = [m.name for m in instance.machines]
    for k, m in enumerate(instance.machines):
        if names.count(m.name) > 1:  # twins get names of their own: files key machines by name
            m = m.replace(name=f"{m.name}{k + 1}")
        cap = max(float(share * rng.uniform(0.7, 1.3)), float(q.max()))
        tau = float(rng.uniform(0, refill_s)) if refill_s > 0 else 0.0
        used = float(rng.uniform(0, cap / 2)) if part_loaded else 0.0
        fleet.append(m.replace(capacity=cap, refill_s=tau, start_load=used))
    yards = list(range(L + 1, instance.n_nodes))
    if sites == "depot" or not yards:
        where: tuple[int, ...] = (0,)
    elif sites == "yards":
        where = (0, *yards)
    else:
        where = (0, *yards[::2])
    return Instance(instance.name, instance.line_length, instance.distance, tuple(fleet), instance.line_field,
                    instance.line_rank, instance.farm, dict(instance.meta), instance.line_ids, q, where)


def tiny_capacity_instance(seed: int) -> Instance:
    """A tiny capacitated instance drawn from ``seed`` (the capacity tests' family).

    Seeds cycle through four shapes: the paper's case (machines at the depot), yards
    and ready times (:func:`tiny_yards_instance`), the same with refill sites at the
    yards and stop times, and part-loaded machines. Odd seeds break the triangle
    inequality; 1.5-3 loads of work per machine.
    """
    rng = np.random.default_rng(5000 + seed)
    shape = seed % 4
    if shape == 0:
        L, M = int(rng.integers(2, 7)), int(rng.integers(1, 3))
        inst = random_matrix_instance(rng, L, M, break_triangle=bool(seed % 2), name=f"cap{seed}")
    else:
        inst = tiny_yards_instance(seed)
    trips = float(rng.uniform(1.5, 3.0))
    return with_capacity(rng, inst, trips, sites="mixed" if shape >= 2 else "depot",
                         refill_s=60.0 if shape >= 2 else 0.0, part_loaded=shape == 3)


def _place(rng: np.random.Generator, d: np.ndarray, pts: np.ndarray, fleet: tuple[Machine, ...], n_lines: int,
           yards: int, ready: float, size: float) -> tuple[np.ndarray, tuple[Machine, ...]]:
    """d grown by ``yards`` Euclidean yard points (d's own entries kept), machines placed at random."""
    n = n_lines + 1
    N = n + yards
    if yards:
        yp = rng.uniform(0, size, (yards, 2))
        allp = np.concatenate([pts.reshape(-1, 2), np.repeat(yp, 2, axis=0)])
        D = np.linalg.norm(allp[:, None, :] - allp[None, :, :], axis=2)
        big = D.reshape(N, 2, N, 2).transpose(0, 2, 1, 3).copy()
        big[:n, :n] = d  # keep the (possibly broken) line distances
        d = big
    nodes = np.r_[0, np.arange(n, N)]
    out = []
    for m in fleet:
        s, e = (int(nodes[rng.integers(nodes.size)]) for _ in range(2))
        r = float(rng.uniform(0, ready)) if ready > 0 else 0.0
        out.append(m.replace(start=s, end=e, ready_s=r))
    return d, tuple(out)


def with_profiles(rng: np.random.Generator, instance: Instance, n_profiles: int = 2,
                  turn: float = 20.0) -> Instance:
    """``instance`` with ``n_profiles`` distance profiles: profile 0 is its d, profile p > 0 adds a turn cost.

    Profile p adds ``c_p ~ U(turn/2, turn)`` metres to every leg between two different points and a
    further ``U(0, c_p)`` to each leg that leaves at the side it enters on (a tight turn): any extra
    in [c, 2c] keeps a metric d metric (the triangle gains at least 2c on the right, at most 2c on
    the left), and the per-leg part makes profiles differ in which transitions are cheap, as turning
    radii do. The
    depot's and yards' two entrances stay one point. Machines get profiles at random, every profile
    used when there are enough machines.
    """
    d = instance.distance
    N = d.shape[0]
    n = instance.line_length.size
    out = [d]
    same = np.eye(N, dtype=bool)[:, :, None, None] & np.eye(2, dtype=bool)[None, None]  # a point to itself
    tight = np.eye(2, dtype=bool)[None, None]  # leave at the side the next line is entered on
    for _ in range(1, n_profiles):
        c = rng.uniform(turn / 2, turn)
        extra = np.where(same, 0.0, c + rng.uniform(0, c, (N, N, 2, 2)) * tight)
        for i in [0, *range(n, N)]:  # a depot or yard is one point: its entrances cost the same
            extra[i, :, 1, :] = extra[i, :, 0, :]
            extra[:, i, :, 1] = extra[:, i, :, 0]
        out.append(d + extra)
    M = instance.n_machines
    prof = rng.permutation(np.arange(M) % n_profiles) if M >= n_profiles else rng.integers(0, n_profiles, M)
    return dataclasses.replace(instance, meta=dict(instance.meta), profile_distance=np.stack(out),
                               machine_profile=prof)


def tiny_profile_instance(seed: int, capacity: bool = False) -> Instance:
    """A tiny instance with two distance profiles drawn from ``seed`` (the profile tests' family).

    Seeds cycle through the paper's case, yards with ready times and (``capacity``) tanks with
    refill stops; odd seeds break the triangle inequality. Two or three machines, 2-6 lines.
    """
    rng = np.random.default_rng(7000 + seed)
    if capacity:
        inst = tiny_capacity_instance(seed)
    elif seed % 2 == 0:
        L, M = int(rng.integers(2, 7)), int(rng.integers(2, 4))
        inst = random_matrix_instance(rng, L, M, break_triangle=bool(seed % 4 == 2), name=f"prof{seed}")
    else:
        inst = tiny_yards_instance(seed)
    return with_profiles(rng, inst, 2)
