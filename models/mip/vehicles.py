r"""The model vehicles of every MIP: cost rates, the fuel reduction, identical-machine groups.

A *model vehicle* k has an idle cost :math:`\alpha_k` per metre, a work cost
:math:`\beta_k` per metre of line and a route capacity :math:`R_k` (how many
routes may leave the depot):

* distance: one vehicle with :math:`\alpha=1, \beta=0` and :math:`R = 1` when d
  obeys the triangle inequality (merging two routes never adds idle distance,
  so one route is optimal), else :math:`R = \min(M, L)` (idle distance does not
  depend on the machine, so the routes need no machine index);
* fuel: :math:`\alpha_k = c^v_k / v^v_k`, :math:`\beta_k = c^w_k / v^w_k`, one
  vehicle per machine; under the triangle inequality a machine whose
  :math:`(\alpha, \beta)` is dominated by (or equal to) another's is dropped
  (appending its route to the dominating machine's never costs more fuel);
* time: :math:`\alpha_k = 1/v^v_k`, :math:`\beta_k = 1/v^w_k`, one vehicle per
  machine (every machine can shorten the makespan).

Vehicles with identical :math:`(\alpha, \beta)` (and the same start, end
and, for the makespan, ready time) form a group; the models order a group's
routes by their lowest line (symmetry breaking), which :func:`vehicle_routes`
applies to a plan.

When the machines do not all start and end at the depot (yards), the
shortcuts above do not hold: merging two routes or handing a route to
another machine changes where it starts and ends. Every objective then has
one vehicle per machine (distance: :math:`\alpha = 1, \beta = 0`) and no
machine is dropped; so it is when machines drive different distance profiles
(:attr:`Instance.has_profiles`; a group then also shares the profile).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from instances.instance import Instance
from instances.objectives import parse_objective

Route = list[tuple[int, int]]


@dataclass(frozen=True)
class Vehicle:
    """One vehicle of a model: its cost rates and the machine it stands for."""

    alpha: float
    beta: float
    capacity: int
    machine: int | None  # instance machine index; None = the aggregated distance vehicle
    group: int = 0       # identical vehicles share a group
    rank: int = 0        # position inside the group


def fuel_dominators(instance: Instance) -> list[int]:
    """For each machine, the kept machine whose route absorbs it under the triangle inequality.

    Machine k is dropped when some machine j has alpha_j <= alpha_k and
    beta_j <= beta_k (ties broken by index); it maps to a kept machine that
    dominates it. Kept machines map to themselves.
    """
    a = instance.idle_fuel / instance.idle_speed
    b = instance.work_fuel / instance.work_speed
    M = instance.n_machines

    def dominates(j: int, k: int) -> bool:
        if a[j] <= a[k] and b[j] <= b[k]:
            return (a[j], b[j], j) < (a[k], b[k], k)
        return False

    kept = [k for k in range(M) if not any(dominates(j, k) for j in range(M) if j != k)]
    out = []
    for k in range(M):
        if k in kept:
            out.append(k)
        else:
            out.append(min((j for j in kept if a[j] <= a[k] and b[j] <= b[k]), key=lambda j: (a[j] + b[j], j)))
    return out


def _group(keys: list[tuple]) -> tuple[list[int], list[int]]:
    """Group equal keys: (group id, rank inside the group) per entry."""
    groups: dict[tuple, int] = {}
    gid, rank = [], []
    count: dict[int, int] = {}
    for key in keys:
        g = groups.setdefault(key, len(groups))
        gid.append(g)
        rank.append(count.get(g, 0))
        count[g] = count.get(g, 0) + 1
    return gid, rank


def make_vehicles(instance: Instance, objective: str, triangle: bool) -> tuple[list[Vehicle], str]:
    """The model vehicles for an objective (see the module docstring) and a note saying how."""
    objective = parse_objective(objective)
    M, L = instance.n_machines, instance.n_lines
    depot = instance.at_depot and not instance.has_profiles  # profiles: every machine drives its own d
    if objective == "distance" and depot:
        if triangle:
            return [Vehicle(1.0, 0.0, 1, None)], "distance: one route (triangle inequality holds)"
        return [Vehicle(1.0, 0.0, min(M, L), None)], f"distance: up to {min(M, L)} routes, machine-free"
    if objective == "distance":
        a = np.ones(M)
        b = np.zeros(M)
        machines = list(range(M))
        note = "distance: one route per machine (machines start or end at yards)"
    elif objective == "fuel":
        a = instance.idle_fuel / instance.idle_speed
        b = instance.work_fuel / instance.work_speed
        machines = list(range(M))
        note = "fuel: all machines" + ("" if depot else " (machines start or end at yards)")
        if triangle and depot:
            dom = fuel_dominators(instance)
            machines = [k for k in range(M) if dom[k] == k]
            note = f"fuel: {len(machines)} of {M} machines (dominated rates dropped, triangle inequality holds)"
    else:
        a = 1.0 / instance.idle_speed
        b = 1.0 / instance.work_speed
        machines = list(range(M))
        note = "time: all machines"
    keys = [(float(a[k]), float(b[k])) if instance.paper_case and not instance.has_profiles else
            (float(a[k]), float(b[k]), int(instance.start_node[k]), int(instance.end_node[k]),
             float(instance.ready_s[k]) if objective == "time" else 0.0, instance.profile_of(k)) for k in machines]
    gid, rank = _group(keys)
    vs = [Vehicle(float(a[k]), float(b[k]), 1, k, g, r) for k, g, r in zip(machines, gid, rank)]
    return vs, note


def vehicle_routes(instance: Instance, objective: str, vehicles: Sequence[Vehicle], routes: Sequence[Sequence],
                   orient: Callable[[Route], Route] | None = None) -> list[Route]:
    """Map a plan (one route per instance machine) onto machine-indexed vehicles, one route each.

    A machine dropped by the fuel reduction hands its route to its dominator
    (appended); within a group of identical vehicles the routes are sorted by
    their lowest line (empty last), as the symmetry constraints require;
    ``orient`` (optional) turns a route into the orientation a model wants.
    """
    kept = [vk.machine for vk in vehicles]
    M = instance.n_machines
    dom = fuel_dominators(instance) if parse_objective(objective) == "fuel" and len(vehicles) < M else list(range(M))
    by_machine: dict[int, Route] = {}
    for m, r in enumerate(routes):
        by_machine.setdefault(dom[m], []).extend(tuple(s) for s in r)
    out: list[Route] = [[] for _ in vehicles]
    groups: dict[int, list[int]] = {}
    for v, vk in enumerate(vehicles):
        groups.setdefault(vk.group, []).append(v)
    for vs in groups.values():
        rs = [list(by_machine.get(kept[v], [])) for v in vs]  # type: ignore[arg-type]
        if orient is not None:
            rs = [orient(r) for r in rs]
        rs.sort(key=lambda r: min(p for p, _ in r) if r else 10**9)
        for v, r in zip(sorted(vs, key=lambda v: vehicles[v].rank), rs):
            out[v] = r
    return out


def machine_plan(instance: Instance, vehicles: Sequence[Vehicle], vroutes: Sequence[Route]) -> list[Route]:
    """Vehicle routes (one per machine-indexed vehicle) -> one route per instance machine."""
    out: list[Route] = [[] for _ in range(instance.n_machines)]
    for vk, r in zip(vehicles, vroutes):
        out[vk.machine] = list(r)  # type: ignore[index]
    return out


__all__ = ["Vehicle", "fuel_dominators", "make_vehicles", "vehicle_routes", "machine_plan"]
