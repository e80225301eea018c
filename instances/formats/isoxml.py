r"""A farm and a plan as ISO 11783-10 task data (ISOXML, ``TASKDATA.XML`` version 4.3) for field terminals.

What is written (element names are the standard's three-letter codes; ids are ``CODE`` + a number):

* ``ISO11783_TaskData`` with ``VersionMajor="4"``, ``VersionMinor="3"``, ``DataTransferOrigin="1"``
  (from the farm management software) and one ``FRM`` (the farm: the instance's name);
* per field a partfield ``PFD`` (``PFD1``, ``PFD2``, .. in field order; its name, area in square metres)
  holding

  - its boundary ``PLN`` type 1 (*Partfield Boundary*): a ``LSG`` type 1 (*PolygonExterior*) and one
    ``LSG`` type 2 (*PolygonInterior*) per hole, of ``PNT`` type 2 (*other*) points;
  - each hole again as an obstacle ``PLN`` type 6 (*Obstacle*);
  - the headland (the field minus its working area) as ``PLN`` type 10 (*Headland*), one per piece;
  - each working line's two entrances as field-access points ``PNT`` type 3 (*Field Access*),
    designated ``line 12 entrance 0``;
  - each working line as a guidance group ``GGP`` (id ``GGP12`` for line 12) with one AB guidance
    pattern ``GPN`` type 1 (id ``GPN12``; no propagation, GNSS method 16 *desktop generated*; its heading
    in degrees clockwise from north) whose ``LSG`` type 5 (*GuidancePattern*, width = the swath
    width in mm) has the A point ``PNT`` type 6 at the entrance the plan enters the line by and the
    B point ``PNT`` type 7 at the other (entrance 0 first without a plan);

* with a plan, per machine a worker ``WKR`` (the machine's name as last name: the operator of that
  machine) and a task ``TSK`` (status 1, *planned*; its name; ``ResponsibleWorkerIdRef``; the
  partfield when all its lines are in one field) holding a ``WAN`` (worker allocation), a ``TIM``
  type 1 (*planned*: the machine's ready time and its duration :math:`t_k - r_k`) and **one guidance
  allocation** ``GAN`` **per line, in the plan's order**, each with its planned ``ASP`` (allocation
  stamp type 1: start and duration of the work on that line, from the evaluator's timeline
  :mod:`instances.plans.timeline`).

**Order.** The standard has no visiting-order element. The plan's order is carried by the order of
the ``GAN`` elements inside each ``TSK`` (the XSD's content model of a task is an unordered choice,
and XML keeps document order), backed by their planned start times, which increase along the
route; the direction of each line is carried by its guidance pattern's A point: the machine enters
at A. :func:`read_isoxml` reads the routes back as ``(line, entrance)`` steps.

Times: the plan's time 0 is ``start`` (a naive local ``datetime``; default today at 08:00), and
every ``ASP``/``TIM`` start is rounded to whole seconds. Coordinates are WGS84 latitude and
longitude with 9 decimals (``PointNorth``, ``PointEast``; :math:`10^{-9}` degree is about 0.1 mm),
from the farm's recorded CRS (:mod:`instances.geometry.crs`): only a farm with real coordinates
(a GeoJSON import in lon/lat, or in metres with its ``--crs``) can be written. Refill stops, the
depot, yards and roads are not written (the standard has no refill element; the depot would need a
partfield of its own).

Files: ``write_isoxml(..., directory)`` writes ``directory/TASKDATA/TASKDATA.XML`` (or
``directory/TASKDATA.XML`` when the directory is itself called ``TASKDATA``), the layout a terminal
reads from a USB stick. A new ``TASKDATA`` directory appears complete or not at all (written under
a temporary name and renamed); in an existing one ``TASKDATA.XML`` is replaced atomically
(:func:`instances.formats.outputs.atomic_write`). The XML is checked against the standard's XSD
(``ISO11783_TaskFile_V4-3.xsd``) in the tests.
"""

from __future__ import annotations

import datetime as dt
import os
import re
import shutil
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import Polygon

from instances.errors import EdvrpError
from instances.geometry.crs import FarmCRS
from instances.instance import Instance
from instances.solution import Solution

