"""Machines (agricultural vehicles) and fleets.

A machine k has work speed v_w, idle speed v_v (m/s), work fuel rate c_w and
idle fuel rate c_v (L/s). Speeds lie in [0.01, 100] m/s and fuel rates in
[1e-6, 1] L/s (:mod:`instances.formats.numbers`): the paper's machines run at
2.5-6 m/s and burn 0.005-0.01 L/s; CARP unit machines have 1 and 1.

Where it is: ``start`` and ``end`` are the nodes its route leaves from and
returns to (0 = the depot, the paper's case, or a yard node L+1..L+Y of its
instance; :class:`~instances.instance.Instance` checks that they are one of
these), ``ready_s`` (>= 0, at most :data:`~instances.formats.numbers.READY_MAX`) the
time at which it can leave. All three default to the paper's 0 and are written
to a file only when set.

Capacity (tanks, hoppers, grain tanks; :mod:`instances.plans.refill`): ``capacity``
Q_k (in the unit of the instance's line demands, ``None`` = unlimited, the paper's
case), ``refill_s`` tau_k (s per refill or unload stop) and ``start_load``, the
capacity already used when the machine leaves its start (0 = a full tank or an
empty hopper; a re-planned machine mid-trip has more). Every trip, from the start
or a refill site to the next site or the end, serves lines whose demands add up to
at most Q_k (the first trip at most Q_k - start_load). Written only when set.

Turns (:mod:`instances.geometry.turns`): ``turning_radius`` r_k (m, 0 = the
straight-segment d* of the paper) and ``reverse`` (the machine may reverse: three-point
turns). Machines with the same :attr:`Machine.turn_key` share a distance *profile*
(:attr:`Instance.profile_distance <instances.instance.Instance.profile_distance>`). Written
only when set.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from instances.errors import EdvrpError
from instances.formats.numbers import (
    DEMAND_MAX,
    FUEL_MAX,
    FUEL_MIN,
    INT_MAX,
    MAX_MACHINES,
    READY_MAX,
    SPEED_MAX,
    SPEED_MIN,
    number,
    show,
)

_PARAMS = ("work_speed", "idle_speed", "work_fuel", "idle_fuel")
#: (lo, hi, unit) of each parameter.
_RANGES = {"work_speed": (SPEED_MIN, SPEED_MAX, "m/s"), "idle_speed": (SPEED_MIN, SPEED_MAX, "m/s"),
           "work_fuel": (FUEL_MIN, FUEL_MAX, "L/s"), "idle_fuel": (FUEL_MIN, FUEL_MAX, "L/s")}


#: Where a machine is: (field, default), written to files only when not the default.
PLACE = (("start", 0), ("end", 0), ("ready_s", 0.0))
#: What it carries: (field, default), written to files only when not the default.
LOAD = (("capacity", None), ("refill_s", 0.0), ("start_load", 0.0))
#: How it turns: (field, default), written to files only when not the default.
TURN = (("turning_radius", 0.0), ("reverse", False))
#: Largest turning radius (m) a machine may have.
RADIUS_MAX = 1000.0


@dataclass(frozen=True)
class Machine:
    """One machine: speeds in m/s, fuel rates in L/s; ``start``/``end`` nodes and ``ready_s`` (s)."""

    name: str
    work_speed: float
    idle_speed: float
    work_fuel: float
    idle_fuel: float
    start: int = 0
    end: int = 0
    ready_s: float = 0.0
    capacity: float | None = None
    refill_s: float = 0.0
    start_load: float = 0.0
    turning_radius: float = 0.0
    reverse: bool = False

    def __post_init__(self) -> None:
        for p in _PARAMS:
            lo, hi, unit = _RANGES[p]
            v = getattr(self, p)
            where = f"machine {show(self.name)}: {p}"
            if isinstance(v, (int, float)) and not isinstance(v, bool) and v <= 0:
                raise EdvrpError(f"{where} = {show(v)} must be a positive number ({lo:g} to {hi:g} {unit})")
            object.__setattr__(self, p, number(v, where, lo=lo, hi=hi, unit=unit))
        for p in ("start", "end"):
            v = number(getattr(self, p), f"machine {show(self.name)}: {p}", lo=0, hi=INT_MAX, integer=True)
            object.__setattr__(self, p, int(v))
        object.__setattr__(self, "ready_s", number(self.ready_s, f"machine {show(self.name)}: ready_s", lo=0.0,
                                                   hi=READY_MAX, unit="s"))
        where = f"machine {show(self.name)}"
        if self.capacity is not None:
            object.__setattr__(self, "capacity", number(self.capacity, f"{where}: capacity", lo=0.0, lo_open=True,
                                                        hi=DEMAND_MAX))
        object.__setattr__(self, "refill_s", number(self.refill_s, f"{where}: refill_s", lo=0.0, hi=READY_MAX,
                                                    unit="s"))
        top = DEMAND_MAX if self.capacity is None else self.capacity
        object.__setattr__(self, "start_load", number(self.start_load, f"{where}: start_load", lo=0.0, hi=top))
        if self.capacity is None and self.start_load:
            raise EdvrpError(f"{where}: start_load = {show(self.start_load)} needs a capacity")
        object.__setattr__(self, "turning_radius", number(self.turning_radius, f"{where}: turning_radius", lo=0.0,
                                                          hi=RADIUS_MAX, unit="m"))
        if not isinstance(self.reverse, bool):
            raise EdvrpError(f"{where}: reverse = {show(self.reverse)} is not true or false")

    @property
    def limited(self) -> bool:
        """True when the machine has a capacity (it must refill or unload between trips)."""
        return self.capacity is not None

    @property
    def turn_key(self) -> tuple[float, bool]:
        """(turning_radius, reverse): machines with the same key drive the same distances."""
        return (self.turning_radius, self.reverse)

    @property
    def placed(self) -> bool:
        """True when the machine has a start, end or ready time other than the paper's (depot, depot, 0)."""
        return bool(self.start or self.end or self.ready_s)

    def to_dict(self) -> dict[str, Any]:
        """The JSON object: name and the four rates, plus the place and load fields where set."""
        out = asdict(self)
        for key, default in PLACE + LOAD + TURN:
            if out[key] == default:
                del out[key]
        return out

    def replace(self, **changes: Any) -> Machine:
        from dataclasses import replace

        return replace(self, **changes)

    @classmethod
    def from_dict(cls, d: Any, index: int = 0) -> Machine:
        """Build from a JSON object; errors name the machine and the field."""
        if not isinstance(d, dict):
            raise EdvrpError(f"machines[{index}]: expected an object, got {type(d).__name__}")
        name = d.get("name", f"M{index + 1}")
        if not isinstance(name, str):
            raise EdvrpError(f"machines[{index}]: name = {show(name)} is not a string")
        for p in _PARAMS:
            if p not in d:
                raise EdvrpError(f"machine {show(name)}: missing parameter {p}")
        place = {key: d[key] for key, _ in PLACE + LOAD + TURN if key in d}
        return cls(name, *(d[p] for p in _PARAMS), **place)


