r"""The GA chromosome as population arrays, and the random plans of the baselines.

A population of P chromosomes for L lines and M machines is three int arrays:

* ``lines`` (P, L): the permutation T of the line ids 1..L;
* ``ent`` (P, L): the entrance (0/1) chosen for the line at each position;
* ``cuts`` (P, M-1): sorted cut points in 0..L; machine k (0-based) serves
  positions ``cuts[k-1] .. cuts[k]-1`` with ``cuts[-1] = 0`` and ``cuts[M-1] = L``
  implied. Equal cut points give a machine an empty route (it stays home).

This is the encoding of :meth:`instances.solution.Solution.to_chromosome`.
"""

from __future__ import annotations

import numpy as np

from instances.solution import Solution


def machine_of(cuts: np.ndarray, n_lines: int) -> np.ndarray:
    """Machine (0-based) serving each position: ``m[p, j] = #{c : cuts[p, c] <= j}``."""
    P = cuts.shape[0]
    if cuts.shape[1] == 0:
        return np.zeros((P, n_lines), dtype=np.int64)
    # count the cut points at each position, then a running sum along the row
    idx = cuts + (np.arange(P) * (n_lines + 1))[:, None]
    marks = np.bincount(idx.ravel(), minlength=P * (n_lines + 1)).reshape(P, n_lines + 1)
    return np.cumsum(marks[:, :n_lines], axis=1)


def take(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Row-wise gather ``a[p, idx[p, j]]`` (a faster ``np.take_along_axis(a, idx, 1)``)."""
    P, n = a.shape
    return a.ravel()[idx + (np.arange(P) * n)[:, None]]


def put(a: np.ndarray, idx: np.ndarray, values) -> None:
    """Row-wise scatter ``a[p, idx[p, j]] = values[p, j]`` in place (a contiguous)."""
    P, n = a.shape
    a.ravel()[idx + (np.arange(P) * n)[:, None]] = values


def bounds(cuts: np.ndarray, n_lines: int) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) position of every machine's segment, each (P, M)."""
    P = cuts.shape[0]
    starts = np.concatenate([np.zeros((P, 1), dtype=np.int64), cuts], axis=1)
    ends = np.concatenate([cuts, np.full((P, 1), n_lines, dtype=np.int64)], axis=1)
    return starts, ends


def random_population(rng: np.random.Generator, size: int, n_lines: int,
                      n_machines: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``size`` uniformly random chromosomes (random order, entrances and cut points).

    The cut points are M-1 independent uniform draws in 0..L, sorted, so any
    machine may receive an empty route.
    """
    lines = np.argsort(rng.random((size, n_lines)), axis=1) + 1
    ent = rng.integers(0, 2, (size, n_lines))
    cuts = np.sort(rng.integers(0, n_lines + 1, (size, n_machines - 1)), axis=1)
    return lines.astype(np.int64), ent.astype(np.int64), cuts.astype(np.int64)


def to_solution(lines: np.ndarray, ent: np.ndarray, cuts: np.ndarray, **meta) -> Solution:
    """One chromosome (1-D arrays) as a :class:`Solution`."""
    return Solution.from_chromosome(lines, ent, cuts, **meta)