#: The version written: ISO 11783-10 task data 4.3
VERSION_MAJOR, VERSION_MINOR = 4, 3
#: Directory and file name a terminal looks for
TASKDATA_DIR, TASKDATA_FILE = "TASKDATA", "TASKDATA.XML"
#: Longest designator (name) the standard allows
DESIGNATOR_MAX = 32
#: PolygonType, LineStringType and PointType codes used (ISO 11783-10, Annex A)
PLN_BOUNDARY, PLN_OBSTACLE, PLN_HEADLAND = 1, 6, 10
LSG_EXTERIOR, LSG_INTERIOR, LSG_GUIDANCE = 1, 2, 5
PNT_OTHER, PNT_ACCESS, PNT_GUIDANCE_A, PNT_GUIDANCE_B = 2, 3, 6, 7

_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f]")
_LINE = re.compile(r"line (\d+)(?: entrance ([01]))?$")


def _designator(text: Any) -> str:
    """A name as the standard takes it: no control characters, at most 32 characters."""
    s = _CONTROL.sub("", str(text)).strip()
    return s[:DESIGNATOR_MAX]


def _deg(x: float) -> str:
    return f"{x:.9f}"


def _crs(instance: Instance, where: str) -> FarmCRS:
    if instance.farm is None:
        raise EdvrpError(f"{where}: ISOXML needs a farm with real coordinates; a distance matrix has no geometry")
    raw = instance.meta.get("crs")
    if raw is None:
        raise EdvrpError(f"{where}: crs: the farm has no recorded coordinate reference system (a generated or "
                         "metric farm); ISOXML needs lon/lat: import the fields from GeoJSON (with --crs for metres)")
    return FarmCRS.from_dict(raw, f"{where}: crs")


class _Writer:
    """Builds the element tree (farm xy -> lat/lon through the CRS)."""

    def __init__(self, instance: Instance, crs: FarmCRS):
        self.instance = instance
        self.crs = crs

    def lonlat(self, xy: Any) -> np.ndarray:
        p = self.crs.inverse(np.asarray(xy, dtype=float).reshape(-1, 2))
        if not (np.all(np.abs(p[:, 1]) <= 90.0) and np.all(np.abs(p[:, 0]) <= 180.0)):
            raise EdvrpError(f"instance {self.instance.name!r}: crs: a point falls outside lon/lat range")
        return p

    @staticmethod
    def point(parent: ET.Element, kind: int, lon: float, lat: float, name: str | None = None) -> ET.Element:
        attrs = {"A": str(kind)}
        if name is not None:
            attrs["B"] = _designator(name)
        attrs.update(C=_deg(lat), D=_deg(lon))
        return ET.SubElement(parent, "PNT", attrs)

    def ring(self, parent: ET.Element, kind: int, coords: Iterable[Sequence[float]]) -> None:
        lsg = ET.SubElement(parent, "LSG", {"A": str(kind)})
        for lon, lat in self.lonlat(list(coords)):
            self.point(lsg, PNT_OTHER, lon, lat)

    def polygon(self, parent: ET.Element, kind: int, poly: Polygon, name: str) -> None:
        pln = ET.SubElement(parent, "PLN", {"A": str(kind), "B": _designator(name),
                                            "C": str(int(round(poly.area)))})
        self.ring(pln, LSG_EXTERIOR, poly.exterior.coords)
        for hole in poly.interiors:
            self.ring(pln, LSG_INTERIOR, hole.coords)


def _heading(a: np.ndarray, b: np.ndarray) -> float:
    """Degrees clockwise from north of the way from lon/lat a to b (WGS84 ellipsoid), in [0, 360)."""
    from pyproj import Geod

    az, _, _ = Geod(ellps="WGS84").inv(float(a[0]), float(a[1]), float(b[0]), float(b[1]))
    return float(az) % 360.0


def _clock(start: dt.datetime, seconds: float) -> str:
    return (start + dt.timedelta(seconds=round(seconds))).replace(microsecond=0).isoformat()


