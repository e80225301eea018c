"""Distance profiles: machines that turn differently drive different d (issue 27's core).

The instance's checks and accessors, the evaluator against a naive leg-by-leg sum on each
machine's own tensor, the batch evaluator against the scalar one, the plan algorithms on the
machine's d, matrix files (round trip, bad input), re-planning, and that one profile is
exactly today's instance.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.evaluate import batch_evaluate, evaluate
from instances.formats.io import instance_from_matrix_dict, instance_to_matrix_dict, load_instance, save_matrix
from instances.generate.random_matrix import random_matrix_instance, tiny_profile_instance, with_profiles
from instances.instance import Instance
from instances.machines import Machine
from instances.plans.residual import residual_instance, simulate
from instances.plans.segments import optimal_entrances, plan_entrances
from instances.plans.split import optimal_split
from instances.solution import Solution
from tests.helpers import capacitated_optimum, naive_optimum, random_plan

SEEDS = range(40)


def naive_idle(inst: Instance, sol: Solution, k: int) -> float:
    """Machine k's idle metres summed leg by leg on ``profile_distance[p_k]`` (stops included)."""
    d = inst.profile_distance[inst.machine_profile[k]] if inst.has_profiles else inst.distance
    route = sol.routes[k] if k < len(sol.routes) else ()
    start, end = inst.machines[k].start, inst.machines[k].end
    if not route:
        return 0.0 if start == end else float(d[start, end, 0, 0])
    via = dict(sol.stops(k))
    at, side, total = start, 0, 0.0
    for i, (p, e) in enumerate(route):
        if i in via:
            total += d[at, via[i], side, 0]
            at, side = via[i], 0
        total += d[at, p, side, e]
        at, side = p, 1 - e
    return float(total + d[at, end, side, 0])


@pytest.mark.parametrize("seed", SEEDS)
def test_the_evaluator_drives_each_machine_on_its_own_profile(seed: int) -> None:
    inst = tiny_profile_instance(seed)
    rng = np.random.default_rng(seed)
    for _ in range(5):
        sol = random_plan(rng, inst)
        ev = evaluate(inst, sol)
        for k in range(inst.n_machines):
            assert ev.idle[k] == pytest.approx(naive_idle(inst, sol, k), rel=1e-12, abs=1e-9)
        lines = np.array([[p for r in sol.routes for p, _ in r]])
        ent = np.array([[e for r in sol.routes for _, e in r]])
        cuts = np.cumsum([len(r) for r in sol.routes])[:-1][None]
        np.testing.assert_allclose(batch_evaluate(inst, lines, ent, cuts)[0],
                                   [ev.distance_total, ev.makespan, ev.fuel_total], rtol=1e-12)


@pytest.mark.parametrize("seed", range(0, 40, 3))
def test_capacitated_plans_use_the_machines_own_d_for_their_detours(seed: int) -> None:
    inst = tiny_profile_instance(seed, capacity=True)
    from instances.plans.refill import refill_plan

    rng = np.random.default_rng(seed)
    plan = refill_plan(inst, random_plan(rng, inst), "distance")
    ev = evaluate(inst, plan)
    for k in range(inst.n_machines):
        assert ev.idle[k] == pytest.approx(naive_idle(inst, plan, k), rel=1e-12, abs=1e-9)


def test_distance_is_the_minimum_and_every_plan_costs_no_more_on_the_relaxation() -> None:
    for seed in SEEDS:
        inst = tiny_profile_instance(seed)
        assert inst.n_profiles == 2 and inst.has_profiles
        np.testing.assert_array_equal(inst.distance, inst.profile_distance.min(axis=0))
        relaxed = inst.without_profiles()
        assert not relaxed.has_profiles and relaxed.n_profiles == 1
        sol = random_plan(np.random.default_rng(seed), inst)
        a, b = evaluate(inst, sol).values, evaluate(relaxed, sol).values
        assert all(b[o] <= a[o] + 1e-9 for o in a)
        for k in range(inst.n_machines):
            np.testing.assert_array_equal(inst.machine_distance(k), inst.profile_distance[inst.profiles[k]])
            np.testing.assert_array_equal(inst.machine_flat(k), inst.profile_flat(inst.profile_of(k)))
            s, e = inst.start_node[k], inst.end_node[k]
            assert inst.empty_idle[k] == (0.0 if s == e else inst.machine_distance(k)[s, e, 0, 0])


