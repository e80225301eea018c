"""``make demo``: the default farm, a simple plan, its scores, figures and a summary.

Usage::

    python -m reports.studies.demo --out reports/demo

Writes ``farm.png``, ``simple_plan.png``, ``oga_<objective>.png`` (OGA's plan
for each objective), ``convergence.png`` (OGA's best value per generation) and
``README.md`` (the markdown summary) into ``--out``; ``memetic_<objective>.png`` too, and for each
makespan plan its Gantt chart ``<name>_time_gantt.png``. The main section runs OGA
(paper configuration) on the three objectives and certifies each plan with the
MIP warm-started from it (:func:`edvrp.certify`, ``--time-limit``
seconds per objective in total), giving the table of heuristic value, best
plan, bound, certified gap and status; the next one does the same for the memetic
search and sets both certified gaps side by side against the better bound. The spraying job (issue 26) is the
same farm with the ``sprayer`` preset's rate and refill time and ``--spray-capacity`` litre tanks: OGA and the
memetic search on the three objectives, each certified, their refill counts per machine and the memetic plans with
their refill stops drawn (``spray_memetic_<objective>.png``). The turns section (issue 27) rebuilds the farm at a
12 m swath with every machine at a 6 m turning radius and with a mixed fleet (4, 6, 9 m): the memetic plans
certified, straight-d* plans driven on the drivable d, and the drivable makespan plans drawn with their turn curves
(``turns_r6_time.png``, ``turns_mixed_time.png``). Each section is one function returning its markdown,
so later issues add sections without touching the others.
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
    """Markdown table of a plan's per-machine idle distance, work, time and fuel, and totals; on a
    capacitated instance also each machine's refill stops (its idle distance and time include them)."""
    ev = evaluate(inst, sol)
    cap = inst.capacitated
    lines = ["| machine | lines | idle distance (m) | work (m) | time (s) | fuel (L) |" + (" refills |" if cap else ""),
             "|---|---|---|---|---|---|" + ("---|" if cap else "")]
    for k, m in enumerate(inst.machines):
        n = len(sol.routes[k]) if k < len(sol.routes) else 0
        lines.append(f"| {m.name} | {n} | {ev.idle[k]:.1f} | {ev.work[k]:.1f} | {ev.time[k]:.1f} "
                     f"| {ev.fuel[k]:.3f} |" + (f" {len(sol.stops(k))} |" if cap else ""))
    v = ev.values
    lines.append(f"| **plan** | {inst.n_lines} | **s_P = {v['distance']:.1f}** | {ev.work.sum():.1f} "
                 f"| **t_P = {v['time']:.1f}** (max) | **c_P = {v['fuel']:.3f}** |"
                 + (f" {sol.n_stops} |" if cap else ""))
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
    """Per objective: the certified heuristic's plan, its table and its figure ``<name>_<objective>.png``; a
    makespan plan also its Gantt chart ``<name>_time_gantt.png`` (:mod:`instances.plotting.gantt`)."""
    from instances.plotting.gantt import render_gantt
    from instances.plotting.render import render

    parts = []
    for obj, r in results.items():
        png = f"{name}_{obj}.png"
        plan = r.stats.start
        render(inst, plan.solution, out / png,
               title=f"{inst.name}: {name} for {obj}, {SYMBOLS[obj]} = {_fmt(plan.value, obj)} {UNITS[obj]}")
        part = f"### {heading} for {obj}\n\n{plan_table(inst, plan.solution)}\n![{name} {obj}]({png})\n"
        if obj == "time":  # the makespan plan's Gantt chart: who works, drives or refills when
            gantt = f"{name}_time_gantt.png"
            render_gantt(inst, plan.solution, out / gantt, title=f"{inst.name}: {name} for makespan, Gantt chart")
            part += ("\nIts Gantt chart (one row per machine: idle legs light, lines in full colour, refill stops "
                     "black; the makespan in red; `edvrp render FARM PLAN --gantt`):\n\n"
                     f"![{name} time Gantt]({gantt})\n")
        parts.append(part)
    return parts


