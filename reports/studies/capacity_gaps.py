"""Certified gaps on capacitated paper-size farms: a spraying fleet that refills a few times.

Issue 26's target: on paper-size farms with a spraying fleet (2-4 refills per machine) the
certified gap of the best plan, 60 s per farm, has median <= 1 % for distance and fuel and
<= 3 % for the makespan. Each farm is ``generate_instance(fields=F, machines=4, seed=s,
preset="sprayer", capacity=Q)`` (200 L/ha, 600 s per refill; Q litres per tank); each
(farm, objective) is one ``edvrp.certify(inst, obj, heuristic="memetic", time_limit=T)``:
the memetic plan, the trip LP (every objective; the makespan's with a time row per machine),
the makespan column generation, the MIP (up to 40 lines) and the combinatorial bound, as a user
runs it. Reported per task: the plan's value, its refills per working machine, the bound, its
source and the certified gap; then medians per objective::

    .venv/bin/python -m reports.studies.capacity_gaps                   # 6 farms, 30 s each
    .venv/bin/python -m reports.studies.capacity_gaps --time-limit 60   # the issue's budget
    .venv/bin/python -m reports.studies.capacity_gaps --time-limit 60 --objectives time --out /tmp/t
    .venv/bin/python -m reports.studies.capacity_gaps --makespan-bound-cpu 48   # the makespan bound alone

It writes ``reports/capacity_gaps.{csv,md}`` (``--out`` for another stem). The machine is
shared: the load average is recorded.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
from dataclasses import asdict, dataclass
from pathlib import Path

import edvrp
from instances.errors import EdvrpError
from instances.generate.generator import generate_instance

ROOT = Path(__file__).resolve().parents[2]
OBJECTIVES = ("distance", "time", "fuel")


@dataclass(frozen=True)
class Row:
    """One certified (farm, objective)."""

    farm: str
    lines: int
    tank_l: float
    objective: str
    value: float
    bound: float | None
    gap: float | None
    bound_source: str | None
    refills_min: int
    refills_max: int
    status: str
    runtime_s: float


def farms(n: int, capacity: float) -> list[tuple[str, object]]:
    """``n`` spraying farms: 2-4 fields, 4 machines, the sprayer preset with ``capacity`` L tanks (the preset's
    800 L where a line needs more than ``capacity``)."""
    out = []
    for s in range(n):
        fields = (2, 3, 4)[s % 3]
        try:
            inst = generate_instance(fields=fields, machines=4, seed=2600 + s, preset="sprayer", capacity=capacity)
        except EdvrpError:  # a line longer than a tank covers: the preset's own tank
            inst = generate_instance(fields=fields, machines=4, seed=2600 + s, preset="sprayer")
        out.append((f"spray-f{fields}-s{2600 + s}", inst))
    return out


def run(n_farms: int, time_limit: float, capacity: float, objectives: tuple[str, ...] = OBJECTIVES) -> list[Row]:
    rows = []
    for name, inst in farms(n_farms, capacity):
        for obj in objectives:
            res = edvrp.certify(inst, obj, heuristic="memetic", time_limit=time_limit, seed=0)
            sol = res.solution
            used = [len(sol.stops(k)) for k in range(len(sol.routes)) if sol.routes[k]]
            rows.append(Row(name, inst.n_lines, float(inst.capacity.max()), obj, res.value, res.bound, res.gap,
                            getattr(res.stats, "bound_source", None), min(used, default=0), max(used, default=0),
                            res.status.value, res.runtime_s))
            print(f"{name} {obj}: {res.value:.4f} bound {res.bound} gap {res.gap} refills {used}", flush=True)
    return rows


def bound_only(n_farms: int, cpu_s: float, capacity: float) -> list[str]:
    """The makespan bound alone (:func:`models.makespan.bounds.makespan_bound` from the constructive start, the
    capacitated instance as it is) with ``cpu_s`` CPU seconds of this process per farm, as markdown table rows.

    On a shared machine a wall-clock budget measures the load: here ``time.perf_counter`` is
    ``time.process_time`` for the duration of the call (every deadline, and the pricing's work rates, then
    count this process's CPU seconds).
    """
    import time

    from instances.stopping import Deadline
    from models.bounds import lower_bound
    from models.makespan.bounds import makespan_bound

    wall = time.perf_counter
    rows = []
    try:
        time.perf_counter = time.process_time
        for name, inst in farms(n_farms, capacity):
            c0 = time.process_time()
            res = makespan_bound(inst, Deadline(cpu_s, start=time.perf_counter()))
            feasible_at = res.stats.lp_feasible_at or float("nan")
            rows.append(f"| {name} | {inst.n_lines} | {lower_bound(inst, 'time'):.1f} | {res.bound:.1f} | "
                        f"{res.stats.bound_method} | {feasible_at:.1f} | {res.value:.1f} | "
                        f"{time.process_time() - c0:.1f} |")
            print(rows[-1], flush=True)
    finally:
        time.perf_counter = wall
    return rows


def report(rows: list[Row], time_limit: float, capacity: float, load: str) -> str:
    lines = ["# Certified gaps on capacitated paper-size farms (a spraying fleet)", "",
             f"`python -m reports.studies.capacity_gaps --time-limit {time_limit:g} --capacity {capacity:g}`: "
             f"{len({r.farm for r in rows})} farms (2-4 fields, 4 machines, sprayer preset: 200 L/ha, "
             f"{capacity:g} L tanks, 600 s per refill), `edvrp.certify(heuristic='memetic', "
             f"time_limit={time_limit:g})` per (farm, objective). Load average at the start: {load}.", "",
             "| farm | lines | tank (L) | objective | value | refills per working machine | bound | source | "
             "certified gap | status |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        gap = "-" if r.gap is None else f"{100 * r.gap:.2f} %"
        bound = "-" if r.bound is None else f"{r.bound:.4f}"
        lines.append(f"| {r.farm} | {r.lines} | {r.tank_l:g} | {r.objective} | {r.value:.4f} | "
                     f"{r.refills_min}-{r.refills_max} | "
                     f"{bound} | {r.bound_source} | {gap} | {r.status} |")
    lines += ["", "| objective | median gap | worst gap | target (median) |", "|---|---|---|---|"]
    for obj, target in (("distance", "1 %"), ("time", "3 %"), ("fuel", "1 %")):
        gaps = [r.gap for r in rows if r.objective == obj and r.gap is not None]
        if gaps:
            lines.append(f"| {obj} | {100 * statistics.median(gaps):.2f} % | {100 * max(gaps):.2f} % | {target} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], allow_abbrev=False)
    ap.add_argument("--farms", type=int, default=6)
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--capacity", type=float, default=500.0)
    ap.add_argument("--objectives", default=",".join(OBJECTIVES),
                    help="comma-separated objectives to certify (default: all three)")
    ap.add_argument("--makespan-bound-cpu", type=float, default=None, metavar="SECONDS",
                    help="only the makespan bound, SECONDS of CPU per farm (prints a markdown table)")
    ap.add_argument("--out", default=str(ROOT / "reports" / "capacity_gaps"))
    args = ap.parse_args(argv)
    if args.makespan_bound_cpu is not None:
        print("| farm | lines | combinatorial | bound | source | LP feasible at | start plan | CPU s |")
        print("|---|---|---|---|---|---|---|---|")
        bound_only(args.farms, args.makespan_bound_cpu, args.capacity)
        return
    objectives = tuple(o.strip() for o in args.objectives.split(",") if o.strip())
    bad = [o for o in objectives if o not in OBJECTIVES]
    if bad or not objectives:
        ap.error(f"--objectives: {', '.join(bad) or 'none given'}: not one of {', '.join(OBJECTIVES)}")
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    rows = run(args.farms, args.time_limit, args.capacity, objectives)
    with open(args.out + ".csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(asdict(rows[0])))
        w.writeheader()
        for r in rows:
            w.writerow(asdict(r))
    Path(args.out + ".md").write_text(report(rows, args.time_limit, args.capacity, load))


if __name__ == "__main__":
    main()
