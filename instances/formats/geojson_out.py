"""A farm and a plan as GeoJSON, to open in QGIS or any GIS.

Features (``properties.kind`` says which; ``properties.role`` is ``field``,
``road``, ``depot`` or ``yard`` for the defining features, which
:mod:`instances.formats.geojson_in` reads back, and ``derived`` for the rest):

* ``field`` Polygon (holes = obstacles): ``field``, ``name``, ``lines``,
  ``work_m`` (total line length), ``area_m2``, ``swath_angle_deg``;
* ``road`` LineString (the farm's extra roads), the ``depot`` Point and one
  ``yard`` Point per yard (``name``; ``machines``: those that start and end
  there);
* ``headland`` Polygon (field minus working area), ``headland_m``;
* ``line`` LineString from entrance 0 to entrance 1: ``line``, ``field``,
  ``rank``, ``length_m``; ``entrance`` Points: ``line``, ``entrance`` (0/1);
* ``passable`` MultiLineString, one per edge kind of the passable graph
  (``edge_kind``: road, connector, headland, depot);
* with a plan, per machine: ``leg`` LineStrings in driving order (``order`` 1, 2,
  ...; ``leg`` ``idle`` along the shortest passable path, or ``work`` along the
  line) with ``idle_m``, ``work_m``, ``time_s``, ``fuel_l`` of that leg, and one
  ``route`` LineString (the whole tour) with the machine's totals from
  :func:`instances.evaluate.evaluate`. Leg values use the same formulas
  (``t = s / v_v + w / v_w``, ``c = (s / v_v) c_v + (w / v_w) c_w``) and sum to
  the route's (its ``time_s`` adds the machine's ``ready_s``). A machine's legs
  start at its start (the depot or its yard) and end at its end;
* with a plan that has refill stops, per stop the idle leg to the site
  (``to_site``), a ``refill`` Point at the site (``stop`` 1, 2, .., ``site``,
  ``site_name``, ``after_line``, ``after_lines``, ``load_before``,
  ``load_after``, ``capacity``, ``time_s`` = the stop time tau_k, ``fuel_l`` 0)
  and the idle leg on (``from_site``); with the stops the legs' and stops'
  values sum to the route's, whose ``stops`` counts them. A field with an
  application rate has ``rate`` and a yard that is a refill site
  ``"refill": true``, which the importer reads back.

The collection's foreign member ``edvrp`` carries the instance name, swath and
headland widths, the CRS, and with a plan its method, objective and values.

Coordinates are WGS84 lon/lat when the farm records its CRS (an imported
GeoJSON farm; ``swath_angle_deg`` then from true east), else the farm's own
metres. ``lonlat=False`` writes metres: in the recorded projected CRS (with
a legacy ``crs`` member naming it) or the farm's frame.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any

import numpy as np
from shapely.geometry import Polygon

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.geometry.crs import FarmCRS
from instances.instance import Instance
from instances.solution import Solution


class _Coords:
    """Farm xy -> output positions (lon/lat, projected metres, or the farm frame)."""

    def __init__(self, instance: Instance, lonlat: bool | None):
        raw = instance.meta.get("crs")
        self.crs = FarmCRS.from_dict(raw, f"instance {instance.name!r}: crs") if raw is not None else None
        if lonlat and self.crs is None:
            raise EdvrpError(f"instance {instance.name!r}: has no recorded CRS (not imported from lon/lat); "
                             "it can only be written in metres")
        self.lonlat = self.crs is not None if lonlat is None else bool(lonlat)

    def __call__(self, xy: Any) -> list[list[float]]:
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        if self.lonlat:
            p = self.crs.inverse(p)
        elif self.crs is not None:
            p = p + np.asarray(self.crs.offset)
        return p.tolist()

    def angle_deg(self, grid_angle: float, at_xy: tuple[float, float]) -> float:
        if self.lonlat:
            return self.crs.true_angle_deg(grid_angle, at_xy)
        return (math.degrees(grid_angle) + 180.0) % 360.0 - 180.0


def _feature(geom_type: str, coords: Any, **props: Any) -> dict[str, Any]:
    return {"type": "Feature", "properties": props, "geometry": {"type": geom_type, "coordinates": coords}}


def _polygon(c: _Coords, poly: Polygon) -> list:
    return [c(poly.exterior.coords)] + [c(r.coords) for r in poly.interiors]


def _line(c: _Coords, xy: np.ndarray) -> list:
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(xy) == 1:  # a zero-length leg: a LineString needs two positions
        xy = np.vstack([xy, xy])
    return c(xy)


def farm_features(instance: Instance, c: _Coords) -> list[dict[str, Any]]:
    """Fields, roads, depot, headlands, lines, entrances and the passable graph."""
    farm = instance.farm
    names = [f.get("name") for f in instance.meta.get("source", {}).get("fields", [])]
    names += [None] * (farm.n_fields - len(names))
    lf = instance.line_field
    out = []
    for k, poly in enumerate(farm.fields):
        cen = poly.centroid
        rate = {} if farm.field_rate(k) is None else {"rate": farm.field_rate(k)}  # read back by the importer
        out.append(_feature("Polygon", _polygon(c, poly), role="field", kind="field", field=k, name=names[k],
                            lines=int((lf == k).sum()), work_m=float(instance.line_length[lf == k].sum()),
                            area_m2=float(poly.area),
                            swath_angle_deg=c.angle_deg(farm.angles[k], (cen.x, cen.y)), **rate))
    for r, road in enumerate(farm.roads):
        out.append(_feature("LineString", _line(c, road.coords), role="road", kind="road", road=r,
                            length_m=float(road.length)))
    out.append(_feature("Point", c([farm.depot])[0], role="depot", kind="depot"))
    L = instance.n_lines
    for y, (name, xy) in enumerate(zip(farm.yard_names, farm.yard_points)):
        here = [m.name for m in instance.machines if m.start == m.end == L + 1 + y]
        refill = {"refill": True} if L + 1 + y in farm.refill_yards() else {}
        out.append(_feature("Point", c([xy])[0], role="yard", kind="yard", name=name, machines=here, **refill))
    for k, (poly, area) in enumerate(zip(farm.fields, farm.working_areas)):
        head = poly.difference(area) if not area.is_empty else poly
        for g in getattr(head, "geoms", [head]):
            if isinstance(g, Polygon) and not g.is_empty:
                out.append(_feature("Polygon", _polygon(c, g), role="derived", kind="headland", field=k,
                                    headland_m=farm.headland))
    for ln in farm.lines:
        out.append(_feature("LineString", c(ln.entrances), role="derived", kind="line", line=ln.id,
                            field=ln.field, rank=ln.rank, length_m=ln.length))
    for ln in farm.lines:
        for a in (0, 1):
            out.append(_feature("Point", c([ln.entrances[a]])[0], role="derived", kind="entrance",
                                line=ln.id, entrance=a))
    by_kind: dict[str, list] = {}
    for p, q, kind in farm.edges_xy():
        by_kind.setdefault(kind, []).append(c([p, q]))
    for kind in sorted(by_kind):
        out.append(_feature("MultiLineString", by_kind[kind], role="derived", kind="passable", edge_kind=kind,
                            edges=len(by_kind[kind])))
    return out


def plan_features(instance: Instance, solution: Solution, c: _Coords) -> list[dict[str, Any]]:
    """Per machine its legs in driving order, its refill stops and its whole route (values from the evaluator).

    A refill stop is an idle leg to the site (``to_site``), a ``refill`` Point at the site and an idle
    leg on from it (``from_site``); the Point has the machine, the stop's number ``stop`` (1, 2, ..)
    and its ``order`` among the machine's features, the ``site`` node and ``site_name``, the line
    it comes after (``after_line``, null before the first; ``after_lines`` of the route), the
    capacity used before and after it (``load_before``, ``load_after`` = 0, in the demand's unit),
    the ``capacity`` and its ``time_s`` (the stop time tau_k; it burns no fuel).

    Idle legs are drawn as the machine drives them: for a machine with a ``turning_radius`` its headland
    turns are their curves (sampled at most r/20 apart) and its road routes run out along the connector
    and in along the next (:meth:`instances.geometry.farm.Farm.transition_xy`); ``idle_m`` is the
    machine's own distance (its turn profile's d)."""
    farm = instance.farm
    ev = evaluate(instance, solution)
    out = []
    for k, route in enumerate(solution.routes):
        m = instance.machines[k]
        if not route:
            continue
        d = instance.machine_distance(k)  # the machine's own distances (its turn profile)
        turn = (float(m.turning_radius), bool(m.reverse))
        home, back = m.start, m.end
        tour: list[np.ndarray] = []
        order = 0

        def leg(kind: str, xy: np.ndarray, metres: float, **extra: Any) -> None:
            nonlocal order
            order += 1
            idle = metres if kind == "idle" else 0.0
            work = metres if kind == "work" else 0.0
            t = idle / m.idle_speed + work / m.work_speed
            fuel = idle / m.idle_speed * m.idle_fuel + work / m.work_speed * m.work_fuel
            out.append(_feature("LineString", _line(c, xy), role="derived", kind="leg", machine=m.name,
                                machine_index=k, order=order, leg=kind, idle_m=idle, work_m=work,
                                time_s=t, fuel_l=fuel, **extra))
            tour.append(np.asarray(xy, dtype=float).reshape(-1, 2))

        via = dict(solution.stops(k))
        load = float(instance.start_load[k])
        n_stop = 0
        prev, prev_exit = home, 0
        for step, (p, e) in enumerate(route, start=1):
            site = via.get(step - 1)
            if site is not None:  # to the site, the stop, and on from it
                leg("idle", farm.transition_xy(prev, prev_exit, site, 0, *turn), float(d[prev, site, prev_exit, 0]),
                    from_line=prev, from_entrance=prev_exit, to_line=site, to_entrance=0, to_site=site)
                order += 1
                n_stop += 1
                out.append(_feature("Point", c([farm.entrance_xy(site, 0)])[0], role="derived", kind="refill",
                                    machine=m.name, machine_index=k, order=order, stop=n_stop, site=site,
                                    site_name=farm.node_name(site), after_line=route[step - 2][0] if step > 1
                                    else None, after_lines=step - 1, load_before=load, load_after=0.0,
                                    capacity=float(instance.capacity[k]), time_s=float(instance.refill_time[k]),
                                    fuel_l=0.0))
                load = 0.0
                prev, prev_exit = site, 0
            leg("idle", farm.transition_xy(prev, prev_exit, p, e, *turn), float(d[prev, p, prev_exit, e]),
                from_line=prev, from_entrance=prev_exit, to_line=p, to_entrance=e,
                **({"from_site": prev} if site is not None else {}))
            load += float(instance.demand[p])
            leg("work", np.array([farm.entrance_xy(p, e), farm.entrance_xy(p, 1 - e)]),
                float(instance.line_length[p]), line=p, entrance=e, step=step)
            prev, prev_exit = p, 1 - e
        leg("idle", farm.transition_xy(prev, prev_exit, back, 0, *turn), float(d[prev, back, prev_exit, 0]),
            from_line=prev, from_entrance=prev_exit, to_line=back, to_entrance=0)
        xy = np.vstack(tour)
        keep = np.concatenate([[True], np.any(np.abs(np.diff(xy, axis=0)) > 0, axis=1)])
        out.append(_feature("LineString", _line(c, xy[keep]), role="derived", kind="route", machine=m.name,
                            machine_index=k, lines=len(route), idle_m=float(ev.idle[k]),
                            work_m=float(ev.work[k]), time_s=float(ev.time[k]), fuel_l=float(ev.fuel[k]),
                            ready_s=float(m.ready_s), **({"stops": n_stop} if solution.refills else {})))
    return out


def to_geojson(instance: Instance, solution: Solution | None = None,
               lonlat: bool | None = None) -> dict[str, Any]:
    """The GeoJSON FeatureCollection of a farm instance and optionally a plan (see the module docstring)."""
    if instance.farm is None:
        raise EdvrpError(f"instance {instance.name!r}: GeoJSON needs a farm (edvrp-instance/1); "
                         "a distance matrix has no geometry")
    c = _Coords(instance, lonlat)
    feats = farm_features(instance, c)
    info: dict[str, Any] = {"instance": instance.name, "swath_width": instance.farm.swath_width,
                            "headland": instance.farm.headland,
                            "coordinates": "lon/lat (WGS84)" if c.lonlat else "metres",
                            "crs": c.crs.to_dict() if c.crs is not None else None}
    if solution is not None:
        feats += plan_features(instance, solution, c)
        info.update(method=solution.method, objective=solution.objective,
                    values=evaluate(instance, solution).values)
    fc: dict[str, Any] = {"type": "FeatureCollection", "name": instance.name}
    if not c.lonlat and c.crs is not None:  # pre-RFC 7946 member, read by QGIS and our reader
        fc["crs"] = {"type": "name", "properties": {"name": f"urn:ogc:def:crs:EPSG::{c.crs.epsg}"}}
    fc["edvrp"] = info
    fc["features"] = feats
    return fc


def dumps(fc: dict[str, Any]) -> str:
    """GeoJSON text with one feature per line (diff- and grep-friendly)."""
    head = {k: v for k, v in fc.items() if k != "features"}
    lines = ["{"] + [f" {json.dumps(k)}: {json.dumps(v)}," for k, v in head.items()]
    feats = fc.get("features", [])
    lines.append(' "features": [')
    lines.append(",\n".join("  " + json.dumps(f) for f in feats))
    lines.append(" ]")
    lines.append("}")
    return "\n".join(lines) + "\n"


def write_geojson(instance: Instance, solution: Solution | None, path: str | os.PathLike,
                  lonlat: bool | None = None) -> dict[str, Any]:
    """Write :func:`to_geojson` atomically; returns the collection."""
    fc = to_geojson(instance, solution, lonlat)
    write_collection(fc, path)
    return fc


def write_collection(fc: dict[str, Any], path: str | os.PathLike) -> None:
    """Write a FeatureCollection atomically (:func:`instances.formats.outputs.write_text`)."""
    from instances.formats.outputs import write_text

    write_text(path, dumps(fc))
