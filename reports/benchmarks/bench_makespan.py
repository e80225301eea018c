"""Benchmark of the certified makespan (models.certify with models.makespan_bounds) and of fuel.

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
* ``fuel``: the 15 farms, :func:`models.mip.solve_mip` on fuel, ``--limit`` s (default 120).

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

from reports import REPORTS_DIR
from reports.campaign.tables import optional_float, read_text_rows

COLUMNS = ["part", "name", "fields", "machines", "seed", "lines", "limit_s", "start_method", "start_value",
           "start_cpu_s",
           "value", "bound", "gap", "status", "bound_source", "combinatorial", "colgen_bound", "colgen_method",
           "colgen_value", "colgen_status", "colgen_plan_source", "mip_value", "mip_bound", "mip_status",
           "cpu_s", "wall_s", "load1"]
FUEL_COLUMNS = ["part", "name", "fields", "machines", "seed", "lines", "limit_s", "status", "value", "bound", "gap",
                "cpu_s", "wall_s", "load1"]
#: What was run for the committed CSVs (kept with the generated report).
NOTES = [
    "Runs behind the committed CSVs (all `nice -n 5`, one at a time, beside a nice-19 campaign and "
    "another helper's jobs):",
    "",
    "- **the committed farms CSV** (commit 221369d: a dynamic-ng re-pricing that runs out keeps the round "
    "before it, tightened by the relaxation; an early final attempt whose exact pricing gave columns goes on "
    "at its T): `python -m reports.benchmarks.bench_makespan farms` (memetic start, 10 s) as two processes side "
    "by side (`--only F1M3 ... F3M5 --outdir A` and `--only F3M7 ... F6M7 --outdir B`, rows merged; load "
    "average 1.6-2.1): median gap 0.82 %, worst 4.25 % (F3M3), all 15 within 5 %, 3 proven (F1M7 in 2.7 s, "
    "F2M5 in 9.9 s, F4M3 in 0.9 s); F3M5 3.45, F6M3 3.00, F1M5 1.50; every certify within its 60 s (at most "
    "59.94 s wall, F1M5). A run of the same code just before, same protocol: median 0.82 %, worst 4.25 % "
    "(F3M3), F1M5 3.67, F3M5 3.00, F2M3 3.00, the proven three again. The four hardest farms (F1M5, F3M3, F3M5, "
    "F6M3) in three more rounds of the same protocol (the first round without the early attempt's going on): "
    "F1M5 3.00 / 4.04 / 1.50, F3M3 3.93 / 4.25 / 3.97, F3M5 3.59 / 3.18 / 3.46, F6M3 3.00 every time. The "
    "intermediate version with the re-pricing fallback alone (no tightening) lost F4M3's proof and gave F3M3 "
    "5.19, F1M5 5.05 % in one full run.",
    "- the run before (commit 79561f1: lower_bound computed once and before the solvers, wall_s "
    "timing certify only; the bound's code otherwise as below): `python -m reports.benchmarks.bench_makespan "
    "farms` (memetic start, 10 s) as two processes side by side (`--only F1M3 ... F3M5 --outdir A` and "
    "`--only F3M7 ... F6M7 --outdir B`, rows merged; load average 1.6-2.1): median gap 1.15 %, worst 5.19 % "
    "(F3M3), 14 of 15 within 5 %, 3 proven (F1M7 in 3.8 s, F2M5 in 17 s, F4M3 in 1.4 s); F3M5 4.44, F1M5 4.27; "
    "every certify within its 60 s (at most 59.1 s wall).",
    "- the run before (commit a0b0bc0): `python -m reports.benchmarks.bench_makespan farms`, "
    "two processes side by side as above (load average 1.7-2.2), with the completion table on its own memory "
    "and buckets, work rates "
    "learned from short runs, periodic proof attempts on the relaxation alone while the heuristic feeds the "
    "master, the final attempt early when the master stalls or tails off, and the bisection going on below a T "
    "it cannot settle: median gap 1.15 %, worst 4.27 % (F1M5), all 15 within 5 %, 3 proven (F1M7 in 4 s, F2M5 "
    "in 14 s, F4M3 in 1.3 s). A second run of the same code, same protocol: median 1.15 %, worst 4.59 % (F3M3), "
    "F1M5 4.57, F3M5 4.17, the other 12 farms as in the committed run. Intermediate versions (same protocol): "
    "all of it but the lower T and the labelling's retry: median 1.15, worst 6.62 (F3M3, MIP's bound), F1M5 "
    "5.54, F3M5 5.35.",
    "- **repeat runs of the same code two hours later** (commit a08235e, same protocol, load 1.6-2.2), not in the "
    "CSV: one full run median 1.15 %, worst 7.22 % (F6M3; 3.00 % in its seven other runs), F3M3 5.66, F3M5 "
    "5.30, F1M5 4.34, F4M5 1.13, F3M7 1.79 % ending 0.61 s past its 60 s; the other 9 as in the committed run. "
    "F3M3 over "
    "eight runs: 4.89-5.69 % (median 5.5 %), against 4.10 and 4.59 two hours before; F3M5 4.14-5.34 %. "
    "So the worst-gap target (5 %) was not met reliably then: F3M3's machine 1 cannot be priced exactly near "
    "T = 0.97 t(start) (it overflows at 1-2.5 x 10^5 labels), and at duals dumped there its relaxation stays "
    "5-9 % above the threshold even with 12 lines remembered and 2400 buckets. The debug log of the next "
    "session showed where the time went: that labelling was the last of up to 20 dynamic-ng re-pricings, and "
    "its overflow threw away the bound of the complete round before it (fixed in d8d0a19).",
    "- the run before (the previous session's final code, commit 5956e94): median 1.18 %, worst 6.70 % (F6M3, "
    "where the MIP's bound won), 11 of 15 within 5 %, 2 proven (F2M5, F4M3 in 8 s); above 5 %: F1M5 5.43, "
    "F3M3 6.13, F3M5 5.30, F6M3 6.70. Its intermediate versions: completion bound with a 0.3 share per exact "
    "call: median 1.15, worst 7.39 (F3M5); completion only for machines whose labelling overflowed, share 0.15: "
    "median 1.50, worst 6.23 (F6M3); plus the final attempt on 20 % and the faster completion kernel: median "
    "1.18, worst 6.23. Single farms moved by 1-3 points between runs (F1M5 3.7-7.2 %).",
    "- the run before (the last session's final code, commit f504533; memetic start): median 1.600 %, worst "
    "6.703 % (F6M3), 11 of 15 within 5 %, 1 proven (F2M5); F3M7 ended 0.5 s past its 60 s. Runs of that "
    "session's intermediate versions: first relaxation (q-routes, always first; its non-elementary walks as "
    "columns) F1M3 1.215, F1M5 7.097, F3M3 4.770, F3M5 4.509, F3M7 3.000, F4M3 optimal in 1.7 s, F2M7 1.180; "
    "the relaxation first unless the labelling was faster last time: F1M5 6.392, F1M7 2.800 (reverted).",
    "- the run before (routing start, 10 s; the pricing without the relaxation): "
    "`python -m reports.benchmarks.bench_makespan farms --start routing` after the pricing's "
    "work budgets became wall-clock (they were CPU seconds, so under load the 60 s deadline was overrun: "
    "F1M7 took 104.6 s wall in the run below); load average 1.0-2.1; every certify within its 60 s "
    "(max 59.7 s wall); median gap 3.716 %, worst 10.561 %, 2 proven (F1M7, F2M5).",
    "- the run before that fix (models code of commit a1ed603): median 3.063 %, worst 10.869 %, 2 proven "
    "(F2M5, F4M3), F1M7 0.003 % after 104.6 s wall: it had more time than its deadline on some farms. "
    "Details of that run:",
    "- `python -m reports.benchmarks.bench_makespan farms` with the models code of commit a1ed603 "
    "(identical to this branch's colgen/pricing/makespan_bounds/certify): routing 10 s start, then "
    "certify_plan 60 s wall (makespan bound on 80 %, the MIP on the rest); load average 4.1-5.5, so "
    "certify got a median 38.7 CPU s of its 60 s. The MIP alone at 60 s (bench_mip.md) has median gap 17 %.",
    "- tried and dropped (commit 0cd5222): the pricing join bounded by the labelling's work budget and a "
    "bisection that halves towards the bound after a T it cannot settle (instead of ending): on 14 of the "
    "farms (F6M7 not run) median 4.6 %, worst 10.6 %, F4M3 no longer proven (3.66 %); reverted.",
    "- `python -m reports.benchmarks.bench_makespan ladder --max-lines 16` (3 seeds; routing 2 s, then "
    "certify in the rest of 60 s), rerun with commit 221369d's models code, load average 0.6-0.8: "
    "every case proven, at most 0.33 s wall (the run before: at most 0.40 s). A run just before it, right "
    "after an edit of models/pricing.py, took 6.7 s on its first case: numba recompiling the pricing kernels.",
    "- fuel, 120 s per farm: main's fleet MIP as it was (MipParams(idle_row=False)) proved 14 of 15, "
    "F2M7 1.181 % gap (wall 108 s); the total-idle row alone (always on) F2M7 0.060 % but F2M3 lost its "
    "proof (0.004 %, the row slowed the search for plans) and F3M3 took 17 s instead of 1.2 s; the "
    "committed CSV is the two-step default (plain model on 25 % of the time, then the row, warm-started): "
    "`python -m reports.benchmarks.bench_makespan fuel`.",
]


def _start(inst: Any, method: str, seconds: float) -> tuple[Any, float]:
    """The start plan: ``method`` (routing or memetic, seed 0) for ``seconds`` wall; and its CPU seconds."""
    c0 = time.process_time()
    if method == "memetic":
        from heuristics.memetic import solve_memetic
        from heuristics.params import MemeticParams
        from instances.stopping import Deadline

        res = solve_memetic(inst, "time", MemeticParams(iterations=None), rng=0, deadline=Deadline(seconds))
    else:
        from models.routing import solve_routing

        res = solve_routing(inst, "time", time_limit=seconds)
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
    from instances.generator import generate_instance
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
            from models.mip import solve_mip

            t0, c0 = time.perf_counter(), time.process_time()
            sol = solve_mip(inst, "fuel", time_limit=limit)
            emit({"part": part, "name": name, "fields": f, "machines": m, "seed": seed, "lines": inst.n_lines,
                  "limit_s": limit, "status": sol.status.value, "value": sol.value, "bound": sol.bound,
                  "gap": sol.gap, "cpu_s": round(time.process_time() - c0, 2),
                  "wall_s": round(time.perf_counter() - t0, 2), "load1": round(os.getloadavg()[0], 2)})


def _pct(x: str) -> str:
    v = optional_float(x)
    return "" if v is None else f"{100 * v:.3f}"


def report(outdir: Path, md: Path) -> str:
    lines = ["# Certified makespan and fuel (models.certify + models.makespan_bounds, HiGHS, 1 thread)", "",
             "Generated by `python -m reports.benchmarks.bench_makespan --report` from the CSVs beside it. "
             "Farms: the 15 of `reports/benchmarks/bench_mip.py` (`generate_instance(fields=F, machines=M, "
             "seed=10F+M, sides=PUBLIC_SIDE)`). Deadlines are wall-clock on a 2-core machine shared with other "
             "jobs; `cpu_s` is what the process got and `load1` the load average at the end of the row. "
             "Certified gap = (best plan - best bound) / best plan; optimal = gap <= 1e-6.", "", *NOTES, ""]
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
                  "(targets: median <= 2 %, worst <= 5 %)",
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