def default_start(today: dt.date | None = None) -> dt.datetime:
    """The plan's time 0 when none is given: 08:00 (naive local time) of ``today`` (default: the current date)."""
    d = dt.date.today() if today is None else today
    return dt.datetime(d.year, d.month, d.day, 8, 0, 0)


def parse_start(text: str, option: str = "--start") -> dt.datetime:
    """A plan's time 0 from ISO 8601 text (``2027-05-01T07:30``; a date alone is its 00:00); naive local time
    (an offset, e.g. ``+02:00``, is kept as written)."""
    try:
        return dt.datetime.fromisoformat(text)
    except (TypeError, ValueError):
        raise EdvrpError(f"{option}: {text!r} is not a date and time (YYYY-MM-DDTHH:MM[:SS])") from None


def to_isoxml(instance: Instance, solution: Solution | None = None, *, start: dt.datetime | None = None,
              where: str | None = None, software_version: str = "") -> bytes:
    """The ``TASKDATA.XML`` document of a farm and optionally a plan (see the module docstring).

    Parameters
    ----------
    instance : Instance
        A farm with a recorded CRS (:attr:`Instance.meta` ``["crs"]``).
    solution : Solution, optional
        The plan: one task per machine, its lines in plan order. It is validated and timed by the
        evaluator (:func:`instances.plans.timeline.timeline`).
    start : datetime, optional
        Wall-clock time of the plan's time 0 (default :func:`default_start`).
    where : str, optional
        What to name in error messages (e.g. the instance file); default the instance's name.
    software_version : str
        ``ManagementSoftwareVersion`` (at most 32 characters).

    Returns
    -------
    bytes
        The UTF-8 XML document.

    Raises
    ------
    EdvrpError
        A distance matrix (no farm), a farm without a CRS, or an invalid plan.
    """
    where = f"instance {instance.name!r}" if where is None else where
    crs = _crs(instance, where)
    farm = instance.farm
    assert farm is not None
    w = _Writer(instance, crs)
    start = default_start() if start is None else start
    entry = {ln.id: 0 for ln in farm.lines}  # the entrance each line is entered by (entrance 0 without a plan)
    tl = None
    if solution is not None:
        from instances.plans.timeline import WORK, timeline

        tl = timeline(instance, solution)  # validates the plan
        for route in solution.routes:
            for p, e in route:
                entry[p] = e
    root = ET.Element("ISO11783_TaskData", {
        "VersionMajor": str(VERSION_MAJOR), "VersionMinor": str(VERSION_MINOR),
        "ManagementSoftwareManufacturer": "edvrp",
        "ManagementSoftwareVersion": _designator(software_version or _version()),
        "DataTransferOrigin": "1"})
    ET.SubElement(root, "FRM", {"A": "FRM1", "B": _designator(instance.name) or "farm"})
    if tl is not None:
        for k, m in enumerate(instance.machines):
            ET.SubElement(root, "WKR", {"A": f"WKR{k + 1}", "B": _designator(m.name) or f"machine {k + 1}"})
    names = [f.get("name") for f in instance.meta.get("source", {}).get("fields", [])]
    names += [None] * (farm.n_fields - len(names))
    by_field: dict[int, list] = {}
    for ln in farm.lines:
        by_field.setdefault(ln.field, []).append(ln)
    for k, (poly, area) in enumerate(zip(farm.fields, farm.working_areas)):
        name = names[k] or f"field {k + 1}"
        pfd = ET.SubElement(root, "PFD", {"A": f"PFD{k + 1}", "C": _designator(name) or f"field {k + 1}",
                                          "D": str(int(round(poly.area))), "F": "FRM1"})
        w.polygon(pfd, PLN_BOUNDARY, poly, name)
        for h, hole in enumerate(poly.interiors):
            w.polygon(pfd, PLN_OBSTACLE, Polygon(hole.coords), f"obstacle {h + 1}")
        head = poly.difference(area) if not area.is_empty else poly
        for g in getattr(head, "geoms", [head]):
            if isinstance(g, Polygon) and not g.is_empty:
                w.polygon(pfd, PLN_HEADLAND, g, "headland")
        lines = by_field.get(k, [])
        for ln in lines:
            for a, (lon, lat) in enumerate(w.lonlat(ln.entrances)):
                w.point(pfd, PNT_ACCESS, lon, lat, f"line {ln.id} entrance {a}")
        for ln in lines:
            e = entry[ln.id]
            ends = w.lonlat([ln.entrances[e], ln.entrances[1 - e]])
            ggp = ET.SubElement(pfd, "GGP", {"A": f"GGP{ln.id}", "B": f"line {ln.id}"})
            gpn = ET.SubElement(ggp, "GPN", {"A": f"GPN{ln.id}", "B": f"line {ln.id}", "C": "1", "E": "4",
                                             "G": f"{_heading(ends[0], ends[1]):.4f}", "I": "16"})
            lsg = ET.SubElement(gpn, "LSG", {"A": str(LSG_GUIDANCE), "B": f"line {ln.id}",
                                             "C": str(int(round(farm.swath_width * 1000.0)))})
            w.point(lsg, PNT_GUIDANCE_A, *ends[0], f"line {ln.id} entrance {e}")
            w.point(lsg, PNT_GUIDANCE_B, *ends[1], f"line {ln.id} entrance {1 - e}")
    if tl is not None:
        for k, mt in enumerate(tl.machines):
            works = [ev for ev in mt.events if ev.kind == WORK]
            fields = {farm.lines[ev.line - 1].field for ev in works}
            attrs = {"A": f"TSK{k + 1}", "B": _designator(mt.name) or f"machine {k + 1}", "D": "FRM1"}
            if len(fields) == 1:
                attrs["E"] = f"PFD{fields.pop() + 1}"
            attrs.update(F=f"WKR{k + 1}", G="1")
            tsk = ET.SubElement(root, "TSK", attrs)
            ET.SubElement(tsk, "WAN", {"A": f"WKR{k + 1}"})
            ET.SubElement(tsk, "TIM", {"A": _clock(start, mt.ready_s),
                                       "C": str(max(0, round(mt.finish_s - mt.ready_s))), "D": "1"})
            for ev in works:
                gan = ET.SubElement(tsk, "GAN", {"A": f"GGP{ev.line}"})
                ET.SubElement(gan, "ASP", {"A": _clock(start, ev.start_s),
                                           "C": str(max(0, round(ev.end_s - ev.start_s))), "D": "1"})
    ET.indent(root, space=" ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8") + b"\n"


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("edvrp")
    except Exception:  # not installed (a source checkout)
        return "dev"


