"""``record_progress`` of the MIP and the routing model: when the best plan improved."""

from __future__ import annotations

import math

import pytest

from instances.evaluate import evaluate
from instances.generator import generate_instance
from heuristics.simple import simple_plan
from models.brute import solve_brute
from models.mip_solve import solve_mip
from models.routing import solve_routing


@pytest.fixture(scope="module")
def tiny():
    return generate_instance(lines=6, machines=2, seed=3)


def _times_ordered(progress, runtime):
    times = [e[0] for e in progress]
    assert times == sorted(times)
    assert all(0 <= t <= runtime + 1e-6 for t in times)


@pytest.mark.parametrize("subtour", ["flow", "cuts"])
def test_mip_progress_cold(tiny, subtour):
    objective = "fuel"
    opt = solve_brute(tiny, objective).values[objective]
    sol = solve_mip(tiny, objective, time_limit=60, subtour=subtour, record_progress=True)
    prog = sol.extra["progress"]
    assert sol.extra["status"] == "optimal" and sol.extra["subtour"] == subtour
    assert prog and sol.extra["first_plan_s"] == prog[0][0]
    _times_ordered(prog, sol.extra["runtime_s"])
    kinds = [e[1] for e in prog]
    assert kinds[0] == "greedy" and "start" not in kinds  # no start: the nearest-neighbour plan first
    if subtour == "cuts":
        assert set(kinds) <= {"greedy", "plan"}  # the cut loop's HiGHS incumbents are not plans
    # every value is a plan value (or HiGHS' objective of one), so never below the optimum
    assert all(e[2] >= opt - 1e-6 * opt for e in prog)
    # the evaluated events improve, and the last one is the returned plan
    scored = [e[2] for e in prog if e[1] in ("greedy", "plan")]
    assert all(b < a for a, b in zip(scored, scored[1:]))
    assert scored[-1] == pytest.approx(sol.values[objective], rel=1e-12)
    # the bound recorded with an event never exceeds the optimum
    assert all(e[3] is None or e[3] <= opt * (1 + 1e-6) for e in prog)


def test_mip_progress_warm_starts_with_the_start(tiny):
    start = simple_plan(tiny)
    v0 = evaluate(tiny, start).value("time")
    sol = solve_mip(tiny, "time", time_limit=3, warm_start=start, record_progress=True)
    prog = sol.extra["progress"]
    assert prog[0][1] == "start" and prog[0][2] == pytest.approx(v0, rel=1e-12)
    assert sol.extra["first_plan_s"] == prog[0][0]
    _times_ordered(prog, sol.extra["runtime_s"])
    assert sol.values["time"] <= v0 * (1 + 1e-12)


def test_mip_without_progress_has_no_progress_keys(tiny):
    sol = solve_mip(tiny, "fuel", time_limit=30)
    assert "progress" not in sol.extra and "first_plan_s" not in sol.extra


@pytest.mark.parametrize("warm", [False, True])
@pytest.mark.parametrize("objective", ["time", "fuel"])
def test_routing_progress(tiny, objective, warm):
    opt = solve_brute(tiny, objective).values[objective]
    start = simple_plan(tiny) if warm else None
    sol = solve_routing(tiny, objective, time_limit=1, warm_start=start, record_progress=True)
    prog = sol.extra["progress"]
    assert prog and sol.extra["first_plan_s"] == prog[0][0]
    _times_ordered(prog, sol.extra["runtime_s"])
    values = [e[2] for e in prog]
    assert all(b < a for a, b in zip(values, values[1:]))  # improvements only
    assert all(v >= opt * (1 - 1e-9) for v in values)
    # the last improvement is the returned plan (re-scored by the evaluator)
    assert values[-1] == pytest.approx(sol.values[objective], rel=1e-9)
    if warm:
        assert prog[0][1] == "start"
        assert prog[0][2] == pytest.approx(evaluate(tiny, start).value(objective), rel=1e-12)
    else:
        assert {e[1] for e in prog} == {"solution"}
    assert math.isfinite(values[0])
