"""edvrp.certify: heuristic + warm-started exact solvers against brute force on a tiny farm; the
``--json`` dict (certify_dict) and the readable summary."""

from __future__ import annotations

import json

import pytest

from edvrp.certification import certify, certify_dict, certify_summary
from heuristics.params import MemeticParams, OGAParams
from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.result import Status
from instances.solution import Solution
from models.bounds import lower_bound
from models.brute import solve_brute

SMALL = OGAParams(population=20, generations=5)  # weak on purpose: leaves room for the exact solver
KEYS = {"instance", "objective", "heuristic", "best", "bound", "bound_source", "gap", "incumbent_gap", "status",
        "verdict", "proven_optimal", "exact", "runtime_s", "time_limit"}


def _value(inst, routes, obj):
    return evaluate(inst, Solution(tuple(tuple(map(tuple, r)) for r in routes))).value(obj)


@pytest.mark.parametrize("objective", ["distance", "fuel"])
def test_mip_certifies_against_brute_force(tiny_farm, objective):
    opt = solve_brute(tiny_farm, objective).value
    res = certify(tiny_farm, objective, exact="mip", time_limit=120, seed=1, params=SMALL)
    d = certify_dict(res)
    assert set(d) == KEYS and json.loads(json.dumps(d)) == d
    h, best = d["heuristic"]["value"], d["best"]["value"]
    # every value is the evaluator's
    assert h == pytest.approx(_value(tiny_farm, d["heuristic"]["routes"], objective), rel=1e-12)
    assert best == pytest.approx(_value(tiny_farm, d["best"]["routes"], objective), rel=1e-12)
    assert d["heuristic"]["method"] == "oga" and d["heuristic"]["seed"] == 1
    # the MIP proves the optimum, or the flow bound does before it (then the MIP is skipped)
    assert d["exact"]["mip"]["status"] == "optimal" if "mip" in d["exact"] else d["bound_source"] == "flow"
    assert best == pytest.approx(opt, rel=1e-9)
    assert d["bound"] == pytest.approx(opt, rel=1e-6) and d["bound"] <= best and d["bound_source"] in ("mip", "flow")
    assert d["gap"] == pytest.approx((h - d["bound"]) / h, abs=1e-12)
    assert d["incumbent_gap"] == pytest.approx((best - d["bound"]) / best, abs=1e-12)
    # status: the best plan's (proven here); verdict: what the bound says of the heuristic
    assert d["status"] == "optimal" and res.status == Status.OPTIMAL
    if h > opt * (1 + 1e-6):
        assert d["verdict"] == "improved" and not d["proven_optimal"]
    else:
        assert d["verdict"] == "proven_optimal" and d["proven_optimal"]
    assert d["objective"] == objective and d["instance"] == tiny_farm.name and d["time_limit"] == 120


def test_paper_oga_proven_optimal_on_tiny_farm(tiny_farm):
    # the paper configuration finds the optimum of a 6-line farm; the MIP proves it
    opt = solve_brute(tiny_farm, "distance").value
    res = certify(tiny_farm, "distance", exact="mip", time_limit=120, seed=0)
    assert res.stats.start.values["distance"] == pytest.approx(opt, rel=1e-9)
    assert res.stats.certificate.proven_optimal and res.stats.certificate.gap <= 1e-6
    assert "proven optimal" in certify_summary(res)


def test_routing_gives_plans_but_no_bound(tiny_farm):
    res = certify(tiny_farm, "time", exact="routing", time_limit=2, params=SMALL, use_simple_bound=False)
    d = certify_dict(res)
    assert d["bound"] is None and d["gap"] is None and d["bound_source"] is None
    assert d["verdict"] in ("no_bound", "improved") and d["status"] in ("feasible", "time_limit")
    assert d["best"]["value"] <= d["heuristic"]["value"]
    assert d["exact"]["routing"]["value"] >= solve_brute(tiny_farm, "time").value - 1e-9
    assert 0 < d["exact"]["routing"]["time_limit"] <= 2  # what the heuristic left of the whole limit
    text = certify_summary(res)
    assert "no bound" in text or "better plan" in text


def test_routing_with_the_combinatorial_bound(tiny_farm):
    res = certify(tiny_farm, "time", exact="routing", time_limit=2, params=SMALL)
    d = certify_dict(res)
    assert d["bound_source"] == "combinatorial" and d["bound"] == lower_bound(tiny_farm, "time")
    h = d["heuristic"]["value"]
    assert d["gap"] == pytest.approx((h - d["bound"]) / h) and d["verdict"] in ("gap", "improved")
    assert "models.bounds.lower_bound" in certify_summary(res)


def test_both_uses_mip_bound_and_best_plan_of_both(tiny_farm):
    opt = solve_brute(tiny_farm, "fuel").value
    res = certify(tiny_farm, "fuel", exact="both", time_limit=15, params=SMALL)
    solvers = dict(res.stats.solvers)
    # memetic: the default second start; the MIP skipped when the flow bound proves the optimum
    assert set(solvers) == {"memetic", "routing", "mip"} or set(solvers) == {"memetic", "routing"} \
        and res.stats.bound_source == "flow"
    vals = [s.values["fuel"] for s in solvers.values()] + [res.stats.start.values["fuel"]]
    assert res.values["fuel"] == pytest.approx(min(vals), rel=1e-12)
    assert res.bound == pytest.approx(opt, rel=1e-6)


