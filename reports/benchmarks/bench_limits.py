"""Time limits as wall-clock promises: every command's wall time against its ``--time-limit``.

``python -m reports.benchmarks.bench_limits [--runs 3] [--lines 2000] [--machines 20] [--limit 5]
[--large-limit 10] [--only default|large] [--out DIR]`` runs, each as a fresh ``edvrp`` process
(imports, loading, solving and writing included, as a user sees it), every command that takes a
time limit:

* ``solve`` with each method that runs on the instance (brute force only runs on tiny ones);
* ``certify`` (the memetic heuristic, the MIP and the bounds; makespan and distance) and ``replan`` without and
  with ``--certify mip``;
* ``render`` (farms only) and ``export`` (``-o``, and ``--geojson`` on farms).

on two instances (and the certify rows on every ``--farm FILE``): the bundled default farm, and a random
2000-line, 20-machine matrix
(:func:`instances.generate.random_matrix.random_matrix_instance`, seed 1) with a plan made by
:func:`heuristics.simple.simple_plan`. Each row gives the largest wall time of ``--runs`` runs,
its margin to the limit (the promise: at most limit + 0.25 s), the exit codes, the largest
``runtime_s`` the command reported (it must be the wall time from the command's start) and the
peak RSS of the process (measured by a small launcher process: a child of the benchmark itself,
which holds the 2000-line matrix while preparing it, inherited its peak RSS, 5 GB, as its own).
The machine is shared: the load average is printed with the table.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_FARM = ROOT / "instances" / "data" / "default_farm.json"
#: what a command may take beyond its limit
SLACK_S = 0.25
METHODS = ("oga", "oga-greedy", "oga-sort", "ga-no-order", "rand", "memetic", "mip", "routing")


@dataclass(frozen=True)
class Run:
    """One process: its wall time, exit code, the runtime it reported, its peak RSS, its CPU time (user +
    system) and the 1-minute load average when it ended."""

    wall_s: float
    code: int
    runtime_s: float | None
    rss_mb: float
    cpu_s: float = 0.0
    load: float = 0.0


def _edvrp() -> str:
    script = Path(sys.executable).with_name("edvrp")
    return str(script) if script.exists() else "edvrp"


#: a small process that starts the command and reports its wall time, exit code and peak RSS: a child
#: forked from this (large) process would inherit its high-water RSS as its own ``ru_maxrss``
_LAUNCH = """import os, sys, time
t = time.perf_counter()
pid = os.fork()
if pid == 0:
    os.execvp(sys.argv[2], sys.argv[2:])
_, status, usage = os.wait4(pid, 0)
wall = time.perf_counter() - t
with open(sys.argv[1], "w") as f:
    f.write(f"{wall} {os.waitstatus_to_exitcode(status)} {usage.ru_maxrss} {usage.ru_utime + usage.ru_stime}")
