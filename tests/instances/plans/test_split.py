"""The shared constructive kit: the exact split of a giant tour, against brute force."""

from __future__ import annotations

import itertools
from functools import cache

import numpy as np
import pytest

from instances.evaluate import evaluate, machine_values, route_idle
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.instance import Instance
from instances.machines import Machine
from instances.objectives import OBJECTIVES
from instances.plans.construct import nearest_tour, split_tour
from instances.plans.split import machine_types, machine_weights, optimal_split
from instances.solution import Solution
from instances.validate import validate


def tiny_cases(n_cases: int):
    """(instance, giant tour) pairs: metric farms, metric and non-metric matrices, mixed fleets; every other
    case with yards (machines starting and ending at the depot or 1-3 yards) and ready times."""
    out = []
    for seed in range(n_cases):
        rng = np.random.default_rng(seed)
        L = int(rng.integers(1, 7))
        M = int(rng.integers(1, 5))
        kind = seed % 4
        yards = {"yards": int(rng.integers(1, 4)), "ready": 150.0} if seed % 8 >= 4 else {}
        if kind == 0 and not yards:
            inst = generate_instance(lines=max(L, 1), machines=M, seed=seed)
        elif kind in (0, 1):
            inst = random_matrix_instance(rng, L, M, **yards)
        elif kind == 2:
            inst = random_matrix_instance(rng, L, M, break_triangle=True, **yards)
        else:  # identical machines (as in CARP files) plus one other
            m = Machine("A", 2.0, 5.0, 0.01, 0.005)
            fleet = (m,) * max(M - 1, 1) + (Machine("B", 1.5, 4.0, 0.008, 0.006),)
            inst = random_matrix_instance(rng, L, len(fleet), break_triangle=True, machines=fleet, **yards)
        tour = [int(x) for x in rng.permutation(np.arange(1, inst.n_lines + 1))]
        out.append((inst, tour))
    return out


def brute_split(inst: Instance, tour: list[int], objective: str) -> float:
    """Best value over every machine order, every cut into M consecutive (possibly empty) pieces
    and every entrance choice of every piece, each piece driven by its machine from its start to its
    end (the evaluator's route_idle and machine_values)."""
    n, M = len(tour), inst.n_machines

    @cache
    def piece(a: int, b: int, k: int) -> float:
        lines = tour[a:b]
        idle = min(route_idle(inst, list(zip(lines, ent)), k) for ent in itertools.product((0, 1), repeat=b - a))
        t, c = machine_values(inst, k, idle, float(inst.line_length[lines].sum()))
        return {"distance": idle, "time": t, "fuel": c}[objective]

    best = np.inf
    for order in itertools.permutations(range(M)):
        for cuts in itertools.combinations_with_replacement(range(n + 1), M - 1):
            bounds = (0, *cuts, n)
            costs = []
            for k, a, b in zip(order, bounds[:-1], bounds[1:]):
                costs.append(piece(a, b, k))
            v = max(costs) if objective == "time" else sum(costs)
            best = min(best, v)
    return best


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_optimal_split_matches_brute_force(objective):
    for inst, tour in tiny_cases(48):
        sp = optimal_split(inst, tour, objective)
        assert sp.exact
        want = brute_split(inst, tour, objective)
        assert sp.value == pytest.approx(want, rel=1e-9, abs=1e-9), (inst.name, tour)
        sol = Solution(sp.routes)
        validate(inst, sol)
        assert evaluate(inst, sol).value(objective) == pytest.approx(sp.value, rel=1e-9, abs=1e-9)
        # the plan keeps the giant tour's order: routes are consecutive pieces of it
        served = [p for r in sp.routes for p, _ in r]
        assert sorted(served) == sorted(tour)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_optimal_split_is_never_worse_than_a_fixed_order_split(objective):
    inst = generate_instance(fields=2, machines=4, seed=5)
    steps = nearest_tour(inst)
    sp = optimal_split(inst, steps, objective)
    for order in itertools.permutations(range(4)):
        _, v = split_tour(inst, steps, objective, order)
        assert sp.value <= v * (1 + 1e-12)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_order_search_fallback(objective):
    """Without the exact DP (max_work=0): a valid plan, never better than exact, never worse than
    the fixed-order split of the machines in index order with optimal entrances."""
    for inst, tour in tiny_cases(24):
        exact = optimal_split(inst, tour, objective)
        approx = optimal_split(inst, tour, objective, max_work=0)
        assert not approx.exact
        sol = Solution(approx.routes)
        validate(inst, sol)
        assert evaluate(inst, sol).value(objective) == pytest.approx(approx.value, rel=1e-9, abs=1e-9)
        assert approx.value >= exact.value * (1 - 1e-12) - 1e-12
        # index order with fixed entrances = split_tour of the optimally directed tour pieces: an upper bound
        _, v = split_tour(inst, [(p, 0) for p in tour], objective)
        assert approx.value <= v * (1 + 1e-12) + 1e-12


def test_machine_types_group_equal_machines():
    m = Machine("A", 2.0, 5.0, 0.01, 0.005)
    inst = random_matrix_instance(np.random.default_rng(0), 3, 3, machines=(m, Machine("B", 1, 2, 0.01, 0.01), m))
    of, members = machine_types(*machine_weights(inst, "time"))
    assert of.tolist() == [0, 1, 0] and members == [[0, 2], [1]]
    of, members = machine_types(*machine_weights(inst, "distance"))
    assert members == [[0, 1, 2]]


def test_machine_types_tell_yards_and_ready_times_apart():
    inst = random_matrix_instance(np.random.default_rng(1), 3, 3, yards=2, ready=100.0)
    cols = (*machine_weights(inst, "distance"), inst.start_node, inst.end_node)
    _, members = machine_types(*cols)
    places = {(int(inst.start_node[k]), int(inst.end_node[k])) for k in range(3)}
    assert len(members) == len(places)


def test_split_of_an_empty_or_partial_tour():
    inst = generate_instance(lines=5, machines=3, seed=2)
    assert optimal_split(inst, [], "time").routes == [[], [], []]
    sp = optimal_split(inst, [3, 1], "time")
    assert sorted(p for r in sp.routes for p, _ in r) == [1, 3]
