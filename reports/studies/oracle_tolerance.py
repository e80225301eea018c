"""OGA's gap on the regression oracle, and the committed tolerance it must stay within.

Usage::

    python -m reports.studies.oracle_tolerance            # measure, write instances/oracle/data/tolerance.json
                                                  # (and oga_gaps_<config>.csv: every run's gap)
    python -m reports.studies.oracle_tolerance --check    # measure and compare with the committed file

For every proven (farm, objective) of ``manifest.csv`` (:mod:`reports.studies.build_oracle`),
OGA runs with a fixed configuration and fixed seeds; its gap on one run is

.. math::  g = (h - z^*) / h

(h OGA's value re-scored by the evaluator, z* the proven optimum; the same
definition as the certified gap of ``edvrp certify``). Per objective the file
stores the mean and the max of g over farms and seeds, measured, and the
tolerance = measured x :data:`FACTOR` + an absolute slack (:data:`SLACK_MEAN`,
:data:`SLACK_MAX`): OGA is deterministic for a fixed seed, so the margin only
absorbs floating-point differences between platforms and harmless changes; a
change that makes OGA clearly worse on the suite fails ``tests/test_oracle.py``.

Two configurations (:data:`CONFIGS`): ``default`` (population 100, 100
generations, seed 0: the default test, a few seconds per objective) and
``paper`` (the paper's 200 x 200, seeds 0, 1, 2: the slow test).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import edvrp
from instances.oracle.suite import OBJECTIVES, ORACLE_DIR, TOLERANCE_FILE, gaps_against, load_tolerance, read_manifest

FACTOR = 1.25
SLACK_MEAN = 0.002
SLACK_MAX = 0.005

#: name -> OGA parameters (population, generations) and seeds; ``memetic-1s`` is the memetic search
#: with a 1 s time limit (issue 13's oracle target), next to OGA's (timed, so not a default test).
CONFIGS: dict[str, dict[str, Any]] = {
    "default": {"population": 100, "generations": 100, "seeds": [0]},
    "paper": {"population": 200, "generations": 200, "seeds": [0, 1, 2]},
    "memetic-1s": {"method": "memetic", "time_limit": 1.0, "seeds": [0]},
}


def oga_gaps(config: str | dict[str, Any], rows: list[dict] | None = None,
             objectives: Sequence[str] = OBJECTIVES) -> list[dict[str, Any]]:
    """OGA's gap on every manifest row (and seed) of ``objectives``
    (:func:`instances.oracle.suite.gaps_against`).

    Returns
    -------
    list of dict
        farm, objective, seed, optimum, oga (value), gap.
    """
    cfg = CONFIGS[config] if isinstance(config, str) else config
    rows = read_manifest() if rows is None else rows
    if cfg.get("method") == "memetic":
        from heuristics.memetic import compile_kernels
        from heuristics.params import MemeticParams

        compile_kernels()  # loaded once, outside the timed solves
        limit = float(cfg["time_limit"])

        def run(inst: Any, obj: str, seed: int) -> Any:
            return edvrp.solve(inst, obj, "memetic", params=MemeticParams(iterations=None), seed=seed,
                               time_limit=limit)
    else:
        from heuristics.params import OGAParams

        params = OGAParams(population=cfg["population"], generations=cfg["generations"])

        def run(inst: Any, obj: str, seed: int) -> Any:
            return edvrp.solve(inst, obj, "oga", params=params, seed=seed)
    out = []
    for seed in cfg["seeds"]:
        for g in gaps_against(lambda inst, obj, seed=seed: run(inst, obj, seed), rows, objectives):
            out.append({"farm": g["farm"], "objective": g["objective"], "seed": seed, "optimum": g["optimum"],
                        "oga": g["value"], "gap": g["gap"]})
    order = {(r["farm"], r["objective"]): i for i, r in enumerate(rows)}
    out.sort(key=lambda g: (order[g["farm"], g["objective"]], g["seed"]))
    return out


def summarise(gaps: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Per objective: runs, mean and max gap, and the share of runs that hit the optimum."""
    out = {}
    for obj in OBJECTIVES:
        g = [x["gap"] for x in gaps if x["objective"] == obj]
        if g:
            out[obj] = {"runs": len(g), "mean": sum(g) / len(g), "max": max(g),
                        "optimal_share": sum(v <= 1e-9 for v in g) / len(g)}
    return out


def tolerance_entry(config: str, gaps: list[dict[str, Any]]) -> dict[str, Any]:
    """The tolerance-file entry of one configuration: measured values and limits."""
    cfg = CONFIGS[config]
    per = {}
    for obj, s in summarise(gaps).items():
        per[obj] = {**s, "mean_tolerance": s["mean"] * FACTOR + SLACK_MEAN,
                    "max_tolerance": s["max"] * FACTOR + SLACK_MAX}
    return {**cfg, "objectives": per}


def write_gaps(path: Path, gaps: list[dict[str, Any]]) -> None:
    """Every run's gap (farm, objective, seed, optimum, oga, gap) as CSV, for inspection."""
    import csv

    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=["farm", "objective", "seed", "optimum", "oga", "gap"], lineterminator="\n")
        w.writeheader()
        w.writerows({k: repr(v) if isinstance(v, float) else v for k, v in g.items()} for g in gaps)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m reports.studies.oracle_tolerance", description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="compare with the committed tolerance instead of writing")
    p.add_argument("--configs", nargs="+", default=list(CONFIGS), choices=list(CONFIGS))
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    doc = {"gap": "(OGA - optimum) / OGA per (farm, objective, seed) of manifest.csv",
           "tolerance": f"measured x {FACTOR} + {SLACK_MEAN} (mean), x {FACTOR} + {SLACK_MAX} (max)",
           "rebuild": "python -m reports.studies.oracle_tolerance", "configs": {}}
    old = load_tolerance() if TOLERANCE_FILE.exists() else None
    bad = 0
    for name in args.configs:
        gaps = oga_gaps(name)
        entry = tolerance_entry(name, gaps)
        if not args.check:
            write_gaps(ORACLE_DIR / f"oga_gaps_{name}.csv", gaps)
        doc["configs"][name] = entry
        for obj, e in entry["objectives"].items():
            line = (f"{name:8s} {obj:8s} runs {e['runs']:3d}  mean {100 * e['mean']:.3f} %  max {100 * e['max']:.3f} %"
                    f"  optimal {100 * e['optimal_share']:.0f} %")
            if args.check and old is not None:
                lim = old["configs"][name]["objectives"][obj]
                ok = e["mean"] <= lim["mean_tolerance"] and e["max"] <= lim["max_tolerance"]
                bad += not ok
                line += f"   limits {100 * lim['mean_tolerance']:.3f} / {100 * lim['max_tolerance']:.3f} %" \
                        f" {'ok' if ok else 'EXCEEDED'}"
            print(line)
    if not args.check:
        if old is not None:  # keep configurations not re-measured
            for name, e in old.get("configs", {}).items():
                doc["configs"].setdefault(name, e)
        TOLERANCE_FILE.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
        print(f"wrote {TOLERANCE_FILE}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
