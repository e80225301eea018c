r"""The evaluator's timeline of a plan: what each machine does when, and where it is at time t.

Machine k leaves its start :math:`\sigma_k` at its ready time :math:`r_k` and runs
its route's events one after the other, with exactly the evaluator's timing
(:mod:`instances.evaluate`):

* an **idle** leg of :math:`d` metres (``d[i, j, a, b]``, from the exit of the
  last line, its start or a refill site, to the next entrance) takes
  :math:`d / v^v_k` seconds;
* a **work** event drives line p from its entrance e to :math:`1 - e`,
  :math:`l_p / v^w_k` seconds;
* a **refill** stop at site r (capacitated plans, :attr:`Solution.refills`)
  takes :math:`\tau_k` seconds: the leg before line :math:`p_{i+1}` becomes
  :math:`p_i \to r`, the stop, :math:`r \to p_{i+1}`.

The machine's last event ends at the evaluator's :math:`t_k = r_k + s_k / v^v_k +
w_k / v^w_k + n^r_k \tau_k` (to rounding: the times are summed event by event
in the order :func:`instances.plans.residual.simulate` sums them, so a
timeline and a snapshot agree exactly). An empty route drives its start to
its end (:attr:`Instance.empty_idle`; nothing when they are one node).

**Positions.** On a farm (:attr:`Instance.farm`) every event has a polyline:
an idle leg the way the machine drives it between its two points
(:meth:`Farm.transition_xy`: the shortest passable path, or for a machine
with a turning radius its headland turn's curve, as
:func:`instances.plotting.render.render` draws it), a work event its line's two entrances, a refill stop its site. At
time t within an event of duration :math:`\Delta` starting at :math:`t_0`
the machine is the fraction :math:`(t - t_0) / \Delta` of the way along the
polyline's length (a constant speed along the drawn path); before its first
event it is at its start, after the last at its end, and a machine stopped by
a breakdown (:func:`replan_timeline`) stays where it stopped.

:func:`replan_timeline` is the timeline of a re-plan: per machine the part of
the original plan done and committed by T (cut at T for a machine that stops
there), then the new plan of the residual instance in original lines and
points, T seconds later.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.instance import Instance
from instances.solution import Solution

Point = tuple[int, int]  # (node, entrance)

#: The kinds of events.
IDLE, WORK, REFILL = "idle", "work", "refill"


@dataclass(frozen=True, eq=False)
class Event:
    """One thing a machine does from ``start_s`` to ``end_s`` (seconds of the plan).

    Attributes
    ----------
    kind : ``idle`` (driving between points), ``work`` (working ``line``) or ``refill`` (stopped at ``site``).
    start_s, end_s : float
    src, dst : (node, entrance) where it starts and ends (original nodes of the farm).
    line : the line worked (work), the line the leg leads to (idle; None for the way to the end or to a site).
    site : the refill site (refill; and the idle leg leading to it), else None.
    metres : the evaluator's metres of the event (d of the leg, the line's length; 0 for a stop).
    path : (K, 2) polyline on the farm (None without geometry).
    """

    kind: str
    start_s: float
    end_s: float
    src: Point
    dst: Point
    line: int | None = None
    site: int | None = None
    metres: float = 0.0
    path: np.ndarray | None = None

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


@dataclass(frozen=True, eq=False)
class MachineTimeline:
    """One machine's events and totals (the evaluator's idle and work metres, time and fuel).

    ``start``/``end`` are its start and end points, ``ready_s`` when it leaves, ``finish_s`` its time
    :math:`t_k` (the re-plan's combined time), ``stopped_s`` when a breakdown stopped it (None: it did not
    stop), ``lines`` the number of lines it works and ``stops`` its refill stops.
    """

    machine: int
    name: str
    events: tuple[Event, ...]
    start: Point
    end: Point
    ready_s: float
    finish_s: float
    idle_m: float
    work_m: float
    fuel_l: float
    lines: int
    stops: int
    stopped_s: float | None = None
    start_xy: tuple[float, float] | None = None
    end_xy: tuple[float, float] | None = None

    def event_at(self, t: float) -> Event | None:
        """The event running at time t (the first one when t is where two meet); None outside them."""
        for ev in self.events:
            if ev.start_s <= t <= ev.end_s:
                return ev
        return None

    def position(self, t: float) -> tuple[float, float]:
        """(x, y) on the farm at time t (see the module docstring).

        Raises
        ------
        EdvrpError
            Without geometry (a matrix instance).
        """
        if self.start_xy is None or self.end_xy is None:
            raise EdvrpError("timeline: positions need a farm (the instance has distances only)")
        if not self.events or t <= self.events[0].start_s:
            return self.start_xy
        last = self.events[-1]
        if t >= last.end_s:
            return _at(last, 1.0)
        for ev in self.events:
            if t <= ev.end_s:
                if t < ev.start_s:  # between events (never in a plan's own timeline: they meet)
                    return _at(ev, 0.0)
                return _at(ev, (t - ev.start_s) / ev.duration_s if ev.duration_s > 0 else 1.0)
        return _at(last, 1.0)


@dataclass(frozen=True, eq=False)
class Timeline:
    """The timeline of a plan: one :class:`MachineTimeline` per machine; ``at`` the re-plan time (or None)."""

    instance: str
    machines: tuple[MachineTimeline, ...]
    at: float | None = None
    geometry: bool = False

    @property
    def makespan(self) -> float:
        """The largest finish time t_P."""
        return max((m.finish_s for m in self.machines), default=0.0)

    def positions(self, t: float) -> list[tuple[float, float]]:
        """Every machine's (x, y) at time t."""
        return [m.position(t) for m in self.machines]


