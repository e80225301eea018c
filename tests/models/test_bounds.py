"""models.bounds: combinatorial lower bounds are valid (never above the brute-force optimum), the round trips."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.objectives import OBJECTIVES
from instances.solution import Solution
from models.bounds import direct_bound, lower_bound, round_trips, route_terms
from models.brute import solve_brute


def _cases():
    rng = np.random.default_rng(11)
    for i in range(12):
        L, M = int(rng.integers(1, 7)), int(rng.integers(1, 4))
        yield random_matrix_instance(rng, L, M, break_triangle=bool(i % 2))
    for s in range(3):
        yield generate_instance(lines=int(5 + s), machines=3, seed=s)


CASES = list(_cases())


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_bound_never_exceeds_the_optimum(objective):
    for inst in CASES:
        opt = solve_brute(inst, objective).values[objective]
        lb = lower_bound(inst, objective)
        assert 0.0 <= lb <= opt * (1 + 1e-9) + 1e-9, (inst.name, inst.n_lines, inst.n_machines)


def test_one_line_one_machine_by_hand():
    # one route 0 -> line 1 -> 0: no transitions, h = nearest way in + nearest way home
    rng = np.random.default_rng(5)
    inst = random_matrix_instance(rng, 1, 1)
    d, length = inst.distance, inst.line_length[1]
    m = inst.machines[0]
    h = min(d[0, 1, 0, 0], d[0, 1, 0, 1]) + min(d[1, 0, 0, 0], d[1, 0, 1, 0])
    assert lower_bound(inst, "distance") == pytest.approx(h)
    # the per-route bound of one machine serving the line (lower_bound is at least it)
    assert lower_bound(inst, "time") >= (h / m.idle_speed + length / m.work_speed) * (1 - 1e-8)
    assert lower_bound(inst, "fuel") == pytest.approx(
        h / m.idle_speed * m.idle_fuel + length / m.work_speed * m.work_fuel, rel=1e-8)
    for obj in OBJECTIVES:
        assert lower_bound(inst, obj) <= solve_brute(inst, obj).values[obj] * (1 + 1e-9)


def test_time_bound_at_least_work_capacity():
    # with non-negative route terms the LP is at least total work / total work speed
    inst = generate_instance(fields=1, machines=5, seed=1_500_000)
    h, g = route_terms(inst)
    assert h >= 0 and (g >= 0).all()
    cap = inst.line_length[1:].sum() / inst.work_speed.sum()
    lb = lower_bound(inst, "time")
    assert lb >= cap * (1 - 1e-9)
    # and still below a real plan's makespan (all lines on the fastest worker, in order)
    k = int(np.argmax(inst.work_speed))
    routes = [() for _ in range(inst.n_machines)]
    routes[k] = tuple((i, 0) for i in range(1, inst.n_lines + 1))
    assert lb <= evaluate(inst, Solution(tuple(routes))).value("time")


def test_route_terms_by_hand():
    rng = np.random.default_rng(2)
    inst = random_matrix_instance(rng, 3, 2)
    d = inst.distance
    h, g = route_terms(inst)
    for i in range(1, 4):
        want = min(d[j, i, x, f] for j in range(1, 4) if j != i for x in (0, 1) for f in (0, 1))
        assert g[i - 1] == pytest.approx(want)
    o = [min(d[0, i, 0, e] for e in (0, 1)) for i in range(1, 4)]
    iota = min(d[i, 0, x, 0] for i in range(1, 4) for x in (0, 1))
    assert h == pytest.approx(min(o[i] - g[i] for i in range(3)) + iota)


@pytest.mark.parametrize("seed", range(6))
def test_direct_bound_is_below_the_optimum(seed):
    rng = np.random.default_rng(seed)
    inst = random_matrix_instance(rng, 5 + seed % 3, 2 + seed % 3, break_triangle=bool(seed % 2))
    for obj in ("distance", "time", "fuel"):
        opt = evaluate(inst, solve_brute(inst, obj).solution).value(obj)
        b = direct_bound(inst, obj)
        assert 0 < b <= opt * (1 + 1e-12), (obj, b, opt)


def test_direct_bound_by_hand():
    inst = generate_instance(lines=6, machines=3, seed=2)
    W = inst.line_length.sum()
    assert direct_bound(inst, "time") >= W / inst.work_speed.sum()
    d = inst.distance
    assert direct_bound(inst, "distance") == d[0, 1:, 0, :].min() + d[1:, 0, :, 0].min()
    # lower_bound is the larger of the route bound and these direct terms
    for obj in ("distance", "time", "fuel"):
        assert lower_bound(inst, obj) >= direct_bound(inst, obj)


@pytest.mark.parametrize("seed", range(8))
def test_round_trips_are_valid_for_every_machine_of_an_optimal_plan(seed):
    """Every machine that serves line i idles at least rho_i (also without the triangle inequality)."""
    rng = np.random.default_rng([seed, 77])
    inst = random_matrix_instance(rng, 4 + seed % 3, 2 + seed % 2, break_triangle=bool(seed % 2))
    rt = round_trips(inst)
    assert rt.shape == (inst.n_lines + 1,) and rt[0] == 0.0 and (rt[1:] > 0).all()
    for obj in OBJECTIVES:
        res = solve_brute(inst, obj)
        ev = evaluate(inst, res.solution)
        for k, r in enumerate(res.routes):
            for p, _ in r:
                assert ev.idle[k] >= rt[p] * (1 - 1e-12), (obj, k, p)


def test_round_trip_of_a_lone_line_is_the_exact_optimum():
    # one line: the only route enters at e and leaves at 1 - e, so rho_1 is the exact idle optimum
    # and the direct time term max_i min_k rho_i / b_k + l_i / a_k the exact makespan
    inst = random_matrix_instance(np.random.default_rng(5), 1, 1)
    d = inst.distance
    assert round_trips(inst)[1] == pytest.approx(min(d[0, 1, 0, e] + d[1, 0, 1 - e, 0] for e in (0, 1)))
    assert lower_bound(inst, "time") == pytest.approx(solve_brute(inst, "time").values["time"], rel=1e-9)


def _yard_cases():
    rng = np.random.default_rng(23)
    for i in range(24):
        L, M = int(rng.integers(1, 7)), int(rng.integers(1, 4))
        yield random_matrix_instance(rng, L, M, break_triangle=bool(i % 2), yards=int(rng.integers(1, 4)),
                                     ready=float(rng.choice([0.0, 50.0, 400.0])))


YARD_CASES = list(_yard_cases())


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_bound_with_yards_and_ready_times_never_exceeds_the_optimum(objective):
    """Machines at yards with ready times: every bound, and the per-machine round trips, stay valid."""
    from models.bounds import machine_round_trips

    tight = 0
    for inst in YARD_CASES:
        opt = solve_brute(inst, objective).values[objective]
        lb = lower_bound(inst, objective)
        assert 0.0 <= lb <= opt * (1 + 1e-9) + 1e-9, (inst.n_lines, inst.n_machines, [m.start for m in inst.machines])
        tight += lb >= 0.5 * opt
        if objective == "time":
            tau = machine_round_trips(inst)
            assert (inst.ready_s + tau[:, 0] / inst.idle_speed).max() <= opt * (1 + 1e-9)
    assert tight >= len(YARD_CASES) // 3  # not trivially 0


def test_round_trips_from_a_start_to_an_end_are_at_most_any_route_through_the_line():
    from instances.evaluate import route_idle

    rng = np.random.default_rng(4)
    inst = random_matrix_instance(rng, 5, 2, yards=2)
    s0, e0 = int(inst.start_flat[0]), int(inst.end_flat[0])
    rt = round_trips(inst, s0, e0)
    for _ in range(200):
        lines = [int(p) for p in rng.permutation(np.arange(1, 6))[: int(rng.integers(1, 6))]]
        route = [(p, int(rng.integers(2))) for p in lines]
        s = route_idle(inst, route, 0)
        assert all(rt[p] <= s + 1e-9 for p in lines)


def test_the_round_trip_term_allows_reaching_a_line_by_working_others() -> None:
    # regression (branch colgen): on these tiny farms serving a neighbouring line first (working across
    # the field) beats the direct round trip of a line; a bound on direct legs exceeded the optimum
    for lines, machines, seed in ((2, 4, 2316), (3, 3, 6778)):
        inst = generate_instance(lines=lines, machines=machines, seed=seed)
        opt = solve_brute(inst, "time").values["time"]
        assert direct_bound(inst, "time") <= opt * (1 + 1e-9)
        assert lower_bound(inst, "time") <= opt * (1 + 1e-9)


def test_lower_bound_is_computed_once_per_instance_and_objective(monkeypatch):
    # certify, the makespan bound and the MIP each ask for it (0.28 s each on a 52-line, 7-machine farm)
    from models import bounds

    calls = []
    route_bound = bounds._route_bound
    monkeypatch.setattr(bounds, "_route_bound", lambda inst, obj: calls.append(obj) or route_bound(inst, obj))
    a, b = generate_instance(lines=8, machines=3, seed=1), generate_instance(lines=8, machines=3, seed=2)
    first = [lower_bound(a, "time"), lower_bound(a, "time"), lower_bound(b, "time"), lower_bound(a, "fuel")]
    assert calls == ["time", "time", "fuel"]  # a's makespan bound once, then b's, then a's fuel bound
    assert first[0] == first[1] == max(route_bound(a, "time"), bounds.direct_bound(a, "time"))
    assert first[2] == max(route_bound(b, "time"), bounds.direct_bound(b, "time"))


@pytest.mark.parametrize("objective", ["time", "fuel"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_past_the_subset_work_the_one_set_bound_stays_valid(monkeypatch, objective, seed):
    """Large farms (here: MAX_SUBSET_WORK lowered): one set of every machine instead of 2^M - 1 subsets,
    never above brute force and never above the enumerated bound."""
    import models.bounds as bounds_module

    inst = random_matrix_instance(np.random.default_rng(seed), 5, 3, break_triangle=seed % 2 == 1, yards=1,
                                  ready=30.0)
    full = bounds_module.lower_bound(inst, objective)
    monkeypatch.setattr(bounds_module, "MAX_SUBSET_WORK", 0)
    one = bounds_module.lower_bound(inst, objective)
    assert one <= full * (1 + 1e-12) + 1e-12
    assert one <= solve_brute(inst, objective).value * (1 + 1e-9) + 1e-9
