r"""External benchmarks, classic CARP: gdb, kshs and Beullens C..F against the known total costs.

Each CARPLIB file is read with its demands and capacity
(:func:`instances.formats.carp.read_carp` with ``capacitated=True``): one machine of
capacity Q = ``CAPACIDAD``, every required edge a line with its ``demanda``, the depot
the one refill site and a stop taking no time (tau = 0). Each trip between two visits
of the depot is one vehicle's route of the classic CARP (unlimited fleet), so

.. math::

    \text{CARP total cost} = s_P + W, \qquad W = \sum_{e \in R} c_e,

with s_P the plan's idle distance (detours to the depot included) and W the sum of the
required edges' costs (:attr:`instances.formats.carp.CarpData.required_cost`, the plan's
work distance). With unit speeds this is also the plan's time value, which each row checks.

Per instance, one campaign task (:mod:`reports.campaign`), run like a user would:

* the plan: ``edvrp.solve(instance, "distance", "memetic", time_limit=T, seed=s)`` with
  ``MemeticParams(iterations=None)`` (the search runs for the whole budget instead of its
  default 3000 offspring); its total cost is compared with the ``CARP_total_cost`` value of
  ``known_values.csv`` (the optimum, or for the 9 open Beullens instances the best known
  upper bound); *gap* = (ours - known) / known; *time to best* = the memetic statistics'
  ``time_to_best_s``;
* the root bound: the trip covering LP :func:`models.trips.trip_bound` (column generation
  with rounded capacity and odd-cut inequalities, stopped at ``--bound-time-limit``; a stopped
  run gives its Lagrangian bound, which may be weak or negative), plus W; *bound gap* =
  (known - bound) / known; *proven* = our plan's total equals the bound rounded up (the plan
  is optimal, shown by our own plan and bound alone, in the memetic budget plus the bound's time);
* with ``--branch-time-limit``, where the plan is above the rounded root bound: branch and price
  (:func:`models.trips.trip_branch_and_bound`, the plan's value as the upper bound), whose bound
  may prove the plan optimal too.

Beullens C/D and E/F share their graphs and differ in capacity, so all 100 files are solved.

Usage::

    python -m reports.studies.external_carp --families gdb,kshs --time-limit 10 --bound-time-limit 30 \
        --branch-time-limit 240 --processes 1
    python -m reports.studies.external_carp --families beullens --time-limit 5 --bound-time-limit 2 --processes 1
    python -m reports.studies.external_carp --time-limit 60 --processes 1     # the issue's budget (over 2 h)
    python -m reports.studies.external_carp --markdown-only                   # rebuild the section from the CSV

The section is written into ``reports/external.md`` between the markers
``<!-- external_carp:begin -->`` and ``<!-- external_carp:end -->`` (appended when absent);
the rest of that file is left as it is.
"""

from __future__ import annotations

import argparse
import csv
import logging
import math
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from reports import REPORTS_DIR
from reports.campaign import add_campaign_args, campaign_kwargs, read_rows, run_campaign

log = logging.getLogger(__name__)

ROOT = REPORTS_DIR.parent
DATA = ROOT.parent / "shared" / "external"
FAMILIES = {"gdb": "carp_gdb", "kshs": "carp_kshs", "beullens": "carp_beullens"}
SETS = ("gdb", "kshs", "C", "D", "E", "F")
KEY = ["instance", "time_limit", "seed"]
CSV_NAME = "external_carp.csv"
BEGIN, END = "<!-- external_carp:begin -->", "<!-- external_carp:end -->"

#: The issue's targets (measured here at the budgets the rows were run with).
TARGET_BEULLENS_MEAN_GAP = 0.001
TARGET_BEULLENS_MAX_GAP = 0.01
TARGET_BEULLENS_REACHED = 85
TARGET_GDB_BOUND_GAP = 0.02
TARGET_GDB_PROVEN = 15
TARGET_SEEDS_SHARE = 0.95


