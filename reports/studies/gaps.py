"""Certified optimality gaps on paper-size farms: OGA, GA-no-order, rand and routing.

For each (fields, machines) cell of the paper's grid (fields {1, 2, 3, 4, 6} x machines
{3, 5, 7}) and each objective, every farm gets one lower bound: the larger of the bound
of the MIP (``edvrp.solve(..., "mip")``) warm-started with OGA's plan, under a
time limit, and the combinatorial bound of :func:`models.bounds.lower_bound` (cheap; it
matters for the makespan, whose MIP root LP is slow on paper-size farms). One task is
one (farm, objective): it runs every method, then the MIP once, and scores every
method's plan against that one bound:

* ``oga``: the paper's configuration (population 200, 200 generations), seeded;
* ``ga-no-order``: OGA without intra-group sorting and greedy path, same seed;
* ``rand``: best of as many random plans as OGA scores (40,200), same seed;
* ``routing``: the OR-Tools routing model, cold, 10 s;
* ``mip``: the MIP's own best plan (never worse than OGA's, its start).

The certified gap of a plan of value v against the bound b is :math:`(v - b) / v`
(:func:`models.certificate.certify_value`); a plan is *proven optimal* when its gap is
at most the MIP's relative tolerance (1e-6). Every value is re-scored by the evaluator.

Sizes: quick (default) 1 farm per cell (15 farms x 3 objectives = 45 tasks), MIP 30 s;
``--farms N`` for N per cell; ``--full``: 10 farms per cell, MIP 300 s. Resumable::

    .venv/bin/python -m reports.studies.gaps                  # -> reports/gaps.{csv,md}
    .venv/bin/python -m reports.studies.gaps --full           # -> reports/gaps_full.{csv,md}
    .venv/bin/python -m reports.studies.gaps --report-only    # markdown from the CSV

Farm seeds follow :mod:`reports.studies.paper_tables` (fields * 1e6 + machines * 1e5 + rep), so
these are the first farms of each cell of that campaign.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import sys
from typing import Any

import edvrp
from heuristics.baselines import oga_evaluations
from heuristics.params import MemeticParams, OGAParams, RandParams
from instances.generate.generator import PUBLIC_SIDE, generate_instance
from instances.objectives import OBJECTIVES, parse_objective
from models.bounds import lower_bound
from models.certificate import certify_value
from reports import REPORTS_DIR
from reports.campaign import add_campaign_args, campaign_kwargs, read_rows, run_campaign
from reports.campaign.provenance import code_version
from reports.campaign.tables import markdown_table, publish

log = logging.getLogger(__name__)

FIELDS = (1, 2, 3, 4, 6)
MACHINES = (3, 5, 7)
KEY = ("farm", "objective")
METHODS = ("oga", "ga-no-order", "rand", "routing", "memetic", "mip")
LABEL = {"oga": "OGA", "ga-no-order": "GA-no-order", "rand": "rand", "routing": "routing", "memetic": "memetic",
         "mip": "MIP (warm)"}
#: A plan is proven optimal when its certified gap is at most this (the MIP's mip_gap).
PROVEN_TOL = 1e-6


def farm_seed(fields: int, machines: int, rep: int) -> int:
    """The generator seed of a farm (the convention of :mod:`reports.studies.paper_tables`)."""
    return fields * 1_000_000 + machines * 100_000 + rep


def make_tasks(farms_per_cell: int, mip_limit: float, routing_limit: float, params: OGAParams,
               rand_plans: int, fields: tuple = FIELDS, machines: tuple = MACHINES,
               objectives: tuple = OBJECTIVES, memetic_limit: float | None = None,
               bound_limit: float | None = None) -> list[dict]:
    """One task per (farm, objective), in grid order.

    ``memetic_limit``: seconds of the memetic search (None: not run); ``bound_limit``: seconds of
    the column-generation makespan bound on the makespan tasks (None: not run).
    """
    return [{"farm": f"f{f}-m{m}-r{r}", "objective": obj, "fields": f, "machines": m, "rep": r,
             "seed": farm_seed(f, m, r), "mip_limit": float(mip_limit), "routing_limit": float(routing_limit),
             "population": params.population, "generations": params.generations, "rand_plans": int(rand_plans),
             "memetic_limit": memetic_limit, "bound_limit": bound_limit}
            for f in fields for m in machines for r in range(farms_per_cell) for obj in objectives]


def extension_tasks(base_rows: list[dict], memetic_limit: float, bound_limit: float | None,
                    certify_limit: float | None = None) -> list[dict]:
    """One :func:`run_extension` task per (farm, objective) of an earlier run's rows, in their order."""
    groups: dict[tuple, list[dict]] = {}
    for r in base_rows:
        if not r.get("error") and r.get("method") in METHODS:
            groups.setdefault((r["farm"], r["objective"]), []).append(r)
    tasks = []
    for (farm, obj), rows in groups.items():
        r0 = rows[0]
        tasks.append({"farm": farm, "objective": obj, "fields": int(r0["fields"]), "machines": int(r0["machines"]),
                      "rep": int(r0["rep"]), "seed": int(r0["seed"]), "mip_limit": float(r0["mip_limit"]),
                      "memetic_limit": float(memetic_limit), "bound_limit": bound_limit,
                      "certify_limit": certify_limit if obj in ("time", "fuel") else None,
                      "base": [dict(r) for r in rows]})
    return tasks