"""


def run_once(argv: list[str], cwd: Path) -> Run:
    """Run ``argv`` in a new process: wall time (from its fork to its end), exit code, reported ``runtime_s``
    and peak RSS (``os.wait4`` on it, in a small launcher process: see :data:`_LAUNCH`)."""
    with tempfile.TemporaryFile() as out, tempfile.NamedTemporaryFile("r", suffix=".txt") as report:
        subprocess.run([sys.executable, "-c", _LAUNCH, report.name, *argv], cwd=cwd, stdout=out,
                       stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, check=False)
        wall_s, code_s, rss_s, cpu_s = Path(report.name).read_text().split()
        wall, code, maxrss, cpu = float(wall_s), int(code_s), float(rss_s), float(cpu_s)
        out.seek(0)
        text = out.read()
    runtime = None
    try:
        doc = json.loads(text)
        if isinstance(doc, dict):
            runtime = doc.get("runtime_s")
            if runtime is None and isinstance(doc.get("result"), dict):
                runtime = doc["result"].get("runtime_s")
    except ValueError:
        pass
    return Run(wall, code, runtime, maxrss / 1024.0, cpu, os.getloadavg()[0])


@dataclass(frozen=True)
class Case:
    """One instance of the table: its file, a plan of it and the re-plan time (half its makespan)."""

    instance: str
    plan: str
    at: float


def _prepare(tmp: Path, name: str, lines: int, machines: int) -> Case:
    """The named instance (the default farm, or the large random matrix written into ``tmp``) and a plan."""
    import numpy as np

    from heuristics.simple import simple_plan
    from instances.evaluate import evaluate
    from instances.formats.io import load_instance, save_matrix, save_solution
    from instances.generate.random_matrix import random_matrix_instance

    if name == "default":
        path, inst = str(DEFAULT_FARM), load_instance(DEFAULT_FARM)
    else:
        path = str(tmp / "large.json")
        inst = random_matrix_instance(np.random.default_rng(1), lines, machines, size=2000.0, name="large")
        save_matrix(inst, path)
    plan = simple_plan(inst)
    save_solution(plan, tmp / f"{name}_plan.json")
    return Case(path, str(tmp / f"{name}_plan.json"), evaluate(inst, plan).values["time"] / 2)


def certify_commands(inst: str, limit: float) -> dict[str, list[str]]:
    """``certify`` (the memetic heuristic, the MIP or the objective's bounds) for the makespan and the distance."""
    t = ["--time-limit", f"{limit:g}"]
    cmd = ["certify", inst, "--heuristic", "memetic", *t, "--json", "-o", "out.json"]
    return {"certify": [*cmd, "--objective", "time"], "certify distance": [*cmd, "--objective", "distance"]}


def commands(inst: str, plan: str, limit: float, farm: bool, at: float) -> dict[str, list[str]]:
    """Every timed command on one instance (outputs go to the working directory)."""
    t = ["--time-limit", f"{limit:g}"]
    cmds = {f"solve {m}": ["solve", inst, "--method", m, "--objective", "time", *t, "--json", "-o", "out.json"]
            for m in METHODS}
    cmds.update(certify_commands(inst, limit))
    replan = ["replan", inst, plan, "--at", f"{at:g}", "--objective", "time", "--method", "memetic", *t,
              "--residual", "r.json", "-o", "s.json", "--json"]
    cmds["replan"] = replan
    cmds["replan --certify mip"] = [*replan, "--certify", "mip"]
    if farm:
        cmds["render"] = ["render", inst, plan, "-o", "fig.png", *t]
        cmds["export --geojson"] = ["export", inst, plan, "--geojson", "out.geojson", *t]
    cmds["export -o"] = ["export", inst, "-o", "out_matrix.json", *t]
    return cmds


def _row(name: str, label: str, limit: float, runs: list[Run]) -> tuple:
    """One table row: the slowest run's wall time and CPU, every exit code, the largest reported runtime_s,
    peak RSS and load."""
    worst = max(runs, key=lambda r: r.wall_s)
    reported = [r.runtime_s for r in runs if r.runtime_s is not None]
    return (name, label, limit, worst.wall_s, sorted({r.code for r in runs}), max(reported) if reported else None,
            max(r.rss_mb for r in runs), worst.cpu_s, max(r.load for r in runs))


def _print_row(r: tuple, runs: list[Run]) -> None:
    print(f"{r[0]:8s} {r[1]:22s} limit {r[2]:5.1f}  max wall {r[3]:7.2f}  over {r[3] - r[2]:+6.2f}  "
          f"exit {r[4]}  runtime_s {r[5] if r[5] is None else round(r[5], 2)}  rss {r[6]:7.0f} MB  "
          f"cpu {r[7]:6.2f} s  load {r[8]:.2f}  walls {[round(x.wall_s, 2) for x in runs]}", flush=True)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m reports.benchmarks.bench_limits", description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=3, help="runs per command (default 3; the table gives the max)")
    p.add_argument("--lines", type=int, default=2000, help="lines of the large matrix (default 2000)")
    p.add_argument("--machines", type=int, default=20, help="machines of the large matrix (default 20)")
    p.add_argument("--limit", type=float, default=5.0, help="time limit on the default farm (default 5 s)")
    p.add_argument("--large-limit", type=float, default=10.0, help="time limit on the large matrix (default 10 s)")
    p.add_argument("--only", choices=["default", "large", "farms"], default=None, help="one instance only "
                   "(farms: only the --farm files)")
    p.add_argument("--farm", action="append", default=[], metavar="FILE",
                   help="also run the certify rows on this instance file (repeatable; e.g. `edvrp generate --size "
                        "large --fields 40 -o farm40.npz`), with --large-limit")
    p.add_argument("--commands", nargs="+", default=None, help="only these rows (by name)")
    p.add_argument("--out", default=None,
                   help="working directory kept after the run (the large matrix large.json, the plans, the outputs); "
                        "default: a temporary one")
    args = p.parse_args(argv)
    exe = _edvrp()
    rows = []
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(args.out) if args.out else Path(tmpdir)
        tmp.mkdir(parents=True, exist_ok=True)
        for name in ("default", "large"):
            if args.only and name != args.only:
                continue
            limit = args.limit if name == "default" else args.large_limit
            case = _prepare(tmp, name, args.lines, args.machines)
            cmds = commands(case.instance, case.plan, limit, name == "default", case.at)
            for label, cmd in cmds.items():
                if args.commands and label not in args.commands:
                    continue
                runs = [run_once([exe, *cmd], tmp) for _ in range(args.runs)]
                rows.append(_row(name, label, limit, runs))
                _print_row(rows[-1], runs)
        for farm in args.farm if args.only in (None, "farms") else ():
            for label, cmd in certify_commands(str(Path(farm).resolve()), args.large_limit).items():
                if args.commands and label not in args.commands:
                    continue
                runs = [run_once([exe, *cmd], tmp) for _ in range(args.runs)]
                rows.append(_row(Path(farm).stem, label, args.large_limit, runs))
                _print_row(rows[-1], runs)
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    print()
    print("| instance | command | limit s | max wall s (of runs) | margin s (limit + 0.25 - wall) | exit | "
          "max runtime_s | peak RSS MB | CPU s (slowest run) | load (1 min) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, label, limit, wall, codes, rt, rss, cpu, load in rows:
        print(f"| {name} | {label} | {limit:g} | {wall:.2f} | {limit + SLACK_S - wall:+.2f} | "
              f"{','.join(map(str, codes))} | {'-' if rt is None else f'{rt:.2f}'} | {rss:.0f} | {cpu:.2f} | "
              f"{load:.2f} |")
    bad = [r for r in rows if r[3] > r[2] + SLACK_S]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
