r"""The interactive plan page: one self-contained HTML file (``edvrp view``).

The page (``view_template.html`` beside this module, plain JavaScript and SVG, no library, nothing
fetched: it works offline from a ``file://`` URL) shows

* the farm: fields, headlands, roads, working lines (``data-line``), entrances, the depot and the yards;
* each machine's route in its colour (one ``<g class="route" data-machine="k">`` per machine that works
  a line: idle legs dotted along their passable paths, lines solid, refill stops as diamonds);
* a marker per machine (``<g class="marker" data-machine="k" data-x data-y>``, farm coordinates) moved by
  the evaluator's timeline (:mod:`instances.plans.timeline`) with a time slider and a play button;
* hover/click details of every line, entrance, leg and bar (line, entrance, machine, start and end time);
* a legend with each machine's totals (idle metres, work metres, time, fuel, refill stops) and what it is
  doing at the slider's time;
* a Gantt chart below the map (one row per machine: idle, work, refill stops; the makespan marked).

A matrix-only instance (no farm geometry) gets the same page without the map: the legend, the slider and
the Gantt chart (there is nothing to place the lines by; the page says so).

For scripts and tests: ``window.edvrpSetTime(t)`` sets the time (seconds of the plan) and the query string
``?t=123`` sets it on load; ``document.body`` carries ``data-time`` (the current time),
``data-makespan`` and ``data-render-ms`` (``performance.now()`` at the end of the first render).
``?probe=t1,t2,..`` moves the slider to each time in turn (as a user would: its ``input`` event) and
writes the markers' positions and the machines' statuses at each to ``document.body``'s ``data-probe``
(JSON), so a headless browser's ``--dump-dom`` reads them (tests/instances/plotting/test_view_browser.py).

The plan's data are embedded as JSON: coordinates rounded to 1 cm and times to 1 ms, so the page's
positions are the timeline's to about 1 cm.
"""

from __future__ import annotations

import json
import math
import os
from importlib.resources import files
from typing import Any

from instances.errors import EdvrpError
from instances.formats.outputs import write_text
from instances.instance import Instance
from instances.plans.timeline import IDLE, REFILL, WORK, Timeline, replan_timeline, timeline
from instances.solution import Solution

#: Marks in the template replaced by the page's title and its data (JSON).
TITLE_MARK, DATA_MARK = "__EDVRP_TITLE__", "__EDVRP_DATA__"
#: One colour per machine (matplotlib's tab10, as :mod:`instances.plotting.render` draws them).
COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22",
           "#17becf")
_KIND = {IDLE: "i", WORK: "w", REFILL: "r"}


def _r(v: float, nd: int = 2) -> float:
    return round(float(v), nd)


def _xy(pts: Any) -> list[list[float]]:
    return [[_r(x), _r(y)] for x, y in pts]


def _polygon(poly) -> list[list[list[float]]]:
    """A shapely polygon as rings (exterior first, then holes)."""
    return [_xy(poly.exterior.coords)] + [_xy(r.coords) for r in poly.interiors]


def _farm_data(farm, instance: Instance) -> dict[str, Any]:
    fields = []
    for k, (f, area) in enumerate(zip(farm.fields, farm.working_areas)):
        c = f.representative_point()
        fields.append({"id": k, "rings": _polygon(f), "area": [] if area.is_empty else _polygon(area),
                       "label": [_r(c.x), _r(c.y)]})
    edges = [[_r(p[0]), _r(p[1]), _r(q[0]), _r(q[1]), kind == "road"] for p, q, kind in farm.edges_xy()]
    lines = [{"id": ln.id, "orig": instance.original_line(ln.id), "field": ln.field, "length": _r(ln.length),
              "e": _xy(ln.entrances)} for ln in farm.lines]
    sites = set(instance.sites) if instance.refill_sites is not None else set()
    yards = [{"node": farm.n_lines + 1 + y, "name": name, "xy": _xy([pt])[0],
              "refill": farm.n_lines + 1 + y in sites} for y, (name, pt) in enumerate(zip(farm.yard_names,
                                                                                            farm.yard_points))]
    xs = [x for f in fields for ring in f["rings"] for x, _ in ring] + [farm.depot[0]] + [y["xy"][0] for y in yards]
    ys = [y for f in fields for ring in f["rings"] for _, y in ring] + [farm.depot[1]] + [y["xy"][1] for y in yards]
    for e in edges:
        xs += [e[0], e[2]]
        ys += [e[1], e[3]]
    return {"fields": fields, "edges": edges, "lines": lines, "depot": _xy([farm.depot])[0], "yards": yards,
            "bounds": [_r(min(xs)), _r(min(ys)), _r(max(xs)), _r(max(ys))], "swath": _r(farm.swath_width)}


