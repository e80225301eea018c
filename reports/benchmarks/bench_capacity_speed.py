"""CPU time per offspring of the memetic search with and without capacity on the same farms (issue 26).

Target of the issue: the search with capacity within 1.5x the CPU per offspring
of the search without it. Farms: 5 random 40-line farms
(``generate_instance(lines=40, machines=3, seed=s)``) and the default farm
(``instances/data/default_farm.json``), each also made capacitated by
``with_capacity(rng, farm, trips=3)`` (refills at the depot, about 3 loads of
work per machine). For each farm, objective and variant the search runs twice
from the same seed, with 0 and with ``--iterations`` offspring; the CPU per
offspring is the difference of the two runs' process CPU times divided by the
offspring count (the first population is in both), the median over
``--repeats`` repetitions. Printed: one row per (farm, objective) with both
times and their ratio, the median ratio per objective and overall, and the
load average (the machine is shared: a busy machine inflates both columns).

Run::

    python -m reports.benchmarks.bench_capacity_speed [--iterations 200] [--repeats 3]

Last measured (``reports/capacity_speed.md``, 2026-12-24, load 8 on 2 cores):
median ratio 1.91 overall (distance 2.11, time 1.64, fuel 2.01), from 3.83 before
the local search kept loads and refill programmes per route (commits 86eeb52,
a61e67a); the target 1.5 is not reached. After the trip mode for the classic CARP case (commit b866640,
which these 3-machine farms do not use: the same plans) one repeat at load 7 gave 2.21. 2026-12-25, commit
83c78d1 (the exact pricing stops early on lower bounds; the same plans), load 1-2: median ratio 2.54
(distance 2.95, time 1.83, fuel 2.67; fd9a03c 2.42 the same way): not reached, no measurable change.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_FARM = ROOT / "instances" / "data" / "default_farm.json"
OBJECTIVES = ("distance", "time", "fuel")


def farms() -> list[tuple[str, object, object]]:
    """(name, uncapacitated farm, the same farm with capacities) for the benchmark's six farms."""
    from instances.formats.io import load_instance
    from instances.generate.generator import generate_instance
    from instances.generate.random_matrix import with_capacity

    out = []
    for s in range(5):
        inst = generate_instance(lines=40, machines=3, seed=s)
        out.append((f"random40-s{s}", inst, with_capacity(np.random.default_rng(100 + s), inst, trips=3)))
    inst = load_instance(DEFAULT_FARM)
    out.append(("default", inst, with_capacity(np.random.default_rng(99), inst, trips=3)))
    return out


def cpu_per_offspring(inst, objective: str, iterations: int, seed: int) -> tuple[float, float]:
    """(CPU seconds per offspring, mean refill stops per machine of the plan) for one run pair."""
    import edvrp
    from heuristics.params import MemeticParams

    t = time.process_time()
    edvrp.solve(inst, objective, "memetic", params=MemeticParams(iterations=0), seed=seed)
    base = time.process_time() - t
    t = time.process_time()
    res = edvrp.solve(inst, objective, "memetic", params=MemeticParams(iterations=iterations), seed=seed)
    full = time.process_time() - t
    stops = res.solution.n_stops / inst.n_machines if inst.capacitated else 0.0
    return max(full - base, 0.0) / max(res.stats.iterations, 1), stops


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=200, help="offspring per timed run")
    ap.add_argument("--repeats", type=int, default=3, help="repetitions (the median is reported)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    from heuristics.memetic import compile_kernels

    compile_kernels()
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"{'farm':14} {'objective':9} {'lines':>5} {'plain ms':>9} {'cap ms':>9} {'ratio':>6} {'stops/mach':>10}")
    ratios: dict[str, list[float]] = {o: [] for o in OBJECTIVES}
    for name, plain, cap in farms():
        for objective in OBJECTIVES:
            a = statistics.median(cpu_per_offspring(plain, objective, args.iterations, args.seed)[0]
                                  for _ in range(args.repeats))
            runs = [cpu_per_offspring(cap, objective, args.iterations, args.seed) for _ in range(args.repeats)]
            b = statistics.median(r[0] for r in runs)
            ratio = b / a if a > 0 else float("nan")
            ratios[objective].append(ratio)
            print(f"{name:14} {objective:9} {plain.n_lines:5d} {1e3 * a:9.3f} {1e3 * b:9.3f} {ratio:6.2f} "
                  f"{runs[0][1]:10.2f}", flush=True)
    for objective in OBJECTIVES:
        print(f"median ratio {objective}: {statistics.median(ratios[objective]):.2f}")
    print(f"median ratio overall: {statistics.median(sum(ratios.values(), [])):.2f} (target <= 1.5)")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
