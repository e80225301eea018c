"""GeoJSON farms (fields drawn in a GIS) as farm instances.

Input: a GeoJSON ``FeatureCollection`` (RFC 7946) whose features are

* **fields**: ``Polygon`` or ``MultiPolygon`` features (``"role": "field"``
  or no role); each polygon is one field, its holes are obstacles (no work
  there; machines drive around them along the hole's edge). Optional
  properties: ``name``; ``swath_angle_deg``, the direction of the working
  lines in degrees counter-clockwise from true east (metric input: from the
  x axis), or null for the direction giving the fewest lines; ``rate``, the
  application rate per hectare in the user's unit (L/ha, kg/ha or t/ha), from
  which each of its lines gets the demand q_i = rate x w x l_i / 10,000 (m^2 to
  ha; see *Capacity* below);
* **the depot**: one ``Point`` feature with ``"role": "depot"``, joined by a
  straight connector to the nearest point of a field boundary or road (at
  most ``max_depot_gap`` metres away, default 100 m);
* **yards** (optional): ``Point`` features with ``"role": "yard"`` and a
  unique ``name`` (not ``depot``): places where machines start and end, joined
  like the depot; the optional property ``machines`` (a list of machine
  names, or one comma-separated string) says which machines start and end
  there (the others use the depot); ``"refill": true`` makes it a refill (or
  unload) site besides the depot. Ready times, or a start and end at two
  different places, are set in the farm file (``edvrp-instance/1``);
* **roads** (optional): ``LineString`` / ``MultiLineString`` features with
  ``"role": "road"``, added to the passable graph; they join the field
  boundaries where they cross or touch them, and a road end within
  ``ROAD_SNAP`` (5 m) of a boundary or another road is extended onto it;
* features with ``"role": "derived"`` (what :mod:`instances.formats.geojson_out`
  writes besides fields, roads and the depot) are skipped, so an exported
  plan can be imported again.

Coordinates are WGS84 lon/lat, projected to the UTM zone of the farm's
centroid (:mod:`instances.geometry.crs`), or metric: ``metric=True`` takes them as
metres in an unnamed local frame; ``crs="EPSG:code"`` (or the legacy
GeoJSON ``crs`` member) names a projected metric CRS. The farm is then built
by :func:`instances.geometry.pipeline.build_farm`, the generator's own pipeline:
headland ``h`` (default 2 w) inside every field and around every hole,
lines ``w`` apart across the working area (a rectangle ``b`` wide across
the lines gets ``ceil((b - 2 h) / w)`` lines), the passable graph over
boundaries, roads, connectors and headland links. By default a working line
that a hole or a concave boundary cuts in pieces keeps every piece
(``pieces="all"``).

Limits: a ring (or a road) has at most :data:`MAX_RING_VERTICES` positions
and a file at most :data:`MAX_FILE_VERTICES` in all its rings and roads
(the farm's boundary graph grows faster than linearly with them: a
2000-position circle takes about 6 s to import); simplify a denser boundary
in the GIS first (a tolerance of a few centimetres, far below any swath
width, keeps the field). Lon/lat input must lie in the UTM range
(latitude -80..84).

Capacity (optional): the machines' ``capacity`` (tank or hopper, in the unit
of the rates: L, kg or t), ``refill_s`` (s per refill stop) are arguments of
:func:`parse_geojson` (``edvrp import geojson --capacity --rate --refill-s``,
or a ``--preset``); ``rate`` is the default for fields without a ``rate``
property (none: rate 0 when another field has one). Machines refill at the
depot and at every yard with ``"refill": true``. Without rates, capacities and
refill yards the farm is exactly as before.

Every problem raises :class:`EdvrpError` naming the file and ``features[k]``
(and the field's name and the property) and saying what is wrong; so does a
geometry that GEOS cannot build.
"""

from __future__ import annotations

import logging
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.errors import ShapelyError
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import nearest_points, polylabel

from instances.errors import EdvrpError
from instances.formats.numbers import (
    ANGLE_DEG_MAX,
    COORD_MAX,
    DEMAND_MAX,
    LENGTH_MAX,
    MAX_FILE_VERTICES,
    MAX_RING_VERTICES,
    OFFSET_MAX,
    number,
    show,
)
from instances.geometry.crs import FarmCRS, local_offset, projected_epsg, utm_epsg
from instances.geometry.pipeline import build_farm, swath_and_headland, working_area
from instances.geometry.turns import check_headland
from instances.instance import Instance
from instances.machines import Machine, random_machines
from instances.machines import fleet as named_fleet

