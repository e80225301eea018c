"""models.bounds: combinatorial lower bounds are valid (never above the brute-force optimum)."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.generator import generate_instance
from instances.objectives import OBJECTIVES
from instances.random_matrix import random_matrix_instance
from instances.solution import Solution
from models.bounds import _route_bound, lower_bound, route_terms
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
    d, l = inst.distance, inst.line_length[1]
    m = inst.machines[0]
    h = min(d[0, 1, 0, 0], d[0, 1, 0, 1]) + min(d[1, 0, 0, 0], d[1, 0, 1, 0])
    assert lower_bound(inst, "distance") == pytest.approx(h)
    assert _route_bound(inst, "time") == pytest.approx(h / m.idle_speed + l / m.work_speed, rel=1e-8)
    # with one line the direct round-trip term is the exact optimum (entrance kept consistent)
    assert lower_bound(inst, "time") == pytest.approx(solve_brute(inst, "time").values["time"], rel=1e-9)
    assert lower_bound(inst, "fuel") == pytest.approx(
        h / m.idle_speed * m.idle_fuel + l / m.work_speed * m.work_fuel, rel=1e-8)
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
    import numpy as np

    from instances.evaluate import evaluate
    from instances.random_matrix import random_matrix_instance
    from models.brute import solve_brute
    from models.bounds import direct_bound

    rng = np.random.default_rng(seed)
    inst = random_matrix_instance(rng, 5 + seed % 3, 2 + seed % 3, break_triangle=bool(seed % 2))
    for obj in ("distance", "time", "fuel"):
        opt = evaluate(inst, solve_brute(inst, obj)).value(obj)
        b = direct_bound(inst, obj)
        assert 0 < b <= opt * (1 + 1e-12), (obj, b, opt)


def test_direct_bound_by_hand():
    from instances.generator import generate_instance
    from models.bounds import direct_bound

    inst = generate_instance(lines=6, machines=3, seed=2)
    W = inst.line_length.sum()
    assert direct_bound(inst, "time") >= W / inst.work_speed.sum()
    d = inst.distance
    assert direct_bound(inst, "distance") == d[0, 1:, 0, :].min() + d[1:, 0, :, 0].min()
    # lower_bound is the larger of the route bound and these direct terms
    from models.bounds import lower_bound

    for obj in ("distance", "time", "fuel"):
        assert lower_bound(inst, obj) >= direct_bound(inst, obj)


def test_the_round_trip_term_allows_reaching_a_line_by_working_others() -> None:
    # regression: on these tiny farms serving a neighbouring line first (working across the field)
    # beats the direct round trip of a line; the bound used to exceed the optimum (204.1 > 200.7)
    from models.bounds import direct_bound, idle_round_trips

    for lines, machines, seed in ((2, 4, 2316), (3, 3, 6778)):
        inst = generate_instance(lines=lines, machines=machines, seed=seed)
        opt = solve_brute(inst, "time").values["time"]
        assert direct_bound(inst, "time") <= opt * (1 + 1e-9)
        assert lower_bound(inst, "time") <= opt * (1 + 1e-9)
        d = inst.distance
        direct = np.minimum(d[0, 1:, 0, 0] + d[1:, 0, 1, 0], d[0, 1:, 0, 1] + d[1:, 0, 0, 0])
        assert (idle_round_trips(inst)[1:] <= direct + 1e-9).all()


def test_time_bound_valid_on_many_tiny_farms() -> None:
    for seed in range(60):
        rng = np.random.default_rng([seed, 5])
        inst = generate_instance(lines=int(rng.integers(1, 6)), machines=int(rng.integers(1, 5)),
                                 seed=int(rng.integers(10_000)))
        opt = solve_brute(inst, "time").values["time"]
        assert lower_bound(inst, "time") <= opt * (1 + 1e-9) + 1e-9, (seed, inst.name)
