"""The peer benchmark's report: statistics over the CSV rows and the markdown ``reports/bench_peers.md``."""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from instances.objectives import OBJECTIVES
from instances.result import relative_gap
from reports import ROOT
from reports.benchmarks.peers.runner import (
    BUDGET_METHODS,
    BUDGETS,
    CSV_PATH,
    MD_PATH,
    METHODS,
    MIP_LIMIT,
    TIE,
    farm_ids,
    key,
    row_key,
)
from reports.benchmarks.peers.scaling import scaling_markdown


def _mean(xs: Iterable[float]) -> float | None:
    xs = list(xs)
    return statistics.fmean(xs) if xs else None


def _median(xs: Iterable[float]) -> float | None:
    xs = list(xs)
    return statistics.median(xs) if xs else None


def best_known(rows: list[dict]) -> dict[tuple[str, str], float]:
    """Best value per (farm, objective) over every plan of every method and budget."""
    best: dict[tuple[str, str], float] = {}
    for r in rows:
        k = (r["farm"], r["objective"])
        if r["value"] is not None:
            best[k] = min(best.get(k, math.inf), r["value"])
    return best


def _compare(a: float, b: float) -> int:
    """-1 when a is better than b (lower), 0 for a tie, 1 when worse."""
    if abs(a - b) <= TIE * max(abs(a), abs(b), 1.0):
        return 0
    return -1 if a < b else 1


def _wtl(pairs: list[tuple[float, float]]) -> str:
    c = [_compare(a, b) for a, b in pairs]
    return f"{c.count(-1)}/{c.count(0)}/{c.count(1)}" if c else ""


def summary_rows(rows: list[dict]) -> list[dict]:
    """Per objective, budget and method: mean value/best, wins/ties/losses vs routing and PyVRP, gap to the bound."""
    best = best_known(rows)
    by = {row_key(r): r for r in rows}
    bound = {(r["farm"], r["objective"]): r["bound"] for r in rows if r["method"] == "mip" and r["bound"] is not None}
    budgets = sorted({r["budget"] for r in rows if r["method"] in BUDGET_METHODS})
    methods = [m for m in BUDGET_METHODS + ("oga",) if any(r["method"] == m for r in rows)]
    farms = sorted({r["farm"] for r in rows}, key=_farm_order)
    out = []
    for obj in OBJECTIVES:
        for t in budgets:
            for m in methods:
                mine = {f: by.get(key(f, obj, m, None if m == "oga" else t)) for f in farms}
                mine = {f: r for f, r in mine.items() if r is not None}
                if not mine:
                    continue
                d: dict[str, Any] = {"objective": obj, "budget": f"{t:g} s", "method": m, "farms": len(mine)}
                ratios = [r["value"] / best[(f, obj)] for f, r in mine.items() if best[(f, obj)] > 0]
                d["ratio"] = _mean(ratios)
                d["worst"] = max(ratios) if ratios else None
                for ref in ("routing", "pyvrp"):
                    if ref == m:
                        d[f"vs_{ref}"] = "-"
                        continue
                    pairs = [(r["value"], by[key(f, obj, ref, t)]["value"]) for f, r in mine.items()
                             if key(f, obj, ref, t) in by]
                    d[f"vs_{ref}"] = _wtl(pairs)
                gaps = [relative_gap(r["value"], bound[(f, obj)]) for f, r in mine.items() if (f, obj) in bound]
                d["gap"] = _mean(g for g in gaps if g is not None)
                d["n_bound"] = len(gaps)
                d["cpu"] = _median(r["cpu_s"] for r in mine.values())
                d["wall"] = _median(r["wall_s"] for r in mine.values())
                d["load"] = _median(r["load1"] for r in mine.values())
                out.append(d)
    return out


def _farm_order(farm: str) -> tuple:
    ids = farm_ids()
    return (ids.index(farm), farm) if farm in ids else (len(ids), farm)