def test_one_profile_is_the_instance_without_profiles_exactly() -> None:
    base = random_matrix_instance(np.random.default_rng(3), 5, 2)
    one = Instance(base.name, base.line_length, None, base.machines,
                   profile_distance=base.distance[None], machine_profile=[0, 0])
    assert one.profile_distance is None and one.machine_profile is None and not one.has_profiles
    np.testing.assert_array_equal(one.distance, base.distance)
    assert instance_to_matrix_dict(one) == instance_to_matrix_dict(base)
    assert instance_to_matrix_dict(base)["format"] == "edvrp-matrix/1"


@pytest.mark.parametrize("seed", range(0, 40, 4))
def test_matrix_files_round_trip_profiles(seed: int, tmp_path) -> None:
    inst = tiny_profile_instance(seed, capacity=bool(seed % 8))
    path = tmp_path / "p.json"
    save_matrix(inst, path)
    d = json.loads(path.read_text())
    assert d["format"] == "edvrp-matrix/2" and "distance" not in d
    back = load_instance(path)
    np.testing.assert_array_equal(back.profile_distance, inst.profile_distance)
    np.testing.assert_array_equal(back.machine_profile, inst.machine_profile)
    sol = random_plan(np.random.default_rng(seed), inst.without_capacity())
    if not inst.capacitated:
        assert evaluate(back, sol).values == evaluate(inst, sol).values


def _profile_dict() -> dict:
    return json.loads(json.dumps(instance_to_matrix_dict(tiny_profile_instance(0))))


@pytest.mark.parametrize(("change", "message"), [
    (lambda d: d.pop("machine_profile"), "missing field 'machine_profile'"),
    (lambda d: d.__setitem__("machine_profile", [0]), "machine_profile: needs 2 entries"),
    (lambda d: d.__setitem__("machine_profile", [0, 2]), "machine_profile[1]: 2 is not a profile (0..1)"),
    (lambda d: d.__setitem__("machine_profile", [0, -1]), "machine_profile[1]: -1 is not a profile"),
    (lambda d: d.__setitem__("distance", d["profile_distance"][0]), "give either distance or profile_distance"),
    (lambda d: d["profile_distance"][1][0][1].__setitem__(0, [-1.0, 2.0]),
     "profile_distance[1][0][1][0][0]: negative distance -1.0"),
    (lambda d: d["profile_distance"][1][0][1].__setitem__(0, [None, 2.0]),
     "profile_distance[1][0][1][0][0]: no passable path"),
    (lambda d: d["profile_distance"][1][0][1].__setitem__(1, [1.0, 2.0]),
     "profile_distance[1][0]: the depot's two entrances must be the same point"),
    (lambda d: d.__setitem__("profile_distance", d["profile_distance"][:1] * 17), "17 profiles, more than 16"),
    (lambda d: d.__setitem__("format", "edvrp-matrix/1"), "needs format 'edvrp-matrix/2'"),
])
def test_bad_profiles_are_one_clear_line(change, message) -> None:
    d = _profile_dict()
    change(d)
    with pytest.raises(EdvrpError) as exc:
        instance_from_matrix_dict(d, "farm.json")
    assert str(exc.value).startswith("farm.json: ") and message in str(exc.value)
    assert "\n" not in str(exc.value)


def test_a_matrix_without_profiles_refuses_a_machine_profile() -> None:
    d = json.loads(json.dumps(instance_to_matrix_dict(random_matrix_instance(np.random.default_rng(1), 3, 2))))
    d["format"] = "edvrp-matrix/2"
    d["machine_profile"] = [0, 1]
    with pytest.raises(EdvrpError, match="machine_profile: needs profile_distance"):
        instance_from_matrix_dict(d, "m.json")


