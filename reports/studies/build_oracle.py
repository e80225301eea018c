"""Rebuild the regression oracle: small farms with their proven optima (``instances/oracle/data/``).

Usage::

    python -m reports.studies.build_oracle                 # resume: only missing (farm, objective) runs
    python -m reports.studies.build_oracle --fresh         # solve everything again
    python -m reports.studies.build_oracle --processes 1   # in this process (debugging)
    python -m reports.studies.build_oracle --retry-unproven  # rerun the pairs the MIP did not prove

Steps:

1. write the farms of :data:`SUITE` (``farms/<name>.json``, ``edvrp-matrix/1``), each
   :func:`instances.oracle.crop.small_farm` -- a paper-like farm of
   :func:`instances.generate.generator.generate_instance` of which only some blocks of
   neighbouring lines are due (see :mod:`instances.oracle.crop`);
2. one campaign task per (farm, objective) (:func:`reports.campaign.run_campaign`,
   resumable, ``runs.csv``): the MIP (``edvrp.solve(..., "mip")``), warm-started
   from a small fixed OGA run, with the time limit of :func:`time_limit_for` (makespan:
   :func:`models.certify.certify_plan` from OGA's and the memetic search's plans, i.e.
   the column-generation bound of :mod:`models.makespan.bounds`, then the MIP); where
   L <= 8 also brute force (``edvrp.solve(..., "brute")``), which must agree;
3. ``manifest.csv``: only the (farm, objective) pairs whose optimum the MIP *proved*
   (status ``optimal``, and the brute-force value equal where it ran), with the optimum
   re-scored by :func:`instances.evaluate.evaluate`, how it was proven and the solve time.

The OGA tolerance (``tolerance.json``) is measured separately by
:mod:`reports.studies.oracle_tolerance`.
"""

from __future__ import annotations

import argparse
import csv
import json
import logging
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from instances.oracle.suite import OBJECTIVES, ORACLE_DIR, farm_specs, write_manifest

log = logging.getLogger(__name__)

AGREE_RTOL = 1e-6  # MIP optimum vs brute force (relative)


def time_limit_for(objective: str, lines: int) -> float:
    """Seconds per task: makespan proofs are the hard ones (the 16-20-line farms need about three minutes)."""
    if objective == "time":
        return 120.0 if lines <= 12 else 180.0
    return 120.0


def write_farms(out: Path, overwrite: bool = False) -> list[dict[str, Any]]:
    """Write (or keep, when identical) every suite farm; returns the specs with their file.

    Raises
    ------
    EdvrpError
        When a stored farm differs from the one generated now (the generator or the
        geometry changed) and not ``overwrite``: its stored optima would be stale.
    """
    from instances.errors import EdvrpError
    from instances.formats.io import instance_to_matrix_dict, read_json, save_matrix
    from instances.oracle.crop import small_farm

    (out / "farms").mkdir(parents=True, exist_ok=True)
    specs = []
    for s in farm_specs():
        inst = small_farm(s["fields"], s["lines"], s["machines"], s["seed"])
        path = out / "farms" / f"{s['name']}.json"
        if path.exists() and read_json(path) != json.loads(json.dumps(instance_to_matrix_dict(inst))):
            if not overwrite:
                raise EdvrpError(f"{path}: differs from the farm generated now (generator or geometry "
                                 f"changed); rebuild everything with --fresh")
            log.warning("%s: regenerated (differs from the stored farm)", path)
            save_matrix(inst, path)
        elif not path.exists():
            save_matrix(inst, path)
        specs.append({**s, "file": f"farms/{path.name}"})
    return specs


def solve_task(task: dict) -> list[dict]:
    """Campaign worker: the MIP (and brute force where L <= 8) on one (farm, objective)."""
    import edvrp
    from heuristics.params import MemeticParams, OGAParams
    from instances.formats.io import load_instance

    inst = load_instance(Path(task["dir"]) / task["file"])
    obj = task["objective"]
    start = edvrp.solve(inst, obj, "oga", params=OGAParams(population=100, generations=100), seed=0)
    t0 = time.perf_counter()
    if obj == "time":
        # makespan: the memetic plan as a second start, then the column-generation bound and the MIP
        # (models.certify.certify_plan); "optimal" only when the bound meets the best plan
        from instances.stopping import Deadline
        from models.certify import certify_plan

        mem = edvrp.solve(inst, obj, "memetic", params=MemeticParams(iterations=1000), seed=0)
        res = certify_plan(inst, obj, start, exact="mip", deadline=Deadline(task["time_limit"]), seed=0,
                           incumbent=mem)
        prover = res.stats.bound_source
    else:
        res = edvrp.solve(inst, obj, "mip", time_limit=task["time_limit"], warm_start=start.solution, seed=0)
        prover = "mip"
    mip_time = time.perf_counter() - t0
    row: dict[str, Any] = {"farm": task["farm"], "objective": obj, "file": task["file"],
                           "lines": inst.n_lines, "machines": inst.n_machines, "prover": prover,
                           "mip_status": res.status.value, "mip_value": res.value,
                           "mip_bound": res.bound, "mip_gap": res.gap,
                           "mip_time_s": round(mip_time, 3), "time_limit": task["time_limit"],
                           "start_value": start.value,
                           "routes": [[list(s) for s in r] for r in res.routes]}
    if inst.n_lines <= 8 and inst.n_machines <= 4:
        t0 = time.perf_counter()
        b = edvrp.solve(inst, obj, "brute")
        row["brute_value"] = b.value
        row["brute_time_s"] = round(time.perf_counter() - t0, 3)
    return [row]


