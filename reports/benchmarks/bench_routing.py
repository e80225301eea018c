"""Benchmark: the OR-Tools routing model at 1 s and 10 s against OGA and the MIP bound.

On paper-size farms (one ``generate_instance(fields=f, machines=m, seed=S)``
per (fields, machines) cell, the paper's grid f in {1, 2, 3, 4, 6}, m in
{3, 5, 7}), for each objective it runs

* ``routing`` with time limits 1 s and 10 s (no warm start; the defaults of
  :func:`models.routing.solve_routing`);
* ``routing-1s+oga``: routing for 1 s warm-started from OGA's plan;
* OGA in the paper's configuration (population 200, 200 generations, seed 0);
* the MIP (HiGHS, 1 thread) for ``--mip-limit`` seconds, warm-started from the
  best routing plan, only for its lower bound (``extra["bound"]``).

Every value is re-scored by :func:`instances.evaluate.evaluate`. Rows go to
``reports/bench_routing.csv`` as they finish (``--resume`` skips rows already
there); ``reports/bench_routing.md`` is generated from the CSV::

    .venv/bin/python -m reports.benchmarks.bench_routing            # full grid (~30 min)
    .venv/bin/python -m reports.benchmarks.bench_routing --md-only  # regenerate the markdown

Runtimes are wall-clock on a shared 2-core machine with other jobs running, so
they are pessimistic; routing runs until its limit by design.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from instances.generate.generator import PUBLIC_SIDE, generate_instance
from instances.objectives import OBJECTIVES
from reports import REPORTS_DIR
from reports.campaign.tables import append_row, read_typed_rows

HERE = REPORTS_DIR
CSV_PATH = HERE / "bench_routing.csv"
MD_PATH = HERE / "bench_routing.md"
FIELDS = ["farm", "fields", "machines", "lines", "objective", "method", "time_limit", "value",
          "runtime_s", "status", "bound", "warm_start_accepted", "distance", "time", "fuel"]


def _key(row: dict) -> tuple:
    return (row["farm"], row["objective"], row["method"])


def read_rows(path: Path = CSV_PATH) -> list[dict]:
    """The CSV rows with numbers parsed (empty cells -> None)."""
    return read_typed_rows(path, ints=("fields", "machines", "lines"),
                           floats=("time_limit", "value", "runtime_s", "bound", "distance", "time", "fuel"))


def _append(path: Path, row: dict) -> None:
    append_row(path, row, FIELDS)


def run(fields: list[int], machines: list[int], seed: int, objectives: list[str],
        limits: list[float], mip_limit: float, path: Path, resume: bool,
        warm_limits: list[float] = ()) -> None:
    """Run the grid, appending one CSV row per (farm, objective, method)."""
    import edvrp
    from heuristics.params import OGAParams

    done = {_key(r) for r in read_rows(path)} if resume else set()
    if not resume and path.exists():
        path.unlink()
    cells = [(f, m) for f in fields for m in machines]
    total = len(cells) * len(objectives)
    step = 0
    t_start = time.perf_counter()
    for f, m in cells:
        inst = generate_instance(fields=f, machines=m, seed=seed, sides=PUBLIC_SIDE)
        base = {"farm": inst.name, "fields": f, "machines": m, "lines": inst.n_lines}
        for obj in objectives:
            step += 1
            el = time.perf_counter() - t_start
            print(f"[{step}/{total}] {inst.name} ({inst.n_lines} lines) {obj}  elapsed {el:.0f} s",
                  file=sys.stderr, flush=True)
            best = None
            for tl in limits:
                method = f"routing-{tl:g}s"
                if (inst.name, obj, method) in done:
                    continue
                sol = edvrp.solve(inst, obj, "routing", time_limit=tl)
                if best is None or sol.value < best.value:
                    best = sol
                _append(path, {**base, "objective": obj, "method": method, "time_limit": tl,
                               "value": sol.value, "runtime_s": sol.runtime_s,
                               "status": sol.status.value, **sol.values})
            oga = None
            if (inst.name, obj, "oga") not in done:
                oga = edvrp.solve(inst, obj, "oga", params=OGAParams(), seed=0)
                _append(path, {**base, "objective": obj, "method": "oga", "value": oga.value,
                               "runtime_s": oga.runtime_s, "status": oga.status.value, **oga.values})
            for tl in warm_limits:
                method = f"routing-{tl:g}s+oga"
                if (inst.name, obj, method) in done:
                    continue
                if oga is None:  # seeded: the same plan as the row already in the CSV
                    oga = edvrp.solve(inst, obj, "oga", params=OGAParams(), seed=0)
                sol = edvrp.solve(inst, obj, "routing", time_limit=tl, warm_start=oga.solution)
                _append(path, {**base, "objective": obj, "method": method, "time_limit": tl,
                               "value": sol.value, "runtime_s": sol.runtime_s,
                               "status": sol.status.value,
                               "warm_start_accepted": sol.warm_start_accepted, **sol.values})
            if mip_limit > 0 and (inst.name, obj, "mip") not in done:
                sol = edvrp.solve(inst, obj, "mip", time_limit=mip_limit, warm_start=best.solution)
                _append(path, {**base, "objective": obj, "method": "mip", "time_limit": mip_limit,
                               "value": sol.value, "runtime_s": sol.runtime_s,
                               "status": sol.status.value, "bound": sol.bound,
                               "warm_start_accepted": sol.warm_start_accepted, **sol.values})


def _mean(xs: list[float]) -> float | None:
    return statistics.fmean(xs) if xs else None


def _median(xs: list[float]) -> float | None:
    return statistics.median(xs) if xs else None


def summarise(rows: list[dict]) -> str:
    """The markdown report of the CSV rows."""
    from reports.campaign.tables import markdown_table

    by = {(r["farm"], r["objective"], r["method"]): r for r in rows}
    farms = sorted({(r["fields"], r["machines"], r["farm"], r["lines"]) for r in rows})
    routing = sorted({r["method"] for r in rows if r["method"].startswith("routing")},
                     key=lambda s: ("+" in s, float(s.split("-")[1].split("s")[0])))
    out = []
    summary = []
    for obj in OBJECTIVES:
        oga = {f: by.get((f[2], obj, "oga")) for f in farms}
        mip = {f: by.get((f[2], obj, "mip")) for f in farms}
        for meth in routing + ["oga"]:
            vals = [(f, by[(f[2], obj, meth)]) for f in farms if (f[2], obj, meth) in by]
            if not vals:
                continue
            r_oga = [r["value"] / oga[f]["value"] for f, r in vals if oga[f]]
            r_bnd = [r["value"] / mip[f]["bound"] for f, r in vals
                     if mip[f] and mip[f]["bound"] and mip[f]["bound"] > 0]
            wins = sum(1 for f, r in vals if oga[f] and r["value"] < oga[f]["value"] * (1 - 1e-9))
            ties = sum(1 for f, r in vals if oga[f] and abs(r["value"] - oga[f]["value"]) <= 1e-9 * oga[f]["value"])
            summary.append({
                "objective": obj, "method": meth, "farms": len(vals),
                "ratio_oga": _mean(r_oga), "best_oga": min(r_oga) if r_oga else None,
                "worst_oga": max(r_oga) if r_oga else None,
                "wins": f"{wins}/{ties}/{len(r_oga) - wins - ties}" if meth != "oga" else "",
                "ratio_bound": _mean(r_bnd), "n_bound": len(r_bnd),
                "median_rt": _median([r["runtime_s"] for _, r in vals]),
                "mean_rt": _mean([r["runtime_s"] for _, r in vals]),
            })
    out.append(markdown_table(summary, [
        "objective", "method", ("farms", "farms"),
        ("ratio_oga", "mean value / OGA"), ("best_oga", "min ratio"), ("worst_oga", "max ratio"),
        ("wins", "better/equal/worse than OGA"),
        ("ratio_bound", "mean value / MIP bound"), ("n_bound", "farms with a bound"),
        ("median_rt", "median runtime s"), ("mean_rt", "mean runtime s")],
        floatfmt={"ratio_oga": ".4f", "best_oga": ".4f", "worst_oga": ".4f", "ratio_bound": ".3f",
                  "median_rt": ".2f", "mean_rt": ".2f"}))
    detail = []
    for f in farms:
        for obj in OBJECTIVES:
            d = {"farm": f[2], "lines": f[3], "machines": f[1], "objective": obj}
            for meth in routing + ["oga"]:
                r = by.get((f[2], obj, meth))
                d[meth] = r["value"] if r else None
            m = by.get((f[2], obj, "mip"))
            d["mip_value"] = m["value"] if m else None
            d["mip_bound"] = m["bound"] if m else None
            d["mip_status"] = m["status"] if m else None
            detail.append(d)
    cols = ["farm", "lines", "machines", "objective"] + routing + ["oga", ("mip_value", "MIP plan"),
                                                                  ("mip_bound", "MIP bound"),
                                                                  ("mip_status", "MIP status")]
    fmt = {c: ".2f" for c in routing + ["oga", "mip_value", "mip_bound"]}
    return "\n".join(out), markdown_table(detail, cols, floatfmt=fmt, missing="-")


def grid_command(rows: list[dict]) -> tuple[str, str, str]:
    """The command that reproduces the CSV's grid, its MIP limit and farm seed(s)."""
    fields = ",".join(str(x) for x in sorted({r["fields"] for r in rows}))
    machines = ",".join(str(x) for x in sorted({r["machines"] for r in rows}))
    objs = [o for o in OBJECTIVES if any(r["objective"] == o for r in rows)]
    limits = sorted({r["time_limit"] for r in rows
                     if r["method"].startswith("routing") and "+" not in r["method"]})
    warm = sorted({r["time_limit"] for r in rows if r["method"].endswith("+oga")})
    mips = sorted({r["time_limit"] for r in rows if r["method"] == "mip"})
    seeds = sorted({r["farm"].rsplit("-s", 1)[1] for r in rows})
    mip = f"{mips[0]:g}" if len(mips) == 1 else (",".join(f"{x:g}" for x in mips) or "0")
    cmd = (f".venv/bin/python -m reports.benchmarks.bench_routing --fields {fields} --machines {machines} "
           f"--seed {seeds[0] if seeds else 0} --objectives {','.join(objs)} "
           f"--limits {','.join(f'{x:g}' for x in limits)} "
           f"--warm-limits '{','.join(f'{x:g}' for x in warm)}' --mip-limit {mip}")
    return cmd, mip, ",".join(seeds)