def test_turn_parameters_of_machines_are_checked_and_written_only_when_set() -> None:
    m = Machine("T", 2.0, 5.0, 0.01, 0.005, turning_radius=6.0, reverse=True)
    assert m.turn_key == (6.0, True)
    assert m.to_dict()["turning_radius"] == 6.0 and m.to_dict()["reverse"] is True
    assert Machine.from_dict(m.to_dict()) == m
    assert "turning_radius" not in Machine("P", 2.0, 5.0, 0.01, 0.005).to_dict()
    with pytest.raises(EdvrpError, match="turning_radius = -1 must be"):
        Machine("T", 2.0, 5.0, 0.01, 0.005, turning_radius=-1)
    with pytest.raises(EdvrpError, match="reverse = 'yes' is not true or false"):
        Machine.from_dict({"name": "T", "work_speed": 2, "idle_speed": 5, "work_fuel": 0.01, "idle_fuel": 0.005,
                           "reverse": "yes"})


@pytest.mark.parametrize("objective", ["distance", "time", "fuel"])
def test_the_split_and_entrances_are_exact_on_each_machines_d(objective: str) -> None:
    checked = 0
    for seed in SEEDS:
        inst = tiny_profile_instance(seed)
        if inst.n_lines > 4:
            continue
        best, _ = naive_optimum(inst, objective)  # the batch evaluator over every plan
        assert capacitated_optimum(inst, objective) == pytest.approx(best, rel=1e-9, abs=1e-9)
        # the best split over all giant tours is the optimum
        import itertools

        got = min(evaluate(inst, Solution(tuple(tuple(r) for r in optimal_split(inst, list(t), objective).routes)))
                  .value(objective) for t in itertools.permutations(range(1, inst.n_lines + 1)))
        assert got == pytest.approx(best, rel=1e-9, abs=1e-9)
        checked += 1
    assert checked >= 15


def test_optimal_entrances_and_plan_entrances_use_the_machines_d() -> None:
    for seed in SEEDS:
        inst = tiny_profile_instance(seed)
        sol = random_plan(np.random.default_rng(seed), inst)
        better = plan_entrances(inst, sol)
        for k, route in enumerate(sol.routes):
            steps, idle = optimal_entrances(inst, [p for p, _ in route], k)
            assert evaluate(inst, better).idle[k] == pytest.approx(idle, rel=1e-12, abs=1e-9)
            assert idle <= evaluate(inst, sol).idle[k] + 1e-9


@pytest.mark.parametrize("seed", range(0, 40, 5))
def test_the_residual_keeps_each_machines_profile(seed: int) -> None:
    inst = with_profiles(np.random.default_rng(seed), random_matrix_instance(np.random.default_rng(seed), 6, 3), 3)
    sol = random_plan(np.random.default_rng(seed + 1), inst)
    T = 0.4 * evaluate(inst, sol).makespan
    snap = simulate(inst, sol, T)
    if not snap.pool:
        return
    res = residual_instance(inst, snap)
    r = res.instance
    assert r.n_profiles == 3
    for j, k in enumerate(res.machines):
        assert r.profile_of(j) == inst.profile_of(k)
        orig = np.array([0, *res.lines])
        np.testing.assert_array_equal(r.machine_distance(j)[:len(orig), :len(orig)],
                                      inst.machine_distance(k)[np.ix_(orig, orig)])


def test_a_farm_instance_with_a_fleet_that_turns_differently_is_rebuilt() -> None:
    from instances.generate.generator import generate_instance

    inst = generate_instance(fields=1, machines=2, seed=3, swath_width=12.0)
    turned = inst.with_machines(tuple(m.replace(turning_radius=r) for m, r in zip(inst.machines, (6.0, 9.0))))
    assert turned.n_profiles == 2 and turned.profiles.tolist() == [0, 1]
    assert (turned.machine_distance(1) >= inst.distance - 1e-9).all()
    assert (turned.machine_distance(1) > inst.distance + 1.0).any()  # 9 m turns between 12 m swaths
    back = turned.with_machines(inst.machines)
    assert not back.has_profiles and np.allclose(back.distance, inst.distance)
    with pytest.raises(EdvrpError, match="machine_profile: needed"):
        tiny_profile_instance(0).with_machines(tiny_profile_instance(0).machines)