log = logging.getLogger(__name__)

#: A road end this close (m) to a field boundary or another road is extended onto it.
ROAD_SNAP = 5.0
#: Default longest straight connector (m) from the depot to the nearest boundary or road.
MAX_DEPOT_GAP = 100.0
#: Fields overlapping by more than this (m^2) are refused.
OVERLAP_TOL = 1.0
#: The UTM range of lon/lat input (degrees of latitude).
UTM_LAT = (-80.0, 84.0)
_ON = 1e-6  # m: "on" a line

ROLES = ("field", "depot", "yard", "road", "derived")


@dataclass
class _Field:
    feature: int
    part: int | None
    name: str | None
    rings: list[np.ndarray]  # input coordinates, exterior first
    angle_deg: float | None
    rate: float | None = None

    @property
    def label(self) -> str:
        s = f"features[{self.feature}]"
        if self.part is not None:
            s += f".coordinates[{self.part}]"
        if self.name:
            s += f" (field {show(self.name)})"
        return s


# -- parsing of the GeoJSON structure -------------------------------------------
def _position(p: Any, where: str) -> tuple[float, float]:
    """[x, y] or [x, y, z] (z ignored); each a number of magnitude <= OFFSET_MAX."""
    if not isinstance(p, list) or len(p) not in (2, 3):
        raise EdvrpError(f"{where}: a position is [x, y] (or [x, y, z]), got {show(p)}")
    xyz = [number(v, f"{where}[{i}]", lo=-OFFSET_MAX, hi=OFFSET_MAX) for i, v in enumerate(p)]
    return xyz[0], xyz[1]


def _positions(v: Any, where: str, minimum: int) -> np.ndarray:
    if not isinstance(v, list):
        raise EdvrpError(f"{where}: must be a list of positions")
    n = len(v) - (len(v) > 1 and v[0] == v[-1])
    if n > MAX_RING_VERTICES:  # counted before any is read
        raise _ring_too_long(where, n)
    pts = np.array([_position(p, f"{where}[{k}]") for k, p in enumerate(v)], dtype=float).reshape(-1, 2)
    if len(pts) < minimum:
        raise EdvrpError(f"{where}: needs at least {minimum} positions, got {len(pts)}")
    return pts


def _ring(v: Any, where: str) -> np.ndarray:
    """A linear ring without its closing position (closed or not in the file)."""
    pts = _positions(v, where, 3)
    if np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(np.unique(pts, axis=0)) < 3:
        raise EdvrpError(f"{where}: a ring needs at least 3 distinct positions")
    return pts


def _angle_deg(props: dict, where: str) -> float | None:
    v = props.get("swath_angle_deg")
    if v is None:
        return None
    return number(v, f"{where}: property 'swath_angle_deg'", lo=-ANGLE_DEG_MAX, hi=ANGLE_DEG_MAX,
                  unit="degrees")


def _rate(props: dict, where: str) -> float | None:
    """A field's property ``rate`` (per hectare, >= 0), None when absent or null."""
    v = props.get("rate")
    if v is None:
        return None
    return number(v, f"{where}: property 'rate'", lo=0.0, hi=DEMAND_MAX, unit="per ha (L/ha, kg/ha or t/ha)")


def _legacy_crs(data: dict, where: str) -> str | None:
    """The name in a pre-RFC 7946 ``"crs": {"type": "name", "properties": {"name": ...}}`` member."""
    c = data.get("crs")
    if c is None:
        return None
    try:
        name = c["properties"]["name"]
    except (TypeError, KeyError):
        raise EdvrpError(f"{where}: 'crs' member is not {{'type': 'name', 'properties': {{'name': ...}}}}") from None
    if not isinstance(name, str):
        raise EdvrpError(f"{where}: crs.properties.name must be a string")
    return name


@dataclass
class _Yard:
    feature: int
    name: str
    point: np.ndarray
    machines: tuple[str, ...]
    refill: bool = False


@dataclass
class _Parsed:
    fields: list[_Field]
    depot: tuple[int, np.ndarray] | None
    roads: list[tuple[int, np.ndarray]]
    yards: list[_Yard]