def detail_rows(rows: list[dict]) -> tuple[list[dict], list[str]]:
    """Per farm and objective: every method@budget's value / best-known, the best value and the MIP bound."""
    best = best_known(rows)
    by = {row_key(r): r for r in rows}
    budgets = sorted({r["budget"] for r in rows if r["method"] in BUDGET_METHODS})
    cols = [f"{m}@{t:g}" for t in budgets for m in BUDGET_METHODS
            if any(r["method"] == m and r["budget"] == t for r in rows)]
    if any(r["method"] == "oga" for r in rows):
        cols.append("oga")
    out = []
    for f in sorted({r["farm"] for r in rows}, key=_farm_order):
        for obj in OBJECTIVES:
            if (f, obj) not in best:
                continue
            any_row = next(r for r in rows if r["farm"] == f and r["objective"] == obj)
            d: dict[str, Any] = {"farm": f, "lines": any_row["lines"], "machines": any_row["machines"],
                                 "objective": obj, "best": best[(f, obj)]}
            for c in cols:
                m, _, t = c.partition("@")
                r = by.get(key(f, obj, m, float(t) if t else None))
                d[c] = None if r is None or best[(f, obj)] <= 0 else r["value"] / best[(f, obj)]
            mip = next((r for r in rows if r["farm"] == f and r["objective"] == obj and r["method"] == "mip"), None)
            d["bound"] = None if mip is None else mip["bound"]
            d["mip_status"] = None if mip is None else mip["status"]
            d["gap"] = None if mip is None else relative_gap(best[(f, obj)], mip["bound"])
            out.append(d)
    return out, cols


def commands(rows: list[dict], csv_path: Path, md_path: Path) -> list[str]:
    """The command lines that reproduce the CSV and the report."""
    farms = sorted({r["farm"] for r in rows}, key=_farm_order)
    budgets = sorted({r["budget"] for r in rows if r["method"] in BUDGET_METHODS})
    methods = [m for m in METHODS if any(r["method"] == m for r in rows)]
    mips = sorted({r["budget"] for r in rows if r["method"] == "mip"})
    opts = []
    if farms != farm_ids():
        opts.append(f"--farms {','.join(farms)}")
    if budgets != list(BUDGETS):
        opts.append(f"--budgets {','.join(f'{t:g}' for t in budgets)}")
    if methods != [m for m in METHODS if m != "memetic"] and methods != list(METHODS):
        opts.append(f"--methods {','.join(methods)}")
    if mips and mips != [MIP_LIMIT]:
        opts.append(f"--mip-limit {mips[0]:g}")
    paths = []
    if csv_path.resolve() != CSV_PATH:
        paths.append(f"--csv {csv_path}")
    if md_path.resolve() != MD_PATH:
        paths.append(f"--md {md_path}")
    base = ".venv/bin/python -m reports.benchmarks.peers"
    tail = " ".join(paths)
    return [f"nice {base} {' '.join(opts + paths)}".rstrip(), f"{base} --report-only {tail}".rstrip()]


