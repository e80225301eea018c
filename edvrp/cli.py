"""The ``edvrp`` command line.

Bad input of any kind prints one line on stderr and exits with code 2;
nothing is written in that case. Every plan printed or written is re-scored
by the one evaluator (:mod:`instances.evaluate`).

Outputs: every command checks all its output paths before any work
(:func:`instances.formats.outputs.check_outputs`: only a regular file or a new name,
never a device, FIFO, socket or directory, never an input; a symlink is
written at its target) and writes each atomically. ``-`` is standard output
where a run writes exactly one file (``generate``, ``export`` with one of
``-o``/``--geojson``, ``solve``, ``certify``, ``import``); standard output then
carries that file alone, so the summary is not printed and ``--json`` is
refused. Ctrl-C: the first one asks every
running solve to stop (:func:`instances.stopping.request_interrupt`); ``solve``,
``certify`` and ``replan`` then print and write the best plan so far with status
``interrupted`` and exit 130 (nothing is written when no plan exists yet); a
second Ctrl-C stops at once.

Time limits: ``--time-limit T`` counts from the start of the process (the
interpreter's start-up and every import included) for the console script, and
from the call for an in-process :func:`main`: loading, solving and writing fit
in T plus at most 0.25 s, and the ``runtime_s`` written is the wall time from
that start. When loading alone leaves no time, ``solve``, ``certify`` and
``replan`` say so and exit 124 with nothing written; ``render`` and ``export``,
which have no search to cut short, stop at T wherever they are (exit 124,
nothing written).

Progress: on a terminal, ``certify``, ``replan`` and ``solve`` with a ``--time-limit`` above
:data:`PROGRESS_AFTER_S` seconds redraw one line on stderr (best value, bound, gap, elapsed;
:mod:`instances.progress`), erased before the result is printed; ``--quiet`` turns it off, and
nothing extra is written when stderr is not a terminal.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any


def _process_start() -> float:
    """The ``time.perf_counter()`` value at which this process started (interpreter start-up and the
    imports before this module count too); where the system does not tell, this module's import."""
    from instances.stopping import process_age

    now = time.perf_counter()
    return now - (process_age() or 0.0)


#: when this process started: the console script's ``--time-limit`` counts from here, a later
#: in-process call's from its own start
STARTED = _process_start()
_started = [STARTED, False]  # (start of the current command, whether a command ran before)
#: seconds kept back from a time limit for printing and writing the result
WRITE_RESERVE = 0.1
#: exit code of a command whose time limit ran out before it had anything to write (as timeout(1))
EXIT_TIME_LIMIT = 124
#: ``solve`` shows the progress line on a terminal when its time limit is above this (seconds)
PROGRESS_AFTER_S = 10.0

from edvrp.argtypes import int_at_least, nonneg_float, nonneg_int, positive_int
from instances.errors import EdvrpError, InvalidSolution
from instances.evaluate import evaluate, score
from instances.formats.io import load_instance, load_solution, save_instance, save_matrix, save_result
from instances.formats.outputs import check_outputs, is_stdout
from instances.objectives import parse_objective
from instances.progress import erase_line, installed
from instances.solution import Solution
from instances.stopping import (
    Deadline,
    DeadlineReached,
    clear_interrupt,
    hard_stop,
    interrupt_requested,
    request_interrupt,
)

log = logging.getLogger("edvrp")


def one_line(text: str) -> str:
    """``text`` on one line (a newline in a file name must not make a refusal two lines)."""
    return text.replace("\r", "\\r").replace("\n", "\\n")


class _Parser(argparse.ArgumentParser):
    """argparse with exit code 2, a one-line message and no abbreviated options.

    Abbreviations are off (``allow_abbrev=False``) on every parser and
    sub-parser, which are all of this class: ``certify --warm-start X`` is an
    unknown option, not ``--warm-start-method X``. ``help_hook`` (if set) runs
    just before the help is formatted, so help text that needs imports (the
    list of solve methods) costs nothing otherwise.
    """

    help_hook: Callable[[argparse.ArgumentParser], None] | None = None

    def __init__(self, *args, **kwargs) -> None:
        kwargs["allow_abbrev"] = False
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {one_line(message)}\n")

    def format_help(self) -> str:
        if self.help_hook is not None:
            self.help_hook(self)
        return super().format_help()


def _values_line(values: dict[str, float]) -> str:
    return f"distance {values['distance']:.3f} m   time {values['time']:.3f} s   fuel {values['fuel']:.4f} L"


def _stdout_alone(args: argparse.Namespace, *options: str) -> bool:
    """Whether one of ``options`` is ``-``; then it is refused with ``--json`` (both on standard output)."""
    to_stdout = any(is_stdout(getattr(args, o, None)) for o in options)
    if to_stdout and getattr(args, "json", False):
        raise EdvrpError("--json: -o - already writes the file to standard output; give one of them")
    return to_stdout


def emit_result(args: argparse.Namespace, result) -> None:
    """Print a :class:`~instances.result.Result` (JSON or a readable summary) and write it with ``-o``.

    With ``-o -`` the file is all that goes to standard output.
    """
    if getattr(args, "output", None):
        save_result(result, args.output)
        if is_stdout(args.output):
            return
    if getattr(args, "json", False):
        print(json.dumps(result.to_dict(), indent=1))
        return
    print(f"{result.method} on {result.instance} ({result.objective})")
    print("  " + _values_line(result.values))
    print(f"  status: {result.status.value}")
    if result.bound is not None:
        print(f"  bound: {result.bound}   gap: {result.gap}")
    if result.warm_start_accepted is not None:
        print(f"  warm start: {'accepted' if result.warm_start_accepted else 'not used'}")
    print(f"  runtime {result.runtime_s:.3f} s")
    for k, r in enumerate(result.routes):
        print(f"  machine {k + 1}: " + (_route_text(r, result.solution.stops(k)) if r else "(stays in the garage)"))


