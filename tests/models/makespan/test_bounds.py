"""models.makespan.bounds: the reported bound is valid, the plan real, 'proven' means optimal."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.stopping import Deadline
from instances.validate import validate
from models.bounds import lower_bound
from models.brute import solve_brute
from models.makespan.bounds import BoundParams, makespan_bound
from tests.models.makespan.test_colgen import instances


def checked_bound(inst, opt: float, limit: float = 5.0, params: BoundParams | None = None):
    """makespan_bound's result after the checks against the optimum ``opt``: a valid plan scored by the
    evaluator, a bound never above the optimum nor below the combinatorial one, a proof only at the optimum."""
    res = makespan_bound(inst, Deadline(limit), params=params or BoundParams())
    validate(inst, res.solution)
    assert res.value == pytest.approx(evaluate(inst, res.solution).makespan, rel=1e-12)
    assert res.bound <= opt * (1 + 1e-9) + 1e-9, (inst.name, res.bound, opt, res.stats.bound_method)
    assert res.bound >= lower_bound(inst, "time") * (1 - 1e-12) or res.bound == res.value
    assert res.value >= opt * (1 - 1e-9)
    if res.proven_optimal:
        assert res.value == pytest.approx(opt, rel=1e-6)
    assert 0.0 <= res.gap <= 1.0
    return res


def check(inst, limit: float = 5.0, params: BoundParams | None = None) -> bool:
    return checked_bound(inst, solve_brute(inst, "time").values["time"], limit, params).proven_optimal


@pytest.mark.slow  # 10-23 s: the default run stays under 10 minutes (make test-all runs it)
def test_valid_on_random_tiny_instances() -> None:
    cases = list(instances(40, 7))
    proven = sum(check(inst) for inst in cases)
    assert proven >= 0.75 * len(cases)


@pytest.mark.slow
def test_valid_on_hundreds_of_random_tiny_instances() -> None:
    for inst in instances(300, 8):
        check(inst)


def test_proves_tiny_farms_from_a_poor_start() -> None:
    for lines, seed in ((6, 0), (7, 1), (8, 2)):
        inst = generate_instance(lines=lines, machines=3, seed=seed)
        assert check(inst, 20.0)


def test_without_column_generation_only_the_combinatorial_bound() -> None:
    rng = np.random.default_rng(1)
    inst = next(instances(1, 3))
    res = makespan_bound(inst, Deadline(5), params=BoundParams(use_colgen=False))
    assert res.stats.bound_method == "combinatorial"
    assert res.bound == pytest.approx(min(res.value, lower_bound(inst, "time")))
    assert rng is not None


def test_the_column_generation_policy_is_passed_through_the_bound_params(caplog) -> None:
    # final_share 1: every proof attempt of the bisection is the final one (none before the clock says so
    # with the default); the policy reaches the column generation through makespan_bound's parameters
    import logging

    from models.makespan.colgen import ColgenParams, ColgenPolicy

    inst = generate_instance(lines=8, machines=3, seed=2)
    caplog.set_level(logging.DEBUG, logger="models.makespan.colgen")
    finals = {}
    for share in (0.0, 1.0):
        caplog.clear()
        params = BoundParams(colgen=ColgenParams(policy=ColgenPolicy(final_share=share)))
        check(inst, 20.0, params)
        finals[share] = sum("final proof attempt (time" in r.getMessage() for r in caplog.records)
    assert finals[0.0] == 0 and finals[1.0] > 0
