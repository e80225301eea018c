"""Benchmark of the makespan lower bounds (models.makespan_bounds): certified gaps, ladder, oracle.

Parts (each appends one CSV row per solve to ``reports/bench_makespan_bounds_PART.csv``):

* ``farms``: the 15 paper-size benchmark farms of :mod:`reports.bench_mip`
  (``generate_instance(fields=F, machines=M, seed=10F+M)``); the plan side is
  OR-Tools routing (``--routing`` s, default 10) then :func:`makespan_bound`
  with ``--limit`` CPU seconds (default 60). Certified gap = (best plan -
  bound) / best plan.
* ``ladder``: one-field tiny farms with N = 4, 6, ..., ``--max-lines`` lines
  and 3 machines, ``--seeds`` seeds; routing ``--routing`` s (default 2) then
  the bound with the rest of ``--limit`` (default 60): proven or not.
* ``oracle``: the 35 farms of ``instances/data/oracle/manifest.csv``; start
  = the stored optimum's plan where there is one, else routing; proven or not.

Time limits are CPU seconds of this process (``time.process_time``): the
machine is shared, so wall-clock limits would measure the load, not the method.
One thread throughout. ``--report`` writes ``reports/bench_makespan_bounds.md``.

Example::

    nice .venv/bin/python -m reports.bench_makespan_bounds farms
    nice .venv/bin/python -m reports.bench_makespan_bounds ladder --max-lines 16
    .venv/bin/python -m reports.bench_makespan_bounds --report
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
COLUMNS = ["part", "name", "fields", "machines", "seed", "lines", "limit_s", "start_method", "start_value", "value",
           "bound", "gap", "method", "proven", "combinatorial", "colgen_bound", "lp_feasible_at", "plan_source",
           "cpu_s", "start_cpu_s", "t_points", "iterations", "exact_rounds", "routes", "max_labels"]


class CpuDeadline:
    """A :class:`instances.stopping.Deadline` look-alike counting CPU seconds of this process."""

    def __init__(self, limit: float | None) -> None:
        self.time_limit = limit
        self.t0 = time.process_time()

    @property
    def at(self) -> float:
        return math.inf if self.time_limit is None else self.t0 + self.time_limit

    def elapsed(self) -> float:
        return time.process_time() - self.t0

    def remaining(self) -> float:
        return math.inf if self.time_limit is None else max(0.0, self.at - time.process_time())

    def timed_out(self) -> bool:
        return time.process_time() >= self.at

    @staticmethod
    def interrupted() -> bool:
        from instances.stopping import interrupt_requested

        return interrupt_requested()

    def expired(self) -> bool:
        return self.interrupted() or self.timed_out()

    def sub(self, share: float = 1.0, seconds: float | None = None) -> "CpuDeadline":
        limit = self.remaining() * share
        if seconds is not None:
            limit = min(limit, seconds)
        return CpuDeadline(None if math.isinf(limit) else limit)


def _row(part: str, name: str, f: int, m: int, seed: int, inst: Any, limit: float, start_method: str,
         start_value: float, res: Any, start_cpu: float) -> dict:
    st = res.stats
    cs = st.colgen_stats
    return {"part": part, "name": name, "fields": f, "machines": m, "seed": seed, "lines": inst.n_lines,
            "limit_s": limit, "start_method": start_method, "start_value": start_value, "value": res.value,
            "bound": res.bound, "gap": res.gap, "method": res.method, "proven": int(res.proven_optimal),
            "combinatorial": st.combinatorial, "colgen_bound": st.colgen, "lp_feasible_at": st.lp_feasible_at,
            "plan_source": st.plan_source, "cpu_s": round(st.cpu_s, 2), "start_cpu_s": round(start_cpu, 2),
            "t_points": cs.t_points if cs else 0, "iterations": cs.iterations if cs else 0,
            "exact_rounds": cs.exact_rounds if cs else 0, "routes": cs.routes if cs else 0,
            "max_labels": cs.max_labels if cs else 0}


def _routing_start(inst: Any, seconds: float) -> tuple[Any, float]:
    from models.routing import solve_routing

    c0 = time.process_time()
    sol = solve_routing(inst, "time", time_limit=seconds)
    return sol, time.process_time() - c0


def run_part(part: str, out: Path, limit: float, routing: float, seeds: int, max_lines: int,
             only: set[str] | None = None) -> None:
    from instances.evaluate import evaluate
    from instances.generator import generate_instance
    from models.makespan_bounds import makespan_bound
    from reports.bench_mip import farms

    new = not out.exists()
    with out.open("a", newline="") as fh:
        w = csv.DictWriter(fh, COLUMNS)
        if new:
            w.writeheader()

        def emit(row: dict) -> None:
            w.writerow(row)
            fh.flush()
            print(f"{row['name']}: L={row['lines']} M={row['machines']} start {row['start_value']:.2f} "
                  f"value {row['value']:.2f} bound {row['bound']:.2f} gap {100 * row['gap']:.3f} % "
                  f"({row['method']}, proven={row['proven']}) cpu {row['cpu_s']} s", flush=True)

        if part == "fuel":
            pass
        elif part == "farms":
            for f, m, seed, inst in farms():
                name = f"F{f}M{m}"
                if only and name not in only:
                    continue
                start, scpu = _routing_start(inst, routing)
                res = makespan_bound(inst, CpuDeadline(limit), start)
                emit(_row(part, name, f, m, seed, inst, limit, f"routing{routing:g}", start.values["time"], res, scpu))
        elif part == "ladder":
            for n in range(4, max_lines + 1, 2):
                for s in range(seeds):
                    inst = generate_instance(lines=n, machines=3, seed=s)
                    start, scpu = _routing_start(inst, routing)
                    res = makespan_bound(inst, CpuDeadline(max(0.0, limit - scpu)), start)
                    emit(_row(part, f"N{n}s{s}", 1, 3, s, inst, limit, f"routing{routing:g}",
                              start.values["time"], res, scpu))
        elif part == "oracle":
            from instances.io import load_instance

            root = HERE.parent / "instances" / "data" / "oracle"
            with (root / "manifest.csv").open() as mf:
                rows = list(csv.DictReader(mf))
            by_farm: dict[str, dict] = {}
            for r in rows:
                by_farm.setdefault(r["farm"], {"file": r["file"]})[r["objective"]] = r
            for farm, info in by_farm.items():
                if only and farm not in only:
                    continue
                inst = load_instance(root / info["file"])
                start, scpu = _routing_start(inst, routing)
                res = makespan_bound(inst, CpuDeadline(max(0.0, limit - scpu)), start)
                row = _row(part, farm, -1, inst.n_machines, -1, inst, limit, f"routing{routing:g}",
                           evaluate(inst, start).makespan, res, scpu)
                known = info.get("time")
                row["start_method"] += f" (manifest optimum {float(known['optimum']):.6f})" if known else " (no optimum)"
                emit(row)
        elif part == "fuel":
            fuel_part(w, fh, limit, only)
        else:
            raise SystemExit(f"unknown part {part}")


FUEL_COLUMNS = ["part", "name", "fields", "machines", "seed", "lines", "limit_s", "idle_lb", "idle_lb_status",
                "status", "value", "bound", "gap", "cpu_s", "wall_s", "baseline_bound"]


def fuel_part(_w: Any, _fh: Any, limit: float, only: set[str] | None) -> None:
    """Fuel with the endpoint fleet MIP plus the total-idle row: the one-route distance optimum (or its
    proven bound) bounds the idle metres of any plan under the triangle inequality (merging routes never
    adds idle metres), so sum_k c.z^k >= that value is valid; ``limit`` is the wall-clock budget of
    distance + fuel together (HiGHS limits are wall-clock)."""
    from instances.evaluate import evaluate
    from instances.solution import Solution
    from models.mip import solve_mip
    from models.mip_fleet import solve_fleet
    from reports.bench_mip import farms

    out = HERE / "bench_makespan_bounds_fuel.csv"
    base = {(int(r["fields"]), int(r["machines"])): float(r["bound"]) for r in _read(HERE / "bench_mip_fuel.csv")}
    new = not out.exists()
    with out.open("a", newline="") as fh:
        w = csv.DictWriter(fh, FUEL_COLUMNS)
        if new:
            w.writeheader()
        for f, m, seed, inst in farms():
            name = f"F{f}M{m}"
            if only and name not in only:
                continue
            t0, c0 = time.perf_counter(), time.process_time()
            dist = solve_mip(inst, "distance", time_limit=0.5 * limit)
            idle_lb = float(dist.extra["bound"]) if dist.extra.get("bound") is not None else 0.0
            # a fuel start: the one distance route on the machine it costs least on
            route = [r for r in dist.routes if r]
            start = None
            if route:
                best = None
                for k in range(inst.n_machines):
                    plan = [()] * inst.n_machines
                    plan[k] = route[0]
                    v = evaluate(inst, Solution(tuple(plan))).fuel_total
                    if best is None or v < best[0]:
                        best = (v, [list(r) for r in plan])
                start = best[1]
            left = limit - (time.perf_counter() - t0)
            res = solve_fleet(inst, "fuel", deadline=time.perf_counter() + max(0.0, left), start=start,
                              total_idle_lb=idle_lb * (1 - 1e-9))
            value = evaluate(inst, Solution(tuple(tuple(r) for r in res.routes))).fuel_total
            bound = min(res.bound, value)
            gap = (value - bound) / value if value > 0 else 0.0
            row = {"part": "fuel", "name": name, "fields": f, "machines": m, "seed": seed, "lines": inst.n_lines,
                   "limit_s": limit, "idle_lb": idle_lb, "idle_lb_status": dist.extra["status"],
                   "status": "optimal" if gap <= 1e-6 else res.status, "value": value, "bound": bound, "gap": gap,
                   "cpu_s": round(time.process_time() - c0, 2), "wall_s": round(time.perf_counter() - t0, 2),
                   "baseline_bound": base.get((f, m))}
            w.writerow(row)
            fh.flush()
            print(f"{name}: fuel {value:.6f} bound {bound:.6f} gap {100 * gap:.4f} % {row['status']} "
                  f"cpu {row['cpu_s']} s wall {row['wall_s']} s", flush=True)


def _read(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with path.open() as fh:
        return list(csv.DictReader(fh))


def report(md: Path) -> str:
    lines = ["# Makespan bounds benchmark (models.makespan_bounds)", "",
             "Generated by `python -m reports.bench_makespan_bounds --report` from the CSVs beside it. "
             "Limits are CPU seconds of the process, one thread; the machine (2 cores) was shared with "
             "other jobs, so wall-clock times were longer. Certified gap = (best plan - bound) / best plan; "
             "`proven` = gap <= 1e-6.", ""]
    rows = _read(HERE / "bench_makespan_bounds_farms.csv")
    if rows:
        gaps = [float(r["gap"]) for r in rows]
        lines += ["## Paper-size farms (15)", "",
                  f"- certified gap: median {100 * statistics.median(gaps):.2f} %, worst {100 * max(gaps):.2f} %, "
                  f"proven {sum(int(r['proven']) for r in rows)} of {len(rows)}",
                  f"- CPU s: median {statistics.median(float(r['cpu_s']) for r in rows):.1f}, "
                  f"worst {max(float(r['cpu_s']) for r in rows):.1f} (plus the routing start)", "",
                  "| farm | L | start | best plan | bound | gap % | from | plan | combinatorial | CPU s |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            lines.append(f"| {r['name']} | {r['lines']} | {float(r['start_value']):.2f} | {float(r['value']):.2f} | "
                         f"{float(r['bound']):.2f} | {100 * float(r['gap']):.2f} | {r['method']} | "
                         f"{r['plan_source']} | {float(r['combinatorial']):.2f} | {r['cpu_s']} |")
        lines.append("")
    rows = _read(HERE / "bench_makespan_bounds_ladder.csv")
    if rows:
        by_n: dict[int, list[dict]] = {}
        for r in rows:
            by_n.setdefault(int(r["lines"]), []).append(r)
        lines += ["## Ladder (one field, 3 machines)", "", "| lines | proven / seeds | median CPU s | worst CPU s | worst gap % |",
                  "|---|---|---|---|---|"]
        best = 0
        for n in sorted(by_n):
            rs = by_n[n]
            ok = sum(int(r["proven"]) for r in rs)
            cpu = [float(r["cpu_s"]) + float(r["start_cpu_s"]) for r in rs]
            if ok == len(rs) and best == n - 2 or (ok == len(rs) and best == 0 and n == 4):
                best = n
            lines.append(f"| {n} | {ok} / {len(rs)} | {statistics.median(cpu):.1f} | {max(cpu):.1f} | "
                         f"{100 * max(float(r['gap']) for r in rs):.4f} |")
        lines += ["", f"Proven on every seed for every N up to **{best}** lines.", ""]
    rows = _read(HERE / "bench_makespan_bounds_oracle.csv")
    if rows:
        ok = sum(int(r["proven"]) for r in rows)
        lines += ["## Oracle farms (35)", "", f"- proven: {ok} of {len(rows)}", "",
                  "| farm | L | M | start | value | bound | gap % | proven | CPU s |", "|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            lines.append(f"| {r['name']} | {r['lines']} | {r['machines']} | {r['start_method']} | "
                         f"{float(r['value']):.4f} | {float(r['bound']):.4f} | {100 * float(r['gap']):.4f} | "
                         f"{r['proven']} | {r['cpu_s']} |")
        lines.append("")
    rows = _read(HERE / "bench_makespan_bounds_fuel.csv")
    if rows:
        ok = sum(r["status"] == "optimal" for r in rows)
        lines += ["## Fuel with the total-idle row (15 farms)", "",
                  f"- proven: {ok} of {len(rows)}; wall s median "
                  f"{statistics.median(float(r['wall_s']) for r in rows):.1f}, worst "
                  f"{max(float(r['wall_s']) for r in rows):.1f} (limit {rows[0]['limit_s']} s, distance MIP included)",
                  "", "| farm | L | M | status | value | bound | gap % | old bound | CPU s | wall s |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            lines.append(f"| {r['name']} | {r['lines']} | {r['machines']} | {r['status']} | {float(r['value']):.4f} | "
                         f"{float(r['bound']):.4f} | {100 * float(r['gap']):.4f} | {r['baseline_bound']} | "
                         f"{r['cpu_s']} | {r['wall_s']} |")
        lines.append("")
    text = "\n".join(lines)
    md.write_text(text)
    return text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("part", nargs="?", choices=["farms", "ladder", "oracle", "fuel"])
    p.add_argument("--out", type=Path, default=None)
    p.add_argument("--limit", type=float, default=60.0, help="CPU seconds per instance")
    p.add_argument("--routing", type=float, default=None, help="seconds of OR-Tools routing for the start")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--max-lines", type=int, default=16)
    p.add_argument("--only", default=None, help="comma-separated names (F1M3, small-f1-l6-m2-s100, ...)")
    p.add_argument("--report", action="store_true")
    a = p.parse_args(argv)
    if a.report:
        print(report(HERE / "bench_makespan_bounds.md"))
        return 0
    if a.part is None:
        p.error("give a part or --report")
    routing = a.routing if a.routing is not None else (10.0 if a.part == "farms" else 2.0)
    if a.part == "fuel":
        fuel_part(None, None, a.limit if a.limit != 60.0 else 120.0, set(a.only.split(",")) if a.only else None)
        return 0
    out = a.out or HERE / f"bench_makespan_bounds_{a.part}.csv"
    t0 = time.perf_counter()
    run_part(a.part, out, a.limit, routing, a.seeds, a.max_lines, set(a.only.split(",")) if a.only else None)
    print(f"done in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