def run_task(task: dict) -> list[dict]:
    """Every method on one farm and objective, each scored against one bound."""
    inst = generate_instance(fields=task["fields"], machines=task["machines"], seed=task["seed"],
                             sides=PUBLIC_SIDE)
    obj, seed = task["objective"], task["seed"]
    params = OGAParams(population=task["population"], generations=task["generations"])
    sols = {
        "oga": edvrp.solve(inst, obj, "oga", params=params, seed=seed),
        "ga-no-order": edvrp.solve(inst, obj, "ga-no-order", params=params, seed=seed),
        "rand": edvrp.solve(inst, obj, "rand", params=RandParams(plans=task["rand_plans"]), seed=seed),
        "routing": edvrp.solve(inst, obj, "routing", time_limit=task["routing_limit"]),
    }
    if task.get("memetic_limit"):
        sols["memetic"] = _memetic(inst, obj, seed, task["memetic_limit"])
    mip = edvrp.solve(inst, obj, "mip", time_limit=task["mip_limit"], warm_start=sols["oga"].solution)
    sols["mip"] = mip
    bounds = {"mip": mip.bound, "combinatorial": lower_bound(inst, obj)}
    if task.get("bound_limit") and obj == "time":
        bounds["makespan"] = _makespan_bound(inst, min(sols.values(), key=lambda r: r.value).solution,
                                             task["bound_limit"])
    found = {m: (r.value, r.runtime_s) for m, r in sols.items()}
    return certified_rows(task, inst.n_lines, found, bounds,
                          {"mip_status": mip.status.value, "mip_runtime_s": mip.runtime_s, "mip_model": mip.stats.note})


