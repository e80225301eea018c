"""The regression oracle: committed small farms with proven optima (``instances/oracle/data/``).

The suite (:data:`SUITE`) is 35 small farms (6-20 lines, 1-4 fields, 2-4
machines), each :func:`instances.oracle.crop.small_farm` of the paper's generator, stored
as ``farms/<name>.json`` (``edvrp-matrix/1``). ``manifest.csv`` lists every
(farm, objective) pair whose optimum the MIP proved (and brute force confirmed
where L <= 8), with the optimal routes; :func:`read_manifest` reads it.

To test a changed heuristic against it, :func:`gaps_against` runs any solve
function on every proven pair and returns its relative gap
(value - optimum) / value; ``tolerance.json`` (:func:`load_tolerance`) holds the
gaps OGA is allowed. The suite is rebuilt by ``python -m reports.studies.build_oracle``
and the tolerance by ``python -m reports.studies.oracle_tolerance``.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from instances.objectives import OBJECTIVES

ORACLE_DIR = Path(__file__).resolve().parent / "data"
MANIFEST = ORACLE_DIR / "manifest.csv"
TOLERANCE_FILE = ORACLE_DIR / "tolerance.json"

#: (fields, lines, machines) of every oracle farm; the seed is 100 + its position.
SUITE: tuple[tuple[int, int, int], ...] = (
    (1, 6, 2), (1, 6, 3), (1, 6, 4), (2, 6, 2), (2, 6, 3), (2, 6, 4), (3, 6, 2), (3, 6, 3), (4, 6, 2),
    (4, 6, 3),
    (1, 7, 2), (1, 7, 3), (2, 7, 2), (2, 7, 3), (3, 7, 2), (4, 7, 3),
    (1, 8, 2), (1, 8, 3), (2, 8, 2), (2, 8, 4), (3, 8, 3), (4, 8, 2),
    (1, 10, 2), (2, 10, 3), (3, 10, 2), (4, 10, 4),
    (1, 12, 3), (2, 12, 2), (4, 12, 3),
    (2, 14, 3), (3, 14, 4), (3, 16, 2), (1, 18, 2), (2, 20, 4), (4, 20, 3),
)

MANIFEST_COLUMNS = ("farm", "file", "objective", "optimum", "proven_by", "solve_time_s", "bound",
                    "lines", "fields", "machines", "seed", "routes")


def farm_specs() -> list[dict[str, int]]:
    """The suite as dicts: fields, lines, machines, seed, name."""
    out = []
    for i, (f, n, m) in enumerate(SUITE):
        seed = 100 + i
        out.append({"fields": f, "lines": n, "machines": m, "seed": seed,
                    "name": f"small-f{f}-l{n}-m{m}-s{seed}"})
    return out


def read_manifest(path: str | Path | None = None) -> list[dict[str, Any]]:
    """The manifest's rows with numbers parsed and ``routes`` as tuples of (line, entrance)."""
    path = MANIFEST if path is None else Path(path)
    rows = []
    with open(path, newline="", encoding="utf-8") as fh:
        for r in csv.DictReader(fh):
            r = dict(r)
            for k in ("optimum", "solve_time_s"):
                r[k] = float(r[k])
            r["bound"] = float(r["bound"]) if r["bound"] else None
            for k in ("lines", "fields", "machines", "seed"):
                r[k] = int(r[k])
            r["routes"] = tuple(tuple((int(p), int(e)) for p, e in route) for route in json.loads(r["routes"]))
            rows.append(r)
    return rows


def write_manifest(path: str | Path, rows: list[dict[str, Any]]) -> None:
    """Write manifest rows (lists as compact JSON, floats by repr so they read back exactly)."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=MANIFEST_COLUMNS, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: (json.dumps(v, separators=(",", ":")) if isinstance(v, (list, tuple)) else
                            repr(v) if isinstance(v, float) else v) for k, v in r.items()})


def load_tolerance(path: str | Path = TOLERANCE_FILE) -> dict[str, Any]:
    """The committed tolerance file (per configuration and objective: measured and allowed gaps)."""
    return json.loads(Path(path).read_text(encoding="utf-8"))


def gaps_against(solve: Callable[[Any, str], Any], rows: list[dict[str, Any]] | None = None,
                 objectives: Sequence[str] = OBJECTIVES) -> list[dict[str, Any]]:
    """Run ``solve(instance, objective)`` on every proven pair; its value's gap to the optimum.

    ``solve`` returns a :class:`~instances.solution.Solution` or anything with a
    ``.solution`` (a :class:`~instances.result.Result`); the plan is validated and
    re-scored here by the one evaluator.

    Returns
    -------
    list of dict
        farm, objective, optimum, value, gap = (value - optimum) / value.
    """
    from instances.evaluate import evaluate
    from instances.formats.io import load_instance

    rows = read_manifest() if rows is None else rows
    cache: dict[str, Any] = {}
    out = []
    for r in rows:
        if r["objective"] not in objectives:
            continue
        inst = cache.get(r["file"])
        if inst is None:
            inst = cache[r["file"]] = load_instance(ORACLE_DIR / r["file"])
        got = solve(inst, r["objective"])
        plan = getattr(got, "solution", got)
        v = evaluate(inst, plan).value(r["objective"])
        out.append({"farm": r["farm"], "objective": r["objective"], "optimum": r["optimum"], "value": v,
                    "gap": 0.0 if v <= 0 else (v - r["optimum"]) / v})
    return out


__all__ = ["ORACLE_DIR", "MANIFEST", "TOLERANCE_FILE", "SUITE", "MANIFEST_COLUMNS", "farm_specs", "read_manifest",
           "write_manifest", "load_tolerance", "gaps_against"]
