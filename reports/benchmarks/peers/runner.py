"""The peer benchmark's runs: the 16 farms, one solve per (farm, objective, method, budget), the CSV rows.

Every method but PyVRP runs through :func:`edvrp.solve` (the registry's runner, its checks and
its re-scoring); PyVRP, the peer, through :func:`reports.benchmarks.peers.pyvrp_model.solve_pyvrp`.
One solve at a time, pinned to one core (:func:`pin_cpu`); every row records wall seconds, CPU
seconds (``time.process_time``, all threads of the process) and ``os.getloadavg()[0]`` after the
solve, and keeps its plan (JSON routes), so it can be re-scored and so the MIP's warm start is the
best plan of all rows, also after a resumed run.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.instance import Instance
from instances.objectives import OBJECTIVES
from instances.result import Result
from instances.solution import Solution
from reports import REPORTS_DIR, ROOT
from reports.benchmarks.peers.pyvrp_model import solve_pyvrp

CSV_PATH = REPORTS_DIR / "bench_peers.csv"
MD_PATH = REPORTS_DIR / "bench_peers.md"
DEFAULT_FARM = ROOT / "instances" / "data" / "default_farm.json"
FIELDS = (1, 2, 3, 4, 6)
MACHINES = (3, 5, 7)
BUDGETS = (1.0, 10.0)
#: Methods run per budget, then once per (farm, objective).
BUDGET_METHODS = ("routing", "pyvrp", "memetic")
METHODS = BUDGET_METHODS + ("oga", "mip")
MIP_LIMIT = 60.0
SEED = 0
#: Relative difference under which two values tie.
TIE = 1e-9
COLUMNS = ["farm", "instance", "lines", "machines", "objective", "method", "budget", "value", "distance", "time",
           "fuel", "cpu_s", "wall_s", "load1", "status", "bound", "seed", "note", "code", "plan"]


def farm_ids() -> list[str]:
    """The 16 farm ids: ``f{F}-m{M}`` for the paper grid, then ``default``."""
    return [f"f{f}-m{m}" for f in FIELDS for m in MACHINES] + ["default"]


def load_farm(farm: str) -> Instance:
    """The instance of a farm id (:func:`farm_ids`)."""
    from instances.formats.io import load_instance
    from instances.generate.generator import PUBLIC_SIDE, generate_instance

    if farm == "default":
        return load_instance(DEFAULT_FARM)
    try:
        f, m = (int(x[1:]) for x in farm.split("-"))
    except ValueError:
        raise EdvrpError(f"farm: {farm!r} is not one of {', '.join(farm_ids())}") from None
    if f not in FIELDS or m not in MACHINES:
        raise EdvrpError(f"farm: {farm!r} is not one of {', '.join(farm_ids())}")
    return generate_instance(fields=f, machines=m, seed=10 * f + m, sides=PUBLIC_SIDE)



def _plan_json(sol: Solution) -> str:
    return json.dumps([[list(s) for s in r] for r in sol.routes], separators=(",", ":"))


def plan_of(row: dict) -> Solution:
    """The plan stored in a CSV row."""
    return Solution(tuple(tuple(tuple(s) for s in r) for r in json.loads(row["plan"])))


def number(x: str) -> float | None:
    return None if x in ("", None, "None") else float(x)


def read_rows(path: Path = CSV_PATH) -> list[dict]:
    """The CSV rows with numbers parsed (empty cells -> None)."""
    from reports.campaign.tables import read_typed_rows

    return read_typed_rows(path, ints=("lines", "machines", "seed"),
                           floats=("budget", "value", "distance", "time", "fuel", "cpu_s", "wall_s", "load1",
                                   "bound"))


def append_row(path: Path, row: dict) -> None:
    """Append one row (:func:`reports.campaign.tables.append_row` with this benchmark's columns)."""
    from reports.campaign.tables import append_row as append

    append(path, row, COLUMNS)


def key(farm: str, objective: str, method: str, budget: float | None) -> tuple:
    return (farm, objective, method, None if budget is None else float(budget))


def row_key(row: dict) -> tuple:
    return key(row["farm"], row["objective"], row["method"], row["budget"])


def measure(fn: Callable[..., Result], *args: Any, **kwargs: Any) -> tuple[Result, float, float, float]:
    """Run ``fn(*args, **kwargs)``: its result, CPU seconds, wall seconds and the 1-min load after it."""
    c0, w0 = time.process_time(), time.perf_counter()
    res = fn(*args, **kwargs)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    return res, cpu, wall, os.getloadavg()[0]


def _row(farm: str, inst: Instance, obj: str, method: str, budget: float | None, res: Result, cpu: float,
         wall: float, load: float, note: str = "") -> dict:
    from reports.campaign.provenance import code_version

    values = evaluate(inst, res.solution).values  # re-scored here too: a row never holds a solver's own number
    return {"farm": farm, "instance": inst.name, "lines": inst.n_lines, "machines": inst.n_machines,
            "objective": obj, "method": method, "budget": budget, "value": values[obj], **values,
            "cpu_s": round(cpu, 4), "wall_s": round(wall, 4), "load1": round(load, 2), "status": res.status.value,
            "bound": res.bound if method == "mip" else None, "seed": res.seed, "note": note, "code": code_version(),
            "plan": _plan_json(res.solution)}



def solver(method: str) -> Callable[[Instance, str, float], Result]:
    """The solve of one method at budget T (seconds): ``f(instance, objective, T) -> Result``."""
    import edvrp

    if method == "routing":
        return lambda inst, obj, t: edvrp.solve(inst, obj, "routing", time_limit=t)
    if method == "pyvrp":
        return lambda inst, obj, t: solve_pyvrp(inst, obj, time_limit=t, seed=SEED)
    if method == "memetic":
        from heuristics.params import MemeticParams

        # the wall budget alone stops it (its default iteration budget would end some runs early)
        return lambda inst, obj, t: edvrp.solve(inst, obj, "memetic", time_limit=t, seed=SEED,
                                                params=MemeticParams(iterations=None))
    if method == "oga":  # the paper's configuration: its own iteration budget, whatever T
        return lambda inst, obj, t: edvrp.solve(inst, obj, "oga", seed=SEED)
    raise EdvrpError(f"method: {method!r} is not one of {', '.join(METHODS)}")


def pin_cpu(cpu: int | None) -> set[int] | None:
    """Pin this process to one core (``cpu``, default the first allowed) and return the new affinity.

    ``cpu < 0`` leaves the affinity alone (e.g. under ``taskset -c 0``).
    """
    if not hasattr(os, "sched_setaffinity"):
        return None
    allowed = sorted(os.sched_getaffinity(0))
    if cpu is not None and cpu < 0:
        return set(allowed)
    target = allowed[0] if cpu is None else cpu
    os.sched_setaffinity(0, {target})
    return os.sched_getaffinity(0)



def warm_up_solvers(methods: Sequence[str]) -> None:
    """Import and compile every method once on a tiny farm, so no row pays for it."""
    from instances.generate.generator import generate_instance

    tiny = generate_instance(lines=6, machines=2, seed=0)
    if "memetic" in methods:
        from heuristics.memetic import compile_kernels

        compile_kernels()  # loaded (or compiled) untimed: a 0.2 s warm-up run alone may not finish loading them
    for m in methods:
        if m == "mip":
            continue
        for obj in ("distance", "time"):
            solver(m)(tiny, obj, 0.2)


def run(farms: Sequence[str], budgets: Sequence[float], methods: Sequence[str], path: Path = CSV_PATH,
        mip_limit: float = MIP_LIMIT, objectives: Sequence[str] = OBJECTIVES,
        progress: Callable[[str], None] | None = None, warm_up: bool = True) -> list[str]:
    """Run the benchmark, appending one CSV row per solve and skipping rows already in ``path``.

    Per farm and objective: for each budget routing, PyVRP and the new
    heuristic; then OGA; then the MIP warm-started from the best plan of all
    rows so far. ``warm_up`` first runs every method on a tiny farm, so that
    no row pays for imports or numba compilation.

    Returns the notes for the report (none so far: every method is registered).
    """
    notes: list[str] = []
    rows = read_rows(path)
    done = {row_key(r) for r in rows}
    if warm_up:
        warm_up_solvers([m for m in methods if _needs_run(m, farms, budgets, objectives, done)])
    say = progress or (lambda s: None)
    t_start = time.perf_counter()
    for i, farm in enumerate(farms, start=1):
        inst = load_farm(farm)
        for obj in objectives:
            say(f"[{i}/{len(farms)}] {farm} ({inst.n_lines} lines, {inst.n_machines} machines) {obj}  "
                f"elapsed {time.perf_counter() - t_start:.0f} s  load {os.getloadavg()[0]:.2f}")
            for t in budgets:
                for m in BUDGET_METHODS:
                    if m not in methods or key(farm, obj, m, t) in done:
                        continue
                    res, cpu, wall, load = measure(solver(m), inst, obj, t)
                    row = _row(farm, inst, obj, m, t, res, cpu, wall, load)
                    append_row(path, row)
                    rows.append(read_back(row))
                    say(f"    {m:8s} {t:g} s: {res.value:.4f} ({res.status.value}, cpu {cpu:.2f} s)")
            if "oga" in methods and key(farm, obj, "oga", None) not in done:
                res, cpu, wall, load = measure(solver("oga"), inst, obj, 0.0)
                row = _row(farm, inst, obj, "oga", None, res, cpu, wall, load)
                append_row(path, row)
                rows.append(read_back(row))
                say(f"    oga        : {res.value:.4f} (cpu {cpu:.2f} s)")
            if "mip" in methods and mip_limit > 0 and key(farm, obj, "mip", mip_limit) not in done:
                res, cpu, wall, load, src = _mip(inst, farm, obj, rows, mip_limit)
                row = _row(farm, inst, obj, "mip", mip_limit, res, cpu, wall, load, note=f"warm start: {src}")
                append_row(path, row)
                rows.append(read_back(row))
                say(f"    mip {mip_limit:g} s: bound {res.bound} value {res.value:.4f} ({res.status.value})")
    return notes


def _needs_run(method: str, farms, budgets, objectives, done) -> bool:
    if method in BUDGET_METHODS:
        return any(key(f, o, method, t) not in done for f in farms for o in objectives for t in budgets)
    return any(key(f, o, method, None) not in done for f in farms for o in objectives)


def read_back(row: dict) -> dict:
    """A freshly written row as :func:`read_rows` would give it."""
    out = dict(row)
    for k in ("budget", "value", "distance", "time", "fuel", "cpu_s", "wall_s", "load1", "bound"):
        out[k] = None if out.get(k) is None else float(out[k])
    return out


def _mip(inst: Instance, farm: str, obj: str, rows: list[dict], limit: float):
    """The MIP warm-started from the best plan in ``rows`` for (farm, objective)."""
    import edvrp

    mine = [r for r in rows if r["farm"] == farm and r["objective"] == obj and r.get("plan")]
    start, src = None, "none"
    if mine:
        best = min(mine, key=lambda r: r["value"])
        start = plan_of(best)
        src = best["method"] + ("" if best["budget"] is None else f"@{best['budget']:g}s")
    res, cpu, wall, load = measure(edvrp.solve, inst, obj, "mip", time_limit=limit, warm_start=start)
    return res, cpu, wall, load, src


