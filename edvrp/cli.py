"""The ``edvrp`` command line.

Bad input of any kind prints one line on stderr and exits with code 2;
nothing is written in that case. Every plan printed or written is re-scored
by the one evaluator (:mod:`instances.evaluate`).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time
from typing import Sequence

from instances.errors import EdvrpError, InvalidSolution
from instances.evaluate import evaluate
from instances.io import load_instance, load_solution, save_instance, save_matrix, save_solution, solution_to_dict
from instances.objectives import parse_objective
from instances.solution import Solution
from instances.validate import validate
from reports.argtypes import nonneg_float, nonneg_int, positive_int

log = logging.getLogger("edvrp")


class _Parser(argparse.ArgumentParser):
    """argparse with exit code 2 and a one-line message (its default is already 2).

    ``help_hook`` (if set) runs just before the help is formatted, so help text
    that needs imports (the list of solve methods) costs nothing otherwise.
    """

    help_hook = None

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")

    def format_help(self) -> str:
        if self.help_hook is not None:
            self.help_hook(self)
        return super().format_help()


def _values_line(values: dict[str, float]) -> str:
    return f"distance {values['distance']:.3f} m   time {values['time']:.3f} s   fuel {values['fuel']:.4f} L"


def scored(instance, solution: Solution) -> Solution:
    """Validate and re-score a plan with the one evaluator."""
    validate(instance, solution)
    return solution.replace(values=evaluate(instance, solution).values, instance=instance.name)


def emit_solution(args: argparse.Namespace, solution: Solution) -> None:
    """Print a solution (JSON or a readable summary) and write it with ``-o``."""
    if getattr(args, "output", None):
        save_solution(solution, args.output)
    if getattr(args, "json", False):
        print(json.dumps(solution_to_dict(solution), indent=1))
        return
    print(f"{solution.method or 'plan'} on {solution.instance}"
          + (f" ({solution.objective})" if solution.objective else ""))
    print("  " + _values_line(solution.values or {}))
    for key in ("status", "bound", "gap"):
        if key in solution.extra and solution.extra[key] is not None:
            print(f"  {key}: {solution.extra[key]}")
    if solution.runtime_s is not None:
        print(f"  runtime {solution.runtime_s:.3f} s")
    for k, r in enumerate(solution.routes, start=1):
        print(f"  machine {k}: " + (" ".join(f"{p}/{e}" for p, e in r) if r else "(stays in the garage)"))


# -- subcommands ---------------------------------------------------------------
def cmd_generate(args: argparse.Namespace) -> int:
    from instances.generator import generate_instance

    inst = generate_instance(fields=args.fields, machines=args.machines, seed=args.seed,
                             swath_width=args.swath_width, fleet=args.fleet, lines=args.lines)
    save_instance(inst, args.output)
    print(f"wrote {args.output}: {inst.n_lines} lines + depot = {inst.n_lines + 1} nodes, "
          f"{inst.n_machines} machines")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    if not args.output and not args.geojson:
        args.parser.error("the following arguments are required: -o/--output or --geojson")
    if args.solution and not args.geojson:
        args.parser.error("a plan (SOLUTION.json) is only written with --geojson")
    inst = load_instance(args.instance)
    sol = _scored_file(inst, args.solution) if args.solution else None
    fc = None
    if args.geojson:
        from instances.geojson_export import to_geojson

        fc = to_geojson(inst, sol, lonlat=False if args.metric else None)  # everything checked before writing
    if args.output:
        save_matrix(inst, args.output)
        print(f"wrote {args.output} (edvrp-matrix/1, {inst.n_lines} lines)")
    if fc is not None:
        from instances.geojson_export import write_collection

        write_collection(fc, args.geojson)
        print(f"wrote {args.geojson} (GeoJSON, {len(fc['features'])} features, {fc['edvrp']['coordinates']})")
    return 0


def _scored_file(inst, path: str) -> Solution:
    """Load, validate and re-score a solution file; errors name the file."""
    sol = load_solution(path)
    if sol.instance is not None and sol.instance != inst.name:
        log.warning("%s: plan was made for instance %r, scoring it on %r", path, sol.instance, inst.name)
    try:
        return scored(inst, sol)
    except InvalidSolution as exc:
        raise InvalidSolution(f"{path}: {exc}") from None


def cmd_evaluate(args: argparse.Namespace) -> int:
    inst = load_instance(args.instance)
    sol = _scored_file(inst, args.solution)
    ev = evaluate(inst, sol)
    if args.json:
        out = dict(ev.values)
        out["machines"] = [
            {"name": m.name, "idle_m": float(ev.idle[k]), "work_m": float(ev.work[k]),
             "time_s": float(ev.time[k]), "fuel_l": float(ev.fuel[k])}
            for k, m in enumerate(inst.machines)]
        print(json.dumps(out, indent=1))
    else:
        print(_values_line(ev.values))
        for k, m in enumerate(inst.machines):
            print(f"  {m.name}: idle {ev.idle[k]:.3f} m, work {ev.work[k]:.3f} m, "
                  f"time {ev.time[k]:.3f} s, fuel {ev.fuel[k]:.4f} L")
    return 0


def cmd_solve(args: argparse.Namespace) -> int:
    from edvrp.methods import get_method

    method = get_method(args.method)
    objective = parse_objective(args.objective)
    inst = load_instance(args.instance)
    args.warm_start = _scored_file(inst, args.warm_start) if args.warm_start else None
    t0 = time.perf_counter()
    sol = method.run(inst, objective, args)
    runtime = sol.runtime_s if sol.runtime_s is not None else time.perf_counter() - t0
    sol = scored(inst, sol).replace(objective=objective, method=sol.method or args.method,
                                    runtime_s=runtime,
                                    seed=sol.seed if sol.seed is not None else args.seed)
    emit_solution(args, sol)
    return 0


def cmd_certify(args: argparse.Namespace) -> int:
    from reports.certify import certify, summary

    objective = parse_objective(args.objective)
    inst = load_instance(args.instance)
    res = certify(inst, objective, heuristic=args.heuristic, exact=args.exact,
                  time_limit=args.time_limit, seed=args.seed)
    if args.output:
        save_solution(res.best, args.output)
    print(json.dumps(res.to_dict(), indent=1) if args.json else summary(res))
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    inst = load_instance(args.instance)
    if inst.farm is None:
        raise EdvrpError(f"{args.instance}: render needs a farm (edvrp-instance/1); "
                         f"this instance has distances only, no geometry")
    sol = _scored_file(inst, args.solution) if args.solution else None
    from reports.render import render  # matplotlib only when drawing

    render(inst, sol, args.output)
    print(f"wrote {args.output}")
    return 0


def cmd_import_carp(args: argparse.Namespace) -> int:
    from instances.readers.carp import read_carp, unit_machines

    fleet = unit_machines(args.machines, args.work_speed, args.idle_speed, args.work_fuel, args.idle_fuel)
    inst = read_carp(args.file, fleet)
    save_matrix(inst, args.output)
    print(f"wrote {args.output} (edvrp-matrix/1): {inst.name}, {inst.n_lines} lines "
          f"(total length {inst.line_length.sum():g}), {inst.n_machines} machines, lines passable")
    return 0


def cmd_import_geojson(args: argparse.Namespace) -> int:
    from instances.readers.geojson import read_geojson

    inst = read_geojson(args.file, args.swath_width, args.headland, machines=args.machines, fleet=args.fleet,
                        seed=args.seed, metric=args.metric, crs=args.crs, pieces=args.pieces,
                        max_depot_gap=args.depot_gap)
    save_instance(inst, args.output)
    crs = inst.meta.get("crs")
    print(f"wrote {args.output} (edvrp-instance/1): {inst.farm.n_fields} fields, {inst.n_lines} lines + depot = "
          f"{inst.n_lines + 1} nodes, {inst.n_machines} machines, "
          + (f"EPSG:{crs['epsg']} ({crs['name']})" if crs else "local metric frame"))
    return 0


def _add_import_parsers(sub: argparse._SubParsersAction) -> None:
    """``edvrp import FORMAT FILE -o INSTANCE.json``: one sub-subcommand per external format."""
    imp = sub.add_parser("import", help="convert an external file (CARPLIB, GeoJSON fields) to an edvrp instance")
    fmt = imp.add_subparsers(dest="format", required=True, parser_class=_Parser, metavar="FORMAT")

    c = fmt.add_parser("carp", help="CARPLIB .dat arc-routing file (gdb, kshs, Beullens C..F)")
    c.add_argument("file", metavar="FILE.dat")
    c.add_argument("--machines", type=positive_int, default=1, help="K identical machines (default 1)")
    for opt in ("work-speed", "idle-speed", "work-fuel", "idle-fuel"):
        c.add_argument(f"--{opt}", type=nonneg_float, default=1.0, help="per machine (default 1)")
    c.add_argument("-o", "--output", required=True, metavar="INSTANCE.json")
    c.set_defaults(func=cmd_import_carp)

    j = fmt.add_parser("geojson", help="fields drawn in a GIS (GeoJSON polygons, depot point, roads) as a farm")
    j.add_argument("file", metavar="FIELDS.geojson")
    j.add_argument("--swath-width", type=float, required=True, metavar="W", help="working width w (m)")
    j.add_argument("--headland", type=nonneg_float, default=None, metavar="H", help="headland width (m; default 2 w)")
    who = j.add_mutually_exclusive_group()
    who.add_argument("--machines", type=positive_int, default=None, metavar="M",
                     help="M random machines drawn with --seed, as the generator draws them")
    who.add_argument("--fleet", default=None, help="a named fleet (default paper4)")
    j.add_argument("--seed", type=nonneg_int, default=0, help="seed of the random machines (default 0)")
    j.add_argument("--metric", action="store_true", help="coordinates are metres in a local frame, not lon/lat")
    j.add_argument("--crs", default=None, metavar="EPSG:CODE",
                   help="CRS of the coordinates (default WGS84 lon/lat, or the file's legacy crs member)")
    j.add_argument("--pieces", choices=["all", "longest"], default="all",
                   help="work every piece of a line cut by a hole or a concave edge (default), or the longest")
    j.add_argument("--depot-gap", type=nonneg_float, default=None, metavar="M",
                   help="longest straight link (m) from the depot to a field edge or road (default 100)")
    j.add_argument("-o", "--output", required=True, metavar="FARM.json", help="write edvrp-instance/1 here")
    j.set_defaults(func=cmd_import_geojson)


def _list_methods(parser: argparse.ArgumentParser) -> None:
    from edvrp.methods import METHODS, method_names

    names = method_names()
    parser.epilog = "methods:\n" + "\n".join(f"  {n:<12} {METHODS[n].help}" for n in names)
    parser.formatter_class = argparse.RawDescriptionHelpFormatter


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="edvrp", description="Entrance-dependent vehicle routing in farms.")
    p.add_argument("-v", "--log-level", default="WARNING", type=str.upper,
                   choices=["DEBUG", "INFO", "WARNING", "ERROR"], help="logging level (default WARNING)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    g = sub.add_parser("generate", help="generate a paper-like random farm")
    g.add_argument("--fields", type=int, choices=[1, 2, 3, 4, 6], default=4, help="number of fields (default 4)")
    g.add_argument("--machines", type=positive_int, default=None,
                   help="number of random machines (default: the fleet's size, or 4)")
    g.add_argument("--seed", type=nonneg_int, default=0, help="random seed (same seed and options: same farm)")
    g.add_argument("--swath-width", type=float, choices=[12.0, 24.0], default=None,
                   help="working width w in m (default: drawn from {12, 24})")
    g.add_argument("--fleet", default=None, help="a named fleet instead of random machines (paper4)")
    g.add_argument("--lines", type=positive_int, default=None,
                   help="tiny mode: one small field with N lines")
    g.add_argument("-o", "--output", required=True, metavar="FARM.json", help="write edvrp-instance/1 here")
    g.set_defaults(func=cmd_generate)

    e = sub.add_parser("export", help="write an instance as edvrp-matrix/1, or a farm and plan as GeoJSON")
    e.add_argument("instance", help="instance file (edvrp-instance/1 or edvrp-matrix/1)")
    e.add_argument("solution", nargs="?", help="optional plan (edvrp-solution/1) to add to the GeoJSON")
    e.add_argument("-o", "--output", default=None, metavar="MATRIX.json", help="write edvrp-matrix/1 here")
    e.add_argument("--geojson", default=None, metavar="OUT.geojson",
                   help="write fields, headlands, lines, entrances, passable graph and routes as GeoJSON "
                        "(lon/lat when the farm was imported from lon/lat)")
    e.add_argument("--metric", action="store_true", help="GeoJSON in metres (the farm's CRS) even for lon/lat farms")
    e.set_defaults(func=cmd_export, parser=e)

    ev = sub.add_parser("evaluate", help="score a plan (distance, time, fuel)")
    ev.add_argument("instance", help="instance file (edvrp-instance/1 or edvrp-matrix/1)")
    ev.add_argument("solution", help="plan file (edvrp-solution/1)")
    ev.add_argument("--json", action="store_true", help="print totals and per-machine values as JSON")
    ev.set_defaults(func=cmd_evaluate)

    s = sub.add_parser("solve", help="solve an instance")
    s.add_argument("instance", help="edvrp-instance/1 or edvrp-matrix/1 file")
    s.add_argument("--method", required=True, help="solver name (listed below)")
    s.add_argument("--objective", required=True, help="distance|time|fuel (or s|t|c)")
    s.help_hook = _list_methods  # type: ignore[attr-defined]
    s.add_argument("--seed", type=nonneg_int, default=0, help="random seed of randomised methods (default 0)")
    s.add_argument("--population", type=positive_int, default=None, help="GA population size")
    s.add_argument("--generations", type=positive_int, default=None, help="GA generations")
    s.add_argument("--plans", type=positive_int, default=None, help="rand: number of random plans")
    s.add_argument("--time-limit", type=nonneg_float, default=None, help="seconds for the whole solve")
    s.add_argument("--mip-gap", type=nonneg_float, default=None, help="relative MIP gap to stop at")
    s.add_argument("--threads", type=positive_int, default=1)
    s.add_argument("--warm-start", default=None, metavar="SOL.json", help="a plan to start from")
    s.add_argument("--verbose", action="store_true", help="show the solver's log")
    s.add_argument("--json", action="store_true", help="print the plan as edvrp-solution/1 JSON")
    s.add_argument("-o", "--output", default=None, metavar="SOL.json", help="write the plan (edvrp-solution/1) here")
    s.set_defaults(func=cmd_solve)

    c = sub.add_parser("certify", help="run a heuristic, warm-start exact solvers from it, certify its gap")
    c.add_argument("instance", help="edvrp-instance/1 or edvrp-matrix/1 file")
    c.add_argument("--objective", required=True, help="distance|time|fuel (or s|t|c)")
    c.add_argument("--heuristic", default="oga", choices=["oga", "oga-greedy", "oga-sort", "ga-no-order"],
                   help="heuristic to certify (default oga, paper configuration)")
    c.add_argument("--exact", default="mip", choices=["mip", "routing", "both"],
                   help="exact solver(s) warm-started from the heuristic's plan (default mip); routing gives plans "
                        "only, so its certificate uses the solver-free combinatorial bound")
    c.add_argument("--time-limit", type=float, default=60.0,
                   help="seconds for the whole run, split between the heuristic and the solvers (default 60)")
    c.add_argument("--seed", type=nonneg_int, default=0, help="seed of the heuristic (default 0)")
    c.add_argument("--json", action="store_true", help="print heuristic, best, bound, gap, status and per-solver details as JSON")
    c.add_argument("-o", "--output", default=None, metavar="SOL.json", help="write the best plan (edvrp-solution/1) here")
    c.set_defaults(func=cmd_certify)

    r = sub.add_parser("render", help="draw a farm and optionally a plan")
    r.add_argument("instance", help="farm file (edvrp-instance/1)")
    r.add_argument("solution", nargs="?", help="optional plan file (edvrp-solution/1) to draw")
    r.add_argument("-o", "--output", required=True, metavar="FIG.png", help="image file (format by suffix)")
    r.set_defaults(func=cmd_render)

    _add_import_parsers(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 2 bad input).

    Usage errors and ``--help`` raise ``SystemExit`` (code 2 and 0), as argparse does.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=getattr(logging, str(args.log_level).upper(), logging.WARNING),
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args) or 0)
    except EdvrpError as exc:
        print(f"edvrp: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("edvrp: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`: stop quietly
        sys.stdout = open(os.devnull, "w")
        return 0


if __name__ == "__main__":
    sys.exit(main())
