"""models.certify.certify_plan: warm-start the exact solvers from a plan, bound its gap (vs brute force)."""

from __future__ import annotations

import numpy as np
import pytest

from heuristics.oga import solve_oga
from heuristics.params import OGAParams
from heuristics.simple import simple_plan
from instances.errors import EdvrpError
from instances.result import Result, Status
from instances.stopping import Deadline
from models.bounds import lower_bound
from models.brute import solve_brute
from models.certificate import Certificate
from models.certify import CertifyStats, certify_plan

SMALL = OGAParams(population=20, generations=5)  # weak on purpose: leaves room for the exact solver


def _start(inst, objective):
    return solve_oga(inst, objective, SMALL, seed=1)


@pytest.mark.parametrize("objective", ["distance", "fuel", "time"])
def test_mip_certifies_a_plan_against_brute_force(tiny_farm, objective):
    opt = solve_brute(tiny_farm, objective).value
    start = _start(tiny_farm, objective)
    res = certify_plan(tiny_farm, objective, start, exact="mip", use_makespan_bound=False, use_flow_bound=False)
    st = res.stats
    assert isinstance(st, CertifyStats) and isinstance(st.certificate, Certificate) and st.start is start
    assert [name for name, _ in st.solvers] == ["mip"] and st.solver("routing") is None
    mip = st.solver("mip")
    assert mip.status == Status.OPTIMAL and mip.warm_start_accepted is not None
    # the result is the best plan: the MIP's optimum, proven
    assert res.value == pytest.approx(opt, rel=1e-9) and res.status == Status.OPTIMAL
    assert res.bound == pytest.approx(opt, rel=1e-6) and res.bound <= res.value and st.bound_source == "mip"
    assert mip.method == "mip" and res.objective == objective
    assert res.method == ("mip" if mip.value < start.value * (1 - 1e-12) else start.method)
    # the certificate is the start's
    cert = st.certificate
    assert cert.heuristic == start.value and cert.incumbent == pytest.approx(res.value)
    assert cert.gap == pytest.approx((start.value - cert.bound) / start.value, abs=1e-12)
    if start.value > opt * (1 + 1e-6):
        assert st.verdict == "improved" and not cert.proven_optimal
    else:
        assert st.verdict == "proven_optimal" and cert.proven_optimal
    assert st.time_limit is None