# -- the directory ------------------------------------------------------------------------------
def taskdata_dir(directory: str | os.PathLike) -> Path:
    """The ``TASKDATA`` directory written for ``--isoxml DIR``: ``DIR/TASKDATA``, or DIR itself when it is
    called ``TASKDATA`` (any case)."""
    d = Path(directory)
    return d if d.name.upper() == TASKDATA_DIR else d / TASKDATA_DIR


def check_isoxml_target(directory: str | os.PathLike, inputs: Iterable[str | os.PathLike | None] = (),
                        option: str = "--isoxml") -> Path:
    """Refuse, before any work, a target that cannot be written; returns the ``TASKDATA.XML`` path.

    DIR must be a directory or a new name in an existing directory; an existing ``TASKDATA`` must be
    a directory and an existing ``TASKDATA.XML`` a regular file that is none of ``inputs``
    (:func:`instances.formats.outputs.check_outputs`).
    """
    from instances.formats.outputs import check_outputs, is_stdout

    if is_stdout(directory):
        raise EdvrpError(f"{option}: '-' (standard output) is not taken here: ISOXML is a directory; give one")
    d = Path(directory)
    task = taskdata_dir(d)
    for p in dict.fromkeys([d, task]):
        if p.exists() and not p.is_dir():
            raise EdvrpError(f"{option}: {p} exists and is not a directory")
    parent = d.parent if str(d.parent) else Path(".")
    if not d.exists() and not parent.is_dir():
        raise EdvrpError(f"{option}: {d}: directory {parent} does not exist")
    target = task / TASKDATA_FILE
    if task.is_dir():
        check_outputs(inputs, [(option, target)])
    return target


