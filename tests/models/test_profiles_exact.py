"""Exact methods with distance profiles: brute force, the MIP (directed and capacitated models) and
OR-Tools routing drive each machine on its own d, against enumeration on tiny random instances."""

from __future__ import annotations

import pytest

import edvrp
from instances.evaluate import evaluate
from instances.generate.random_matrix import tiny_profile_instance
from instances.result import Status
from models.mip import MipParams
from models.routing_params import RoutingParams
from tests.helpers import assert_proven_optimal, capacitated_optimum, naive_optimum

OBJECTIVES = ("distance", "time", "fuel")
#: seeds whose instance has at most 5 lines (enumeration stays quick): >= 30 per objective
SMALL = [s for s in range(80) if tiny_profile_instance(s).n_lines <= 5][:32]
SMALL_CAP = [s for s in range(80) if tiny_profile_instance(s, capacity=True).n_lines <= 5][:32]
#: the default run takes the first few; the rest run with ``-m slow`` (make test-all)
FAST = 6


def sweep(seeds: list[int]) -> list:
    """``seeds`` as parameters, those after the first :data:`FAST` marked slow."""
    return [s if i < FAST else pytest.param(s, marks=pytest.mark.slow) for i, s in enumerate(seeds)]


@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("seed", sweep(SMALL))
def test_brute_force_is_the_optimum_with_profiles(seed: int, objective: str) -> None:
    inst = tiny_profile_instance(seed)
    best = capacitated_optimum(inst, objective)
    if inst.n_lines <= 4:  # a second, independent reference: every plan through the batch evaluator
        assert naive_optimum(inst, objective)[0] == pytest.approx(best, rel=1e-9, abs=1e-9)
    res = edvrp.solve(inst, objective, "brute")
    assert_proven_optimal(inst, res, objective, best)
    # the relaxation's optimum is a bound, and the profiles matter on some instances
    assert edvrp.solve(inst.without_profiles(), objective, "brute").value <= best + 1e-9


@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("seed", sweep(SMALL_CAP))
def test_brute_force_is_the_optimum_with_profiles_and_tanks(seed: int, objective: str) -> None:
    inst = tiny_profile_instance(seed, capacity=True)
    assert_proven_optimal(inst, edvrp.solve(inst, objective, "brute"), objective, capacitated_optimum(inst, objective))


@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("seed", sweep(SMALL))
def test_the_mip_proves_the_optimum_with_profiles(seed: int, objective: str) -> None:
    inst = tiny_profile_instance(seed)
    res = edvrp.solve(inst, objective, "mip", params=MipParams(mip_gap=1e-9))
    assert_proven_optimal(inst, res, objective, capacitated_optimum(inst, objective), model="directed")


@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("seed", sweep(SMALL_CAP[:12]))
def test_the_capacitated_mip_proves_the_optimum_with_profiles(seed: int, objective: str) -> None:
    inst = tiny_profile_instance(seed, capacity=True)
    res = edvrp.solve(inst, objective, "mip", params=MipParams(mip_gap=1e-9))
    assert_proven_optimal(inst, res, objective, capacitated_optimum(inst, objective))


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_the_routing_models_costs_are_each_machines_own(objective: str) -> None:
    """Per-vehicle arc costs (distance, fuel) and end cumuls (time) of random plans are the evaluator's."""
    import numpy as np

    from tests.helpers import random_plan
    from tests.models.test_routing import assert_model_cost_is_the_evaluators

    for seed in range(0, 40, 4):
        inst = tiny_profile_instance(seed)
        assert_model_cost_is_the_evaluators(inst, random_plan(np.random.default_rng(seed), inst), objective)


@pytest.mark.parametrize(("objective", "seeds", "least"), [
    *((o, SMALL[:8], 7) for o in OBJECTIVES),
    *(pytest.param(o, SMALL, 28, marks=pytest.mark.slow) for o in OBJECTIVES)])
def test_routing_reaches_the_optimum_with_profiles(objective: str, seeds: list[int], least: int) -> None:
    """Tiny instances with two profiles, 400 solutions each.

    Measured while writing over the 32 seeds: distance 32/32, time 31/32, fuel 32/32."""
    hits = 0
    for seed in seeds:
        inst = tiny_profile_instance(seed)
        best = capacitated_optimum(inst, objective)
        res = edvrp.solve(inst, objective, "routing", seed=seed, params=RoutingParams(solution_limit=400))
        value = evaluate(inst, res.solution).value(objective)
        assert value >= best - 1e-9 * max(1.0, best)  # never below the optimum
        assert res.status in (Status.OPTIMAL, Status.FEASIBLE)
        hits += value <= best * (1 + 1e-6) + 1e-6
    assert hits >= least, f"{objective}: optimum on {hits}/{len(seeds)}"


def test_the_mip_proves_distance_by_the_min_d_relaxation_where_it_is_tight() -> None:
    """Profile 0 of the family is never longer than profile 1, so on the paper case a route on a profile-0
    machine costs what the relaxation says: the relaxation's bound proves it, the per-vehicle model is not built;
    where it is not tight the per-vehicle model still proves the optimum."""
    by_relaxation = 0
    for seed in SMALL[:16]:
        inst = tiny_profile_instance(seed)
        res = edvrp.solve(inst, "distance", "mip", params=MipParams(mip_gap=1e-9))
        assert_proven_optimal(inst, res, "distance", capacitated_optimum(inst, "distance"), model="directed")
        by_relaxation += "min-d relaxation" in res.stats.note
    assert by_relaxation >= 4
