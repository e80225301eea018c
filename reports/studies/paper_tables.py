"""The paper's Table 1 (rand vs OGA) and ablation table, rerun on generated farms.

Grid: fields {1, 2, 3, 4, 6} x machines {3, 5, 7}, random machines per farm
(``instances.generate.generator.generate_instance(fields=F, machines=M, seed=S)``).
Table 1 runs ``rand`` and ``oga`` with each objective on every farm; the
ablation runs ``oga``, ``oga-greedy``, ``oga-sort`` and ``ga-no-order`` on the
first farms of each cell (OGA's runs are shared by both tables: same farm, same
seed, same plan). Every value is re-scored by the one evaluator.

* quick (default): 2 farms per cell for both tables (30 farms);
* ``--full``: the paper's sizes, 300 farms per cell (4500) for Table 1 and 60
  per cell (900) for the ablation.

OGA uses the paper's configuration (population 200, 200 generations, the
paper's probabilities). ``rand`` gets a reproducible budget of plans, by
default as many as OGA scores (200 x 201 = 40,200); the paper gave it 1 s
(``--rand-seconds 1`` reproduces that, not reproducibly). Runs over all cores
with a progress bar and resumes from the CSV::

    .venv/bin/python -m reports.studies.paper_tables            # quick -> reports/paper_tables.{csv,md}
    .venv/bin/python -m reports.studies.paper_tables --full     # -> reports/paper_tables_full.{csv,md}
    .venv/bin/python -m reports.studies.paper_tables --farms 6  # -> reports/paper_tables_6farms.{csv,md}
    .venv/bin/python -m reports.studies.paper_tables --report-only   # markdown from the CSV
"""

from __future__ import annotations

import argparse
import logging
import statistics
import sys
import time

from reports import REPORTS_DIR
from reports.campaign import add_campaign_args, campaign_kwargs, read_rows, run_campaign
from reports.campaign.tables import publish

FIELDS = (1, 2, 3, 4, 6)
MACHINES = (3, 5, 7)
OBJ = ("distance", "time", "fuel")
SHORT = {"distance": "s", "time": "t", "fuel": "c"}
KEY = ("fields", "machines", "rep", "method")
ABLATION = ("oga", "oga-greedy", "oga-sort", "ga-no-order")
LABEL = {"rand": "rand", "oga": "OGA", "oga-greedy": "OGA-greedy", "oga-sort": "OGA-sort", "routing": "routing",
         "memetic": "memetic",
         "ga-no-order": "GA-no-order"}

#: The paper's averages (s_P m, t_P s, c_P L) per method and optimised objective.
PAPER_TABLE1 = {
    ("rand", "distance"): (19243.17, 6555.80, 98.99), ("oga", "distance"): (7153.59, 5603.64, 79.78),
    ("rand", "time"): (24658.77, 3284.49, 100.57), ("oga", "time"): (11521.66, 2306.18, 80.24),
    ("rand", "fuel"): (22587.59, 7603.39, 79.39), ("oga", "fuel"): (8285.69, 5518.89, 59.03),
}
PAPER_ABLATION = {
    ("oga", "distance"): (7368.00, 5276.69, 77.43), ("oga-greedy", "distance"): (9603.01, 4605.85, 82.49),
    ("oga-sort", "distance"): (8764.86, 5550.62, 80.59), ("ga-no-order", "distance"): (15757.63, 5550.78, 92.31),
    ("oga", "time"): (11690.76, 2279.35, 78.98), ("oga-greedy", "time"): (13329.34, 2375.57, 81.61),
    ("oga-sort", "time"): (14070.89, 2410.10, 82.58), ("ga-no-order", "time"): (22212.51, 2862.91, 95.07),
    ("oga", "fuel"): (8644.58, 5444.86, 58.09), ("oga-greedy", "fuel"): (10854.19, 5730.25, 61.22),
    ("oga-sort", "fuel"): (10314.39, 5652.06, 60.52), ("ga-no-order", "fuel"): (18079.81, 6814.55, 70.54),
}
#: Ratios quoted in the issue: OGA/rand and GA-no-order/OGA on the optimised objective.
PAPER_OGA_RAND = {"distance": 0.372, "time": 0.702, "fuel": 0.744}
PAPER_NOORDER_OGA = {"distance": 2.14, "time": 1.26, "fuel": 1.21}