def write_taskdata(directory: str | os.PathLike, document: bytes, option: str = "--isoxml") -> Path:
    """Write ``document`` as the ``TASKDATA.XML`` of :func:`taskdata_dir` atomically; returns its path.

    A new ``TASKDATA`` directory is written under a temporary name beside it and renamed when complete
    (nothing is left on failure, a new DIR included); in an existing one the file is replaced with
    :func:`instances.formats.outputs.atomic_write`.
    """
    from instances.formats.outputs import atomic_write

    target = check_isoxml_target(directory, option=option)
    task = target.parent
    if task.is_dir():
        atomic_write(target, lambda tmp: tmp.write_bytes(document))
        return target
    made: Path | None = None
    holder = task.parent
    try:
        if not holder.exists():
            holder.mkdir()
            made = holder
        tmp = Path(tempfile.mkdtemp(prefix=f".{TASKDATA_DIR}.", dir=holder))
        try:
            (tmp / TASKDATA_FILE).write_bytes(document)
            tmp.chmod(0o777 & ~_umask())
            os.rename(tmp, task)  # atomic; fails when TASKDATA appeared meanwhile (not empty)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    except OSError as exc:
        if made is not None:
            shutil.rmtree(made, ignore_errors=True)
        raise EdvrpError(f"{option}: {task}: cannot write ({exc.strerror or exc})") from None
    except BaseException:
        if made is not None:
            shutil.rmtree(made, ignore_errors=True)
        raise
    return target


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_isoxml(instance: Instance, solution: Solution | None, directory: str | os.PathLike, *,
                 start: dt.datetime | None = None, where: str | None = None) -> Path:
    """:func:`to_isoxml` written with :func:`write_taskdata` (the document is complete before anything is
    written); returns the ``TASKDATA.XML`` path."""
    check_isoxml_target(directory)
    return write_taskdata(directory, to_isoxml(instance, solution, start=start, where=where))


# -- reading back -------------------------------------------------------------------------------
@dataclass(frozen=True)
class GuidanceLine:
    """A working line read from a guidance pattern: its A and B points (lon, lat) and the entrance at A."""

    line: int
    partfield: str
    a: tuple[float, float]
    b: tuple[float, float]
    entrance_a: int


@dataclass(frozen=True)
class TaskRoute:
    """A task read back: its name and its lines in the order of its guidance allocations, as
    ``(line, entrance)`` steps (the entrance at the pattern's A point)."""

    task: str
    name: str
    worker: str | None
    route: tuple[tuple[int, int], ...]
    starts: tuple[str, ...]


@dataclass(frozen=True)
class TaskData:
    """What :func:`read_isoxml` reads: the version, the partfields (id -> name), their boundaries
    (id -> exterior rings, (lon, lat)), field-access points, guidance lines (by line) and the tasks."""

    version: tuple[int, int]
    partfields: dict[str, str]
    boundaries: dict[str, list[list[tuple[float, float]]]]
    polygons: dict[str, list[int]]
    access: tuple[tuple[str, tuple[float, float]], ...]
    lines: dict[int, GuidanceLine]
    tasks: tuple[TaskRoute, ...]


def _lonlat(p: ET.Element, where: str) -> tuple[float, float]:
    try:
        return float(p.attrib["D"]), float(p.attrib["C"])
    except (KeyError, ValueError):
        raise EdvrpError(f"{where}: PNT without a numeric PointNorth (C) and PointEast (D)") from None


def _line_of(text: str | None, where: str) -> tuple[int, int | None]:
    m = _LINE.match(text or "")
    if m is None:
        raise EdvrpError(f"{where}: designator {text!r} is not 'line N' (not written by edvrp)")
    return int(m.group(1)), None if m.group(2) is None else int(m.group(2))