def _yard(k: int, props: dict, coords: Any, where: str, seen: list[_Yard]) -> _Yard:
    """A ``yard`` Point: its unique name, position and the machines parked there."""
    fw = f"features[{k}]"
    name = props.get("name")
    if not isinstance(name, str) or not name.strip() or len(name) > 100:
        raise EdvrpError(f"{where}: {fw} (yard): property 'name' = {show(name)} must be a non-empty string "
                         "(at most 100 characters)")
    if name == "depot":
        raise EdvrpError(f"{where}: {fw} (yard): property 'name' = 'depot' is reserved for the depot")
    for other in seen:
        if other.name == name:
            raise EdvrpError(f"{where}: {fw} (yard): name {show(name)} is also the name of "
                             f"features[{other.feature}]; yard names must be unique")
    ms = props.get("machines", [])
    if isinstance(ms, str):
        ms = [m.strip() for m in ms.split(",") if m.strip()]
    if ms is None:
        ms = []
    if not isinstance(ms, list) or not all(isinstance(m, str) for m in ms):
        raise EdvrpError(f"{where}: {fw} (yard {show(name)}): property 'machines' = {show(ms)} must be a list "
                         "of machine names (or one comma-separated string)")
    refill = props.get("refill", False)
    if refill is None:
        refill = False
    if not isinstance(refill, bool):
        raise EdvrpError(f"{where}: {fw} (yard {show(name)}): property 'refill' = {show(refill)} must be true or "
                         "false")
    pos = np.array(_position(coords, f"{where}: {fw}.geometry.coordinates"), dtype=float)
    return _Yard(k, name, pos, tuple(ms), refill)

def _ring_too_long(where: str, n: int) -> EdvrpError:
    return EdvrpError(f"{where}: {n} positions, more than {MAX_RING_VERTICES} in one ring or road (simplify "
                      "it in the GIS first, e.g. to 0.05 m)")


def _count_positions(f: Any, fw: str) -> tuple[int, str | None, int]:
    """(positions of a feature's rings and lines, the first one over :data:`MAX_RING_VERTICES`, its size).

    Counted before any position is read; anything malformed counts 0 here
    and is refused by the parse.
    """
    try:
        geom = f["geometry"]
        gt, coords = geom["type"], geom["coordinates"]
        base = f"{fw}.geometry.coordinates"
        if gt == "Polygon":
            parts = [(f"{base}[{i}]", r) for i, r in enumerate(coords)]
        elif gt == "MultiPolygon":
            parts = [(f"{base}[{j}][{i}]", r) for j, poly in enumerate(coords) for i, r in enumerate(poly)]
        elif gt == "LineString":
            parts = [(base, coords)]
        elif gt == "MultiLineString":
            parts = [(f"{base}[{j}]", r) for j, r in enumerate(coords)]
        else:
            return 0, None, 0
    except (TypeError, KeyError, IndexError):
        return 0, None, 0
    total, long, size = 0, None, 0
    for path, r in parts:
        if isinstance(r, list):
            n = len(r) - (len(r) > 1 and r[0] == r[-1])
            total += n
            if n > MAX_RING_VERTICES and long is None:
                long, size = path, n
    return total, long, size