def _route_text(route: Sequence[tuple[int, int]], stops: Sequence[tuple[int, int]]) -> str:
    """``line/entrance`` steps, with ``| refill@site`` where the machine refills or unloads."""
    at = dict(stops)
    return " ".join((f"| refill@{at[i]} " if i in at else "") + f"{p}/{e}" for i, (p, e) in enumerate(route))


@dataclasses.dataclass(frozen=True)
class MethodOption:
    """An ``edvrp solve`` option made from parameter fields (:func:`method_options`).

    Attributes
    ----------
    flag, help : str
        The option (``--mip-gap``) and its help text (which names its methods).
    kind : {"switch", "int", "number"}
        A flag without a value, an integer >= ``low``, a number >= 0.
    low : int
    fields : tuple of (method name, field name)
        The methods that take it and the field of each one's parameter class it sets.
    """

    flag: str
    help: str
    kind: str
    low: int
    fields: tuple[tuple[str, str], ...]

    @property
    def dest(self) -> str:
        return self.flag.lstrip("-").replace("-", "_")

    def add_to(self, parser: argparse._ActionsContainer) -> None:
        if self.kind == "switch":
            parser.add_argument(self.flag, action="store_true", help=self.help)
        else:
            kind = nonneg_float if self.kind == "number" else int_at_least(self.low)
            parser.add_argument(self.flag, type=kind, default=None, metavar="N" if self.kind == "int" else "X",
                                help=self.help)


def method_options() -> list[MethodOption]:
    """The ``edvrp solve`` options of the registered methods, made from their parameter classes.

    A field of a method's ``params_type`` is an option when its metadata has ``cli``::

        generations: int = field(default=200, metadata={"cli": "--generations", "help": "GA generations",
                                                        "min": 1})

    Keys: ``cli`` the flag; ``help`` its text; ``min`` the least integer it takes (int fields, default
    0); ``with_time_limit`` the field's value when ``--time-limit`` is given and the option is not
    (None: the search runs until the limit). The value follows the field's type: ``bool`` a switch,
    ``int`` an integer, ``float`` a number >= 0 (the class validates the rest and names the field).
    The methods sharing a class (OGA and its variants) or a flag (``--verbose``) share the option;
    its help names them, in registry order, and the default where they agree. Options in order of
    first appearance.
    """
    from edvrp.methods import METHODS

    found: dict[str, list[tuple[str, dataclasses.Field]]] = {}
    for name, m in METHODS.items():
        if m.params_type is None:
            continue
        for f in dataclasses.fields(m.params_type):
            if "cli" in f.metadata:
                found.setdefault(f.metadata["cli"], []).append((name, f))
    out = []
    for flag, uses in found.items():
        kinds = {_option_kind(f) for _, f in uses}
        if len(kinds) != 1:
            raise AssertionError(f"{flag}: fields of different types ({', '.join(sorted(kinds))})")
        kind = kinds.pop()
        f0 = uses[0][1]
        notes = []
        defaults = {repr(f.default) for _, f in uses}
        if kind != "switch" and len(defaults) == 1 and f0.default is not None:
            notes.append(f"default {f0.default}")
        if any("with_time_limit" in f.metadata and f.metadata["with_time_limit"] is None for _, f in uses):
            notes.append("with --time-limit alone: until the limit")
        text = f"{', '.join(dict.fromkeys(n for n, _ in uses))}: {f0.metadata['help']}"
        text += f" ({'; '.join(notes)})" if notes else ""
        out.append(MethodOption(flag, text.replace("%", "%%"), kind, int(f0.metadata.get("min", 0)),
                                tuple((n, f.name) for n, f in uses)))
    return out


def _option_kind(f: dataclasses.Field) -> str:
    """``switch``, ``int`` or ``number`` from a field's annotation (a string under postponed annotations)."""
    t = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
    if t == "bool":
        return "switch"
    if "int" in t.split(" | "):
        return "int"
    if "float" in t.split(" | "):
        return "number"
    raise AssertionError(f"{f.metadata['cli']}: a field of type {t} cannot be an option")


def params_from_options(method, args: argparse.Namespace):
    """The method's parameter object from the ``edvrp solve`` options (unset options keep the defaults).

    An option the method does not take is bad usage (exit 2), not silently ignored. With
    ``--time-limit`` and not the option, a field with ``with_time_limit`` metadata takes that value
    (rand's plans, memetic's iterations: None, a time budget only).
    """
    changes = {}
    for opt in method_options():
        v = getattr(args, opt.dest, None)
        if v is None or v is False:
            continue
        fieldname = dict(opt.fields).get(method.name)
        if fieldname is None:
            raise EdvrpError(f"{opt.flag}: not an option of method {method.name!r}")
        changes[fieldname] = v
    t = method.params_type
    if t is None:
        return None
    if args.time_limit is not None:
        for f in dataclasses.fields(t):
            if "with_time_limit" in f.metadata and f.name not in changes:
                changes[f.name] = f.metadata["with_time_limit"]
    return t(**changes)


# -- subcommands ---------------------------------------------------------------
def _left(time_limit: float | None) -> float | None:
    """What is left of a command's ``--time-limit`` (counted from the command's start) for the solver."""
    if time_limit is None:
        return None
    return max(0.0, time_limit - (time.perf_counter() - _started[0]) - WRITE_RESERVE)


class TimeLimitReached(Exception):
    """The command's ``--time-limit`` ran out before it had a result to write (exit 124, nothing written)."""


def _elapsed() -> float:
    """Seconds since the current command started."""
    return time.perf_counter() - _started[0]


def _check_time_left(time_limit: float | None, what: str) -> None:
    """Stop with :class:`TimeLimitReached` when ``what`` (e.g. loading) used up the time limit (with some
    time left, however little, the solver gets it and returns its first plan)."""
    if time_limit and _elapsed() >= time_limit:  # a limit of 0 asks for the first plan (or is refused)
        raise TimeLimitReached(f"--time-limit {time_limit:g} s: {what} took {_elapsed():.2f} s of it; "
                               f"nothing written")


