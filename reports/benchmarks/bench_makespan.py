"""Benchmark of the certified makespan (models.certify with models.makespan.bounds) and of fuel.

Parts (each appends one CSV row per farm to ``reports/bench_makespan_PART.csv``):

* ``farms``: the 15 benchmark farms of :mod:`reports.benchmarks.bench_mip`
  (``generate_instance(fields=F, machines=M, seed=10F+M, sides=PUBLIC_SIDE)``): the
  ``--start`` method (default ``memetic``, the toolkit's best plans; ``routing`` for OR-Tools)
  run ``--start-seconds`` s (default 10) gives the start plan, then
  :func:`models.certify.certify_plan` (``exact="mip"``, objective time) with a
  ``--limit`` s deadline (default 60): the makespan bound (column generation,
  price-and-branch, branch-and-price) on 80 % of it, then the MIP from the best
  plan with that bound as a row. Certified gap = (best plan - best bound) / best plan.
* ``ladder``: one-field farms with N = 4, 6, ..., ``--max-lines`` lines and 3
  machines, ``--seeds`` seeds; routing 2 s (``--start`` / ``--start-seconds``) then certify_plan in what
  is left of ``--limit``.
* ``fuel``: the 15 farms, the MIP (``edvrp.solve(..., "mip")``) on fuel, ``--limit`` s (default 120).

Wall-clock deadlines (HiGHS' limits are wall-clock); each row also has the CPU seconds of
the process (``time.process_time``) and the 1-minute load average at its end, since the
2-core machine is shared. One thread throughout. ``--report`` writes ``reports/bench_makespan.md``.

Example::

    nice -n 5 .venv/bin/python -m reports.benchmarks.bench_makespan farms
    nice -n 5 .venv/bin/python -m reports.benchmarks.bench_makespan ladder --max-lines 16
    nice -n 5 .venv/bin/python -m reports.benchmarks.bench_makespan fuel
    .venv/bin/python -m reports.benchmarks.bench_makespan --report
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import edvrp
from reports import REPORTS_DIR
from reports.campaign.tables import optional_float, read_notes, read_text_rows

COLUMNS = ["part", "name", "fields", "machines", "seed", "lines", "limit_s", "start_method", "start_value",
           "start_cpu_s",
           "value", "bound", "gap", "status", "bound_source", "combinatorial", "colgen_bound", "colgen_method",
           "colgen_value", "colgen_status", "colgen_plan_source", "mip_value", "mip_bound", "mip_status",
           "cpu_s", "wall_s", "load1"]
FUEL_COLUMNS = ["part", "name", "fields", "machines", "seed", "lines", "limit_s", "status", "value", "bound", "gap",
                "cpu_s", "wall_s", "load1"]
#: What was run for the committed CSVs: markdown beside them, embedded in the generated report.
NOTES_FILE = "bench_makespan_notes.md"


def _start(inst: Any, method: str, seconds: float) -> tuple[Any, float]:
    """The start plan: ``method`` (routing or memetic, seed 0) for ``seconds`` wall; and its CPU seconds."""
    c0 = time.process_time()
    if method == "memetic":
        from heuristics.params import MemeticParams

        res = edvrp.solve(inst, "time", "memetic", params=MemeticParams(iterations=None), seed=0, time_limit=seconds)
    else:
        res = edvrp.solve(inst, "time", "routing", time_limit=seconds)
    return res, time.process_time() - c0


def _certify_row(part: str, name: str, f: int, m: int, seed: int, inst: Any, limit: float, routing: float,
                 method: str = "routing") -> dict:
    from instances.stopping import Deadline
    from models.bounds import lower_bound
    from models.certify import certify_plan

    start, scpu = _start(inst, method, routing)
    left = limit if part == "farms" else max(0.0, limit - start.runtime_s)
    t0, c0 = time.perf_counter(), time.process_time()
    res = certify_plan(inst, "time", start, exact="mip", deadline=Deadline(left))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0  # certify only (not the columns below)
    st = res.stats
    cg, mip = st.solver("colgen"), st.solver("mip")
    return {"part": part, "name": name, "fields": f, "machines": m, "seed": seed, "lines": inst.n_lines,
            "limit_s": limit, "start_method": method, "start_value": start.value, "start_cpu_s": round(scpu, 2),
            "value": res.value,
            "bound": res.bound, "gap": res.gap, "status": res.status.value, "bound_source": st.bound_source,
            "combinatorial": lower_bound(inst, "time"),
            "colgen_bound": None if cg is None else cg.bound,
            "colgen_method": None if cg is None else cg.stats.bound_method,
            "colgen_value": None if cg is None else cg.value,
            "colgen_status": None if cg is None else cg.status.value,
            "colgen_plan_source": None if cg is None else cg.stats.plan_source,
            "mip_value": None if mip is None else mip.value, "mip_bound": None if mip is None else mip.bound,
            "mip_status": None if mip is None else mip.status.value,
            "cpu_s": round(cpu, 2), "wall_s": round(wall, 2), "load1": round(os.getloadavg()[0], 2)}


def run_part(part: str, out: Path, limit: float, routing: float, seeds: int, max_lines: int,
             only: set[str] | None, method: str = "routing") -> None:
    from instances.generate.generator import generate_instance
    from reports.benchmarks.bench_mip import farms

    out.parent.mkdir(parents=True, exist_ok=True)  # a new --out/--outdir directory
    new = not out.exists()
    with out.open("a", newline="") as fh:
        w = csv.DictWriter(fh, FUEL_COLUMNS if part == "fuel" else COLUMNS)
        if new:
            w.writeheader()

        def emit(row: dict) -> None:
            w.writerow(row)
            fh.flush()
            print(f"{row['name']}: L={row['lines']} M={row['machines']} value {row['value']:.4f} "
                  f"bound {row['bound']:.4f} gap {100 * row['gap']:.3f} % {row['status']} "
                  f"({row.get('bound_source', '')}) cpu {row['cpu_s']} s wall {row['wall_s']} s "
                  f"load {row['load1']}", flush=True)

        if part == "ladder":
            for n in range(4, max_lines + 1, 2):
                for s in range(seeds):
                    inst = generate_instance(lines=n, machines=3, seed=s)
                    emit(_certify_row(part, f"N{n}s{s}", 1, 3, s, inst, limit, routing, method))
            return
        for f, m, seed, inst in farms():
            name = f"F{f}M{m}"
            if only and name not in only:
                continue
            if part == "farms":
                emit(_certify_row(part, name, f, m, seed, inst, limit, routing, method))
                continue
            t0, c0 = time.perf_counter(), time.process_time()
            sol = edvrp.solve(inst, "fuel", "mip", time_limit=limit)
            emit({"part": part, "name": name, "fields": f, "machines": m, "seed": seed, "lines": inst.n_lines,
                  "limit_s": limit, "status": sol.status.value, "value": sol.value, "bound": sol.bound,
                  "gap": sol.gap, "cpu_s": round(time.process_time() - c0, 2),
                  "wall_s": round(time.perf_counter() - t0, 2), "load1": round(os.getloadavg()[0], 2)})


def _pct(x: str) -> str:
    v = optional_float(x)
    return "" if v is None else f"{100 * v:.3f}"


def report(outdir: Path, md: Path) -> str:
    lines = ["# Certified makespan and fuel (models.certify + models.makespan.bounds, HiGHS, 1 thread)", "",
             "Generated by `python -m reports.benchmarks.bench_makespan --report` from the CSVs beside it. "
             "Farms: the 15 of `reports/benchmarks/bench_mip.py` (`generate_instance(fields=F, machines=M, "
             "seed=10F+M, sides=PUBLIC_SIDE)`). Deadlines are wall-clock on a 2-core machine shared with other "
             "jobs; `cpu_s` is what the process got and `load1` the load average at the end of the row. "
             "Certified gap = (best plan - best bound) / best plan; optimal = gap <= 1e-6.", "",
             *read_notes(outdir / NOTES_FILE), ""]
    rows = read_text_rows(outdir / "bench_makespan_farms.csv")
    if rows:
        gaps = [float(r["gap"]) for r in rows]
        opt = sum(r["status"] == "optimal" for r in rows)
        wins: dict[str, int] = {}
        for r in rows:
            wins[r["bound_source"]] = wins.get(r["bound_source"], 0) + 1
        starts = sorted({r.get("start_method") or "routing" for r in rows})
        lines += [f"## Makespan on the benchmark farms ({rows[0]['limit_s']} s certify after a "
                  f"{'/'.join(starts)} start)", "",
                  f"- farms: {len(rows)}; proven optimal: {opt}",
                  f"- certified gap: median {100 * statistics.median(gaps):.3f} %, worst {100 * max(gaps):.3f} % "
                  "(issue 28 targets: median <= 1 %, worst <= 2 %: "
                  f"{'met' if statistics.median(gaps) <= 0.01 and max(gaps) <= 0.02 else 'not met'})",
                  "- bound that won: " + ", ".join(f"{k} {v}" for k, v in sorted(wins.items())),
                  f"- CPU s per farm (certify): median {statistics.median(float(r['cpu_s']) for r in rows):.1f}; "
                  f"load average {min(float(r['load1']) for r in rows):.1f}-{max(float(r['load1']) for r in rows):.1f}",
                  "",
                  "| farm | L | start | best | combinatorial | colgen bound (ingredient) | MIP bound | bound | gap % "
                  "| source | plan from | cpu s |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            mb = optional_float(r["mip_bound"])
            cb = optional_float(r["colgen_bound"])
            lines.append(
                f"| {r['name']} | {r['lines']} | {float(r['start_value']):.2f} | {float(r['value']):.2f} | "
                f"{float(r['combinatorial']):.2f} | {'' if cb is None else f'{cb:.2f}'} ({r['colgen_method']}) | "
                f"{'' if mb is None else f'{mb:.2f}'} | {float(r['bound']):.2f} | {_pct(r['gap'])} | "
                f"{r['bound_source']} | {r['colgen_plan_source']} | {r['cpu_s']} |")
        lines.append("")
    rows = read_text_rows(outdir / "bench_makespan_ladder.csv")
    if rows:
        by_n: dict[int, list[dict]] = {}
        for r in rows:
            by_n.setdefault(int(r["lines"]), []).append(r)
        lines += ["## Makespan ladder (one field, 3 machines, routing 2 s + certify within 60 s)", "",
                  "| lines | proven / seeds | median wall s | worst wall s | worst gap % |", "|---|---|---|---|---|"]
        best, broken = 0, False
        for n in sorted(by_n):
            rs = by_n[n]
            ok = sum(r["status"] == "optimal" for r in rs)
            broken = broken or ok < len(rs)
            best = best if broken else n
            wall = [float(r["wall_s"]) for r in rs]
            lines.append(f"| {n} | {ok} / {len(rs)} | {statistics.median(wall):.1f} | {max(wall):.1f} | "
                         f"{max(100 * float(r['gap']) for r in rs):.3f} |")
        lines += ["", f"Proven on every seed for every N up to **{best}** lines.", ""]
    rows = read_text_rows(outdir / "bench_makespan_fuel.csv")
    if rows:
        opt = sum(r["status"] == "optimal" for r in rows)
        gaps = [g for g in (optional_float(r["gap"]) for r in rows) if g is not None]
        lines += [f"## Fuel (solve_mip, {rows[0]['limit_s']} s per farm)", "",
                  f"- proven optimal: {opt} of {len(rows)} (target 15 of 15 within 120 s)",
                  f"- wall s: median {statistics.median(float(r['wall_s']) for r in rows):.1f}, "
                  f"worst {max(float(r['wall_s']) for r in rows):.1f}; worst gap "
                  f"{100 * max(gaps, default=0.0):.4f} %", "",
                  "| farm | L | status | value | bound | gap % | wall s | cpu s | load |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            b = optional_float(r["bound"])
            lines.append(f"| {r['name']} | {r['lines']} | {r['status']} | {float(r['value']):.6f} | "
                         f"{'' if b is None else f'{b:.6f}'} | {_pct(r['gap'])} | {r['wall_s']} | {r['cpu_s']} | "
                         f"{r['load1']} |")
        lines.append("")
    text = "\n".join(lines)
    md.write_text(text)
    return text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("part", nargs="?", choices=["farms", "ladder", "fuel"])
    p.add_argument("--limit", type=float, default=None, help="seconds per farm (farms/ladder 60, fuel 120)")
    p.add_argument("--start", choices=["memetic", "routing"], default=None,
                   help="start plan's method (farms memetic, ladder routing)")
    p.add_argument("--start-seconds", "--routing", dest="routing", type=float, default=None,
                   help="start plan's seconds (farms 10, ladder 2)")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--max-lines", type=int, default=16)
    p.add_argument("--only", nargs="*", default=None, help="farm names (F1M3 ...)")
    p.add_argument("--outdir", type=Path, default=REPORTS_DIR)
    p.add_argument("--report", action="store_true")
    a = p.parse_args(argv)
    if a.part:
        limit = a.limit if a.limit is not None else (120.0 if a.part == "fuel" else 60.0)
        routing = a.routing if a.routing is not None else (2.0 if a.part == "ladder" else 10.0)
        method = a.start or ("routing" if a.part == "ladder" else "memetic")
        run_part(a.part, a.outdir / f"bench_makespan_{a.part}.csv", limit, routing, a.seeds, a.max_lines,
                 set(a.only) if a.only else None, method)
    if a.report:
        print(report(a.outdir, a.outdir / "bench_makespan.md"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
