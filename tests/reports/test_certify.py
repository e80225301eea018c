"""certify(): heuristic + warm-started exact solvers against brute force on tiny farms."""

from __future__ import annotations

import pytest

from heuristics.params import OGAParams
from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.generator import generate_instance
from instances.solution import Solution
from models.brute import solve_brute
from models.bounds import lower_bound
from reports.certify import certify, summary

SMALL = OGAParams(population=20, generations=5)  # weak on purpose: leaves room for the exact solver


@pytest.fixture(scope="module")
def tiny():
    return generate_instance(lines=6, machines=2, seed=3)


def _value(inst, routes, obj):
    return evaluate(inst, Solution(tuple(tuple(map(tuple, r)) for r in routes))).value(obj)


@pytest.mark.parametrize("objective", ["distance", "fuel"])
def test_mip_certifies_against_brute_force(tiny, objective):
    opt = evaluate(tiny, solve_brute(tiny, objective)).value(objective)
    res = certify(tiny, objective, exact="mip", time_limit=120, seed=1, params=SMALL)
    d = res.to_dict()
    h, best = d["heuristic"]["value"], d["best"]["value"]
    # every value is the evaluator's
    assert h == pytest.approx(_value(tiny, d["heuristic"]["routes"], objective), rel=1e-12)
    assert best == pytest.approx(_value(tiny, d["best"]["routes"], objective), rel=1e-12)
    assert d["exact"]["mip"]["status"] == "optimal"
    assert best == pytest.approx(opt, rel=1e-9)
    assert d["bound"] == pytest.approx(opt, rel=1e-6) and d["bound"] <= best and d["bound_source"] == "mip"
    assert d["gap"] == pytest.approx((h - d["bound"]) / h, abs=1e-12)
    if h > opt * (1 + 1e-6):
        assert d["status"] == "improved" and not d["proven_optimal"]
    else:
        assert d["status"] == "proven_optimal" and d["proven_optimal"]
    assert set(d) >= {"heuristic", "best", "bound", "gap", "status", "exact"}


def test_paper_oga_proven_optimal_on_tiny_farm(tiny):
    # the paper configuration finds the optimum of a 6-line farm; the MIP proves it
    opt = evaluate(tiny, solve_brute(tiny, "distance")).value("distance")
    res = certify(tiny, "distance", exact="mip", time_limit=120, seed=0)
    assert res.heuristic.values["distance"] == pytest.approx(opt, rel=1e-9)
    assert res.proven_optimal and res.gap <= 1e-6
    assert "proven optimal" in summary(res)


def test_routing_gives_plans_but_no_bound(tiny):
    res = certify(tiny, "time", exact="routing", time_limit=2, params=SMALL, use_simple_bound=False)
    d = res.to_dict()
    assert d["bound"] is None and d["gap"] is None and d["bound_source"] is None
    assert d["status"] in ("no_bound", "improved")
    assert d["best"]["value"] <= d["heuristic"]["value"]
    assert d["exact"]["routing"]["value"] >= evaluate(tiny, solve_brute(tiny, "time")).value("time") - 1e-9
    assert "no bound" in summary(res) or "better plan" in summary(res)


def test_routing_with_the_combinatorial_bound(tiny):
    res = certify(tiny, "time", exact="routing", time_limit=2, params=SMALL)
    d = res.to_dict()
    assert d["bound_source"] == "combinatorial" and d["bound"] == lower_bound(tiny, "time")
    h = d["heuristic"]["value"]
    assert d["gap"] == pytest.approx((h - d["bound"]) / h) and d["status"] in ("gap", "improved")


def test_both_uses_mip_bound_and_best_plan_of_both(tiny):
    opt = evaluate(tiny, solve_brute(tiny, "fuel")).value("fuel")
    res = certify(tiny, "fuel", exact="both", time_limit=15, params=SMALL)
    assert set(res.solvers) == {"routing", "mip"}
    vals = [s.values["fuel"] for s in res.solvers.values()] + [res.heuristic.values["fuel"]]
    assert res.best.values["fuel"] == pytest.approx(min(vals), rel=1e-12)
    assert res.bound == pytest.approx(opt, rel=1e-6)
    # the split never hands out more than the limit: heuristic share + routing + MIP budgets
    lim = [res.solvers[n].extra["time_limit"] for n in ("routing", "mip")]
    assert lim[0] < lim[0] + lim[1] <= 15


@pytest.mark.parametrize("kw", [{"heuristic": "sa"}, {"exact": "cplex"}, {"time_limit": 0},
                                {"time_limit": -5}, {"objective": "speed"}])
def test_bad_arguments(tiny, kw):
    args = {"objective": "distance", **kw}
    with pytest.raises(EdvrpError):
        certify(tiny, **args)
