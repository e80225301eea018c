"""``make demo``: the default farm, a simple plan, its scores, figures and a summary.

Usage::

    python -m reports.studies.demo --out reports/demo

Writes ``farm.png``, ``simple_plan.png``, ``oga_<objective>.png`` (OGA's plan
for each objective), ``convergence.png`` (OGA's best value per generation) and
``README.md`` (the markdown summary) into ``--out``; ``memetic_<objective>.png`` too. The main section runs OGA
(paper configuration) on the three objectives and certifies each plan with the
MIP warm-started from it (:func:`edvrp.certify`, ``--time-limit``
seconds per objective in total), giving the table of heuristic value, best
plan, bound, certified gap and status; the next one does the same for the memetic
search and sets both certified gaps side by side against the better bound. Each section is one function returning
its markdown, so later issues add sections without touching the others.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from edvrp.certification import HEURISTIC_SHARE
from instances.evaluate import evaluate
from instances.formats.io import load_instance
from instances.instance import Instance
from instances.solution import Solution
from reports import ROOT

log = logging.getLogger(__name__)

DEFAULT_FARM = ROOT / "instances" / "data" / "default_farm.json"
DEFAULT_OPTIONS = {"fields": 4, "fleet": "paper4", "seed": 0}


def load_default_farm(path: Path = DEFAULT_FARM) -> tuple[Instance, str]:
    """The bundled default farm, or the same options generated afresh when it is absent."""
    if path.exists():
        return load_instance(path), f"`{path.relative_to(path.parents[2])}`"
    from instances.generate.generator import generate_instance

    opts = ", ".join(f"{k}={v}" for k, v in DEFAULT_OPTIONS.items())
    return generate_instance(**DEFAULT_OPTIONS), f"generated with {opts}"


def section_farm(inst: Instance, source: str, out: Path) -> str:
    """Farm size and fleet, and the farm figure."""
    from instances.plotting.render import render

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
    from instances.plotting.render import render

    sol = simple_plan(inst)
    render(inst, sol, out / "simple_plan.png", title=f"{inst.name}: simple plan")
    return ("## A simple plan\n\nThe baseline of `heuristics/simple.py`: fields in order, lines "
            "across each field boustrophedon (enter at the nearer end), the sequence split "
            "into one block per machine in proportion to the work speeds. Scored by "
            "`instances.evaluate` (idle distance s_k, time t_k, fuel c_k per machine).\n\n"
            f"{plan_table(inst, sol)}\n![simple plan](simple_plan.png)\n")


OBJECTIVES = ("distance", "time", "fuel")
UNITS = {"distance": "m", "time": "s", "fuel": "L"}
SYMBOLS = {"distance": "s_P", "time": "t_P", "fuel": "c_P"}
#: Seconds per objective for OGA and its certification (OGA's quarter at most, then the MIP).
CERTIFY_SECONDS = 25.0
def certify_all(inst: Instance, time_limit: float = CERTIFY_SECONDS, seed: int = 0,
                params: Any = None, heuristic: str = "oga") -> dict[str, Any]:
    """``edvrp.certify`` of ``heuristic`` (oga or memetic) on each objective: its plan, the MIP
    warm-started from it, no second start; objective -> Result of the certificate."""
    import edvrp

    out = {}
    for obj in OBJECTIVES:
        out[obj] = r = edvrp.certify(inst, obj, heuristic, "mip", time_limit=time_limit, seed=seed, params=params,
                                     start_method=None)
        log.info("%s: %s %.6g, best %.6g, bound %s, %s", obj, heuristic, r.stats.start.value, r.value, r.bound,
                 r.stats.verdict)
    return out


def _fmt(v: float | None, obj: str) -> str:
    if v is None:
        return "-"
    return f"{v:.3f}" if obj == "fuel" else f"{v:.1f}"


def certified_table(results: dict[str, Any]) -> str:
    """Markdown table: per objective OGA's value, the best plan found, the best bound (and which), OGA's
    certified gap, the verdict, the seconds of OGA and of the exact solvers, and the best plan's status."""
    rows = ["| objective | OGA | best plan | bound | certified gap of OGA | verdict | OGA s | exact s | status |",
            "|---|---|---|---|---|---|---|---|---|"]
    for obj, r in results.items():
        st = r.stats
        gap = "-" if st.certificate.gap is None else f"{100 * st.certificate.gap:.2f} %"
        src = "" if st.bound_source in (None, "mip") else f" ({st.bound_source})"
        exact_s = sum(x.runtime_s for name, x in st.solvers if name in ("mip", "colgen", "routing"))
        rows.append(f"| {obj} {SYMBOLS[obj]} ({UNITS[obj]}) | {_fmt(st.start.value, obj)} "
                    f"| {_fmt(r.value, obj)} | {_fmt(r.bound, obj)}{src} | {gap} | {st.verdict} "
                    f"| {st.start.runtime_s:.1f} | {exact_s:.1f} | {r.status.value} |")
    return "\n".join(rows) + "\n"


