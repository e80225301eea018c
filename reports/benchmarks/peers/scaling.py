"""The scaling table of the peer benchmark (issue 13 item 5): instances from a callable, 50-500 lines.

Per line count, objective, method and budget: the value and the time to a first plan
(``reports/bench_peers_scaling.csv``); the instances come from ``make(lines, seed)``, e.g.
:func:`reports.benchmarks.large_farms.large_farm`.
"""

from __future__ import annotations

import csv
import importlib
from collections.abc import Callable, Sequence
from pathlib import Path

from instances.errors import EdvrpError
from instances.instance import Instance
from instances.objectives import OBJECTIVES
from instances.result import Result
from reports import REPORTS_DIR
from reports.benchmarks.peers.runner import measure, number, solver, warm_up_solvers

SCALING_CSV = REPORTS_DIR / "bench_peers_scaling.csv"
SCALING_LINES = (50, 100, 200, 500)
SCALING_BUDGETS = (1.0, 10.0, 60.0)

SCALING_COLUMNS = ["lines", "machines", "instance", "objective", "method", "budget", "value", "first_plan_s",
                   "cpu_s", "wall_s", "load1", "status"]


def _first_plan_s(res: Result) -> float | None:
    return getattr(res.stats, "first_plan_s", None)


def run_scaling(make: Callable[[int, int], Instance], lines: Sequence[int] = SCALING_LINES,
                budgets: Sequence[float] = SCALING_BUDGETS, methods: Sequence[str] = ("routing", "pyvrp"),
                objectives: Sequence[str] = OBJECTIVES, path: Path = SCALING_CSV, seed: int = 0,
                progress: Callable[[str], None] | None = None) -> list[dict]:
    """The scaling table: per line count, objective, method and budget, the value and the time to a first plan.

    Parameters
    ----------
    make : callable
        ``make(lines, seed) -> Instance``, e.g. a large-farm generator (the
        lead plugs it in: :func:`reports.benchmarks.large_farms.large_farm`).
    lines, budgets, methods, objectives
        The grid; ``methods`` from routing, pyvrp, memetic.
    path : Path
        CSV the rows are appended to (rows already there are skipped).

    Returns
    -------
    list of dict
        All rows of ``path``.
    """
    import edvrp
    from models.routing_params import RoutingParams

    done = {(int(r["lines"]), r["objective"], r["method"], float(r["budget"])) for r in read_scaling(path)}
    warm_up_solvers([m for m in methods if m == "memetic"])  # its kernels load untimed
    say = progress or (lambda s: None)
    for n in lines:
        inst = make(n, seed)
        for obj in objectives:
            for t in budgets:
                for m in methods:
                    if (inst.n_lines, obj, m, float(t)) in done:
                        continue
                    if m == "routing":  # progress recorded for the time to the first plan
                        res, cpu, wall, load = measure(edvrp.solve, inst, obj, "routing", time_limit=t,
                                                       params=RoutingParams(record_progress=True))
                    else:
                        res, cpu, wall, load = measure(solver(m), inst, obj, t)
                    fp = _first_plan_s(res)
                    append_csv(path, SCALING_COLUMNS, {
                        "lines": inst.n_lines, "machines": inst.n_machines, "instance": inst.name, "objective": obj,
                        "method": m, "budget": t, "value": res.value, "first_plan_s": fp, "cpu_s": round(cpu, 4),
                        "wall_s": round(wall, 4), "load1": round(load, 2), "status": res.status.value})
                    say(f"scaling {inst.n_lines} lines {obj} {m} {t:g} s: {res.value:.4f}")
    return read_scaling(path)


def append_csv(path: Path, columns: Sequence[str], row: dict) -> None:
    from reports.campaign.tables import append_row as append

    append(path, row, columns)


def read_scaling(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k in ("lines", "machines"):
            r[k] = int(r[k])
        for k in ("budget", "value", "first_plan_s", "cpu_s", "wall_s", "load1"):
            r[k] = number(r[k])
    return rows


def scaling_markdown(rows: list[dict]) -> str:
    """One line per (lines, objective, method): time to the first plan and the value after each budget."""
    from reports.campaign.tables import markdown_table

    budgets = sorted({r["budget"] for r in rows})
    groups: dict[tuple, dict] = {}
    for r in rows:
        g = groups.setdefault((r["lines"], r["objective"], r["method"]),
                              {"lines": r["lines"], "machines": r["machines"], "objective": r["objective"],
                               "method": r["method"], "first": []})
        g[f"v{r['budget']:g}"] = r["value"]
        if r["first_plan_s"] is not None:
            g["first"].append(r["first_plan_s"])
    out = []
    for k in sorted(groups, key=lambda k: (k[0], OBJECTIVES.index(k[1]), k[2])):
        g = groups[k]
        g["first"] = min(g["first"]) if g["first"] else None
        out.append(g)
    cols = ["lines", "machines", "objective", "method", ("first", "first plan s")] + [
        (f"v{t:g}", f"value after {t:g} s") for t in budgets]
    return markdown_table(out, cols, floatfmt={"first": ".3f", **{f"v{t:g}": ".2f" for t in budgets}}, missing="-")


def instances_from(spec: str) -> Callable[[int, int], Instance]:
    mod, _, name = spec.partition(":")
    if not name:
        raise EdvrpError(f"--scaling: give MODULE:FUNCTION, got {spec!r}")
    return getattr(importlib.import_module(mod), name)