def test_the_second_start_seeds_the_solvers_but_the_certificate_is_the_heuristics(tiny_farm):
    """start_method: the memetic plan starts the exact solvers; the certified gap is OGA's own."""
    from instances.result import Result

    bad = OGAParams(population=4, generations=1)  # a weak OGA plan
    res = certify(tiny_farm, "time", time_limit=20, params=bad, seed=1)
    st = res.stats
    mem = st.solver("memetic")
    assert isinstance(mem, Result) and mem.method == "memetic"
    assert res.value <= min(mem.value, st.start.value) + 1e-9
    assert st.certificate.gap == pytest.approx(max(0.0, (st.start.value - res.bound) / st.start.value))
    off = certify(tiny_farm, "time", time_limit=20, params=bad, seed=1, start_method=None)
    assert off.stats.solver("memetic") is None and off.stats.start.value == st.start.value
    assert off.bound <= solve_brute(tiny_farm, "time").value * (1 + 1e-9)


def test_both_never_hands_out_more_than_the_limit(tiny_farm):
    res = certify(tiny_farm, "fuel", exact="both", time_limit=3, params=SMALL)
    d = certify_dict(res)
    # the split never hands out more than the limit: heuristic share + routing + MIP budgets
    # (the MIP is skipped when the flow bound proves the plan: then routing's budget alone)
    lim = [d["exact"][n]["time_limit"] for n in ("routing", "mip") if n in d["exact"]]
    assert lim[0] <= sum(lim) <= 3 and (len(lim) == 2 or d["bound_source"] == "flow")


@pytest.mark.parametrize("kw", [{"heuristic": "sa"}, {"heuristic": "rand"}, {"heuristic": "mip"},
                                {"exact": "cplex"}, {"time_limit": 0},
                                {"time_limit": -5}, {"objective": "speed"}])
def test_bad_arguments(tiny_farm, kw):
    args = {"objective": "distance", **kw}
    with pytest.raises(EdvrpError):
        certify(tiny_farm, **args)


@pytest.mark.parametrize("objective", ["distance", "time", "fuel"])
def test_certify_with_distance_profiles_proves_tiny_optima(objective: str) -> None:
    """Two distance profiles (machines that turn differently): the certificate's bound is valid and the MIP,
    which drives each machine on its own d, proves the optimum of enumeration."""
    from instances.generate.random_matrix import tiny_profile_instance
    from tests.helpers import capacitated_optimum

    for seed in (0, 3, 15):
        inst = tiny_profile_instance(seed)
        best = capacitated_optimum(inst, objective)
        res = certify(inst, objective, heuristic="memetic", time_limit=20, params=MemeticParams(iterations=200))
        assert res.value == pytest.approx(best, rel=1e-9, abs=1e-9)
        assert res.bound is not None and res.bound <= best * (1 + 1e-9) + 1e-9
        assert res.status.value == "optimal"


def test_the_time_the_solvers_leave_goes_to_the_memetic_search(tiny_farm, monkeypatch):
    """Solvers that end early without a proof leave their time to the memetic search, warm-started from the
    best plan: the returned plan is never worse, the bound stays, the certificate names the better plan."""
    import models.certify as certify_module
    from instances.stopping import Deadline

    real = certify_module.certify_plan

    def quick(instance, objective, start, **kw):  # routing left out, the combinatorial bound only: ends at once
        return real(instance, objective, start, exact="routing", deadline=Deadline(0.01))

    monkeypatch.setattr(certify_module, "certify_plan", quick)
    monkeypatch.setattr("edvrp.certification.TIME_LEFT_MIN_S", 1.0)  # a short test: 3 s in all
    bad = OGAParams(population=4, generations=1)  # a weak OGA plan
    res = certify(tiny_farm, "time", exact="routing", time_limit=3, params=bad, seed=1, start_method=None)
    st = res.stats
    more = st.solver("memetic (time left)")
    assert more is not None and more.method == "memetic"
    assert res.bound == lower_bound(tiny_farm, "time")
    assert res.value == pytest.approx(more.value) and res.value < st.start.value  # it improved on OGA's plan
    d = certify_dict(res)
    assert d["incumbent_gap"] == pytest.approx((res.value - res.bound) / res.value)
    assert d["gap"] == pytest.approx((st.start.value - res.bound) / st.start.value)  # the heuristic's own
    assert res.value >= solve_brute(tiny_farm, "time").value - 1e-9
    evaluate(tiny_farm, res.solution)  # a valid plan


@pytest.mark.parametrize("objective", ["distance", "time"])
def test_a_plan_the_trip_bound_proves_skips_the_mip(objective: str) -> None:
    """Capacitated distance and makespan: once the trip bound reaches the plan's value the MIP (and for the
    makespan the column generation) is not run; the plan is the brute-force optimum and the status says
    optimal."""
    from tests.helpers import capacitated_optimum
    from tests.models.test_trips import _fielded_instance

    for seed in (0, 4, 9):
        inst = _fielded_instance(seed)
        res = certify(inst, objective, heuristic="memetic", time_limit=None, seed=0)  # no clock: no load effect
        assert res.status is Status.OPTIMAL and res.stats.bound_source == "trips"
        assert not {"mip", "colgen"} & {name for name, _ in res.stats.solvers}
        assert res.value == pytest.approx(capacitated_optimum(inst, objective), rel=1e-9)
