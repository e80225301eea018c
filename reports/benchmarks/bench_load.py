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

``--lines N`` measures a large matrix instead: an N-line random matrix written
by ``save_matrix`` (``edvrp-matrix/1``, full float precision) and its simple
plan, then, each in a fresh process, wall time, CPU time and peak RSS
(``os.wait4``) of ``edvrp evaluate`` and of the full-parse reference (the
whole file through ``json.loads`` into nested lists, then the instance: the
loader before the row reader). ``--geojson`` times ``edvrp import geojson`` of
metric circles of 500 to 2000 positions and the refusal of a 10 000-position
circle and a 50 000-position sawtooth (over the vertex cap).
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


def _peak(argv: list[str], env: dict[str, str]) -> tuple[float, float, float, int]:
    """(wall s, CPU s, peak RSS MB, exit code) of one fresh process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, ru = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    proc.stderr.close()
    return wall, ru.ru_utime + ru.ru_stime, ru.ru_maxrss / 1024, proc.returncode


_REFERENCE = ("import sys; from pathlib import Path; from instances.formats.io import instance_from_dict; "
              "from instances.formats.numbers import loads; "
              "instance_from_dict(loads(Path(sys.argv[1]).read_text(), sys.argv[1]), sys.argv[1])")


def bench_matrix(lines: int, runs: int) -> None:
    """``edvrp evaluate`` of an ``lines``-line matrix and the full-parse reference: wall, CPU, peak RSS."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    with tempfile.TemporaryDirectory() as tmp:
        matrix, plan = str(Path(tmp) / "m.json"), str(Path(tmp) / "p.json")
        subprocess.run([sys.executable, "-c",
                        "import sys; import numpy as np; from instances.formats.io import save_matrix, save_solution; "
                        "from instances.generate.random_matrix import random_matrix_instance; "
                        "from heuristics.simple import simple_plan; "
                        "inst = random_matrix_instance(np.random.default_rng(1), int(sys.argv[1]), 4, size=1000.0); "
                        "save_matrix(inst, sys.argv[2]); save_solution(simple_plan(inst), sys.argv[3])",
                        str(lines), matrix, plan], cwd=ROOT, env=env, check=True)
        size = Path(matrix).stat().st_size / 1e6
        print(f"{lines}-line matrix: {size:.0f} MB; medians of {runs}")
        print(f"{'command':28s} {'wall s':>7s} {'cpu s':>7s} {'peak MB':>8s}")
        rows = {"edvrp evaluate": [sys.executable, "-m", "edvrp.cli", "evaluate", matrix, plan],
                "full-parse load (before)": [sys.executable, "-c", _REFERENCE, matrix]}
        for name, cmd in rows.items():
            got = [_peak(cmd, env) for _ in range(runs)]
            if any(g[3] for g in got):
                print(f"{name:28s} failed (exit {got[0][3]})")
                continue
            print(f"{name:28s} {statistics.median(g[0] for g in got):7.2f} "
                  f"{statistics.median(g[1] for g in got):7.2f} {statistics.median(g[2] for g in got):8.0f}")


def bench_geojson(runs: int) -> None:
    """``edvrp import geojson`` of dense metric rings: wall time, and the refusals past the vertex cap."""
    import json
    import math

    def collection(ring: list[list[float]]) -> dict:
        return {"type": "FeatureCollection", "features": [
            {"type": "Feature", "properties": {"name": "f"}, "geometry": {"type": "Polygon", "coordinates": [ring]}},
            {"type": "Feature", "properties": {"role": "depot"}, "geometry": {"type": "Point",
                                                                                "coordinates": ring[0]}}]}

    def circle(n: int) -> list[list[float]]:
        pts = [[300.0 * math.cos(2 * math.pi * k / n), 300.0 * math.sin(2 * math.pi * k / n)] for k in range(n)]
        return pts + [pts[0]]

    top = [[600.0 - 600.0 * k / 24_999, 300.0 + 5.0 * (k % 2)] for k in range(25_000)]
    cases = {f"circle {n}": circle(n) for n in (500, 1000, 2000, 10_000)}
    cases["sawtooth 50000"] = [[0.0, 0.0], [600.0, 0.0], *top, [0.0, 0.0]]
    env = dict(os.environ, PYTHONPATH=str(ROOT), EDVRP_CACHE_DIR="")
    print(f"{'geojson':16s} {'wall s':>7s} {'peak MB':>8s} exit   (median of {runs})")
    with tempfile.TemporaryDirectory() as tmp:
        for name, ring in cases.items():
            src = Path(tmp) / "g.geojson"
            src.write_text(json.dumps(collection(ring)))
            cmd = [sys.executable, "-m", "edvrp.cli", "import", "geojson", str(src), "--swath-width", "12",
                   "--metric", "-o", str(Path(tmp) / "f.json")]
            got = [_peak(cmd, env) for _ in range(runs)]
            print(f"{name:16s} {statistics.median(g[0] for g in got):7.2f} "
                  f"{statistics.median(g[2] for g in got):8.0f} {got[0][3]}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m reports.benchmarks.bench_load", description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=None, help="runs per row (default 11; 3 with --lines or --geojson)")
    p.add_argument("--farm", type=Path, default=DEFAULT_FARM, help="farm file (default: the default farm)")
    p.add_argument("--lines", type=int, default=None, help="measure an N-line matrix instead (e.g. 2000)")
    p.add_argument("--geojson", action="store_true", help="measure GeoJSON imports of dense rings instead")
    args = p.parse_args(argv)
    if args.lines or args.geojson:
        if args.lines:
            bench_matrix(args.lines, args.runs or 3)
        if args.geojson:
            bench_geojson(args.runs or 3)
        return 0
    args.runs = args.runs or 11
    farm = str(args.farm.resolve())
    with tempfile.TemporaryDirectory() as tmp:
        plan = str(Path(tmp) / "plan.json")
        quiet = dict(os.environ, PYTHONPATH=str(ROOT), EDVRP_CACHE_DIR="")  # warms no cache
        subprocess.run([sys.executable, "-c",
                        "import sys; from instances.formats.io import load_instance, save_solution; "
                        "from heuristics.simple import simple_plan; "
                        "save_solution(simple_plan(load_instance(sys.argv[1])), sys.argv[2])", farm, plan],
                       cwd=ROOT, env=quiet, check=True)
        commands = {
            "load": [sys.executable, "-c", "import sys; from instances.formats.io import load_instance; "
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