def point_along(path: np.ndarray, fraction: float) -> tuple[float, float]:
    """The point ``fraction`` (clipped to [0, 1]) of the way along polyline ``path`` (K, 2) by length."""
    f = min(max(float(fraction), 0.0), 1.0)
    if len(path) == 1:
        return float(path[0, 0]), float(path[0, 1])
    seg = np.hypot(*np.diff(path, axis=0).T)
    total = float(seg.sum())
    if total <= 0:
        return float(path[0, 0]), float(path[0, 1])
    cum = np.cumsum(seg)
    target = f * total
    i = min(int(np.searchsorted(cum, target)), seg.size - 1)
    u = (target - (cum[i] - seg[i])) / seg[i] if seg[i] > 0 else 0.0
    xy = path[i] + u * (path[i + 1] - path[i])
    return float(xy[0]), float(xy[1])


def _at(ev: Event, fraction: float) -> tuple[float, float]:
    if ev.path is None:
        raise EdvrpError("timeline: positions need a farm (the instance has distances only)")
    return point_along(ev.path, fraction)


class _Geometry:
    """Polylines of events on a farm (or none); legs are cached per pair of points and way of turning."""

    def __init__(self, farm) -> None:
        self.farm = farm
        self._memo: dict[tuple[Point, Point, tuple[float, bool]], np.ndarray] = {}

    def xy(self, pt: Point) -> tuple[float, float] | None:
        if self.farm is None:
            return None
        x, y = self.farm.entrance_xy(pt[0], pt[1])
        return float(x), float(y)

    def leg(self, a: Point, b: Point, turn: tuple[float, bool] = (0.0, False)) -> np.ndarray | None:
        """The leg from a to b as a machine turning as ``turn`` = (turning radius, reverse) drives it
        (:meth:`Farm.transition_xy`: a headland turn's curve, else the passable path)."""
        if self.farm is None:
            return None
        key = (a, b, turn)
        if key not in self._memo:
            self._memo[key] = self.farm.transition_xy(a[0], a[1], b[0], b[1], *turn)
        return self._memo[key]

    def work(self, p: int, e: int) -> np.ndarray | None:
        if self.farm is None:
            return None
        return np.array([self.farm.entrance_xy(p, e), self.farm.entrance_xy(p, 1 - e)], dtype=float)

    def site(self, pt: Point) -> np.ndarray | None:
        xy = self.xy(pt)
        return None if xy is None else np.array([xy], dtype=float)


def _identity(pt: Point) -> Point:
    return pt


def route_events(instance: Instance, k: int, route: Sequence[tuple[int, int]], stops: Sequence[tuple[int, int]],
                 geometry: _Geometry | None = None, *, to_original: Callable[[Point], Point] = _identity,
                 offset_s: float = 0.0, home: bool = True) -> list[Event]:
    """The events of machine k driving ``route`` with refill ``stops`` on ``instance`` (see the module docstring).

    Times start at ``offset_s`` + the machine's ready time. ``to_original`` maps the instance's points to
    the farm's (a residual instance's lines and yards back to the original's); ``home``: end with the way
    to the machine's end node.
    """
    geo = geometry or _Geometry(None)
    d = instance.machine_distance(k)  # its own profile's legs where machines turn differently
    m = instance.machines[k]
    turn = (float(m.turning_radius), bool(m.reverse))
    ll = instance.line_length
    vv = float(instance.idle_speed[k])
    vw = float(instance.work_speed[k])
    tau = float(instance.refill_time[k])
    start = (int(instance.start_node[k]), 0)
    end = (int(instance.end_node[k]), 0)
    via = dict(stops)
    t = offset_s + float(instance.ready_s[k])
    at = start
    out: list[Event] = []

    def idle(a: Point, b: Point, t0: float, metres: float, line: int | None = None,
             site: int | None = None) -> float:
        t1 = t0 + metres / vv
        oa, ob = to_original(a), to_original(b)
        out.append(Event(IDLE, t0, t1, oa, ob, line, site, metres, geo.leg(oa, ob, turn)))
        return t1

    for i, (p, e) in enumerate(route):
        site = via.get(i)
        op = to_original((p, e))[0]
        if site is None:
            leg = float(d[at[0], p, at[1], e])
            t = idle(at, (p, e), t, leg, op)
        else:
            s = (site, 0)
            t = idle(at, s, t, float(d[at[0], site, at[1], 0]), None, to_original(s)[0])
            os_ = to_original(s)
            out.append(Event(REFILL, t, t + tau, os_, os_, None, os_[0], 0.0, geo.site(os_)))
            t = idle(s, (p, e), t + tau, float(d[site, p, 0, e]), op)
        t1 = t + ll[p] / vw
        oe = to_original((p, e))
        out.append(Event(WORK, t, float(t1), oe, (oe[0], 1 - oe[1]), oe[0], None, float(ll[p]), geo.work(*oe)))
        t = float(t1)
        at = (p, 1 - e)
    if home:
        if route:
            idle(at, end, t, float(d[at[0], end[0], at[1], 0]))
        elif start != end:
            idle(start, end, t, float(instance.empty_idle[k]))
    return out


