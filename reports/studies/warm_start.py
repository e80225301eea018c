"""Warm-start study: the MIP and the routing model with and without OGA's plan as the start.

For each farm and objective, one task runs OGA (the paper's configuration, seeded), then
four solves with ``record_progress=True``: the MIP and the routing model, each cold (no
start) and warm (OGA's plan as the start), with the same time limit per solver. Each row
records

* ``first_plan_s``: seconds from the solver's call to its first plan: the start itself
  (warm); cold, the MIP's own nearest-neighbour plan (built before HiGHS starts), or
  OR-Tools' first solution; ``first_plan_total_s`` adds OGA's run time for warm runs
  (the start has to be computed first);
* ``reach_start_s``: seconds until the solver's best plan was at least as good as OGA's
  (cold runs: never, if it did not get there in the limit; warm runs: the start);
* ``optimal_s``: the run time when the MIP proved optimality (None otherwise);
* ``value`` (the returned plan re-scored by the evaluator), ``bound``/``gap`` (MIP), the
  status, and ``progress`` (the solver's improvement trace, JSON).

The markdown compares warm and cold runs of the same solver on the same farm and
objective: median time to the first plan, median time for a cold run to match OGA's
value, median final value ratio warm / cold, share of cases where the start helped (lower
final value), hurt (higher), or tied, share of runs whose plan beat OGA's and (warm) the
median time to the first better plan (:func:`beat_time`, from the stored trace); for the
MIP also the median gap and the share proven optimal.

Farms
-----
* mid-size: one rectangular field with N lines (``generate_instance(lines=N, ...)``),
  N in 15..25, random machines;
* paper-size: the paper-like generator (``generate_instance(fields=F, machines=M,
  seed=S)``, about 40 lines), seeds as in :mod:`reports.studies.paper_tables`.

Sizes: quick (default) 6 mid-size + 4 paper-size farms, MIP 20 s, routing 5 s;
``--full`` 20 + 15 farms, MIP 120 s, routing 30 s. Resumable (rows in the CSV are kept)::

    .venv/bin/python -m reports.studies.warm_start                 # -> reports/warm_start.{csv,md}
    .venv/bin/python -m reports.studies.warm_start --full          # -> reports/warm_start_full.{csv,md}
    .venv/bin/python -m reports.studies.warm_start --report-only   # markdown from the CSV

Timings are wall-clock on whatever machine runs it; under contention (other jobs on the
cores) the solvers do less work within their limits, so the numbers are pessimistic.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import statistics
import sys
from typing import Any

import edvrp
from heuristics.params import MemeticParams, OGAParams
from instances.generate.generator import PUBLIC_SIDE, generate_instance
from instances.instance import Instance
from instances.objectives import OBJECTIVES
from instances.result import Result, Status
from models.mip import MipParams
from models.routing_params import RoutingParams
from reports import REPORTS_DIR
from reports.campaign import add_campaign_args, campaign_kwargs, read_rows, run_campaign
from reports.campaign.provenance import code_version
from reports.campaign.tables import markdown_table, publish

log = logging.getLogger(__name__)

KEY = ("farm", "objective")
SOLVERS = ("mip", "routing")
STARTS = ("cold", "warm")
#: Relative tolerance under which two plan values count as equal.
TIE = 1e-9

#: quick sizes: (lines, machines, seed) of the mid-size farms, (fields, machines, rep) paper-size.
QUICK_MID = ((15, 3, 0), (17, 4, 1), (19, 3, 2), (21, 5, 3), (23, 4, 4), (25, 3, 5))
QUICK_PAPER = ((1, 3, 0), (2, 5, 0), (4, 5, 0), (6, 7, 0))
QUICK_LIMITS = {"mip": 20.0, "routing": 5.0}
FULL_LIMITS = {"mip": 120.0, "routing": 30.0}


def full_farms() -> tuple[tuple, tuple]:
    """``--full`` farms: 20 mid-size (lines 15..25, machines 3..5), 15 paper-size (one per cell)."""
    mid = tuple((15 + (i % 11), 3 + (i % 3), i) for i in range(20))
    paper = tuple((f, m, 0) for f in (1, 2, 3, 4, 6) for m in (3, 5, 7))
    return mid, paper


def paper_seed(fields: int, machines: int, rep: int) -> int:
    """Generator seed of a paper-size farm (the convention of :mod:`reports.studies.paper_tables`)."""
    return fields * 1_000_000 + machines * 100_000 + rep


def make_tasks(mid: tuple, paper: tuple, limits: dict[str, float], oga: dict[str, int],
               objectives: tuple[str, ...] = OBJECTIVES, start: str = "oga") -> list[dict]:
    """One task per (farm, objective); ``start``: the heuristic whose plan is the warm start (oga, memetic)."""
    farms = [{"farm": f"mid-l{n}-m{m}-s{s}", "kind": "mid", "lines": n, "fields": None,
              "machines": m, "seed": s} for n, m, s in mid]
    farms += [{"farm": f"paper-f{f}-m{m}-r{r}", "kind": "paper", "lines": None, "fields": f,
               "machines": m, "seed": paper_seed(f, m, r)} for f, m, r in paper]
    return [{**farm, "objective": obj, "mip_limit": float(limits["mip"]),
             "routing_limit": float(limits["routing"]), "population": int(oga["population"]),
             "generations": int(oga["generations"]), "start_method": start}
            for farm in farms for obj in objectives]


#: The memetic search's budget as a start (offspring; reproducible, about a second on paper-size farms).
MEMETIC_START_ITERATIONS = 500


def start_plan(inst: Instance, obj: str, task: dict) -> Result:
    """The warm start: OGA (the paper's configuration) or the memetic search (500 offspring), seeded."""
    if task.get("start_method", "oga") == "memetic":
        return edvrp.solve(inst, obj, "memetic", params=MemeticParams(iterations=MEMETIC_START_ITERATIONS),
                           seed=task["seed"])
    return edvrp.solve(inst, obj, "oga", params=OGAParams(population=task["population"],
                                                          generations=task["generations"]), seed=task["seed"])


def task_instance(task: dict) -> Instance:
    """The farm of a task."""
    if task["kind"] == "mid":
        return generate_instance(lines=task["lines"], machines=task["machines"], seed=task["seed"])
    return generate_instance(fields=task["fields"], machines=task["machines"], seed=task["seed"],
                             sides=PUBLIC_SIDE)


def reach_time(progress: list, target: float) -> float | None:
    """First time in a progress trace at which a value <= ``target`` (relative tolerance TIE)."""
    for event in progress:
        if event[2] is not None and event[2] <= target * (1 + TIE) + TIE:
            return float(event[0])
    return None


def beat_time(progress: list | str, target: float) -> float | None:
    """First time in a progress trace (list or its JSON) at which a value < ``target`` (beyond TIE)."""
    if isinstance(progress, str):
        progress = json.loads(progress)
    for event in progress or []:
        if event[2] is not None and event[2] < target * (1 - TIE):
            return float(event[0])
    return None


SEARCH_EVENTS = ("incumbent", "plan", "solution")


def search_time(progress: list | str) -> float | None:
    """Time of the first plan the solver's search found (not the start or the MIP's greedy plan).

    Traces list improvements only, so for the MIP this is its first plan better than its
    nearest-neighbour plan; for routing, its first solution.
    """
    if isinstance(progress, str):
        progress = json.loads(progress)
    for event in progress or []:
        if event[1] in SEARCH_EVENTS:
            return float(event[0])
    return None


def run_task(task: dict) -> list[dict]:
    """OGA, then MIP and routing cold and warm on one farm and objective: four rows."""
    inst = task_instance(task)
    obj = task["objective"]
    start = start_plan(inst, obj, task)
    v0 = start.value
    base = {"farm": task["farm"], "objective": obj, "kind": task["kind"], "n_lines": inst.n_lines,
            "machines": inst.n_machines, "oga_value": v0, "oga_s": start.runtime_s, "code": code_version(),
            "start_method": task.get("start_method", "oga")}
    rows = []
    for solver in SOLVERS:
        limit = task[f"{solver}_limit"]
        for mode in STARTS:
            ws = start.solution if mode == "warm" else None
            params = (MipParams if solver == "mip" else RoutingParams)(record_progress=True)
            sol = edvrp.solve(inst, obj, solver, params=params, time_limit=limit, warm_start=ws)
            rows.append(_row(base, solver, mode, limit, sol, obj, v0))
    return rows


def _row(base: dict, solver: str, mode: str, limit: float, sol: Result, obj: str, v0: float) -> dict:
    st = sol.stats
    prog = [list(e) for e in (st.progress or ())]
    first = st.first_plan_s
    optimal = sol.status is Status.OPTIMAL
    return {**base, "solver": solver, "start": mode, "time_limit": limit,
            "value": sol.value, "ratio_to_oga": sol.value / v0 if v0 else None,
            "status": sol.status.value, "bound": sol.bound, "gap": sol.gap,
            "runtime_s": sol.runtime_s, "first_plan_s": first,
            "first_plan_total_s": None if first is None else first + (base["oga_s"] if mode == "warm" else 0.0),
            "reach_start_s": reach_time(prog, v0), "optimal_s": sol.runtime_s if optimal else None,
            "warm_start_accepted": sol.warm_start_accepted,
            "plan_source": getattr(st, "plan_source", None) or getattr(st, "routing_status", None), "progress": prog}


# ------------------------------------------------------------------------------------------------
# report (from the CSV rows)
# ------------------------------------------------------------------------------------------------
def _median(xs: list) -> float | None:
    xs = [x for x in xs if x is not None and not (isinstance(x, float) and math.isnan(x))]
    return statistics.median(xs) if xs else None


def pairs(rows: list[dict]) -> dict[tuple, dict[str, dict]]:
    """(kind, solver, farm, objective) -> {"cold": row, "warm": row} for complete pairs."""
    out: dict[tuple, dict[str, dict]] = {}
    for r in rows:
        if r.get("error") or r.get("solver") is None:
            continue
        out.setdefault((r["kind"], r["solver"], r["farm"], r["objective"]), {})[r["start"]] = r
    return {k: v for k, v in out.items() if set(v) == set(STARTS)}


def summarise(rows: list[dict]) -> list[dict]:
    """One summary row per (farm kind, solver, objective or 'all')."""
    groups: dict[tuple, list[dict[str, dict]]] = {}
    for (kind, solver, _, obj), p in pairs(rows).items():
        groups.setdefault((kind, solver, obj), []).append(p)
        groups.setdefault((kind, solver, "all"), []).append(p)
    order = {o: i for i, o in enumerate(OBJECTIVES + ("all",))}
    out = []
    for (kind, solver, obj) in sorted(groups, key=lambda g: (g[0] != "mid", g[1], order[g[2]])):
        ps = groups[(kind, solver, obj)]
        c = [p["cold"] for p in ps]
        w = [p["warm"] for p in ps]
        n = len(ps)
        better = sum(x["value"] < y["value"] * (1 - TIE) for x, y in zip(w, c))
        worse = sum(x["value"] > y["value"] * (1 + TIE) for x, y in zip(w, c))
        row = {
            "kind": kind, "solver": solver, "objective": obj, "cases": n,
            "lines": f"{min(r['n_lines'] for r in c)}-{max(r['n_lines'] for r in c)}",
            "cold_plan_share": sum(r["first_plan_s"] is not None for r in c) / n,
            "cold_first_s": _median([r["first_plan_s"] for r in c]),
            "cold_search_share": sum(search_time(r.get("progress")) is not None for r in c) / n,
            "cold_search_s": _median([search_time(r.get("progress")) for r in c]),
            "warm_first_s": _median([r["first_plan_total_s"] for r in w]),
            "cold_reach_share": sum(r["reach_start_s"] is not None for r in c) / n,
            "cold_reach_s": _median([r["reach_start_s"] for r in c]),
            "ratio": _median([x["value"] / y["value"] for x, y in zip(w, c) if y["value"]]),
            "cold_beats": sum(r["value"] < r["oga_value"] * (1 - TIE) for r in c) / n,
            "warm_beats": sum(r["value"] < r["oga_value"] * (1 - TIE) for r in w) / n,
            "warm_beat_s": _median([beat_time(r.get("progress"), r["oga_value"]) for r in w]),
            "cold_vs_oga": _median([r["ratio_to_oga"] for r in c]),
            "warm_vs_oga": _median([r["ratio_to_oga"] for r in w]),
            "helped": better / n, "tied": (n - better - worse) / n, "hurt": worse / n,
        }
        if solver == "mip":
            row.update({
                "cold_gap": _median([r["gap"] for r in c]), "warm_gap": _median([r["gap"] for r in w]),
                "cold_opt": sum(r["status"] == "optimal" for r in c) / n,
                "warm_opt": sum(r["status"] == "optimal" for r in w) / n,
                "cold_opt_s": _median([r["optimal_s"] for r in c]),
                "warm_opt_s": _median([r["optimal_s"] for r in w]),
            })
        out.append(row)
    return out


COMMON = [("kind", "farms"), "lines", "objective", "cases",
          ("cold_plan_share", "cold: has a plan"), ("cold_first_s", "cold: 1st plan (s)"),
          ("cold_search_share", "cold: search found a plan"), ("cold_search_s", "cold: 1st search plan (s)"),
          ("warm_first_s", "warm: 1st plan incl. OGA (s)"),
          ("cold_reach_share", "cold reaches OGA"), ("cold_reach_s", "cold: time to OGA's value (s)"),
          ("cold_vs_oga", "cold/OGA"), ("warm_vs_oga", "warm/OGA"), ("ratio", "warm/cold"),
          ("cold_beats", "cold beats OGA"), ("warm_beats", "warm beats OGA"),
          ("warm_beat_s", "warm: time to beat OGA (s)"),
          ("helped", "start helped"), ("tied", "tied"), ("hurt", "start hurt")]
MIP_COLS = [("cold_gap", "cold gap"), ("warm_gap", "warm gap"), ("cold_opt", "cold optimal"),
            ("warm_opt", "warm optimal"), ("cold_opt_s", "cold: time to opt. (s)"),
            ("warm_opt_s", "warm: time to opt. (s)")]
FMT = {"cold_plan_share": ".0%", "cold_search_share": ".0%", "cold_search_s": ".2f", "cold_reach_share": ".0%",
       "helped": ".0%", "tied": ".0%", "hurt": ".0%", "cold_beats": ".0%", "warm_beats": ".0%", "warm_beat_s": ".2f",
       "cold_opt": ".0%", "warm_opt": ".0%", "cold_gap": ".2%", "warm_gap": ".2%",
       "cold_first_s": ".2f", "warm_first_s": ".2f", "cold_reach_s": ".2f", "cold_opt_s": ".1f",
       "warm_opt_s": ".1f", "ratio": ".4f", "cold_vs_oga": ".4f", "warm_vs_oga": ".4f"}


def statement(summary: list[dict]) -> list[str]:
    """The gain in words, from the 'all objectives' summary rows."""
    out = []
    for s in summary:
        if s["objective"] != "all":
            continue
        txt = (f"- **{s['solver']}, {s['kind']}-size farms ({s['cases']} cases)**: cold, the first plan came "
               f"after a median {_fmt(s['cold_first_s'], '.2f')} s"
               + (" (the MIP's nearest-neighbour plan)" if s["solver"] == "mip" else "")
               + f", the search's own first plan in {s['cold_search_share']:.0%} of the cases (median "
               f"{_fmt(s['cold_search_s'], '.2f')} s); the cold run reached OGA's value in {s['cold_reach_share']:.0%} "
               f"(median {_fmt(s['cold_reach_s'], '.2f')} s when it did); warm, the first plan is OGA's "
               f"(median {_fmt(s['warm_first_s'], '.2f')} s including OGA). Final value warm / cold: "
               f"median {_fmt(s['ratio'], '.4f')}; the start helped in {s['helped']:.0%}, tied in "
               f"{s['tied']:.0%}, hurt in {s['hurt']:.0%}. The final plan beat OGA's in {s['cold_beats']:.0%} "
               f"of the cold and {s['warm_beats']:.0%} of the warm runs (warm: median "
               f"{_fmt(s['warm_beat_s'], '.2f')} s to the first better plan).")
        if s["solver"] == "mip":
            txt += (f" Median gap cold {_fmt(s['cold_gap'], '.2%')} vs warm {_fmt(s['warm_gap'], '.2%')}; "
                    f"proven optimal cold {s['cold_opt']:.0%}, warm {s['warm_opt']:.0%}.")
        out.append(txt)
    return out


def _fmt(x: Any, spec: str) -> str:
    return "n/a" if x is None else format(x, spec)


def report(rows: list[dict], title: str, command: str) -> str:
    """The markdown report, generated from the campaign rows alone."""
    summary = summarise(rows)
    done = [r for r in rows if not r.get("error")]
    limits = sorted({(r["solver"], r["time_limit"]) for r in done if r.get("solver")})
    errors = sum(1 for r in rows if r.get("error"))
    lines = [f"# {title}", "",
             f"Reproduce: `{command}` (resumes from the CSV; `--report-only` rebuilds this file from it).", "",
             "Per farm and objective: OGA (paper configuration, seeded) gives the start; the MIP and the "
             "routing model then run cold (no start) and warm (OGA's plan), with the time limits "
             + ", ".join(f"{s} {t:g} s" for s, t in limits) + ". Every value is re-scored by the evaluator. "
             "'1st plan' is the time from the solver's call to its first plan (cold MIP: its nearest-neighbour "
             "plan, built before HiGHS starts; warm: OGA's run time plus the solver's time to take the start); "
             "'1st search plan' is the first plan found by the search itself (MIP: the first HiGHS / cut-loop "
             "plan better than the nearest-neighbour plan; routing: its first solution); 'time to OGA's value' "
             "is when the cold solver's best plan "
             "first matched OGA's; 'warm/cold' is the median ratio of the final values; 'start helped / "
             "hurt' = the warm run ended lower / higher than the cold run. Medians of times are over the "
             "cases where the event happened. Wall-clock times on a shared 2-core machine (pessimistic).", "",
             f"{len(done)} rows, {errors} error rows; code (git commit of the solvers): "
             + ", ".join(sorted({str(r.get("code")) for r in done})) + ".", "", "## The gain", ""]
    lines += statement(summary) + [""]
    for solver in SOLVERS:
        sub = [s for s in summary if s["solver"] == solver]
        if not sub:
            continue
        cols = COMMON + (MIP_COLS if solver == "mip" else [])
        lines += [f"## {solver}", "", markdown_table(sub, cols, floatfmt=FMT, missing="-")]
    return "\n".join(lines).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--full", action="store_true", help="20 mid-size + 15 paper-size farms, MIP 120 s, routing 30 s")
    p.add_argument("--mip-limit", type=float, default=None, metavar="S", help="MIP time limit per run")
    p.add_argument("--routing-limit", type=float, default=None, metavar="S", help="routing time limit per run")
    p.add_argument("--start", choices=["oga", "memetic"], default="oga",
                   help="the heuristic whose plan is the warm start (default oga; memetic: 500 offspring; "
                        "its columns keep the names oga_value/oga_s)")
    p.add_argument("--paper-only", action="store_true", help="only the paper-size farms")
    add_campaign_args(p, default_out=REPORTS_DIR, report_only=True)
    a = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    name = ("warm_start_full" if a.full else "warm_start") + ("_memetic" if a.start == "memetic" else "")
    kw = campaign_kwargs(a, csv_name=f"{name}.csv")
    md_path = kw["csv_path"].with_suffix(".md")
    limits = dict(FULL_LIMITS if a.full else QUICK_LIMITS)
    if a.mip_limit is not None:
        limits["mip"] = a.mip_limit
    if a.routing_limit is not None:
        limits["routing"] = a.routing_limit
    mid, paper = full_farms() if a.full else (QUICK_MID, QUICK_PAPER)
    if a.paper_only:
        mid = ()
    command = ".venv/bin/python -m reports.studies.warm_start" + (" --full" if a.full else "") + \
        (" --start memetic" if a.start == "memetic" else "") + (" --paper-only" if a.paper_only else "") + "".join(
        f" --{k}-limit {getattr(a, k + '_limit'):g}" for k in ("mip", "routing")
        if getattr(a, k + "_limit") is not None)
    if a.report_only:
        rows = read_rows(kw["csv_path"])
    else:
        d = OGAParams()
        tasks = make_tasks(mid, paper, limits, {"population": d.population, "generations": d.generations},
                           start=a.start)
        rows = run_campaign(tasks, run_task, key=KEY, desc=name, **kw)
    label = "OGA" if a.start == "oga" else "memetic"
    title = f"Warm-starting the MIP and the routing model from {label}" + (" (full size)" if a.full else " (quick)")
    text = report(rows, title, command)
    if label != "OGA":  # the report names the start OGA; here the start is the memetic search
        text = text.replace("OGA (paper configuration, seeded) gives the start",
                            f"the memetic search ({MEMETIC_START_ITERATIONS} offspring, seeded) gives the start")
        text = text.replace("OGA's", "memetic's").replace("OGA", "memetic")
    return publish(text, md_path, kw["csv_path"])


if __name__ == "__main__":
    from reports.campaign import run_main

    sys.exit(run_main(main))