def convergence_figure(results: dict[str, Any], path: Path) -> None:
    """OGA's best value per generation, one panel per objective, with the MIP's bound and best."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(results), figsize=(4.2 * len(results), 3.4))
    for ax, (obj, r) in zip(np.atleast_1d(axes), results.items()):
        hist = list(r.stats.start.stats.history)
        ax.plot(range(len(hist)), hist, color="#1f77b4", lw=1.6, label="OGA best")
        if r.value < r.stats.start.value:
            ax.axhline(r.value, color="#2ca02c", ls="-.", lw=1, label="best plan found")
        if r.bound is not None:
            ax.axhline(r.bound, color="#d62728", ls="--", lw=1, label=f"bound ({r.stats.bound_source})")
        ax.set_title(f"{obj} ({SYMBOLS[obj]})")
        ax.set_xlabel("generation")
        ax.set_ylabel(UNITS[obj])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def section_certified(inst: Instance, out: Path, time_limit: float = CERTIFY_SECONDS, seed: int = 0,
                      params: Any = None, results: dict[str, Any] | None = None) -> str:
    """OGA on the three objectives, each certified by the MIP; the table, plans and convergence
    (``results``: :func:`certify_all`'s, when already computed)."""

    if results is None:
        results = certify_all(inst, time_limit, seed, params)
    conf = "the paper's configuration (population 200, 200 generations)" if params is None else (
        f"population {params.population}, {params.generations} generations")
    parts = [f"## OGA, certified by the MIP\n\nOGA ({conf}, seed {seed}) on each objective; its plan is the "
             f"warm start of the MIP (`models/mip/`, HiGHS), which returns the best plan it finds and "
             f"a lower bound. {time_limit:g} s per objective for both together (`edvrp certify FARM "
             f"--objective X --time-limit {time_limit:g}`). The bound is the MIP's, or the "
             f"solver-free `models.bounds.lower_bound` (work / total work speed for makespan, ...) "
             f"when that is larger, marked (combinatorial). Certified gap = (OGA - bound) / OGA, an upper "
             f"bound on OGA's true gap; *proven_optimal* when it is at most 1e-6, *improved* when the MIP "
             f"found a better plan, *gap* when the limit ran out first. Every value is re-scored by "
             f"`instances.evaluate`.\n\n{certified_table(results)}\n![OGA convergence](convergence.png)\n"]
    convergence_figure(results, out / "convergence.png")
    parts += plan_sections(inst, out, results, "oga", "OGA's plan")
    return "\n".join(parts)


def plan_sections(inst: Instance, out: Path, results: dict[str, Any], name: str, heading: str) -> list[str]:
    """Per objective: the certified heuristic's plan, its table and its figure ``<name>_<objective>.png``."""
    from instances.plotting.render import render

    parts = []
    for obj, r in results.items():
        png = f"{name}_{obj}.png"
        plan = r.stats.start
        render(inst, plan.solution, out / png,
               title=f"{inst.name}: {name} for {obj}, {SYMBOLS[obj]} = {_fmt(plan.value, obj)} {UNITS[obj]}")
        parts.append(f"### {heading} for {obj}\n\n{plan_table(inst, plan.solution)}\n![{name} {obj}]({png})\n")
    return parts


def section_memetic(inst: Instance, out: Path, oga: dict[str, Any], time_limit: float = CERTIFY_SECONDS,
                    seed: int = 0) -> str:
    """The memetic search on the three objectives, certified like OGA; both gaps against the better bound."""
    from models.certificate import certify_value

    mem = certify_all(inst, time_limit, seed, heuristic="memetic")
    rows = ["| objective | OGA | certified gap | memetic | certified gap | best plan | bound | memetic s |",
            "|---|---|---|---|---|---|---|---|"]
    for obj in OBJECTIVES:
        a, b = oga[obj], mem[obj]
        bounds = [x for x in (a.bound, b.bound) if x is not None]
        bound = max(bounds) if bounds else None
        best = min(a.value, b.value)
        gaps = [certify_value(r.stats.start.value, bound, incumbent=best).gap for r in (a, b)]
        fmt = ["-" if g is None else f"{100 * g:.2f} %" for g in gaps]
        rows.append(f"| {obj} {SYMBOLS[obj]} ({UNITS[obj]}) | {_fmt(a.stats.start.value, obj)} | {fmt[0]} "
                    f"| {_fmt(b.stats.start.value, obj)} | {fmt[1]} | {_fmt(best, obj)} | {_fmt(bound, obj)} "
                    f"| {b.stats.start.runtime_s:.1f} |")
    parts = [f"## The memetic search, certified\n\nThe memetic search (`heuristics/memetic.py`: giant tour, exact "
             f"split over the fleet, local search with optimal entrances, a population; seed {seed}, "
             f"{HEURISTIC_SHARE * time_limit:g} s at most) on each objective, certified like OGA above (the MIP "
             f"warm-started from its plan, {time_limit:g} s per objective in all: `edvrp certify FARM --objective X "
             f"--heuristic memetic --time-limit {time_limit:g}`). Both heuristics' certified gaps are against the "
             f"better of the two bounds.\n\n" + "\n".join(rows) + "\n"]
    parts += plan_sections(inst, out, mem, "memetic", "The memetic plan")
    return "\n".join(parts)


def write_summary(out: Path, sections: list[str]) -> Path:
    """Write ``README.md`` from the sections' markdown."""
    text = ("# edvrp demo\n\nWritten by `make demo` (`python -m reports.studies.demo --out reports/demo`); "
            "do not edit by hand.\n\n" + "\n".join(sections))
    path = out / "README.md"
    path.write_text(text, encoding="utf-8")
    return path


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m reports.studies.demo", description=__doc__.splitlines()[0])
    p.add_argument("--out", default="reports/demo", help="output directory (default reports/demo)")
    p.add_argument("--farm", default=None, help="an instance file instead of the default farm")
    p.add_argument("--time-limit", type=float, default=CERTIFY_SECONDS,
                   help=f"seconds per objective for OGA + MIP certification (default {CERTIFY_SECONDS:g})")
    p.add_argument("--seed", type=int, default=0, help="OGA seed (default 0)")
    p.add_argument("--population", type=int, default=None, help="OGA population (default: the paper's 200)")
    p.add_argument("--generations", type=int, default=None, help="OGA generations (default: the paper's 200)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    params = None
    if args.population is not None or args.generations is not None:
        from heuristics.params import OGAParams

        d = OGAParams()
        params = OGAParams(population=args.population or d.population,
                           generations=d.generations if args.generations is None else args.generations)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.farm:
        inst, source = load_instance(args.farm), f"`{args.farm}`"
    else:
        inst, source = load_default_farm()
    oga = certify_all(inst, args.time_limit, args.seed, params)
    sections = [section_farm(inst, source, out),
                section_certified(inst, out, args.time_limit, args.seed, params, results=oga),
                section_memetic(inst, out, oga, args.time_limit, args.seed),
                section_simple_plan(inst, out)]
    path = write_summary(out, sections)
    print(f"wrote {path} and {len(list(out.glob('*.png')))} figures in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