def farm_seed(fields: int, machines: int, rep: int) -> int:
    """The farm's generator seed, unique per (fields, machines, rep)."""
    return fields * 1_000_000 + machines * 100_000 + rep


#: Methods beyond the paper's, run on the ablation's farms with reproducible budgets.
EXTRAS = ("routing", "memetic")
#: OR-Tools routing's budget in the tables: guided local search stopped after this many solutions.
ROUTING_SOLUTIONS = 100
#: The memetic search's budget in the tables: offspring (a reproducible budget; on these farms 500 gave
#: the same plans as the default 3000 at a sixth of the time, measured on six farms).
MEMETIC_ITERATIONS = 500


def make_tasks(table1_per_cell: int, ablation_per_cell: int, rand_plans: int | None,
               rand_seconds: float | None, extras: tuple[str, ...] = (),
               extras_per_cell: int | None = None) -> list[dict]:
    """One task per (farm, method); OGA tasks serve both tables.

    Farm-major order (every cell's farm 0, then every cell's farm 1, ...), so a
    campaign stopped half-way has every cell half done; ``extras`` (routing, the
    memetic search) run on the first ``extras_per_cell`` of the ablation's farms
    of each cell (default: all of them).
    """
    n_extra = ablation_per_cell if extras_per_cell is None else min(extras_per_cell, ablation_per_cell)
    tasks: dict[tuple, dict] = {}
    for rep in range(max(table1_per_cell, ablation_per_cell)):
        for f in FIELDS:
            for m in MACHINES:
                methods = []
                if rep < table1_per_cell:
                    methods += ["rand", "oga"]
                if rep < ablation_per_cell:
                    methods += list(ABLATION)
                if rep < n_extra:
                    methods += list(extras)
                for method in methods:
                    t = {"fields": f, "machines": m, "rep": rep, "method": method}
                    if method == "rand":
                        t.update(rand_plans=rand_plans, rand_seconds=rand_seconds)
                    if method == "routing":
                        t.update(routing_solutions=ROUTING_SOLUTIONS)
                    if method == "memetic":
                        t.update(memetic_params={"iterations": MEMETIC_ITERATIONS})
                    tasks[tuple(t[k] for k in KEY)] = t
    return list(tasks.values())


def run_task(task: dict) -> list[dict]:
    """Worker: generate the farm, run the method once per objective, re-score, one row each."""
    import edvrp
    from heuristics.params import MemeticParams, OGAParams, RandParams
    from instances.generate.generator import generate_instance
    from models.routing_params import RoutingParams

    seed = farm_seed(task["fields"], task["machines"], task["rep"])
    inst = generate_instance(fields=task["fields"], machines=task["machines"], seed=seed)
    method = task["method"]
    rows = []
    for obj in OBJ:
        t0 = time.perf_counter()
        if method == "rand":
            sol = edvrp.solve(inst, obj, "rand", params=RandParams(plans=task.get("rand_plans")), seed=seed,
                              time_limit=task.get("rand_seconds"))
            budget, compiled = sol.stats.plans, False
        elif method == "routing":  # the solution budget alone stops it
            sol = edvrp.solve(inst, obj, "routing", params=RoutingParams(solution_limit=task["routing_solutions"]))
            budget, compiled = task["routing_solutions"], False
        elif method == "memetic":
            sol = edvrp.solve(inst, obj, "memetic", params=MemeticParams(**task.get("memetic_params", {})),
                              seed=seed)
            budget, compiled = sol.stats.iterations, sol.stats.compiled
        else:  # OGA and its ablation variants
            sol = edvrp.solve(inst, obj, method, params=OGAParams(), seed=seed)
            budget, compiled = sol.stats.evaluations, sol.stats.compiled
        runtime = time.perf_counter() - t0
        values = sol.values  # the one evaluator's (Result.of re-scores)
        rows.append({**{k: task[k] for k in KEY}, "objective": obj, "farm_seed": seed, "seed": seed,
                     "nodes": inst.n_lines + 1, "plans": budget, "runtime_s": runtime,
                     "compiled": compiled, **values})
    return rows


# ------------------------------------------------------------------------------------------------
# the markdown report
def _mean(rows: list[dict], col: str) -> float:
    return statistics.fmean(float(r[col]) for r in rows)