def section_memetic(inst: Instance, out: Path, oga: dict[str, Any], time_limit: float = CERTIFY_SECONDS,
                    seed: int = 0) -> str:
    """The memetic search on the three objectives, certified like OGA; both gaps against the better bound."""
    mem = certify_all(inst, time_limit, seed, heuristic="memetic")
    parts = [f"## The memetic search, certified\n\nThe memetic search (`heuristics/memetic.py`: giant tour, exact "
             f"split over the fleet, local search with optimal entrances, a population; seed {seed}, "
             f"{HEURISTIC_SHARE * time_limit:g} s at most) on each objective, certified like OGA above (the MIP "
             f"warm-started from its plan, {time_limit:g} s per objective in all: `edvrp certify FARM --objective X "
             f"--heuristic memetic --time-limit {time_limit:g}`). Both heuristics' certified gaps are against the "
             f"better of the two bounds.\n\n" + comparison_table(oga, mem)]
    parts += plan_sections(inst, out, mem, "memetic", "The memetic plan")
    return "\n".join(parts)


def comparison_table(oga: dict[str, Any], mem: dict[str, Any], sources: bool = False) -> str:
    """Markdown table: per objective OGA's and the memetic search's values and certified gaps, both against
    the better of their two bounds (``sources``: name the bound's source), the best plan and the memetic
    search's seconds."""
    from models.certificate import certify_value

    rows = ["| objective | OGA | certified gap | memetic | certified gap | best plan | bound | memetic s |",
            "|---|---|---|---|---|---|---|---|"]
    for obj in OBJECTIVES:
        a, b = oga[obj], mem[obj]
        with_bound = [r for r in (a, b) if r.bound is not None]
        top = max(with_bound, key=lambda r: r.bound) if with_bound else None
        bound = None if top is None else top.bound
        best = min(a.value, b.value)
        gaps = [certify_value(r.stats.start.value, bound, incumbent=best).gap for r in (a, b)]
        fmt = ["-" if g is None else f"{100 * g:.2f} %" for g in gaps]
        src = f" ({top.stats.bound_source})" if sources and top is not None and top.stats.bound_source else ""
        rows.append(f"| {obj} {SYMBOLS[obj]} ({UNITS[obj]}) | {_fmt(a.stats.start.value, obj)} | {fmt[0]} "
                    f"| {_fmt(b.stats.start.value, obj)} | {fmt[1]} | {_fmt(best, obj)} | {_fmt(bound, obj)}{src} "
                    f"| {b.stats.start.runtime_s:.1f} |")
    return "\n".join(rows) + "\n"


#: The spraying job's tank (L): with the sprayer preset's 200 L/ha on the default farm's 6517 L (47 lines),
#: at least 14 tank loads; each of the four machines refills 2-3 times in the memetic makespan plan.
SPRAY_CAPACITY = 500.0
SPRAY_PRESET = "sprayer"


def spraying_job(inst: Instance, capacity: float = SPRAY_CAPACITY) -> Instance:
    """The farm as a spraying job: every field at the ``sprayer`` preset's rate (L/ha), every machine with a
    ``capacity`` litre tank and the preset's refill time, refilling at the depot
    (:func:`instances.generate.generator.with_loads`: q_i = rate x swath width x line length)."""
    from instances.generate.generator import load_options, with_loads

    return with_loads(inst, load_options(SPRAY_PRESET, capacity=capacity), where="demo")


def refill_table(job: Instance, runs: dict[str, dict[str, Any]]) -> str:
    """Markdown table: per machine and plan (heuristic x objective) its refill stops and lines."""
    head = [f"{name} {obj}" for name in runs for obj in OBJECTIVES]
    rows = ["| machine | " + " | ".join(head) + " |", "|---|" + "---|" * len(head)]
    for k, m in enumerate(job.machines):
        cells = []
        for res in runs.values():
            for obj in OBJECTIVES:
                sol = res[obj].stats.start.solution
                n = len(sol.routes[k]) if k < len(sol.routes) else 0
                cells.append(f"{len(sol.stops(k))} ({n} lines)" if n else "-")
        rows.append(f"| {m.name} | " + " | ".join(cells) + " |")
    return "\n".join(rows) + "\n"