def run_extension(task: dict) -> list[dict]:
    """Extend a finished (farm, objective) of an earlier run: add the memetic search (and, for the
    makespan, the column-generation bound), and certify every method again against the best bound.

    ``task["base"]`` holds that (farm, objective)'s earlier rows; their plans' values, runtimes and
    bounds are kept as they were (the methods are not rerun).
    """
    inst = generate_instance(fields=task["fields"], machines=task["machines"], seed=task["seed"],
                             sides=PUBLIC_SIDE)
    obj, seed = task["objective"], task["seed"]
    base = {r["method"]: r for r in task["base"]}
    found = {m: (float(r["value"]), float(r["runtime_s"])) for m, r in base.items() if m in METHODS}
    mem = _memetic(inst, obj, seed, task["memetic_limit"])
    found["memetic"] = (mem.value, mem.runtime_s)
    r0 = next(iter(base.values()))
    bounds = {"mip": _num(r0.get("mip_bound")), "combinatorial": _num(r0.get("comb_bound"))}
    if task.get("certify_limit"):
        # the toolkit's certificate from the memetic plan: makespan bound (column generation) then the MIP
        # for time, the (two-step) fleet MIP for fuel; only its bound is used here
        from instances.stopping import Deadline
        from models.certify import certify_plan

        cert = certify_plan(inst, obj, mem, exact="mip", deadline=Deadline(task["certify_limit"]), seed=0)
        bounds["certify"] = cert.bound
    elif task.get("bound_limit") and obj == "time":
        bounds["makespan"] = _makespan_bound(inst, mem.solution, task["bound_limit"])
    return certified_rows(task, inst.n_lines, found, bounds,
                          {k: r0.get(k) for k in ("mip_status", "mip_runtime_s", "mip_model")},
                          routing_limit=_num(base["routing"].get("routing_limit")), code=r0.get("code"))


def _num(v: Any) -> float | None:
    return None if v in (None, "") else float(v)


def _memetic(inst, obj: str, seed: int, limit: float):
    """The memetic search for ``limit`` seconds (as routing: equal time, not an iteration budget)."""
    return edvrp.solve(inst, obj, "memetic", params=MemeticParams(iterations=None), seed=seed, time_limit=limit)


def _makespan_bound(inst, start, limit: float) -> float | None:
    """The makespan bound of :func:`models.makespan.bounds.makespan_bound` within ``limit`` seconds."""
    from instances.stopping import Deadline
    from models.makespan.bounds import makespan_bound

    return makespan_bound(inst, Deadline(limit), start=start).bound


def certified_rows(task: dict, n_lines: int, found: dict[str, tuple[float, float]],
                   bounds: dict[str, float | None], mip: dict[str, Any], *,
                   routing_limit: float | None = None, code: str | None = None) -> list[dict]:
    """One row per method: its value certified against the largest of ``bounds`` (source -> bound).

    ``found``: method -> (value, runtime_s); the gap of a value v against the bound b is
    (v - b) / v (:func:`models.certificate.certify_value`), clamped at the best value found.
    """
    known = {k: b for k, b in bounds.items() if b is not None}
    source = max(known, key=lambda k: known[k]) if known else None
    bound = known.get(source) if source else None
    best = min(v for v, _ in found.values())
    rows = []
    for method in METHODS:
        if method not in found:
            continue
        v, runtime = found[method]
        cert = certify_value(v, bound, incumbent=best, tolerance=PROVEN_TOL)
        rows.append({
            "farm": task["farm"], "objective": task["objective"], "method": method, "fields": task["fields"],
            "machines": task["machines"], "rep": task["rep"], "seed": task["seed"], "n_lines": n_lines,
            "value": v, "bound": cert.bound, "gap": cert.gap, "proven": cert.proven_optimal,
            "bound_source": source, "mip_bound": bounds.get("mip"), "comb_bound": bounds.get("combinatorial"),
            "makespan_bound": bounds.get("makespan"), "certify_bound": bounds.get("certify"),
            "bound_clamped": cert.bound_clamped,
            # a bound above the best plan beyond rounding would be a bug in a bound
            "bound_above_best": bool(known) and max(known.values()) > best * (1 + 1e-6),
            "best_known": best, "ratio_to_best": v / best if best else None,
            "runtime_s": runtime, "mip_status": mip["mip_status"], "mip_limit": task["mip_limit"],
            "mip_runtime_s": mip["mip_runtime_s"], "mip_model": mip["mip_model"],
            "routing_limit": (routing_limit or task.get("routing_limit")) if method == "routing" else None,
            "memetic_limit": task.get("memetic_limit") if method == "memetic" else None,
            "bound_limit": task.get("bound_limit") if task["objective"] == "time" else None,
            "certify_limit": task.get("certify_limit"),
            "code": code if code is not None and method != "memetic" else code_version(),
        })
    return rows