# -- data ----------------------------------------------------------------------
def known_carp(data: Path) -> dict[str, dict[str, float]]:
    """instance -> {status: value} of the ``CARP_total_cost`` rows (optimal, or best_known and lower_bound)."""
    out: dict[str, dict[str, float]] = {}
    with open(data / "known_values.csv", newline="") as fh:
        for r in csv.DictReader(fh):
            if r["problem"] == "CARP_total_cost":
                out.setdefault(r["instance"], {})[r["status"]] = float(r["value"])
    return out


def natural(name: str) -> tuple[str, int]:
    """Sort key: gdb2 before gdb10, C01 before D01."""
    head = name.rstrip("0123456789")
    return head, int(name[len(head):] or 0)


def set_of(family: str, name: str) -> str:
    """The report's set: gdb, kshs, or the Beullens letter C, D, E, F."""
    return name[0] if family == "beullens" else family


def instance_files(data: Path, family: str) -> list[Path]:
    """The family's .dat files in natural order."""
    return sorted((data / FAMILIES[family]).glob("*.dat"), key=lambda p: natural(p.stem))


# -- worker ----------------------------------------------------------------------
class KnownValueStop:
    """A progress sink that stops the search once its plan reaches the known value (``--stop-at-known``).

    The search runs with its full time limit, so up to that moment it does exactly what a run of the
    whole budget does (same seed, same limit); a plan at the known optimum cannot improve, so the
    row's *reached* verdict and time to best are those of the full run, without its idle remainder.
    A run that never reaches the known value runs its whole budget.
    """

    def __init__(self, idle_target: float) -> None:
        self.idle_target = idle_target
        self.stopped = False

    def report(self, value: float | None = None, bound: float | None = None) -> None:
        if value is not None and value <= self.idle_target + 1e-6:
            from instances.stopping import request_interrupt

            self.stopped = True
            request_interrupt()


def carp_worker(task: dict) -> list[dict]:
    """One instance: the memetic plan's CARP total cost and the trip LP bound beside the known value."""
    import edvrp
    from heuristics.params import MemeticParams
    from instances.evaluate import evaluate
    from instances.formats.carp import load_carp
    from instances.progress import installed
    from instances.stopping import Deadline, clear_interrupt
    from models.trips import trip_bound

    data = load_carp(task["file"])
    inst = data.to_instance(1, capacitated=True)
    W = float(data.required_cost)
    load = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    known = task["known"]
    sink = KnownValueStop(known - W) if task.get("stop_at_known") else None
    try:
        with installed(sink):
            res = edvrp.solve(inst, "distance", "memetic", params=MemeticParams(iterations=None),
                              time_limit=task["time_limit"], seed=task["seed"])
    finally:
        clear_interrupt()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    ev = evaluate(inst, res.solution)
    total = ev.values["distance"] + W
    if abs(ev.values["time"] - total) > 1e-6 * max(1.0, total):
        raise RuntimeError(f"{task['instance']}: time {ev.values['time']} != idle + required cost {total}")
    bound_total = bound_converged = None
    bound_s = 0.0
    if task["bound_time_limit"] > 0:
        b0 = time.perf_counter()
        tb = trip_bound(inst, "distance", Deadline(task["bound_time_limit"]))
        bound_s = time.perf_counter() - b0
        bound_total = None if tb.bound is None else tb.bound + W
        bound_converged = tb.converged
    branch_total = None
    branch_nodes = None
    branch_s = 0.0
    if task.get("branch_time_limit", 0) > 0 and bound_total is not None and bound_converged \
            and math.ceil(bound_total - 1e-6) < total - 1e-6:
        from models.trips import trip_branch_and_bound

        b0 = time.perf_counter()
        bb = trip_branch_and_bound(inst, "distance", Deadline(task["branch_time_limit"]),
                                   upper=ev.values["distance"], integral=True)
        branch_s = time.perf_counter() - b0
        branch_total = None if bb.bound is None else bb.bound + W
        branch_nodes = bb.nodes
    return [{
        "set": task["set"], "family": task["family"], "lines": inst.n_lines, "capacity": float(inst.capacity[0]),
        "demand": float(inst.demand.sum()), "required_cost": W, "known": known, "known_status": task["known_status"],
        "known_lb": task.get("known_lb"),
        "idle": ev.values["distance"], "ours": total, "trips": 1 + (0 if ev.stops is None else int(ev.stops.sum())),
        "reached": total <= known + 1e-6, "gap": (total - known) / known,
        "status": res.status.value, "time_to_best_s": round(res.stats.time_to_best_s, 3),
        "iterations": res.stats.iterations, "wall_s": round(wall, 3), "cpu_s": round(cpu, 3),
        "bound": bound_total, "bound_converged": bound_converged, "bound_s": round(bound_s, 3),
        "bound_time_limit": task["bound_time_limit"],
        "branch_bound": branch_total, "branch_nodes": branch_nodes, "branch_s": round(branch_s, 3),
        "branch_time_limit": task.get("branch_time_limit", 0.0),
        "bound_gap": None if bound_total is None else (known - bound_total) / known,
        "load_avg_1m": round(load, 2), "stopped_at_known": bool(sink is not None and sink.stopped),
    }]


