"""Turns a machine can drive: what a turning radius changes on the benchmark farms (issue 27's report).

Farms: the 15 paper-size benchmark farms of ``reports/benchmarks/bench_mip.py``
(``generate_instance(fields=F, machines=M, seed=10F+M, sides=PUBLIC_SIDE)``, F in 1, 2, 3, 4, 6 and
M in 3, 5, 7) and the bundled default farm (swath width 24 m as shipped, and rebuilt at w = 12 m as the
issue asks). Each farm is planned in three variants of the same geometry:

* ``straight``: today's straight-segment d* (turning radius 0);
* ``r6``: every machine has a 6 m turning radius (forward only: Dubins turns);
* ``mixed``: radii 4, 6, 9 m in machine order (repeating), so up to three distance profiles.

Per (farm, variant, objective): the memetic search with an iteration budget (``--iterations``, seeded;
experiments use budgets, not time), warm-started on the drivable variants from the straight plan (so a
drivable plan is never worse than the straight plan re-scored there). Reported:

* the **loss** of the plan made on straight d* when it is driven (re-scored on the drivable d):
  loss = v_drivable(P_straight) / v_drivable(P_drivable) - 1, mean and worst per objective;
* how much the drivable plan costs against the straight plan on straight d* (distance, makespan);
* how many **adjacent-swath transitions** (line to its neighbour in the same field) each plan keeps;
* with ``--certify S``: certified gaps (``edvrp.certify(heuristic="memetic", time_limit=S)``) on the
  straight and the mixed variant, median and worst per objective.

Run (writes ``reports/turns.{csv,md}``; the machine is shared: the load average is recorded)::

    .venv/bin/python -m reports.studies.turns                         # plans only
    .venv/bin/python -m reports.studies.turns --certify 60            # plus certified gaps at 60 s
    .venv/bin/python -m reports.studies.turns --only F1M3 --iterations 300   # a quick look
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import edvrp
from heuristics.params import MemeticParams
from instances.evaluate import evaluate
from instances.formats.farmio import instance_from_farm_dict
from instances.generate.generator import PUBLIC_SIDE, generate_instance
from instances.instance import Instance
from instances.solution import Solution

ROOT = Path(__file__).resolve().parents[2]
OBJECTIVES = ("distance", "time", "fuel")
FIELDS = (1, 2, 3, 4, 6)
MACHINES = (3, 5, 7)
#: radius of every machine in the ``r6`` variant, and the radii of the ``mixed`` one, in machine order (m)
RADIUS = 6.0
MIXED = (4.0, 6.0, 9.0)
DEFAULT_FARM = ROOT / "instances" / "data" / "default_farm.json"


def variants(straight: Instance) -> dict[str, Instance]:
    """The three variants of one farm (the same geometry, the machines' radii changed)."""
    fleet = straight.machines
    return {"straight": straight,
            "r6": straight.farm.to_instance(tuple(m.replace(turning_radius=RADIUS) for m in fleet),
                                            name=f"{straight.name}-r6"),
            "mixed": straight.farm.to_instance(tuple(m.replace(turning_radius=MIXED[k % len(MIXED)])
                                                     for k, m in enumerate(fleet)), name=f"{straight.name}-mixed")}


def farms(only: set[str] | None = None) -> list[tuple[str, Instance]]:
    """(name, straight instance) of the 15 benchmark farms and the default farm at w = 24 m and 12 m."""
    out = []
    for f in FIELDS:
        for m in MACHINES:
            name = f"F{f}M{m}"
            if only is None or name in only:
                out.append((name, generate_instance(fields=f, machines=m, seed=10 * f + m, sides=PUBLIC_SIDE)))
    d = json.loads(DEFAULT_FARM.read_text())
    for w in (24.0, 12.0):
        name = f"default-w{w:g}"
        if only is None or name in only:
            d = dict(d, swath_width=w)
            out.append((name, instance_from_farm_dict(d, str(DEFAULT_FARM))))
    return out


def adjacent_transitions(inst: Instance, plan: Solution) -> int:
    """Consecutive lines of a route that are neighbours in one field (ranks one apart)."""
    lf, lr = inst.line_field, inst.line_rank
    n = 0
    for route in plan.routes:
        for (p, _), (q, _) in zip(route[:-1], route[1:]):
            n += int(lf[p] == lf[q] and lf[p] >= 0 and abs(int(lr[p]) - int(lr[q])) == 1)
    return n


@dataclass(frozen=True)
class Row:
    """One (farm, variant, objective)."""

    farm: str
    lines: int
    machines: int
    swath_m: float
    variant: str
    profiles: int
    objective: str
    value: float             #: the drivable plan on its own d
    straight_plan_here: float  #: the straight plan re-scored on this variant's d
    loss: float              #: straight_plan_here / value - 1
    vs_straight: float       #: value / (the straight plan on straight d*) - 1
    distance_m: float
    makespan_s: float
    adjacent: int            #: adjacent-swath transitions of the drivable plan
    adjacent_straight: int   #: ... of the straight plan
    cpu_s: float
    cert_gap: float | None = None
    cert_bound: float | None = None
    cert_source: str | None = None
    cert_wall_s: float | None = None


def run(only: set[str] | None, iterations: int, certify: float | None, out_csv: Path,
        which: tuple[str, ...] = ("straight", "r6", "mixed")) -> list[Row]:
    rows: list[Row] = []
    done = set()
    if out_csv.exists():  # resume
        with out_csv.open() as fh:
            for r in csv.DictReader(fh):
                rows.append(_row_of(r))
                done.add((r["farm"], r["variant"], r["objective"]))
    for name, straight in farms(only):
        vs = variants(straight)
        for obj in OBJECTIVES:
            params = MemeticParams(iterations=iterations)
            base = edvrp.solve(straight, obj, "memetic", seed=0, params=params)
            base_vals = evaluate(straight, base.solution).values
            for vname, inst in vs.items():
                if vname not in which or (name, vname, obj) in done:
                    continue
                c0 = time.process_time()
                res = base if vname == "straight" else edvrp.solve(inst, obj, "memetic", seed=0, params=params,
                                                                     warm_start=base.solution)
                cpu = time.process_time() - c0
                ev = evaluate(inst, res.solution)
                here = evaluate(inst, base.solution).value(obj)
                row = Row(name, inst.n_lines, inst.n_machines, float(straight.farm.swath_width), vname,
                          inst.n_profiles, obj, ev.value(obj), here, here / ev.value(obj) - 1.0,
                          ev.value(obj) / base_vals[obj] - 1.0, ev.distance_total, ev.makespan,
                          adjacent_transitions(inst, res.solution), adjacent_transitions(straight, base.solution),
                          cpu)
                if certify is not None and vname in ("straight", "mixed"):
                    t0 = time.perf_counter()
                    cert = edvrp.certify(inst, obj, heuristic="memetic", time_limit=certify, seed=0)
                    row = _with_cert(row, cert, time.perf_counter() - t0)
                rows.append(row)
                _append(out_csv, row)
                print(f"{name} {vname} {obj}: {row.value:.2f} loss {100 * row.loss:.2f} % "
                      f"adjacent {row.adjacent}/{row.adjacent_straight} gap {row.cert_gap}", flush=True)
    return rows


def _with_cert(row: Row, cert, wall: float) -> Row:
    from dataclasses import replace

    return replace(row, cert_gap=cert.gap, cert_bound=cert.bound,
                   cert_source=getattr(cert.stats, "bound_source", None), cert_wall_s=wall)


def _row_of(r: dict) -> Row:
    kinds = {f.name: f.type for f in fields(Row)}
    out = {}
    for k, v in r.items():
        t = str(kinds[k])
        if v in ("", "None"):
            out[k] = None
        elif "int" in t and "float" not in t:
            out[k] = int(v)
        elif "float" in t:
            out[k] = float(v)
        else:
            out[k] = v
    return Row(**out)


def _append(path: Path, row: Row) -> None:
    new = not path.exists()
    with path.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=[f.name for f in fields(Row)])
        if new:
            w.writeheader()
        w.writerow(asdict(row))


