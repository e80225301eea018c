"""models.mip.cutloop: the one cut loop (LP rounds, then solve-separate-resolve rounds) of every model."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.result import Status
from instances.solution import Solution
from instances.stopping import Deadline
from models.brute import solve_brute
from models.mip import MipParams, solve_mip
from models.mip.cutloop import plan_value


def test_integer_rounds_add_whole_line_cuts_and_converge() -> None:
    # with the triangle broken, distance uses the multi-route directed model and the loop needs cuts
    found = False
    for seed in range(20):
        inst = random_matrix_instance(np.random.default_rng(seed), 7, 3, break_triangle=True)
        res = solve_mip(inst, "distance", MipParams(subtour="cuts", mip_gap=1e-9))
        assert res.status == Status.OPTIMAL and res.stats.model == "directed"
        if res.stats.cut_rounds > 0:
            found = True
            assert res.stats.cuts > 0
            assert res.values["distance"] == pytest.approx(solve_brute(inst, "distance").values["distance"], rel=1e-6)
            break
    assert found


@pytest.mark.parametrize("objective,lines", [("distance", 10), ("fuel", 10), ("time", 6)])
def test_lp_rounds_tighten_the_root_of_the_endpoint_models(objective: str, lines: int) -> None:
    inst = generate_instance(lines=lines, machines=2, seed=3)
    res = solve_mip(inst, objective, deadline=Deadline(60))
    assert res.status == Status.OPTIMAL
    assert res.stats.model == ("tour" if objective == "distance" else "fleet")
    assert res.stats.lp_cut_rounds > 0 and res.stats.cuts > 0
    assert res.bound is not None and res.bound <= res.value


def test_the_flow_model_needs_no_cuts(tiny_farm) -> None:
    res = solve_mip(tiny_farm, "time", MipParams(subtour="flow"), deadline=Deadline(60))
    assert res.status == Status.OPTIMAL
    assert res.stats.cut_rounds == 0 and res.stats.lp_cut_rounds == 0


def test_plan_value_is_the_evaluators(hand) -> None:
    plan = [[(1, 0), (2, 1)], []]
    for obj in ("distance", "time", "fuel"):
        assert plan_value(hand, plan, obj) == evaluate(hand, Solution(plan)).value(obj)