def write_markdown(rows: list[dict], path: Path) -> None:
    """Write the report generated from ``rows``."""
    summary, detail = summarise(rows)
    command, mip_limit, seed = grid_command(rows)
    limits = " and ".join(sorted({f"{r['time_limit']:g} s" for r in rows
                                  if r["method"].startswith("routing") and "+" not in r["method"]},
                                 key=lambda t: float(t[:-2])))
    warm = sorted({r["time_limit"] for r in rows if r["method"].endswith("+oga")})
    n_farms = len({r["farm"] for r in rows})
    warm_text = (f"`routing-Xs+oga`: routing for X = {', '.join(f'{x:g}' for x in warm)} s warm-started "
                 "from that OGA plan (`ReadAssignmentFromRoutes`);\n") if warm else ""
    mip_text = ("no MIP." if mip_limit == "0" else
                f"the MIP (HiGHS, 1 thread, {mip_limit} s, warm-started from the best routing plan) "
                "for its lower\nbound only.")
    text = f"""# Routing benchmark: OR-Tools routing vs OGA and the MIP bound

Generated by `reports/bench_routing.py` from `reports/bench_routing.csv` ({len(rows)} rows,
{n_farms} farms). Reproduce with `{command}`
(then `--md-only` regenerates this file from the CSV).

Farms: one `generate_instance(fields=f, machines=m, seed={seed})` per cell of the grid above
(the paper's grid is f in 1, 2, 3, 4, 6 and m in 3, 5, 7; about 40 nodes each). Per farm and
objective: `solve_routing` with time limits {limits} (no warm start: PATH_CHEAPEST_ARC for
distance and fuel, the split nearest-neighbour start for time, then guided local search with
the default lambda per objective); OGA in the paper configuration (200 x 200, seed 0);
{warm_text}{mip_text} Every value is re-scored by `instances.evaluate`.

Ratios are value / reference (below 1: better than OGA; value / bound >= 1 is an upper
bound on the optimality gap). "better/equal/worse" counts farms against OGA. Runtimes are
wall-clock seconds on a shared 2-core machine with other jobs running (pessimistic); routing
runs until its limit by design (the limit includes the model build).

## Summary

{summary}
## Per farm

{detail}"""
    path.write_text(text)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fields", default="1,2,3,4,6")
    p.add_argument("--machines", default="3,5,7")
    p.add_argument("--seed", type=int, default=0, help="farm seed for every cell")
    p.add_argument("--objectives", default=",".join(OBJECTIVES))
    p.add_argument("--limits", default="1,10", help="routing time limits in s")
    p.add_argument("--warm-limits", default="1",
                   help="routing time limits warm-started from OGA's plan ('' for none)")
    p.add_argument("--mip-limit", type=float, default=20.0, help="MIP seconds (0: no MIP)")
    p.add_argument("--csv", default=str(CSV_PATH))
    p.add_argument("--md", default=str(MD_PATH))
    p.add_argument("--resume", action="store_true", help="keep rows already in the CSV")
    p.add_argument("--md-only", action="store_true", help="only regenerate the markdown")
    a = p.parse_args(argv)
    csv_path, md_path = Path(a.csv), Path(a.md)
    if not a.md_only:
        run([int(x) for x in a.fields.split(",")], [int(x) for x in a.machines.split(",")], a.seed,
            a.objectives.split(","), [float(x) for x in a.limits.split(",")], a.mip_limit,
            csv_path, a.resume, [float(x) for x in a.warm_limits.split(",") if x])
    rows = read_rows(csv_path)
    write_markdown(rows, md_path)
    print(f"wrote {md_path} ({len(rows)} rows)")
    print(summarise(rows)[0])
    return 0


if __name__ == "__main__":
    sys.exit(main())