#: The paper's case-study fleet (Table 2): (v_w, v_v, c_w, c_v).
FLEETS: dict[str, tuple[Machine, ...]] = {
    "paper4": (
        Machine("M1", 2.5, 4.5, 0.008, 0.006),
        Machine("M2", 3.0, 5.0, 0.007, 0.005),
        Machine("M3", 3.0, 5.5, 0.008, 0.006),
        Machine("M4", 3.0, 6.0, 0.010, 0.008),
    ),
}


def fleet(name: str) -> tuple[Machine, ...]:
    """Return a named fleet (``paper4``)."""
    try:
        return FLEETS[name]
    except KeyError:
        raise EdvrpError(f"fleet: {name!r} is not one of {', '.join(FLEETS)}") from None


def random_machines(rng: np.random.Generator, m: int) -> tuple[Machine, ...]:
    """Draw ``m`` machines as the paper's generator does.

    v_w ~ U(1, 3.3), v_v ~ U(max(2, v_w), 25/3.6), c_v ~ U(0.005, 0.008),
    c_w ~ U(max(0.007, c_v), 0.01).
    """
    if not 1 <= m <= MAX_MACHINES:
        raise EdvrpError(f"machines: {m} must be 1 to {MAX_MACHINES}")
    out = []
    for k in range(m):
        vw = rng.uniform(1.0, 3.3)
        vv = rng.uniform(max(2.0, vw), 25.0 / 3.6)
        cv = rng.uniform(0.005, 0.008)
        cw = rng.uniform(max(0.007, cv), 0.01)
        out.append(Machine(f"M{k + 1}", vw, vv, cw, cv))
    return tuple(out)


def machine_arrays(machines: tuple[Machine, ...]) -> dict[str, np.ndarray]:
    """Per-machine parameter vectors, keyed by parameter name."""
    return {p: np.array([getattr(mc, p) for mc in machines], dtype=float) for p in _PARAMS}
