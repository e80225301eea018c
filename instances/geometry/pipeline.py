"""Farm geometry: working areas, swath (working) lines and the passable graph.

This is the one geometry pipeline of edvrp. The random generator
(:mod:`instances.generate.generator`) and the farm file loader (:mod:`instances.formats.farmio`)
call it, and so can an importer of real field polygons: fields may be
concave, may have holes (obstacles: no work there, machines drive around
them), may carry their own swath angle, and extra farm roads may be given as
line strings. Nothing here draws random numbers.

Conventions
-----------
* A field's *working area* is the field shrunk inward by the headland width
  ``h`` (default ``2 w``); the ring between them is the headland.
* Working lines run in direction ``u = (cos a, sin a)``, ``w`` apart, clipped
  to the working area. Entrance 0 of a line is its end with the smaller
  projection on ``u``, so within a field every entrance 0 is on the same side
  and alternating entrances is a boustrophedon.
* The passable graph holds the field boundaries (the farm roads) and extra
  roads, the points where each extended line meets its field boundary, the
  connectors from each entrance to that point, the headland links between the
  same-side entrances of neighbouring lines, and a connector from the depot to
  the nearest road point (so has every yard: a point where machines start or
  end). No edge runs along a working line.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, MultiPolygon, Point, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import nearest_points

from instances.errors import EdvrpError
from instances.formats.numbers import DEMAND_MAX, LENGTH_MAX, MAX_LINES, SWATH_MIN, number
from instances.geometry.graph import PassableGraph

log = logging.getLogger(__name__)

#: Points closer than this (m) are the same road node.
SNAP_TOL = 1e-6


# -- working area and swath lines ----------------------------------------------
def as_polygon(field: Polygon | Sequence[Sequence[float]], where: str = "field") -> Polygon:
    """A valid, non-empty shapely polygon from a polygon or a list of (x, y)."""
    if isinstance(field, Polygon):
        poly = field
    else:
        try:
            pts = [(float(x), float(y)) for x, y in field]
        except (TypeError, ValueError):
            raise EdvrpError(f"{where}: outline must be a list of [x, y] points") from None
        if len(pts) < 3:
            raise EdvrpError(f"{where}: outline needs at least 3 points, got {len(pts)}")
        poly = Polygon(pts)
    if poly.is_empty or not poly.is_valid or poly.area <= 0:
        reason = shapely.is_valid_reason(poly) if not poly.is_empty else "empty"
        raise EdvrpError(f"{where}: not a valid polygon ({reason})")
    if not all(np.isfinite(np.asarray(poly.exterior.coords)).ravel()):
        raise EdvrpError(f"{where}: outline has a non-finite coordinate")
    return poly


def working_area(field: Polygon, headland: float) -> Polygon:
    """The field shrunk inward by ``headland`` (mitred corners).

    Holes grow by the same amount (a headland around each obstacle). When the
    shrunk field falls apart, the largest piece is kept; an empty polygon is
    returned when nothing is left.
    """
    if headland < 0:
        raise EdvrpError(f"headland: {headland} must be >= 0")
    area = field.buffer(-headland, join_style="mitre") if headland > 0 else field
    if isinstance(area, MultiPolygon):
        parts = sorted(area.geoms, key=lambda g: g.area, reverse=True)
        log.info("working area splits into %d pieces; keeping the largest", len(parts))
        area = parts[0]
    if area.is_empty or not isinstance(area, Polygon):
        return Polygon()
    return orient(area)


def _projections(area: Polygon, angle: float) -> tuple[np.ndarray, np.ndarray]:
    xy = np.asarray(area.exterior.coords)
    u = np.array([math.cos(angle), math.sin(angle)])
    n = np.array([-u[1], u[0]])
    return xy @ u, xy @ n


def line_count(area: Polygon, width: float, angle: float) -> int:
    """Number of lines ``ceil(span / w)`` across ``area`` for direction ``angle``.

    ``span`` is the extent of the area perpendicular to the lines; lines are
    placed w apart and centred in the span, so their swaths cover it.
    """
    if area.is_empty:
        return 0
    _, pn = _projections(area, angle)
    span = float(pn.max() - pn.min())
    return max(1, math.ceil(span / width - 1e-9))


def fewest_lines_angle(area: Polygon, width: float) -> float:
    """Direction (radians, in [0, pi)) of the working-area edge giving the fewest lines.

    Candidates are the exterior edges of the area (holes are obstacles, not
    guides); ties go to the longer edge, then to the first.
    """
    xy = np.asarray(area.exterior.coords)
    vec = np.diff(xy, axis=0)
    lengths = np.hypot(vec[:, 0], vec[:, 1])
    best: tuple[int, float, float] | None = None
    for (dx, dy), ln in zip(vec, lengths):
        if ln <= SNAP_TOL:
            continue
        a = math.atan2(dy, dx) % math.pi
        key = (line_count(area, width, a), -float(ln))
        if best is None or key < best[:2]:
            best = (key[0], key[1], a)
    if best is None:
        raise EdvrpError("working area: has no edge to align the lines with")
    return best[2]


def swath_lines(area: Polygon, width: float, angle: float | None = None,
                pieces: str = "longest") -> list[LineString]:
    """Working lines across ``area``: direction ``angle``, ``width`` apart, clipped.

    Parameters
    ----------
    area : the working area (field minus headland).
    width : swath width w (m); line k sits at offset ``c_0 + k w`` across the
        area, with ``c_0`` centring the ``ceil(span / w)`` lines in the span.
    angle : line direction in radians; None picks :func:`fewest_lines_angle`.
    pieces : ``"longest"`` keeps the longest piece of a line that the area cuts
        into several (a concave area); ``"all"`` keeps every piece, in order
        along the line (e.g. both sides of an obstacle).

    Returns
    -------
    Lines in order across the area (increasing offset), each oriented from
    entrance 0 (smaller projection on the direction) to entrance 1.
    """
    if width <= 0:
        raise EdvrpError(f"swath_width: {width} must be positive")
    if pieces not in ("longest", "all"):
        raise EdvrpError(f"pieces: {pieces!r} is not 'longest' or 'all'")
    if area.is_empty:
        return []
    if angle is None:
        angle = fewest_lines_angle(area, width)
    u = np.array([math.cos(angle), math.sin(angle)])
    nvec = np.array([-u[1], u[0]])
    pu, pn = _projections(area, angle)
    span = float(pn.max() - pn.min())
    count = max(1, math.ceil(span / width - 1e-9))
    c0 = float(pn.min()) + 0.5 * (span - (count - 1) * width)
    t0, t1 = float(pu.min()) - 1.0, float(pu.max()) + 1.0
    out: list[LineString] = []
    for k in range(count):
        c = c0 + k * width
        probe = LineString([tuple(c * nvec + t0 * u), tuple(c * nvec + t1 * u)])
        cut = area.intersection(probe)
        segs = [g for g in shapely.get_parts(cut) if isinstance(g, LineString) and g.length > SNAP_TOL]
        if not segs:
            continue
        oriented = []
        for g in segs:
            a, b = np.asarray(g.coords)[[0, -1]]
            if a @ u > b @ u:
                a, b = b, a
            oriented.append(LineString([tuple(a), tuple(b)]))
        if pieces == "longest":
            out.append(max(oriented, key=lambda g: g.length))
        else:
            out.extend(sorted(oriented, key=lambda g: np.asarray(g.coords)[0] @ u))
    return out


# -- passable graph ------------------------------------------------------------
class _RoadNet:
    """Road nodes and edges with snapping and edge splitting (build-time only)."""

    def __init__(self) -> None:
        self.xy: list[tuple[float, float]] = []
        self._key: dict[tuple[int, int], int] = {}
        self.road: list[tuple[int, int]] = []  # splittable road segments
        self._seg = np.empty((64, 4))  # (x_u, y_u, x_v, y_v) of road[e]: split_at never rebuilds arrays
        self.extra: list[tuple[int, int, str]] = []  # connectors, links (not split)

    def _set_road(self, e: int, u: int, v: int) -> None:
        """road[e] = (u, v) (appended when e == len(road)), and its row of the segment array."""
        a, b = min(u, v), max(u, v)
        if e == len(self.road):
            self.road.append((a, b))
        else:
            self.road[e] = (a, b)
        if e >= len(self._seg):
            self._seg = np.concatenate([self._seg, np.empty_like(self._seg)])
        self._seg[e] = (*self.xy[a], *self.xy[b])

    def node(self, p: Sequence[float]) -> int:
        x, y = float(p[0]), float(p[1])
        key = (round(x / SNAP_TOL), round(y / SNAP_TOL))
        if key not in self._key:
            self._key[key] = len(self.xy)
            self.xy.append((x, y))
        return self._key[key]

    def add_road(self, a: Sequence[float], b: Sequence[float]) -> None:
        u, v = self.node(a), self.node(b)
        if u != v:
            self._set_road(len(self.road), u, v)

    def split_at(self, p: Sequence[float], tol: float) -> int | None:
        """The road node at p, splitting the nearest road segment there; None if off-road."""
        if not self.road:
            return None
        seg = self._seg[:len(self.road)]
        A, B = seg[:, :2], seg[:, 2:]
        P = np.asarray(p, dtype=float)
        AB = B - A
        ab2 = np.einsum("ij,ij->i", AB, AB)
        t = np.clip(np.einsum("ij,ij->i", P - A, AB) / np.where(ab2 > 0, ab2, 1.0), 0.0, 1.0)
        dist = np.hypot(*(A + t[:, None] * AB - P).T)
        e = int(np.argmin(dist))
        if dist[e] > tol:
            return None
        u, v = self.road[e]
        if math.dist(self.xy[u], P) <= tol:
            return u
        if math.dist(self.xy[v], P) <= tol:
            return v
        q = self.node(P)
        if q in (u, v):
            return q
        self._set_road(e, u, q)
        self._set_road(len(self.road), q, v)
        return q


def _ray_hit(start: np.ndarray, direction: np.ndarray, boundary, reach: float) -> np.ndarray | None:
    """Nearest point where the ray start + t direction (t > 0) meets ``boundary``."""
    ray = LineString([tuple(start), tuple(start + reach * direction)])
    hit = boundary.intersection(ray)
    best, best_t = None, math.inf
    for g in shapely.get_parts(hit):
        for q in np.asarray(shapely.get_coordinates(g)):
            t = float((q - start) @ direction)
            if SNAP_TOL < t < best_t:
                best, best_t = q, t
    return best


def _headland_links(net: _RoadNet, field_cover, flines: Sequence[LineString],
                    ends: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """Link same-side entrances of lines on neighbouring offsets.

    With one line per offset (the usual case) this joins line k to line k+1.
    Where an obstacle cuts lines into pieces, each piece is joined to the
    nearest same-side entrance on the neighbouring offset for which the
    straight link stays in the field and touches no working line but at its
    ends (so idle machines never cross the crop along or across a line).
    Like a link that cuts a working-area corner, such a link may run
    diagonally through the strip between the two neighbouring lines; it is
    what joins an obstacle's headland ring to the rest of the field.
    """
    if len(flines) < 2:
        return
    u = ends[0][1] - ends[0][0]
    nvec = np.array([-u[1], u[0]]) / np.linalg.norm(u)
    offsets = np.array([float(p0 @ nvec) for p0, _ in ends])
    levels: list[list[int]] = []
    for k in np.argsort(offsets, kind="stable"):
        if levels and abs(offsets[k] - offsets[levels[-1][0]]) < 1e-6:
            levels[-1].append(int(k))
        else:
            levels.append([int(k)])
    work = shapely.MultiLineString([list(ln.coords) for ln in flines])
    shapely.prepare(work)
    eps = SNAP_TOL * 10

    def valid(a: np.ndarray, b: np.ndarray) -> bool:
        link = LineString([tuple(a), tuple(b)])
        if link.length <= SNAP_TOL or not field_cover.covers(link):
            return False
        f = eps / link.length  # the link minus its two ends
        if f >= 0.5:
            return True
        inner = LineString([tuple(a + f * (b - a)), tuple(b - f * (b - a))])
        return not work.intersects(inner)

    done: set[tuple[int, int]] = set()
    for lo, hi in zip(levels[:-1], levels[1:]):
        for src, dst in ((lo, hi), (hi, lo)):
            for s in (0, 1):
                for k in src:
                    a = ends[k][s]
                    for m in sorted(dst, key=lambda m: float(np.hypot(*(ends[m][s] - a)))):
                        key = (min(k, m) * 2 + s, max(k, m) * 2 + s)
                        if key in done:
                            break
                        if valid(a, ends[m][s]):
                            done.add(key)
                            net.extra.append((net.node(a), net.node(ends[m][s]), "headland"))
                            break


@dataclass
class PassableNetwork:
    """The passable graph plus the graph nodes of every entrance, the depot and the yards."""

    graph: PassableGraph
    entrance_nodes: np.ndarray  # (L+1+Y, 2) int; row 0 = depot, rows L+1.. = yards (both columns)
    depot_node: int


def _attach(net: _RoadNet, point: Sequence[float], kind: str = "depot") -> int:
    """The road node of ``point``: on a road (splitting it there), else joined to the nearest road point."""
    dp = np.asarray(point, dtype=float)
    on_road = net.split_at(dp, SNAP_TOL * 10)
    if on_road is not None:
        return on_road
    nearest = nearest_points(shapely.MultiLineString(
        [[net.xy[u], net.xy[v]] for u, v in net.road]), Point(dp))[0]
    q = net.split_at((nearest.x, nearest.y), SNAP_TOL * 100)
    node = net.node(dp)
    net.extra.append((node, q, kind))
    return node


def passable_network(fields: Sequence[Polygon], lines: Sequence[Sequence[LineString]],
                     depot: Sequence[float], roads: Iterable[LineString] = (),
                     yards: Sequence[Sequence[float]] = ()) -> PassableNetwork:
    """Build the passable graph of a farm.

    Parameters
    ----------
    fields : field polygons (holes allowed).
    lines : per field, its working lines in order across the field, each
        oriented entrance 0 -> entrance 1 (as :func:`swath_lines` returns).
    depot : depot point; joined to the nearest road point by a connector
        unless it lies on a road.
    roads : extra farm roads; crossings with field boundaries become nodes.
    yards : points where machines start or end, joined like the depot (rows
        L+1.. of the entrance nodes).

    Notes
    -----
    Field boundaries (exterior and hole rings) and the extra roads are noded
    with :func:`shapely.unary_union`, so fields join wherever they share
    corners or edges; a vertex lying on another field's edge (a T-junction)
    is snapped onto it. Each line's entrance is joined to the point where the
    extended line first meets its field boundary (a connector), and to the
    same-side entrance of the next line in the field (a headland link) when
    that straight link stays in the field and touches no working line but at
    its ends.
    """
    net = _RoadNet()
    ring_lines: list[LineString] = []
    for f in fields:
        ring_lines.append(LineString(f.exterior.coords))
        ring_lines.extend(LineString(r.coords) for r in f.interiors)
    ring_lines.extend(roads)
    noded = shapely.unary_union(ring_lines)
    for g in shapely.get_parts(noded):
        xy = np.asarray(g.coords)
        for a, b in zip(xy[:-1], xy[1:]):
            net.add_road(a, b)
    # T-junctions: a vertex that lies on another segment splits it
    for q in range(len(net.xy)):
        net.split_at(net.xy[q], SNAP_TOL * 10)

    scale = max(max(f.bounds[2] - f.bounds[0], f.bounds[3] - f.bounds[1]) for f in fields)
    reach = 4.0 * scale + 1.0
    entrance_points: list[tuple[np.ndarray, np.ndarray]] = []
    for fi, (field, flines) in enumerate(zip(fields, lines)):
        boundary = field.boundary
        field_cover = field.buffer(SNAP_TOL * 10)
        ends = []
        for ln in flines:
            p0, p1 = (np.asarray(c, dtype=float) for c in np.asarray(ln.coords)[[0, -1]])
            ends.append((p0, p1))
            entrance_points.append((p0, p1))
        all_ends = np.array([e for pair in ends for e in pair]).reshape(-1, 2)
        others = [np.delete(all_ends, [2 * li, 2 * li + 1], axis=0) for li in range(len(ends))]
        for li, (p0, p1) in enumerate(ends):
            u = (p1 - p0) / np.linalg.norm(p1 - p0)
            for p, direction in ((p0, -u), (p1, u)):
                if boundary.distance(Point(p)) <= SNAP_TOL * 10:  # no headland: the entrance is on the road
                    q = net.split_at(p, SNAP_TOL * 100)
                    if q is not None:
                        net.extra.append((net.node(p), q, "connector"))
                        continue
                hit = _ray_hit(p, direction, boundary, reach)
                if hit is None:
                    raise EdvrpError(f"fields[{fi}]: line {li + 1} does not meet the field boundary")
                # another piece of the same line ahead (pieces="all"): stop at its facing entrance
                reach_b = float((hit - p) @ direction)
                rel = others[li] - p
                t = rel @ direction
                off = np.abs(rel @ np.array([-direction[1], direction[0]]))
                cand = np.flatnonzero((off < 1e-6) & (t > SNAP_TOL) & (t < reach_b))
                ahead = others[li][cand[np.argmin(t[cand])]] if cand.size else None
                if ahead is not None:
                    net.extra.append((net.node(p), net.node(ahead), "connector"))
                    continue
                q = net.split_at(hit, SNAP_TOL * 100)
                if q is None:
                    raise EdvrpError(f"fields[{fi}]: line {li + 1} meets the boundary off the road network")
                net.extra.append((net.node(p), q, "connector"))
        _headland_links(net, field_cover, flines, ends)

    depot_node = _attach(net, depot)
    yard_nodes = [_attach(net, y) for y in yards]

    graph = PassableGraph()
    for p in net.xy:
        graph.add_node(p)
    for u, v in net.road:
        graph.add_edge(u, v, kind="road")
    for u, v, kind in net.extra:
        graph.add_edge(u, v, kind=kind)
    n = len(entrance_points) + 1
    en = np.empty((n + len(yard_nodes), 2), dtype=np.int64)
    en[0] = depot_node
    for i, (p0, p1) in enumerate(entrance_points, start=1):
        en[i] = net.node(p0), net.node(p1)
    for y, q in enumerate(yard_nodes):
        en[n + y] = q
    return PassableNetwork(graph, en, depot_node)



def _check_connected(net: PassableNetwork, per_field: Sequence[Sequence[LineString]]) -> None:
    """Every entrance and yard must reach the depot; name the first field and line (or yard) that cannot."""
    from scipy.sparse.csgraph import connected_components

    _, label = connected_components(net.graph.matrix(), directed=False)
    home = label[net.depot_node]
    lid = 0
    for k, flines in enumerate(per_field):
        for _ in flines:
            lid += 1
            for a in (0, 1):
                if label[net.entrance_nodes[lid, a]] != home:
                    raise EdvrpError(f"fields[{k}]: entrance {a} of line {lid} has no passable path to the "
                                     "depot (disconnected graph: the field shares no corner with the "
                                     "depot's fields and no road joins them)")
    for y, row in enumerate(net.entrance_nodes[lid + 1:]):
        if label[row[0]] != home:
            raise EdvrpError(f"yards[{y}]: has no passable path to the depot (its nearest road is not joined "
                             "to the depot's fields)")


# -- the builder ---------------------------------------------------------------
def swath_and_headland(swath_width: float, headland: float | None, names: tuple[str, str] = (
        "swath_width", "headland")) -> tuple[float, float]:
    """Validated swath width w in [0.1, 1e7] and headland h in [0, 1e7] (default 2w); errors use ``names``."""
    w = number(swath_width, names[0], lo=SWATH_MIN, hi=LENGTH_MAX, unit="m")
    h = 2.0 * w if headland is None else number(headland, names[1], lo=0.0, hi=LENGTH_MAX, unit="m")
    return w, h


def build_farm(fields: Sequence[Polygon | Sequence[Sequence[float]]], swath_width: float,
               headland: float | None = None, depot: Sequence[float] | None = None,
               roads: Iterable[LineString | Sequence[Sequence[float]]] = (),
               angles: Sequence[float | None] | None = None, pieces: str = "longest",
               distance: np.ndarray | None = None, yards: Sequence[tuple[str, Sequence[float]]] = (),
               rates: Sequence[float | None] = (), yard_refill: Sequence[bool] = ()):
    """Build a :class:`~instances.geometry.farm.Farm` from its defining data.

    Parameters
    ----------
    fields : field polygons (shapely, or lists of [x, y]); holes are obstacles.
    swath_width : working width w (m), the spacing of the lines.
    headland : headland width h (m); default ``2 w``.
    depot : depot point; default the first corner of the first field. A depot
        off the roads is joined to the nearest road point.
    roads : extra farm roads (line strings).
    angles : per field, the swath direction (radians) or None for the
        working-area edge giving the fewest lines.
    pieces : see :func:`swath_lines`.
    distance : d* of this very farm computed before (the loader's cache,
        :mod:`instances.formats.cache`); used, and the connectivity check skipped, when
        its shape fits the lines (a cached d* only exists for a connected farm).
    yards : (name, point) of each yard, where machines may start or end: node
        L+1+y of d*, joined to the nearest road point like the depot.
    rates : per field, the application rate per hectare (the user's unit: L/ha,
        kg/ha or t/ha) or None; line i of a field with a rate has demand
        ``rate * w * l_i / 10_000`` (:meth:`Farm.line_demand`). Empty: no demands.
    yard_refill : per yard, whether it is a refill (or unload) site besides the
        depot. Empty: none.

    Raises
    ------
    EdvrpError
        Naming the field for invalid polygons, and when the farm has no line
        or some entrance cannot reach the depot.
    """
    from instances.geometry.farm import Farm, WorkingLine  # farm.py holds the data class only

    w, h = swath_and_headland(swath_width, headland)
    if not fields:
        raise EdvrpError("fields: at least one field is needed")
    polys = tuple(as_polygon(f, f"fields[{k}]") for k, f in enumerate(fields))
    if angles is None:
        angles = [None] * len(polys)
    if len(angles) != len(polys):
        raise EdvrpError(f"angles: {len(angles)} given for {len(polys)} fields")
    rate_list = [None if r is None else number(r, f"fields[{k}]: rate", lo=0.0, hi=DEMAND_MAX, unit="per ha")
                 for k, r in enumerate(rates)]
    if rate_list and len(rate_list) != len(polys):
        raise EdvrpError(f"rates: {len(rate_list)} given for {len(polys)} fields")
    if yard_refill and len(yard_refill) != len(yards):
        raise EdvrpError(f"yard_refill: {len(yard_refill)} given for {len(yards)} yards")
    road_geoms = []
    for k, r in enumerate(roads):
        g = r if isinstance(r, LineString) else None
        if g is None:
            try:
                g = LineString([(float(x), float(y)) for x, y in r])
            except (TypeError, ValueError):
                raise EdvrpError(f"roads[{k}]: must be a list of [x, y] points") from None
        if g.is_empty or g.length <= 0:
            raise EdvrpError(f"roads[{k}]: needs at least two distinct points")
        road_geoms.append(g)
    if depot is None:
        depot = polys[0].exterior.coords[0]
    try:
        dxy = (float(depot[0]), float(depot[1]))
    except (TypeError, ValueError, IndexError):
        raise EdvrpError(f"depot: {depot!r} is not an [x, y] point") from None

    areas, used_angles = [], []
    for k, (poly, a) in enumerate(zip(polys, angles)):
        area = working_area(poly, h)
        if area.is_empty:
            log.warning("fields[%d]: nothing left after a %.3g m headland; no lines", k, h)
            ang = float(a) if a is not None else 0.0
        else:
            ang = float(a) if a is not None else fewest_lines_angle(area, w)
        areas.append(area)
        used_angles.append(ang)
    # count before drawing: a tiny swath width must not make millions of lines
    n_lines = sum(line_count(area, w, ang) for area, ang in zip(areas, used_angles))
    if n_lines > MAX_LINES:
        raise EdvrpError(f"fields: {w:g} m swaths give {n_lines} working lines, more than {MAX_LINES}")
    per_field = [swath_lines(area, w, ang, pieces) if not area.is_empty else [] for area, ang in
                 zip(areas, used_angles)]
    if sum(map(len, per_field)) > MAX_LINES:
        raise EdvrpError(f"fields: {sum(map(len, per_field))} working lines (pieces), more than {MAX_LINES}")
    if not any(per_field):
        raise EdvrpError("fields: no working line fits (fields too small for the headland and swath width)")

    yard_names = tuple(str(name) for name, _ in yards)
    yard_xy = tuple((float(p[0]), float(p[1])) for _, p in yards)
    net = passable_network(polys, per_field, dxy, road_geoms, yard_xy)
    n = sum(map(len, per_field)) + 1 + len(yard_xy)
    if distance is not None and distance.shape != (n, n, 2, 2):
        log.debug("cached d* has shape %s, not (%d, %d, 2, 2); recomputing", distance.shape, n, n)
        distance = None
    if distance is None:
        _check_connected(net, per_field)
    lines, lid = [], 1
    for k, flines in enumerate(per_field):
        for r, ln in enumerate(flines):
            c = np.asarray(ln.coords)
            lines.append(WorkingLine(lid, k, r, ((float(c[0, 0]), float(c[0, 1])),
                                                 (float(c[-1, 0]), float(c[-1, 1]))), float(ln.length)))
            lid += 1
    return Farm(polys, w, h, dxy, tuple(road_geoms), tuple(used_angles), pieces, tuple(areas),
                tuple(lines), net.graph, net.entrance_nodes, net.depot_node, distance,
                yard_names=yard_names, yard_points=yard_xy,
                rates=tuple(rate_list) if any(r is not None for r in rate_list) else (),
                yard_refill=tuple(bool(v) for v in yard_refill) if any(yard_refill) else ())
