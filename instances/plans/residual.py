r"""Re-planning mid-operation: where every machine is at time T, the residual instance, the combined plan.

:func:`simulate` runs a plan to time T with the one evaluator's timing
(machine k leaves its start at :math:`r_k`, drives each idle leg at
:math:`v^v_k` and works each line at :math:`v^w_k`, :mod:`instances.evaluate`):

* a line whose work ends by T is **done**;
* an *available* machine working a line at T finishes it, and one driving an
  idle leg at T completes that leg and the line it leads to: that line is
  **committed** (at most one per machine); a machine driving home completes
  that leg. It is then free at the line's exit (or at its end) at time
  ``free_s`` >= T;
* an **unavailable** machine (broken down, called away) stops at T where it
  is; the line it was working on or driving to returns to the pool, to be
  redone whole; its done lines stay done;
* every line not done and not committed is in the **pool**: the lines still
  planned (of every machine) and the dropped ones.

:func:`residual_instance` cuts the residual instance out of the original: the
pool's lines renumbered 1..L' (``line_ids`` = their original ids), the depot
as node 0, and as yards the places where the available machines will be and
end: a machine free at the exit x of line p starts at a yard whose distances
are copied from the rows of (p, x) in d (the original's own yards are copied
the same way), ``ready_s`` = ``free_s`` - T (relative to T), ``end`` = its
original end. It is an ordinary ``edvrp-matrix/2`` instance: any method solves
it. :func:`carry_over` is the old plan continued: each available machine
keeps its remaining steps and the orphaned lines are inserted at their
cheapest place (a valid plan of the residual; the warm start of a replan).

:func:`merge` puts a plan of the residual back: per original machine its done
and committed steps then its new steps; it checks that every original line is
served exactly once across the done, committed and new parts, and gives the
combined values: idle metres, work, fuel of the done part (a stopped
machine's partial leg or line included; the work of a dropped line is
wasted) plus the new plan's, and per machine its finish time (T plus its
residual time; an available machine that gets no new work and is already
at its end keeps its own finish time; a stopped machine: when it stopped).
With no unavailable machine the combined values are the evaluator's values
of the merged plan on the original instance.

Times are absolute seconds of the plan (the same clock as the machines'
ready times): T = 0 is when the plan's time starts.

**Capacity** (refill stops, :mod:`instances.plans.refill`). A stop before line
i is part of line i's step: the machine drives from the previous exit to the
site, stays :math:`\tau_k`, drives on to line i and works it (the evaluator's
timing). The conventions at T:

* a machine's **load** (:attr:`MachineState.load`) is the capacity used since
  its last stop (or since it left, counting its ``start_load``) at the point
  where it is free: the committed line included;
* an *available* machine driving to a site, refilling there, or driving on
  from it at T completes the stop, the leg and the line: the stop is
  committed with the line, and the machine is free at the line's exit with
  that line's demand as its load;
* an *unavailable* machine stops where it is (``Stop.kind`` ``refill`` when it
  is at the site); the idle metres it drove are counted, the stop is not one
  of its plan's stops (its line returns to the pool);
* the residual instance keeps the pool's demands, every machine's capacity
  and stop time, ``start_load`` = its load at T, and the refill sites: the
  depot stays node 0 and every other site becomes a yard (copied like the
  start yards, after them);
* :func:`carry_over` keeps the order and entrances and places the stops
  optimally for it (:func:`~instances.plans.refill.refill_plan`; an orphaned
  line goes only to a machine that can take it); :func:`merge` keeps the stops
  done and committed before T and then the new plan's stops
  (:attr:`Combined.refills`) and checks every trip's load on the original
  instance.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from instances.errors import EdvrpError, InvalidSolution
from instances.evaluate import evaluate
from instances.formats.numbers import READY_MAX, number, show
from instances.instance import Instance
from instances.solution import Solution
from instances.solution import Stop as RefillStop
from instances.validate import check_loads, validate

Step = tuple[int, int]
Point = tuple[int, int]  # (node, entrance) of the original instance


@dataclass(frozen=True)
class Stop:
    """Where an unavailable machine stopped: ``fraction`` of the way from ``src`` to ``dst``.

    ``kind`` is ``idle`` (driving the shortest path from point ``src`` to ``dst``),
    ``work`` (on line ``src[0]``, from entrance ``src[1]`` to ``dst[1]``) or
    ``refill`` (at the refill site ``src`` = ``dst``, ``fraction`` of its stop time done).
    """

    kind: str
    src: Point
    dst: Point
    fraction: float


@dataclass(frozen=True)
class MachineState:
    """One machine at time T (see the module docstring).

    Attributes
    ----------
    machine, name : index and name in the original instance.
    available : bool
    done, committed : steps finished by T; the step finished after T by an available machine.
    planned : steps of its route not started at T (they go back to the pool).
    dropped : the line an unavailable machine was working on or driving to at T (None if none).
    position : (node, entrance) where it is free: a line's exit, its start (not yet left) or its end.
    free_s : when it is free there (available), when it stopped or finished (unavailable); absolute seconds.
    idle_m, work_m, fuel_l : what it did up to ``free_s`` (a stopped machine's partial leg or line included).
    started : whether it had left its start by T.
    stop : where an unavailable machine stopped mid-way (None when it had not left or had finished).
    load : capacity used since its last refill stop (or its start) where it is free (capacitated plans).
    refills : its refill stops (after, site) in its done + committed steps.
    """

    machine: int
    name: str
    available: bool
    done: tuple[Step, ...]
    committed: tuple[Step, ...]
    planned: tuple[Step, ...]
    dropped: int | None
    position: Point
    free_s: float
    idle_m: float
    work_m: float
    fuel_l: float
    started: bool
    stop: Stop | None = None
    load: float = 0.0
    refills: tuple[RefillStop, ...] = ()


@dataclass(frozen=True)
class Snapshot:
    """Every machine at time ``at`` (:func:`simulate`) and the pool of lines left to plan (original ids)."""

    at: float
    machines: tuple[MachineState, ...]
    pool: tuple[int, ...]

    @property
    def available(self) -> tuple[MachineState, ...]:
        return tuple(m for m in self.machines if m.available)

    @property
    def unavailable(self) -> tuple[MachineState, ...]:
        return tuple(m for m in self.machines if not m.available)

    def lines(self, part: str) -> list[int]:
        """Lines of ``part``: ``done``, ``committed`` or ``dropped``."""
        if part == "dropped":
            return [m.dropped for m in self.machines if m.dropped is not None]
        return [p for m in self.machines for p, _ in getattr(m, part)]


def check_at(at: Any, where: str = "--at") -> float:
    """T as a float: a finite number of seconds in [0, READY_MAX]."""
    return number(at, where, lo=0.0, hi=READY_MAX, unit="s")


def machine_indices(instance: Instance, names: Iterable[str], where: str = "--unavailable") -> list[int]:
    """Indices of the machines called ``names``; an unknown name is an :class:`EdvrpError`."""
    index = {m.name: k for k, m in enumerate(instance.machines)}
    out = []
    for name in names:
        if name not in index:
            known = ", ".join(list(index)[:8]) + (", ..." if len(index) > 8 else "")
            raise EdvrpError(f"{where}: {show(name)} is not a machine of {instance.name!r} ({known})")
        out.append(index[name])
    return sorted(set(out))


def simulate(instance: Instance, plan: Solution, at: float, unavailable: Iterable[int] = ()) -> Snapshot:
    """Run ``plan`` to time ``at`` (see the module docstring); ``unavailable``: machine indices stopped at T."""
    validate(instance, plan)
    T = check_at(at, "at")
    off = set(int(k) for k in unavailable)
    ll = instance.line_length
    q = instance.demand
    routes = list(plan.routes) + [()] * (instance.n_machines - len(plan.routes))
    states = []
    for k, route in enumerate(routes):
        m = instance.machines[k]
        d = instance.machine_distance(k)  # its own profile's legs
        vv, vw = m.idle_speed, m.work_speed
        tau = float(instance.refill_time[k])
        via = dict(plan.stops(k))
        load = float(instance.start_load[k])
        avail = k not in off
        t = float(m.ready_s)
        at_pt: Point = (m.start, 0)
        idle = work = 0.0
        done: list[Step] = []
        committed: list[Step] = []
        planned: list[Step] = []
        refills: list[RefillStop] = []
        dropped = None
        stop = None
        started = T >= t and (bool(route) or m.start != m.end)
        free = t
        finished = False
        for i, (p, e) in enumerate(route):
            site = via.get(i)
            if site is None:  # one leg from the last exit
                legs = [float(d[at_pt[0], p, at_pt[1], e])]
                reach = leave = t
            else:  # through the site: there, tau_k, on to the line
                legs = [float(d[at_pt[0], site, at_pt[1], 0]), float(d[site, p, 0, e])]
                reach = t + legs[0] / vv
                leave = reach + tau
            leg = sum(legs)
            arrive = leave + legs[-1] / vv
            end_t = arrive + ll[p] / vw
            if end_t <= T or (avail and T >= t):  # done by T, or (available) finishes stop, leg and line
                idle += leg
                work += ll[p]
                if site is not None:
                    refills.append((len(done) + len(committed), site))
                    load = 0.0
                load += float(q[p])
                (done if end_t <= T else committed).append((p, e))
                t, at_pt = end_t, (p, 1 - e)
                if end_t <= T:
                    continue
                planned = list(route[i + 1:])
                break
            if T < t:  # not started (T before its ready time)
                planned = list(route[i:])
                break
            # unavailable: stops at T; the line goes back to the pool
            dropped = p
            if site is not None and T < reach:
                frac = (T - t) / (reach - t) if reach > t else 1.0
                idle += frac * legs[0]
                stop = Stop("idle", at_pt, (site, 0), frac)
            elif site is not None and T < leave:
                idle += legs[0]
                stop = Stop("refill", (site, 0), (site, 0), (T - reach) / tau if tau > 0 else 1.0)
            elif T < arrive:
                frac = (T - leave) / (arrive - leave) if arrive > leave else 1.0
                idle += leg - legs[-1] + frac * legs[-1]
                stop = Stop("idle", at_pt if site is None else (site, 0), (p, e), frac)
            else:
                idle += leg
                frac = (T - arrive) / (end_t - arrive) if end_t > arrive else 1.0
                work += frac * ll[p]
                stop = Stop("work", (p, e), (p, 1 - e), frac)
            if site is not None and T >= leave:
                load = 0.0  # refilled before it stopped
            t = T
            planned = list(route[i + 1:])
            break
        else:
            finished = True
        if finished:  # every line done by T: the way to its end
            home = float(instance.empty_idle[k]) if not route else float(d[at_pt[0], m.end, at_pt[1], 0])
            back = t + home / vv
            if back <= T or (avail and T >= t):
                idle += home  # there by T, or (available) completes the leg
                t, at_pt = back, (m.end, 0)
            elif T >= t:  # unavailable, driving home at T: stops there
                frac = (T - t) / (back - t) if back > t else 1.0
                idle += frac * home
                stop = Stop("idle", at_pt, (m.end, 0), frac)
                t = T
        free = t if (avail or started) else 0.0
        if not avail and not started:
            idle = work = 0.0
        fuel = idle / vv * m.idle_fuel + work / vw * m.work_fuel
        states.append(MachineState(k, m.name, avail, tuple(done), tuple(committed), tuple(planned), dropped,
                                   at_pt, float(free), float(idle), float(work), float(fuel), bool(started), stop,
                                   float(load), tuple(refills)))
    taken = {p for s in states for p, _ in s.done + s.committed}
    pool = tuple(p for p in range(1, instance.n_lines + 1) if p not in taken)
    return Snapshot(T, tuple(states), pool)


@dataclass(frozen=True)
class Residual:
    """The residual instance of a :class:`Snapshot` and how it maps back to the original.

    Attributes
    ----------
    instance : Instance
        ``edvrp-matrix/2``: the pool's lines, the depot, the yards; available machines only.
    lines : tuple of int
        Original line id (index in the original instance) of residual line 1..L'.
    machines : tuple of int
        Original machine index of residual machine 0..M'-1.
    yards : tuple of (node, entrance)
        The original point that residual yard L'+1+y stands for.
    """

    instance: Instance
    lines: tuple[int, ...]
    machines: tuple[int, ...]
    yards: tuple[Point, ...]

    def point(self, node: int) -> Point:
        """The original (node, entrance) of residual node ``node`` (0 = the depot, or a yard)."""
        if node == 0:
            return (0, 0)
        return self.yards[node - self.instance.n_lines - 1]

    def original_route(self, route: Sequence[Step]) -> list[Step]:
        """A residual route in original line ids."""
        return [(self.lines[p - 1], e) for p, e in route]


def residual_instance(instance: Instance, snap: Snapshot, name: str | None = None) -> Residual:
    """The residual instance of ``snap`` (see the module docstring).

    Raises
    ------
    EdvrpError
        When no line is left to plan or no machine is available.
    """
    if not snap.pool:
        raise EdvrpError(f"--at {snap.at:g}: nothing left to re-plan: every line is done or committed by then")
    avail = snap.available
    if not avail:
        raise EdvrpError(f"--unavailable: every machine is unavailable; nobody is left for the "
                         f"{len(snap.pool)} remaining lines")
    pool = list(snap.pool)
    Lr = len(pool)
    points: list[Point] = []
    for s in avail:  # starts, then ends, in machine order; the depot stays node 0
        for pt in (s.position, (instance.machines[s.machine].end, 0)):
            if pt[0] != 0 and pt not in points:
                points.append(pt)
    sites = instance.refill_sites
    for site in sites or ():  # then the refill sites that are yards
        if site != 0 and (site, 0) not in points:
            points.append((site, 0))
    node_of = {pt: Lr + 1 + y for y, pt in enumerate(points)}
    orig = np.array([0] + pool + [p for p, _ in points], dtype=np.int64)
    ents = np.array([[0, 1]] * (Lr + 1) + [[x, x] for _, x in points], dtype=np.int64)
    pick = (orig[:, None, None, None], orig[None, :, None, None], ents[:, None, :, None], ents[None, :, None, :])
    d = instance.distance[pick]
    prof = None if instance.profile_distance is None else instance.profile_distance[(slice(None), *pick)]
    fleet = []
    for s in avail:
        m = instance.machines[s.machine]
        start = 0 if s.position[0] == 0 else node_of[s.position]
        end = 0 if m.end == 0 else node_of[(m.end, 0)]
        used = min(s.load, m.capacity) if m.capacity is not None else 0.0  # capacity used at T
        fleet.append(m.replace(start=start, end=end, ready_s=max(0.0, s.free_s - snap.at), start_load=used))
    ids = [instance.original_line(p) for p in pool]
    idx = np.array([0] + pool)
    meta = {"residual": {"of": instance.name, "at_s": snap.at,
                         "unavailable": [s.name for s in snap.unavailable],
                         "yards": [[int(p), int(x)] for p, x in points]}}
    demand = None if instance.line_demand is None else instance.demand[idx]
    rsites = None if sites is None else tuple(0 if v == 0 else node_of[(v, 0)] for v in sites)
    mp = None if prof is None else instance.profiles[[s.machine for s in avail]]
    res = Instance(name or f"{instance.name}-at-{snap.at:g}s", instance.line_length[idx], d, tuple(fleet),
                   instance.line_field[idx], instance.line_rank[idx], None, meta, ids, demand, rsites,
                   profile_distance=prof, machine_profile=mp)
    return Residual(res, tuple(pool), tuple(s.machine for s in avail), tuple(points))


def same_residual(a: Instance, b: Instance) -> bool:
    """Whether two residual instances agree: lines (original ids), machines (names, starts, ends), ready
    times and distances (to rounding: a residual read back from its file), and demands, capacities, start
    loads and refill sites."""
    def close(x: np.ndarray, y: np.ndarray) -> bool:
        return bool(np.array_equal(np.isinf(x), np.isinf(y)) and np.allclose(np.where(np.isinf(x), 0, x),
                                                                            np.where(np.isinf(y), 0, y),
                                                                            rtol=1e-9, atol=1e-9))

    loads_agree = ((a.line_demand is None) == (b.line_demand is None) and a.sites == b.sites
                   and a.demand.shape == b.demand.shape and close(a.demand, b.demand)
                   and close(a.capacity, b.capacity) and close(a.start_load, b.start_load)
                   and close(a.refill_time, b.refill_time))
    return (loads_agree and a.n_lines == b.n_lines and a.n_machines == b.n_machines
            and (a.line_ids.tolist() if a.line_ids is not None else None)
            == (b.line_ids.tolist() if b.line_ids is not None else None)
            and a.distance.shape == b.distance.shape and a.n_profiles == b.n_profiles
            and a.profiles.tolist() == b.profiles.tolist()
            and all(bool(np.allclose(a.profile_d(p), b.profile_d(p), rtol=1e-12, atol=1e-9))
                    for p in range(a.n_profiles))
            and [(m.name, m.start, m.end) for m in a.machines] == [(m.name, m.start, m.end) for m in b.machines]
            and bool(np.allclose(a.ready_s, b.ready_s, rtol=1e-9, atol=1e-9))
            and bool(np.allclose(a.distance, b.distance, rtol=1e-12, atol=1e-9)))


def residual_of(instance: Instance, plan: Solution, at: float, residual: Instance, where: str = "residual",
                plan_name: str = "the plan") -> tuple[Snapshot, Residual]:
    """The snapshot and residual of ``plan`` at ``at`` that ``residual`` (e.g. read back from the file
    ``edvrp replan`` wrote) is: the machines it lacks are the unavailable ones.

    Raises
    ------
    EdvrpError
        When ``residual`` is not the residual of ``plan`` at ``at`` (:func:`same_residual`); ``where``
        and ``plan_name`` name the two in the message.
    """
    T = check_at(at, "at")
    names = {m.name for m in residual.machines}
    off = machine_indices(instance, [m.name for m in instance.machines if m.name not in names], where)
    snap = simulate(instance, plan, T, off)
    res = residual_instance(instance, snap)
    if not same_residual(res.instance, residual):
        raise EdvrpError(f"{where}: is not the residual of {plan_name} at --at {T:g} (its lines, machines, ready "
                         f"times or distances differ); run edvrp replan with the same plan and time")
    return snap, res


def carry_over(instance: Instance, snap: Snapshot, residual: Residual, objective: str = "distance") -> Solution:
    """The old plan continued on the residual: each available machine keeps its remaining steps, the
    orphaned lines (dropped or planned for an unavailable machine) go to their cheapest place.

    On a capacitated residual an orphan goes only to a machine whose capacity takes it, and the stops
    are placed optimally for ``objective`` with the order and entrances kept
    (:func:`~instances.plans.refill.refill_plan`; the old stops of a machine fit its remaining lines,
    so its part costs no more than with them)."""
    from instances.plans.construct import insert_lines
    from instances.plans.refill import refill_plan

    rinst = residual.instance
    new = {p: i + 1 for i, p in enumerate(residual.lines)}
    routes = [[(new[p], e) for p, e in snap.machines[k].planned] for k in residual.machines]
    orphans = [new[p] for s in snap.unavailable for p in ([s.dropped] if s.dropped else []) + [q for q, _ in s.planned]]
    if not rinst.capacitated:
        routes = insert_lines(rinst, routes, orphans)
    else:
        for p in orphans:  # one by one, among the machines that can take it
            fit = [j for j in range(rinst.n_machines) if rinst.capacity[j] >= rinst.demand[p]]
            got = insert_lines(rinst, [routes[j] for j in fit], [p], machines=fit)
            for j, r in zip(fit, got):
                routes[j] = list(r)
    plan = Solution(tuple(tuple(r) for r in routes), method="carry-over", instance=rinst.name)
    return refill_plan(rinst, plan, objective, free_entrances=False)


@dataclass(frozen=True)
class Combined:
    """The plan as it will have been driven: the done and committed parts, then the new plan.

    ``routes`` (one per original machine: done + committed + new steps, in original line ids),
    ``values`` (distance, time, fuel of the whole operation) and per machine ``idle``, ``work``,
    ``time`` (finish, absolute seconds) and ``fuel``; ``refills`` the refill stops (after, site) of
    each route in original nodes (the done and committed ones, then the new plan's; ``()`` when there
    are none).
    """

    routes: tuple[tuple[Step, ...], ...]
    values: dict[str, float]
    idle: np.ndarray
    work: np.ndarray
    time: np.ndarray
    fuel: np.ndarray
    refills: tuple[tuple[RefillStop, ...], ...] = ()

    def solution(self, **meta: Any) -> Solution:
        """The combined plan as a :class:`Solution` of the original instance (``meta``: its other fields)."""
        return Solution(self.routes, refills=self.refills, **meta)


def merge(instance: Instance, snap: Snapshot, residual: Residual, new: Solution) -> Combined:
    """Combine the done and committed parts with ``new`` (a plan of the residual); see the module docstring.

    Raises
    ------
    InvalidSolution
        When ``new`` is not a valid plan of the residual instance, or an original line would not be served
        exactly once across the done, committed and new parts.
    """
    rinst = residual.instance
    ev = evaluate(rinst, new)
    routes: list[tuple[Step, ...]] = []
    M = instance.n_machines
    idle, work, time, fuel = np.zeros(M), np.zeros(M), np.zeros(M), np.zeros(M)
    where = {k: j for j, k in enumerate(residual.machines)}
    refills: list[tuple[RefillStop, ...]] = []
    for s in snap.machines:
        k = s.machine
        steps = list(s.done + s.committed)
        stops = list(s.refills)
        idle[k], work[k], fuel[k], time[k] = s.idle_m, s.work_m, s.fuel_l, s.free_s
        if s.available:
            j = where[k]
            r = new.routes[j] if j < len(new.routes) else ()
            stops += [(a + len(steps), residual.point(site)[0]) for a, site in new.stops(j)]
            steps += residual.original_route(r)
            idle[k] += ev.idle[j]
            work[k] += ev.work[j]
            fuel[k] += ev.fuel[j]
            m = rinst.machines[j]
            stays = not r and m.start == m.end and m.ready_s == 0.0  # nothing new, already at its end
            time[k] = s.free_s if stays else snap.at + ev.time[j]
        routes.append(tuple(steps))
        refills.append(tuple(stops))
    served: dict[int, int] = {}
    for k, r in enumerate(routes):
        for p, _ in r:
            if p in served:
                raise InvalidSolution(f"line {p} is served twice (machine {served[p] + 1} and machine {k + 1})")
            served[p] = k
    missing = [p for p in range(1, instance.n_lines + 1) if p not in served]
    if missing:
        raise InvalidSolution(f"line {missing[0]} is served by no part (done, committed or new)")
    combined = Combined(tuple(routes), {}, idle, work, time, fuel, tuple(refills) if any(refills) else ())
    check_loads(instance, combined.solution())  # every trip of the whole operation within its capacity
    values = {"distance": float(idle.sum()), "time": float(time.max()) if M else 0.0, "fuel": float(fuel.sum())}
    return dataclasses.replace(combined, values=values)


def summary(snap: Snapshot) -> dict[str, Any]:
    """Counts of the snapshot: done, committed, dropped and pool lines, available machines."""
    return {"at_s": snap.at, "done": len(snap.lines("done")), "committed": len(snap.lines("committed")),
            "dropped": len(snap.lines("dropped")), "pool": len(snap.pool),
            "available": [s.name for s in snap.available], "unavailable": [s.name for s in snap.unavailable]}


__all__ = ["Stop", "MachineState", "Snapshot", "Residual", "Combined", "simulate", "residual_instance",
           "carry_over", "merge", "summary", "check_at", "machine_indices", "residual_of", "same_residual"]