def _select(rows, method, obj, farms=None):
    out = [r for r in rows if r["method"] == method and r["objective"] == obj and not r.get("error")]
    if farms is not None:
        out = [r for r in out if (r["fields"], r["machines"], r["rep"]) in farms]
    return out


def _farms(rows, methods) -> set:
    """Farms on which every method in ``methods`` has all three objectives."""
    ok = None
    for m in methods:
        for o in OBJ:
            s = {(r["fields"], r["machines"], r["rep"]) for r in _select(rows, m, o)}
            ok = s if ok is None else ok & s
    return ok or set()


def _fmt(v: float) -> str:
    return f"{v:,.2f}"


def _value_table(rows, methods, farms, paper) -> tuple[list[str], dict]:
    head = ["| method (objective) | avg s_P (m) | paper | avg t_P (s) | paper | avg c_P (L) | paper "
            "| median runtime (s) |",
            "|---|---:|---:|---:|---:|---:|---:|---:|"]
    means = {}
    for obj in OBJ:
        for m in methods:
            sel = _select(rows, m, obj, farms)
            if not sel:
                continue
            mv = tuple(_mean(sel, o) for o in OBJ)
            means[m, obj] = mv
            pv = paper.get((m, obj), (float("nan"),) * 3)
            cells = []
            for i, o in enumerate(OBJ):
                v = _fmt(mv[i])
                cells += [f"**{v}**" if o == obj else v, _fmt(pv[i])]
            rt = statistics.median(float(r["runtime_s"]) for r in sel)
            head.append(f"| {LABEL[m]}({SHORT[obj]}) | " + " | ".join(cells) + f" | {rt:.2f} |")
    return head, means


def _wins(rows, better, worse, obj, farms) -> str:
    """"W-T-L": farms where ``better``'s plan is strictly better / tied / worse on ``obj``."""
    a = {(r["fields"], r["machines"], r["rep"]): float(r[obj]) for r in _select(rows, better, obj, farms)}
    b = {(r["fields"], r["machines"], r["rep"]): float(r[obj]) for r in _select(rows, worse, obj, farms)}
    common = a.keys() & b.keys()
    tol = {k: 1e-9 * max(1.0, abs(b[k])) for k in common}
    w = sum(a[k] < b[k] - tol[k] for k in common)
    lose = sum(a[k] > b[k] + tol[k] for k in common)
    return f"{w}-{len(common) - w - lose}-{lose}"


#: bootstrap resamples of the 95 % confidence intervals (seeded: the report is reproducible)
BOOTSTRAP = 2000


def ratio_ci(rows, num: str, den: str, obj: str, farms, seed: int = 0) -> tuple[float, float, float, int]:
    """Ratio of the means of ``num`` over ``den`` on ``obj`` over the farms both ran, with a paired
    bootstrap 95 % interval (resampling farms): (ratio, low, high, farms)."""
    import numpy as np

    a = {(r["fields"], r["machines"], r["rep"]): float(r[obj]) for r in _select(rows, num, obj, farms)}
    b = {(r["fields"], r["machines"], r["rep"]): float(r[obj]) for r in _select(rows, den, obj, farms)}
    keys = sorted(a.keys() & b.keys())
    if not keys:
        return float("nan"), float("nan"), float("nan"), 0
    x = np.array([a[k] for k in keys])
    y = np.array([b[k] for k in keys])
    idx = np.random.default_rng(seed).integers(0, len(keys), (BOOTSTRAP, len(keys)))
    boot = x[idx].mean(axis=1) / y[idx].mean(axis=1)
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return float(x.mean() / y.mean()), float(lo), float(hi), len(keys)


def _ci(r: tuple[float, float, float, int]) -> str:
    return f"{r[0]:.3f} [{r[1]:.3f}, {r[2]:.3f}]"


def _cell_farms(farms, f: int, m: int) -> set:
    return {k for k in farms if k[0] == f and k[1] == m}


def cell_table(rows, farms, pairs: list[tuple[str, str]], label: str) -> list[str]:
    """Per (fields, machines): for each (num, den) pair and objective, the ratio of the means with its 95 % CI."""
    head = "| fields | machines | farms | " + " | ".join(
        f"{LABEL[n]} / {LABEL[d]} ({SHORT[o]})" for n, d in pairs for o in OBJ) + " |"
    out = [f"**{label}**, per (fields, machines): ratio of the means on the optimised objective, "
           "[95 % bootstrap interval]", "", head, "|" + "---:|" * (3 + len(pairs) * len(OBJ))]
    for f in FIELDS:
        for m in MACHINES:
            cf = _cell_farms(farms, f, m)
            if not cf:
                continue
            cells = [_ci(ratio_ci(rows, n, d, o, cf, seed=f * 10 + m)) for n, d in pairs for o in OBJ]
            out.append(f"| {f} | {m} | {len(cf)} | " + " | ".join(cells) + " |")
    return out + [""]


