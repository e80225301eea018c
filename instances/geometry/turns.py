r"""Turns that real machines can drive: curvature-bounded paths between working lines.

A machine with minimum turning radius :math:`r > 0` moves like a car: its pose
:math:`(x, y, \theta)` follows

.. math:: \dot x = g \cos\theta,\quad \dot y = g \sin\theta,\quad \dot\theta = g\,\kappa,
   \qquad |\kappa| \le 1/r,\ g \in \{+1, -1\}

(:math:`g = -1` is reversing, allowed only when the machine may reverse). The shortest
path between two poses is a *Dubins* path when it drives forward only (one of the six
words LSL, RSR, LSR, RSL, RLR, LRL of arcs of radius r (L, R) and straights (S);
Dubins 1957) and a *Reeds-Shepp* path with reversing (one of 48 words with at most
two cusps; Reeds & Shepp 1990). Dubins paths are computed here in closed form
(Shkel & Lumelsky 2001); Reeds-Shepp candidates come from the ``rsplan`` library
(MIT; its 48 formulas), each re-integrated here and dropped unless it reaches
the goal pose (so a formula slip can never give a path that does not arrive).

Headland turns between parallel lines :math:`s` apart (exit and entrance level,
machine leaving line i heading out, entering line j heading in):

* pi (U) turn, :math:`s \ge 2r`: arc, straight, arc,
  :math:`L_\Pi = \pi r + (s - 2r)`;
* omega turn, :math:`s < 2r`, forward only: an arc away from line j, a large arc
  back and an arc into line j,
  :math:`L_\Omega = r\,(3\pi - 4 \arcsin\frac{s + 2r}{4r})
  = r\,(\pi + 4 \arccos\frac{s + 2r}{4r})`;
* fishtail (three-point) turn, :math:`s < 2r`, with reversing: forward arc
  :math:`t`, reversing arc :math:`\pi - 2t`, forward arc :math:`t` with
  :math:`t = \arccos\frac{2r - s}{4r}`, so :math:`L_F = \pi r` (the least length of
  any path turning through :math:`\pi` with curvature at most :math:`1/r`).

On a farm (:func:`drivable_distance`) a transition from entrance a of line i to
entrance b of line j is the shortest of

1. the *headland turn* (same field, same side, :math:`a = b`): the shortest
   Dubins or Reeds-Shepp path from the exit pose (at entrance a, heading out of
   line i) to the entry pose (at entrance b, heading into line j) among the
   candidate words whose every sampled point lies in the field's passable area
   (the field minus the open working area: the headland ring and the field
   boundary road, :data:`INSIDE_TOL` of slack), starting and ending forward;
2. where no single word fits, *two words through a headland-lane pose* (:func:`lane_poses`:
   half the headland out from one of the lines between, beyond the outermost entrance,
   heading across the lines or along the working-area edge), each in the passable area;
3. the *road route*: out along line i's connector to the field boundary (a turn
   out onto the road), the shortest passable-graph path to line j's connector,
   in along it (a turn in). Its length is ``c_i + g(q_i, q_j) + c_j`` (connector
   lengths c and graph distance g between the connectors' road nodes q); the
   corners of that polyline are taken as driven (a corner of deflection
   :math:`\varphi` rounded by an arc of radius r is shorter by
   :math:`r(2\tan\frac{\varphi}{2} - \varphi)` and fits where the headland is at
   least r wide).

The depot and the yards have no heading: their rows are the road route with
c = 0. A radius of 0 is today's straight-segment d* exactly
(:meth:`instances.geometry.farm.Farm.distance`).

Headland width: a machine whose radius exceeds the headland width h cannot turn
out of a line inside its field at all (even its turn onto the road needs h >= r),
so :func:`check_headland` raises an error naming the machine and the field; with
:math:`h \ge r` every transition whose headland turn does not fit in the passable
area takes the lane (item 2) or the road graph (item 3).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from instances.errors import EdvrpError

if TYPE_CHECKING:
    from instances.geometry.farm import Farm

TWO_PI = 2.0 * math.pi
#: slack (m) of the passable-area test of a sampled turn point
INSIDE_TOL = 1e-3
#: a candidate path must end this close (m, rad) to the goal pose
END_TOL = 1e-6
#: a search for a turn inside the area tries at most this many candidates that leave it
MAX_MISFITS = 12
#: sampling step of a path's arcs, as a fraction of the radius (containment tests, drawing)
STEP = 0.05
#: least sampling step (m) of a path's straights (a tiny radius must not make millions of points)
STRAIGHT_STEP = 10.0


@dataclass(frozen=True)
class Pose:
    """A machine's pose: position (m) and heading (radians, counter-clockwise from +x)."""

    x: float
    y: float
    heading: float