@contextlib.contextmanager
def _hard_limit(time_limit: float | None, what: str) -> Iterator[None]:
    """A wall-clock stop for steps that poll no deadline (loading, render, export): at the command's time
    limit :func:`instances.stopping.hard_stop` stops the block wherever it is (an atomic write in progress
    removes its temporary), and the command ends with :class:`TimeLimitReached`, nothing written."""
    try:
        with hard_stop(Deadline(time_limit, start=_started[0]), active=bool(time_limit)):
            yield
    except DeadlineReached:
        if interrupt_requested():  # Ctrl-C, not the clock
            raise KeyboardInterrupt from None
        raise TimeLimitReached(f"--time-limit {time_limit:g} s: ran out while {what}; nothing written") from None


def _timed(result):
    """``result`` (and its plan) with ``runtime_s`` the wall time since the command started (loading included)."""
    t = _elapsed()
    return result.replace(runtime_s=t, solution=result.solution.replace(runtime_s=t))


def progress_display(quiet: bool, objective: str):
    """The progress line of a long command (:class:`instances.progress.LineDisplay` on stderr), or None
    when stderr is not a terminal or ``--quiet`` was given."""
    from instances.progress import terminal_display

    unit = {"distance": "m", "time": "s", "fuel": "L"}[objective]
    return terminal_display(sys.stderr, enabled=not quiet, unit=unit, start=_started[0])


def _stop_if_interrupted() -> None:
    """Before a solve starts: an interrupt so far means no plan exists yet, so nothing is written."""
    if interrupt_requested():
        raise KeyboardInterrupt


def cmd_generate(args: argparse.Namespace) -> int:
    from instances.generate.generator import FIELD_COUNTS, MAX_LARGE_FIELDS, generate_instance

    if args.size == "large" and not 1 <= args.fields <= MAX_LARGE_FIELDS:
        args.parser.error(f"argument --fields: {args.fields} is not 1 to {MAX_LARGE_FIELDS} (--size large)")
    if args.size == "paper" and args.fields not in FIELD_COUNTS:
        args.parser.error(f"argument --fields: {args.fields} is not one of {', '.join(map(str, FIELD_COUNTS))} "
                          f"(--size large takes 1 to {MAX_LARGE_FIELDS})")
    check_outputs([], [("-o/--output", args.output)], stdout=True)
    inst = generate_instance(fields=args.fields, machines=args.machines, seed=args.seed,
                             swath_width=args.swath_width, fleet=args.fleet, lines=args.lines, size=args.size,
                             capacity=args.capacity, rate=args.rate, refill_s=args.refill_s, preset=args.preset)
    if args.turning_radius or args.reverse:  # every machine turns so: the farm's drivable d (one profile)
        fleet = tuple(m.replace(turning_radius=args.turning_radius or 0.0, reverse=args.reverse)
                      for m in inst.machines)
        inst = inst.farm.to_instance(fleet, name=inst.name, meta=inst.meta)
    save_instance(inst, args.output)
    if is_stdout(args.output):
        return 0
    loads = ""
    if inst.capacitated:
        loads = (f", capacity {inst.capacity.max():g} per machine for a total demand of {inst.demand.sum():.4g} "
                 "(refills at the depot)")
    print(f"wrote {args.output}: {inst.n_lines} lines + depot = {inst.n_lines + 1} nodes, "
          f"{inst.n_machines} machines{loads}")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    if not args.output and not args.geojson and not args.isoxml:
        args.parser.error("the following arguments are required: -o/--output or --geojson (or --isoxml)")
    if args.solution and not (args.geojson or args.isoxml):
        args.parser.error("a plan (SOLUTION.json) is only written with --geojson or --isoxml")
    if args.start is not None and not args.isoxml:
        args.parser.error("--start is the time 0 of the ISOXML tasks: give it with --isoxml")
    # `-` only where this run writes one file: -o or --geojson, not both (--isoxml is a directory)
    check_outputs([args.instance, args.solution], [("-o/--output", args.output), ("--geojson", args.geojson)],
                  stdout=not (args.output and args.geojson) and not args.isoxml,
                  not_stdout="-o and --geojson are two files" if args.output and args.geojson
                  else "--isoxml writes a directory too")
    if args.isoxml:
        from instances.formats.isoxml import check_isoxml_target, parse_start

        check_isoxml_target(args.isoxml, [args.instance, args.solution])
        args.start = None if args.start is None else parse_start(args.start)
    with _hard_limit(args.time_limit, "exporting"):
        return _export(args)


def _export(args: argparse.Namespace) -> int:
    inst = load_instance(args.instance)
    sol = _scored_file(inst, args.solution) if args.solution else None
    fc = None
    if args.geojson:
        from instances.formats.geojson_out import to_geojson

        fc = to_geojson(inst, sol, lonlat=False if args.metric else None)  # everything checked before writing
    taskdata = None
    if args.isoxml:
        from instances.formats.isoxml import to_isoxml

        taskdata = to_isoxml(inst, sol, start=args.start, where=args.instance)
    if args.output:
        save_matrix(inst, args.output)
        from instances.formats.io import matrix_format

        if not is_stdout(args.output):
            print(f"wrote {args.output} ({matrix_format(inst)}, {inst.n_lines} lines)")
    if fc is not None:
        from instances.formats.geojson_out import write_collection

        write_collection(fc, args.geojson)
        if not is_stdout(args.geojson):
            print(f"wrote {args.geojson} (GeoJSON, {len(fc['features'])} features, "
                  f"{fc['edvrp']['coordinates']})")
    if taskdata is not None:
        from instances.formats.isoxml import write_taskdata

        path = write_taskdata(args.isoxml, taskdata)
        print(f"wrote {path} (ISO 11783-10 task data 4.3, {inst.farm.n_fields} partfields, {inst.n_lines} "
              f"guidance lines{f', {inst.n_machines} tasks' if sol is not None else ''}; {len(taskdata)} bytes)")
    return 0