def test_makespan_runs_the_makespan_bound_first_and_says_which_bound_won(tiny_farm):
    opt = solve_brute(tiny_farm, "time").value
    start = _start(tiny_farm, "time")
    res = certify_plan(tiny_farm, "time", start, exact="mip")
    st = res.stats
    names = [name for name, _ in st.solvers]
    assert names[0] == "colgen" and names[1:] in ([], ["mip"])
    colgen = st.solver("colgen")
    assert colgen.bound <= opt * (1 + 1e-9) and colgen.value >= opt * (1 - 1e-9)
    assert colgen.stats.bound_method in ("combinatorial", "colgen", "branch-and-price")
    # proven optimal by the makespan bound: the MIP is skipped
    assert (names == ["colgen"]) == (colgen.status == Status.OPTIMAL)
    assert res.value == pytest.approx(opt, rel=1e-9) and res.status == Status.OPTIMAL
    assert st.bound_source in ("colgen", "branch-and-price", "mip", "combinatorial")
    if st.bound_source in ("colgen", "branch-and-price"):
        assert res.bound == pytest.approx(min(colgen.bound, res.value))
    assert res.bound <= opt * (1 + 1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_makespan_certificate_with_yards_and_ready_times_against_brute_force(seed):
    import numpy as np

    from instances.generate.random_matrix import random_matrix_instance

    rng = np.random.default_rng([seed, 77])
    inst = random_matrix_instance(rng, int(rng.integers(3, 7)), int(rng.integers(2, 4)), break_triangle=bool(seed % 2),
                                  yards=2, ready=200.0)
    opt = solve_brute(inst, "time").value
    start = Result.of(inst, simple_plan(inst), "time", status="feasible", method="simple", runtime_s=0.0)
    res = certify_plan(inst, "time", start, exact="mip", deadline=Deadline(20.0))
    assert res.bound <= opt * (1 + 1e-9) + 1e-9 and res.value >= opt * (1 - 1e-9)
    assert res.stats.solver("colgen").bound <= opt * (1 + 1e-9) + 1e-9


def test_an_optimal_start_is_proven_optimal(tiny_farm):
    opt = solve_brute(tiny_farm, "time")
    res = certify_plan(tiny_farm, "time", opt, exact="mip")
    assert res.stats.verdict == "proven_optimal" and res.stats.certificate.proven_optimal
    assert res.status == Status.OPTIMAL and res.value == pytest.approx(opt.value, rel=1e-9)
    assert res.stats.certificate.gap <= 1e-6


def test_routing_gives_plans_and_the_combinatorial_bound(tiny_farm):
    start = _start(tiny_farm, "time")
    res = certify_plan(tiny_farm, "time", start, exact="routing", deadline=Deadline(1.0))
    st = res.stats
    assert [name for name, _ in st.solvers] == ["routing"]
    assert st.bound_source == "combinatorial" and res.bound == pytest.approx(lower_bound(tiny_farm, "time"))
    assert res.value <= start.value and res.value >= solve_brute(tiny_farm, "time").value * (1 - 1e-9)
    assert st.verdict in ("gap", "improved") and res.status in (Status.FEASIBLE, Status.TIME_LIMIT)
    assert st.time_limit == 1.0 and st.solver("routing").stats.time_limit <= 1.0
    bare = certify_plan(tiny_farm, "time", start, exact="routing", deadline=Deadline(0.5), use_simple_bound=False)
    assert bare.bound is None and bare.gap is None and bare.stats.bound_source is None
    assert bare.stats.verdict in ("no_bound", "improved") and bare.stats.certificate.gap is None


@pytest.mark.slow  # 5 s; tests/edvrp/test_certify.py's twin runs by default
def test_both_uses_the_mip_bound_and_the_best_plan_of_both(tiny_farm):
    opt = solve_brute(tiny_farm, "fuel").value
    start = _start(tiny_farm, "fuel")
    res = certify_plan(tiny_farm, "fuel", start, exact="both", deadline=Deadline(15.0))
    solvers = dict(res.stats.solvers)
    # routing first, the MIP warm-started from the better plan (skipped when the flow bound proves it)
    assert list(solvers) == ["routing", "mip"] or list(solvers) == ["routing"] and res.stats.bound_source == "flow"
    vals = [r.value for r in solvers.values()] + [start.value]
    assert res.value == pytest.approx(min(vals), rel=1e-12)
    assert res.bound == pytest.approx(opt, rel=1e-6)
    # routing gets its share of what is left; the MIP the rest
    assert solvers["routing"].stats.time_limit <= 15.0 / 3 + 1e-9


def test_no_time_left_skips_the_solvers_and_keeps_the_plan(tiny_farm):
    start = Result.of(tiny_farm, simple_plan(tiny_farm), "distance", status="feasible", method="simple",
                      runtime_s=0.0)
    res = certify_plan(tiny_farm, "distance", start, exact="both", deadline=Deadline(0.0))
    assert res.stats.solvers == () and res.routes == start.routes and res.method == "simple"
    assert res.stats.bound_source == "combinatorial" and res.status == Status.TIME_LIMIT


def test_the_tolerance_decides(tiny_farm):
    start = Result.of(tiny_farm, simple_plan(tiny_farm), "time", status="feasible", method="simple", runtime_s=0.0)
    loose = certify_plan(tiny_farm, "time", start, exact="routing", deadline=Deadline(0.2), tolerance=1.0)
    assert loose.stats.certificate.proven_optimal and loose.status == Status.OPTIMAL


def test_bad_arguments(tiny_farm):
    start = _start(tiny_farm, "time")
    with pytest.raises(EdvrpError, match="exact"):
        certify_plan(tiny_farm, "time", start, exact="cplex")
    with pytest.raises(EdvrpError, match="start: a plan for time, certified for fuel"):
        certify_plan(tiny_farm, "fuel", start)
    with pytest.raises(EdvrpError, match="objective"):
        certify_plan(tiny_farm, "speed", start)


@pytest.mark.parametrize("objective", ["distance", "fuel", "time"])
def test_certify_with_yards_and_ready_times(objective):
    """A plan of an instance with machines at yards and ready times: the MIP proves the brute-force optimum
    and the certificate's bound never exceeds it."""
    import numpy as np

    from instances.generate.random_matrix import random_matrix_instance

    for seed in range(3):
        inst = random_matrix_instance(np.random.default_rng(60 + seed), 6, 3, break_triangle=bool(seed % 2),
                                      yards=2, ready=120.0)
        opt = solve_brute(inst, objective).value
        start = _start(inst, objective)
        res = certify_plan(inst, objective, start, exact="mip")
        assert res.value == pytest.approx(opt, rel=1e-9) and res.status == Status.OPTIMAL
        assert res.stats.certificate.bound <= opt * (1 + 1e-9)
        assert lower_bound(inst, objective) <= opt * (1 + 1e-9)


def test_certify_skips_the_makespan_bound_while_the_pricing_kernels_are_not_compiled(monkeypatch):
    """Under a time limit, a first-ever compilation of the pricing kernels would break the limit: the
    bound then comes from the MIP or the combinatorial bound, and colgen does not run."""
    import models.certify as certify_module
    from instances.generate.random_matrix import random_matrix_instance
    from instances.stopping import Deadline
    from models.bounds import lower_bound

    inst = random_matrix_instance(np.random.default_rng(5), 6, 2)
    start = solve_brute(inst, "time")
    monkeypatch.setattr(certify_module, "_pricing_ready", lambda: False)
    res = certify_module.certify_plan(inst, "time", start, exact="mip", deadline=Deadline(20.0))
    assert "colgen" not in [name for name, _ in res.stats.solvers]
    assert lower_bound(inst, "time") <= res.bound <= start.value * (1 + 1e-9)


@pytest.mark.parametrize("objective", ["distance", "fuel"])
def test_distance_and_fuel_run_the_flow_bound_first(tiny_farm, objective):
    """The flow bound (models.flow_bound) runs before the MIP; proven optimal by it, the MIP is skipped."""
    opt = solve_brute(tiny_farm, objective)
    res = certify_plan(tiny_farm, objective, opt, exact="mip", deadline=Deadline(30.0))
    st = res.stats
    assert st.bound_source in ("flow", "mip", "combinatorial")
    assert res.bound <= opt.value * (1 + 1e-9) and res.status == Status.OPTIMAL
    if st.bound_source == "flow":
        assert st.solver("mip") is None  # the flow bound proved the optimum: no MIP


@pytest.mark.parametrize("objective", ["distance", "fuel"])
def test_above_flow_only_lines_the_mip_is_skipped(monkeypatch, objective):
    """Large farms (here: the threshold lowered): no MIP, the flow bound has its time and is valid."""
    import models.certify as certify_module
    from instances.generate.random_matrix import random_matrix_instance

    inst = random_matrix_instance(np.random.default_rng(31), 5, 2, break_triangle=True, yards=1, ready=50.0)
    opt = solve_brute(inst, objective).value
    start = Result.of(inst, simple_plan(inst), objective, status="feasible", method="simple", runtime_s=0.0)
    monkeypatch.setattr(certify_module, "FLOW_ONLY_LINES", 0)
    res = certify_module.certify_plan(inst, objective, start, exact="mip", deadline=Deadline(20.0))
    assert res.stats.solver("mip") is None and res.stats.bound_source in ("flow", "combinatorial")
    assert res.bound <= opt * (1 + 1e-9) + 1e-9
    assert res.bound >= lower_bound(inst, objective) * (1 - 1e-12)


def test_above_makespan_mip_max_lines_the_makespan_mip_is_skipped(monkeypatch):
    """Large farms, makespan (here: the threshold lowered): no MIP and no column generation; the makespan flow
    bound has the time, and the bound stays valid."""
    import models.certify as certify_module
    import models.flow_bound as flow_module
    from instances.generate.random_matrix import random_matrix_instance

    inst = random_matrix_instance(np.random.default_rng(32), 5, 2, break_triangle=True, yards=1, ready=50.0)
    opt = solve_brute(inst, "time").value
    start = Result.of(inst, simple_plan(inst), "time", status="feasible", method="simple", runtime_s=0.0)
    monkeypatch.setattr(certify_module, "MAKESPAN_MIP_MAX_LINES", 0)
    calls = []
    real = flow_module.makespan_flow_bound
    monkeypatch.setattr(flow_module, "makespan_flow_bound", lambda *a, **k: calls.append(k["upper"]) or real(*a, **k))
    res = certify_module.certify_plan(inst, "time", start, exact="mip", deadline=Deadline(20.0))
    assert res.stats.solver("mip") is None and res.stats.solver("colgen") is None and calls == [start.value]
    assert res.stats.bound_source in ("flow", "combinatorial")
    assert lower_bound(inst, "time") * (1 - 1e-12) <= res.bound <= opt * (1 + 1e-9) + 1e-9


@pytest.mark.parametrize("seed", range(4))
def test_large_capacitated_farm_makespan_runs_no_column_generation(seed, monkeypatch):
    """Large capacitated farms, makespan (the threshold lowered): neither the MIP, the column generation nor the
    makespan flow bound runs; the bound is the combinatorial one (with its reach bound), below the optimum."""
    import models.certify as certify_module
    from instances.generate.random_matrix import tiny_capacity_instance
    from models.bounds import capacity_bound

    inst = tiny_capacity_instance(seed)
    opt = solve_brute(inst, "time").value
    start = Result.of(inst, solve_brute(inst, "distance").solution, "time", status="feasible", method="brute",
                      runtime_s=0.0)
    monkeypatch.setattr(certify_module, "MAKESPAN_MIP_MAX_LINES", 0)
    monkeypatch.setattr(certify_module, "TRIP_MAX_LINES", 0)
    res = certify_module.certify_plan(inst, "time", start, exact="mip", deadline=Deadline(20.0))
    assert [name for name, _ in res.stats.solvers] == []
    assert res.stats.bound_source == "combinatorial"
    assert res.bound == pytest.approx(lower_bound(inst, "time"), rel=1e-12)
    assert capacity_bound(inst, "time") * (1 - 1e-12) <= res.bound <= opt * (1 + 1e-9) + 1e-9


@pytest.mark.parametrize("seed", range(4))
def test_large_farm_makespan_flow_bound_stands_where_the_column_generation_does_not_run(seed, monkeypatch):
    """Above MAKESPAN_MIP_MAX_LINES without the column generation: the bound is the makespan flow bound's or the
    combinatorial one, whichever is larger (named so), and never above the optimum."""
    import models.certify as certify_module
    from instances.generate.random_matrix import random_matrix_instance
    from models.flow_bound import makespan_flow_bound

    inst = random_matrix_instance(np.random.default_rng([seed, 33]), 5, 2, break_triangle=bool(seed % 2),
                                  yards=seed % 2, ready=40.0 * (seed % 2))
    opt = solve_brute(inst, "time").value
    start = Result.of(inst, simple_plan(inst), "time", status="feasible", method="simple", runtime_s=0.0)
    monkeypatch.setattr(certify_module, "MAKESPAN_MIP_MAX_LINES", 0)
    res = certify_module.certify_plan(inst, "time", start, exact="mip", deadline=Deadline(20.0),
                                      use_makespan_bound=False)
    flow = makespan_flow_bound(inst, upper=start.value).bound
    simple = lower_bound(inst, "time")
    assert res.bound == pytest.approx(max(flow, simple), rel=1e-9)
    assert res.stats.bound_source == ("flow" if flow > simple else "combinatorial")
    assert res.bound <= opt * (1 + 1e-9) + 1e-9


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("shortcut_free", [True, False])
def test_capacitated_makespan_certify_with_no_stop_needed_runs_the_column_generation(seed, shortcut_free,
                                                                                     monkeypatch):
    """Capacity with no stop needed (the tanks hold every line together): the makespan column generation runs
    first, on the instance without capacity where no detour through a site is shorter than the direct leg
    (its bound holds then), else on the instance as it is (labels with loads); the bound stays below the
    enumerated optimum and the returned plan keeps valid stops. The trip bound, which would follow it, is
    left out here."""
    import models.certify as certify_module
    import models.makespan.bounds as bounds_module
    from instances.generate.random_matrix import tiny_capacity_instance
    from instances.plans.refill import refill_plan
    from instances.validate import validate
    from models.bounds import site_shortcut_free
    from tests.helpers import capacitated_optimum

    inst = [i for s in range(200) if (i := tiny_capacity_instance(s)).n_lines <= 5
            and certify_module._stops_needed(i) == 0 and site_shortcut_free(i) == shortcut_free][seed]
    opt = capacitated_optimum(inst, "time")
    plan = refill_plan(inst, simple_plan(inst.without_capacity()), "time")  # the sweep with its stops
    start = Result.of(inst, plan, "time", status="feasible", method="simple", runtime_s=0.0)
    monkeypatch.setattr(certify_module, "TRIP_MAX_LINES", 0)
    capacitated = []
    real = bounds_module.makespan_bound

    def spy(instance, *args, **kwargs):
        capacitated.append(instance.capacitated)
        return real(instance, *args, **kwargs)

    monkeypatch.setattr(bounds_module, "makespan_bound", spy)
    res = certify_plan(inst, "time", start, exact="mip", deadline=Deadline(30.0))
    assert res.bound <= opt * (1 + 1e-9) + 1e-9 <= res.value * (1 + 1e-9) + 2e-9
    validate(inst, res.solution)
    colgen = res.stats.solver("colgen")
    assert colgen is not None and capacitated == [not shortcut_free]
    validate(inst, colgen.solution)
    assert colgen.bound <= opt * (1 + 1e-9) + 1e-9


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_capacitated_makespan_certify_with_stops_needed_gives_the_trip_bound_the_time(seed, monkeypatch):
    """Where every plan needs a stop, certify leaves the makespan column generation out (the trip bound has the
    time): the bound stays below the enumerated optimum, the plan keeps valid stops, no colgen solver ran, and
    the trip bound got TRIP_MAKESPAN_SHARE of what was left."""
    import models.certify as certify_module
    import models.trips as trips_module
    from instances.generate.random_matrix import tiny_capacity_instance
    from instances.plans.refill import refill_plan
    from instances.validate import validate
    from tests.helpers import capacitated_optimum

    inst = next(i for s in range(10 * seed, 10 * seed + 60)
                if (i := tiny_capacity_instance(s)).n_lines <= 5 and certify_module._stops_needed(i) > 0)
    opt = capacitated_optimum(inst, "time")
    plan = refill_plan(inst, simple_plan(inst.without_capacity()), "time")
    start = Result.of(inst, plan, "time", status="feasible", method="simple", runtime_s=0.0)
    seen = []
    real = trips_module.trip_branch_and_bound

    def spy(instance, objective, deadline=None, **kw):
        seen.append(deadline.time_limit)
        return real(instance, objective, deadline, **kw)

    monkeypatch.setattr(trips_module, "trip_branch_and_bound", spy)
    res = certify_plan(inst, "time", start, exact="mip", deadline=Deadline(30.0))
    assert res.bound <= opt * (1 + 1e-9) + 1e-9 <= res.value * (1 + 1e-9) + 2e-9
    validate(inst, res.solution)
    assert res.stats.solver("colgen") is None
    assert len(seen) == 1 and 0.8 * 30.0 < seen[0] <= certify_module.TRIP_MAKESPAN_SHARE * 30.0


def test_a_relaxed_colgen_plan_without_room_for_its_stops_gives_way_to_the_construction():
    """The column generation without capacity may give a machine a line over its tank: the capacitated result
    then carries the fallback plan (certify's best so far), and the relaxed bound as it is."""
    import dataclasses

    from instances.generate.random_matrix import tiny_capacity_instance
    from instances.plans.refill import refill_plan
    from instances.validate import validate
    from models.certify import _capacitated

    inst = next(i for s in range(60) if (i := tiny_capacity_instance(s)).n_lines >= 3 and i.n_machines >= 2)
    big = int(np.argmax(inst.demand[1:])) + 1
    small = dataclasses.replace(inst.machines[0], capacity=0.5 * float(inst.demand[big]), start_load=0.0)
    inst = inst.with_machines((small, *inst.machines[1:]))
    relaxed_inst = inst.without_capacity()
    routes = [[(p, 0) for p in range(1, inst.n_lines + 1)]] + [[] for _ in range(inst.n_machines - 1)]
    from instances.solution import Solution

    relaxed = Result.of(relaxed_inst, Solution(tuple(tuple(r) for r in routes)), "time", status="optimal",
                        method="colgen", runtime_s=0.0, bound=0.5 * lower_bound(inst, "time"))
    fallback = refill_plan(inst, Solution(((),) + tuple(tuple((p, 0) for p in range(1, inst.n_lines + 1))
                                                        if k == 1 else () for k in range(1, inst.n_machines))),
                           "time")
    got = _capacitated(inst, relaxed, fallback)
    validate(inst, got.solution)
    assert got.solution.routes == fallback.routes  # the big line stays out of the small tank
    assert got.bound == pytest.approx(relaxed.bound) and got.status is Status.FEASIBLE


def test_capacitated_makespan_with_stops_keeps_the_column_generation_above_the_trip_bounds_size(monkeypatch):
    """Stops needed on a farm above TRIP_MAX_LINES (the trip bound does not run): the column generation runs
    (with loads in its labels), and the bound stays below the enumerated optimum."""
    import models.certify as certify_module
    from instances.generate.random_matrix import tiny_capacity_instance
    from instances.plans.refill import refill_plan
    from tests.helpers import capacitated_optimum

    inst = next(i for s in range(60) if (i := tiny_capacity_instance(s)).n_lines <= 5
                and certify_module._stops_needed(i) > 0)
    plan = refill_plan(inst, simple_plan(inst.without_capacity()), "time")
    start = Result.of(inst, plan, "time", status="feasible", method="simple", runtime_s=0.0)
    monkeypatch.setattr(certify_module, "TRIP_MAX_LINES", 0)
    res = certify_plan(inst, "time", start, exact="mip", deadline=Deadline(30.0))
    assert res.stats.solver("colgen") is not None
    assert res.bound <= capacitated_optimum(inst, "time") * (1 + 1e-9) + 1e-9