@dataclass(frozen=True)
class Segment:
    """One piece of a turn: ``steer`` ``L`` (arc to the left), ``R`` (to the right) or ``S``
    (straight), ``gear`` +1 forward or -1 reversing, ``length`` (m, >= 0, along the path)."""

    steer: str
    gear: int
    length: float


def _advance(p: Pose, seg: Segment, radius: float, s: float | np.ndarray) -> tuple[Any, Any, Any]:
    r"""The pose after arc length s of ``seg`` from p: for curvature :math:`\kappa = \pm 1/r`,
    :math:`\theta = \theta_0 + g \kappa s`, :math:`x = x_0 + (\sin\theta - \sin\theta_0)/\kappa`,
    :math:`y = y_0 - (\cos\theta - \cos\theta_0)/\kappa`; straight: :math:`x_0 + g s \cos\theta_0`."""
    if seg.steer == "S":
        return (p.x + seg.gear * s * math.cos(p.heading), p.y + seg.gear * s * math.sin(p.heading),
                p.heading + 0.0 * s)
    k = (1.0 if seg.steer == "L" else -1.0) / radius
    th = p.heading + seg.gear * k * s
    return p.x + (np.sin(th) - math.sin(p.heading)) / k, p.y - (np.cos(th) - math.cos(p.heading)) / k, th


def _step(x: float, y: float, th: float, steer: str, gear: int, s: float, radius: float) -> tuple[float, float, float]:
    """:func:`_advance` for one scalar arc length (math, not numpy: the end pose of every candidate)."""
    if steer == "S":
        return x + gear * s * math.cos(th), y + gear * s * math.sin(th), th
    k = (1.0 if steer == "L" else -1.0) / radius
    t1 = th + gear * k * s
    return x + (math.sin(t1) - math.sin(th)) / k, y - (math.cos(t1) - math.cos(th)) / k, t1


@dataclass(frozen=True)
class TurnPath:
    """A curvature-bounded path: ``start`` pose, ``radius`` r and its ``segments``."""

    start: Pose
    radius: float
    segments: tuple[Segment, ...]

    @property
    def length(self) -> float:
        """Total length (m), reversing pieces included."""
        return float(sum(s.length for s in self.segments))

    @property
    def word(self) -> str:
        """The word, e.g. ``L+S+L+`` or ``L+R-L+``."""
        return "".join(f"{s.steer}{'+' if s.gear > 0 else '-'}" for s in self.segments)

    @property
    def cusps(self) -> int:
        """Number of changes between forward and reverse."""
        gears = [s.gear for s in self.segments if s.length > 0]
        return sum(1 for a, b in zip(gears, gears[1:]) if a != b)

    def end(self) -> Pose:
        """The pose at the end of the path."""
        x, y, th = self.start.x, self.start.y, self.start.heading
        for seg in self.segments:
            x, y, th = _step(x, y, th, seg.steer, seg.gear, seg.length, self.radius)
        return Pose(x, y, th)

    def coarse_points(self) -> np.ndarray:
        """Points (K, 2) about r apart along the path, straights at least :data:`STRAIGHT_STEP` apart (math,
        not numpy arrays: a cheap first test)."""
        x, y, th = self.start.x, self.start.y, self.start.heading
        out = [(x, y)]
        for seg in self.segments:
            n = max(1, math.ceil(seg.length / (self.radius if seg.steer != "S"
                                               else max(self.radius, STRAIGHT_STEP))))
            ds = seg.length / n
            for _ in range(n):
                x, y, th = _step(x, y, th, seg.steer, seg.gear, ds, self.radius)
                out.append((x, y))
        return np.array(out)

    def points(self, step: float | None = None) -> np.ndarray:
        """Points (K, 2) along the path, at most ``step`` apart, ends included. Default: ``STEP * r`` on arcs
        and :data:`STRAIGHT_STEP` (or ``STEP * r`` when longer) on straights (a straight is its chord)."""
        arc = STEP * self.radius if step is None else step
        straight = max(arc, STRAIGHT_STEP) if step is None else step
        xs, ys = [np.array([self.start.x])], [np.array([self.start.y])]
        p = self.start
        for seg in self.segments:
            if seg.length <= 0:
                continue
            n = max(1, math.ceil(seg.length / (straight if seg.steer == "S" else arc)))
            x, y, _ = _advance(p, seg, self.radius, np.arange(1, n + 1) * (seg.length / n))
            xs.append(x)
            ys.append(y)
            p = Pose(*_step(p.x, p.y, p.heading, seg.steer, seg.gear, seg.length, self.radius))
        return np.column_stack([np.concatenate(xs), np.concatenate(ys)])


