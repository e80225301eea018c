"""Start-up cost of a command: wall and CPU time of whole fresh processes, medians.

``python -m reports.benchmarks.bench_load [--runs N] [--farm FARM.json]`` times, each in a
new Python process (imports included, as a user sees it):

* ``load``: ``load_instance(FARM)`` (imports + JSON + geometry + d*);
* ``evaluate``: ``edvrp evaluate FARM PLAN`` (the whole command; the plan is
  the simple baseline, written to a temporary file first).

Each runs with a cold and a warm d* cache (``EDVRP_CACHE_DIR`` set to an empty
directory before every cold run, kept for the warm runs). CPU time is the
children's user + system time (``resource.getrusage``); the machine is shared,
so medians over ``--runs`` runs are reported.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_FARM = ROOT / "instances" / "data" / "default_farm.json"


def _timed(argv: list[str], env: dict[str, str]) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m reports.benchmarks.bench_load", description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=11, help="runs per row (default 11)")
    p.add_argument("--farm", type=Path, default=DEFAULT_FARM, help="farm file (default: the default farm)")
    args = p.parse_args(argv)
    farm = str(args.farm.resolve())
    with tempfile.TemporaryDirectory() as tmp:
        plan = str(Path(tmp) / "plan.json")
        quiet = dict(os.environ, PYTHONPATH=str(ROOT), EDVRP_CACHE_DIR="")  # warms no cache
        subprocess.run([sys.executable, "-c",
                        "import sys; from instances.io import load_instance, save_solution; "
                        "from heuristics.simple import simple_plan; "
                        "save_solution(simple_plan(load_instance(sys.argv[1])), sys.argv[2])", farm, plan],
                       cwd=ROOT, env=quiet, check=True)
        commands = {
            "load": [sys.executable, "-c", "import sys; from instances.io import load_instance; "
                                           "load_instance(sys.argv[1])", farm],
            "evaluate": [sys.executable, "-m", "edvrp.cli", "evaluate", farm, plan],
        }
        print(f"{'command':10s} {'cache':5s} {'wall ms':>8s} {'cpu ms':>8s}   (median of {args.runs})")
        for name, cmd in commands.items():
            for cache in ("cold", "warm"):
                walls, cpus = [], []
                cache_dir = Path(tmp) / f"cache-{name}"
                env = dict(os.environ, PYTHONPATH=str(ROOT), EDVRP_CACHE_DIR=str(cache_dir))
                for _ in range(args.runs):
                    if cache == "cold":
                        for f in cache_dir.glob("*"):
                            f.unlink()
                    else:
                        _timed(cmd, env) if not any(cache_dir.glob("*")) else None
                    w, c = _timed(cmd, env)
                    walls.append(w)
                    cpus.append(c)
                print(f"{name:10s} {cache:5s} {1000 * statistics.median(walls):8.0f} "
                      f"{1000 * statistics.median(cpus):8.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
