"""Node counts (lines + depot) of generated farms over many seeds.

For each (fields, w) it generates farms for seeds 0..N-1 and reports the
min / median / max / mean node count, the share within 30-50 nodes, the mean
number of redraws, and the median wall time per generated farm (geometry,
graph and d*). Writes ``reports/node_counts.md``.

Usage::

    .venv/bin/python -m reports.studies.node_counts [--seeds 100] [-o reports/node_counts.md]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from instances.generate.generator import FIELD_COUNTS, PUBLIC_SIDE, SIDE, SWATH_WIDTHS, generate_instance
from reports import REPORTS_DIR


def measure(seeds: int) -> list[dict]:
    rows = []
    for f in FIELD_COUNTS:
        for w in SWATH_WIDTHS:
            nodes, times, attempts = [], [], []
            for s in range(seeds):
                t0 = time.perf_counter()
                inst = generate_instance(fields=f, machines=4, seed=s, swath_width=w)
                times.append(time.perf_counter() - t0)
                nodes.append(inst.n_lines + 1)
                attempts.append(inst.meta["drawn"]["attempts"])
            n = np.array(nodes)
            rows.append({"fields": f, "w": w, "W": SIDE[f, w], "min": int(n.min()),
                         "median": float(np.median(n)), "max": int(n.max()), "mean": float(n.mean()),
                         "share_30_50": float(np.mean((n >= 30) & (n <= 50))),
                         "attempts": float(np.mean(attempts)), "time_ms": 1000 * float(np.median(times))})
            print(f"fields {f} w {w:g}: median {rows[-1]['median']:.0f} nodes, "
                  f"{rows[-1]['time_ms']:.0f} ms/farm", file=sys.stderr, flush=True)
    return rows


def to_markdown(rows: list[dict], seeds: int) -> str:
    out = [
        "# Node counts of generated farms",
        "",
        f"Nodes = working lines + depot, over seeds 0..{seeds - 1} for each (fields, w) "
        "(`generate_instance(fields=F, machines=4, seed=s, swath_width=w)`). W is the drawn side "
        "range of the square; redraws = mean number of draws until every field has >= 4 lines and "
        "the farm >= 20; time = median wall time per generated farm (geometry, passable graph "
        "and d*, including redraws), measured on a shared 2-core machine with other jobs running "
        "(pessimistic).",
        "",
        "W is `instances.generate.generator.SIDE`, calibrated so that every cell has a median of about 40 nodes "
        "(the paper's \"approximately 40\") and at least 85 % of its farms within 30-50; the cells marked * "
        "differ from the authors' public code (`PUBLIC_SIDE`, its range in brackets), whose W put 2 fields "
        "w 24 at 84 %, 3 fields w 12 at 83 %, 4 fields w 12 at a median of 44 and 6 fields w 12 at a "
        "median of 51 and 44 % (the previous run of this report). The committed benchmark suites keep "
        "the public ranges (`sides=PUBLIC_SIDE`) so that their farms do not change.",
        "",
        f"Reproduce: `.venv/bin/python -m reports.studies.node_counts --seeds {seeds}`",
        "",
        "| fields | w (m) | W (m) | min | median | max | mean | share in 30-50 | redraws | time/farm (ms) |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lo, hi = r["W"]
        wr = f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}"
        old = PUBLIC_SIDE[r["fields"], r["w"]]
        if old != (lo, hi):
            wr += "* (" + (f"{old[0]:g}" if old[0] == old[1] else f"{old[0]:g}-{old[1]:g}") + ")"
        out.append(f"| {r['fields']} | {r['w']:g} | {wr} | {r['min']} | {r['median']:g} | {r['max']} | "
                   f"{r['mean']:.1f} | {100 * r['share_30_50']:.0f} % | {r['attempts']:.2f} | {r['time_ms']:.0f} |")
    allt = np.median([r["time_ms"] for r in rows])
    out += ["", f"Median over the rows of the per-farm median time: {allt:.0f} ms.", ""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=100)
    p.add_argument("-o", "--output", default=str(REPORTS_DIR / "node_counts.md"))
    a = p.parse_args(argv)
    md = to_markdown(measure(a.seeds), a.seeds)
    Path(a.output).write_text(md, encoding="utf-8")
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