def manifest_rows(runs: list[dict], specs: list[dict]) -> list[dict]:
    """The proven (farm, objective) pairs of the campaign rows, in suite order."""
    by_name = {s["name"]: s for s in specs}
    out = []
    for r in runs:
        if r.get("error") or r.get("mip_status") != "optimal" or r["farm"] not in by_name:
            continue
        how = r.get("prover") or "mip"
        if r.get("brute_value") is not None:
            if abs(r["brute_value"] - r["mip_value"]) > AGREE_RTOL * max(1.0, abs(r["brute_value"])):
                logging.getLogger(__name__).error("%s %s: MIP %.9g != brute force %.9g; left out",
                                                  r["farm"], r["objective"], r["mip_value"], r["brute_value"])
                continue
            how = f"{how}+brute"
        s = by_name[r["farm"]]
        out.append({"farm": r["farm"], "file": s["file"], "objective": r["objective"],
                    "optimum": r["mip_value"], "proven_by": how, "solve_time_s": r["mip_time_s"],
                    "bound": r["mip_bound"], "lines": s["lines"], "fields": s["fields"],
                    "machines": s["machines"], "seed": s["seed"], "routes": r["routes"]})
    order = {(s["name"], o): i for i, (s, o) in enumerate((s, o) for s in specs for o in OBJECTIVES)}
    out.sort(key=lambda r: order[r["farm"], r["objective"]])
    return out


def drop_unproven(csv_path: Path) -> int:
    """Remove the rows whose MIP did not prove optimality (so the campaign runs them again)."""
    if not csv_path.exists():
        return 0
    with open(csv_path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        return 0
    col = rows[0].index("mip_status")
    keep = [rows[0]] + [r for r in rows[1:] if len(r) > col and r[col] == "optimal"]
    with open(csv_path, "w", newline="", encoding="utf-8") as fh:
        csv.writer(fh, lineterminator="\n").writerows(keep)
    return len(rows) - len(keep)


def main(argv: Sequence[str] | None = None) -> int:
    from reports.campaign import add_campaign_args, campaign_kwargs, run_campaign

    p = argparse.ArgumentParser(prog="python -m reports.studies.build_oracle", description=__doc__.splitlines()[0])
    add_campaign_args(p, default_out=ORACLE_DIR)
    p.add_argument("--makespan-limit", type=float, default=None, metavar="S",
                   help="seconds per makespan task instead of time_limit_for's (e.g. a long retry of the last ones)")
    p.add_argument("--retry-unproven", action="store_true",
                   help="solve again the (farm, objective) pairs whose MIP ran out of time (e.g. after a MIP change)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    out = Path(args.out)
    from instances.errors import EdvrpError

    try:
        specs = write_farms(out, overwrite=args.fresh)
    except EdvrpError as exc:
        print(f"build_oracle: error: {exc}", file=sys.stderr)
        return 2
    tasks = [{"farm": s["name"], "objective": o, "file": s["file"], "dir": str(out.resolve()),
              "time_limit": (args.makespan_limit if o == "time" and args.makespan_limit else
                             time_limit_for(o, s["lines"]))} for s in specs for o in OBJECTIVES]
    kw = campaign_kwargs(args, "runs.csv")
    if args.retry_unproven and not args.fresh:
        print(f"retrying {drop_unproven(kw['csv_path'])} unproven run(s)")
    runs = run_campaign(tasks, solve_task, key=("farm", "objective"), desc="oracle", **kw)
    rows = manifest_rows(runs, specs)
    write_manifest(out / "manifest.csv", rows)
    per = {o: sum(r["objective"] == o for r in rows) for o in OBJECTIVES}
    print(f"wrote {out / 'manifest.csv'}: {len(rows)} proven optima over {len(specs)} farms "
          f"({', '.join(f'{o} {n}' for o, n in per.items())})")
    return 0


if __name__ == "__main__":
    from reports.campaign import run_main

    sys.exit(run_main(main))
