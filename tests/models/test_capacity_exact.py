"""The exact methods with capacity: brute force against enumeration, the bound below brute force, the MIP
against brute force, on the capacity tests' tiny family (:func:`tiny_capacity_instance`)."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generate.random_matrix import random_matrix_instance, tiny_capacity_instance, with_capacity
from instances.instance import Instance
from instances.plans.construct import nearest_fleet
from instances.plans.refill import refill_plan
from instances.result import Status
from instances.solution import Solution
from instances.validate import validate
from models.bounds import CapacityTerms, capacity_bound, lower_bound, site_shortcut_free, stops_needed
from models.brute import solve_brute
from tests.helpers import capacitated_optimum

OBJECTIVES = ("distance", "time", "fuel")

#: seeds of the tiny family small enough for the enumeration (L <= 5): the first 12 run by default, 40 in all
ENUMERABLE = [s for s in range(120) if tiny_capacity_instance(s).n_lines <= 5][:40]
FAST, SLOW = ENUMERABLE[:12], ENUMERABLE[12:]


def _brute_equals_enumeration(seed: int) -> None:
    inst = tiny_capacity_instance(seed)
    assert inst.capacitated
    for objective in OBJECTIVES:
        res = solve_brute(inst, objective)
        validate(inst, res.solution)
        want = capacitated_optimum(inst, objective)
        assert res.value == pytest.approx(want, rel=1e-9, abs=1e-9), (seed, objective)
        assert res.stats.dp_value == pytest.approx(res.value, rel=1e-9, abs=1e-9)
        assert res.status == Status.OPTIMAL and res.bound == res.value
        assert len(res.solution.refills) == inst.n_machines or not res.solution.refills


@pytest.mark.parametrize("seed", FAST)
def test_brute_equals_enumeration_with_capacity(seed: int) -> None:
    _brute_equals_enumeration(seed)


@pytest.mark.slow
@pytest.mark.parametrize("seed", SLOW)
def test_brute_equals_enumeration_with_capacity_more_seeds(seed: int) -> None:
    _brute_equals_enumeration(seed)


def test_the_family_has_what_the_checks_need() -> None:
    """The enumerated seeds cover metric and not, yards, ready times, part-loaded machines, stop times, stops."""
    insts = [tiny_capacity_instance(s) for s in ENUMERABLE]
    assert len(insts) >= 30
    assert any(not i.obeys_triangle() for i in insts) and any(i.obeys_triangle() for i in insts)
    assert any(not i.at_depot for i in insts) and any(i.ready_s.any() for i in insts)
    assert any(i.start_load.any() for i in insts) and any(i.refill_time.any() for i in insts)
    assert any(len(i.sites) > 1 for i in insts)
    assert sum(solve_brute(i, "distance").solution.n_stops > 0 for i in insts) >= 20


@pytest.mark.parametrize("seed", range(40))
def test_brute_is_no_worse_than_refilled_constructive_plans(seed: int) -> None:
    """Up to 7 lines (beyond the enumeration): the optimum is never above a refilled plan, and its own
    orders refilled by the fixed-order programme give its value back (the stops it placed are optimal)."""
    inst = tiny_capacity_instance(seed)
    for objective in OBJECTIVES:
        res = solve_brute(inst, objective)
        other = refill_plan(inst, Solution(tuple(nearest_fleet(inst, objective))), objective)
        assert res.value <= evaluate(inst, other).value(objective) * (1 + 1e-12) + 1e-12
        again = refill_plan(inst, Solution(res.solution.routes), objective)
        assert evaluate(inst, again).value(objective) == pytest.approx(res.value, rel=1e-9, abs=1e-9)


def test_brute_at_its_size_limit_with_capacity() -> None:
    rng = np.random.default_rng(4)
    inst = with_capacity(rng, random_matrix_instance(rng, 8, 4, yards=3, ready=100.0, break_triangle=True),
                         2.5, "yards", 60.0, True)
    for objective in OBJECTIVES:
        res = solve_brute(inst, objective)
        validate(inst, res.solution)
        assert res.solution.n_stops >= 2  # about 2.5 loads per machine
        other = refill_plan(inst, Solution(tuple(nearest_fleet(inst, objective))), objective)
        assert res.value <= evaluate(inst, other).value(objective) * (1 + 1e-12)


# -- the bound -------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(60))
def test_lower_bound_is_never_above_the_capacitated_optimum(seed: int) -> None:
    inst = tiny_capacity_instance(seed)
    for objective in OBJECTIVES:
        opt = solve_brute(inst, objective).value
        assert lower_bound(inst, objective) <= opt * (1 + 1e-9) + 1e-9, (seed, objective)
        assert capacity_bound(inst, objective) <= opt * (1 + 1e-9) + 1e-9, (seed, objective)


def _shortcut_instance() -> Instance:
    """Two lines whose direct legs are 100 times too long: through the depot is far shorter (non-metric)."""
    rng = np.random.default_rng(2)
    base = random_matrix_instance(rng, 2, 1)
    d = base.distance.copy()
    d[1, 2] *= 100.0
    d[2, 1] *= 100.0
    m = base.machines[0].replace(capacity=100.0)
    return Instance("shortcut", base.line_length, d, (m,), line_demand=np.array([0.0, 1.0, 1.0]))


def test_a_detour_through_a_site_can_beat_the_direct_leg_and_the_bound_knows() -> None:
    """With no load to force a stop, the optimum still stops at the depot (a shortcut); the relaxation's
    bound is above that optimum, so it must not be used here, and the capacitated bound is below it."""
    inst = _shortcut_instance()
    assert inst.capacitated and not site_shortcut_free(inst)
    res = solve_brute(inst, "distance")
    assert res.solution.n_stops == 1
    relaxed = lower_bound(inst.without_capacity(), "distance")
    assert relaxed > res.value
    assert lower_bound(inst, "distance") <= res.value * (1 + 1e-9)


def test_stops_needed_counts_the_largest_capacity_and_start_loads() -> None:
    z = np.zeros(3)
    t = CapacityTerms(np.zeros(2), z, 0.0, z, z, np.array([10.0, 4.0, np.inf]), np.array([3.0, 0.0, 0.0]), 35.0)
    # machines 0 (room 7) and 1 (room 4): 35 - 11 = 24 more, at most 10 a stop: 3 stops
    assert stops_needed(t, [0, 1]) == 3
    # machine 0 stops before its first line: its 3 back, 21 more: 3 stops; alone: 35 - 7 = 28: 3 stops
    assert stops_needed(t, [0, 1], [0]) == 3 and stops_needed(t, [0]) == 3
    assert stops_needed(t, [1]) == 8  # 35 - 4 = 31 at 4 a stop
    assert stops_needed(t, [0, 2]) == 0  # machine 2 has no capacity


# -- the MIP -----------------------------------------------------------------------------------------
def _mip_equals_brute(seed: int) -> None:
    from models.mip.solve import solve_mip

    inst = tiny_capacity_instance(seed)
    for objective in OBJECTIVES:
        res = solve_mip(inst, objective)
        validate(inst, res.solution)
        want = solve_brute(inst, objective).value
        assert res.value == pytest.approx(want, rel=1e-6, abs=1e-9), (seed, objective)
        assert res.status == Status.OPTIMAL and res.stats.model == "capacitated"
        assert res.bound is not None and res.bound <= want * (1 + 1e-6) + 1e-9


@pytest.mark.parametrize("seed", ENUMERABLE[:10])
def test_mip_equals_brute_force_with_capacity(seed: int) -> None:
    _mip_equals_brute(seed)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [s for s in range(40) if s not in ENUMERABLE[:10]])
def test_mip_equals_brute_force_with_capacity_more_seeds(seed: int) -> None:
    _mip_equals_brute(seed)


def test_mip_takes_a_warm_start_with_stops_and_is_never_worse() -> None:
    from models.mip.solve import solve_mip

    for seed in ENUMERABLE[:4]:
        inst = tiny_capacity_instance(seed)
        for objective in OBJECTIVES:
            best = solve_brute(inst, objective)
            res = solve_mip(inst, objective, warm_start=best.solution)
            assert res.value <= best.value * (1 + 1e-9) + 1e-9
            assert res.warm_start_accepted is not False
            worse = refill_plan(inst, Solution(tuple(nearest_fleet(inst, objective))), objective)
            res = solve_mip(inst, objective, warm_start=worse)
            assert res.value <= evaluate(inst, worse).value(objective) * (1 + 1e-12)
            assert res.value == pytest.approx(best.value, rel=1e-6, abs=1e-9)


def test_the_time_bound_counts_whole_stops() -> None:
    """Two machines with room for 2 of the 5 units of work each: some machine stops, and its 1000 s stop alone
    bounds the makespan. The time bound's stop counts are integers (a small MIP), so it charges that stop
    whole; with continuous counts the LP split it, half a stop each (577.7 s here; the sprayer farms' bound
    rose by 8-33 % with whole stops: reports/capacity_gaps.md)."""
    base = random_matrix_instance(np.random.default_rng(4), 5, 2)
    tau = 1000.0
    machines = tuple(m.replace(capacity=2.0, refill_s=tau) for m in base.machines)
    inst = Instance("whole-stops", base.line_length, base.distance, machines,
                    line_demand=np.array([0.0, 1.0, 1.0, 1.0, 1.0, 1.0]))
    opt = solve_brute(inst, "time")
    assert opt.solution.n_stops == 1
    assert tau <= capacity_bound(inst, "time") <= opt.value * (1 + 1e-9)


def test_a_short_capacitated_mip_runs_without_probing(monkeypatch) -> None:
    """HiGHS' probing checks the clock too rarely (a 2 s solve of a 30-line sprayer farm ended up to 0.21 s
    late): below PROBING_MIN_SECONDS left the capacitated MIP switches it off, without a limit it keeps it,
    and an option the caller set stands."""
    import models.highs as highs_module
    from instances.stopping import Deadline
    from models.mip import MipParams, solve_mip
    from models.mip.solve import PROBING_RULE

    made = []
    real = highs_module.configured_highs

    def spy(*args, **kw):
        got = real(*args, **kw)
        made.append(got[0])
        return got

    monkeypatch.setattr(highs_module, "configured_highs", spy)
    monkeypatch.setattr("models.mip.solve.configured_highs", spy)
    inst = tiny_capacity_instance(0)
    best = capacitated_optimum(inst, "time")
    for deadline, params, rule in ((Deadline(5.0), None, PROBING_RULE), (Deadline(None), None, 0),
                                   (Deadline(5.0), MipParams(highs_options={"presolve_rule_off": 1}), 1)):
        made.clear()
        res = solve_mip(inst, "time", params, deadline=deadline)
        assert made and made[-1].getOptionValue("presolve_rule_off")[1] == rule
        assert res.value == pytest.approx(best, rel=1e-9)  # tiny: optimal either way


@pytest.mark.parametrize("seed", FAST[:6])
def test_large_capacitated_time_programmes_count_stops_continuously(seed: int, monkeypatch) -> None:
    """Above CAPACITY_MIP_MAX_CELLS lines x machines the makespan's stop counts are continuous: the bound is
    the LP relaxation's, no higher than with whole counts, and still below the optimum."""
    import models.bounds as bounds_module

    inst = tiny_capacity_instance(seed)
    whole = capacity_bound(inst, "time")
    monkeypatch.setattr(bounds_module, "CAPACITY_MIP_MAX_CELLS", 0)
    calls = []
    real = bounds_module._capacity_time_lp
    monkeypatch.setattr(bounds_module, "_capacity_time_lp",
                        lambda *a, whole=True, **k: calls.append(whole) or real(*a, whole=whole, **k))
    relaxed = capacity_bound(inst, "time")
    assert calls and not any(calls)  # only LPs
    assert relaxed <= whole * (1 + 1e-9) + 1e-9
    assert relaxed <= solve_brute(inst, "time").value * (1 + 1e-9) + 1e-9
