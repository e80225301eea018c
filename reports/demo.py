"""``make demo``: the default farm, a simple plan, its scores, figures and a summary.

Usage::

    python -m reports.demo --out reports/demo

Writes ``farm.png``, ``simple_plan.png`` and ``README.md`` (the markdown summary)
into ``--out``. Each section is one function returning its markdown, so later
issues add sections (solvers, comparisons) without touching the others.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path
from typing import Sequence

from instances.evaluate import evaluate
from instances.instance import Instance
from instances.io import load_instance
from instances.solution import Solution

log = logging.getLogger(__name__)

DEFAULT_FARM = Path(__file__).resolve().parent.parent / "instances" / "data" / "default_farm.json"
DEFAULT_OPTIONS = {"fields": 4, "fleet": "paper4", "seed": 0}


def load_default_farm(path: Path = DEFAULT_FARM) -> tuple[Instance, str]:
    """The bundled default farm, or the same options generated afresh when it is absent."""
    if path.exists():
        return load_instance(path), f"`{path.relative_to(path.parents[2])}`"
    from instances.generator import generate_instance

    opts = ", ".join(f"{k}={v}" for k, v in DEFAULT_OPTIONS.items())
    return generate_instance(**DEFAULT_OPTIONS), f"generated with {opts}"


def section_farm(inst: Instance, source: str, out: Path) -> str:
    """Farm size and fleet, and the farm figure."""
    from reports.render import render

    render(inst, None, out / "farm.png", title=f"{inst.name}: {inst.n_lines} lines")
    n_fields = len(set(inst.line_field[1:].tolist()))
    rows = "\n".join(f"| {m.name} | {m.work_speed:g} | {m.idle_speed:g} | {m.work_fuel:g} | {m.idle_fuel:g} |"
                     for m in inst.machines)
    return (f"## Farm\n\n`{inst.name}` ({source}): {n_fields} fields, {inst.n_lines} working lines, "
            f"{inst.n_lines + 1} nodes with the depot, total line length "
            f"{inst.line_length.sum():.0f} m, {inst.n_machines} machines.\n\n"
            f"| machine | work speed v_w (m/s) | idle speed v_v (m/s) | work fuel c_w (L/s) "
            f"| idle fuel c_v (L/s) |\n|---|---|---|---|---|\n{rows}\n\n![farm](farm.png)\n")


def plan_table(inst: Instance, sol: Solution) -> str:
    """Markdown table of a plan's per-machine idle distance, work, time and fuel, and totals."""
    ev = evaluate(inst, sol)
    lines = ["| machine | lines | idle distance (m) | work (m) | time (s) | fuel (L) |",
             "|---|---|---|---|---|---|"]
    for k, m in enumerate(inst.machines):
        n = len(sol.routes[k]) if k < len(sol.routes) else 0
        lines.append(f"| {m.name} | {n} | {ev.idle[k]:.1f} | {ev.work[k]:.1f} | {ev.time[k]:.1f} "
                     f"| {ev.fuel[k]:.3f} |")
    v = ev.values
    lines.append(f"| **plan** | {inst.n_lines} | **s_P = {v['distance']:.1f}** | {ev.work.sum():.1f} "
                 f"| **t_P = {v['time']:.1f}** (max) | **c_P = {v['fuel']:.3f}** |")
    return "\n".join(lines) + "\n"


def section_simple_plan(inst: Instance, out: Path) -> str:
    """The simple constructive baseline, scored by the one evaluator, and its figure."""
    from heuristics.simple import simple_plan
    from reports.render import render

    sol = simple_plan(inst)
    render(inst, sol, out / "simple_plan.png", title=f"{inst.name}: simple plan")
    return ("## A simple plan\n\nThe baseline of `heuristics/simple.py`: fields in order, lines "
            "across each field boustrophedon (enter at the nearer end), the sequence split "
            "into one block per machine in proportion to the work speeds. Scored by "
            "`instances.evaluate` (idle distance s_k, time t_k, fuel c_k per machine).\n\n"
            f"{plan_table(inst, sol)}\n![simple plan](simple_plan.png)\n")


def write_summary(out: Path, sections: list[str]) -> Path:
    """Write ``README.md`` from the sections' markdown."""
    text = ("# edvrp demo\n\nWritten by `make demo` (`python -m reports.demo --out reports/demo`); "
            "do not edit by hand.\n\n" + "\n".join(sections))
    path = out / "README.md"
    path.write_text(text, encoding="utf-8")
    return path


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m reports.demo", description=__doc__.splitlines()[0])
    p.add_argument("--out", default="reports/demo", help="output directory (default reports/demo)")
    p.add_argument("--farm", default=None, help="an instance file instead of the default farm")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.farm:
        inst, source = load_instance(args.farm), f"`{args.farm}`"
    else:
        inst, source = load_default_farm()
    sections = [section_farm(inst, source, out), section_simple_plan(inst, out)]
    path = write_summary(out, sections)
    print(f"wrote {path} and {len(list(out.glob('*.png')))} figures in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