def _node_name(instance: Instance, node: int) -> str:
    if node == 0:
        return "depot"
    if instance.farm is not None and node > instance.n_lines:
        return str(instance.farm.node_name(node))
    return f"yard {node}" if instance.is_yard(node) else f"line {node}"


def page_data(instance: Instance, tl: Timeline, title: str) -> dict[str, Any]:
    """The JSON the page draws: the farm (when there is one), the machines' events and totals."""
    machines = []
    for mt in tl.machines:
        events = []
        for e in mt.events:
            ev: dict[str, Any] = {"k": _KIND[e.kind], "t0": _r(e.start_s, 3), "t1": _r(e.end_s, 3),
                                  "m": _r(e.metres, 1)}
            if e.line is not None:
                ev["line"] = e.line
                ev["e"] = e.src[1] if e.kind == WORK else e.dst[1]
            if e.site is not None:
                ev["site"] = _node_name(instance, e.site)
            if e.kind == IDLE and e.line is None and e.site is None:
                ev["to"] = _node_name(instance, e.dst[0])
            if e.path is not None:
                ev["p"] = _xy(e.path)
            events.append(ev)
        machines.append({"k": mt.machine, "name": mt.name, "colour": COLOURS[mt.machine % len(COLOURS)],
                         "ready": _r(mt.ready_s, 3), "finish": _r(mt.finish_s, 3), "idle": _r(mt.idle_m, 1),
                         "work": _r(mt.work_m, 1), "fuel": _r(mt.fuel_l, 3), "lines": mt.lines, "stops": mt.stops,
                         "stopped": None if mt.stopped_s is None else _r(mt.stopped_s, 3),
                         "start": None if mt.start_xy is None else _xy([mt.start_xy])[0],
                         "startName": _node_name(instance, mt.start[0]), "endName": _node_name(instance, mt.end[0]),
                         "events": events})
    span = tl.makespan
    values = {"distance": _r(sum(m.idle_m for m in tl.machines), 1), "time": _r(span, 3),
              "fuel": _r(sum(m.fuel_l for m in tl.machines), 3)}
    out: dict[str, Any] = {"title": title, "instance": instance.name, "lines": instance.n_lines,
                           "makespan": _r(span, 3), "at": None if tl.at is None else _r(tl.at, 3),
                           "values": values, "machines": machines, "farm": None}
    if instance.farm is not None:
        out["farm"] = _farm_data(instance.farm, instance)
    return out


def _template() -> str:
    return files("instances.plotting").joinpath("view_template.html").read_text(encoding="utf-8")


def _script_json(data: dict[str, Any]) -> str:
    """JSON safe inside a ``<script>`` element (no ``</`` can end it early)."""
    for v in (data["makespan"],):
        if not math.isfinite(v):
            raise EdvrpError(f"view: the plan's makespan {v} is not a finite number")
    return json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


def plan_page(instance: Instance, tl: Timeline, title: str) -> str:
    """The page's HTML for the timeline ``tl`` of a plan on ``instance``."""
    from html import escape

    head, tail = _template().split(DATA_MARK)
    return head.replace(TITLE_MARK, escape(title)) + _script_json(page_data(instance, tl, title)) + tail


def _title(instance: Instance, solution: Solution, what: str = "plan") -> str:
    return (f"{instance.name}: {solution.method or what}" + (f" ({solution.objective})" if solution.objective else ""))


def write_view(instance: Instance, solution: Solution, path: str | os.PathLike, title: str | None = None) -> None:
    """Write the plan page of ``solution`` on ``instance`` to ``path`` (atomically)."""
    write_text(path, plan_page(instance, timeline(instance, solution), title or _title(instance, solution)))


def write_replan_view(instance: Instance, plan: Solution, snapshot, residual, new: Solution,
                      path: str | os.PathLike, title: str | None = None) -> None:
    """Write the page of a re-plan (:func:`~instances.plans.timeline.replan_timeline`): ``plan`` driven to
    ``snapshot.at``, then ``new`` (a plan of ``residual.instance``); the parts before T are drawn faded."""
    tl = replan_timeline(instance, plan, snapshot, residual, new)
    off = [s.name for s in snapshot.unavailable]
    default = (f"{instance.name}: re-plan at {snapshot.at:g} s ({new.method or 'plan'}"
               + (f", {new.objective}" if new.objective else "") + ")"
               + (f", {', '.join(off)} stopped" if off else ""))
    write_text(path, plan_page(instance, tl, title or default))


__all__ = ["plan_page", "page_data", "write_view", "write_replan_view", "COLOURS"]