def _scored_file(inst, path: str) -> Solution:
    """Load, validate and re-score a solution file; errors name the file.

    A plan made for another instance is a warning only once it validated; an
    invalid one is one error line that says so too (never a warning and an error).
    """
    sol = load_solution(path)
    other = sol.instance is not None and sol.instance != inst.name
    try:
        out = score(inst, sol)
    except InvalidSolution as exc:
        made = f" (the plan was made for instance {sol.instance!r}, not {inst.name!r})" if other else ""
        raise InvalidSolution(f"{path}: {exc}{made}") from None
    if other:
        log.warning("%s: plan was made for instance %r, scoring it on %r", path, sol.instance, inst.name)
    return out


def cmd_evaluate(args: argparse.Namespace) -> int:
    inst = load_instance(args.instance)
    sol = _scored_file(inst, args.solution)
    ev = evaluate(inst, sol)
    if args.json:
        out: dict[str, Any] = dict(ev.values)
        out["machines"] = [
            {"name": m.name, "idle_m": float(ev.idle[k]), "work_m": float(ev.work[k]),
             "time_s": float(ev.time[k]), "fuel_l": float(ev.fuel[k])}
            | ({"refills": int(ev.stops[k])} if inst.capacitated and ev.stops is not None else {})
            for k, m in enumerate(inst.machines)]
        print(json.dumps(out, indent=1))
    else:
        print(_values_line(ev.values))
        for k, m in enumerate(inst.machines):
            refills = f", refills {int(ev.stops[k])}" if inst.capacitated and ev.stops is not None else ""
            print(f"  {m.name}: idle {ev.idle[k]:.3f} m, work {ev.work[k]:.3f} m, "
                  f"time {ev.time[k]:.3f} s, fuel {ev.fuel[k]:.4f} L{refills}")
    return 0


def cmd_solve(args: argparse.Namespace) -> int:
    from edvrp.methods import get_method, solve
    from instances.result import Status

    method = get_method(args.method)
    objective = parse_objective(args.objective)
    params = params_from_options(method, args)
    if args.warm_start and not method.warm_start:
        raise EdvrpError(f"--warm-start: method {method.name!r} does not use a warm start")
    start_method = None
    if args.warm_start_method:
        if args.warm_start:
            raise EdvrpError("--warm-start-method: give either a plan (--warm-start) or a method, not both")
        if not method.warm_start:
            raise EdvrpError(f"--warm-start-method: method {method.name!r} does not use a warm start")
        start_method = get_method(args.warm_start_method)
    check_outputs([args.instance, args.warm_start], [("-o/--output", args.output)], stdout=True)
    quiet = _stdout_alone(args, "output")
    with _hard_limit(args.time_limit, "loading the instance"):
        inst = load_instance(args.instance)
        warm = _scored_file(inst, args.warm_start) if args.warm_start else None
    _check_time_left(args.time_limit, "loading the instance")
    _stop_if_interrupted()
    long = args.time_limit is not None and args.time_limit > PROGRESS_AFTER_S
    with installed(progress_display(args.quiet, objective) if long else None):
        if start_method is not None:
            from edvrp.warm_start import solve_warm

            chained = solve_warm(inst, objective, method.name, start_method.name,
                                 time_limit=_left(args.time_limit), seed=args.seed, params=params)
        else:
            res = solve(inst, objective, method.name, time_limit=_left(args.time_limit), seed=args.seed,
                        warm_start=warm, params=params)
    if start_method is not None:
        if not (args.json or quiet):
            print(f"warm start: {start_method.name} {chained.start.value:.6g} "
                  f"({chained.start.status.value}, {chained.start.runtime_s:.2f} s)")
        res = chained.result
    res = _timed(res)
    emit_result(args, res)
    return 130 if res.status is Status.INTERRUPTED else 0


def cmd_certify(args: argparse.Namespace) -> int:
    from edvrp.certification import certify, certify_dict, certify_summary
    from instances.result import Status

    objective = parse_objective(args.objective)
    check_outputs([args.instance], [("-o/--output", args.output)], stdout=True)
    quiet = _stdout_alone(args, "output")
    with _hard_limit(args.time_limit, "loading the instance"):
        inst = load_instance(args.instance)
    _check_time_left(args.time_limit, "loading the instance")
    _stop_if_interrupted()
    start = None if args.warm_start_method == "none" else args.warm_start_method
    with installed(progress_display(args.quiet, objective)):
        res = certify(inst, objective, heuristic=args.heuristic, exact=args.exact,
                      time_limit=_left(args.time_limit), start_method=start, seed=args.seed)
    # the whole command's time and limit, not the part of it that certify was given
    res = _timed(res).replace(stats=dataclasses.replace(res.stats, time_limit=args.time_limit))
    if args.output:
        save_result(res, args.output)
    if not quiet:
        print(json.dumps(certify_dict(res), indent=1) if args.json else certify_summary(res))
    return 130 if res.status is Status.INTERRUPTED else 0


