"""Shared helpers for the OGA tests (not a test module)."""

from __future__ import annotations

import numpy as np

from instances.instance import Instance
from instances.machines import Machine


def assert_population_ok(lines: np.ndarray, ent: np.ndarray, cuts: np.ndarray, L: int, M: int) -> None:
    """Every row is a permutation of 1..L with 0/1 entrances and M-1 sorted cuts in 0..L."""
    P = lines.shape[0]
    assert lines.shape == (P, L) and ent.shape == (P, L) and cuts.shape == (P, M - 1)
    assert (np.sort(lines, axis=1) == np.arange(1, L + 1)).all()
    assert np.isin(ent, (0, 1)).all()
    assert (np.diff(cuts, axis=1) >= 0).all() and (cuts >= 0).all() and (cuts <= L).all()


def two_rows_instance(n: int = 2, machines: int = 1) -> Instance:
    """n vertical lines x = 10 i, entrance 0 at y = 0 and entrance 1 at y = 100; depot (0, 0)."""
    pts = [(0.0, 0.0), (0.0, 0.0)] + [(10.0 * i, y) for i in range(1, n + 1) for y in (0.0, 100.0)]
    P = np.array(pts)
    D = np.linalg.norm(P[:, None] - P[None, :], axis=2)
    d = D.reshape(n + 1, 2, n + 1, 2).transpose(0, 2, 1, 3)
    fleet = tuple(Machine(f"M{k}", 2.0 + k, 5.0, 0.01, 0.005) for k in range(machines))
    return Instance("rows", np.r_[0.0, np.full(n, 100.0)], d, fleet,
                    line_field=np.r_[-1, np.zeros(n, int)], line_rank=np.r_[0, np.arange(n)])


def reference_greedy(instance: Instance, lines, ent, cuts) -> np.ndarray:
    """Plain-loop greedy path, straight from the paper's description."""
    d = instance.distance
    out = np.array(ent).copy()
    b = [0, *list(cuts), len(lines)]
    for a, c in zip(b[:-1], b[1:]):
        x = None
        for j in range(a, c):
            p = lines[j]
            c0, c1 = (d[0, p, 0, 0], d[0, p, 0, 1]) if x is None else (d[x[0], p, x[1], 0], d[x[0], p, x[1], 1])
            e = 1 if c1 < c0 else 0 if c0 < c1 else out[j]
            out[j] = e
            x = (p, 1 - e)
    return out