def working_refills(job: Instance, sol: Solution) -> list[int]:
    """The refill stops of each machine of ``sol`` that works a line."""
    return [len(sol.stops(k)) for k in range(job.n_machines) if k < len(sol.routes) and sol.routes[k]]


def section_spraying(inst: Instance, out: Path, time_limit: float = CERTIFY_SECONDS, seed: int = 0,
                     params: Any = None, capacity: float = SPRAY_CAPACITY) -> str:
    """The farm as a spraying job (:func:`spraying_job`): OGA and the memetic search on the three objectives,
    each certified; values, gaps, refill stops per machine and the memetic plans with their stops drawn."""
    from instances.errors import EdvrpError
    from instances.generate.generator import PRESETS

    job = spraying_job(inst, capacity)
    pre = PRESETS[SPRAY_PRESET]
    demand = float(job.demand.sum())
    head = (f"## The spraying job\n\nThe same farm as a spraying job (issue 26): every field at the "
            f"`{SPRAY_PRESET}` preset's {pre.rate:g} L/ha (line i needs q_i = rate x swath width x length: "
            f"{demand:.0f} L in all, the largest line {float(job.demand.max()):.0f} L), every machine with a "
            f"{capacity:g} L tank, full at the start, refilled at the depot in {pre.refill_s:g} s a stop "
            f"(what `edvrp generate --preset {SPRAY_PRESET} --capacity {capacity:g}` adds to a farm). At least "
            f"ceil({demand:.0f} / {capacity:g}) = {int(np.ceil(demand / capacity - 1e-9))} tank loads. OGA ("
            f"{'the paper configuration' if params is None else f'population {params.population}'}"
            f", refill stops placed by the exact refill programme when decoding) and the memetic search "
            f"(the stops priced in its split and moves) on each objective, each certified like above "
            f"(`edvrp certify FARM --objective X --heuristic H --time-limit {time_limit:g}`); both gaps against "
            f"the better bound: for distance and fuel the trip covering LP (`models.trips`, source *trips*) or the "
            f"combinatorial bound where it is as high (its reach term: every tank load drives out to its farthest "
            f"line and back), for makespan the capacity-aware combinatorial bound or the MIP's.\n\n")
    try:
        oga = certify_all(job, time_limit, seed, params)
        mem = certify_all(job, time_limit, seed, heuristic="memetic")
    except EdvrpError as exc:  # the plans cannot be certified: say so, write the rest of the demo
        log.error("spraying job: %s", exc)
        return head + f"Not certified: {exc}\n"
    counts = []
    for obj in OBJECTIVES:
        n = working_refills(job, mem[obj].stats.start.solution)
        lo, hi = min(n, default=0), max(n, default=0)
        counts.append(f"{obj}: {len(n)} machine{'s' if len(n) != 1 else ''} working, "
                      + (f"{lo} refills each" if lo == hi else f"{lo}-{hi} refills each"))
    parts = [head + comparison_table(oga, mem, sources=True)
             + "\nRefill stops per machine (its lines in brackets; - : the machine stays at home):\n\n"
             + refill_table(job, {"OGA": oga, "memetic": mem})
             + f"\nWith {capacity:g} L tanks, in the memetic plans: {'; '.join(counts)}. The makespan plan "
               "shares the work out; the distance and fuel plans put most of it on one machine (each extra machine "
               "costs its legs from and back to the depot), which then refills as often as its share of the demand "
               "needs (a stop where the way passes the depot anyway costs no distance or fuel, only time; "
               "on the default farm no one tank size gives every working machine 2-4 refills under all three "
               "objectives: measured for 450, 500, 600 and 1500 L).\n"]
    parts += plan_sections(job, out, mem, "spray_memetic", "The memetic spraying plan")
    return "\n".join(parts)


#: The turns section's swath width (m); the radii are the turns report's (:mod:`reports.studies.turns`)
TURN_SWATH = 12.0