def cmd_replan(args: argparse.Namespace) -> int:
    from edvrp.methods import get_method
    from edvrp.replanning import replan, replan_summary
    from instances.plans.residual import check_at
    from instances.result import Status

    method = get_method(args.method)
    objective = parse_objective(args.objective)
    at = check_at(args.at)
    check_outputs([args.instance, args.plan], [("--residual", args.residual), ("-o/--output", args.output)],
                  not_stdout="replan writes two files")
    with _hard_limit(args.time_limit, "loading the instance and the plan"):
        inst = load_instance(args.instance)
        plan = _scored_file(inst, args.plan)
    _check_time_left(args.time_limit, "loading the instance and the plan")
    _stop_if_interrupted()
    # R.json is written as soon as it is known (it does not depend on the new plan; bad input is refused
    # before), inside the time limit: the method gets what is left after it
    def write_residual(residual) -> None:
        with _hard_limit(args.time_limit, "writing the residual instance"):
            save_matrix(residual.instance, args.residual)

    with installed(progress_display(args.quiet, objective)):
        rp = replan(inst, plan, at, objective, method.name, unavailable=args.unavailable or (),
                    time_limit=_left(args.time_limit), seed=args.seed, certify=args.certify,
                    on_residual=write_residual)
    rp = dataclasses.replace(rp, result=_timed(rp.result), runtime_s=_elapsed())
    save_result(rp.result, args.output)
    if args.json:
        print(json.dumps(rp.to_dict(), indent=1))
    else:
        print(replan_summary(rp))
        print(f"wrote {args.residual} (edvrp-matrix/2: {rp.residual.instance.n_lines} lines, "
              f"{rp.residual.instance.n_machines} machines, {rp.residual.instance.n_yards} yards) and {args.output}")
    return 130 if rp.result.status is Status.INTERRUPTED else 0


def _replan_parts(args: argparse.Namespace, inst, plan: Solution | None):
    """The snapshot, residual and new plan that ``render --replan`` draws (checked against each other)."""
    from instances.plans.residual import check_at, residual_of

    if plan is None or not (args.solution and args.residual and args.at is not None):
        args.parser.error("--replan needs the original PLAN, --residual R.json and --at T")
    assert plan is not None  # the error above exits
    at = check_at(args.at)
    rinst = load_instance(args.residual)
    snap, res = residual_of(inst, plan, at, rinst, where=args.residual, plan_name=args.solution)
    new = _scored_file(rinst, args.replan)
    return snap, res, new


def cmd_render(args: argparse.Namespace) -> int:
    from instances.plotting.render import figure_format

    check_outputs([args.instance, args.solution, args.replan, args.residual], [("-o/--output", args.output)],
                  not_stdout="render picks the image format by the file name's suffix")
    figure_format(args.output)
    with _hard_limit(args.time_limit, "drawing"):
        return _render(args)


def _render(args: argparse.Namespace) -> int:
    inst = load_instance(args.instance)
    if args.gantt:
        return _gantt(args, inst)
    if inst.farm is None:
        raise EdvrpError(f"{args.instance}: render needs a farm (edvrp-instance/1); "
                         f"this instance has distances only, no geometry")
    if (args.residual or args.at is not None) and not args.replan:
        args.parser.error("--residual and --at go with --replan S.json")
    sol = _scored_file(inst, args.solution) if args.solution else None
    if args.replan:
        snap, res, new = _replan_parts(args, inst, sol)
        from instances.plotting.render import render_replan  # matplotlib only when drawing

        render_replan(inst, snap, res, new, args.output)
    else:
        from instances.plotting.render import render  # matplotlib only when drawing

        render(inst, sol, args.output)
    print(f"wrote {args.output}")
    return 0


def _gantt(args: argparse.Namespace, inst) -> int:
    """``render --gantt``: the plan's (or the re-plan's) Gantt chart; any instance (no geometry needed)."""
    from instances.plans.timeline import replan_timeline, timeline
    from instances.plotting.gantt import write_gantt  # matplotlib only when drawing

    if not args.solution:
        args.parser.error("--gantt needs a PLAN")
    if (args.residual or args.at is not None) and not args.replan:
        args.parser.error("--residual and --at go with --replan S.json")
    sol = _scored_file(inst, args.solution)
    if args.replan:
        snap, res, new = _replan_parts(args, inst, sol)
        tl = replan_timeline(inst, sol, snap, res, new)
    else:
        tl = timeline(inst, sol)
    write_gantt(tl, args.output)
    print(f"wrote {args.output}")
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    """``edvrp view``: the plan (or re-plan) as one self-contained interactive HTML page."""
    check_outputs([args.instance, args.solution, args.replan, args.residual], [("-o/--output", args.output)],
                  not_stdout="view writes one HTML file")
    if not str(args.output).lower().endswith((".html", ".htm")):
        raise EdvrpError(f"-o/--output: {args.output}: the page's file name must end in .html")
    if (args.residual or args.at is not None) and not args.replan:
        args.parser.error("--residual and --at go with --replan S.json")
    from instances.plotting.view import write_replan_view, write_view

    with _hard_limit(args.time_limit, "writing the page"):
        inst = load_instance(args.instance)
        sol = _scored_file(inst, args.solution)
        if args.replan:
            snap, res, new = _replan_parts(args, inst, sol)
            write_replan_view(inst, sol, snap, res, new, args.output)
        else:
            write_view(inst, sol, args.output)
    print(f"wrote {args.output}")
    return 0


def cmd_import_carp(args: argparse.Namespace) -> int:
    from instances.formats.carp import read_carp, unit_machines

    check_outputs([args.file], [("-o/--output", args.output)], stdout=True)
    from instances.formats.io import matrix_format

    fleet = unit_machines(args.machines, args.work_speed, args.idle_speed, args.work_fuel, args.idle_fuel)
    inst = read_carp(args.file, fleet, capacitated=not args.uncapacitated)
    save_matrix(inst, args.output)
    if is_stdout(args.output):
        return 0
    loads = (f", demands {inst.demand.sum():g} in all, capacity {inst.capacity.max():g} per machine (refills at "
             "the depot)") if inst.capacitated else ""
    print(f"wrote {args.output} ({matrix_format(inst)}): {inst.name}, {inst.n_lines} lines "
          f"(total length {inst.line_length.sum():g}), {inst.n_machines} machines, lines passable{loads}")
    return 0