def _features(data: Any, where: str) -> _Parsed:
    if not isinstance(data, dict):
        raise EdvrpError(f"{where}: expected a GeoJSON object at the top level")
    kind = data.get("type")
    if kind == "Feature":
        feats = [data]
    elif kind == "FeatureCollection":
        feats = data.get("features")
        if not isinstance(feats, list):
            raise EdvrpError(f"{where}: FeatureCollection 'features' must be a list")
    else:
        raise EdvrpError(f"{where}: type {show(kind)} is not 'FeatureCollection' or 'Feature'")
    out = _Parsed([], None, [], [])
    total = 0
    for k, f in enumerate(feats):
        fw = f"features[{k}]"
        n, long, size = _count_positions(f, fw)
        if long is not None:
            raise _ring_too_long(f"{where}: {long}", size)
        total += n
        if total > MAX_FILE_VERTICES:
            raise EdvrpError(f"{where}: {fw}: the file has more than {MAX_FILE_VERTICES} positions in its rings "
                             "and roads up to this feature (simplify them in the GIS first, e.g. to 0.05 m)")
        if not isinstance(f, dict) or f.get("type") != "Feature":
            raise EdvrpError(f"{where}: {fw}: not a GeoJSON Feature object")
        props = f.get("properties") or {}
        if not isinstance(props, dict):
            raise EdvrpError(f"{where}: {fw}: 'properties' must be an object or null")
        role = props.get("role")
        if role is not None and role not in ROLES:
            raise EdvrpError(f"{where}: {fw}: property 'role' = {show(role)} is not one of {', '.join(ROLES)}")
        if role == "derived":
            continue
        geom = f.get("geometry")
        if not isinstance(geom, dict) or "type" not in geom:
            raise EdvrpError(f"{where}: {fw}: has no geometry")
        gt, coords = geom["type"], geom.get("coordinates")
        name = props.get("name")
        name = None if name is None else name if isinstance(name, str) else show(name)
        if gt in ("Polygon", "MultiPolygon"):
            if role not in (None, "field"):
                raise EdvrpError(f"{where}: {fw}: a {gt} is a field; 'role' = {show(role)} needs another geometry")
            polys = [coords] if gt == "Polygon" else coords
            if not isinstance(polys, list) or not polys:
                raise EdvrpError(f"{where}: {fw}.geometry.coordinates: must be a non-empty list")
            angle = _angle_deg(props, f"{where}: {fw}" + (f" (field {show(name)})" if name else ""))
            rate = _rate(props, f"{where}: {fw}" + (f" (field {show(name)})" if name else ""))
            for j, poly in enumerate(polys):
                pw = f"{fw}.geometry.coordinates" + (f"[{j}]" if gt == "MultiPolygon" else "")
                if not isinstance(poly, list) or not poly:
                    raise EdvrpError(f"{where}: {pw}: a polygon is a non-empty list of rings")
                rings = [_ring(r, f"{where}: {pw}[{i}]") for i, r in enumerate(poly)]
                out.fields.append(_Field(k, j if gt == "MultiPolygon" else None, name, rings, angle, rate))
        elif gt == "Point" and role == "yard":
            out.yards.append(_yard(k, props, coords, where, out.yards))
        elif gt == "Point":
            if role != "depot":
                raise EdvrpError(f"{where}: {fw}: a Point must have \"role\": \"depot\" or \"yard\" "
                                 f"(got role {show(role)})")
            if out.depot is not None:
                raise EdvrpError(f"{where}: {fw}: a second depot (the first is features[{out.depot[0]}])")
            out.depot = (k, np.array(_position(coords, f"{where}: {fw}.geometry.coordinates"), dtype=float))
        elif gt in ("LineString", "MultiLineString"):
            if role != "road":
                raise EdvrpError(f"{where}: {fw}: a {gt} must have \"role\": \"road\" (got role {show(role)})")
            parts = [coords] if gt == "LineString" else coords
            if not isinstance(parts, list):
                raise EdvrpError(f"{where}: {fw}.geometry.coordinates: must be a list")
            for j, part in enumerate(parts):
                pw = f"{fw}.geometry.coordinates" + (f"[{j}]" if gt == "MultiLineString" else "")
                pts = _positions(part, f"{where}: {pw}", 2)
                if LineString(pts).length <= 0:
                    raise EdvrpError(f"{where}: {pw}: a road needs two distinct positions")
                out.roads.append((k, pts))
        else:
            raise EdvrpError(f"{where}: {fw}: geometry type {show(gt)} is not Polygon, MultiPolygon, Point "
                             "or LineString")
    return out


# -- coordinates ----------------------------------------------------------------
def _all_points(p: _Parsed) -> np.ndarray:
    chunks = [r for f in p.fields for r in f.rings] + [r for _, r in p.roads]
    if p.depot is not None:
        chunks.append(p.depot[1][None, :])
    chunks += [y.point[None, :] for y in p.yards]
    return np.concatenate(chunks)


def _labelled_points(p: _Parsed) -> list[tuple[str, np.ndarray]]:
    items = [(f.label, r) for f in p.fields for r in f.rings] + [(f"features[{k}]", r) for k, r in p.roads]
    if p.depot is not None:
        items.append((f"features[{p.depot[0]}] (depot)", p.depot[1][None, :]))
    items += [(f"features[{y.feature}] (yard {show(y.name)})", y.point[None, :]) for y in p.yards]
    return items


def _check_lonlat(p: _Parsed, where: str) -> None:
    for label, pts in _labelled_points(p):
        bad = (np.abs(pts[:, 0]) > 180) | (np.abs(pts[:, 1]) > 90)
        if bad.any():
            q = pts[np.flatnonzero(bad)[0]]
            raise EdvrpError(f"{where}: {label}: ({q[0]:g}, {q[1]:g}) is not a lon/lat position "
                             "(metric coordinates? pass --metric or --crs EPSG:code)")


def _check_utm(p: _Parsed, where: str) -> None:
    """Lon/lat input must lie where UTM is defined (the message names the feature, not only the point)."""
    lo, hi = UTM_LAT
    for label, pts in _labelled_points(p):
        bad = (pts[:, 1] < lo) | (pts[:, 1] > hi)
        if bad.any():
            q = pts[np.flatnonzero(bad)[0]]
            raise EdvrpError(f"{where}: {label}: ({q[0]:g}, {q[1]:g}) is outside the UTM range "
                             f"(lon -180..180, lat {lo:g}..{hi:g})")