def read_isoxml(path: str | os.PathLike) -> TaskData:
    """Read a ``TASKDATA.XML`` written by :func:`write_isoxml` (a file, or a directory holding ``TASKDATA``).

    Guidance patterns are matched to lines by their designator ``line N``; the entrance at A by the A
    point's designator ``line N entrance E``.

    Raises
    ------
    EdvrpError
        Not XML, not task data, or a guidance pattern or allocation this module does not write.
    """
    p = Path(path)
    if p.is_dir():
        p = taskdata_dir(p) / TASKDATA_FILE
    name = str(p)
    try:
        root = ET.parse(p).getroot()
    except OSError as exc:
        raise EdvrpError(f"{name}: cannot read ({exc.strerror or exc})") from None
    except ET.ParseError as exc:
        raise EdvrpError(f"{name}: not XML ({exc})") from None
    if root.tag != "ISO11783_TaskData":
        raise EdvrpError(f"{name}: root element {root.tag!r} is not ISO11783_TaskData")
    try:
        version = (int(root.attrib["VersionMajor"]), int(root.attrib["VersionMinor"]))
    except (KeyError, ValueError):
        raise EdvrpError(f"{name}: ISO11783_TaskData without VersionMajor/VersionMinor") from None
    partfields: dict[str, str] = {}
    boundaries: dict[str, list[list[tuple[float, float]]]] = {}
    polygons: dict[str, list[int]] = {}
    access: list[tuple[str, tuple[float, float]]] = []
    lines: dict[int, GuidanceLine] = {}
    ggp_line: dict[str, int] = {}
    for pfd in root.findall("PFD"):
        pid = pfd.get("A", "")
        partfields[pid] = pfd.get("C", "")
        polygons[pid] = [int(pln.get("A", "0")) for pln in pfd.findall("PLN")]
        boundaries[pid] = [[_lonlat(q, f"{name}: {pid}") for q in lsg.findall("PNT")]
                           for pln in pfd.findall("PLN") if pln.get("A") == str(PLN_BOUNDARY)
                           for lsg in pln.findall("LSG") if lsg.get("A") == str(LSG_EXTERIOR)]
        for pnt in pfd.findall("PNT"):
            if pnt.get("A") == str(PNT_ACCESS):
                access.append((pnt.get("B", ""), _lonlat(pnt, f"{name}: {pid}")))
        for ggp in pfd.findall("GGP"):
            for gpn in ggp.findall("GPN"):
                where = f"{name}: {gpn.get('A')}"
                line, _ = _line_of(gpn.get("B"), where)
                pts = {q.get("A"): q for lsg in gpn.findall("LSG") for q in lsg.findall("PNT")}
                if str(PNT_GUIDANCE_A) not in pts or str(PNT_GUIDANCE_B) not in pts:
                    raise EdvrpError(f"{where}: guidance pattern without A and B points")
                qa = pts[str(PNT_GUIDANCE_A)]
                _, ent = _line_of(qa.get("B"), where)
                lines[line] = GuidanceLine(line, pid, _lonlat(qa, where), _lonlat(pts[str(PNT_GUIDANCE_B)], where),
                                           0 if ent is None else ent)
                ggp_line[ggp.get("A", "")] = line
    workers = {wkr.get("A", ""): wkr.get("B", "") for wkr in root.findall("WKR")}
    tasks = []
    for tsk in root.findall("TSK"):
        route, starts = [], []
        for gan in tsk.findall("GAN"):
            ref = gan.get("A", "")
            if ref not in ggp_line:
                raise EdvrpError(f"{name}: {tsk.get('A')}: guidance allocation of unknown group {ref!r}")
            line = ggp_line[ref]
            route.append((line, lines[line].entrance_a))
            asp = gan.find("ASP")
            starts.append("" if asp is None else asp.get("A", ""))
        wref = tsk.get("F")
        tasks.append(TaskRoute(tsk.get("A", ""), tsk.get("B", ""), workers.get(wref) if wref else None,
                               tuple(route), tuple(starts)))
    return TaskData(version, partfields, boundaries, polygons, tuple(access), lines, tuple(tasks))


__all__ = ["to_isoxml", "write_isoxml", "write_taskdata", "check_isoxml_target", "taskdata_dir", "read_isoxml",
           "default_start", "parse_start", "TaskData", "TaskRoute", "GuidanceLine", "VERSION_MAJOR", "VERSION_MINOR",
           "TASKDATA_DIR", "TASKDATA_FILE"]