def timeline(instance: Instance, solution: Solution) -> Timeline:
    """The timeline of ``solution`` on ``instance`` (validated and scored by the evaluator)."""
    ev = evaluate(instance, solution)
    geo = _Geometry(instance.farm)
    routes = list(solution.routes) + [()] * (instance.n_machines - len(solution.routes))
    out = []
    for k, route in enumerate(routes):
        m = instance.machines[k]
        events = route_events(instance, k, route, solution.stops(k), geo)
        start, end = (m.start, 0), (m.end, 0)
        out.append(MachineTimeline(k, m.name, tuple(events), start, end, float(m.ready_s), float(ev.time[k]),
                                   float(ev.idle[k]), float(ev.work[k]), float(ev.fuel[k]), len(route),
                                   len(solution.stops(k)), None, geo.xy(start), geo.xy(end)))
    return Timeline(instance.name, tuple(out), None, instance.farm is not None)


def _cut(ev: Event, t: float) -> Event:
    """``ev`` stopped at time t (start_s <= t <= end_s): its path up to where the machine is at t."""
    f = (t - ev.start_s) / ev.duration_s if ev.duration_s > 0 else 1.0
    path = ev.path
    if path is not None and ev.kind != REFILL:
        x, y = point_along(path, f)
        seg = np.hypot(*np.diff(path, axis=0).T) if len(path) > 1 else np.zeros(0)
        keep = int(np.searchsorted(np.cumsum(seg), f * float(seg.sum()), side="right")) + 1 if seg.size else 1
        path = np.vstack([path[:keep], [[x, y]]])
    return Event(ev.kind, ev.start_s, t, ev.src, ev.dst, ev.line, ev.site, ev.metres * f, path)


def replan_timeline(instance: Instance, plan: Solution, snapshot, residual, new: Solution) -> Timeline:
    """The timeline of a re-plan (:mod:`instances.plans.residual`): the events of ``plan`` done and committed
    by T (``snapshot``), then ``new`` (a plan of ``residual.instance``) from T, in the original's lines and
    points; an unavailable machine's events end where it stopped at T.

    Each machine's totals and finish time are :func:`~instances.plans.residual.merge`'s combined values.
    """
    from instances.plans.residual import merge

    combined = merge(instance, snapshot, residual, new)
    rinst = residual.instance
    geo = _Geometry(instance.farm)
    T = float(snapshot.at)
    where = {k: j for j, k in enumerate(residual.machines)}
    n_lines = rinst.n_lines

    def to_original(pt: Point) -> Point:
        node, e = pt
        if 1 <= node <= n_lines:
            return residual.lines[node - 1], e
        return residual.point(node)

    out = []
    for s in snapshot.machines:
        k = s.machine
        m = instance.machines[k]
        route = plan.routes[k] if k < len(plan.routes) else ()
        stopped = None
        n_new = 0
        if s.available:  # its done and committed lines (and the way to its end when it was there by T), then new
            done = s.done + s.committed
            home = not done[len(s.done):] and not s.planned and s.position == (m.end, 0) and (route or m.start != m.end)
            events = route_events(instance, k, done, s.refills, geo, home=bool(home))
            j = where[k]
            r = new.routes[j] if j < len(new.routes) else ()
            n_new = len(r)
            events += route_events(rinst, j, r, new.stops(j), geo, to_original=to_original, offset_s=T)
        else:  # the original plan up to T, the event running at T cut where it stopped
            full = route_events(instance, k, route, plan.stops(k), geo)
            events = [ev for ev in full if ev.end_s <= T]
            running = [ev for ev in full if ev.start_s < T < ev.end_s]
            if running:
                events.append(_cut(running[0], T))
            stopped = T if s.started else None
        out.append(MachineTimeline(k, m.name, tuple(events), (m.start, 0), (m.end, 0), float(m.ready_s),
                                   float(combined.time[k]), float(combined.idle[k]), float(combined.work[k]),
                                   float(combined.fuel[k]), len(s.done) + len(s.committed) + n_new,
                                   len(combined.refills[k]) if combined.refills else 0, stopped,
                                   geo.xy((m.start, 0)), geo.xy((m.end, 0))))
    return Timeline(instance.name, tuple(out), T, instance.farm is not None)


__all__ = ["Event", "MachineTimeline", "Timeline", "timeline", "replan_timeline", "route_events", "point_along",
           "IDLE", "WORK", "REFILL"]