def _check_metric(p: _Parsed, where: str) -> None:
    """Local metric input becomes the farm's coordinates as it is: |x|, |y| <= COORD_MAX."""
    for label, pts in _labelled_points(p):
        bad = (np.abs(pts) > COORD_MAX).any(axis=1)
        if bad.any():
            q = pts[np.flatnonzero(bad)[0]]
            raise EdvrpError(f"{where}: {label}: ({q[0]:g}, {q[1]:g}) is more than {COORD_MAX:g} m from the "
                             "origin (local metric coordinates; a projected CRS? pass --crs EPSG:code)")


def _frame(p: _Parsed, data: dict, where: str, metric: bool, crs: str | int | None):
    """(function input (K,2) -> farm xy (K,2), FarmCRS or None, input is lon/lat)."""
    code = crs if crs is not None else _legacy_crs(data, where)
    if metric and code is None:
        _check_metric(p, where)
        return (lambda pts: np.asarray(pts, dtype=float)), None, False
    if code is None:
        epsg, geographic = 4326, True
    else:
        epsg, geographic = projected_epsg(code, "--crs" if crs is not None else f"{where}: crs")
        if metric and geographic:
            raise EdvrpError(f"{where}: --metric contradicts the lon/lat CRS {show(code)}")
    pts = _all_points(p)
    if geographic:
        _check_lonlat(p, where)
        _check_utm(p, where)
        centre = shapely.MultiPoint([tuple(q) for q in np.concatenate([f.rings[0] for f in p.fields])]).centroid
        farm_crs = FarmCRS(utm_epsg(centre.x, centre.y))
        farm_crs = FarmCRS(farm_crs.epsg, local_offset(farm_crs.forward(pts)))
        return farm_crs.forward, farm_crs, True
    farm_crs = FarmCRS(epsg, local_offset(pts))
    off = np.array(farm_crs.offset)
    return (lambda q: np.asarray(q, dtype=float) - off), farm_crs, False


# -- checks on the projected farm -----------------------------------------------
def _join_roads(roads: list[np.ndarray], network: list) -> list[np.ndarray]:
    """Extend each road end lying within ROAD_SNAP of a boundary or another road onto it."""
    out = []
    for i, r in enumerate(roads):
        others = [g for g in network] + [LineString(q) for k, q in enumerate(roads) if k != i]
        target = shapely.union_all(others) if others else None
        pts = [tuple(q) for q in r]
        for end in (0, -1):
            if target is None:
                break
            e = Point(pts[end])
            gap = e.distance(target)
            if _ON < gap <= ROAD_SNAP:
                q = nearest_points(target, e)[0]
                if end == 0:
                    pts.insert(0, (q.x, q.y))
                else:
                    pts.append((q.x, q.y))
        out.append(np.array(pts))
    return out


def _components(items: list) -> np.ndarray:
    """Labels of the connected groups of geometries that touch (within _ON)."""
    n = len(items)
    parent = list(range(n))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a in range(n):
        for b in range(a + 1, n):
            if items[a].distance(items[b]) <= _ON:
                parent[find(a)] = find(b)
    return np.array([find(a) for a in range(n)])


def _field_polygon(f: _Field, to_xy, where: str) -> Polygon:
    raw = Polygon(f.rings[0], f.rings[1:])
    if not raw.is_valid:
        raise EdvrpError(f"{where}: {f.label}: not a valid polygon ({shapely.is_valid_reason(raw)})")
    poly = Polygon(to_xy(f.rings[0]), [to_xy(r) for r in f.rings[1:]])
    if not poly.is_valid or poly.area <= 0:
        raise EdvrpError(f"{where}: {f.label}: not a valid polygon after projection "
                         f"({shapely.is_valid_reason(poly)})")
    return poly


def _several(labels: list[str], what: str) -> str:
    """``features[1], features[4] (fields)``, the first four named."""
    return ", ".join(labels[:4]) + (", ..." if len(labels) > 4 else "") + f" ({what})"


def _machines(machines: int | None, fleet: str | None, seed: int) -> tuple[Machine, ...]:
    if machines is not None and fleet is not None:
        raise EdvrpError("--machines and --fleet: give one of them")
    if machines is not None:
        if isinstance(machines, bool) or int(machines) < 1:
            raise EdvrpError(f"machines: {machines} must be at least 1")
        return random_machines(np.random.default_rng(seed), int(machines))
    return named_fleet(fleet or "paper4")


