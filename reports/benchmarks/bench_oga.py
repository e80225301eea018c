"""Benchmark: OGA in the paper's configuration (200 x 200) on a ~40-node farm.

Prints, per objective, the median wall time and CPU time of 5 runs (seeds
0..4), the plans scored per second, and how many random plans ``rand`` scores
in 1 s (the paper's rand budget), for the compiled path (numba kernels, the
default) and with ``--numpy`` also for the pure-numpy reference path. Pin it to
one core for the issue's figure::

    taskset -c 0 .venv/bin/python -m reports.benchmarks.bench_oga --numpy

On a shared machine, wall time includes waiting for the core; CPU time
(``time.process_time``) is what the run itself used.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import edvrp
from heuristics import kernels
from heuristics.baselines import oga_evaluations
from heuristics.params import OGAParams, RandParams
from instances.generate.generator import PUBLIC_SIDE, generate_instance
from instances.objectives import OBJECTIVES


def _oga(fast: bool):
    """OGA through ``edvrp.solve`` (compiled when numba is there), or its numpy path.

    The numpy path is a choice ``edvrp.solve`` does not offer (it always takes the kernels when
    they load), so this kernel benchmark asks OGA's own function for it.
    """
    if fast:
        return lambda inst, obj, params, seed: edvrp.solve(inst, obj, "oga", params=params, seed=seed)
    from heuristics.oga import solve_oga

    return lambda inst, obj, params, seed: solve_oga(inst, obj, params, seed=seed, fast=False)


def bench(fields: int, machines: int, farm_seed: int, runs: int, objectives, fast: bool) -> list[dict]:
    inst = generate_instance(fields=fields, machines=machines, seed=farm_seed, sides=PUBLIC_SIDE)
    params = OGAParams()
    oga = _oga(fast)
    oga(inst, "time", params.replace(generations=2), 0)  # compile / load caches
    rows = []
    for obj in objectives:
        wall, cpu = [], []
        for s in range(runs):
            t0, c0 = time.perf_counter(), time.process_time()
            oga(inst, obj, params, s)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        rnd = edvrp.solve(inst, obj, "rand", params=RandParams(plans=None), seed=0, time_limit=1.0)
        w, c = statistics.median(wall), statistics.median(cpu)
        rows.append({"objective": obj, "compiled": fast and kernels.AVAILABLE, "nodes": inst.n_lines + 1,
                     "machines": inst.n_machines,
                     "wall_s": w, "cpu_s": c, "plans_per_s": oga_evaluations(params) / w,
                     "plans_cpu": oga_evaluations(params) / c,
                     "rand_plans_1s": rnd.stats.plans / rnd.runtime_s, "wall_all": wall})
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fields", type=int, default=4)
    p.add_argument("--machines", type=int, default=5)
    p.add_argument("--farm-seed", type=int, default=1)
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--objective", default=None, help="one objective (default: all three)")
    p.add_argument("--numpy", action="store_true", help="also time the pure-numpy path")
    a = p.parse_args(argv)
    objs = [a.objective] if a.objective else list(OBJECTIVES)
    cores = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else "?"
    rows = bench(a.fields, a.machines, a.farm_seed, a.runs, objs, True)
    if a.numpy:
        rows += bench(a.fields, a.machines, a.farm_seed, a.runs, objs, False)
    r0 = rows[0]
    print(f"OGA 200 x 200 on generate_instance(fields={a.fields}, machines={a.machines}, "
          f"seed={a.farm_seed}): {r0['nodes']} nodes, {r0['machines']} machines; "
          f"median of {a.runs} runs; cores allowed: {cores}; load average {os.getloadavg()[0]:.2f}")
    print(f"{'path':8s} {'objective':10s} {'wall s':>8s} {'cpu s':>8s} {'plans/s (wall)':>15s} "
          f"{'plans/s (cpu)':>14s} {'rand plans/s':>13s}")
    for r in rows:
        print(f"{'numba' if r['compiled'] else 'numpy':8s} {r['objective']:10s} {r['wall_s']:8.3f} "
              f"{r['cpu_s']:8.3f} {r['plans_per_s']:15,.0f} {r['plans_cpu']:14,.0f} {r['rand_plans_1s']:13,.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
