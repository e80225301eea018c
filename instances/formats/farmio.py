"""The farm file format ``edvrp-instance/1``: farm geometry + machines.

Only the defining data are stored; working areas, lines, the passable graph
and the distances d* are rebuilt on load by :func:`instances.geometry.pipeline.build_farm`,
so a file edited by hand (or written by another tool) is always consistent.
d* is taken from the cache of :mod:`instances.formats.cache` when this very geometry
was loaded before (same bits, no scipy import).
The swath angle actually used in each field is stored, so a reloaded farm
has the same lines bit for bit. Python's JSON writes floats with ``repr``, so
coordinates survive a round trip exactly.

Layout::

    {"format": "edvrp-instance/1", "name": str,
     "swath_width": w, "headland": h,
     "fields": [{"outline": [[x, y], ..], "holes": [[[x, y], ..], ..], "angle": rad | null,
                 "rate": per ha | absent}, ..],
     "depot": [x, y], "roads": [[[x, y], ..], ..], "pieces": "longest" | "all",
     "yards": [{"name": str, "point": [x, y], "refill": true | absent}, ..] | absent,
     "machines": [{"name", "work_speed", "idle_speed", "work_fuel", "idle_fuel",
                   "start": "depot" | yard name, "end": .., "ready_s": s,
                   "capacity": Q, "refill_s": s, "start_load": q,
                   "turning_radius": m, "reverse": bool}, ..],
     "generator": {fields, machines, seed, swath_width, fleet, lines} | absent,
     "drawn": {swath_width, side, attempts} | absent,
     "source": {format, file, ..} | absent,
     "crs": {"epsg": int, "name": str, "offset": [E0, N0]} | absent}

Yards are points where machines start or end (joined to the nearest road
like the depot); they become nodes L+1..L+Y of d* in file order, and a
machine's ``start`` and ``end`` name one of them (default ``"depot"``).

``crs`` (written by the GeoJSON importer) says the x, y are metres of
``EPSG:epsg`` minus ``offset`` (see :mod:`instances.geometry.crs`); without it the
frame is local and unnamed. Both are kept as they are; the ``crs`` numbers are
checked on load, their meaning (pyproj) on export.

Capacity (tanks and hoppers; all optional, see :mod:`instances.plans.refill`):
a field's ``rate`` is its application rate per hectare in the user's unit
(L/ha, kg/ha or t/ha); each of its lines then has the demand
q_i = rate x swath_width x line length / 10,000 (m^2 to ha), in L, kg or t. A
machine's ``capacity`` (its tank or hopper, in the same unit), ``refill_s``
(seconds per refill stop) and ``start_load`` (what it has already used when it
leaves) are the fields of :class:`~instances.machines.Machine`. Machines refill
(or unload) at the depot, always, and at every yard with ``"refill": true``.
A field without a rate works at rate 0 (when another field has one); without
any rate the lines have no demand and the capacities have no effect. Without
any of these fields the file and the instance are exactly as before.

Turns (optional, see :mod:`instances.geometry.turns`): a machine's ``turning_radius``
(m, default 0 = straight d*) and ``reverse`` (may it reverse, default false). When some
machine has a radius, the machines with the same (turning_radius, reverse) share a distance
profile and the instance gets each profile's drivable d (``profile_distance``,
``machine_profile``). A radius wider than the headland is an error naming the file, the
machine and the field (no turn out of a line fits inside the field).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from shapely.errors import ShapelyError
from shapely.geometry import Polygon

from instances.errors import EdvrpError
from instances.formats import cache
from instances.formats.numbers import (
    ANGLE_MAX,
    COORD_MAX,
    DEMAND_MAX,
    LENGTH_MAX,
    MAX_FILE_VERTICES,
    MAX_RING_VERTICES,
    SWATH_MIN,
    number,
    show,
)
from instances.geometry.crs import crs_member
from instances.instance import Instance
from instances.machines import Machine

FARM_FORMAT = "edvrp-instance/1"


def _point(p: Any, where: str) -> tuple[float, float]:
    """One [x, y] point of a farm file, |x|, |y| <= COORD_MAX m."""
    if not (isinstance(p, list) and len(p) == 2):
        raise EdvrpError(f"{where}: a point is [x, y], got {show(p)}")
    x, y = (number(c, f"{where}[{i}]", lo=-COORD_MAX, hi=COORD_MAX, unit="m") for i, c in enumerate(p))
    return x, y


def _points(v: Any, where: str, minimum: int, count: list[int] | None = None) -> list[tuple[float, float]]:
    """A ring or road: at most MAX_RING_VERTICES points, ``count[0]`` (the file's total) at most MAX_FILE_VERTICES."""
    if not isinstance(v, list):
        raise EdvrpError(f"{where}: must be a list of [x, y] points")
    if len(v) > MAX_RING_VERTICES:  # counted before any is read
        raise EdvrpError(f"{where}: {len(v)} points, more than {MAX_RING_VERTICES} in one ring or road")
    if count is not None:
        count[0] += len(v)
        if count[0] > MAX_FILE_VERTICES:
            raise EdvrpError(f"{where}: the file has more than {MAX_FILE_VERTICES} points in its rings and "
                             "roads up to here")
    out = [_point(p, f"{where}[{k}]") for k, p in enumerate(v)]
    if len(out) < minimum:
        raise EdvrpError(f"{where}: needs at least {minimum} points, got {len(out)}")
    return out


def _number(d: dict, key: str, where: str, default: Any = ..., positive: bool = True) -> float | None:
    if key not in d or d[key] is None:
        if default is ...:
            raise EdvrpError(f"{where}: missing field {key!r}")
        return default
    return number(d[key], f"{where}: {key}", lo=0.0, lo_open=positive, hi=LENGTH_MAX, unit="m")


def _refill_flags(v: Any, where: str) -> list[bool]:
    """Each yard's ``refill`` flag (true: a refill site; absent or false: not)."""
    if not isinstance(v, list):
        return []
    out = []
    for k, y in enumerate(v):
        flag = y.get("refill", False) if isinstance(y, dict) else False
        if not isinstance(flag, bool):
            raise EdvrpError(f"{where}: yards[{k}].refill = {show(flag)} must be true or false")
        out.append(flag)
    return out


def _rate(f: dict, where: str) -> float | None:
    """A field's application rate per hectare (>= 0), None when absent."""
    if f.get("rate") is None:
        return None
    return number(f["rate"], f"{where}.rate", lo=0.0, hi=DEMAND_MAX, unit="per ha (L/ha, kg/ha or t/ha)")


def _yards(v: Any, where: str) -> list[tuple[str, tuple[float, float]]]:
    """The ``yards`` list: unique names (not ``depot``) and points."""
    if v is None:
        return []
    if not isinstance(v, list):
        raise EdvrpError(f"{where}: 'yards' must be a list of {{\"name\": .., \"point\": [x, y]}} objects")
    out: list[tuple[str, tuple[float, float]]] = []
    seen: dict[str, int] = {}
    for k, y in enumerate(v):
        yw = f"{where}: yards[{k}]"
        if not isinstance(y, dict):
            raise EdvrpError(f"{yw}: must be an object with 'name' and 'point'")
        name = y.get("name")
        if not isinstance(name, str) or not name or len(name) > 100:
            raise EdvrpError(f"{yw}.name = {show(name)} must be a non-empty string (at most 100 characters)")
        if name == "depot":
            raise EdvrpError(f"{yw}.name = 'depot' is reserved for the depot")
        if name in seen:
            raise EdvrpError(f"{yw}.name = {show(name)} is also the name of yards[{seen[name]}]; yard names "
                             "must be unique")
        seen[name] = k
        if "point" not in y:
            raise EdvrpError(f"{yw}: missing field 'point'")
        out.append((name, _point(y["point"], f"{yw}.point")))
    return out


def _angle(v: Any, where: str) -> float | None:
    """A swath angle in radians (|a| <= 10), or None for the fewest-lines edge."""
    if v is None:
        return None
    return number(v, where, lo=-ANGLE_MAX, hi=ANGLE_MAX, unit="rad")


def instance_from_farm_dict(d: Any, where: str = "farm") -> Instance:
    """Parse ``edvrp-instance/1`` and rebuild the farm and d*.

    Raises
    ------
    EdvrpError
        Naming the file and the field (``fields[2].outline[3]``, ``depot``,
        ``machines`` ...) on bad input, or a disconnected graph.
    """
    at = [""]  # the field being built ("fields[2]: "): a GEOS failure names it
    try:
        return _instance_from_farm_dict(d, where, at)
    except (ShapelyError, MemoryError) as exc:  # in-range coordinates that GEOS still cannot handle
        why = (str(exc).splitlines() or [type(exc).__name__])[0][:120]
        raise EdvrpError(f"{where}: {at[0]}the geometry cannot be built ({why})") from None


def _instance_from_farm_dict(d: Any, where: str, at: list[str]) -> Instance:
    from instances.formats.io import machines_from_list
    from instances.geometry.pipeline import build_farm

    if not isinstance(d, dict):
        raise EdvrpError(f"{where}: expected a JSON object at the top level")
    if d.get("format") != FARM_FORMAT:
        raise EdvrpError(f"{where}: format {show(d.get('format'))} is not {FARM_FORMAT!r}")
    if d.get("swath_width") is None:
        raise EdvrpError(f"{where}: missing field 'swath_width'")
    w = number(d["swath_width"], f"{where}: swath_width", lo=SWATH_MIN, hi=LENGTH_MAX, unit="m")
    h = _number(d, "headland", where, default=None, positive=False)
    fields = d.get("fields")
    if not isinstance(fields, list) or not fields:
        raise EdvrpError(f"{where}: 'fields' must be a non-empty list of field objects")
    polys, angles, rings, rates = [], [], [], []
    count = [0]
    for k, f in enumerate(fields):
        fw = f"fields[{k}]"
        at[0] = f"{fw}: "
        if not isinstance(f, dict):
            raise EdvrpError(f"{where}: {fw} must be an object with 'outline'")
        if "outline" not in f:
            raise EdvrpError(f"{where}: {fw}: missing field 'outline'")
        outline = _points(f["outline"], f"{where}: {fw}.outline", 3, count)
        holes_in = f.get("holes", [])
        if not isinstance(holes_in, list):
            raise EdvrpError(f"{where}: {fw}.holes must be a list of rings")
        holes = [_points(r, f"{where}: {fw}.holes[{i}]", 3, count) for i, r in enumerate(holes_in)]
        poly = Polygon(outline, holes)
        if not poly.is_valid or poly.area <= 0:
            from shapely import is_valid_reason

            raise EdvrpError(f"{where}: {fw}: not a valid polygon ({is_valid_reason(poly)})")
        polys.append(poly)
        angles.append(_angle(f.get("angle"), f"{where}: {fw}.angle"))
        rates.append(_rate(f, f"{where}: {fw}"))
        rings.append([outline, holes])
    if "depot" not in d:
        raise EdvrpError(f"{where}: missing field 'depot'")
    depot = _point(d["depot"], f"{where}: depot")
    roads_in = d.get("roads", [])
    if not isinstance(roads_in, list):
        raise EdvrpError(f"{where}: 'roads' must be a list of point lists")
    roads = [_points(r, f"{where}: roads[{i}]", 2, count) for i, r in enumerate(roads_in)]
    at[0] = ""
    pieces = d.get("pieces", "longest")
    if pieces not in ("longest", "all"):
        raise EdvrpError(f"{where}: 'pieces' = {show(pieces)} is not 'longest' or 'all'")
    if d.get("crs") is not None:
        crs_member(d["crs"], f"{where}: crs")  # its meaning is checked on export (pyproj)
    yards = _yards(d.get("yards"), where)
    refill = _refill_flags(d.get("yards"), where)
    try:
        # yard names -> 1..Y for now, node L+1..L+Y once the lines are known
        places = {"depot": 0, **{name: y + 1 for y, (name, _) in enumerate(yards)}}
        machines = machines_from_list(d.get("machines"), where, places)
        # d* depends on the defining geometry only: reuse it from the cache when it was built before
        defining = [w, h, rings, angles, depot, roads, pieces] + ([yards] if yards else [])
        key = cache.farm_key(defining)
        cached = cache.load(key)
        farm = build_farm(polys, w, h, depot, roads, angles, pieces, distance=cached, yards=yards,
                          rates=rates if any(r is not None for r in rates) else (), yard_refill=refill)
        reused = cached is not None and farm.distance() is cached
        L = farm.n_lines
        machines = tuple(m.replace(start=m.start and L + m.start, end=m.end and L + m.end) for m in machines)
        meta = {k: d[k] for k in ("generator", "drawn", "source", "crs") if k in d}
        check_fits(farm, machines, where)
        inst = farm.to_instance(machines, str(d.get("name", "farm")), meta)
        if not reused:
            cache.store(key, farm.distance())
        return inst
    except EdvrpError as exc:
        msg = str(exc)
        raise EdvrpError(msg if msg.startswith(f"{where}:") else f"{where}: {msg}") from None


def check_fits(farm: Any, machines: tuple[Machine, ...], where: str) -> None:
    """Every line of a farm with rates fits the largest machine capacity; the error names the field."""
    q = farm.line_demand()
    caps = [m.capacity for m in machines if m.capacity is not None]
    if q is None or not caps:
        return
    top = max(caps)
    for ln in farm.lines:
        if q[ln.id] > top:
            rate = farm.field_rate(ln.field)
            raise EdvrpError(f"{where}: fields[{ln.field}].rate = {show(rate)}: its line {ln.id} "
                             f"({ln.length:.1f} m x {farm.swath_width:g} m) needs {q[ln.id]:g}, more than the "
                             f"largest machine capacity {top:g}; no machine can work it in one load")


def instance_to_farm_dict(instance: Instance) -> dict[str, Any]:
    """The ``edvrp-instance/1`` form of a farm instance.

    Its demands and refill sites must be those of the farm's rates and refill yards
    (a farm file stores the rates, not the demands).
    """
    farm = instance.farm
    if farm is None:
        raise EdvrpError(f"instance {instance.name!r}: has no farm geometry; save it as edvrp-matrix/1 (or /2)")
    q = farm.line_demand()
    same = ((q is None) == (instance.line_demand is None)
            and (q is None or bool(np.array_equal(q, instance.line_demand)))
            and farm.refill_sites() == instance.refill_sites)
    if not same:
        raise EdvrpError(f"instance {instance.name!r}: its line demands or refill sites are not those of its "
                         "farm's field rates and refill yards; save it as edvrp-matrix/2")
    fields = []
    for k, (poly, angle) in enumerate(zip(farm.fields, farm.angles)):
        fd: dict[str, Any] = {
            "outline": [list(p) for p in poly.exterior.coords[:-1]],
            "holes": [[list(p) for p in r.coords[:-1]] for r in poly.interiors],
            "angle": angle,
        }
        if farm.field_rate(k) is not None:
            fd["rate"] = farm.field_rate(k)
        fields.append(fd)
    out: dict[str, Any] = {
        "format": FARM_FORMAT,
        "name": instance.name,
        "swath_width": farm.swath_width,
        "headland": farm.headland,
        "fields": fields,
        "depot": list(farm.depot),
        "roads": [[list(p) for p in r.coords] for r in farm.roads],
        "pieces": farm.pieces,
    }
    if farm.n_yards:
        out["yards"] = [{"name": n, "point": list(p)} for n, p in zip(farm.yard_names, farm.yard_points)]
        for y, on in enumerate(farm.yard_refill):
            if on:
                out["yards"][y]["refill"] = True
    machines = []
    for m in instance.machines:
        md = m.to_dict()
        for key in ("start", "end"):
            if key in md:
                md[key] = farm.node_name(md[key])
        machines.append(md)
    out["machines"] = machines
    for key in ("generator", "drawn", "source", "crs"):
        if key in instance.meta:
            out[key] = instance.meta[key]
    return out