def figure(rows, t1, ab, extras: list[str], path) -> None:
    """The paper's style: per objective, a bar per method (mean of the optimised objective over the farms
    it ran, with its 95 % bootstrap interval), the paper's means as black ticks."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    methods = ["rand", "oga"] + [m for m in ABLATION if m != "oga"] + extras
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    rng = np.random.default_rng(0)
    for ax, obj in zip(axes, OBJ):
        means, errs, paper = [], [], []
        for m in methods:
            farms = t1 if m in ("rand", "oga") else ab
            v = np.array([float(r[obj]) for r in _select(rows, m, obj, farms)])
            if v.size == 0:
                means.append(np.nan)
                errs.append((0.0, 0.0))
            else:
                boot = v[rng.integers(0, v.size, (BOOTSTRAP, v.size))].mean(axis=1)
                lo, hi = np.percentile(boot, [2.5, 97.5])
                means.append(v.mean())
                errs.append((v.mean() - lo, hi - v.mean()))
            src = PAPER_TABLE1 if m in ("rand", "oga") else PAPER_ABLATION
            paper.append(src.get((m, obj), (np.nan,) * 3)[OBJ.index(obj)])
        xs = np.arange(len(methods))
        ax.bar(xs, means, yerr=np.array(errs).T, color=["#bbbbbb", "#1f77b4", "#7fb2dd", "#a6cee3", "#dddddd",
                                                        "#ff7f0e", "#2ca02c"][:len(methods)], capsize=3)
        ax.scatter(xs, paper, marker="_", s=300, color="black", zorder=3, label="paper")
        ax.set_xticks(xs, [LABEL[m] for m in methods], rotation=35, ha="right", fontsize=8)
        ax.set_title({"distance": "idle distance s_P (m)", "time": "makespan t_P (s)",
                      "fuel": "fuel c_P (L)"}[obj], fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("each method optimising the objective of its panel: mean over the farms, 95 % CI", fontsize=9)
    fig.tight_layout()
    from instances.formats.outputs import atomic_write

    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


def report(rows: list[dict], title: str, command: str, figure_path=None) -> str:
    t1 = _farms(rows, ("rand", "oga"))
    ab = _farms(rows, ABLATION)
    plans = sorted({int(r["plans"]) for r in rows if r["method"] == "rand" and not r.get("error")})
    oga_evals = sorted({int(r["plans"]) for r in rows if r["method"] == "oga" and not r.get("error")})
    errors = [r for r in rows if r.get("error")]
    nodes = [int(r["nodes"]) for r in rows if r.get("nodes") is not None]
    out = [f"# {title}", "",
           f"Reproduce: `{command}`", "",
           "Farms from `instances.generate.generator.generate_instance(fields=F, machines=M, seed=S)` with random "
           "machines, F in {1, 2, 3, 4, 6}, M in {3, 5, 7}. OGA in the paper's configuration "
           "(population 200, 200 generations, probabilities 0.6/0.5/0.5/0.6/0.5/0.8/0.8). "
           f"rand: best of {', '.join(f'{p:,}' for p in plans) or '?'} random plans per run (a reproducible "
           f"budget equal to the plans OGA scores, {', '.join(f'{p:,}' for p in oga_evals) or '?'}; the paper "
           "gave rand 1 s instead). Seeds: each farm's generator seed is also every method's seed. "
           "Values are means over the farms, re-scored by `instances.evaluate`; **bold** = the optimised "
           "objective. Paper columns: the paper's Table 1 / ablation table (its own farms, not these).", ""]
    if nodes:
        out += [f"Node counts (lines + depot): median {statistics.median(nodes):g}, "
                f"range {min(nodes)}-{max(nodes)}.", ""]
    if errors:
        out += [f"**{len(errors)} task(s) failed** (error rows in the CSV); they are left out.", ""]
    out += [f"## Table 1: rand vs OGA ({len(t1)} farms)", ""]
    lines, m1 = _value_table(rows, ("rand", "oga"), t1, PAPER_TABLE1)
    out += lines + ["", "OGA / rand on the optimised objective (ratio of the means); W-T-L = farms where "
                    "OGA's plan is better / tied / worse:", "",
                    "| objective | ours | paper | OGA W-T-L |", "|---|---:|---:|---:|"]
    verdict1 = []
    for obj in OBJ:
        if ("oga", obj) in m1 and ("rand", obj) in m1:
            i = OBJ.index(obj)
            r = m1["oga", obj][i] / m1["rand", obj][i]
            verdict1.append(r < 1)
            out.append(f"| {obj} ({SHORT[obj]}) | {r:.3f} | {PAPER_OGA_RAND[obj]:.3f} | "
                       f"{_wins(rows, 'oga', 'rand', obj, t1)} |")
    out += ["", f"## Ablation ({len(ab)} farms)", ""]
    lines, m2 = _value_table(rows, ABLATION, ab, PAPER_ABLATION)
    out += lines + ["", "Variant / OGA on the optimised objective (ratio of the means; > 1 means OGA is "
                    "ahead); the paper's GA-no-order / OGA in brackets; W-T-L = farms where OGA's plan is "
                    "better / tied / worse than the variant's:", "",
                    "| objective | OGA-greedy / OGA | OGA-sort / OGA | GA-no-order / OGA (paper) "
                    "| OGA W-T-L vs greedy; sort; no-order |",
                    "|---|---:|---:|---:|---:|"]
    verdict2 = []
    for obj in OBJ:
        if all((m, obj) in m2 for m in ABLATION):
            i = OBJ.index(obj)
            base = m2["oga", obj][i]
            rs = [m2[m, obj][i] / base for m in ("oga-greedy", "oga-sort", "ga-no-order")]
            ws = [_wins(rows, "oga", m, obj, ab) for m in ("oga-greedy", "oga-sort", "ga-no-order")]
            verdict2.append((all(r > 1 for r in rs), all(r >= 1 for r in rs)))
            out.append(f"| {obj} ({SHORT[obj]}) | {rs[0]:.3f} | {rs[1]:.3f} | {rs[2]:.3f} "
                       f"({PAPER_NOORDER_OGA[obj]:.2f}) | " + "; ".join(ws) + " |")
    out += ["", "## Same direction as the paper?", ""]
    if verdict1:
        out.append(f"* OGA ahead of rand on every objective: **{'yes' if all(verdict1) else 'no'}**.")
    if verdict2:
        strict = all(v[0] for v in verdict2)
        weak = all(v[1] for v in verdict2)
        out.append("* OGA ahead of each ablation variant (OGA-greedy, OGA-sort, GA-no-order) on every "
                   f"objective, by the mean: **{'yes' if strict else 'no'}**"
                   + ("" if strict else f" (at least as good on every objective: {'yes' if weak else 'no'})")
                   + ".")
    # per cell, with 95 % intervals, and the ratios of the issue over all farms
    out += ["", "## Ratios with 95 % confidence intervals", "",
            "Ratio of the means on the optimised objective over the farms both methods ran, with a paired "
            f"bootstrap interval ({BOOTSTRAP} resamples of the farms, seeded).", "",
            "| ratio | distance (s) | time (t) | fuel (c) | paper (s / t / c) |", "|---|---:|---:|---:|---:|"]
    out.append("| OGA / rand | " + " | ".join(_ci(ratio_ci(rows, "oga", "rand", o, t1)) for o in OBJ)
               + " | " + " / ".join(f"{PAPER_OGA_RAND[o]:.3f}" for o in OBJ) + " |")
    for m in ("oga-greedy", "oga-sort", "ga-no-order"):
        paper = " / ".join(f"{PAPER_NOORDER_OGA[o]:.2f}" for o in OBJ) if m == "ga-no-order" else ""
        out.append(f"| {LABEL[m]} / OGA | " + " | ".join(_ci(ratio_ci(rows, m, "oga", o, ab)) for o in OBJ)
                   + f" | {paper} |")
    extras = [m for m in EXTRAS if any(r["method"] == m for r in rows)]
    ex = _farms(rows, ["oga"] + extras) if extras else set()  # the farms every extra method ran on
    for m in extras:
        out.append(f"| {LABEL[m]} / OGA | " + " | ".join(_ci(ratio_ci(rows, m, "oga", o, ex)) for o in OBJ) + " | |")
    out += [""]
    if extras:
        per_cell = sorted({sum(1 for k in ex if k[:2] == (f, m)) for f in FIELDS for m in MACHINES})
        out += [f"Extra columns (not in the paper), on {len(ex)} of the ablation's farms (the first "
                + "/".join(str(n) for n in per_cell) + " of each cell): "
                + "; ".join({"routing": f"OR-Tools routing, guided local search stopped after {ROUTING_SOLUTIONS} "
                                        "solutions (a reproducible budget)",
                             "memetic": f"the memetic search (heuristics.memetic), {MEMETIC_ITERATIONS} offspring "
                                        "(a reproducible budget)"
                             }[m] for m in extras) + ".", ""]
    out += ["## Per (fields, machines)", ""]
    out += cell_table(rows, t1, [("oga", "rand")], f"Table 1 ({len(t1)} farms)")
    out += cell_table(rows, ab, [(m, "oga") for m in ("oga-greedy", "oga-sort", "ga-no-order")],
                      f"Ablation ({len(ab)} farms)")
    if extras:
        out += cell_table(rows, ex, [(m, "oga") for m in extras], f"Extra columns ({len(ex)} farms)")
    if figure_path is not None:
        figure(rows, t1, ab, extras, figure_path)
        from pathlib import Path

        out += ["## Figure", "", f"![the methods per objective]({Path(figure_path).name})", ""]
    out += ["", "Runtimes are wall-clock per run on a shared 2-core machine with other jobs running "
            "(pessimistic); see `reports/benchmarks/bench_oga.py` for the speed benchmark.", ""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--full", action="store_true", help="the paper's sizes: 4500 farms (Table 1), 900 (ablation)")
    p.add_argument("--farms", type=int, default=None, metavar="N", help="farms per cell for both tables (quick: 2)")
    p.add_argument("--rand-plans", type=int, default=None, metavar="N",
                   help="rand's plan budget (default: OGA's evaluations, 40200)")
    p.add_argument("--rand-seconds", type=float, default=None, metavar="S",
                   help="rand's time budget instead (the paper: 1 s; not reproducible)")
    p.add_argument("--extras", default="routing,memetic", metavar="M,M",
                   help=f"methods beyond the paper's, on the ablation's farms (of {', '.join(EXTRAS)}; "
                        f"default both; '' for none)")
    p.add_argument("--extras-farms", type=int, default=None, metavar="N",
                   help="run the extras on the first N ablation farms of each cell (default: all; --full: 30)")
    add_campaign_args(p, default_out=REPORTS_DIR, report_only=True)
    a = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    name = ("paper_tables_full" if a.full else
            "paper_tables" if a.farms in (None, 2) else f"paper_tables_{a.farms}farms")
    kw = campaign_kwargs(a, csv_name=f"{name}.csv")
    md_path = kw["csv_path"].with_suffix(".md")
    if a.full:
        n1, n2 = 300, 60
    else:
        n1 = n2 = a.farms or 2
    plans = a.rand_plans
    if plans is None and a.rand_seconds is None:
        from heuristics.baselines import oga_evaluations
        from heuristics.params import OGAParams

        plans = oga_evaluations(OGAParams())
    command = ".venv/bin/python -m reports.studies.paper_tables" + (" --full" if a.full else "") + \
        (f" --farms {a.farms}" if a.farms else "")
    if a.report_only:
        rows = read_rows(kw["csv_path"])
    else:
        extras = tuple(x for x in a.extras.split(",") if x)
        bad = [x for x in extras if x not in EXTRAS]
        if bad:
            p.error(f"--extras: {bad[0]!r} is not one of {', '.join(EXTRAS)}")
        n_extra = a.extras_farms if a.extras_farms is not None else (30 if a.full else None)
        tasks = make_tasks(n1, n2, plans, a.rand_seconds, extras, n_extra)
        rows = run_campaign(tasks, run_task, key=KEY, desc=name, **kw)
    title = "The paper's tables, rerun" + (" (full size)" if a.full else f" (quick: {n1} farms per cell)")
    return publish(report(rows, title, command, figure_path=md_path.with_suffix(".png")), md_path, kw["csv_path"])


if __name__ == "__main__":
    from reports.campaign import run_main

    sys.exit(run_main(main))
