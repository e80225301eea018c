"""Benchmark: the memetic search against OR-Tools routing, the proven optima and on large farms.

Parts (``--parts``, all by default), every case one after another (timings
stay comparable), every value re-scored by :func:`instances.evaluate.evaluate`:

* ``paper`` -- the 15 paper-size farms of ``reports/bench_routing.py``
  (``generate_instance(fields=f, machines=m, seed=0)``, f in 1, 2, 3, 4, 6,
  m in 3, 5, 7) plus the default farm ``instances/data/default_farm.json``;
  per objective: ``memetic`` (seed 0) and ``routing``
  (:func:`models.routing.solve_routing`, its defaults) at each ``--limits``
  wall-clock limit (default 1 s and 10 s). The table gives per method the
  mean of value / best known (the best plan of the run), wins / ties / losses
  against routing at the same limit, and memetic's 1 s value against its
  10 s value.
* ``oracle`` -- every (farm, objective) pair of ``instances/data/oracle``
  (proven optima): memetic at ``--oracle-limit`` (1 s); hits within 1e-6.
* ``mip`` -- the distance optima the endpoint tour MIP proved
  (``reports/bench_mip_distance.csv``): memetic at 1 s and 10 s.
* ``scale`` -- large farms (``generate_instance(fields=F, machines=M, seed,
  size="large")``, F in 2, 4, 8, 20: about 50, 100, 200, 500 lines), one
  ``--scale-limit`` (60 s) run per objective: time to the first plan and the
  value after 1, 10 and 60 s (read off the run's progress), and routing at 60 s.

CPU seconds (``time.process_time``, this process only; OR-Tools and the
memetic search are single-threaded) are recorded next to the wall-clock
seconds: the machine is shared, so a wall-clock limit buys less CPU than it
says, the same for every method of a run. Rows go to
``reports/bench_memetic_<part>.csv`` as they finish (``--resume`` skips rows
already there); ``reports/bench_memetic.md`` is generated from the CSVs::

    .venv/bin/python -m reports.bench_memetic                    # everything (~1 h)
    .venv/bin/python -m reports.bench_memetic --parts oracle,mip
    .venv/bin/python -m reports.bench_memetic --md-only
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import time
from pathlib import Path
from typing import Any, Callable

from instances.objectives import OBJECTIVES

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
MD_PATH = HERE / "bench_memetic.md"
PARTS = ("paper", "oracle", "mip", "scale")
PAPER_FIELDS = (1, 2, 3, 4, 6)
PAPER_MACHINES = (3, 5, 7)
SCALE_FIELDS = (2, 4, 8, 20)
TOL = 1e-6


def csv_path(part: str) -> Path:
    return HERE / f"bench_memetic_{part}.csv"


def read_rows(path: Path) -> list[dict]:
    """CSV rows with numbers parsed (empty cells -> None)."""
    if not path.exists():
        return []
    out = []
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            for k, v in r.items():
                if v == "":
                    r[k] = None
                else:
                    try:
                        r[k] = float(v) if any(c in v for c in ".eE") or not v.lstrip("-").isdigit() else int(v)
                    except ValueError:
                        pass
            out.append(r)
    return out


def _append(path: Path, row: dict) -> None:
    new = not path.exists()
    with open(path, "a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(row))
        if new:
            w.writeheader()
        w.writerow({k: ("" if v is None else v) for k, v in row.items()})


def timed(fn: Callable[[], Any]) -> tuple[Any, float, float]:
    """(result, CPU seconds, wall seconds) of ``fn()``."""
    c, t = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - c, time.perf_counter() - t


def run_memetic(inst, objective: str, limit: float, seed: int = 0):
    from heuristics.memetic import MemeticParams, solve_memetic
    from instances.stopping import Deadline

    return solve_memetic(inst, objective, MemeticParams(iterations=None), rng=seed, deadline=Deadline(limit))


def run_routing(inst, objective: str, limit: float):
    from instances.evaluate import evaluate
    from models.routing import solve_routing

    sol = solve_routing(inst, objective, time_limit=limit)
    return evaluate(inst, sol).value(objective), sol


def paper_farms() -> list:
    from instances.generator import generate_instance
    from instances.io import load_instance

    farms = [generate_instance(fields=f, machines=m, seed=0) for f in PAPER_FIELDS for m in PAPER_MACHINES]
    farms.append(load_instance(ROOT / "instances" / "data" / "default_farm.json"))
    return farms


# --------------------------------------------------------------------------- parts
def part_paper(limits: list[float], resume: bool, log: Callable[[str], None]) -> None:
    path = csv_path("paper")
    done = {(r["farm"], r["objective"], r["method"], float(r["time_limit"])) for r in read_rows(path)} if resume else set()
    if not resume and path.exists():
        path.unlink()
    for inst in paper_farms():
        for obj in OBJECTIVES:
            for limit in limits:
                for method in ("memetic", "routing"):
                    if (inst.name, obj, method, float(limit)) in done:
                        continue
                    if method == "memetic":
                        res, cpu, wall = timed(lambda: run_memetic(inst, obj, limit))
                        value, extra = res.value, {"iterations": res.stats.iterations,
                                                    "time_to_best_s": res.stats.time_to_best_s}
                    else:
                        (value, _), cpu, wall = timed(lambda: run_routing(inst, obj, limit))
                        extra = {"iterations": None, "time_to_best_s": None}
                    _append(path, {"farm": inst.name, "lines": inst.n_lines, "machines": inst.n_machines,
                                   "objective": obj, "method": method, "time_limit": limit, "value": value,
                                   "cpu_s": round(cpu, 3), "wall_s": round(wall, 3), **extra})
                    log(f"paper {inst.name} {obj} {method} {limit:g}s: {value:.4f} (cpu {cpu:.2f} s)")


def part_oracle(limit: float, resume: bool, log: Callable[[str], None]) -> None:
    from instances.io import load_instance

    path = csv_path("oracle")
    done = {(r["farm"], r["objective"]) for r in read_rows(path)} if resume else set()
    if not resume and path.exists():
        path.unlink()
    base = ROOT / "instances" / "data" / "oracle"
    with open(base / "manifest.csv", newline="") as fh:
        manifest = list(csv.DictReader(fh))
    for r in manifest:
        if (r["farm"], r["objective"]) in done:
            continue
        inst = load_instance(base / r["file"])
        res, cpu, wall = timed(lambda: run_memetic(inst, r["objective"], limit))
        opt = float(r["optimum"])
        _append(path, {"farm": r["farm"], "lines": inst.n_lines, "machines": inst.n_machines,
                       "objective": r["objective"], "time_limit": limit, "optimum": opt, "value": res.value,
                       "hit": int(res.value <= opt * (1 + TOL)), "time_to_best_s": res.stats.time_to_best_s,
                       "cpu_s": round(cpu, 3), "wall_s": round(wall, 3)})
        log(f"oracle {r['farm']} {r['objective']}: {res.value:.4f} vs {opt:.4f}")


def part_mip(limits: list[float], resume: bool, log: Callable[[str], None]) -> None:
    from instances.generator import generate_instance

    path = csv_path("mip")
    done = {(r["farm"], float(r["time_limit"])) for r in read_rows(path)} if resume else set()
    if not resume and path.exists():
        path.unlink()
    with open(HERE / "bench_mip_distance.csv", newline="") as fh:
        proven = [r for r in csv.DictReader(fh) if r["status"] == "optimal"]
    for r in proven:
        inst = generate_instance(fields=int(r["fields"]), machines=int(r["machines"]), seed=int(r["seed"]))
        for limit in limits:
            if (inst.name, float(limit)) in done:
                continue
            res, cpu, wall = timed(lambda: run_memetic(inst, "distance", limit))
            opt = float(r["value"])
            _append(path, {"farm": inst.name, "lines": inst.n_lines, "machines": inst.n_machines,
                           "time_limit": limit, "optimum": opt, "value": res.value,
                           "hit": int(res.value <= opt * (1 + TOL)), "time_to_best_s": res.stats.time_to_best_s,
                           "cpu_s": round(cpu, 3), "wall_s": round(wall, 3)})
            log(f"mip {inst.name} {limit:g}s: {res.value:.4f} vs {opt:.4f}")


def part_scale(limit: float, machines: int, seed: int, resume: bool, log: Callable[[str], None],
               routing: bool = True) -> None:
    from instances.generator import generate_instance

    path = csv_path("scale")
    done = {(r["farm"], r["objective"], r["method"]) for r in read_rows(path)} if resume else set()
    if not resume and path.exists():
        path.unlink()
    checkpoints = [c for c in (1.0, 10.0, 60.0) if c <= limit] or [limit]
    for F in SCALE_FIELDS:
        inst = generate_instance(fields=F, machines=machines, seed=seed, size="large")
        for obj in OBJECTIVES:
            if (inst.name, obj, "memetic") not in done:
                res, cpu, wall = timed(lambda: run_memetic(inst, obj, limit))
                at = {f"value_{c:g}s": min((v for t, v in res.stats.progress if t <= c), default=None)
                      for c in checkpoints}
                _append(path, {"farm": inst.name, "lines": inst.n_lines, "machines": inst.n_machines,
                               "objective": obj, "method": "memetic", "time_limit": limit,
                               "first_plan_s": res.stats.time_to_first_s, **at, "value": res.value,
                               "iterations": res.stats.iterations, "exact_split": int(res.stats.exact_split),
                               "cpu_s": round(cpu, 3), "wall_s": round(wall, 3)})
                log(f"scale {inst.name} ({inst.n_lines} lines) {obj} memetic: {at} first {res.stats.time_to_first_s:.3f} s")
            if routing and (inst.name, obj, "routing") not in done:
                (value, _), cpu, wall = timed(lambda: run_routing(inst, obj, limit))
                _append(path, {"farm": inst.name, "lines": inst.n_lines, "machines": inst.n_machines,
                               "objective": obj, "method": "routing", "time_limit": limit,
                               "first_plan_s": None, **{f"value_{c:g}s": None for c in checkpoints},
                               "value": value, "iterations": None, "exact_split": None,
                               "cpu_s": round(cpu, 3), "wall_s": round(wall, 3)})
                log(f"scale {inst.name} {obj} routing {limit:g}s: {value:.4f}")


# --------------------------------------------------------------------------- report
def _mean(xs):
    xs = [x for x in xs if x is not None]
    return statistics.fmean(xs) if xs else None


def _median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def report_paper(rows: list[dict]) -> list[str]:
    from reports.tables import markdown_table

    if not rows:
        return []
    limits = sorted({float(r["time_limit"]) for r in rows})
    by = {(r["farm"], r["objective"], r["method"], float(r["time_limit"])): r for r in rows}
    farms = sorted({r["farm"] for r in rows})
    best = {}
    for f in farms:
        for obj in OBJECTIVES:
            vals = [r["value"] for r in rows if r["farm"] == f and r["objective"] == obj]
            if vals:
                best[f, obj] = min(vals)
    summary = []
    for obj in OBJECTIVES:
        for limit in limits:
            for meth in ("memetic", "routing"):
                cases = [(f, by[f, obj, meth, limit]) for f in farms if (f, obj, meth, limit) in by]
                if not cases:
                    continue
                ratio = [r["value"] / best[f, obj] for f, r in cases if best[f, obj] > 0]
                row = {"objective": obj, "method": f"{meth}-{limit:g}s", "farms": len(cases),
                       "ratio": _mean(ratio), "worst": max(ratio) if ratio else None,
                       "cpu": _median([r["cpu_s"] for _, r in cases])}
                if meth == "memetic":
                    w = t = lo = 0
                    for f, r in cases:
                        o = by.get((f, obj, "routing", limit))
                        if o is None:
                            continue
                        if r["value"] < o["value"] * (1 - 1e-9):
                            w += 1
                        elif r["value"] > o["value"] * (1 + 1e-9):
                            lo += 1
                        else:
                            t += 1
                    row["vs_routing"] = f"{w}/{t}/{lo}"
                    rr = [r["value"] / by[f, obj, "routing", limit]["value"] for f, r in cases
                          if (f, obj, "routing", limit) in by]
                    row["mean_vs_routing"] = _mean(rr)
                    if limit != max(limits):
                        top = [r["value"] / by[f, obj, "memetic", max(limits)]["value"] - 1 for f, r in cases
                               if (f, obj, "memetic", max(limits)) in by]
                        row["vs_own_long"] = _mean(top)
                summary.append(row)
    out = ["## Paper-size farms (15 of `bench_routing.py`, seed 0, plus the default farm)", "",
           "`value / best` is the mean over farms of the value over the best value any run found for that "
           "farm and objective; `memetic / routing` the mean ratio to routing at the same limit, and "
           "`wins/ties/losses` the count against it; `vs own longest` the mean relative excess of memetic "
           f"at this limit over its own {max(limits):g} s value. CPU seconds: median per solve.", ""]
    out.append(markdown_table(summary, [
        "objective", "method", "farms", ("ratio", "value / best"), ("worst", "worst"),
        ("mean_vs_routing", "memetic / routing"), ("vs_routing", "wins/ties/losses vs routing"),
        ("vs_own_long", "vs own longest"), ("cpu", "CPU s")],
        floatfmt={"ratio": ".5f", "worst": ".4f", "mean_vs_routing": ".5f", "vs_own_long": ".3%", "cpu": ".2f"},
        missing=""))
    detail = []
    for f in farms:
        for obj in OBJECTIVES:
            d = {"farm": f, "objective": obj}
            for limit in limits:
                for meth in ("memetic", "routing"):
                    r = by.get((f, obj, meth, limit))
                    d[f"{meth}-{limit:g}s"] = r["value"] if r else None
            detail.append(d)
    cols = ["farm", "objective"] + [f"{m}-{x:g}s" for x in limits for m in ("memetic", "routing")]
    out += ["", markdown_table(detail, cols, floatfmt={c: ".2f" for c in cols[2:]}, missing="-")]
    return out


def report_hits(rows: list[dict], title: str, note: str) -> list[str]:
    from reports.tables import markdown_table

    if not rows:
        return []
    keys = sorted({(r.get("objective", "distance"), float(r["time_limit"])) for r in rows})
    table = []
    for obj, limit in keys:
        rs = [r for r in rows if r.get("objective", "distance") == obj and float(r["time_limit"]) == limit]
        table.append({"objective": obj, "limit": limit, "pairs": len(rs), "hits": sum(r["hit"] for r in rs),
                      "worst": max(r["value"] / r["optimum"] - 1 for r in rs if r["optimum"] > 0),
                      "tbest": _median([r["time_to_best_s"] for r in rs]), "cpu": _median([r["cpu_s"] for r in rs])})
    tot = sum(t["hits"] for t in table)
    n = sum(t["pairs"] for t in table)
    return [f"## {title}", "", note, "", markdown_table(table, [
        "objective", ("limit", "limit s"), "pairs", ("hits", "proven optimum found"), ("worst", "worst excess"),
        ("tbest", "median time to best s"), ("cpu", "median CPU s")],
        floatfmt={"limit": "g", "worst": ".3%", "tbest": ".3f", "cpu": ".2f"}), "",
        f"Total: {tot} / {n} ({tot / n:.1%})."]


def report_scale(rows: list[dict]) -> list[str]:
    from reports.tables import markdown_table

    if not rows:
        return []
    cols = [c for c in rows[0] if c.startswith("value_")]
    by = {(r["farm"], r["objective"], r["method"]): r for r in rows}
    table = []
    for r in rows:
        if r["method"] != "memetic":
            continue
        o = by.get((r["farm"], r["objective"], "routing"))
        d = {k: r[k] for k in ("farm", "lines", "machines", "objective", "first_plan_s", *cols, "value", "iterations",
                               "exact_split")}
        d["routing"] = o["value"] if o else None
        d["ratio"] = r["value"] / o["value"] if o else None
        table.append(d)
    return ["## Large farms", "", "One run per farm and objective at the time limit; the value after 1, 10 "
            "and 60 s is read off the run's progress (wall clock). `routing`: OR-Tools at the same limit.", "",
            markdown_table(table, ["farm", "lines", "machines", "objective", ("first_plan_s", "first plan s"),
                                   *cols, ("value", "final"), "routing", ("ratio", "memetic / routing"),
                                   "iterations", ("exact_split", "exact split")],
                           floatfmt={"first_plan_s": ".3f", "ratio": ".4f", "value": ".2f", "routing": ".2f",
                                     **{c: ".2f" for c in cols}}, missing="-")]


def write_markdown() -> None:
    out = ["# Memetic search benchmark", "",
           "Generated by `reports/bench_memetic.py` from `reports/bench_memetic_*.csv` "
           "(`.venv/bin/python -m reports.bench_memetic --md-only` regenerates it). Wall-clock limits on a "
           "shared 2-core machine; every value re-scored by `instances.evaluate`.", ""]
    out += report_paper(read_rows(csv_path("paper")))
    out += [""] + report_hits(read_rows(csv_path("oracle")), "Oracle suite (`instances/data/oracle`, proven optima)",
                              "Memetic (seed 0) per (farm, objective) pair; a hit is a value within 1e-6 of the "
                              "proven optimum.")
    out += [""] + report_hits(read_rows(csv_path("mip")), "Distance optima proven by the MIP "
                              "(`reports/bench_mip_distance.csv`)", "Memetic (seed 0) on each farm the endpoint "
                              "tour MIP proved optimal.")
    out += [""] + report_scale(read_rows(csv_path("scale")))
    MD_PATH.write_text("\n".join(out) + "\n")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--parts", default=",".join(PARTS), help=f"comma-separated subset of {','.join(PARTS)}")
    p.add_argument("--limits", default="1,10", help="paper part: wall-clock limits in seconds")
    p.add_argument("--oracle-limit", type=float, default=1.0)
    p.add_argument("--scale-limit", type=float, default=60.0)
    p.add_argument("--scale-machines", type=int, default=10)
    p.add_argument("--scale-seed", type=int, default=0)
    p.add_argument("--no-scale-routing", action="store_true", help="scale part: skip routing")
    p.add_argument("--resume", action="store_true", help="skip rows already in the CSVs")
    p.add_argument("--md-only", action="store_true", help="only regenerate the markdown")
    a = p.parse_args(argv)
    parts = [x.strip() for x in a.parts.split(",") if x.strip()]
    bad = [x for x in parts if x not in PARTS]
    if bad:
        p.error(f"--parts: {bad[0]!r} is not one of {', '.join(PARTS)}")

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    if not a.md_only:
        from heuristics.memetic import compile_kernels

        log(f"compiled kernels ready in {compile_kernels():.1f} s")
        limits = [float(x) for x in a.limits.split(",")]
        if "paper" in parts:
            part_paper(limits, a.resume, log)
        if "oracle" in parts:
            part_oracle(a.oracle_limit, a.resume, log)
        if "mip" in parts:
            part_mip(limits, a.resume, log)
        if "scale" in parts:
            part_scale(a.scale_limit, a.scale_machines, a.scale_seed, a.resume, log, not a.no_scale_routing)
    write_markdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
