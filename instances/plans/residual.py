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
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from instances.errors import EdvrpError, InvalidSolution
from instances.evaluate import evaluate
from instances.formats.numbers import READY_MAX, number, show
from instances.instance import Instance
from instances.solution import Solution
from instances.validate import validate

Step = tuple[int, int]
Point = tuple[int, int]  # (node, entrance) of the original instance


@dataclass(frozen=True)
class Stop:
    """Where an unavailable machine stopped: ``fraction`` of the way from ``src`` to ``dst``.

    ``kind`` is ``idle`` (driving the shortest path from point ``src`` to ``dst``)
    or ``work`` (on line ``src[0]``, from entrance ``src[1]`` to ``dst[1]``).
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
    d = instance.distance
    ll = instance.line_length
    routes = list(plan.routes) + [()] * (instance.n_machines - len(plan.routes))
    states = []
    for k, route in enumerate(routes):
        m = instance.machines[k]
        vv, vw = m.idle_speed, m.work_speed
        avail = k not in off
        t = float(m.ready_s)
        at_pt: Point = (m.start, 0)
        idle = work = 0.0
        done: list[Step] = []
        committed: list[Step] = []
        planned: list[Step] = []
        dropped = None
        stop = None
        started = T >= t and (bool(route) or m.start != m.end)
        free = t
        finished = False
        for i, (p, e) in enumerate(route):
            leg = float(d[at_pt[0], p, at_pt[1], e])
            arrive = t + leg / vv
            end_t = arrive + ll[p] / vw
            if end_t <= T:  # done by T
                idle += leg
                work += ll[p]
                done.append((p, e))
                t, at_pt = end_t, (p, 1 - e)
                continue
            if T < t:  # not started (T before its ready time)
                planned = list(route[i:])
                break
            if avail:  # finishes the leg and the line after T
                idle += leg
                work += ll[p]
                committed.append((p, e))
                t, at_pt = end_t, (p, 1 - e)
            else:  # stops at T; the line goes back to the pool
                dropped = p
                if T < arrive:
                    frac = (T - t) / (arrive - t) if arrive > t else 1.0
                    idle += frac * leg
                    stop = Stop("idle", at_pt, (p, e), frac)
                else:
                    idle += leg
                    frac = (T - arrive) / (end_t - arrive) if end_t > arrive else 1.0
                    work += frac * ll[p]
                    stop = Stop("work", (p, e), (p, 1 - e), frac)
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
                                   at_pt, float(free), float(idle), float(work), float(fuel), bool(started), stop))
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
    node_of = {pt: Lr + 1 + y for y, pt in enumerate(points)}
    orig = np.array([0] + pool + [p for p, _ in points], dtype=np.int64)
    ents = np.array([[0, 1]] * (Lr + 1) + [[x, x] for _, x in points], dtype=np.int64)
    d = instance.distance[orig[:, None, None, None], orig[None, :, None, None],
                          ents[:, None, :, None], ents[None, :, None, :]]
    fleet = []
    for s in avail:
        m = instance.machines[s.machine]
        start = 0 if s.position[0] == 0 else node_of[s.position]
        end = 0 if m.end == 0 else node_of[(m.end, 0)]
        fleet.append(m.replace(start=start, end=end, ready_s=max(0.0, s.free_s - snap.at)))
    ids = [instance.original_line(p) for p in pool]
    idx = np.array([0] + pool)
    meta = {"residual": {"of": instance.name, "at_s": snap.at,
                         "unavailable": [s.name for s in snap.unavailable],
                         "yards": [[int(p), int(x)] for p, x in points]}}
    res = Instance(name or f"{instance.name}-at-{snap.at:g}s", instance.line_length[idx], d, tuple(fleet),
                   instance.line_field[idx], instance.line_rank[idx], None, meta, ids)
    return Residual(res, tuple(pool), tuple(s.machine for s in avail), tuple(points))


def same_residual(a: Instance, b: Instance) -> bool:
    """Whether two residual instances agree: lines (original ids), machines (names, starts, ends), ready
    times and distances (to rounding: a residual read back from its file)."""
    return (a.n_lines == b.n_lines and a.n_machines == b.n_machines
            and (a.line_ids.tolist() if a.line_ids is not None else None)
            == (b.line_ids.tolist() if b.line_ids is not None else None)
            and a.distance.shape == b.distance.shape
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


def carry_over(instance: Instance, snap: Snapshot, residual: Residual) -> Solution:
    """The old plan continued on the residual: each available machine keeps its remaining steps, the
    orphaned lines (dropped or planned for an unavailable machine) go to their cheapest place."""
    from instances.plans.construct import insert_lines

    new = {p: i + 1 for i, p in enumerate(residual.lines)}
    routes = [[(new[p], e) for p, e in snap.machines[k].planned] for k in residual.machines]
    orphans = [new[p] for s in snap.unavailable for p in ([s.dropped] if s.dropped else []) + [q for q, _ in s.planned]]
    routes = insert_lines(residual.instance, routes, orphans)
    return Solution(tuple(tuple(r) for r in routes), method="carry-over", instance=residual.instance.name)


@dataclass(frozen=True)
class Combined:
    """The plan as it will have been driven: the done and committed parts, then the new plan.

    ``routes`` (one per original machine: done + committed + new steps, in original line ids),
    ``values`` (distance, time, fuel of the whole operation) and per machine ``idle``, ``work``,
    ``time`` (finish, absolute seconds) and ``fuel``.
    """

    routes: tuple[tuple[Step, ...], ...]
    values: dict[str, float]
    idle: np.ndarray
    work: np.ndarray
    time: np.ndarray
    fuel: np.ndarray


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
    for s in snap.machines:
        k = s.machine
        steps = list(s.done + s.committed)
        idle[k], work[k], fuel[k], time[k] = s.idle_m, s.work_m, s.fuel_l, s.free_s
        if s.available:
            j = where[k]
            r = new.routes[j] if j < len(new.routes) else ()
            steps += residual.original_route(r)
            idle[k] += ev.idle[j]
            work[k] += ev.work[j]
            fuel[k] += ev.fuel[j]
            m = rinst.machines[j]
            stays = not r and m.start == m.end and m.ready_s == 0.0  # nothing new, already at its end
            time[k] = s.free_s if stays else snap.at + ev.time[j]
        routes.append(tuple(steps))
    served: dict[int, int] = {}
    for k, r in enumerate(routes):
        for p, _ in r:
            if p in served:
                raise InvalidSolution(f"line {p} is served twice (machine {served[p] + 1} and machine {k + 1})")
            served[p] = k
    missing = [p for p in range(1, instance.n_lines + 1) if p not in served]
    if missing:
        raise InvalidSolution(f"line {missing[0]} is served by no part (done, committed or new)")
    values = {"distance": float(idle.sum()), "time": float(time.max()) if M else 0.0, "fuel": float(fuel.sum())}
    return Combined(tuple(routes), values, idle, work, time, fuel)


def summary(snap: Snapshot) -> dict[str, Any]:
    """Counts of the snapshot: done, committed, dropped and pool lines, available machines."""
    return {"at_s": snap.at, "done": len(snap.lines("done")), "committed": len(snap.lines("committed")),
            "dropped": len(snap.lines("dropped")), "pool": len(snap.pool),
            "available": [s.name for s in snap.available], "unavailable": [s.name for s in snap.unavailable]}


__all__ = ["Stop", "MachineState", "Snapshot", "Residual", "Combined", "simulate", "residual_instance",
           "carry_over", "merge", "summary", "check_at", "machine_indices", "residual_of", "same_residual"]
