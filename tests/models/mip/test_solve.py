"""models.mip.solve: solve_mip against brute force, plus bounds, warm starts, limits, progress, edge cases.

The per-model tests are in test_tour.py (endpoint tour), test_fleet.py (endpoint fleet) and
test_directed.py (the Pyomo model); here every model runs through :func:`solve_mip`.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest

from heuristics.simple import simple_plan
from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.formats.carp import load_carp, read_carp
from instances.generate.random_matrix import random_matrix_instance
from instances.instance import Instance
from instances.machines import Machine
from instances.plans.construct import best_split, nearest_tour
from instances.result import Status
from instances.solution import Solution
from instances.stopping import Deadline, clear_interrupt, request_interrupt
from instances.validate import validate
from models.brute import solve_brute
from models.mip import MipParams, MipStats, solve_mip
from tests.helpers import CARP, assert_proven_optimal

OBJECTIVES = ("distance", "fuel", "time")
N_RANDOM = 30
EXACT = MipParams(mip_gap=1e-9)


def tiny(seed: int, objective: str) -> Instance:
    """A random tiny instance: L <= 7, M <= 3, heterogeneous fleet; odd seeds break the triangle."""
    rng = np.random.default_rng([seed, OBJECTIVES.index(objective)])
    # makespan solves are the slowest: keep its lines a little fewer on average
    L = int(rng.integers(1, 8 if objective != "time" else 7))
    M = int(rng.integers(1, 4))
    return random_matrix_instance(rng, L, M, break_triangle=bool(seed % 2), name=f"tiny{seed}")


def tiny_placed(seed: int, objective: str) -> Instance:
    """A random tiny instance with 1-3 yards, machines at random yards (start and end drawn apart) and ready
    times up to 200 s; every fourth has all machines at the depot with ready times only (the endpoint
    models with ready rows)."""
    rng = np.random.default_rng([seed, OBJECTIVES.index(objective), 15])
    L = int(rng.integers(1, 7 if objective != "time" else 6))
    M = int(rng.integers(1, 4))
    yards = 0 if seed % 4 == 2 else int(rng.integers(1, 4))
    return random_matrix_instance(rng, L, M, break_triangle=bool(seed % 2), name=f"placed{seed}", yards=yards,
                                  ready=200.0)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_equals_brute_force_with_yards_and_ready_times(objective: str) -> None:
    """30 random tiny instances per objective, machines at yards with ready times (issue 15)."""
    models = set()
    yards = 0
    for seed in range(N_RANDOM):
        inst = tiny_placed(seed, objective)
        assert not inst.paper_case
        yards += not inst.at_depot
        opt = solve_brute(inst, objective).values[objective]
        res = solve_mip(inst, objective, EXACT)
        assert_proven_optimal(inst, res, objective, opt)
        models.add(res.stats.model)
        if not inst.at_depot:
            assert res.stats.model == "directed" and "yards" in res.stats.note
    assert yards >= 20 and "directed" in models and models & {"tour", "fleet"}


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_equals_brute_force_on_random_tiny_instances(objective: str) -> None:
    broken = 0
    models = set()
    for seed in range(N_RANDOM):
        inst = tiny(seed, objective)
        broken += not inst.obeys_triangle()
        opt = solve_brute(inst, objective).values[objective]
        res = solve_mip(inst, objective, EXACT)
        assert_proven_optimal(inst, res, objective, opt)
        assert isinstance(res.stats, MipStats) and res.method == "mip" and res.seed == 0
        assert res.warm_start_accepted is None
        models.add(res.stats.model)
    assert broken >= 5  # the triangle-breaking general models were exercised
    assert "directed" in models and models & {"tour", "fleet"}


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_both_subtour_modes_agree(objective: str) -> None:
    for seed in (101, 102, 103):
        n = 4 if objective == "time" else 5
        inst = random_matrix_instance(np.random.default_rng(seed), n, 2, break_triangle=seed % 2 == 0)
        opt = solve_brute(inst, objective).values[objective]
        for mode in ("flow", "cuts"):
            res = solve_mip(inst, objective, MipParams(subtour=mode, mip_gap=1e-9))
            assert_proven_optimal(inst, res, objective, opt, model="directed")
            assert res.stats.subtour == mode


def test_identical_machines_keep_the_optimum() -> None:
    rng = np.random.default_rng(7)
    m = Machine("same", 2.0, 4.0, 0.008, 0.006)
    inst = random_matrix_instance(rng, 6, 3, machines=(m, m, m))
    for obj in OBJECTIVES:
        assert_proven_optimal(inst, solve_mip(inst, obj, EXACT), obj, solve_brute(inst, obj).values[obj])


def test_distance_uses_one_route_when_triangle_holds() -> None:
    inst = random_matrix_instance(np.random.default_rng(3), 7, 3)
    assert inst.obeys_triangle()
    res = solve_mip(inst, "distance")
    assert sum(1 for r in res.routes if r) == 1
    assert "one route" in res.stats.note


def test_fuel_drops_dominated_machines_under_triangle() -> None:
    good = Machine("good", 3.0, 6.0, 0.007, 0.005)
    bad = Machine("bad", 2.0, 4.0, 0.009, 0.007)  # more fuel per metre, working and idle
    inst = random_matrix_instance(np.random.default_rng(11), 6, 2, machines=(bad, good))
    res = solve_mip(inst, "fuel", EXACT)
    assert res.routes[0] == ()
    assert "1 of 2 machines" in res.stats.note
    assert_proven_optimal(inst, res, "fuel", solve_brute(inst, "fuel").values["fuel"])


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_warm_start_never_worse_and_the_better_start_is_used(objective: str) -> None:
    rng = np.random.default_rng(21)
    inst = random_matrix_instance(rng, 6, 3, break_triangle=True)
    start = Solution((((3, 0), (2, 1), (1, 0)), ((4, 1), (5, 0)), ((6, 0),)))
    start_val = evaluate(inst, start).value(objective)
    greedy_val = best_split(inst, nearest_tour(inst), objective)[1]
    res = solve_mip(inst, objective, EXACT, warm_start=start)
    # the MIP starts from the better of the warm start and the constructive plan
    assert res.warm_start_accepted is (False if greedy_val < start_val else True)
    assert res.values[objective] <= min(start_val, greedy_val) * (1 + 1e-12)
    assert res.values[objective] == pytest.approx(solve_brute(inst, objective).values[objective], rel=1e-6)
    # with no time the better start itself comes back, unchanged in value, never a worse plan
    quick = solve_mip(inst, objective, warm_start=start, deadline=Deadline(0.0))
    assert quick.status == Status.TIME_LIMIT
    assert quick.values[objective] == pytest.approx(min(start_val, greedy_val), rel=1e-12)
    assert quick.stats.plan_source == ("greedy" if greedy_val < start_val else "warm_start")


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_a_reversed_warm_start_is_reoriented_and_accepted(objective: str) -> None:
    rng = np.random.default_rng(21)
    inst = random_matrix_instance(rng, 6, 3, break_triangle=True)
    opt = solve_brute(inst, objective)
    # every route driven from its higher to its lower line (same cost: d is symmetric); the model keeps
    # only one orientation of each route, so the start must be re-oriented to be accepted
    routes = tuple(tuple((p, 1 - e) for p, e in reversed(r)) if r and r[0][0] < r[-1][0] else r for r in opt.routes)
    assert any(r and r[0][0] > r[-1][0] for r in routes)
    start = Solution(routes)
    start_val = evaluate(inst, start).value(objective)
    assert start_val == pytest.approx(opt.value, rel=1e-12)
    res = solve_mip(inst, objective, EXACT, warm_start=start)
    assert res.warm_start_accepted is True
    assert res.values[objective] <= start_val * (1 + 1e-12)
    quick = solve_mip(inst, objective, warm_start=start, deadline=Deadline(0.0))
    assert quick.status == Status.TIME_LIMIT and quick.stats.plan_source == "warm_start"
    assert quick.values[objective] == pytest.approx(start_val, rel=1e-12)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_optimal_warm_start_is_accepted_and_returned_with_its_value(objective: str) -> None:
    for seed in range(4):
        rng = np.random.default_rng([seed, 55])
        inst = random_matrix_instance(rng, 5, 1 + seed % 3, break_triangle=seed % 2 == 1)
        opt = solve_brute(inst, objective)
        res = solve_mip(inst, objective, EXACT, warm_start=opt.solution)
        assert res.warm_start_accepted is True, seed
        assert res.values[objective] == pytest.approx(opt.values[objective], rel=1e-9)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_a_warm_start_worse_than_the_constructive_plan_is_not_used(objective: str) -> None:
    inst = random_matrix_instance(np.random.default_rng(4), 8, 3)
    # every line on machine 1 in index order, entered at 0: far worse than the nearest tour, split
    bad = Solution((tuple((p, 0) for p in range(1, 9)), (), ()))
    res = solve_mip(inst, objective, warm_start=bad, deadline=Deadline(0.0))
    assert res.warm_start_accepted is False and res.stats.plan_source == "greedy"
    assert res.value < evaluate(inst, bad).value(objective)


def test_time_limit_honoured_on_a_larger_instance() -> None:
    inst = random_matrix_instance(np.random.default_rng(0), 30, 3, break_triangle=True)
    t0 = time.perf_counter()
    res = solve_mip(inst, "time", deadline=Deadline(2.0))
    took = time.perf_counter() - t0
    validate(inst, res.solution)
    assert res.status == Status.TIME_LIMIT
    # the limit covers building and solving; allow slack for Pyomo's teardown on a loaded machine
    assert took < 2.0 + 10.0
    assert res.runtime_s < 2.0 + 10.0
    assert res.bound is None or res.bound <= res.values["time"]


def test_a_shared_deadline_counts_the_callers_time() -> None:
    inst = random_matrix_instance(np.random.default_rng(0), 12, 3, break_triangle=True)
    spent = Deadline(5.0, start=time.perf_counter() - 10.0)  # the caller already used the whole limit
    res = solve_mip(inst, "fuel", deadline=spent)
    assert res.status == Status.TIME_LIMIT and res.stats.plan_source == "greedy"
    validate(inst, res.solution)


def test_an_interrupt_returns_the_best_plan_so_far() -> None:
    inst = random_matrix_instance(np.random.default_rng(1), 8, 2, break_triangle=True)
    start = simple_plan(inst)
    request_interrupt()
    try:
        res = solve_mip(inst, "time", warm_start=start)
    finally:
        clear_interrupt()
    assert res.status == Status.INTERRUPTED
    validate(inst, res.solution)
    assert res.value <= evaluate(inst, start).value("time") * (1 + 1e-12)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_one_line(objective: str) -> None:
    inst = random_matrix_instance(np.random.default_rng(1), 1, 2)
    res = solve_mip(inst, objective)
    assert_proven_optimal(inst, res, objective, solve_brute(inst, objective).values[objective])
    assert sum(len(r) for r in res.routes) == 1


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_one_machine(objective: str) -> None:
    inst = random_matrix_instance(np.random.default_rng(2), 6, 1, break_triangle=True)
    res = solve_mip(inst, objective, EXACT)
    assert_proven_optimal(inst, res, objective, solve_brute(inst, objective).values[objective])
    assert len(res.routes) == 1


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_more_machines_than_lines(objective: str) -> None:
    inst = random_matrix_instance(np.random.default_rng(3), 2, 4, break_triangle=True)
    res = solve_mip(inst, objective, EXACT)
    assert_proven_optimal(inst, res, objective, solve_brute(inst, objective).values[objective])
    assert len(res.routes) == 4 and sum(1 for r in res.routes if not r) >= 2


def test_bad_arguments_raise_edvrp_error() -> None:
    inst = random_matrix_instance(np.random.default_rng(1), 3, 1)
    with pytest.raises(EdvrpError, match="time_limit"):
        solve_mip(inst, "time", deadline=Deadline(-1))
    with pytest.raises(EdvrpError, match="subtour"):
        solve_mip(inst, "time", MipParams(subtour="mtz"))
    with pytest.raises(EdvrpError, match="mip_gap"):
        solve_mip(inst, "time", MipParams(mip_gap=-0.1))
    with pytest.raises(EdvrpError, match="objective"):
        solve_mip(inst, "speed")


# -- record_progress -----------------------------------------------------------------------
def _times_ordered(progress, runtime):
    times = [e[0] for e in progress]
    assert times == sorted(times)
    assert all(0 <= t <= runtime + 1e-6 for t in times)


@pytest.mark.parametrize("subtour", ["flow", "cuts"])
def test_progress_cold(tiny_farm, subtour):
    objective = "fuel"
    opt = solve_brute(tiny_farm, objective).values[objective]
    res = solve_mip(tiny_farm, objective, MipParams(subtour=subtour, record_progress=True), deadline=Deadline(60))
    prog = res.stats.progress
    assert res.status == Status.OPTIMAL and res.stats.subtour == subtour
    assert isinstance(prog, tuple) and all(isinstance(e, tuple) for e in prog)
    assert prog and res.stats.first_plan_s == prog[0][0]
    _times_ordered(prog, res.runtime_s)
    kinds = [e[1] for e in prog]
    assert kinds[0] == "greedy" and "start" not in kinds  # no start: the constructive plan first
    if subtour == "cuts":
        assert set(kinds) <= {"greedy", "plan"}  # the cut loop's HiGHS incumbents are not plans
    # every value is a plan value (or HiGHS' objective of one), so never below the optimum
    assert all(e[2] >= opt - 1e-6 * opt for e in prog)
    # the evaluated events improve, and the last one is the returned plan
    scored = [e[2] for e in prog if e[1] in ("greedy", "plan")]
    assert all(b < a for a, b in zip(scored, scored[1:]))
    assert scored[-1] == pytest.approx(res.values[objective], rel=1e-12)
    # the bound recorded with an event never exceeds the optimum
    assert all(e[3] is None or e[3] <= opt * (1 + 1e-6) for e in prog)


def test_progress_warm_starts_with_the_start(tiny_farm):
    start = simple_plan(tiny_farm)
    v0 = evaluate(tiny_farm, start).value("time")
    res = solve_mip(tiny_farm, "time", MipParams(record_progress=True), deadline=Deadline(3), warm_start=start)
    prog = res.stats.progress
    assert prog[0][1] == "start" and prog[0][2] == pytest.approx(v0, rel=1e-12)
    assert res.stats.first_plan_s == prog[0][0]
    _times_ordered(prog, res.runtime_s)
    assert res.values["time"] <= v0 * (1 + 1e-12)


def test_without_progress_there_is_no_progress(tiny_farm):
    res = solve_mip(tiny_farm, "fuel", deadline=Deadline(30))
    assert res.stats.progress is None and res.stats.first_plan_s is None


# -- CARPLIB ---------------------------------------------------------------------------------
# gdb1 (22 lines) and kshs1 (15 lines) are the smallest files of their families; known values from
# ../shared/external/known_values.csv (URPP_deadhead, k = 1). A tiny sub-instance of kshs1 (7 required
# edges, the other 8 edges deadhead-only) is also checked against brute force, for distance and for
# makespan with K = 2.
@pytest.mark.parametrize("name,known", [("gdb1", 42.0), ("kshs1", 912.0)])
def test_mip_proves_known_urpp_deadhead(name: str, known: float) -> None:
    inst = read_carp(CARP / f"{name}.dat", machines=1)
    # a generous safety limit: about 5 s of CPU on gdb1, 0.5 s on kshs1 (the limit is wall-clock,
    # and the suite may share the cores with other jobs)
    res = solve_mip(inst, "distance", deadline=Deadline(240))
    validate(inst, res.solution)
    assert evaluate(inst, res.solution).values["distance"] == pytest.approx(known)
    assert res.status == Status.OPTIMAL
    assert res.bound == pytest.approx(known, abs=1e-6)
    # every line served exactly once, by the one machine
    assert sorted(p for p, _ in res.routes[0]) == list(range(1, inst.n_lines + 1))


def _tiny_carp(machines: int):
    data = load_carp(CARP / "kshs1.dat")
    sub = dataclasses.replace(data, required=data.required[:7], deadhead=data.required[7:])
    return sub.to_instance(machines)


@pytest.mark.parametrize("objective,machines", [("distance", 1), ("time", 2)])
def test_tiny_carp_matches_brute_force(objective: str, machines: int) -> None:
    inst = _tiny_carp(machines)
    brute = solve_brute(inst, objective)
    res = solve_mip(inst, objective, deadline=Deadline(120))
    validate(inst, res.solution)
    assert evaluate(inst, res.solution).values[objective] == pytest.approx(brute.values[objective])
    assert res.status == Status.OPTIMAL


def test_a_model_still_building_at_the_deadline_returns_the_start_plan():
    """Building polls no deadline: at the time limit the build is stopped and the (warm) start comes back,
    valid and scored, with status time_limit and the static bound."""
    from instances.generate.random_matrix import random_matrix_instance
    from instances.validate import validate
    from models.bounds import lower_bound
    from models.mip.solve import solve_mip

    inst = random_matrix_instance(np.random.default_rng(3), 20, 3, yards=2)
    warm = solve_mip(inst, "time", deadline=Deadline(0.0001)).solution
    res = solve_mip(inst, "time", warm_start=warm, deadline=Deadline(0.0001))
    validate(inst, res.solution)
    assert res.status.value == "time_limit" and res.stats.note == "time limit while building"
    assert res.solution.routes == warm.routes
    # the deadline had passed before the combinatorial bound: no bound rather than a late one
    assert res.bound is None or res.bound <= lower_bound(inst, "time") * (1 + 1e-12)


# the timer may fire inside a weakref callback, where Python swallows (and pytest reports) the exception:
# hard_stop fires again REFIRE_S later for exactly that case, so the report is expected, not a fault
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_build_stopped_at_the_deadline_restores_pyomo_logging_and_logs_no_error():
    """Pyomo logs an ERROR for a component whose construction an exception stopped: not for the deadline."""
    import logging

    from instances.stopping import Deadline
    from models.mip.solve import solve_mip
    from tests.helpers import yard_instance

    class Errors(logging.Handler):
        def __init__(self) -> None:
            super().__init__(logging.ERROR)
            self.messages: list[str] = []

        def emit(self, record: logging.LogRecord) -> None:
            self.messages.append(record.getMessage())

    seen = Errors()
    pyomo_core = logging.getLogger("pyomo.core")
    pyomo_core.addHandler(seen)
    try:
        inst = yard_instance(4, L=100, M=4)  # machines at yards: the directed model, about 2 s to build
        res = solve_mip(inst, "distance", deadline=Deadline(0.5))
    finally:
        pyomo_core.removeHandler(seen)
    assert res.status.value == "time_limit" and res.stats.note == "time limit while building"
    assert seen.messages == []
    assert pyomo_core.level == logging.NOTSET


def test_the_model_module_is_imported_before_the_timed_build():
    """An import cut short by the build's timer left a half-initialised pyomo.common behind, and the next
    MIP of the process failed with an AttributeError. In a fresh process, Pyomo and the directed model's
    module are imported by the time the timer starts."""
    import subprocess
    import sys
    from pathlib import Path

    code = ("import sys, contextlib; import models.mip.solve as ms; from tests.helpers import yard_instance; "
            "from instances.stopping import Deadline; seen = []; real = ms.hard_stop\n"
            "@contextlib.contextmanager\n"
            "def spy(deadline, *args):\n"
            "    seen.append(('pyomo.environ' in sys.modules, 'models.mip.directed' in sys.modules))\n"
            "    with real(deadline, *args):\n"
            "        yield\n"
            "ms.hard_stop = spy\n"
            "inst = yard_instance(2, L=12, M=3)\n"
            "assert 'pyomo.environ' not in sys.modules\n"
            "ms.solve_mip(inst, 'time', deadline=Deadline(0.5))\n"
            "print(seen)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=Path(__file__).resolve().parents[3])
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().endswith("(True, True)]")  # the last timer is the build's