# ------------------------------------------------------------------------------------------------
# report (from the CSV rows)
# ------------------------------------------------------------------------------------------------
def _stats(rows: list[dict]) -> dict[str, Any]:
    gaps = [r["gap"] for r in rows if r.get("gap") is not None]
    n = len(rows)
    return {"cases": n, "bounded": len(gaps),
            "mean": statistics.fmean(gaps) if gaps else None,
            "median": statistics.median(gaps) if gaps else None,
            "max": max(gaps) if gaps else None,
            "proven": sum(bool(r.get("proven")) for r in rows) / n if n else None,
            "ratio": statistics.fmean(r["ratio_to_best"] for r in rows) if n else None}


def _ok(rows: list[dict]) -> list[dict]:
    return [r for r in rows if not r.get("error") and r.get("method") in METHODS]


def by_objective(rows: list[dict]) -> list[dict]:
    """Per (objective, method): mean / median / max gap and share proven optimal over the grid."""
    rows = _ok(rows)
    out = []
    for obj in OBJECTIVES:
        for method in METHODS:
            sub = [r for r in rows if r["objective"] == obj and r["method"] == method]
            if sub:
                out.append({"objective": obj, "method": LABEL[method], **_stats(sub)})
    return out


def by_cell(rows: list[dict]) -> list[dict]:
    """Per (objective, fields, machines): each method's mean and max gap, share proven."""
    rows = _ok(rows)
    out = []
    for obj in OBJECTIVES:
        for f in FIELDS:
            for m in MACHINES:
                cell = [r for r in rows if r["objective"] == obj and r["fields"] == f and r["machines"] == m]
                if not cell:
                    continue
                row: dict[str, Any] = {"objective": obj, "fields": f, "machines": m,
                                       "farms": len({r["farm"] for r in cell}),
                                       "lines": _range(r["n_lines"] for r in cell),
                                       "mip_optimal": sum(r["mip_status"] == "optimal" for r in cell
                                                          if r["method"] == "mip") / len({r["farm"] for r in cell})}
                for method in METHODS:
                    st = _stats([r for r in cell if r["method"] == method])
                    row[f"{method}_mean"], row[f"{method}_max"] = st["mean"], st["max"]
                    row[f"{method}_proven"] = st["proven"]
                out.append(row)
    return out


def _range(xs) -> str:
    xs = list(xs)
    return f"{min(xs)}" if min(xs) == max(xs) else f"{min(xs)}-{max(xs)}"


def statement(obj_rows: list[dict]) -> list[str]:
    """OGA's headline numbers per objective, in words."""
    out = []
    for r in obj_rows:
        if r["method"] != "OGA":
            continue
        out.append(f"- **{r['objective']}**: OGA's certified gap mean {_pct(r['mean'])}, worst {_pct(r['max'])}, "
                   f"median {_pct(r['median'])}; proven optimal in {_pct(r['proven'], '.0%')} of "
                   f"{r['cases']} farms ({r['bounded']} with a bound).")
    return out


def _pct(x: Any, spec: str = ".2%") -> str:
    return "n/a" if x is None else format(x, spec)


