"""Does issue 30's fix change the memetic search on farms with yards? Values at one seed and iteration budget.

Before the fix, ``update_route`` read ``length[end node]``: past the array
when a machine ends at a yard (compiled, whatever lies after it in memory),
added to ``wcum[r, n + 1]``. This script solves farms whose machines start and
end at yards with ``edvrp.solve(..., "memetic", seed, MemeticParams(iterations))``,
as a user would, and writes one JSON row per (instance, objective); run it once
with the code before the fix and once after, then compare::

    git worktree add --detach /tmp/before 6184774   # main before 24ad357 (the fix)
    cd /tmp/before && PYTHONPATH=/tmp/before python /path/to/main/reports/benchmarks/bench_memetic_yards.py \\
        --out /tmp/before.json
    cd /path/to/main && python -m reports.benchmarks.bench_memetic_yards --out /tmp/after.json
    python -m reports.benchmarks.bench_memetic_yards --compare /tmp/before.json /tmp/after.json

Instances (every one with yards, built through the public readers and generators, as a user would):

* ``yards-default``: the default farm with the two yards of
  ``tests/instances/test_yards.py`` (M1 parked at ``north`` from 600 s, M2
  ending at ``east``);
* ``tiny-yards``: the 40 tiny instances of ``tests/heuristics/test_memetic.py``
  (``tiny_yards``, 2-7 lines, 1-3 yards, ready times; one row: how many values differ);
* ``random-yards-s``: 30-line random matrices with 2 yards and ready times (``random_matrix_instance``);
* the 16 farms of ``reports/benchmarks/peers`` (``f{F}-m{M}`` at seed 10F + M, and ``default``) with
  two yards added at the corners of the farm and the machines moved there: machine k starts at
  yard A, yard B or the depot (k mod 3) and ends at yard A or B (k mod 2).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_FARM = ROOT / "instances" / "data" / "default_farm.json"
FIELDS = (1, 2, 3, 4, 6)
MACHINES = (3, 5, 7)
OBJECTIVES = ("distance", "time", "fuel")


def default_with_yards() -> Any:
    """The default farm with the yards of tests/instances/test_yards.py (farm_with_yards)."""
    from instances.formats.io import instance_from_dict

    d = json.loads(DEFAULT_FARM.read_text())
    d["yards"] = [{"name": "north", "point": [100.0, 900.0]}, {"name": "east", "point": [1100.0, 100.0]}]
    d["machines"][0].update(start="north", end="north", ready_s=600)
    d["machines"][1].update(end="east")
    return instance_from_dict(d, "yards-default")


def moved_to_yards(inst: Any) -> Any:
    """A farm instance with two yards at the corners of its fields and every machine moved to them."""
    from instances.formats.farmio import instance_from_farm_dict, instance_to_farm_dict

    d = instance_to_farm_dict(inst)
    pts = np.array([p for f in d["fields"] for p in f["outline"]] + [list(d["depot"])], float)
    (_, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
    d["yards"] = [{"name": "A", "point": [float(x1), float(y1)]}, {"name": "B", "point": [float(x1), float(y0)]}]
    for k, m in enumerate(d["machines"]):
        start = ("A", "B", None)[k % 3]
        if start is not None:
            m["start"] = start
        m["end"] = ("A", "B")[k % 2]
    return instance_from_farm_dict(d, f"{inst.name}-yards")


def peer_farm(farm: str) -> Any:
    """The farm of reports/benchmarks/peers' load_farm (same generator call, so both code versions agree)."""
    from instances.formats.io import load_instance
    from instances.generate.generator import PUBLIC_SIDE, generate_instance

    if farm == "default":
        return load_instance(DEFAULT_FARM)
    f, m = (int(x[1:]) for x in farm.split("-"))
    return generate_instance(fields=f, machines=m, seed=10 * f + m, sides=PUBLIC_SIDE)


