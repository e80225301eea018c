"""Every registered method on capacitated instances: valid plans with stops, never below the optimum,
never a proof it does not have, and a warm start never made worse."""

from __future__ import annotations

import pytest

import edvrp
from edvrp.methods import METHODS, method_names
from instances.evaluate import evaluate
from instances.generate.random_matrix import tiny_capacity_instance
from instances.plans.construct import nearest_fleet
from instances.plans.refill import refill_plan
from instances.result import Status
from instances.solution import Solution
from instances.validate import validate
from models.routing_params import RoutingParams
from tests.helpers import capacitated_optimum

#: A budget that makes each method quick and reproducible (routing: 50 solutions, about 0.2 s a farm, where
#: a 1 s limit took 9 s a test; the tests assert validity and bounds, not optimality).
QUICK = {"routing": {"params": RoutingParams(solution_limit=50)}, "mip": {"time_limit": 10.0}}


def _budget(name: str) -> dict:
    m = METHODS[name]
    if name in QUICK:
        return dict(QUICK[name])
    if m.iterations is not None and m.params_type is not None:
        small = {"generations": 20, "iterations": 100, "plans": 200}
        field = m.iterations
        if field in small:
            return {"params": m.params_type(**{field: small[field]})}
    return {}


SEEDS = [s for s in range(24) if tiny_capacity_instance(s).n_lines <= 5][:8]


@pytest.mark.parametrize("method", sorted(METHODS))
@pytest.mark.parametrize("objective", ["distance", "time", "fuel"])
def test_every_method_plans_within_the_tanks(method: str, objective: str) -> None:
    for seed in SEEDS:
        inst = tiny_capacity_instance(seed)
        res = edvrp.solve(inst, objective, method, **_budget(method))
        validate(inst, res.solution)
        best = capacitated_optimum(inst, objective)
        assert res.value >= best - 1e-9 * max(1.0, best)
        if res.bound is not None:
            assert res.bound <= best + 1e-6 * max(1.0, best)
        if res.status is Status.OPTIMAL:
            assert METHODS[method].capacity and res.value == pytest.approx(best, rel=1e-9)


def test_a_method_without_capacity_runs_on_the_relaxation_and_never_claims_a_proof() -> None:
    plain = [n for n in method_names(capacity=False) if METHODS[n].exact]
    for name in plain:
        for seed in SEEDS[:4]:
            res = edvrp.solve(tiny_capacity_instance(seed), "distance", name, **_budget(name))
            assert res.status is not Status.OPTIMAL


@pytest.mark.parametrize("method", method_names(warm_start=True))
def test_a_warm_start_with_stops_is_never_made_worse(method: str) -> None:
    for seed in SEEDS[:4]:
        inst = tiny_capacity_instance(seed)
        for objective in ("distance", "time"):
            warm = refill_plan(inst, Solution(tuple(nearest_fleet(inst, objective))), objective)
            res = edvrp.solve(inst, objective, method, warm_start=warm, **_budget(method))
            assert res.value <= evaluate(inst, warm).value(objective) * (1 + 1e-12)