def parse_geojson(data: Any, swath_width: float, headland: float | None = None, *,
                  machines: int | None = None, fleet: str | None = None, seed: int = 0,
                  metric: bool = False, crs: str | int | None = None, pieces: str = "all",
                  max_depot_gap: float | None = None, name: str = "farm",
                  where: str = "geojson", capacity: float | None = None, refill_s: float | None = None,
                  rate: float | None = None, turning_radius: float | None = None,
                  reverse: bool | None = None) -> Instance:
    """A farm instance from parsed GeoJSON (see the module docstring).

    Parameters
    ----------
    swath_width : w (m).
    headland : h (m); default ``2 w``.
    machines, fleet, seed : ``machines`` random machines drawn with ``seed`` as
        the generator draws them, or the named ``fleet`` (default ``paper4``).
    metric, crs : coordinates already in metres (local frame), or in the
        projected CRS ``crs``; default WGS84 lon/lat.
    pieces : ``"all"`` works every piece of a line cut by a hole or a concave
        edge; ``"longest"`` only the longest (the generator's setting).
    max_depot_gap : longest straight connector (m) from the depot to the
        nearest field boundary or road; None for :data:`MAX_DEPOT_GAP`.
    capacity, refill_s : every machine's tank or hopper (in the rates' unit)
        and seconds per refill stop; None keeps the fleet's own.
    rate : the application rate per hectare of the fields without a ``rate``
        property.
    turning_radius, reverse : every machine's minimum turning radius (m, >= 0, at most the
        headland width) and whether it may reverse; None keeps the fleet's own (see
        :mod:`instances.geometry.turns`: machines with a radius drive their own distances).

    Returns
    -------
    Instance
        With ``meta["crs"]`` (``{"epsg", "name", "offset"}``, absent for a
        local metric frame) and ``meta["source"]`` (the feature of each field,
        the depot and the roads).
    """
    at = ["the farm"]  # what is being built: a GEOS failure names it
    try:
        return _parse(data, swath_width, headland, machines, fleet, seed, metric, crs, pieces, max_depot_gap,
                      name, where, at, _Loads(capacity, refill_s, rate, turning_radius, reverse))
    except (ShapelyError, MemoryError) as exc:  # GEOS's own errors (bad_alloc, topology ...)
        why = (str(exc).splitlines() or [type(exc).__name__])[0][:120]
        raise EdvrpError(f"{where}: {at[0]}: the geometry cannot be built ({why})") from None


@dataclass(frozen=True)
class _Loads:
    """The capacity arguments of :func:`parse_geojson`."""

    capacity: float | None
    refill_s: float | None
    rate: float | None
    turning_radius: float | None = None
    reverse: bool | None = None