def instances(which: list[str]) -> list[tuple[str, Any]]:
    from instances.generate.random_matrix import random_matrix_instance

    out: list[tuple[str, Any]] = []
    if "tests" in which:
        out.append(("yards-default", default_with_yards()))
        for s in range(3):
            out.append((f"random-yards-{s}", random_matrix_instance(np.random.default_rng(s), 30, 4, yards=2,
                                                                     ready=150.0, break_triangle=bool(s % 2))))
    if "peers" in which:
        for farm in [f"f{f}-m{m}" for f in FIELDS for m in MACHINES] + ["default"]:
            out.append((f"{farm}-yards", moved_to_yards(peer_farm(farm))))
    return out


def run(which: list[str], iterations: int, seed: int) -> list[dict]:
    import edvrp
    from heuristics.params import MemeticParams

    params = MemeticParams(iterations=iterations)
    rows: list[dict] = []
    for name, inst in instances(which):
        for obj in OBJECTIVES:
            t = time.perf_counter()
            res = edvrp.solve(inst, obj, "memetic", seed=seed, params=params)
            rows.append({"instance": name, "lines": inst.n_lines, "machines": inst.n_machines, "yards": inst.n_yards,
                         "objective": obj, "value": res.value, "evaluations": res.stats.evaluations,
                         "best_iteration": res.stats.best_iteration, "mismatches": res.stats.score_mismatches,
                         "wall_s": round(time.perf_counter() - t, 2)})
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    if "tests" in which:  # the 40 tiny instances at the yards test's budget: one row per objective
        from instances.generate.random_matrix import tiny_yards_instance

        tiny = MemeticParams(iterations=20, population=8, offspring=8)
        for obj in OBJECTIVES:
            vals = [edvrp.solve(tiny_yards_instance(s), obj, "memetic", seed=s, params=tiny) for s in range(40)]
            rows.append({"instance": "tiny-yards (40)", "lines": "2-7", "machines": "1-4", "yards": "1-3",
                         "objective": obj, "value": [r.value for r in vals],
                         "evaluations": sum(r.stats.evaluations for r in vals), "best_iteration": None,
                         "mismatches": sum(r.stats.score_mismatches for r in vals), "wall_s": None})
    return rows


def compare(before: list[dict], after: list[dict]) -> str:
    """A markdown table, one row per instance: each objective's value before and after (``=`` when equal),
    and whether the move evaluations (the search's path) were the same too."""
    def cell(b: dict, a: dict) -> str:
        if isinstance(b["value"], list):
            diff = sum(x != y for x, y in zip(b["value"], a["value"]))
            return f"{len(b['value'])} values, {diff} differ"
        if b["value"] == a["value"]:
            return f"{b['value']:.7g} ="
        return f"{b['value']:.7g} -> {a['value']:.7g}"

    rows: dict[str, dict] = {}
    for b, a in zip(before, after):
        assert (b["instance"], b["objective"]) == (a["instance"], a["objective"])
        r = rows.setdefault(b["instance"], {"lines": b["lines"], "machines": b["machines"], "same": True})
        r[b["objective"]] = cell(b, a)
        r["same"] &= b["value"] == a["value"] and b["evaluations"] == a["evaluations"]
    out = ["| instance | lines | machines | distance (m) | time (s) | fuel | same evaluations |",
           "|---|---|---|---|---|---|---|"]
    for name, r in rows.items():
        out.append(f"| {name} | {r['lines']} | {r['machines']} | {r['distance']} | {r['time']} | {r['fuel']} "
                   f"| {'yes' if r['same'] else 'NO'} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, help="write the rows here (JSON)")
    ap.add_argument("--iterations", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--which", nargs="+", default=["tests", "peers"], choices=["tests", "peers"])
    ap.add_argument("--compare", nargs=2, type=Path, metavar=("BEFORE", "AFTER"),
                    help="print the markdown table of two runs")
    args = ap.parse_args(argv)
    if args.compare:
        b, a = (json.loads(p.read_text()) for p in args.compare)
        print(compare(b, a))
        return 0
    rows = run(args.which, args.iterations, args.seed)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
