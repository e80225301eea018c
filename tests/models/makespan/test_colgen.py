"""models.makespan.colgen: the set-partitioning LP bound is valid (never above brute force) and tight on tiny farms."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.machines import random_machines
from instances.plans.construct import start_plan as construct_plan
from instances.solution import Solution
from instances.stopping import Deadline
from instances.validate import validate
from models.bounds import lower_bound
from models.brute import solve_brute
from models.makespan.colgen import ColgenParams, ColgenPolicy, MakespanLP, lp_bound, plan_from_columns, route_times
from models.makespan.pricing import PricingParams
from tests.models.makespan.test_pricing import asymmetric_instance


def start_plan(inst):
    routes = [tuple(r) for r in construct_plan(inst, "time")]
    return routes, evaluate(inst, Solution(tuple(routes))).makespan


def instances(n: int, seed: int):
    rng = np.random.default_rng(seed)
    for i in range(n):
        L, M = int(rng.integers(1, 8)), int(rng.integers(1, 5))
        kind = i % 5
        if kind == 4:  # machines at yards with ready times (every other one non-metric)
            yield random_matrix_instance(rng, L, M, break_triangle=bool(i % 2), machines=random_machines(rng, M),
                                         yards=int(rng.integers(1, 4)), ready=float(rng.choice([0.0, 50.0, 400.0])))
        elif kind == 0:
            yield random_matrix_instance(rng, L, M, machines=random_machines(rng, M))
        elif kind == 1:
            yield random_matrix_instance(rng, L, M, break_triangle=True, machines=random_machines(rng, M))
        elif kind == 2:
            yield asymmetric_instance(rng, L, M)
        else:
            yield generate_instance(lines=max(L, 2), machines=M, seed=int(rng.integers(10_000)))


def check_valid(inst, limit: float = 5.0, params: ColgenParams | None = None) -> tuple[float, float]:
    opt = solve_brute(inst, "time").values["time"]
    routes, value = start_plan(inst)
    res, lp = lp_bound(inst, lower_bound(inst, "time"), value, routes, Deadline(limit), params or ColgenParams())
    assert res.bound <= opt * (1 + 1e-9) + 1e-9, (inst.name, inst.n_lines, inst.n_machines, res.bound, opt)
    assert res.lp_feasible_at >= res.bound * (1 - 1e-12)
    return res.bound, opt


@pytest.mark.slow  # 10-23 s: the default run stays under 10 minutes (make test-all runs it)
def test_lp_bound_never_exceeds_the_optimum() -> None:
    tight = 0
    cases = list(instances(40, 99))
    for inst in cases:
        bound, opt = check_valid(inst)
        tight += bound >= opt * (1 - 1e-3)
    # the LP is (nearly) tight on most tiny instances: a regression guard, not a claim
    assert tight >= 0.8 * len(cases)


@pytest.mark.parametrize("buckets", [5, pytest.param(3000, marks=pytest.mark.slow)])  # 3000 buckets: 9 s
def test_the_q_route_relaxation_alone_gives_a_valid_bound(buckets: int) -> None:
    # a label cap of 1 makes every ng labelling overflow: every proof then rests on the bucketed relaxation
    # (coarse buckets: a looser relaxation, still valid); without it the bound stays at the lower end
    params = ColgenParams(pricing=PricingParams(label_cap=1, qroute_buckets=buckets))
    rose = rose_off = 0
    for inst in instances(30, 7):
        opt = solve_brute(inst, "time").values["time"]
        routes, value = start_plan(inst)
        lo = lower_bound(inst, "time")
        res, _ = lp_bound(inst, lo, value, routes, Deadline(5.0), params)
        assert res.bound <= opt * (1 + 1e-9) + 1e-9, (inst.name, res.bound, opt)
        rose += res.bound > lo * (1 + 1e-6)
        off, _ = lp_bound(inst, lo, value, routes, Deadline(5.0), replace(params, qroute=False))
        assert off.bound <= opt * (1 + 1e-9) + 1e-9
        rose_off += off.bound > lo * (1 + 1e-6)
    assert rose >= 10 and rose > rose_off


@pytest.mark.slow
def test_lp_bound_never_exceeds_the_optimum_many() -> None:
    for inst in instances(300, 100):
        check_valid(inst)


def test_proves_the_optimum_of_tiny_farms() -> None:
    for lines, seed in ((5, 0), (6, 1), (7, 2), (8, 3)):
        inst = generate_instance(lines=lines, machines=3, seed=seed)
        opt = solve_brute(inst, "time")
        t_opt = opt.values["time"]
        lp = MakespanLP(inst)
        lp.add_routes(list(opt.routes))
        res = lp.bisect(lower_bound(inst, "time"), t_opt, Deadline(20))
        assert res.bound <= t_opt * (1 + 1e-12)
        assert res.bound >= t_opt * (1 - 1e-6), (lines, seed, res.bound, t_opt)


def test_columns_are_real_routes_with_the_evaluators_times() -> None:
    inst = generate_instance(lines=7, machines=3, seed=5)
    routes, value = start_plan(inst)
    res, lp = lp_bound(inst, lower_bound(inst, "time"), value, routes, Deadline(10))
    assert lp.pool.routes
    for r, t in zip(lp.pool.routes, lp.pool.times):
        for k in range(inst.n_machines):
            plan = [()] * inst.n_machines
            plan[k] = r
            if lp.pool.elementary(lp.pool.index[r]):
                ev = evaluate(inst, Solution(tuple(plan)), check=False)
                assert ev.time[k] == pytest.approx(t[k], rel=1e-12)


def test_plan_from_columns_is_a_valid_plan_no_worse_than_the_start() -> None:
    for seed in range(4):
        inst = generate_instance(lines=8, machines=3, seed=seed)
        routes, value = start_plan(inst)
        res, lp = lp_bound(inst, lower_bound(inst, "time"), value, routes, Deadline(10))
        col = plan_from_columns(inst, lp.pool, value, Deadline(10), lb=res.bound)
        assert col is not None
        sol = Solution(col.routes)
        validate(inst, sol)
        v = evaluate(inst, sol).makespan
        assert v == pytest.approx(col.value, rel=1e-12)
        assert res.bound * (1 - 1e-9) <= v <= value * (1 + 1e-9)
        opt = solve_brute(inst, "time").values["time"]
        assert v >= opt * (1 - 1e-9)


def test_route_times_match_the_evaluator() -> None:
    rng = np.random.default_rng(3)
    inst = random_matrix_instance(rng, 6, 3, break_triangle=True)
    r = ((2, 1), (5, 0), (1, 1))
    t = route_times(inst, r)
    for k in range(3):
        plan = [()] * 3
        plan[k] = r
        assert evaluate(inst, Solution(tuple(plan)), check=False).time[k] == pytest.approx(t[k], rel=1e-12)
    assert route_times(inst, ()).tolist() == [0.0, 0.0, 0.0]


def test_route_times_match_the_evaluator_with_yards_and_ready_times() -> None:
    rng = np.random.default_rng(5)
    for _ in range(20):
        inst = random_matrix_instance(rng, 5, 3, break_triangle=True, machines=random_machines(rng, 3), yards=2,
                                      ready=120.0)
        assert not inst.paper_case
        for r in (((2, 1), (5, 0), (1, 1)), ((4, 0),), ()):
            t = route_times(inst, r)
            for k in range(3):
                plan = [()] * 3
                plan[k] = r
                assert evaluate(inst, Solution(tuple(plan)), check=False).time[k] == pytest.approx(t[k], rel=1e-12)


def test_an_expired_deadline_returns_the_lower_end() -> None:
    inst = generate_instance(lines=6, machines=2, seed=1)
    routes, value = start_plan(inst)
    lo = lower_bound(inst, "time")
    res, _ = lp_bound(inst, lo, value, routes, Deadline(0.0))
    assert res.bound == lo and res.lp_feasible_at == value and not res.converged
    assert math.isfinite(res.bound)


def test_without_the_optimality_trial_the_bisection_still_brackets() -> None:
    inst = generate_instance(lines=8, machines=3, seed=2)
    opt = solve_brute(inst, "time").values["time"]
    routes, value = start_plan(inst)
    res, _ = lp_bound(inst, lower_bound(inst, "time"), value, routes, Deadline(20),
                      ColgenParams(try_optimal=False, rel_tol=1e-3))
    assert res.bound <= opt * (1 + 1e-9)
    assert res.converged and res.lp_feasible_at - res.bound <= 1e-3 * res.lp_feasible_at * (1 + 1e-9)


@pytest.mark.parametrize("trigger", ["stall", pytest.param("tail", marks=pytest.mark.slow)])  # tail: 10 s
def test_an_early_final_attempt_keeps_the_bound_valid(caplog, trigger: str) -> None:
    # the final attempt comes early when the master stalls (a label cap of 1, no relaxation: no columns) or
    # theta tails off (here: any two iterations count), never by the clock (final_share 0)
    import logging

    if trigger == "tail":
        params = ColgenParams(policy=ColgenPolicy(final_share=0.0, tail_gain=1.0, tail_iters=1))
    else:
        params = ColgenParams(pricing=PricingParams(label_cap=1), qroute=False, policy=ColgenPolicy(final_share=0.0))
    caplog.set_level(logging.DEBUG, logger="models.makespan.colgen")
    msgs: list[str] = []
    lowered = 0  # bisections that went on below a T left unknown (time was left after an early final attempt)
    for inst in instances(25, 12):
        opt = solve_brute(inst, "time").values["time"]
        routes, value = start_plan(inst)
        caplog.clear()
        res, _ = lp_bound(inst, lower_bound(inst, "time"), value, routes, Deadline(30.0), params)
        assert res.bound <= opt * (1 + 1e-9) + 1e-9, (inst.name, res.bound, opt)
        got = [r.getMessage() for r in caplog.records]
        points = [(float(m.split("T=")[1].split(":")[0]), m.split(": ")[1].split(" ")[0])
                  for m in got if m.startswith("colgen T=")]
        lowered += any(s == "unknown" and t2 < t for (t, s), (t2, _) in zip(points, points[1:]))
        msgs += got
    assert any("final proof attempt (stalled" in m for m in msgs)
    assert not any("final proof attempt (time" in m for m in msgs)
    assert lowered > 0


@pytest.mark.parametrize("label_cap", [1, pytest.param(3_000_000, marks=pytest.mark.slow)])  # uncapped: 9 s
def test_the_final_attempt_and_the_stall_round_keep_the_bound_valid(monkeypatch, label_cap: int) -> None:
    # every proof attempt is the final one (all the time left, labelling first, completion table on); with a
    # label cap of 1 and no relaxation the proofs fail, the master stalls and the thorough heuristic round runs
    from models.makespan.pricing import Pricer

    # lower_share 1: no lower T after a failed final attempt, the stall round instead
    policy = ColgenPolicy(final_share=1.0, lower_share=1.0)
    calls: list[dict] = []
    price = Pricer.price

    def spy(self, *args, **kwargs):
        calls.append(kwargs)
        return price(self, *args, **kwargs)

    monkeypatch.setattr(Pricer, "price", spy)
    params = ColgenParams(pricing=PricingParams(label_cap=label_cap), qroute=label_cap > 1, policy=policy)
    for inst in instances(25, 11):
        opt = solve_brute(inst, "time").values["time"]
        routes, value = start_plan(inst)
        res, _ = lp_bound(inst, lower_bound(inst, "time"), value, routes, Deadline(30.0), params)
        assert res.bound <= opt * (1 + 1e-9) + 1e-9, (inst.name, res.bound, opt)
    assert any(c.get("completion") for c in calls)  # the final attempt's labelling
    if label_cap == 1:
        assert any(c.get("label_cap") for c in calls)  # the stall round


@pytest.mark.slow  # 10-23 s: the default run stays under 10 minutes (make test-all runs it)
def test_a_final_attempt_whose_exact_pricing_finds_columns_goes_on_at_the_same_T(caplog) -> None:
    # every attempt is the final one; when each machine was priced exactly and columns came back, the master
    # was short of columns (not the pricing of power): the column generation goes on at that T, bound valid
    import logging

    params = ColgenParams(policy=ColgenPolicy(final_share=1.0))
    caplog.set_level(logging.DEBUG, logger="models.makespan.colgen")
    went_on = 0
    for inst in instances(25, 13):
        caplog.clear()
        check_valid(inst, 30.0, params)
        went_on += any("the column generation goes on" in r.getMessage() for r in caplog.records)
    assert went_on > 0


def test_a_labelling_that_ran_out_is_tightened_by_the_relaxation(monkeypatch) -> None:
    # every exact labelling reports a re-pricing that ran out (its bound stands, coarser): the proof attempt
    # then also runs the relaxation and keeps the smaller of the two bounds; the bound stays valid
    from models.makespan.pricing import EXACT, Pricer, PricingOutcome

    price, tightened = Pricer.price, PricingOutcome.tightened
    runs = {"ran_out": 0, "tightened": 0}

    def ran_out(self, k, pi, threshold, T, level=EXACT, *args, **kwargs):
        out = price(self, k, pi, threshold, T, level, *args, **kwargs)
        if level == EXACT and out.exact:
            runs["ran_out"] += 1
            return replace(out, ran_out=True)
        return out

    def counted(self, other):
        runs["tightened"] += 1
        return tightened(self, other)

    monkeypatch.setattr(Pricer, "price", ran_out)
    monkeypatch.setattr(PricingOutcome, "tightened", counted)
    for inst in instances(25, 14):
        check_valid(inst, 30.0)
    assert runs["ran_out"] > 0 and runs["tightened"] > 0


@pytest.mark.parametrize("field, value", [
    ("proof_tol", 0.0), ("smoothing", 1.0), ("smoothing", -0.1), ("proof_every", 0), ("proof_every", 1.5),
    ("proof_margin", -1e-3), ("heuristic_share", 0.0), ("exact_share", 1.5), ("final_share", 1.1),
    ("lower_share", -0.1), ("deep_cap", 0), ("partial", True), ("grid", 1), ("grid_width_min", 0.0),
    ("grid_width_max", 1.0), ("tail_gain", 2.0), ("tail_iters", 0), ("label_close", math.nan),
    ("slack_cost", 1.0), ("slack_cost", math.inf), ("final_share", "0.3"), ("up_rounds", -1), ("up_rounds", 1.0),
    ("up_share", 0.0), ("up_share", 1.5), ("up_margin", -1e-3),
])
def test_a_bad_policy_value_is_an_error_naming_its_field(field: str, value) -> None:
    with pytest.raises(EdvrpError, match=f"^{field}: "):
        ColgenPolicy(**{field: value})


def test_the_policy_is_frozen_and_checked_as_a_whole() -> None:
    policy = ColgenPolicy(final_share=1, proof_every=3)
    assert policy.final_share == 1.0 and isinstance(policy.final_share, float)
    with pytest.raises(AttributeError):
        policy.final_share = 0.5  # type: ignore[misc]
    with pytest.raises(EdvrpError, match="^grid_width_min: "):
        ColgenPolicy(grid_width_min=0.1, grid_width_max=0.05)
    assert ColgenParams().policy == ColgenPolicy()


@pytest.mark.parametrize("changes, field", [
    ({"policy": None}, "policy"), ({"pricing": {}}, "pricing"), ({"rel_tol": -1e-4}, "rel_tol"),
    ({"opt_tol": 1.0}, "opt_tol"), ({"trial_share": 0.0}, "trial_share"), ({"window": 0.0}, "window"),
    ({"qroute": 1}, "qroute"), ({"try_optimal": "yes"}, "try_optimal"), ({"seed": 1.0}, "seed"),
])
def test_bad_colgen_params_are_an_error_naming_the_field(changes: dict, field: str) -> None:
    with pytest.raises(EdvrpError, match=f"^{field}: "):
        ColgenParams(**changes)


# -- distance profiles: each machine prices and is costed on its own d --------------------------------
def test_route_times_are_each_machines_own_with_profiles() -> None:
    from instances.generate.random_matrix import tiny_profile_instance

    for seed in range(20):
        inst = tiny_profile_instance(seed)
        r = tuple((p, (p + seed) % 2) for p in range(1, inst.n_lines + 1))
        t = route_times(inst, r)
        for k in range(inst.n_machines):
            plan = [()] * inst.n_machines
            plan[k] = r
            assert evaluate(inst, Solution(tuple(plan)), check=False).time[k] == pytest.approx(t[k], rel=1e-12)


@pytest.mark.parametrize(("seeds", "least"), [(range(8), 1), pytest.param(range(24), 3, marks=pytest.mark.slow)])
def test_the_makespan_bound_with_profiles_is_valid_and_no_weaker_than_the_relaxations(seeds, least) -> None:
    from instances.generate.random_matrix import tiny_profile_instance

    above = 0
    for seed in seeds:
        inst = tiny_profile_instance(seed)
        opt = solve_brute(inst, "time").values["time"]
        routes, value = start_plan(inst)
        lo = lower_bound(inst, "time")
        res, _ = lp_bound(inst, lo, value, routes, Deadline(60.0), ColgenParams())
        assert res.bound <= opt * (1 + 1e-9) + 1e-9, (seed, res.bound, opt)
        relaxed = inst.without_profiles()
        rel, _ = lp_bound(relaxed, lower_bound(relaxed, "time"), value, routes, Deadline(60.0), ColgenParams())
        assert res.bound >= rel.bound * (1 - 1e-6) - 1e-9
        above += res.bound > rel.bound * (1 + 1e-6)
    assert above >= least  # the profiles' own d lifts the bound where they differ


@pytest.mark.slow  # 10-23 s: the default run stays under 10 minutes (make test-all runs it)
# -- the readings above a proven T (issue 28 item 4) ------------------
def test_a_proof_read_above_its_T_stays_valid_and_lifts_the_bound(caplog) -> None:
    # the bisection's first T is well below the start (window 0.2), so a proof there has room above it: the
    # same duals are read up to the plan's makespan; the bound never exceeds brute force, and readings above
    # T prove more than the T tried on some instances
    import logging

    caplog.set_level(logging.DEBUG, logger="models.makespan.colgen")
    params = ColgenParams(try_optimal=False, window=0.2)
    lifted = 0
    for inst in instances(30, 21):
        caplog.clear()
        bound, opt = check_valid(inst, 10.0, params)
        for m in (r.getMessage() for r in caplog.records):
            if ": read above it up to " in m:
                T = float(m.split("T=")[1].split(":")[0])
                proven = float(m.split("proven ")[1].split(" ")[0])
                assert T * (1 - 1e-9) <= proven <= opt * (1 + 1e-8) + 1e-8
                lifted += proven > T * (1 + 1e-9)
    assert lifted > 0


def test_without_readings_above_T_the_bound_is_still_valid() -> None:
    params = ColgenParams(try_optimal=False, window=0.2, policy=ColgenPolicy(up_rounds=0))
    for inst in instances(15, 22):
        check_valid(inst, 10.0, params)