def _shown(path: Path) -> str:
    """``path`` relative to the repository when inside it."""
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def markdown(rows: list[dict], notes: Sequence[str] = (), csv_path: Path = CSV_PATH, md_path: Path = MD_PATH,
             scaling: list[dict] | None = None) -> str:
    """The report generated from the CSV rows."""
    from reports.campaign.tables import markdown_table

    summary = summary_rows(rows)
    detail, cols = detail_rows(rows)
    cmds = commands(rows, csv_path, md_path)
    loads = [r["load1"] for r in rows if r["load1"] is not None]
    budget_rows = [r for r in rows if r["method"] in BUDGET_METHODS]
    cpu_share = _median(r["cpu_s"] / r["wall_s"] for r in budget_rows if r["wall_s"])
    codes = sorted({r["code"] for r in rows if r.get("code")})
    missing_memetic = not any(r["method"] == "memetic" for r in rows)
    notes = list(notes)
    if missing_memetic and not any(n.startswith("memetic") for n in notes):
        notes.append("memetic: no rows yet; add them with `--methods memetic` (the other rows are kept)")
    bounds = [r for r in rows if r["method"] == "mip"]
    n_opt = {o: sum(1 for r in bounds if r["objective"] == o and r["status"] == "optimal") for o in OBJECTIVES}
    n_mip = {o: sum(1 for r in bounds if r["objective"] == o) for o in OBJECTIVES}
    mip_line = ", ".join(f"{o} {n_opt[o]}/{n_mip[o]}" for o in OBJECTIVES if n_mip[o])
    text = [
        "# Peer benchmark: routing, PyVRP, OGA, the new heuristic and the MIP bound", "",
        f"Generated by `reports/benchmarks/peers/` from `{_shown(csv_path)}` ({len(rows)} rows, "
        f"{len({r['farm'] for r in rows})} farms; code {', '.join(codes) or 'unknown'}). Reproduce with:", "",
        "```", *cmds, "```", "",
        "Farms: the 15 paper-size farms `generate_instance(fields=F, machines=M, seed=10F+M)` (F in 1, 2, 3, 4, 6; "
        "M in 3, 5, 7; farm id `fF-mM`) and the default farm `instances/data/default_farm.json` (`default`). "
        "Per farm, objective and budget T: OR-Tools routing (`edvrp.solve(inst, obj, \"routing\", time_limit=T)`), "
        "PyVRP 0.14's ILS (`solve_pyvrp`, seed 0; the model and its limits are in the docstring of "
        "`reports/benchmarks/peers/pyvrp_model.py` and below) and the new heuristic (`edvrp.solve(inst, obj, "
        "\"memetic\", time_limit=T)`, seed 0, no iteration budget); OGA once in the paper's "
        "configuration (200 x 200, seed 0; its own budget, shown at every T); the MIP (HiGHS, 1 thread, 60 s) "
        "warm-started from the best plan of the run, for its bound only. Every value is re-scored by "
        "`instances.evaluate`.", "",
        "**best** is the best plan of all methods and budgets (the MIP's plan included); value/best >= 1. "
        "**W/T/L** counts farms where the method is better / equal (relative 1e-9) / worse than routing or PyVRP "
        "at the same budget. **gap** is the mean of (value - bound) / value over farms with a MIP bound "
        f"(proven optimal by the MIP: {mip_line or 'none'}).", "",
        f"Timing: one solve at a time, pinned to one core; the machine has 2 cores shared with other jobs. "
        f"1-minute load after each solve: median {_median(loads) or 0:.2f}, min {min(loads, default=0):.2f}, "
        f"max {max(loads, default=0):.2f}; routing/PyVRP/memetic rows got a median "
        f"{100 * (cpu_share or 0):.0f} % of one core (CPU s / wall s), so their wall budget bought less search "
        "than on an idle core.", "",
    ]
    if notes:
        text += ["Notes:", ""] + [f"- {n}" for n in notes] + [""]
    text += ["## Summary", "",
             markdown_table(summary, ["objective", "budget", "method", "farms", ("ratio", "mean value/best"),
                                      ("worst", "max value/best"), ("vs_routing", "W/T/L vs routing"),
                                      ("vs_pyvrp", "W/T/L vs PyVRP"), ("gap", "mean gap to bound"),
                                      ("n_bound", "farms with bound"), ("cpu", "median CPU s"),
                                      ("wall", "median wall s"), ("load", "median load")],
                            floatfmt={"ratio": ".4f", "worst": ".4f", "gap": ".2%", "cpu": ".2f", "wall": ".2f",
                                      "load": ".2f"}, missing="-"),
             "## Per farm (value / best)", "",
             markdown_table(detail, ["farm", "lines", "machines", "objective", ("best", "best value"), *cols,
                                     ("bound", "MIP bound"), ("gap", "best vs bound"), ("mip_status", "MIP")],
                            floatfmt={"best": ".2f", "bound": ".2f", "gap": ".2%", **{c: ".4f" for c in cols}},
                            missing="-"),
             "## What limits PyVRP here", "",
             "- Makespan is not an objective PyVRP has: it is a bisection on the vehicles' shift duration, each "
             "step a feasibility search (fit the shift, minimise the total time) that ends at PyVRP's first "
             "feasible plan or at its share of the budget; a failed step raises the lower end heuristically, so "
             "later steps never try below it except by a 0.1 % squeeze. At 1 s a step gets roughly 0.1 s.",
             "- A line is two optional clients in a required mutually exclusive group; PyVRP flips directions "
             "with its group operators (ReplaceGroup, RelocateAlternative), not by an exact pass over the "
             "entrances, and its granular neighbourhood (50 nearest) ranks 2L clients.",
             "- Integer matrices (1 mm, 1 ms, 1 µL per arc, as routing): PyVRP may prefer a plan that is "
             "worse in floats by at most (L + M) q / 2; the evaluator decides every value.",
             "- Fuel and makespan give every machine its own routing profile (its own matrices), the "
             "heterogeneous fleet PyVRP supports natively; the per-profile work term sits on the arcs into a "
             "line, as in routing.", ""]
    if scaling:
        text += ["## Scaling", "", scaling_markdown(scaling)]
    return "\n".join(text)