def _parse(data: Any, swath_width: float, headland: float | None, machines: int | None, fleet: str | None,
           seed: int, metric: bool, crs: str | int | None, pieces: str, max_depot_gap: float | None,
           name: str, where: str, at: list[str], loads: _Loads) -> Instance:
    """The body of :func:`parse_geojson`; ``at[0]`` says which feature is being built."""
    w, h = swath_and_headland(swath_width, headland, ("--swath-width", "--headland"))
    default_rate = None if loads.rate is None else number(loads.rate, "--rate", lo=0.0, hi=DEMAND_MAX,
                                                          unit="per ha")
    if max_depot_gap is None:
        max_depot_gap = MAX_DEPOT_GAP
    max_depot_gap = number(max_depot_gap, "--depot-gap", lo=0.0, hi=LENGTH_MAX, unit="m")
    fl = _machines(machines, fleet, seed)
    if loads.capacity is not None or loads.refill_s is not None:
        try:
            fl = tuple(m.replace(**({} if loads.capacity is None else {"capacity": loads.capacity}),
                                 **({} if loads.refill_s is None else {"refill_s": loads.refill_s})) for m in fl)
        except EdvrpError as exc:
            raise EdvrpError(f"--capacity/--refill-s: {exc}") from None
    if loads.turning_radius is not None or loads.reverse is not None:
        turn: dict[str, Any] = {}
        if loads.turning_radius is not None:
            turn["turning_radius"] = number(loads.turning_radius, "--turning-radius", lo=0.0, hi=LENGTH_MAX,
                                            unit="m")
        if loads.reverse is not None:
            turn["reverse"] = loads.reverse
        try:
            fl = tuple(m.replace(**turn) for m in fl)
        except EdvrpError as exc:
            raise EdvrpError(f"--turning-radius/--reverse: {exc}") from None
    p = _features(data, where)
    if not p.fields:
        raise EdvrpError(f"{where}: no field: the file has no Polygon or MultiPolygon feature")
    if p.depot is None:
        raise EdvrpError(f"{where}: no depot: add a Point feature with \"role\": \"depot\"")
    to_xy, farm_crs, lonlat = _frame(p, data, where, metric, crs)

    polys = []
    for f in p.fields:
        at[0] = f.label
        polys.append(_field_polygon(f, to_xy, where))
    for f, poly in zip(p.fields, polys):
        if max(map(abs, poly.bounds)) > COORD_MAX:
            raise EdvrpError(f"{where}: {f.label}: reaches more than {COORD_MAX:g} m from the farm's "
                             "origin (the farm is too large)")
    for a in range(len(polys)):
        for b in range(a + 1, len(polys)):
            at[0] = f"{p.fields[a].label} and {p.fields[b].label}"
            ov = polys[a].intersection(polys[b]).area
            if ov > OVERLAP_TOL:
                raise EdvrpError(f"{where}: {p.fields[a].label} and {p.fields[b].label} overlap "
                                 f"({ov:.1f} m^2): fields may share edges but not area")
    areas = []
    for f, poly in zip(p.fields, polys):
        at[0] = f.label
        area = working_area(poly, h)
        if area.is_empty:
            # the widest inscribed circle (pole of inaccessibility) must be wider than 2 h
            across = 2.0 * poly.boundary.distance(polylabel(poly, tolerance=0.01))
            raise EdvrpError(f"{where}: {f.label}: too small for one swath: nothing is left inside a "
                             f"{h:g} m headland (the field is at most {across:.1f} m wide; it needs "
                             f"more than 2 h = {2 * h:g} m)")
        if area.area < poly.buffer(-h, join_style="mitre").area - 1e-6:
            log.warning("%s: the working area falls apart inside the headland; only its largest piece "
                        "is worked", f.label)
        areas.append(area)

    angles: list[float | None] = []
    for f, poly in zip(p.fields, polys):
        if f.angle_deg is None:
            angles.append(None)
        elif lonlat:
            c = poly.centroid
            angles.append(farm_crs.grid_angle(f.angle_deg, (c.x, c.y)))
        else:
            angles.append(math.radians(f.angle_deg))

    at[0] = _several([f"features[{k}]" for k, _ in p.roads], "roads") if p.roads else "the fields"
    rings = [LineString(poly.exterior.coords) for poly in polys]
    holes = [[LineString(r.coords) for r in poly.interiors] for poly in polys]
    roads = _join_roads([to_xy(r) for _, r in p.roads], rings + [g for hs in holes for g in hs])
    road_lines = [LineString(r) for r in roads]
    for (k, _), g in zip(p.roads, road_lines):
        if max(map(abs, g.bounds)) > COORD_MAX:
            raise EdvrpError(f"{where}: features[{k}] (road): reaches more than {COORD_MAX:g} m from the "
                             "farm's origin (the farm is too large)")

    # connectivity: fields touch each other or a road; the depot's nearest boundary or road must reach all
    items = [shapely.union_all([rings[k], *holes[k]]) for k in range(len(polys))] + road_lines
    label = _components(items)
    dk, dpos = p.depot
    dxy = to_xy(dpos[None, :])[0]
    yard_xy = [to_xy(y.point[None, :])[0] for y in p.yards]
    homes = set()
    for xy, pname in [(dxy, f"features[{dk}] (depot)")] + [
            (q, f"features[{y.feature}] (yard {show(y.name)})") for q, y in zip(yard_xy, p.yards)]:
        pt = Point(xy)
        for f, area in zip(p.fields, areas):
            if area.buffer(-_ON).contains(pt):
                raise EdvrpError(f"{where}: {pname}: lies inside the worked area of {f.label}; put it on a "
                                 "field edge, in the headland, on a road or outside the fields")
        gaps = np.array([g.distance(pt) for g in items])
        near = int(np.argmin(gaps))
        if gaps[near] > max_depot_gap:
            raise EdvrpError(f"{where}: {pname}: {gaps[near]:.0f} m from the nearest field boundary or road "
                             f"(at most {max_depot_gap:g} m): draw a road LineString (\"role\": \"road\") to it")
        homes.add(label[near])
        if len(homes) > 1:
            raise EdvrpError(f"{where}: {pname}: not reachable from features[{dk}] (depot): its nearest field "
                             "boundary or road shares nothing with the depot's")
    dname = f"features[{dk}] (depot)"
    near = int(np.argmin([g.distance(Point(dxy)) for g in items]))
    home = label[near]
    for k, f in enumerate(p.fields):
        if label[k] != home:
            via = (f"road features[{p.roads[near - len(polys)][0]}]" if near >= len(polys)
                   else p.fields[near].label)
            raise EdvrpError(f"{where}: {f.label}: not reachable from {dname} (nearest: {via}): it shares "
                             "no boundary with the depot's fields and no road joins them")
    names = {m.name: k for k, m in enumerate(fl)}
    parked: dict[str, _Yard] = {}
    for y in p.yards:
        for m in y.machines:
            if m not in names:
                raise EdvrpError(f"{where}: features[{y.feature}] (yard {show(y.name)}): property 'machines': "
                                 f"{show(m)} is not a machine of the fleet ({', '.join(names)})")
            if m in parked:
                raise EdvrpError(f"{where}: features[{y.feature}] (yard {show(y.name)}): machine {show(m)} is "
                                 f"also parked at features[{parked[m].feature}]")
            parked[m] = y

    at[0] = _several([f"features[{k}]" for k in sorted({f.feature for f in p.fields})], "fields")
    try:
        rates = [f.rate if f.rate is not None else default_rate for f in p.fields]
        farm = build_farm(polys, w, h, tuple(dxy), road_lines, angles, pieces,
                          yards=[(y.name, tuple(q)) for y, q in zip(p.yards, yard_xy)],
                          rates=rates if any(r is not None for r in rates) else (),
                          yard_refill=[y.refill for y in p.yards])
    except EdvrpError as exc:
        msg = re.sub(r"fields\[(\d+)\]", lambda m: p.fields[int(m.group(1))].label, str(exc))
        raise EdvrpError(f"{where}: {msg}") from None
    counts = np.bincount([ln.field for ln in farm.lines], minlength=len(polys))
    for f, c in zip(p.fields, counts):
        if c == 0:
            raise EdvrpError(f"{where}: {f.label}: too small for one swath (no working line fits)")

    source = {
        "format": "geojson",
        "file": where,
        "fields": [{"feature": f.feature, "part": f.part, "name": f.name,
                    "swath_angle_deg": f.angle_deg} for f in p.fields],
        "depot": dk,
        "roads": [k for k, _ in p.roads],
    }
    if p.yards:
        source["yards"] = [y.feature for y in p.yards]
        L = farm.n_lines
        node = {y.name: L + 1 + i for i, y in enumerate(p.yards)}
        fl = tuple(m.replace(start=node[parked[m.name].name], end=node[parked[m.name].name])
                   if m.name in parked else m for m in fl)
    _check_fits(farm, fl, p, where)
    check_headland(farm, fl, f"{where}: machines", lambda k: p.fields[k].label)
    meta: dict[str, Any] = {"source": source}
    if farm_crs is not None:
        meta["crs"] = farm_crs.to_dict()
    log.info("%s: %d fields, %d lines, %d roads, %d yards%s", where, len(polys), farm.n_lines, len(roads),
             len(p.yards),
             f", {farm_crs.name}" if farm_crs else ", local metric frame")
    return farm.to_instance(fl, str(name), meta)