def report(rows: list[dict], title: str, command: str) -> str:
    """The markdown report, generated from the campaign rows alone."""
    ok = _ok(rows)
    obj_rows = by_objective(rows)
    limits = sorted({r["mip_limit"] for r in ok})
    rlimits = sorted({r["routing_limit"] for r in ok if r.get("routing_limit") is not None})
    errors = sum(1 for r in rows if r.get("error"))
    below = sum(bool(r.get("bound_above_best")) for r in ok if r["method"] == "mip")
    mips = [r for r in ok if r["method"] == "mip"]
    sources: dict[str, int] = {}
    for r in mips:
        sources[str(r["bound_source"])] = sources.get(str(r["bound_source"]), 0) + 1
    mlimits = sorted({r["memetic_limit"] for r in ok if r.get("memetic_limit") is not None})
    blimits = sorted({r["bound_limit"] for r in ok if r.get("bound_limit") is not None
                      and r.get("certify_limit") in (None, "")})
    climits = sorted({r["certify_limit"] for r in ok if r.get("certify_limit") not in (None, "")})
    cobjs = sorted({r["objective"] for r in ok if r.get("certify_limit") not in (None, "")})
    statuses: dict[str, int] = {}
    for r in ok:
        if r["method"] == "mip":
            statuses[r["mip_status"]] = statuses.get(r["mip_status"], 0) + 1
    lines = [
        f"# {title}", "",
        f"Reproduce: `{command}` (resumes from the CSV; `--report-only` rebuilds this file from it).", "",
        "Each (farm, objective) gets one lower bound b: the largest of the bound of the MIP warm-started "
        "with OGA's plan (time limit " + ", ".join(f"{t:g} s" for t in limits) + "), a combinatorial "
        "bound (`models.bounds.lower_bound`)"
        + ("" if not blimits else ", and for the makespan the column-generation bound "
           "(`models.makespan.bounds.makespan_bound`, " + ", ".join(f"{t:g} s" for t in blimits)
           + ", started from the memetic plan)")
        + ("" if not climits else ", and for " + " and ".join(cobjs) + " the certificate of the memetic plan "
           "(`models.certify.certify_plan`, " + ", ".join(f"{t:g} s" for t in climits) + ": for the makespan "
           "the column-generation bound then the MIP with it as a row, for fuel the two-step fleet MIP)")
        + "; the largest per (farm, objective): " + ", ".join(f"{k} {v}" for k, v in sorted(sources.items()))
        + "; every method's plan (value v, re-scored by the "
        "evaluator) is certified against it: gap = (v - b) / v, proven optimal when gap <= 1e-6. Methods: "
        "OGA and GA-no-order (population 200, 200 generations, seeded), rand (best of as many random plans "
        "as OGA scores), routing (OR-Tools, cold, " + ", ".join(f"{t:g} s" for t in rlimits) + "), "
        + ("" if not mlimits else "the memetic search (`heuristics.memetic`, cold, "
           + ", ".join(f"{t:g} s" for t in mlimits) + "), ") + "and "
        "the MIP's own best plan. 'ratio' = mean v / best value found on the farm by any method. MIP "
        "status per (farm, objective): " + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items()))
        + f". (farm, objective) pairs whose bound exceeds the best plan by more than 1e-6 (a bug, if any): "
        f"{below}. Error rows: "
        f"{errors}. Code (git commit of the solvers): " + ", ".join(sorted({str(r.get("code")) for r in ok}))
        + ". Run on a shared "
        "2-core machine: under contention the MIP does less work within its limit, so the gaps are "
        "pessimistic (an upper bound on the true gaps).", "",
        "## OGA's certified gap per objective", ""]
    lines += statement(obj_rows) + ["", "## Every method, per objective", "",
                                    markdown_table(obj_rows, ["objective", "method", "cases", "bounded",
                                                              ("mean", "mean gap"), ("median", "median gap"),
                                                              ("max", "max gap"), ("proven", "proven optimal"),
                                                              ("ratio", "ratio to best")],
                                                   floatfmt={"mean": ".2%", "median": ".2%", "max": ".2%",
                                                             "proven": ".0%", "ratio": ".3f"}, missing="-"),
                                    "## Per cell (fields x machines)", ""]
    cols: list = ["objective", "fields", "machines", "farms", "lines", ("mip_optimal", "MIP optimal")]
    fmt: dict[str, str] = {"mip_optimal": ".0%"}
    for method in (m for m in METHODS if m != "mip"):
        if not any(r["method"] == method for r in ok):
            continue
        cols += [(f"{method}_mean", f"{LABEL[method]} mean"), (f"{method}_max", f"{LABEL[method]} max")]
        fmt[f"{method}_mean"] = fmt[f"{method}_max"] = ".2%"
        if method == "oga":
            cols.append(("oga_proven", "OGA proven"))
            fmt["oga_proven"] = ".0%"
    lines.append(markdown_table(by_cell(rows), cols, floatfmt=fmt, missing="-"))
    return "\n".join(lines).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--full", action="store_true", help="10 farms per cell, MIP 300 s")
    p.add_argument("--farms", type=int, default=None, metavar="N", help="farms per cell (quick: 1)")
    p.add_argument("--mip-limit", type=float, default=None, metavar="S", help="MIP time limit (quick: 30 s)")
    p.add_argument("--routing-limit", type=float, default=10.0, metavar="S", help="routing time limit (10 s)")
    p.add_argument("--memetic-limit", type=float, default=10.0, metavar="S",
                   help="memetic search time limit (10 s, as routing; 0: not run)")
    p.add_argument("--bound-limit", type=float, default=30.0, metavar="S",
                   help="column-generation makespan bound, seconds per makespan task (30 s; 0: not run)")
    p.add_argument("--extend", default=None, metavar="BASE.csv",
                   help="keep the methods and bounds of an earlier run's CSV, add the memetic search and the "
                        "makespan bound, certify again (writes --csv, default gaps.csv)")
    p.add_argument("--certify-limit", type=float, default=None, metavar="S",
                   help="with --extend: certify the memetic plan (models.certify.certify_plan) for S s on the "
                        "time and fuel tasks and use its bound (instead of --bound-limit)")
    p.add_argument("--objectives", default=",".join(OBJECTIVES), metavar="O,O",
                   help="with --extend: only these objectives' tasks (default all; a later run adds the rest)")
    add_campaign_args(p, default_out=REPORTS_DIR, report_only=True)
    a = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    name = "gaps_full" if a.full else "gaps"
    kw = campaign_kwargs(a, csv_name=f"{name}.csv")
    md_path = kw["csv_path"].with_suffix(".md")
    farms = a.farms or (10 if a.full else 1)
    mip_limit = a.mip_limit or (300.0 if a.full else 30.0)
    command = ".venv/bin/python -m reports.studies.gaps" + (" --full" if a.full else "") + \
        (f" --farms {a.farms}" if a.farms else "") + (f" --mip-limit {a.mip_limit:g}" if a.mip_limit else "") + \
        (f" --routing-limit {a.routing_limit:g}" if a.routing_limit != 10.0 else "")
    if a.extend:
        command += f" --extend {a.extend}" \
            + (f" --memetic-limit {a.memetic_limit:g}" if a.memetic_limit != 10.0 else "") \
            + (f" --bound-limit {a.bound_limit:g}" if a.bound_limit != 30.0 else "") \
            + (f" --certify-limit {a.certify_limit:g}" if a.certify_limit else "")
    if a.report_only:
        rows = read_rows(kw["csv_path"])
    else:
        mem = a.memetic_limit or None
        blim = a.bound_limit or None
        if a.extend:
            if mem is None:
                p.error("--extend needs --memetic-limit > 0")
            base = read_rows(a.extend)
            if not base:
                p.error(f"--extend: {a.extend}: no rows")
            wanted = {parse_objective(o) for o in a.objectives.split(",") if o}
            tasks = [t for t in extension_tasks(base, mem, blim, a.certify_limit) if t["objective"] in wanted]
            rows = run_campaign(tasks, run_extension, key=KEY, desc=name, **kw)
        else:
            params = OGAParams()
            tasks = make_tasks(farms, mip_limit, a.routing_limit, params, oga_evaluations(params), memetic_limit=mem,
                               bound_limit=blim)
            rows = run_campaign(tasks, run_task, key=KEY, desc=name, **kw)
    per_cell = max((int(r["rep"]) + 1 for r in rows if r.get("rep") not in (None, "")), default=farms)
    title = "Certified optimality gaps on paper-size farms" + (" (full size)" if a.full else
                                                               f" (quick: {per_cell} farm(s) per cell)")
    return publish(report(rows, title, command), md_path, kw["csv_path"])


if __name__ == "__main__":
    from reports.campaign import run_main

    sys.exit(run_main(main))