def _mod2pi(a: float) -> float:
    """a in [0, 2 pi); within 1e-9 of 2 pi is 0 (a rounding, not a full loop)."""
    v = math.fmod(a, TWO_PI)
    v = v + TWO_PI if v < 0 else v
    return 0.0 if v > TWO_PI - 1e-9 else v


def _angle_gap(a: float, b: float) -> float:
    return abs(math.remainder(a - b, TWO_PI))


def arrives(path: TurnPath, goal: Pose, tol: float = END_TOL) -> bool:
    """True when ``path`` ends at ``goal`` (position within ``tol`` * max(1, r), heading within ``tol``)."""
    e = path.end()
    scale = max(1.0, path.radius)
    return (math.hypot(e.x - goal.x, e.y - goal.y) <= tol * scale * 10
            and _angle_gap(e.heading, goal.heading) <= tol * 10)


# -- Dubins: forward only -------------------------------------------------------
def _dubins_words(alpha: float, beta: float, d: float) -> list[tuple[str, tuple[float, float, float]]]:
    """Normalised (r = 1) segment parameters of the six Dubins words (Shkel & Lumelsky 2001).

    ``alpha``, ``beta`` are the start and goal headings relative to the line from start to
    goal, ``d`` the distance over r. Arcs are angles, the straight a length.
    """
    sa, sb, ca, cb = math.sin(alpha), math.sin(beta), math.cos(alpha), math.cos(beta)
    cab = math.cos(alpha - beta)
    out: list[tuple[str, tuple[float, float, float]]] = []
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)  # LSL
    if p2 >= -1e-10:
        p2 = max(p2, 0.0)
        t1 = math.atan2(cb - ca, d + sa - sb)
        out.append(("LSL", (_mod2pi(-alpha + t1), math.sqrt(p2), _mod2pi(beta - t1))))
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)  # RSR
    if p2 >= -1e-10:
        p2 = max(p2, 0.0)
        t1 = math.atan2(ca - cb, d - sa + sb)
        out.append(("RSR", (_mod2pi(alpha - t1), math.sqrt(p2), _mod2pi(-beta + t1))))
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)  # LSR
    if p2 >= -1e-10:
        p = math.sqrt(max(p2, 0.0))
        t2 = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        out.append(("LSR", (_mod2pi(-alpha + t2), p, _mod2pi(-beta + t2))))
    p2 = d * d - 2 + 2 * cab - 2 * d * (sa + sb)  # RSL
    if p2 >= -1e-10:
        p = math.sqrt(max(p2, 0.0))
        t2 = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        out.append(("RSL", (_mod2pi(alpha - t2), p, _mod2pi(beta - t2))))
    c = (6 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8  # RLR
    if abs(c) <= 1 + 1e-10:
        p = _mod2pi(TWO_PI - math.acos(max(-1.0, min(1.0, c))))
        t = _mod2pi(alpha - math.atan2(ca - cb, d - sa + sb) + p / 2)
        out.append(("RLR", (t, p, _mod2pi(alpha - beta - t + p))))
    c = (6 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8  # LRL
    if abs(c) <= 1 + 1e-10:
        p = _mod2pi(TWO_PI - math.acos(max(-1.0, min(1.0, c))))
        t = _mod2pi(-alpha - math.atan2(ca - cb, d + sa - sb) + p / 2)
        out.append(("LRL", (t, p, _mod2pi(beta - alpha - t + p))))
    return out


def _dubins_candidates(start: Pose, goal: Pose, radius: float) -> list[TurnPath]:
    """The Dubins words' paths, shortest first, not yet checked to arrive."""
    if not radius > 0:
        raise EdvrpError(f"turning_radius: {radius} must be positive for a Dubins path")
    dx, dy = goal.x - start.x, goal.y - start.y
    d = math.hypot(dx, dy) / radius
    th = math.atan2(dy, dx) if d > 0 else 0.0
    alpha, beta = _mod2pi(start.heading - th), _mod2pi(goal.heading - th)
    out = []
    for word, (t, p, q) in _dubins_words(alpha, beta, d):
        if p < 1e-7 and word[0] == word[2]:  # no middle piece: one arc, whose split the formula cannot see
            t, p, q = _mod2pi(t + q), 0.0, 0.0
        out.append(TurnPath(start, radius, tuple(Segment(c, 1, v * radius) for c, v in zip(word, (t, p, q)))))
    out.sort(key=lambda pth: pth.length)
    return out


def dubins_paths(start: Pose, goal: Pose, radius: float) -> list[TurnPath]:
    """Every Dubins word from ``start`` to ``goal`` with radius r that arrives, shortest first."""
    return [pth for pth in _dubins_candidates(start, goal, radius) if arrives(pth, goal)]


# -- Reeds-Shepp: with reversing -----------------------------------------------
#: rsplan's words per (radius, relative goal pose rounded to 1e-7): the lines of a field repeat poses
_RS_WORDS: dict[tuple[float, float, float, float], list[tuple[Segment, ...]]] = {}
_RS_CACHE_MAX = 200_000


def _rs_words(start: Pose, goal: Pose, radius: float) -> list[tuple[Segment, ...]]:
    """The segments of ``rsplan``'s 48 words (those of nonzero length), shortest first, cached by the goal
    pose relative to the start (each is checked to arrive by its user)."""
    c, s = math.cos(start.heading), math.sin(start.heading)
    dx, dy = goal.x - start.x, goal.y - start.y
    rel = (dx * c + dy * s, -dx * s + dy * c, _mod2pi(goal.heading - start.heading))
    key = (radius, *(round(v, 7) for v in rel))
    words = _RS_WORDS.get(key)
    if words is None:
        try:
            from rsplan import planner
        except ImportError:
            raise EdvrpError("reverse: Reeds-Shepp turns need the rsplan package (pip install 'rsplan>=1.0.10')"
                             ) from None

        raw = planner._solve_path((0.0, 0.0, 0.0), rel, radius, 1.0)
        raw.sort(key=lambda rp: rp.total_length)
        words, seen = [], set()
        for rp in raw:
            # rsplan drives |length| in its direction (a negative length is no sign)
            segs = tuple(Segment({"left": "L", "right": "R"}.get(sg.type, "S"), int(sg.direction),
                                 abs(float(sg.length))) for sg in rp.segments if abs(float(sg.length)) > 1e-12)
            tag = ("".join(f"{g.steer}{g.gear}" for g in segs), round(sum(g.length for g in segs), 9))
            if tag not in seen:
                seen.add(tag)
                words.append(segs)
        if len(_RS_WORDS) >= _RS_CACHE_MAX:
            _RS_WORDS.clear()
        _RS_WORDS[key] = words
    return words


def _rs_candidates(start: Pose, goal: Pose, radius: float) -> Iterator[TurnPath]:
    """``rsplan``'s 48 words' paths, shortest first, not yet checked to arrive (built one by one)."""
    if not radius > 0:
        raise EdvrpError(f"turning_radius: {radius} must be positive for a Reeds-Shepp path")
    for segs in _rs_words(start, goal, radius):
        yield TurnPath(start, radius, segs)


def reeds_shepp_paths(start: Pose, goal: Pose, radius: float) -> list[TurnPath]:
    """Every Reeds-Shepp word from ``start`` to ``goal`` (``rsplan``'s 48 formulas) that arrives, shortest
    first. Each is rebuilt from its segments and kept only when it reaches ``goal``."""
    return [pth for pth in _rs_candidates(start, goal, radius) if arrives(pth, goal)]


def _candidates(start: Pose, goal: Pose, radius: float, reverse: bool) -> Iterator[TurnPath]:
    """Candidates that arrive, shortest first: Dubins words, and with ``reverse`` the Reeds-Shepp words too
    (``rsplan`` keeps one path per word; the Dubins ones are among the forward words)."""
    streams: list[Iterable[TurnPath]] = [_dubins_candidates(start, goal, radius)]
    if reverse:
        streams.append(_rs_candidates(start, goal, radius))
    for path in heapq.merge(*streams, key=lambda pth: pth.length):
        if arrives(path, goal):
            yield path


def turn_paths(start: Pose, goal: Pose, radius: float, reverse: bool) -> list[TurnPath]:
    """The candidate paths that arrive, shortest first: Reeds-Shepp and Dubins words when the machine may
    ``reverse``, else Dubins words."""
    return list(_candidates(start, goal, radius, reverse))


def shortest_turn(start: Pose, goal: Pose, radius: float, reverse: bool = False,
                  inside: Callable[[np.ndarray], bool] | None = None,
                  longest: float = math.inf, ends_forward: bool = False) -> TurnPath | None:
    """The shortest candidate path shorter than ``longest`` whose sampled points all pass ``inside`` (every
    path when None); None when none does. A coarse sample (points r apart) rejects most misfits first;
    a :class:`PassableArea` then checks the fine polyline (points r/20 apart) chord by chord;
    ``ends_forward`` rejects paths that start or end reversing (out of a line or into it: through the
    crop, which ``inside`` would reject too).

    No path is shorter than the distance between the poses nor than :math:`r |\\Delta\\theta|` (the
    heading change wrapped to [-pi, pi]): when that bound reaches ``longest`` no word is built. After
    :data:`MAX_MISFITS` candidates that leave the area the search gives up (the longer words loop)."""
    bound = max(math.hypot(goal.x - start.x, goal.y - start.y),
                radius * _angle_gap(goal.heading, start.heading))
    if bound >= longest:
        return None
    misfits = 0
    for path in _candidates(start, goal, radius, reverse):
        if path.length >= longest:
            return None
        if inside is None:
            return path
        if ends_forward and (path.segments[0].gear < 0 or path.segments[-1].gear < 0):
            continue
        if inside(path.coarse_points()):
            fine = path.points()
            if inside.covers(fine) if isinstance(inside, PassableArea) else inside(fine):
                return path
        misfits += 1
        if misfits >= MAX_MISFITS:
            return None
    return None


# -- closed forms of the headland turns ----------------------------------------
def pi_turn_length(s: float, r: float) -> float:
    r"""Pi (U) turn between parallel lines :math:`s \ge 2r` apart: :math:`\pi r + (s - 2r)`."""
    if s < 2 * r - 1e-12:
        raise EdvrpError(f"pi turn: lines {s:g} m apart are closer than 2r = {2 * r:g} m")
    return math.pi * r + (s - 2 * r)


def omega_turn_length(s: float, r: float) -> float:
    r"""Omega turn between parallel lines :math:`s < 2r` apart (forward only):
    :math:`r(\pi + 4 \arccos\frac{s + 2r}{4r})`."""
    if s > 2 * r + 1e-12:
        raise EdvrpError(f"omega turn: lines {s:g} m apart are at least 2r = {2 * r:g} m apart")
    return r * (math.pi + 4 * math.acos(min(1.0, (s + 2 * r) / (4 * r))))


def fishtail_turn_length(s: float, r: float) -> float:
    r"""Fishtail (three-point) turn with reversing between lines :math:`s \le 2r` apart: :math:`\pi r`
    (forward arc t, reversing arc :math:`\pi - 2t`, forward arc t, :math:`t = \arccos\frac{2r - s}{4r}`)."""
    if s > 2 * r + 1e-12:
        raise EdvrpError(f"fishtail turn: lines {s:g} m apart are at least 2r = {2 * r:g} m apart")
    return math.pi * r


def headland_turn_length(s: float, r: float, reverse: bool = False) -> float:
    """The shortest level headland turn between parallel lines s apart: pi when s >= 2r, else omega
    (forward only) or fishtail (with reversing)."""
    if s >= 2 * r:
        return pi_turn_length(s, r)
    return fishtail_turn_length(s, r) if reverse else omega_turn_length(s, r)


def fishtail_path(start: Pose, s: float, r: float, left: bool = True) -> TurnPath:
    """The fishtail turn from ``start`` to the parallel line s <= 2r to its left (or right), heading back."""
    t = math.acos((2 * r - s) / (4 * r))
    a, b = ("L", "R") if left else ("R", "L")
    return TurnPath(start, r, (Segment(a, 1, r * t), Segment(b, -1, r * (math.pi - 2 * t)), Segment(a, 1, r * t)))


# -- on a farm -----------------------------------------------------------------
@dataclass(frozen=True)
class DrivableDistance:
    """The drivable d of one turn profile on a farm.

    ``distance`` (N, N, 2, 2); ``turns`` maps (i, a, j, b) to the headland turn used for that
    transition (every other transition is the road route); ``radius``, ``reverse`` its key.
    """

    radius: float
    reverse: bool
    distance: np.ndarray
    turns: dict[tuple[int, int, int, int], TurnPath]


def exit_pose(farm: Farm, i: int, a: int) -> Pose:
    """The pose leaving line i at entrance a: at the entrance, heading out of the line."""
    p, q = farm.lines[i - 1].entrances[a], farm.lines[i - 1].entrances[1 - a]
    return Pose(p[0], p[1], math.atan2(p[1] - q[1], p[0] - q[0]))


def entry_pose(farm: Farm, j: int, b: int) -> Pose:
    """The pose entering line j at entrance b: at the entrance, heading into the line."""
    p, q = farm.lines[j - 1].entrances[b], farm.lines[j - 1].entrances[1 - b]
    return Pose(p[0], p[1], math.atan2(q[1] - p[1], q[0] - p[0]))


class PassableArea:
    """The passable area of one field: the field minus the open working area (headland ring and boundary
    road), grown by ``tol``. Calling it tests points; :meth:`covers` tests a polyline exactly (every
    chord, not only its vertices: a crop corner cannot hide between two samples)."""

    def __init__(self, farm: Farm, field: int, tol: float = INSIDE_TOL) -> None:
        import shapely

        area = farm.fields[field]
        work = farm.working_areas[field]
        self.region = (area.difference(work) if not work.is_empty else area).buffer(tol, join_style="mitre")
        shapely.prepare(self.region)

    def __call__(self, pts: np.ndarray) -> bool:
        import shapely

        return bool(shapely.contains_xy(self.region, pts[:, 0], pts[:, 1]).all())

    def covers(self, pts: np.ndarray) -> bool:
        """True when the polyline through ``pts`` lies in the area."""
        import shapely

        return bool(self.region.covers(shapely.LineString(pts))) if len(pts) > 1 else self(pts)


def passable_test(farm: Farm, field: int, tol: float = INSIDE_TOL) -> PassableArea:
    """The :class:`PassableArea` of one field (a test ``inside(points) -> bool``)."""
    return PassableArea(farm, field, tol)


def check_headland(farm: Farm, machines: Sequence[Any], where: str = "machines",
                   label: Callable[[int], str] | None = None) -> None:
    """Every machine's turning radius fits the headland: r <= h (a turn out of a line, even onto the
    road, reaches r beyond the line's end). The error names the machine (``where[k] (name)``) and the
    first field with lines (``label(field)``, default ``fields[k]``)."""
    h = farm.headland
    first = min(ln.field for ln in farm.lines)
    name = label(first) if label is not None else f"fields[{first}]"
    for k, m in enumerate(machines):
        r = float(getattr(m, "turning_radius", 0.0))
        if r > h + 1e-9:
            raise EdvrpError(f"{where}[{k}] ({m.name}): turning_radius {r:g} m is wider than the {h:g} m headland "
                             f"of {name}: the machine cannot turn out of a line inside the field "
                             f"(a turn needs a headland of at least its radius; widen the headland or "
                             f"give a smaller radius)")


def _connectors(farm: Farm) -> tuple[np.ndarray, np.ndarray]:
    """Per entrance (N, 2): the graph node its connector leads to (the road) and the connector length;
    the depot and yards lead to themselves with length 0."""
    en = farm.entrance_nodes
    nbr: dict[int, tuple[int, float]] = {}
    for (u, v), kind in farm.graph.kinds.items():
        if kind == "connector":
            w = farm.graph.edges[(u, v)]
            nbr.setdefault(u, (v, w))
            nbr.setdefault(v, (u, w))
    gate = en.copy()
    length = np.zeros(en.shape, dtype=float)
    for i in range(1, farm.n_lines + 1):
        for a in (0, 1):
            q, w = nbr.get(int(en[i, a]), (int(en[i, a]), 0.0))
            gate[i, a], length[i, a] = q, w
    return gate, length


def road_route_distance(farm: Farm) -> np.ndarray:
    """``c[i, a] + g(q[i, a], q[j, b]) + c[j, b]``: out along the connector, the passable graph, in along
    the connector (N, N, 2, 2), exactly symmetric."""
    from instances.geometry.graph import distance_tensor

    gate, c = _connectors(farm)
    g = distance_tensor(farm.graph, gate)
    d = c[:, None, :, None] + g + c[None, :, None, :]
    d = np.minimum(d, d.transpose(1, 0, 3, 2))
    return d


def road_route_xy(farm: Farm, i: int, a: int, j: int, b: int) -> np.ndarray:
    """Polyline (K, 2) of the road route from entrance a of i to entrance b of j: out along i's connector,
    one shortest graph path between the connectors' road nodes, in along j's connector."""
    gate, _ = _connectors(farm)
    g = farm.graph
    nodes = g.path(int(gate[i, a]), int(gate[j, b]))
    head = [int(farm.entrance_nodes[i, a])] if gate[i, a] != farm.entrance_nodes[i, a] else []
    tail = [int(farm.entrance_nodes[j, b])] if gate[j, b] != farm.entrance_nodes[j, b] else []
    pts = [g.points[q] for q in head + nodes + tail]
    return np.array(pts, dtype=float)


def drivable_distance(farm: Farm, radius: float, reverse: bool = False) -> DrivableDistance:
    """The drivable d of machines with turning radius r and reversing flag (see the module docstring).

    r = 0 is :meth:`Farm.distance` itself. Otherwise every transition takes the road route,
    and a same-field, same-side transition the headland turn (one word, else two through a lane pose)
    when it is shorter and fits.
    """
    if radius == 0:
        return DrivableDistance(0.0, bool(reverse), farm.distance(), {})
    if not radius > 0 or not math.isfinite(radius):
        raise EdvrpError(f"turning_radius: {radius} must be a finite number >= 0")
    d = road_route_distance(farm)
    turns: dict[tuple[int, int, int, int], TurnPath] = {}
    by_field: dict[int, list[int]] = {}
    for ln in farm.lines:
        by_field.setdefault(ln.field, []).append(ln.id)
    for f, ids in by_field.items():
        inside = passable_test(farm, f)
        for a in (0, 1):
            for ii, i in enumerate(ids):
                start = exit_pose(farm, i, a)
                for j in ids[ii:]:  # j >= i; j -> i is the same curve driven backwards in time
                    path = shortest_turn(start, entry_pose(farm, j, a), radius, reverse, inside, d[i, j, a, a],
                                         ends_forward=True)
                    if path is None:
                        continue
                    d[i, j, a, a] = d[j, i, a, a] = path.length
                    turns[(i, a, j, a)] = path
        # transitions no single word fits: two words through a pose on the headland lane
        for a in (0, 1):
            for ii, i in enumerate(ids):
                for jj in range(ii, len(ids)):
                    j = ids[jj]
                    if (i, a, j, a) in turns:
                        continue
                    path = _via_lane(farm, ids[ii:jj + 1], a, radius, reverse, inside, d[i, j, a, a])
                    if path is not None:
                        d[i, j, a, a] = d[j, i, a, a] = path.length
                        turns[(i, a, j, a)] = path
    d.setflags(write=False)
    return DrivableDistance(float(radius), bool(reverse), d, turns)


#: at most this many lines (evenly spread between the two, both included) offer a lane pose
LANE_CANDIDATES = 3


def lane_poses(farm: Farm, k: int, a: int, toward: float, beyond: float = 0.0) -> list[Pose]:
    """Poses on the headland lane beside entrance a of line k: ``beyond`` plus half the headland out from
    the entrance, heading across the lines (sign ``toward`` of the left normal of k's exit heading) or
    along the nearest working-area edge, pointing the same way."""
    out = exit_pose(farm, k, a)
    h = farm.headland / 2 + beyond
    x, y = out.x + h * math.cos(out.heading), out.y + h * math.sin(out.heading)
    across = out.heading + (math.pi / 2 if toward >= 0 else -math.pi / 2)
    poses = [Pose(x, y, across)]
    area = farm.working_areas[farm.lines[k - 1].field]
    if not area.is_empty:
        ring = np.asarray(area.exterior.coords)
        p = np.array([out.x, out.y])
        seg = ring[1:] - ring[:-1]
        t = np.clip(np.einsum("ij,ij->i", p - ring[:-1], seg) / np.maximum(np.einsum("ij,ij->i", seg, seg),
                                                                           1e-12), 0, 1)
        e = int(np.argmin(np.hypot(*(ring[:-1] + t[:, None] * seg - p).T)))
        along = math.atan2(seg[e, 1], seg[e, 0])
        if math.cos(along - across) < 0:
            along += math.pi
        if _angle_gap(along, across) > 1e-6:
            poses.append(Pose(x, y, along))
    return poses


def _via_lane(farm: Farm, between: Sequence[int], a: int, radius: float, reverse: bool,
              inside: Callable[[np.ndarray], bool], longest: float) -> TurnPath | None:
    """The shortest two-word path from leaving ``between[0]`` to entering ``between[-1]`` (side a) through
    a lane pose (:func:`lane_poses`) of one of the lines between them, each word in the passable area;
    None unless shorter than ``longest``."""
    i, j = between[0], between[-1]
    start, goal = exit_pose(farm, i, a), entry_pose(farm, j, a)
    normal = start.heading + math.pi / 2
    lateral = (goal.x - start.x) * math.cos(normal) + (goal.y - start.y) * math.sin(normal)
    picks = sorted({between[round(q)] for q in np.linspace(0, len(between) - 1, min(LANE_CANDIDATES,
                                                                                      len(between)))})
    ux, uy = math.cos(start.heading), math.sin(start.heading)
    reach = {m: (farm.lines[m - 1].entrances[a][0] - start.x) * ux
             + (farm.lines[m - 1].entrances[a][1] - start.y) * uy for m in between}
    outer = max(reach.values())

    def least(p: Pose, q: Pose) -> float:  # no path from p to q is shorter
        return max(math.hypot(q.x - p.x, q.y - p.y), radius * _angle_gap(q.heading, p.heading))

    vias = []
    for k in picks:
        for toward in ((lateral,) if abs(lateral) > 1e-6 else (1.0, -1.0)):
            extra = outer - reach[k]
            for via in lane_poses(farm, k, a, toward) + (lane_poses(farm, k, a, toward, extra)
                                                         if extra > 1e-6 else []):
                vias.append((least(start, via) + least(via, goal), least(via, goal), via))
    vias.sort(key=lambda v: v[0])
    best: TurnPath | None = None
    for bound, rest, via in vias:
        if bound >= longest:
            break
        first = shortest_turn(start, via, radius, reverse, inside, longest - rest)
        if first is None:
            continue
        second = shortest_turn(via, goal, radius, reverse, inside, longest - first.length)
        if second is None:
            continue
        path = TurnPath(start, radius, first.segments + second.segments)
        if (path.segments[0].gear > 0 and path.segments[-1].gear > 0 and arrives(path, goal, 1e-5)
                and path.length < longest):
            best, longest = path, path.length
    return best


def reversed_path(path: TurnPath) -> TurnPath:
    r"""The same curve driven from its end to its start, the machine turned round: start at the end pose
    turned by :math:`\pi`, the segments in reverse order with the same gear and the other steering
    (a forward left arc driven the other way round, facing the other way, is a forward right arc)."""
    e = path.end()
    flip = {"L": "R", "R": "L", "S": "S"}
    return TurnPath(Pose(e.x, e.y, e.heading + math.pi), path.radius,
                    tuple(Segment(flip[s.steer], s.gear, s.length) for s in reversed(path.segments)))


def turn_keys(machines: Iterable[Any]) -> tuple[list[tuple[float, bool]], np.ndarray]:
    """The distinct (turning_radius, reverse) of a fleet in first-seen order and each machine's profile."""
    keys: list[tuple[float, bool]] = []
    mp = []
    for m in machines:
        key = (float(getattr(m, "turning_radius", 0.0)), bool(getattr(m, "reverse", False)))
        if key[0] == 0:
            key = (0.0, False)  # with r = 0 reversing changes nothing
        if key not in keys:
            keys.append(key)
        mp.append(keys.index(key))
    return keys, np.array(mp, dtype=np.int64)


def profile_distances(farm: Farm, keys: Sequence[tuple[float, bool]]) -> np.ndarray:
    """(P, N, N, 2, 2): the drivable d of each (turning_radius, reverse) in ``keys``."""
    return np.stack([farm.drivable(r, rev).distance for r, rev in keys])