# -- markdown ----------------------------------------------------------------------
def _pct(x: float | None, nd: int = 2) -> str:
    return "" if x is None or not math.isfinite(x) else f"{100 * x:.{nd}f}"


def _num(v: Any) -> str:
    if v is None or v == "":
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{int(v)}" if v.is_integer() else f"{v:.1f}"
    return str(v)


def rounded_bound(r: dict) -> float | None:
    """The row's bound, at least the required cost, rounded up (every CARPLIB cost is an integer); None without one."""
    b = r.get("bound")
    if b is None or not math.isfinite(b):
        return None
    return float(math.ceil(max(b, r["required_cost"]) - 1e-6))  # idle >= 0: a stopped run's bound may be below


def bound_gap(r: dict) -> float | None:
    """(known - rounded bound) / known; None without a bound."""
    b = rounded_bound(r)
    return None if b is None else (r["known"] - b) / r["known"]


def branch_bound(r: dict) -> float | None:
    """The row's branch-and-price bound rounded up (None when it was not run)."""
    b = r.get("branch_bound")
    if b is None or b == "" or not math.isfinite(b):
        return None
    return float(math.ceil(b - 1e-6))


def proven(r: dict) -> bool:
    """Our plan's total equals the row's rounded root or branch-and-price bound: optimal by our own plan and bound."""
    b = max((v for v in (rounded_bound(r), branch_bound(r)) if v is not None), default=None)
    return b is not None and r["ours"] <= b + 1e-6


def summarise(rows: list[dict]) -> dict[str, Any]:
    """Counts and means of a group of rows (one set at one budget)."""
    gaps = [r["gap"] for r in rows]
    opt = [r for r in rows if r["known_status"] == "optimal"]
    bgaps = [g for r in rows if r.get("bound_converged") and (g := bound_gap(r)) is not None]
    return {
        "n": len(rows), "optimal": len(opt), "reached": sum(bool(r["reached"]) for r in rows),
        "reached_optimal": sum(bool(r["reached"]) for r in opt),
        "mean_gap": statistics.fmean(gaps) if gaps else None, "max_gap": max(gaps) if gaps else None,
        "median_ttb": statistics.median(r["time_to_best_s"] for r in rows) if rows else None,
        "max_ttb": max(r["time_to_best_s"] for r in rows) if rows else None,
        "bound_n": len(bgaps), "bound_converged": sum(bool(r.get("bound_converged")) for r in rows),
        "proven": sum(proven(r) for r in rows),
        "max_proof_s": max(((r.get("wall_s") or r["time_limit"]) + (r.get("bound_s") or 0.0)
                            + (r.get("branch_s") or 0.0) for r in rows
                            if proven(r)), default=None),
        "mean_bound_gap": statistics.fmean(bgaps) if bgaps else None,
        "max_bound_gap": max(bgaps) if bgaps else None,
        "load": statistics.fmean(r["load_avg_1m"] for r in rows) if rows else None,
    }