def _check_fits(farm: Any, fl: Sequence[Machine], p: _Parsed, where: str) -> None:
    """Every line fits the largest capacity; the error names the field's feature and its rate."""
    q = farm.line_demand()
    caps = [m.capacity for m in fl if m.capacity is not None]
    if q is None or not caps:
        return
    for ln in farm.lines:
        if q[ln.id] > max(caps):
            f = p.fields[ln.field]
            own = "property 'rate'" if f.rate is not None else "--rate"
            raise EdvrpError(f"{where}: {f.label}: {own} = {show(farm.field_rate(ln.field))}: its line {ln.id} "
                             f"({ln.length:.1f} m x {farm.swath_width:g} m) needs {q[ln.id]:g}, more than the "
                             f"largest machine capacity {max(caps):g}; no machine can work it in one load")


def read_geojson(path: str | os.PathLike, swath_width: float, headland: float | None = None,
                 **kw: Any) -> Instance:
    """:func:`parse_geojson` of a file; the instance is named after the file (or its ``name`` member)."""
    from instances.formats.io import read_json

    data = read_json(path, kind="geojson")
    name = data.get("name") if isinstance(data, dict) and isinstance(data.get("name"), str) else Path(path).stem
    return parse_geojson(data, swath_width, headland, name=name, where=Path(path).name, **kw)


__all__: Sequence[str] = ("parse_geojson", "read_geojson", "ROAD_SNAP", "MAX_DEPOT_GAP", "MAX_RING_VERTICES",
                          "MAX_FILE_VERTICES")