def turn_farms(farm_file: Path, swath: float = TURN_SWATH) -> dict[str, Instance] | None:
    """The farm file's farm rebuilt at ``swath`` m, as the turns report's three variants
    (:func:`reports.studies.turns.variants`: straight d*, every machine at
    :data:`~reports.studies.turns.RADIUS` m, the mixed fleet :data:`~reports.studies.turns.MIXED`), labelled
    for the demo; None for a matrix file."""
    import json

    from instances.formats.farmio import instance_from_farm_dict
    from instances.formats.io import FARM_FORMAT
    from reports.studies.turns import RADIUS, variants

    d = json.loads(farm_file.read_text())
    if d.get("format") != FARM_FORMAT:
        return None
    farms = variants(instance_from_farm_dict(dict(d, swath_width=swath), str(farm_file)))
    return {"straight": farms["straight"], f"r = {RADIUS:g} m": farms["r6"], "mixed": farms["mixed"]}


def section_turns(farm_file: Path, out: Path, time_limit: float = CERTIFY_SECONDS, seed: int = 0) -> str:
    """The farm with turning radii (issue 27): the memetic search certified on straight d*, with every machine
    at the turns report's radius and with its mixed fleet; the straight plans driven on the drivable d, the
    adjacent-swath transitions each plan keeps, and the drivable plans drawn with their turn curves."""
    from reports.studies.turns import MIXED, RADIUS, adjacent_transitions

    farms = turn_farms(farm_file)
    if farms is None:
        return ""
    straight = farms["straight"]
    runs = {name: certify_all(inst, time_limit, seed, heuristic="memetic") for name, inst in farms.items()}
    radii = ", ".join(f"{m.name} {r:g} m" for m, r in zip(straight.machines,
                                                          (MIXED * len(straight.machines))))
    head = (f"## Turns a machine can drive\n\nThe same farm at a {TURN_SWATH:g} m swath ({straight.n_lines} lines) "
            f"with turning radii (issue 27): every machine at {RADIUS:g} m, and a mixed fleet ({radii}), "
            "forward only (Dubins turns in the headland; `turning_radius` per machine in the farm file). A plan "
            "made on today's straight-segment d* is also *driven* on the drivable d: what it really costs there. "
            "Each variant's plan is the memetic search's, certified like above "
            f"(`edvrp certify FARM --objective X --heuristic memetic --time-limit {time_limit:g}`; with profiles "
            "the bounds drive each machine on its own d).\n\n"
            "| objective | variant | profiles | plan | certified gap | straight plan driven | its loss | "
            "adjacent-swath transitions |\n|---|---|---|---|---|---|---|---|\n")
    rows = []
    for obj in OBJECTIVES:
        base = runs["straight"][obj].stats.start.solution
        for name, inst in farms.items():
            r = runs[name][obj]
            plan = r.stats.start
            driven = evaluate(inst, base).value(obj)
            gap = "-" if r.gap is None else f"{100 * r.gap:.2f} %"
            rows.append(f"| {obj} | {name} | {inst.n_profiles} | {_fmt(plan.value, obj)} | {gap} | "
                        f"{_fmt(driven, obj)} | {100 * (driven / plan.value - 1):.2f} % | "
                        f"{adjacent_transitions(inst, plan.solution)} |")
    parts = [head + "\n".join(rows) + "\n"]
    for name, tag in ((f"r = {RADIUS:g} m", "turns_r6"), ("mixed", "turns_mixed")):
        parts += plan_sections(farms[name], out, {"time": runs[name]["time"]}, tag,
                               f"The memetic plan with {name} turns")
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
    p.add_argument("--spray-capacity", type=float, default=SPRAY_CAPACITY,
                   help=f"the spraying job's tank in L (default {SPRAY_CAPACITY:g}); 0: no spraying job")
    p.add_argument("--no-turns", dest="turns", action="store_false",
                   help="leave out the turning-radius section (the farm at a 12 m swath with 6 m and mixed radii)")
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
                *([section_spraying(inst, out, args.time_limit, args.seed, params, args.spray_capacity)]
                  if args.spray_capacity > 0 and inst.farm is not None else []),
                *([section_turns(Path(args.farm) if args.farm else DEFAULT_FARM, out, args.time_limit, args.seed)]
                  if args.turns and inst.farm is not None else []),
                section_simple_plan(inst, out)]
    path = write_summary(out, sections)
    print(f"wrote {path} and {len(list(out.glob('*.png')))} figures in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