def cmd_import_geojson(args: argparse.Namespace) -> int:
    from instances.formats.geojson_in import read_geojson
    from instances.generate.generator import load_options

    check_outputs([args.file], [("-o/--output", args.output)], stdout=True)
    loads = load_options(args.preset, args.capacity, args.rate, args.refill_s)
    inst = read_geojson(args.file, args.swath_width, args.headland, machines=args.machines, fleet=args.fleet,
                        seed=args.seed, metric=args.metric, crs=args.crs, pieces=args.pieces,
                        max_depot_gap=args.depot_gap, capacity=loads.capacity, refill_s=loads.refill_s,
                        rate=loads.rate, turning_radius=args.turning_radius, reverse=True if args.reverse else None)
    save_instance(inst, args.output)
    if is_stdout(args.output):
        return 0
    crs = inst.meta.get("crs")
    print(f"wrote {args.output} (edvrp-instance/1): {inst.farm.n_fields} fields, {inst.n_lines} lines + depot = "
          f"{inst.n_lines + 1} nodes, {inst.n_machines} machines, "
          + (f"EPSG:{crs['epsg']} ({crs['name']})" if crs else "local metric frame"))
    return 0


def _add_picture_options(p: argparse.ArgumentParser, replan_help: str, output: str, output_help: str) -> None:
    """``--replan``, ``--residual``, ``--at``, ``-o`` and ``--time-limit`` of render and view."""
    p.add_argument("--replan", default=None, metavar="S.json", help=replan_help)
    p.add_argument("--residual", default=None, metavar="R.json", help="with --replan: the residual instance")
    p.add_argument("--at", type=nonneg_float, default=None, metavar="T", help="with --replan: the time of the re-plan")
    p.add_argument("-o", "--output", required=True, metavar=output, help=output_help)
    p.add_argument("--time-limit", type=nonneg_float, default=None,
                   help="wall-clock seconds for the whole command from its start; when they run out the "
                        "command stops with exit 124 and writes nothing (default: none)")


def _add_turn_options(p: argparse.ArgumentParser) -> None:
    """``--turning-radius`` and ``--reverse`` (every machine's turns) of generate and import geojson."""
    t = p.add_argument_group("turns (curvature-bounded headland turns; docs/recipes/turns.md)")
    t.add_argument("--turning-radius", type=nonneg_float, default=None, metavar="M",
                   help="every machine's minimum turning radius in m (default 0: straight-segment d*)")
    t.add_argument("--reverse", action="store_true", help="machines may reverse (three-point turns)")


def _add_load_options(p: argparse.ArgumentParser, rate_help: str) -> None:
    """``--capacity``, ``--rate``, ``--refill-s`` and ``--preset`` (tanks and hoppers) of generate and import."""
    from instances.generate.generator import PRESETS

    c = p.add_argument_group("capacity (tanks, hoppers; machines refill at the depot)")
    c.add_argument("--capacity", type=float, default=None, metavar="Q",
                   help="every machine's tank or hopper, in the unit of the rate (L, kg or t)")
    c.add_argument("--rate", type=nonneg_float, default=None, metavar="R", help=rate_help)
    c.add_argument("--refill-s", type=nonneg_float, default=None, metavar="S",
                   help="seconds per refill (or unload) stop (default 0, or the preset's)")
    c.add_argument("--preset", choices=list(PRESETS), default=None,
                   help="a fleet preset (--capacity, --rate, --refill-s override it): "
                        + "; ".join(f"{n}: {pr.help}" for n, pr in PRESETS.items()))


def _add_import_parsers(sub: argparse._SubParsersAction) -> None:
    """``edvrp import FORMAT FILE -o INSTANCE.json``: one sub-subcommand per external format."""
    imp = sub.add_parser("import", help="convert an external file (CARPLIB, GeoJSON fields) to an edvrp instance")
    fmt = imp.add_subparsers(dest="format", required=True, parser_class=_Parser, metavar="FORMAT")

    c = fmt.add_parser("carp", help="CARPLIB .dat arc-routing file (gdb, kshs, Beullens C..F)")
    c.add_argument("file", metavar="FILE.dat")
    c.add_argument("--machines", type=positive_int, default=1, help="K identical machines (default 1)")
    for opt in ("work-speed", "idle-speed", "work-fuel", "idle-fuel"):
        c.add_argument(f"--{opt}", type=nonneg_float, default=1.0, help="per machine (default 1)")
    c.add_argument("--uncapacitated", action="store_true",
                   help="drop the demands and the capacity (the rural postman instance, edvrp-matrix/1); by default "
                        "each required edge's demand is its line's demand, CAPACIDAD each machine's capacity, and "
                        "machines refill at the depot with no stop time (the classic CARP)")
    c.add_argument("-o", "--output", required=True, metavar="INSTANCE.json",
                   help="write edvrp-matrix/2 here (edvrp-matrix/1 with --uncapacitated; - for standard output)")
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
    _add_load_options(j, "application rate per hectare of the fields without a 'rate' property, in your unit "
                         "(L/ha, kg/ha or t/ha)")
    _add_turn_options(j)
    j.add_argument("-o", "--output", required=True, metavar="FARM.json",
                   help="write edvrp-instance/1 here (- for standard output)")
    j.set_defaults(func=cmd_import_geojson)


def _list_methods(parser: argparse.ArgumentParser) -> None:
    from edvrp.methods import METHODS, method_names

    names = method_names()
    parser.epilog = "methods:\n" + "\n".join(f"  {n:<12} {METHODS[n].help}" for n in names)
    parser.formatter_class = argparse.RawDescriptionHelpFormatter


