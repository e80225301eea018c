"""Scaling of planning with the farm's size (issue 28, Deliver 5): 50 to 2000 lines.

For each field count F of ``--fields`` the large farm ``generate_instance(fields=F, machines=M,
seed=S, size="large")`` is generated (wall time measured, in this process) and written as a compact
matrix file (``instances.formats.npz``). Then every (method, objective, time limit) of ``--methods``,
``--objectives`` and ``--limits`` is solved **one at a time, each in a fresh Python process**
(``edvrp.solve`` after ``load_instance``, imports included, as a user's ``edvrp solve`` sees it), and
the row gives:

* ``wall``: the whole process (imports, loading, solve, scoring), and its CPU time (user + system);
* ``load``: imports + reading the file; ``first``: wall seconds from the process start to the
  search's first valid plan (the memetic search's ``time_to_first_s``, routing's ``first_plan_s``,
  both from the solve's start, plus ``load``);
* ``value`` of the returned plan (scored by the evaluator), its status (``not compiled``: the memetic
  search ran without its compiled kernels: their cache did not match the source, or they were still
  loading at the deadline and the first plan was returned), and the gap of memetic to routing on the
  same row's objective and limit;
* ``RSS``: the process's peak resident set (``os.wait4`` in a small launcher process), MB.

M is ``--machines`` (``auto``: 10 up to 20 fields, 20 beyond: the issue's 480-line/10-machine and
2000-line/20-machine farms). The memetic kernels are compiled (or loaded) once before the runs, so no
run compiles. The machine is shared: the load average before and after is printed.

Run::

    python -m reports.benchmarks.bench_scaling                      # 2, 4, 8, 20, 40, 80 fields, 1 and 10 s
    python -m reports.benchmarks.bench_scaling --quick              # 2, 20, 80 fields, memetic + routing, 1 s
    python -m reports.benchmarks.bench_scaling --limits 1,10,60 --markdown reports/scaling.md
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FIELDS = (2, 4, 8, 20, 40, 80)
QUICK_FIELDS = (2, 20, 80)


@dataclass(frozen=True)
class Farm:
    """One generated farm of the table."""

    fields: int
    lines: int
    machines: int
    generate_s: float
    npz_mb: float
    path: str


@dataclass(frozen=True)
class Run:
    """One solve in a fresh process."""

    farm: Farm
    method: str
    objective: str
    limit: float
    wall_s: float
    cpu_s: float
    load_s: float | None
    first_s: float | None
    value: float | None
    status: str
    rss_mb: float


def machines_for(fields: int, machines: str) -> int:
    """``--machines``: a count, or ``auto`` (10 up to 20 fields, 20 beyond)."""
    return (10 if fields <= 20 else 20) if machines == "auto" else int(machines)


def make_farm(fields: int, machines: int, seed: int, out: Path) -> Farm:
    """Generate the large farm and write it as ``.npz`` into ``out``."""
    from instances.formats.npz import save_npz
    from instances.generate.generator import generate_instance

    t = time.perf_counter()
    inst = generate_instance(fields=fields, machines=machines, seed=seed, size="large")
    gen = time.perf_counter() - t
    path = out / f"{inst.name}.npz"
    save_npz(inst, path)
    return Farm(fields, inst.n_lines, machines, gen, path.stat().st_size / 1e6, str(path))


def run_child(farm: Farm, method: str, objective: str, limit: float, seed: int) -> Run:
    """One solve in a fresh process (:func:`child`) started by the small launcher of
    :mod:`reports.benchmarks.bench_limits` (a child forked from this large process would inherit its
    high-water RSS): wall, CPU and peak RSS by ``os.wait4``."""
    from reports.benchmarks.bench_limits import _LAUNCH

    argv = [sys.executable, "-m", "reports.benchmarks.bench_scaling", "--child", farm.path, method, objective,
            str(limit), str(seed)]
    with tempfile.NamedTemporaryFile("r", suffix=".txt") as report:
        proc = subprocess.run([sys.executable, "-c", _LAUNCH, report.name, *argv], cwd=ROOT, capture_output=True,
                              stdin=subprocess.DEVNULL, check=False)
        wall_s, code_s, rss_s, cpu_s = Path(report.name).read_text().split()
    try:
        got = json.loads(proc.stdout.decode().strip().splitlines()[-1])
    except (ValueError, IndexError):
        tail = proc.stderr.decode(errors="replace").strip().splitlines()[-1:] or ["no output"]
        got = {"status": f"failed (exit {code_s}: {tail[0][:80]})"}
    return Run(farm, method, objective, limit, float(wall_s), float(cpu_s), got.get("load_s"), got.get("first_s"),
               got.get("value"), got["status"], float(rss_s) / 1024)


def child(path: str, method: str, objective: str, limit: float, seed: int) -> None:
    """The child process: load, solve through ``edvrp.solve``, print one JSON line."""
    t0 = time.perf_counter()
    import edvrp
    from instances.formats.io import load_instance

    inst = load_instance(path)
    load = time.perf_counter() - t0
    if method == "pyvrp":  # the peer of the bench extra, not an edvrp method: its own entry point, same budget
        from reports.benchmarks.peers.pyvrp_model import solve_pyvrp

        res = solve_pyvrp(inst, objective, time_limit=limit, seed=seed)
    else:
        res = edvrp.solve(inst, objective, method, time_limit=limit, seed=seed)
    stats = res.stats
    first = getattr(stats, "time_to_first_s", None)
    if first is None:
        first = getattr(stats, "first_plan_s", None)
    status = str(getattr(res.status, "value", res.status))
    if getattr(stats, "compiled", True) is False:  # the memetic search without its compiled kernels
        status += " (not compiled)"
    print(json.dumps({"load_s": load, "first_s": None if first is None else load + float(first),
                      "value": res.value, "status": status}))


def _f(v: float | None, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def table(runs: list[Run]) -> list[str]:
    """The markdown table of the runs, memetic's gap to routing on its row's farm, objective and limit."""
    ref = {(r.farm.fields, r.objective, r.limit): r.value for r in runs if r.method == "routing"}
    out = ["| fields | lines | M | method | objective | limit s | wall s | CPU s | load s | first plan s | value | "
           "vs routing | status | peak RSS MB |",
           "| ---: | ---: | ---: | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |"]
    for r in runs:
        other = ref.get((r.farm.fields, r.objective, r.limit))
        gap = (f"{100 * (r.value - other) / other:+.1f} %" if r.method != "routing" and r.value is not None
               and other else "")
        out.append(f"| {r.farm.fields} | {r.farm.lines} | {r.farm.machines} | {r.method} | {r.objective} | "
                   f"{r.limit:g} | {r.wall_s:.2f} | {r.cpu_s:.2f} | {_f(r.load_s, '.2f')} | {_f(r.first_s, '.2f')} | "
                   f"{_f(r.value, '.1f')} | {gap} | {r.status} | {r.rss_mb:.0f} |")
    return out


def farm_table(farms: list[Farm]) -> list[str]:
    out = ["| fields | lines | machines | generate s | .npz MB |", "| ---: | ---: | ---: | ---: | ---: |"]
    out += [f"| {f.fields} | {f.lines} | {f.machines} | {f.generate_s:.2f} | {f.npz_mb:.1f} |" for f in farms]
    return out


def _list(text: str, kind=str) -> list:
    return [kind(x) for x in text.split(",") if x.strip()]


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--child"]:
        child(argv[1], argv[2], argv[3], float(argv[4]), int(argv[5]))
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fields", default=None, help=f"field counts (default {','.join(map(str, FIELDS))})")
    ap.add_argument("--machines", default="auto", help="machines per farm, or auto (10 up to 20 fields, 20 beyond)")
    ap.add_argument("--methods", default="memetic,routing",
                    help="methods (default memetic,routing; pyvrp: the PyVRP peer of the bench extra)")
    ap.add_argument("--objectives", default="time,distance", help="objectives (default time,distance)")
    ap.add_argument("--limits", default="1,10", help="time limits in s (default 1,10)")
    ap.add_argument("--seed", type=int, default=0, help="farm seed (the solves use seed 0)")
    ap.add_argument("--quick", action="store_true",
                    help=f"fields {','.join(map(str, QUICK_FIELDS))}, objective time, limit 1 s")
    ap.add_argument("--out", default=None, help="keep the .npz farms in this directory (default: a temporary one)")
    ap.add_argument("--markdown", default=None, help="also write the tables and the command to this file")
    args = ap.parse_args(argv)
    fields = _list(args.fields, int) if args.fields else list(QUICK_FIELDS if args.quick else FIELDS)
    objectives = ["time"] if args.quick and args.objectives == "time,distance" else _list(args.objectives)
    limits = [1.0] if args.quick and args.limits == "1,10" else _list(args.limits, float)
    methods = _list(args.methods)
    from heuristics.memetic import compile_kernels

    compile_kernels()
    before = os.getloadavg()
    lines = [f"load average before: {' '.join(f'{x:.2f}' for x in before)}"]
    print(lines[0], flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out) if args.out else Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        farms, runs = [], []
        for f in fields:
            farm = make_farm(f, machines_for(f, args.machines), args.seed, out)
            farms.append(farm)
            print(farm_table([farm])[-1], flush=True)
            for objective in objectives:
                for limit in limits:
                    for method in methods:
                        runs.append(run_child(farm, method, objective, limit, 0))
                        print(table([runs[-1]])[-1], flush=True)
    after = os.getloadavg()
    firsts = [r.first_s for r in runs if r.method == "memetic" and r.first_s is not None]
    report = ["## Farms", "", *farm_table(farms), "", "## Solves (one at a time, each in a fresh process)", "",
              *table(runs), "", f"load average before {' '.join(f'{x:.2f}' for x in before)}, after "
              f"{' '.join(f'{x:.2f}' for x in after)}; {os.cpu_count()} cores"]
    if firsts:
        report.append(f"memetic first plan: median {statistics.median(firsts):.2f} s, worst {max(firsts):.2f} s "
                      "from the process start (imports and loading included)")
    print("\n".join(report))
    if args.markdown:
        from instances.formats.outputs import write_text

        cmd = "python -m reports.benchmarks.bench_scaling " + " ".join(argv)
        write_text(args.markdown, "\n".join(["# Scaling: 50 to 2000 lines", "", f"`{cmd.strip()}`", "",
                                             *report, ""]))


if __name__ == "__main__":
    main()