def section(rows: list[dict], command: str) -> list[str]:
    """Markdown lines of the classic CARP section (every budget and seed present in ``rows``)."""
    ok = [r for r in rows if not r.get("error")]
    errors = [r for r in rows if r.get("error")]
    order = {s: i for i, s in enumerate(SETS)}
    first_set: dict[tuple[float, int], int] = {}
    for r in ok:  # budgets in the order of their first set (gdb, kshs, then Beullens)
        b = (r["time_limit"], r["seed"])
        first_set[b] = min(first_set.get(b, 9), order.get(r["set"], 9))
    budgets = sorted(first_set, key=lambda b: (first_set[b], -b[0], b[1]))  # the largest budget first
    # a budget run on several seeds: the lowest seed gets the tables, the others a summary (seeds_summary)
    lowest = {tl: min(sd for t, sd in budgets if t == tl) for tl, _ in budgets}
    several = {tl for tl in lowest if sum(1 for t, _ in budgets if t == tl) > 1}
    budgets = [b for b in budgets if b[1] == lowest[b[0]]]
    out = [BEGIN, "## Classic CARP (capacitated, one machine, refills at the depot, tau = 0)", "",
           "Generated by `reports/studies/external_carp.py` from `external_carp.csv` (do not edit by hand). "
           "Each CARPLIB file is read with its demands and capacity (`read_carp(path, 1, capacitated=True)`, "
           "`edvrp import carp`): one machine of capacity `CAPACIDAD`, the depot the one refill site, a stop "
           "taking no time, so each trip from the depot back is one vehicle of the classic CARP and "
           "**total cost = idle distance + the sum of the required edges' costs** (with unit speeds also the "
           "plan's time value, checked per row). The plan is "
           "`edvrp.solve(instance, \"distance\", \"memetic\", params=MemeticParams(iterations=None), "
           "time_limit=T, seed=s)`, run one solve at a time (one thread each). *known* = the `CARP_total_cost` "
           "of `../shared/external/known_values.csv`: the optimum, or for the 9 open Beullens instances the "
           "best known upper bound; *reached* = ours <= known; *gap* = (ours - known) / known; *time to best* = "
           "the memetic statistics' `time_to_best_s`. *Bound* = the trip covering LP "
           "(`models.trips.trip_bound`: ng-route pricing, rounded capacity and odd-cut inequalities; stopped at "
           "the bound time limit: a stopped run gives its Lagrangian "
           "bound, often weak or negative) + the required cost, at least the required cost, rounded up (every cost "
           "is an integer); *bound gap* = (known - bound) / known, the root gap of the bound (no branching); the "
           "mean and max bound gaps are over the converged bounds only; *proven* = our plan equals the rounded "
           "bound (optimal by our own plan and bound, in the budget plus the bound's time). Rows with "
           "`stopped_at_known` ran with `--stop-at-known`: the search, given the whole budget, was stopped once its "
           "plan reached the known value (up to then it does exactly what the whole budget's run does, and such a "
           "plan cannot improve), so *reached* and *time to best* are those of the whole budget.", ""]
    for tl, seed in budgets:
        group = [r for r in ok if r["time_limit"] == tl and r["seed"] == seed]
        btl = sorted({r["bound_time_limit"] for r in group})
        out += [f"### Budget {_num(tl)} s per instance, seed {seed}", "",
                "| set | instances | proven optima | reached known | reached proven optimum | mean gap % "
                "| max gap % | median time to best s | max time to best s | bound converged | mean bound gap % "
                "| max bound gap % | mean load avg |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        by_set: dict[str, list[dict]] = {}
        for r in group:
            by_set.setdefault(r["set"], []).append(r)
        stats = {}
        for s in sorted(by_set, key=lambda s: order.get(s, 9)):
            st = stats[s] = summarise(by_set[s])
            out.append(f"| {s} | {st['n']} | {st['optimal']} | {st['reached']} | {st['reached_optimal']} "
                       f"| {_pct(st['mean_gap'], 3)} | {_pct(st['max_gap'])} | {st['median_ttb']:.1f} "
                       f"| {st['max_ttb']:.1f} | {st['bound_converged']} of {st['n']} "
                       f"| {_pct(st['mean_bound_gap'])} | {_pct(st['max_bound_gap'])} | {st['load']:.1f} |")
        beul = [r for r in group if r["family"] == "beullens"]
        out += ["", f"Bound time limit: {', '.join(_num(b) for b in btl)} s per instance. Load average "
                "(1 min, at the start of each solve, on a shared 2-core machine): "
                f"{min(r['load_avg_1m'] for r in group):.1f} to {max(r['load_avg_1m'] for r in group):.1f}; the "
                f"solves got {100 * _cpu_share(group):.0f} % of a core on average (CPU s / wall s). The best plan "
                f"was found in the last fifth of the budget on {sum(r['time_to_best_s'] >= 0.8 * tl for r in group)} "
                f"of {len(group)} instances (there the search may still have been improving).", ""]
        out += _targets(tl, stats, summarise(beul) if beul else None)
        out += ["| instance | L | Q | required cost | known | status | ours | gap % | time to best s "
                "| bound | bound gap % | branch-and-price bound | nodes | proven |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in sorted(group, key=lambda r: (order.get(r["set"], 9), natural(r["instance"]))):
            out.append(f"| {r['instance']} | {r['lines']} | {_num(r['capacity'])} | {_num(r['required_cost'])} "
                       f"| {_num(r['known'])} | {r['known_status']} | {_num(r['ours'])} | {_pct(r['gap'])} "
                       f"| {r['time_to_best_s']:.1f} | {_num(rounded_bound(r))} | {_pct(bound_gap(r))} "
                       f"| {_num(branch_bound(r))} | {_num(r.get('branch_nodes'))} | {_num(proven(r))} |")
        out.append("")
        if tl in several:
            out += seeds_summary([r for r in ok if r["time_limit"] == tl], tl)
    if errors:
        out += [f"Failed tasks: {len(errors)}", ""] + [f"* {r['instance']}: {r['error']}" for r in errors] + [""]
    out += ["Reproduce (this section was last written by "
            f"`{command}`). At the issue's budget (60 s, the rows above, each run at `nice -n -10` beside other "
            "jobs): `python -m reports.studies.external_carp --families gdb,kshs --time-limit 60 --seed 1 "
            "--bound-time-limit 30 --branch-time-limit 120 --stop-at-known --processes 1`, the same with "
            "`--seed 2` ... `--seed 5 --bound-time-limit 0`, and `--families beullens --time-limit 60 "
            "--bound-time-limit 0 --stop-at-known --processes 1` (each into its own `--out DIR`, the CSVs merged). "
            "The 10 s and 5 s rows: `--families gdb,kshs --time-limit 10 --bound-time-limit 30 "
            "--branch-time-limit 240 --processes 1` and `--families beullens --time-limit 5 --bound-time-limit 2 "
            "--processes 1`.", "", END]
    return out


def seeds_summary(rows: list[dict], tl: float) -> list[str]:
    """Markdown lines: per set, how many (instance, seed) runs of budget ``tl`` reached the proven optimum."""
    order = {s: i for i, s in enumerate(SETS)}
    seeds = sorted({r["seed"] for r in rows})
    out = [f"#### Over seeds {', '.join(str(s) for s in seeds)} at {_num(tl)} s", "",
           "| set | instances | seeds | runs on proven optima | reached the proven optimum | share | "
           "instances missed on some seed |", "|---|---|---|---|---|---|---|"]
    by_set: dict[str, list[dict]] = {}
    for r in rows:
        by_set.setdefault(r["set"], []).append(r)
    for name in sorted(by_set, key=lambda x: order.get(x, 9)):
        set_seeds = {r["seed"] for r in by_set[name]}
        if len(set_seeds) < 2:  # run on one seed only: its table above says it all
            continue
        runs = [r for r in by_set[name] if r["known_status"] == "optimal"]
        hit = [r for r in runs if r["reached"]]
        missed = sorted({r["instance"] for r in runs if not r["reached"]}, key=natural)
        share = len(hit) / len(runs) if runs else float("nan")
        out.append(f"| {name} | {len({r['instance'] for r in by_set[name]})} | {len(set_seeds)} | {len(runs)} "
                   f"| {len(hit)} | {100 * share:.1f} % | {', '.join(missed) or '-'} |")
    out += ["", f"Target (gdb and kshs): the proven optimum on >= {100 * TARGET_SEEDS_SHARE:.0f} % of the runs over "
            "the seeds.", ""]
    return out


def _cpu_share(rows: list[dict]) -> float:
    """Total CPU seconds over total wall seconds of the rows' solves (nan without timings)."""
    wall = sum(r.get("wall_s") or 0.0 for r in rows)
    return sum(r.get("cpu_s") or 0.0 for r in rows) / wall if wall else float("nan")


def _targets(tl: float, stats: dict[str, dict], beul: dict | None) -> list[str]:
    """The issue's targets against the measured numbers of one budget."""
    def yes(ok: bool) -> str:
        return "met" if ok else "**not met**"

    rows = []
    for s in ("gdb", "kshs"):
        if s in stats:
            st = stats[s]
            rows.append(f"| {s}: the proven optimum reached on every instance | {st['reached_optimal']} of "
                        f"{st['optimal']} | {yes(st['reached_optimal'] == st['optimal'] == st['n'])} |")
    if beul:
        rows.append(f"| Beullens: mean gap <= 0.1 % | {_pct(beul['mean_gap'], 3)} % "
                    f"| {yes(beul['mean_gap'] <= TARGET_BEULLENS_MEAN_GAP + 1e-12)} |")
        rows.append(f"| Beullens: max gap <= 1 % | {_pct(beul['max_gap'])} % "
                    f"| {yes(beul['max_gap'] <= TARGET_BEULLENS_MAX_GAP + 1e-12)} |")
        rows.append(f"| Beullens: >= 85 of 91 proven values reached | {beul['reached_optimal']} of "
                    f"{beul['optimal']} | {yes(beul['reached_optimal'] >= TARGET_BEULLENS_REACHED)} |")
    if "gdb" in stats and stats["gdb"]["mean_bound_gap"] is not None:
        g = stats["gdb"]
        rows.append(f"| gdb: mean root gap of the bound <= 2 % | {_pct(g['mean_bound_gap'])} % "
                    f"| {yes(g['mean_bound_gap'] <= TARGET_GDB_BOUND_GAP)} |")
        slowest = "" if g["max_proof_s"] is None else f", each within {g['max_proof_s']:.0f} s"
        rows.append(f"| gdb: >= 15 of 23 optima proven within 300 s each (our plan = root or branch-and-price bound) "
                    f"| {g['proven']} of {g['n']}{slowest} "
                    f"| {yes(g['proven'] >= TARGET_GDB_PROVEN and (g['max_proof_s'] or 0) <= 300)} |")
    if not rows:
        return []
    intro = ("The issue's targets, at its budget of 60 s per instance:" if tl == 60 else
             f"The issue's targets are set at 60 s per instance; **these rows ran at {_num(tl)} s**, so they are "
             "measured at this budget only:")
    return [intro, "", "| target | measured | at this budget |", "|---|---|---|"] + rows + [""]


def write_section(md_path: Path, rows: list[dict], command: str) -> Path:
    """Put the section into ``md_path`` between the markers (replacing an old one; appended when absent)."""
    text = md_path.read_text() if md_path.exists() else "# External benchmarks (CARPLIB gdb, kshs, Beullens)\n"
    new = "\n".join(section(rows, command))
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        tail = rest.split(END, 1)[1]
        text = head + new + tail
    else:
        text = text.rstrip("\n") + "\n\n" + new + "\n"
    md_path.write_text(text)
    return md_path


# -- main ------------------------------------------------------------------------------
def tasks_for(data: Path, families: list[str], names: str | None, time_limit: float, seed: int,
              bound_time_limit: float, branch_time_limit: float = 0.0) -> list[dict]:
    """One task per selected file with its known value (files without a CARP_total_cost are skipped)."""
    known = known_carp(data)
    want = set(names.split(",")) if names else None
    out = []
    for fam in families:
        if fam not in FAMILIES:
            raise SystemExit(f"external_carp: family {fam!r} is not one of {', '.join(FAMILIES)}")
        for f in instance_files(data, fam):
            if want is not None and f.stem not in want:
                continue
            kv = known.get(f.stem, {})
            if "optimal" in kv:
                value, status = kv["optimal"], "optimal"
            elif "best_known" in kv:
                value, status = kv["best_known"], "best_known"
            else:
                log.warning("%s: no CARP_total_cost in known_values.csv; skipped", f.stem)
                continue
            out.append({"instance": f.stem, "time_limit": time_limit, "seed": seed, "family": fam,
                        "set": set_of(fam, f.stem), "file": str(f), "known": value, "known_status": status,
                        "known_lb": kv.get("lower_bound", value), "bound_time_limit": bound_time_limit,
                        "branch_time_limit": branch_time_limit})
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, default=DATA, help=f"the shared external data (default {DATA})")
    p.add_argument("--families", default="gdb,kshs,beullens", help="comma list of gdb, kshs, beullens")
    p.add_argument("--instances", default=None, help="comma list of instance names (default: all of the families)")
    p.add_argument("--time-limit", type=float, default=60.0, help="seconds of memetic search per instance (default 60)")
    p.add_argument("--seed", type=int, default=1, help="the memetic seed (default 1)")
    p.add_argument("--bound-time-limit", type=float, default=10.0,
                   help="seconds of the trip LP bound per instance (default 10; 0 = no bound)")
    p.add_argument("--branch-time-limit", type=float, default=0.0,
                   help="seconds of branch and price (models.trips.trip_branch_and_bound) per instance whose plan "
                        "is above its rounded root bound (default 0 = none)")
    p.add_argument("--stop-at-known", action="store_true",
                   help="stop a search once its plan reaches the known value (the verdict of the whole budget, "
                        "sooner); a run that does not reach it runs its whole budget")
    p.add_argument("--markdown", type=Path, default=None, help="the report to write the section into "
                   "(default OUT/external.md)")
    p.add_argument("--markdown-only", action="store_true", help="only rebuild the section from the CSV")
    add_campaign_args(p, default_out=ROOT / "reports")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    out_dir = Path(args.out)
    kw = campaign_kwargs(args, CSV_NAME)
    csv_path = kw.pop("csv_path")
    md_path = args.markdown or out_dir / "external.md"
    command = "python -m reports.studies.external_carp " + " ".join(argv if argv is not None else sys.argv[1:])
    if not args.markdown_only:
        families = [f.strip() for f in args.families.split(",") if f.strip()]
        tasks = tasks_for(args.data, families, args.instances, args.time_limit, args.seed, args.bound_time_limit,
                          args.branch_time_limit)
        for t in tasks:
            t["stop_at_known"] = args.stop_at_known
        run_campaign(tasks, carp_worker, csv_path, KEY, desc="external carp", **kw)
    rows = read_rows(csv_path) if csv_path.exists() else []
    print(f"wrote {write_section(md_path, rows, command)}")
    return 0


if __name__ == "__main__":
    from reports.campaign import run_main

    sys.exit(run_main(main))
