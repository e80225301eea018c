"""models.routing with capacities: the load dimension and its optional refill copies.

References: :func:`tests.helpers.capacitated_optimum` (every order and assignment, each route with its
optimal stops) on the tiny capacitated family :func:`instances.generate.random_matrix.tiny_capacity_instance`
(yards, ready times, part-loaded machines, stop times; odd seeds non-metric). The searches run with a
solution limit and no time limit, so they are deterministic.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generate.random_matrix import random_matrix_instance, tiny_capacity_instance
from instances.plans.refill import refill_plan
from instances.result import Status
from instances.solution import Solution
from instances.stopping import Deadline
from instances.validate import validate
from models.brute import solve_brute
from models.routing import (
    LOAD_UNITS,
    build_model,
    build_seconds,
    load_units,
    model_matrices,
    refill_copies,
    search_parameters,
    solve_routing,
)
from models.routing_params import RoutingParams
from tests.helpers import capacitated_optimum

OBJECTIVES = ("distance", "time", "fuel")
#: tiny capacitated instances small enough for the enumeration (L <= 5)
SEEDS = [s for s in range(80) if tiny_capacity_instance(s).n_lines <= 5][:30]
QUICK = SEEDS[:8]
#: a reproducible budget: 200 solutions of guided local search
PARAMS = RoutingParams(solution_limit=200)
#: optima reached on the 30 seeds with PARAMS, as measured (distance 28, time 25, fuel 30)
HITS = {"distance": 28, "time": 25, "fuel": 30}


def close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))


@functools.cache
def optimum(seed: int, objective: str) -> float:
    return capacitated_optimum(tiny_capacity_instance(seed), objective)


def run(seed: int, objective: str, warm: Solution | None = None):
    return solve_routing(tiny_capacity_instance(seed), objective, PARAMS, deadline=Deadline(), warm_start=warm)


def check(seed: int, objective: str, result) -> bool:
    """Valid, scored by the evaluator, never below the optimum, never 'optimal' unless it is; True at the
    optimum."""
    inst = tiny_capacity_instance(seed)
    validate(inst, result.solution)
    assert close(evaluate(inst, result.solution).value(objective), result.value)
    opt = optimum(seed, objective)
    assert result.value >= opt - 1e-9 * max(1.0, abs(opt)), (seed, objective)
    if result.status == Status.OPTIMAL:
        assert close(result.value, opt)
    assert result.status in (Status.FEASIBLE, Status.OPTIMAL)
    return close(result.value, opt)


# -- the integer loads ---------------------------------------------------------------------------------------
def test_load_units_round_demands_up_and_a_full_line_fits():
    """Each capacity is N units; demands and start loads are rounded up (so an integer trip that fits fits in
    reals) and a line whose demand is the capacity gets exactly N units."""
    for seed in range(40):
        inst = tiny_capacity_instance(seed)
        lu = load_units(inst)
        assert lu.units == LOAD_UNITS
        for k in range(inst.n_machines):
            Q = float(inst.capacity[k])
            for i in range(1, inst.n_lines + 1):
                assert lu.demand[k][i] * Q / LOAD_UNITS >= inst.demand[i] * (1 - 1e-10)
                assert lu.demand[k][i] <= inst.demand[i] * LOAD_UNITS / Q + 1
                if inst.demand[i] == Q:
                    assert lu.demand[k][i] == LOAD_UNITS
            assert lu.start[k] * Q / LOAD_UNITS >= inst.start_load[k] * (1 - 1e-10)
            assert lu.start[k] <= LOAD_UNITS


def test_copies_per_site():
    """Per site min(L, 2 ceil(total demand / min capacity) + M) copies, more when a start plan needs them;
    none without capacities."""
    inst = tiny_capacity_instance(2)
    per = min(inst.n_lines, 2 * int(np.ceil(inst.demand.sum() / inst.capacity.min())) + inst.n_machines)
    copies = refill_copies(inst)
    assert sorted(set(copies)) == sorted(inst.sites)
    assert all(copies.count(r) == per for r in inst.sites)
    assert refill_copies(inst, {inst.sites[0]: per + 3}).count(inst.sites[0]) == per + 3
    plain = random_matrix_instance(np.random.default_rng(1), 5, 2)
    assert refill_copies(plain) == ()
    assert model_matrices(plain, "distance") == 1
    assert model_matrices(inst, "distance") == 2  # the arc costs and one load transit (one capacity)
    assert build_seconds(inst, "distance") > build_seconds(inst.without_capacity(), "distance")


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_a_plan_with_stops_is_read_back_and_costed_like_the_evaluator(objective):
    """Brute force's optimal plans (with stops) go into the model as routes with refill copies, OR-Tools
    accepts them, reads them back with the same stops, and the model's cost is the evaluator's."""
    for seed in SEEDS[:10]:
        inst = tiny_capacity_instance(seed)
        plan = solve_brute(inst, objective).solution
        model = build_model(inst, objective, tie_break=0.0)
        routing = model.routing
        routing.CloseModelWithParameters(search_parameters(1.0))
        asg = routing.ReadAssignmentFromRoutes(model.index_routes(plan), True)
        assert asg is not None, seed
        back = model.read_solution(asg)
        routes = tuple(plan.routes) + ((),) * (inst.n_machines - len(plan.routes))
        assert back.routes == routes
        assert [back.stops(k) for k in range(inst.n_machines)] == [plan.stops(k) for k in range(inst.n_machines)]
        ev = evaluate(inst, plan)
        q = model.resolution[objective]
        tol = 2 * (inst.n_lines + inst.n_machines + plan.n_stops) * q
        if objective == "time":
            dim = routing.GetDimensionOrDie("time")
            for k in range(inst.n_machines):
                assert asg.Value(dim.CumulVar(routing.End(k))) * q == pytest.approx(ev.time[k], abs=tol)
        else:
            per = ev.idle if objective == "distance" else ev.fuel
            for k in range(inst.n_machines):
                idx, total = routing.Start(k), 0
                while not routing.IsEnd(idx):
                    nxt = asg.Value(routing.NextVar(idx))
                    total += routing.GetArcCostForVehicle(idx, nxt, k)
                    idx = nxt
                assert total * q == pytest.approx(per[k], abs=tol)


# -- the search ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_routing_with_capacity_is_valid_and_never_below_the_optimum(objective):
    hits = sum(check(seed, objective, run(seed, objective)) for seed in QUICK)
    assert hits >= len(QUICK) - 2, f"{objective}: optimum on {hits}/{len(QUICK)}"


@pytest.mark.slow
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_routing_with_capacity_reaches_the_optimum_on_most_tiny_instances(objective):
    """30 tiny capacitated instances per objective, 200 solutions each (about 10 s per objective)."""
    hits = sum(check(seed, objective, run(seed, objective)) for seed in SEEDS)
    assert len(SEEDS) == 30
    assert hits >= HITS[objective], f"{objective}: optimum on {hits}/30"


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_warm_starts_with_stops_are_accepted_and_never_made_worse(objective):
    """The optimum with its stops stays the optimum; a plan with stops placed for a poor order (every line on
    the first machine in index order) is accepted and never beaten by the result."""
    for seed in QUICK[:5]:
        inst = tiny_capacity_instance(seed)
        best = solve_brute(inst, objective).solution
        res = run(seed, objective, best)
        check(seed, objective, res)
        # accepted, unless the constructive plan was (by float noise) better still
        assert res.warm_start_accepted is True or res.stats.start == "greedy"
        assert close(res.value, optimum(seed, objective))
        poor = refill_plan(inst, Solution((tuple((p, 0) for p in range(1, inst.n_lines + 1)),)), objective)
        assert poor.n_stops > 0 or not inst.start_load.any()
        res = run(seed, objective, poor)
        check(seed, objective, res)
        assert res.warm_start_accepted is True or res.stats.start == "greedy"
        assert res.value <= evaluate(inst, poor).value(objective) * (1 + 1e-12)


def test_the_search_plans_stops_itself():
    """Without a warm start the plans carry stops where the loads need them (the family needs 1.5-3 loads per
    machine), and the model's stops are the refill programme's for its order on most instances."""
    results = [run(seed, "distance") for seed in QUICK]
    assert all(r.solution.n_stops > 0 for r in results)
    assert sum(not r.stats.restopped for r in results) >= len(results) - 2


def test_without_capacity_the_model_has_no_copies_and_no_loads():
    inst = tiny_capacity_instance(4).without_capacity()
    model = build_model(inst, "distance")
    assert model.copies == ()
    assert "load" not in model.routing.GetAllDimensionNames()
    res = solve_routing(inst, "distance", PARAMS, deadline=Deadline())
    assert res.solution.refills == ()


# -- the time-limit paths ------------------------------------------------------------------------------------
def test_a_model_not_started_or_not_built_returns_the_start_with_its_stops(monkeypatch):
    """NOT_STARTED (the build estimate exceeds the time left) and NOT_BUILT (the timer ran out while
    building) return the start plan with its optimal stops, valid."""
    import time as clock

    import models.bounds
    import models.routing as routing_module

    inst = tiny_capacity_instance(2)
    monkeypatch.setattr(models.bounds, "TIMED_FROM_LINES", 1)
    monkeypatch.setattr(routing_module, "build_seconds", lambda *a, **k: 1e6)
    res = solve_routing(inst, "distance", deadline=Deadline(1.0))
    validate(inst, res.solution)
    assert res.stats.routing_status == "NOT_STARTED" and res.status is Status.FEASIBLE
    assert res.solution.n_stops > 0
    monkeypatch.undo()

    real = routing_module.build_model

    def slow(*args, **kwargs):
        clock.sleep(2.0)
        return real(*args, **kwargs)

    monkeypatch.setattr(models.bounds, "TIMED_FROM_LINES", 1)
    monkeypatch.setattr(routing_module, "build_model", slow)
    res = solve_routing(inst, "time", deadline=Deadline(0.3))
    validate(inst, res.solution)
    assert res.stats.routing_status == "NOT_BUILT" and res.status is Status.TIME_LIMIT
    assert res.solution.n_stops > 0


def test_no_plan_from_the_search_falls_back_to_the_constructive_plan_with_stops(monkeypatch):
    """A start OR-Tools rejects and a search that finds nothing: the constructive plan with its stops."""
    import models.routing as routing_module

    inst = tiny_capacity_instance(5)
    monkeypatch.setattr(routing_module.RoutingModel, "index_routes", lambda self, sol: [[0]] * 99)
    monkeypatch.setattr(routing_module.pywrapcp.RoutingModel, "SolveWithParameters", lambda self, p: None)
    res = solve_routing(inst, "fuel", PARAMS, deadline=Deadline())
    validate(inst, res.solution)
    assert res.stats.fallback and res.solution.n_stops > 0
