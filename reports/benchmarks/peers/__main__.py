"""``python -m reports.benchmarks.peers``: run the peer benchmark (or its scaling table) and write its report."""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from instances.objectives import OBJECTIVES
from reports.benchmarks.peers import __doc__ as PACKAGE_DOC
from reports.benchmarks.peers.report import markdown
from reports.benchmarks.peers.runner import (
    BUDGET_METHODS,
    BUDGETS,
    CSV_PATH,
    MD_PATH,
    METHODS,
    MIP_LIMIT,
    farm_ids,
    pin_cpu,
    read_rows,
    run,
)
from reports.benchmarks.peers.scaling import (
    SCALING_BUDGETS,
    SCALING_CSV,
    SCALING_LINES,
    instances_from,
    read_scaling,
    run_scaling,
)


def _list(text: str) -> list[str]:
    return [x.strip() for x in text.split(",") if x.strip()]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m reports.benchmarks.peers", description=PACKAGE_DOC.split("\n\n")[0])
    p.add_argument("--farms", default=",".join(farm_ids()), help="farm ids (f1-m3 .. f6-m7, default)")
    p.add_argument("--budgets", default=",".join(f"{t:g}" for t in BUDGETS), help="wall seconds per solve")
    p.add_argument("--methods", default=",".join(METHODS), help=f"subset of {','.join(METHODS)}")
    p.add_argument("--objectives", default=",".join(OBJECTIVES))
    p.add_argument("--mip-limit", type=float, default=MIP_LIMIT, help="MIP seconds for the bound (0: none)")
    p.add_argument("--cpu", type=int, default=None,
                   help="core to pin to (default: the first allowed one; -1: leave the affinity alone)")
    p.add_argument("--csv", type=Path, default=CSV_PATH)
    p.add_argument("--md", type=Path, default=MD_PATH)
    p.add_argument("--report-only", action="store_true", help="only regenerate the markdown from the CSV")
    p.add_argument("--scaling", metavar="MODULE:FUNCTION", default=None,
                   help="run the scaling table with instances from f(lines, seed) instead of the benchmark")
    p.add_argument("--scaling-lines", default=",".join(str(n) for n in SCALING_LINES))
    p.add_argument("--scaling-budgets", default=",".join(f"{t:g}" for t in SCALING_BUDGETS))
    p.add_argument("--scaling-csv", type=Path, default=SCALING_CSV)
    a = p.parse_args(argv)
    logging.getLogger("pyvrp").setLevel(logging.WARNING)
    progress = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    methods = _list(a.methods)
    bad = [m for m in methods if m not in METHODS]
    if bad:
        p.error(f"--methods: {', '.join(bad)} not in {', '.join(METHODS)}")
    notes: list[str] = []
    if not a.report_only:
        cpus = pin_cpu(a.cpu)
        progress(f"affinity {sorted(cpus) if cpus else 'unknown'}, pid {os.getpid()}")
        if a.scaling:
            run_scaling(instances_from(a.scaling), [int(x) for x in _list(a.scaling_lines)],
                        [float(x) for x in _list(a.scaling_budgets)],
                        [m for m in methods if m in BUDGET_METHODS], _list(a.objectives), a.scaling_csv,
                        progress=progress)
        else:
            farms = _list(a.farms)
            unknown = [f for f in farms if f not in farm_ids()]
            if unknown:
                p.error(f"--farms: {', '.join(unknown)} not in {', '.join(farm_ids())}")
            notes = run(farms, [float(x) for x in _list(a.budgets)], methods, a.csv, a.mip_limit,
                        _list(a.objectives), progress)
    rows = read_rows(a.csv)
    scaling = read_scaling(a.scaling_csv) or None
    a.md.write_text(markdown(rows, notes, a.csv, a.md, scaling))
    print(f"wrote {a.md} ({len(rows)} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