def _pct(x: float) -> str:
    return f"{100 * x:.2f} %"


def report(rows: list[Row], iterations: int, certify: float | None, load: str) -> str:
    bench = [r for r in rows if r.farm.startswith("F")]
    lines = ["# Turns a machine can drive: straight d* against drivable d (issue 27)", "",
             f"`python -m reports.studies.turns --iterations {iterations}"
             + (f" --certify {certify:g}`" if certify else "`")
             + f": the memetic search ({iterations} iterations, seed 0; warm-started on the drivable variants "
             "from the straight plan) on the 15 benchmark farms (`generate_instance(fields=F, machines=M, "
             "seed=10F+M, sides=PUBLIC_SIDE)`) and the default farm, each in three variants: `straight` "
             f"(radius 0, today's d*), `r6` (every machine {RADIUS:g} m, forward only) and `mixed` (radii "
             f"{', '.join(f'{r:g}' for r in MIXED)} m in machine order). Load average at the start: {load}.", "",
             "**Loss** = the plan made on straight d*, driven (re-scored on the variant's drivable d), against "
             "the plan made on the drivable d: v(P_straight) / v(P_drivable) - 1.", ""]
    lines += ["## Loss of straight-d* plans when driven (15 benchmark farms)", "",
              "| variant | objective | mean loss | worst loss | drivable / straight value (mean) | "
              "adjacent transitions kept (drivable / straight plan) |", "|---|---|---|---|---|---|"]
    for v in ("r6", "mixed"):
        for obj in OBJECTIVES:
            rs = [r for r in bench if r.variant == v and r.objective == obj]
            if not rs:
                continue
            lines.append(f"| {v} | {obj} | {_pct(statistics.mean(r.loss for r in rs))} | "
                         f"{_pct(max(r.loss for r in rs))} | "
                         f"{1 + statistics.mean(r.vs_straight for r in rs):.4f} | "
                         f"{sum(r.adjacent for r in rs)} / {sum(r.adjacent_straight for r in rs)} |")
    cert = [r for r in bench if r.cert_gap is not None]
    if cert:
        lines += ["", f"## Certified gaps at {certify:g} s (15 benchmark farms)", "",
                  "| variant | objective | median gap | worst gap | farms | slowest certify (s) |",
                  "|---|---|---|---|---|---|"]
        for v in ("straight", "mixed"):
            for obj in OBJECTIVES:
                rs = [r for r in cert if r.variant == v and r.objective == obj]
                if rs:
                    gaps = [r.cert_gap for r in rs if r.cert_gap is not None]
                    lines.append(f"| {v} | {obj} | {_pct(statistics.median(gaps))} | {_pct(max(gaps))} | "
                                 f"{len(rs)} | {max(r.cert_wall_s or 0.0 for r in rs):.2f} |")
    lines += ["", "## Every farm", "",
              "| farm | L | M | w (m) | variant | P | objective | value | straight plan driven | loss | "
              "vs straight on d* | distance (m) | makespan (s) | adjacent | adjacent (straight) | cpu s | "
              "certified gap |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        gap = "-" if r.cert_gap is None else _pct(r.cert_gap)
        lines.append(f"| {r.farm} | {r.lines} | {r.machines} | {r.swath_m:g} | {r.variant} | {r.profiles} | "
                     f"{r.objective} | {r.value:.2f} | {r.straight_plan_here:.2f} | {_pct(r.loss)} | "
                     f"{_pct(r.vs_straight)} | {r.distance_m:.1f} | {r.makespan_s:.1f} | {r.adjacent} | "
                     f"{r.adjacent_straight} | {r.cpu_s:.1f} | {gap} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], allow_abbrev=False)
    ap.add_argument("--iterations", type=int, default=1000, help="memetic iterations per plan (default 1000)")
    ap.add_argument("--certify", type=float, default=None, metavar="S",
                    help="also certify the straight and mixed variants, S seconds each")
    ap.add_argument("--only", nargs="*", default=None, help="farm names (F1M3 .. F6M7, default-w24, default-w12)")
    ap.add_argument("--variants", nargs="*", default=["straight", "r6", "mixed"],
                    help="which variants to run (default all three; to split a long --certify run)")
    ap.add_argument("--out", default=str(ROOT / "reports" / "turns"), help="output stem (.csv, .md)")
    ap.add_argument("--merge", nargs="*", default=[], metavar="CSV",
                    help="rows of other runs (e.g. split --certify runs) to report with this one's")
    args = ap.parse_args(argv)
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    rows = run(set(args.only) if args.only else None, args.iterations, args.certify, Path(args.out + ".csv"),
               tuple(args.variants))
    for extra in args.merge:
        with open(extra) as fh:
            rows += [_row_of(r) for r in csv.DictReader(fh)]
    Path(args.out + ".md").write_text(report(rows, args.iterations, args.certify, load))


if __name__ == "__main__":
    main()
