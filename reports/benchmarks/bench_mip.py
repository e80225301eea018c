"""Benchmark of the exact MIP (models.mip) on generated paper-size farms.

Parts (run separately, each appends one CSV row per solve to ``--out``):

* ``distance``: every (fields, machines) farm, ``--limit`` s each (default 60);
* ``fuel``: the same farms, default 300 s each;
* ``time``: the same farms, default 60 s each (final gap);
* ``ladder``: tiny one-field farms with N lines and 3 machines, makespan,
  60 s each, N = 4, 6, 8, ... for ``--seeds`` seeds: the largest N proven.

Then ``--report`` turns the CSVs into ``reports/bench_mip.md`` (medians and
worst cases). Farms: ``generate_instance(fields=F, machines=M, seed=10 F + M)``.

Example::

    nice .venv/bin/python -m reports.benchmarks.bench_mip distance --out reports/bench_mip_distance.csv
    .venv/bin/python -m reports.benchmarks.bench_mip --report
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import sys
import time
from pathlib import Path

from instances.generator import PUBLIC_SIDE, generate_instance
from reports import REPORTS_DIR
from reports.campaign.tables import optional_float, read_text_rows

FIELDS = (1, 2, 3, 4, 6)
MACHINES = (3, 5, 7)
DEFAULT_LIMIT = {"distance": 60.0, "fuel": 300.0, "time": 60.0, "ladder": 60.0}
COLUMNS = ["part", "fields", "machines", "seed", "lines", "objective", "limit_s", "status", "value",
           "bound", "gap", "runtime_s", "cut_rounds", "model"]
HERE = REPORTS_DIR
#: What was run for the committed CSVs (kept with the generated report).
NOTES = [
    "**Superseded for makespan and fuel**: the same 15 farms and the ladder with the column-generation "
    "makespan bound (`models.makespan_bounds`) and the two-step fuel model are in "
    "[`bench_makespan.md`](bench_makespan.md) (makespan from the memetic plan: median certified gap 0.82 %, "
    "worst 4.25 % (F3M3), all 15 within 5 % in two full runs and F3M3 3.9-4.3 % in five, 3 of 15 proven; "
    "ladder proven to 16 lines; fuel 15 of 15 proven in 120 s). The MIP-alone rows below are kept as the "
    "baseline.",
    "Runs behind the committed CSVs (all `nice`, one thread, mip_gap 1e-6, subtour='auto', default "
    "limits: distance 60 s, fuel 300 s, time 60 s, ladder 60 s). On these farms d is symmetric and "
    "metric, so 'auto' runs the endpoint models: models/mip_tour.py for distance, "
    "models/mip_fleet.py for fuel and time:",
    "",
    "- `python -m reports.benchmarks.bench_mip distance` at commit a65aee4: distance now runs the symmetric "
    "endpoint tour model (models/mip_tour.py), load average 2.3-2.6 on the 2 cores (other "
    "helpers' jobs). The directed model it replaced (commit 81e3adb) proved 6 of 15 farms under "
    "load 13-15, and 9 of 15 (median 32.4 s, worst 59.9 s) when rerun at load 2.5-3.5;",
    "- `python -m reports.benchmarks.bench_mip fuel --subtour tour`, `time --subtour tour` and `ladder --subtour "
    "tour --seeds 3 --max-lines 14` at commit 96d5d11 (the code path that 'auto' takes from commit "
    "fa64cc3 on), run concurrently (three solves at once beside other helpers' jobs, load average "
    "3-7 on the 2 cores). The directed model they replace (commits 600fac5 / b8062bd, load 13-15) "
    "proved fuel on 7 of 15 farms in 300 s; makespan 0 of 15 in 60 s with median final gap 74.7 % "
    "(10.9-19.9 % with 3 machines, 69-83 % with 5-7); ladder: 9 of 15 solves proven for N = 4..12, "
    "largest N proven on every seed 6. The new ladder is not monotone: N = 8 seed 1 ran out of "
    "time (59.6 s, gap 8.2 %) although solve_fleet without the greedy MIP start proved it in 15.9 s "
    "in a separate trial, so 'largest N proven on every seed' (10) overstates the reliable size.",
]


def farms(fields=FIELDS, machines=MACHINES):
    for f in fields:
        for m in machines:
            seed = 10 * f + m
            yield f, m, seed, generate_instance(fields=f, machines=m, seed=seed, sides=PUBLIC_SIDE)


def _row(part, f, m, seed, inst, objective, limit, sol) -> dict:
    return {"part": part, "fields": f, "machines": m, "seed": seed, "lines": inst.n_lines,
            "objective": objective, "limit_s": limit, "status": sol.status.value,
            "value": sol.value, "bound": sol.bound, "gap": sol.gap,
            "runtime_s": round(sol.runtime_s, 3), "cut_rounds": sol.stats.cut_rounds, "model": sol.stats.note}


def run_part(part: str, out: Path, limit: float, seeds: int, max_lines: int, subtour: str = "auto") -> None:
    from models.mip import MipParams, solve_mip

    out.parent.mkdir(parents=True, exist_ok=True)  # a new --out/--outdir directory
    new = not out.exists()
    with out.open("a", newline="") as fh:
        w = csv.DictWriter(fh, COLUMNS)
        if new:
            w.writeheader()
        if part == "ladder":
            for n in range(4, max_lines + 1, 2):
                proven = 0
                for s in range(seeds):
                    inst = generate_instance(lines=n, machines=3, seed=s)
                    sol = solve_mip(inst, "time", MipParams(subtour=subtour), time_limit=limit)
                    row = _row(part, 1, 3, s, inst, "time", limit, sol)
                    w.writerow(row)
                    fh.flush()
                    proven += row["status"] == "optimal"
                    print(f"ladder N={n} seed={s}: {row['status']} gap={row['gap']} {row['runtime_s']} s",
                          flush=True)
                if proven == 0:
                    break  # no seed proven at this size: larger sizes will not be either
            return
        objective = part
        for i, (f, m, seed, inst) in enumerate(farms(), start=1):
            sol = solve_mip(inst, objective, MipParams(subtour=subtour), time_limit=limit)
            row = _row(part, f, m, seed, inst, objective, limit, sol)
            w.writerow(row)
            fh.flush()
            print(f"[{i}/15] {part} F={f} M={m} L={inst.n_lines}: {row['status']} "
                  f"gap={row['gap']} {row['runtime_s']} s", flush=True)


def report(outdir: Path, md: Path) -> str:
    lines = ["# MIP benchmark (models.mip, HiGHS, 1 thread)", "",
             "Generated by `python -m reports.benchmarks.bench_mip --report` from the CSVs beside it. Farms: "
             "`generate_instance(fields=F, machines=M, seed=10F+M)`, one per (F, M) cell. Times were "
             "measured on a 2-core machine shared with several other jobs (the load of each run is in the "
             "notes below; each solve got a fraction of one core), so they are pessimistic. A solve may exceed its "
             "limit by a few seconds (HiGHS overshoot on big models; the CSV's runtime_s is the "
             "whole call).", "", *NOTES, ""]
    for part in ("distance", "fuel", "time"):
        rows = read_text_rows(outdir / f"bench_mip_{part}.csv")
        if not rows:
            lines += [f"## {part}", "", "(not run)", ""]
            continue
        lim = rows[0]["limit_s"]
        opt = [r for r in rows if r["status"] == "optimal"]
        rt = [float(r["runtime_s"]) for r in rows]
        gaps = [optional_float(r["gap"]) for r in rows]
        gaps = [g for g in gaps if g is not None]
        lines += [f"## {part} (limit {lim} s per farm)", "",
                  f"- proven optimal: {len(opt)} of {len(rows)} ({100 * len(opt) / len(rows):.0f} %)",
                  f"- runtime: median {statistics.median(rt):.1f} s, worst {max(rt):.1f} s",
                  f"- final gap: median {100 * statistics.median(gaps):.3f} %, worst {100 * max(gaps):.3f} %"
                  if gaps else "- final gap: n/a", "",
                  "| F | M | lines | status | value | bound | gap % | s | cut rounds |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            g = optional_float(r["gap"])
            b = optional_float(r["bound"])
            lines.append(f"| {r['fields']} | {r['machines']} | {r['lines']} | {r['status']} | "
                         f"{float(r['value']):.4f} | {'' if b is None else f'{b:.4f}'} | "
                         f"{'' if g is None else f'{100 * g:.3f}'} | {float(r['runtime_s']):.1f} | "
                         f"{r['cut_rounds']} |")
        lines.append("")
    rows = read_text_rows(outdir / "bench_mip_ladder.csv")
    lines += ["## makespan ladder (one-field tiny farms, 3 machines, 60 s each)", ""]
    if rows:
        by_n: dict[int, list[dict]] = {}
        for r in rows:
            by_n.setdefault(int(r["lines"]), []).append(r)
        lines += ["| lines | proven / seeds | median s | worst s | worst gap % |", "|---|---|---|---|---|"]
        best = 0
        for n in sorted(by_n):
            rs = by_n[n]
            ok = sum(r["status"] == "optimal" for r in rs)
            if ok == len(rs):
                best = n
            rt = [float(r["runtime_s"]) for r in rs]
            gaps = [optional_float(r["gap"]) for r in rs]
            wg = max((g for g in gaps if g is not None), default=None)
            lines.append(f"| {n} | {ok} / {len(rs)} | {statistics.median(rt):.1f} | {max(rt):.1f} | "
                         f"{'' if wg is None else f'{100 * wg:.2f}'} |")
        lines += ["", f"Largest line count proven optimal on every seed within 60 s: **{best}**.", ""]
    else:
        lines += ["(not run)", ""]
    lines += ["## Against the targets", ""]
    for part, target in (("distance", "proven optimal on every farm within 60 s"),
                         ("fuel", "proven optimal within 300 s on at least 80 % of the farms")):
        rows = read_text_rows(outdir / f"bench_mip_{part}.csv")
        if rows:
            ok = sum(r["status"] == "optimal" for r in rows)
            lines.append(f"- {part}: target {target}; measured {ok} of {len(rows)} farms run "
                         f"({100 * ok / len(rows):.0f} %).")
    lines += ["- makespan: target 12+ lines proven within 60 s with 3 machines; see the ladder above.", ""]
    text = "\n".join(lines)
    md.write_text(text)
    return text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("part", nargs="?", choices=["distance", "fuel", "time", "ladder"])
    p.add_argument("--out", type=Path, default=None, help="CSV to append to (default reports/bench_mip_PART.csv)")
    p.add_argument("--limit", type=float, default=None, help="seconds per solve")
    p.add_argument("--seeds", type=int, default=3, help="ladder: seeds per line count")
    p.add_argument("--max-lines", type=int, default=20, help="ladder: largest line count tried")
    p.add_argument("--subtour", default="auto", help="solve_mip's subtour mode (auto, cuts, flow, tour)")
    p.add_argument("--report", action="store_true", help="write reports/bench_mip.md from the CSVs")
    a = p.parse_args(argv)
    if a.report:
        print(report(HERE, HERE / "bench_mip.md"))
        return 0
    if a.part is None:
        p.error("give a part or --report")
    out = a.out or HERE / f"bench_mip_{a.part}.csv"
    t0 = time.perf_counter()
    run_part(a.part, out, a.limit or DEFAULT_LIMIT[a.part], a.seeds, a.max_lines, a.subtour)
    print(f"done in {time.perf_counter() - t0:.0f} s (pid {os.getpid()})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