def build_parser() -> argparse.ArgumentParser:
    from edvrp.methods import method_names

    p = _Parser(prog="edvrp", description="Entrance-dependent vehicle routing in farms.")
    p.add_argument("-v", "--log-level", default="WARNING", type=str.upper,
                   choices=["DEBUG", "INFO", "WARNING", "ERROR"], help="logging level (default WARNING)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    g = sub.add_parser("generate", help="generate a paper-like random farm")
    g.add_argument("--fields", type=int, default=4, metavar="N",
                   help="number of fields: 1, 2, 3, 4 or 6 (default 4); 1 to 80 with --size large")
    g.add_argument("--size", choices=["paper", "large"], default="paper",
                   help="paper: a farm of about 40 nodes (default); large: about 25 lines a field "
                        "(80 fields: about 1900 lines)")
    g.add_argument("--machines", type=positive_int, default=None,
                   help="number of random machines (default: the fleet's size, or 4)")
    g.add_argument("--seed", type=nonneg_int, default=0, help="random seed (same seed and options: same farm)")
    g.add_argument("--swath-width", type=float, choices=[12.0, 24.0], default=None,
                   help="working width w in m (default: drawn from {12, 24})")
    g.add_argument("--fleet", default=None, help="a named fleet instead of random machines (paper4)")
    g.add_argument("--lines", type=positive_int, default=None,
                   help="tiny mode: one small field with N lines")
    _add_load_options(g, "every field's application rate per hectare, in your unit (L/ha, kg/ha or t/ha): "
                         "line i needs q_i = R x w x l_i / 10,000")
    _add_turn_options(g)
    g.add_argument("-o", "--output", required=True, metavar="FARM.json",
                   help="write edvrp-instance/1 here (- for standard output)")
    g.set_defaults(func=cmd_generate, parser=g)

    e = sub.add_parser("export", help="write an instance as edvrp-matrix/1 (/2 with yards), or a farm and plan "
                                      "as GeoJSON or ISOXML task data")
    e.add_argument("instance", help="instance file (edvrp-instance/1 or edvrp-matrix/1|2)")
    e.add_argument("solution", nargs="?", help="optional plan (edvrp-solution/1) to add to the GeoJSON or ISOXML")
    e.add_argument("-o", "--output", default=None, metavar="MATRIX.json",
                   help="write edvrp-matrix/1 here (/2 when machines start or end at yards or have ready times; "
                        "a name ending in .npz: the compact numpy file of the same fields; "
                        "- for standard output, without --geojson)")
    e.add_argument("--geojson", default=None, metavar="OUT.geojson",
                   help="write fields, headlands, lines, entrances, passable graph and routes as GeoJSON "
                        "(lon/lat when the farm was imported from lon/lat; - for standard output, without -o)")
    e.add_argument("--metric", action="store_true", help="GeoJSON in metres (the farm's CRS) even for lon/lat farms")
    e.add_argument("--isoxml", default=None, metavar="DIR",
                   help="write ISO 11783-10 task data for field terminals: DIR/TASKDATA/TASKDATA.XML (partfields, "
                        "access points, guidance lines; with a plan one task per machine); farms with a CRS only")
    e.add_argument("--start", default=None, metavar="YYYY-MM-DDTHH:MM",
                   help="with --isoxml: the date and time of the plan's time 0 (default today 08:00)")
    e.add_argument("--time-limit", type=nonneg_float, default=None,
                   help="wall-clock seconds for the whole command from its start; when they run out the "
                        "command stops with exit 124 and writes nothing (default: none)")
    e.set_defaults(func=cmd_export, parser=e)

    ev = sub.add_parser("evaluate", help="score a plan (distance, time, fuel)")
    ev.add_argument("instance", help="instance file (edvrp-instance/1 or edvrp-matrix/1|2)")
    ev.add_argument("solution", help="plan file (edvrp-solution/1)")
    ev.add_argument("--json", action="store_true", help="print totals and per-machine values as JSON")
    ev.set_defaults(func=cmd_evaluate)

    s = sub.add_parser("solve", help="solve an instance")
    s.add_argument("instance", help="edvrp-instance/1 or edvrp-matrix/1|2 file")
    s.add_argument("--method", required=True, help="solver name (listed below)")
    s.add_argument("--objective", required=True, help="distance|time|fuel (or s|t|c)")
    s.help_hook = _list_methods
    s.add_argument("--seed", type=nonneg_int, default=0, help="random seed of randomised methods (default 0)")
    s.add_argument("--time-limit", type=nonneg_float, default=None,
                   help="wall-clock seconds for the whole command from its start: imports, loading the "
                        "instance, solving and writing (default: none; routing 10 s)")
    s.add_argument("--warm-start", default=None, metavar="SOL.json", help="a plan to start from")
    s.add_argument("--warm-start-method", default=None, metavar="M",
                   help="run method M first (a quarter of --time-limit, its default settings) and start from "
                        "its plan, e.g. --method mip --warm-start-method memetic")
    s.add_argument("--quiet", action="store_true",
                   help="no progress line with --time-limit above 10 s (drawn only when stderr is a terminal)")
    s.add_argument("--json", action="store_true",
                   help="print the result as edvrp-solution/1 JSON (plan, values, status, bound, gap, stats)")
    s.add_argument("-o", "--output", default=None, metavar="SOL.json",
                   help="write the plan (edvrp-solution/1) here (- for standard output, then nothing else is printed)")
    group = s.add_argument_group("method options",
                                 "settings of the methods each one names; any other method refuses it (exit 2)")
    for opt in method_options():
        opt.add_to(group)
    s.set_defaults(func=cmd_solve)

    c = sub.add_parser("certify", help="run a heuristic, warm-start exact solvers from it, certify its gap")
    c.add_argument("instance", help="edvrp-instance/1 or edvrp-matrix/1|2 file")
    c.add_argument("--objective", required=True, help="distance|time|fuel (or s|t|c)")
    c.add_argument("--heuristic", default="oga", choices=method_names(heuristic=True),
                   help="heuristic to certify (default oga, paper configuration)")
    c.add_argument("--warm-start-method", default="memetic", choices=[*method_names(heuristic=True), "none"],
                   help="also run this heuristic (15 %% of the time after the first) and start the exact solvers "
                        "from the better plan; the certificate stays the heuristic's (default memetic; none: off)")
    c.add_argument("--exact", default="mip", choices=["mip", "routing", "both"],
                   help="exact solver(s) warm-started from the heuristic's plan (default mip); routing gives plans "
                        "only, so its certificate uses the solver-free combinatorial bound")
    c.add_argument("--time-limit", type=nonneg_float, default=60.0,
                   help="wall-clock seconds for the whole command from its start (imports, loading, the "
                        "heuristic, the solvers, writing), split between the heuristic and the solvers (default 60)")
    c.add_argument("--seed", type=nonneg_int, default=0, help="seed of the heuristic (default 0)")
    c.add_argument("--quiet", action="store_true",
                   help="no progress line (drawn on stderr only when stderr is a terminal)")
    c.add_argument("--json", action="store_true",
                   help="print heuristic, best, bound, gap, status and per-solver details as JSON")
    c.add_argument("-o", "--output", default=None, metavar="SOL.json",
                   help="write the best plan (edvrp-solution/1) here (- for standard output, then nothing else "
                        "is printed)")
    c.set_defaults(func=cmd_certify)

    rp = sub.add_parser("replan", help="a breakdown at time T: re-plan what is left (residual instance + new plan)")
    rp.add_argument("instance", help="edvrp-instance/1 or edvrp-matrix/1|2 file")
    rp.add_argument("plan", help="the plan being driven (edvrp-solution/1 of INSTANCE)")
    rp.add_argument("--at", type=nonneg_float, required=True, metavar="T",
                    help="time of the re-plan, in the plan's seconds (0 = its start)")
    rp.add_argument("--unavailable", nargs="+", default=None, metavar="NAME",
                    help="machines that stop at T (their line in progress returns to the pool)")
    rp.add_argument("--objective", required=True, help="distance|time|fuel (or s|t|c) of the new plan")
    rp.add_argument("--method", default="oga", help="solver of the residual instance (default oga; see solve)")
    rp.add_argument("--time-limit", type=nonneg_float, default=None,
                    help="wall-clock seconds for the whole command from its start (default: none; routing 10 s)")
    rp.add_argument("--seed", type=nonneg_int, default=0, help="random seed of randomised methods (default 0)")
    rp.add_argument("--certify", default=None, choices=["mip", "routing", "both"],
                    help="then certify the method's plan with these exact solvers, warm-started from it "
                         "(the method gets a quarter of --time-limit)")
    rp.add_argument("--residual", required=True, metavar="R.json", help="write the residual instance (edvrp-matrix/2)")
    rp.add_argument("--quiet", action="store_true",
                    help="no progress line (drawn on stderr only when stderr is a terminal)")
    rp.add_argument("--json", action="store_true", help="print the replan as JSON (counts, before, combined, new)")
    rp.add_argument("-o", "--output", required=True, metavar="S.json",
                    help="write the new plan (edvrp-solution/1 of R.json) here")
    rp.set_defaults(func=cmd_replan)

    r = sub.add_parser("render", help="draw a farm and optionally a plan (or a re-plan)")
    r.add_argument("instance", help="farm file (edvrp-instance/1)")
    r.add_argument("solution", nargs="?", help="optional plan file (edvrp-solution/1) to draw")
    _add_picture_options(r, "draw a re-plan: the done and committed parts of SOLUTION and the new plan S.json "
                            "(needs --residual and --at)", "FIG.png", "image file (format by suffix)")
    r.add_argument("--gantt", action="store_true",
                   help="draw the plan's Gantt chart instead (one row per machine: idle, work, refill stops; the "
                        "makespan marked); any instance, a matrix too")
    r.set_defaults(func=cmd_render, parser=r)

    v = sub.add_parser("view", help="the plan (or a re-plan) as one interactive HTML page: map, time slider, "
                                    "Gantt chart (works offline)")
    v.add_argument("instance", help="farm file (edvrp-instance/1), or a matrix (edvrp-matrix/1|2: no map)")
    v.add_argument("solution", metavar="plan", help="the plan (edvrp-solution/1)")
    _add_picture_options(v, "show a re-plan: PLAN driven to --at, then the new plan S.json (needs --residual and "
                            "--at)", "PLAN.html", "the page (a new .html file)")
    v.set_defaults(func=cmd_view, parser=v)

    _add_import_parsers(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 2 bad input, 130 interrupted).

    Usage errors and ``--help`` raise ``SystemExit`` (code 2 and 0), as argparse does.
    """
    code = _main(argv)
    abandoned = "models.highs" in sys.modules and sys.modules["models.highs"].abandoned_runs()
    if argv is None or abandoned:
        # Everything is written (atomically) and printed. The console script skips the interpreter's
        # finalisation: with numba, OR-Tools and HiGHS loaded it takes 0.8 s, past the time limit. And a
        # HiGHS run interrupted mid-computation is still stopping in a background thread: the
        # interpreter must not finalise under it (the C++ runtime would abort).
        logging.shutdown()
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):  # a closed pipe: nothing more can be said
                pass
        os._exit(code)
    return code


def _main(argv: Sequence[str] | None) -> int:
    # the console script (no argv) counts from the process' first import; an in-process caller
    # (argv given, or a second call) from now
    _started[0] = STARTED if argv is None and not _started[1] else time.perf_counter()
    _started[1] = True
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=getattr(logging, str(args.log_level).upper(), logging.WARNING),
                        format="%(levelname)s %(name)s: %(message)s")
    clear_interrupt()
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, _on_sigint) if in_main else None
    try:
        return int(args.func(args) or 0)
    except EdvrpError as exc:
        print(f"edvrp: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except TimeLimitReached as exc:
        print(f"edvrp: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_TIME_LIMIT
    except KeyboardInterrupt:
        print("edvrp: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`: stop quietly
        sys.stdout = open(os.devnull, "w")
        return 0
    finally:
        if in_main:
            signal.signal(signal.SIGINT, previous)


def _on_sigint(signum: int, frame: object) -> None:
    """First Ctrl-C: ask the running solve to stop and return its best plan; a second: stop now."""
    if interrupt_requested():
        raise KeyboardInterrupt
    request_interrupt()
    erase_line()  # the progress line, if one is drawn: the message starts a clean line
    print("edvrp: interrupted; stopping with the best plan so far (Ctrl-C again to quit now)", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
