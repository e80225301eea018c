"""instances.result: one Result, one Status vocabulary, the gap rule, re-scoring by the evaluator."""

from __future__ import annotations

import dataclasses
import json
import logging
import math

import pytest

from instances.errors import EdvrpError, InvalidSolution
from instances.evaluate import evaluate
from instances.result import Result, Status, clamp_bound, relative_gap, stats_dict, stopped_status
from instances.solution import Solution
from instances.stopping import Deadline, clear_interrupt, request_interrupt


def test_status_vocabulary_is_the_issues():
    assert [s.value for s in Status] == ["optimal", "feasible", "time_limit", "interrupted", "infeasible", "error"]
    assert Status("optimal") is Status.OPTIMAL and Status.OPTIMAL == "optimal"
    assert str(Status.TIME_LIMIT) == "time_limit" and f"{Status.ERROR}" == "error"
    assert json.dumps({"s": Status.FEASIBLE}) == '{"s": "feasible"}'


@pytest.mark.parametrize("value,bound,gap", [(100.0, 90.0, 0.1), (100.0, None, None), (100.0, -math.inf, None),
                                             (100.0, math.nan, None), (100.0, -5.0, 1.0), (100.0, 100.0 + 1e-9, 0.0),
                                             (0.0, 0.0, 0.0), (0.0, None, None)])
def test_relative_gap(value, bound, gap):
    got = relative_gap(value, bound)
    assert got == (None if gap is None else pytest.approx(gap, abs=1e-12))


def test_clamp_bound_and_a_suspicious_excess_is_logged(caplog):
    assert clamp_bound(10.0, None) is None and clamp_bound(10.0, -math.inf) is None
    assert clamp_bound(10.0, -1.0) == 0.0 and clamp_bound(10.0, 9.5) == 9.5
    with caplog.at_level(logging.WARNING, logger="instances.result"):
        assert clamp_bound(10.0, 10.0 + 1e-9) == 10.0
        assert not caplog.records  # rounding: silent
        assert clamp_bound(10.0, 11.0) == 10.0
    assert "exceeds the plan's value" in caplog.text


def test_result_of_rescores_pads_and_clamps(hand):
    plan = Solution([[(1, 0), (2, 1)]], values={"distance": -1.0, "time": 0.0, "fuel": 0.0})  # a solver's own numbers
    res = Result.of(hand, plan, "s", status="optimal", method="brute", runtime_s=0.125, bound=36.0, seed=None)
    ev = evaluate(hand, Solution([[(1, 0), (2, 1)], []]))
    assert res.values == ev.values and res.value == ev.values["distance"] == 35.0  # the evaluator's, not the solver's
    assert res.routes == (((1, 0), (2, 1)), ())  # padded to one route per machine
    assert res.objective == "distance" and res.status is Status.OPTIMAL and res.proven_optimal
    assert res.bound == 35.0 and res.gap == 0.0  # the bound clamped to the value
    assert res.solution.method == "brute" and res.solution.objective == "distance" and res.instance == "hand"
    assert res.runtime_s == 0.125 and res.solution.runtime_s == 0.125
    assert res.warm_start_accepted is None and res.stats is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.value = 1.0  # type: ignore[misc]
    assert res.replace(method="x").method == "x" and res.method == "brute"


def test_result_of_refuses_invalid_plans_and_unknown_status(hand):
    with pytest.raises(InvalidSolution, match="line 2 is never served"):
        Result.of(hand, Solution([[(1, 0)], []]), "time", status="feasible", method="m", runtime_s=0.0)
    with pytest.raises(EdvrpError, match="status: 'failed' is not one of optimal, feasible"):
        Result.of(hand, Solution([[(1, 0), (2, 0)]]), "time", status="failed", method="m", runtime_s=0.0)
    with pytest.raises(EdvrpError, match="objective"):
        Result.of(hand, Solution([[(1, 0), (2, 0)]]), "speed", status="feasible", method="m", runtime_s=0.0)


@dataclasses.dataclass(frozen=True)
class _Stats:
    rounds: int
    history: tuple[float, ...]


def test_to_dict_has_the_plan_keys_and_the_result_keys(hand):
    res = Result.of(hand, Solution([[(2, 0)], [(1, 1)]]), "time", status=Status.TIME_LIMIT, method="m",
                    runtime_s=1.5, bound=55.0, seed=4, warm_start_accepted=True, stats=_Stats(3, (2.0, math.inf)))
    d = res.to_dict()
    assert {"format", "instance", "objective", "routes", "values", "method", "seed", "runtime_s"} <= set(d)
    assert (d["status"], d["value"], d["bound"], d["warm_start_accepted"]) == ("time_limit", 110.0, 55.0, True)
    assert d["gap"] == pytest.approx(0.5) and d["seed"] == 4 and d["routes"] == [[[2, 0]], [[1, 1]]]
    assert d["stats"] == {"rounds": 3, "history": [2.0, None]}  # JSON-able: tuples as lists, inf as null
    json.dumps(d, allow_nan=False)
    assert stats_dict(None) == {} and stats_dict({"a": 1}) == {"a": 1}
    with pytest.raises(TypeError):
        stats_dict(3)


def test_stopped_status():
    assert stopped_status(None, "feasible") is Status.FEASIBLE
    assert stopped_status(Deadline(None), Status.OPTIMAL) is Status.OPTIMAL
    assert stopped_status(Deadline(0.0), "feasible") is Status.TIME_LIMIT
    request_interrupt()
    try:
        assert stopped_status(Deadline(None), "feasible") is Status.INTERRUPTED
        assert stopped_status(Deadline(0.0), "feasible") is Status.INTERRUPTED  # the user's stop wins
    finally:
        clear_interrupt()
