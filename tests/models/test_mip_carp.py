"""The MIP on CARPLIB instances: one-machine distance = the known URPP deadhead optimum.

gdb1 (22 lines) and kshs1 (15 lines) are the smallest files of their families;
known values from ../shared/external/known_values.csv (URPP_deadhead, k = 1).
A tiny sub-instance of kshs1 (7 required edges, the other 8 edges deadhead-only)
is also checked against brute force, for distance and for makespan with K = 2.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from instances.evaluate import evaluate
from instances.readers.carp import load_carp, read_carp
from instances.validate import validate
from models.brute import solve_brute
from models.mip import solve_mip

DATA = Path(__file__).resolve().parents[1] / "data" / "carp"


@pytest.mark.parametrize("name,known", [("gdb1", 42.0), ("kshs1", 912.0)])
def test_mip_proves_known_urpp_deadhead(name: str, known: float) -> None:
    inst = read_carp(DATA / f"{name}.dat", machines=1)
    # a generous safety limit: about 5 s of CPU on gdb1, 0.5 s on kshs1 (the limit is wall-clock,
    # and the suite may share the cores with other jobs)
    sol = solve_mip(inst, "distance", time_limit=240)
    validate(inst, sol)
    assert evaluate(inst, sol).values["distance"] == pytest.approx(known)
    assert sol.extra["status"] == "optimal"
    assert sol.extra["bound"] == pytest.approx(known, abs=1e-6)
    # every line served exactly once, by the one machine
    assert sorted(p for p, _ in sol.routes[0]) == list(range(1, inst.n_lines + 1))


def _tiny(machines: int):
    data = load_carp(DATA / "kshs1.dat")
    sub = dataclasses.replace(data, required=data.required[:7], deadhead=data.required[7:])
    return sub.to_instance(machines)


def test_tiny_carp_distance_matches_brute_force() -> None:
    inst = _tiny(1)
    brute = solve_brute(inst, "distance")
    sol = solve_mip(inst, "distance", time_limit=120)
    validate(inst, sol)
    assert evaluate(inst, sol).values["distance"] == pytest.approx(brute.values["distance"])
    assert sol.extra["status"] == "optimal"


def test_tiny_carp_makespan_matches_brute_force() -> None:
    inst = _tiny(2)
    brute = solve_brute(inst, "time")
    sol = solve_mip(inst, "time", time_limit=120)
    validate(inst, sol)
    assert evaluate(inst, sol).values["time"] == pytest.approx(brute.values["time"])
    assert sol.extra["status"] == "optimal"
