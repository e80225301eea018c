"""Benchmark the brute-force oracle at its size limit (L = 8, M = 4).

Usage::

    python -m reports.benchmarks.bench_brute [--repeats 20] [--lines 8] [--machines 4]

Prints the median and max wall time per objective over ``--repeats`` random
matrix instances (seeds 0..repeats-1, triangle inequality broken on odd seeds).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Sequence

import numpy as np

import edvrp
from instances.generate.random_matrix import random_matrix_instance
from instances.objectives import OBJECTIVES


def bench(n_lines: int, n_machines: int, repeats: int) -> dict[str, list[float]]:
    """Wall time (s) of brute force (``edvrp.solve(..., "brute")``) per objective, one entry per seed."""
    times: dict[str, list[float]] = {o: [] for o in OBJECTIVES}
    for seed in range(repeats):
        inst = random_matrix_instance(np.random.default_rng(seed), n_lines, n_machines,
                                      break_triangle=bool(seed % 2))
        for o in OBJECTIVES:
            t0 = time.perf_counter()
            edvrp.solve(inst, o, "brute")
            times[o].append(time.perf_counter() - t0)
    return times


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m reports.benchmarks.bench_brute", description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=20)
    p.add_argument("--lines", type=int, default=8)
    p.add_argument("--machines", type=int, default=4)
    args = p.parse_args(argv)
    times = bench(args.lines, args.machines, args.repeats)
    print(f"brute, L = {args.lines}, M = {args.machines}, {args.repeats} instances")
    for o, ts in times.items():
        print(f"  {o:<8} median {1000 * statistics.median(ts):7.2f} ms   max {1000 * max(ts):7.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
