"""JSON formats: ``edvrp-instance/1`` (farm), ``edvrp-matrix/1`` and ``/2``, ``edvrp-solution/1``.

``edvrp-matrix/2`` is ``/1`` plus where the machines are: yard nodes after the
lines in ``distance``, per-machine ``start``, ``end``, ``ready_s``, and the
top-level ``line_ids``. An instance that uses none of them is written as
``/1``, byte for byte as before; a ``/1`` file using them is refused.

Every loader raises :class:`EdvrpError` with one line naming the file, the
field and the problem. Every command that takes an instance accepts either
instance format (:func:`load_instance`).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from instances.errors import EdvrpError
from instances.instance import Instance
from instances.machines import Machine
from instances.numbers import loads, number_array, show
from instances.solution import Solution

FARM_FORMAT = "edvrp-instance/1"
MATRIX_FORMAT = "edvrp-matrix/1"
MATRIX_FORMAT_2 = "edvrp-matrix/2"
MATRIX_FORMATS = (MATRIX_FORMAT, MATRIX_FORMAT_2)
SOLUTION_FORMAT = "edvrp-solution/1"


def read_text(path: str | os.PathLike, encoding: str = "utf-8") -> str:
    """Read a text file; unreadable or undecodable files raise :class:`EdvrpError`."""
    p = Path(path)
    try:
        return p.read_text(encoding=encoding)
    except OSError as exc:
        raise EdvrpError(f"{p}: cannot read file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise EdvrpError(f"{p}: not a {encoding.upper()} text file") from None


def read_json(path: str | os.PathLike) -> Any:
    """Read a JSON file; unreadable, malformed or too deeply nested files raise :class:`EdvrpError`.

    Integers of more than 40 digits come back as floats that the number
    check (:func:`instances.numbers.number`) refuses by their size.
    """
    p = Path(path)
    return loads(read_text(p), str(p))


def write_json(path: str | os.PathLike, data: Any) -> None:
    """Write JSON atomically (:func:`instances.outputs.write_text`: a half-written file never replaces a good
    one, and no temporary is left behind)."""
    from instances.outputs import write_text

    write_text(path, json.dumps(data, indent=1) + "\n")


def _require(d: dict, key: str, where: str) -> Any:
    if key not in d:
        raise EdvrpError(f"{where}: missing field {key!r}")
    return d[key]


def _format_of(d: Any, where: str) -> str:
    """The ``format`` tag, spelled for messages (a non-string tag never matches a format)."""
    if not isinstance(d, dict):
        raise EdvrpError(f"{where}: expected a JSON object at the top level")
    fmt = _require(d, "format", where)
    return fmt if isinstance(fmt, str) and len(fmt) <= 40 else show(fmt)


def machines_from_list(items: Any, where: str, places: dict[str, int] | None = None) -> tuple[Machine, ...]:
    """The fleet of a file's ``machines`` list; errors name ``where`` (the file) and the machine.

    Machine names must be unique: per-machine output is keyed by name. With
    ``places`` (a farm file) a machine's ``start`` and ``end`` are names
    (``depot`` or a yard's), mapped to the numbers of ``places``.
    """
    if not isinstance(items, list) or not items:
        raise EdvrpError(f"{where}: 'machines' must be a non-empty list")
    out: list[Machine] = []
    first: dict[str, int] = {}
    for k, m in enumerate(items):
        if places is not None and isinstance(m, dict):
            m = dict(m)
            for key in ("start", "end"):
                if key in m:
                    v = m[key]
                    if not isinstance(v, str) or v not in places:
                        known = ", ".join(repr(n) for n in list(places)[:6])
                        raise EdvrpError(f"{where}: machines[{k}].{key} = {show(v)} is not a yard name "
                                         f"(one of {known}{', ...' if len(places) > 6 else ''})")
                    m[key] = places[v]
        try:
            mc = Machine.from_dict(m, k)
        except EdvrpError as exc:
            raise EdvrpError(f"{where}: {exc}") from None
        if mc.name in first:
            raise EdvrpError(f"{where}: machines[{k}]: name {show(mc.name)} is also the name of "
                             f"machines[{first[mc.name]}]; machine names must be unique")
        first[mc.name] = k
        out.append(mc)
    return tuple(out)


# -- matrix ------------------------------------------------------------------
def matrix_format(instance: Instance) -> str:
    """``edvrp-matrix/2`` when the instance has yards, placed machines or ``line_ids``, else ``/1``."""
    placed = instance.n_yards or instance.line_ids is not None or any(m.placed for m in instance.machines)
    return MATRIX_FORMAT_2 if placed else MATRIX_FORMAT


def instance_to_matrix_dict(instance: Instance) -> dict[str, Any]:
    """The ``edvrp-matrix/1`` (or ``/2``, :func:`matrix_format`) form of an instance (field data included)."""
    out: dict[str, Any] = {
        "format": matrix_format(instance),
        "name": instance.name,
        "line_length": instance.line_length.tolist(),
        "distance": instance.distance.tolist(),
        "machines": [m.to_dict() for m in instance.machines],
        "line_field": instance.line_field.tolist(),
        "line_rank": instance.line_rank.tolist(),
    }
    if instance.line_ids is not None:
        out["line_ids"] = instance.line_ids.tolist()
    if "passable_lines" in instance.meta:
        out["passable_lines"] = bool(instance.meta["passable_lines"])
    if isinstance(instance.meta.get("source"), str):  # read back by instance_from_matrix_dict
        out["source"] = instance.meta["source"]
    if isinstance(instance.meta.get("residual"), dict):  # informative: what a residual was cut from
        out["residual"] = instance.meta["residual"]
    return out


def instance_from_matrix_dict(d: dict[str, Any], where: str = "matrix") -> Instance:
    """Parse ``edvrp-matrix/1`` or ``/2``; distances may not be negative or missing."""
    fmt = _format_of(d, where)
    if fmt not in MATRIX_FORMATS:
        raise EdvrpError(f"{where}: format {fmt!r} is not {MATRIX_FORMAT!r} or {MATRIX_FORMAT_2!r}")
    lla = number_array(_require(d, "line_length", where), f"{where}: line_length", 1,
                       shape="a list of numbers [0, l_1, .., l_L]")
    # JSON has no infinity: a null entry means "no passable path", which Instance
    # rejects as a disconnected graph, naming the entry.
    da = number_array(_require(d, "distance", where), f"{where}: distance", 4, null=math.inf,
                      shape="nested lists of numbers, (L+1+Y) x (L+1+Y) x 2 x 2")
    lf, lr = (None if d.get(k) is None else number_array(d[k], f"{where}: {k}", 1, integer=True,
                                                         shape="a list of integers (depot first)")
              for k in ("line_field", "line_rank"))
    ids = None if d.get("line_ids") is None else number_array(
        d["line_ids"], f"{where}: line_ids", 1, integer=True, shape="a list of integers (lines 1..L)")
    items = _require(d, "machines", where)
    if fmt == MATRIX_FORMAT:  # /1 knows no yards: say which field needs /2
        need = [f"{where}: {f}" for f in ("line_ids",) if d.get(f) is not None]
        if isinstance(items, list):
            need += [f"{where}: machines[{k}].{f}" for k, m in enumerate(items) if isinstance(m, dict)
                     for f in ("start", "end", "ready_s") if f in m]
        if lla.ndim == 1 and da.ndim == 4 and da.shape[0] > lla.size:
            need.append(f"{where}: distance ({da.shape[0]} nodes for {lla.size - 1} lines: yards)")
        if need:
            raise EdvrpError(f"{need[0]}: needs format {MATRIX_FORMAT_2!r} (the file says {MATRIX_FORMAT!r})")
    machines = machines_from_list(items, where)
    if "passable_lines" in d and not isinstance(d["passable_lines"], bool):
        raise EdvrpError(f"{where}: passable_lines = {show(d['passable_lines'])} is not true or false")
    meta = {k: d[k] for k in ("passable_lines", "source") if k in d}
    if isinstance(d.get("residual"), dict):
        meta["residual"] = d["residual"]
    try:
        return Instance(str(d.get("name", Path(where).stem)), lla, da, machines, lf, lr, None, meta, ids)
    except EdvrpError as exc:
        raise EdvrpError(f"{where}: {exc}") from None


# -- any instance ------------------------------------------------------------
def instance_from_dict(d: Any, where: str = "instance") -> Instance:
    """Parse either instance format, by its ``format`` tag."""
    fmt = _format_of(d, where)
    if fmt in MATRIX_FORMATS:
        return instance_from_matrix_dict(d, where)
    if fmt == FARM_FORMAT:
        from instances.farmio import instance_from_farm_dict  # geometry stack only when needed

        return instance_from_farm_dict(d, where)
    raise EdvrpError(f"{where}: format {fmt!r} is not one of {FARM_FORMAT!r}, {MATRIX_FORMAT!r}, "
                     f"{MATRIX_FORMAT_2!r}")


def load_instance(path: str | os.PathLike) -> Instance:
    """Load an instance file in either format."""
    return instance_from_dict(read_json(path), str(path))


def save_matrix(instance: Instance, path: str | os.PathLike) -> None:
    """Write an instance as ``edvrp-matrix/1`` (``/2`` when it has yards, placed machines or line ids)."""
    write_json(path, instance_to_matrix_dict(instance))


def save_instance(instance: Instance, path: str | os.PathLike) -> None:
    """Write a farm instance as ``edvrp-instance/1``, a matrix instance as ``edvrp-matrix/1`` (or ``/2``)."""
    if instance.farm is None:
        save_matrix(instance, path)
        return
    from instances.farmio import instance_to_farm_dict

    write_json(path, instance_to_farm_dict(instance))


# -- solutions ---------------------------------------------------------------
def clean_json(v: Any) -> Any:
    """``v`` with numpy scalars as Python numbers and non-finite floats as None (JSON has no inf/NaN)."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, (np.floating, np.integer)):
        return clean_json(v.item())
    if isinstance(v, dict):
        return {k: clean_json(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [clean_json(x) for x in v]
    return v


def solution_to_dict(solution: Solution) -> dict[str, Any]:
    """The ``edvrp-solution/1`` form of a plan (a solve's facts are added by ``Result.to_dict``)."""
    out: dict[str, Any] = {
        "format": SOLUTION_FORMAT,
        "instance": solution.instance,
        "objective": solution.objective,
        "routes": [[[p, e] for p, e in r] for r in solution.routes],
        "values": solution.values,
        "method": solution.method,
        "seed": solution.seed,
        "runtime_s": solution.runtime_s,
    }
    return clean_json(out)


def solution_from_dict(d: Any, where: str = "solution") -> Solution:
    """Parse ``edvrp-solution/1`` (only ``format`` and ``routes`` are required; a solve's other keys,
    such as ``status`` or ``stats``, are informative and not read)."""
    fmt = _format_of(d, where)
    if fmt != SOLUTION_FORMAT:
        raise EdvrpError(f"{where}: format {fmt!r} is not {SOLUTION_FORMAT!r}")
    routes = _require(d, "routes", where)
    if not isinstance(routes, list) or not all(isinstance(r, list) for r in routes):
        raise EdvrpError(f"{where}: 'routes' must be a list of routes, each a list of [line, entrance]")
    try:
        return Solution(routes, objective=d.get("objective"), method=d.get("method"),
                        seed=d.get("seed"), runtime_s=d.get("runtime_s"),
                        instance=d.get("instance"), values=d.get("values"))
    except EdvrpError as exc:
        raise EdvrpError(f"{where}: {exc}") from None


def load_solution(path: str | os.PathLike) -> Solution:
    return solution_from_dict(read_json(path), str(path))


def save_solution(solution: Solution, path: str | os.PathLike) -> None:
    """Write a plan as ``edvrp-solution/1``."""
    write_json(path, solution_to_dict(solution))


def save_result(result: Any, path: str | os.PathLike) -> None:
    """Write a :class:`~instances.result.Result` as ``edvrp-solution/1`` with its status, bound, gap and stats."""
    write_json(path, result.to_dict())
