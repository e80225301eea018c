"""instances.plans.construct: the nearest tour, the exact split of a tour across a fleet, cheapest insertion."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from instances.evaluate import evaluate, route_idle
from instances.generate.random_matrix import random_matrix_instance
from instances.objectives import OBJECTIVES
from instances.plans.construct import best_split, insert_lines, nearest_tour, piece_costs, split_tour
from instances.solution import Solution
from instances.validate import validate


def every_cut(inst, steps, objective, order):
    """The best value over every cut of ``steps`` into consecutive (possibly empty) pieces, by the evaluator."""
    n, best = len(steps), np.inf
    for cuts in itertools.combinations_with_replacement(range(n + 1), len(order) - 1):
        b = [0, *cuts, n]
        routes = [()] * inst.n_machines
        for i, k in enumerate(order):
            routes[k] = tuple(steps[b[i]:b[i + 1]])
        best = min(best, evaluate(inst, Solution(tuple(routes))).value(objective))
    return best


def test_nearest_tour_by_hand(hand):
    # from O the nearest entrance is 1a (10); leaving line 1 at 1b the nearest of line 2 is 2b (5)
    assert nearest_tour(hand) == [(1, 0), (2, 1)]


@pytest.mark.parametrize("seed", range(4))
def test_nearest_tour_serves_every_line_once_greedily(seed):
    inst = random_matrix_instance(np.random.default_rng(seed), 7, 2, break_triangle=bool(seed % 2))
    steps = nearest_tour(inst)
    assert sorted(p for p, _ in steps) == list(range(1, 8))
    D = inst.flat_distance
    at, todo = 0, set(range(1, 8))
    for p, e in steps:  # every step goes to the closest entrance of a line not yet served
        assert D[at, 2 * p + e] == min(D[at, 2 * q + f] for q in todo for f in (0, 1))
        todo.discard(p)
        at = 2 * p + 1 - e


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_split_tour_is_the_best_cut_for_its_machine_order(objective):
    """Against every way of cutting the sequence into consecutive (possibly empty) routes."""
    rng = np.random.default_rng(31)
    for _ in range(4):
        inst = random_matrix_instance(rng, 6, 3)
        steps = nearest_tour(inst)
        order = [2, 0, 1]
        routes, val = split_tour(inst, steps, objective, order)
        sol = Solution(tuple(tuple(r) for r in routes))
        validate(inst, sol)
        assert [s for k in order for s in routes[k]] == steps  # order kept, only cut
        assert evaluate(inst, sol).value(objective) == pytest.approx(val, rel=1e-12)
        assert val == pytest.approx(every_cut(inst, steps, objective, order), rel=1e-12)


@pytest.mark.parametrize("k", [1, 2, 3])
def test_split_tour_across_identical_machines(k):
    rng = np.random.default_rng(7)
    inst = random_matrix_instance(rng, 6, 1)
    inst = inst.with_machines(inst.machines * k)
    route = [(p, int(rng.integers(2))) for p in rng.permutation(np.arange(1, 7))]
    routes, val = split_tour(inst, route, "time")
    assert [s for r in routes for s in r] == route
    assert val == pytest.approx(every_cut(inst, route, "time", list(range(k))))


def test_split_of_a_nearest_tour_beats_one_machine_and_no_single_cut_move_improves_it():
    inst = random_matrix_instance(np.random.default_rng(13), 12, 3)
    tour = nearest_tour(inst)
    split, val = best_split(inst, tour, "time")
    assert len(split) == 3 and sorted(s for r in split for s in r) == sorted(tour)
    one = evaluate(inst, Solution((tuple(tour), (), ()))).value("time")
    many = evaluate(inst, Solution(tuple(tuple(r) for r in split))).value("time")
    assert many == pytest.approx(val, rel=1e-12) and many < one
    for order in ([0, 1, 2], [int(k) for k in np.argsort(-inst.work_speed, kind="stable")]):
        assert val <= split_tour(inst, tour, "time", order)[1] + 1e-12  # the better of the two orders
    # exact over cut points (machines in index order): no single cut move improves it
    routes, best = split_tour(inst, tour, "time", [0, 1, 2])
    assert [s for r in routes for s in r] == tour
    for k in range(2):
        for delta in (-1, 1):
            sizes = [len(r) for r in routes]
            sizes[k] += delta
            sizes[k + 1] -= delta
            if min(sizes) < 0:
                continue
            cuts = np.cumsum(sizes)[:-1]
            alt = Solution.from_chromosome([p for p, _ in tour], [e for _, e in tour], cuts)
            assert evaluate(inst, alt).value("time") >= best - 1e-9


def test_split_of_nothing_and_one_machine(hand):
    assert split_tour(hand, [], "time") == ([[], []], 0.0)
    routes, val = split_tour(hand, [(1, 0), (2, 1)], "distance", order=[1])
    assert routes == [[], [(1, 0), (2, 1)]] and val == pytest.approx(35.0)


def test_piece_costs(hand):
    steps = [(1, 0), (2, 1)]
    idle, work = piece_costs(hand, steps)
    assert idle[0, 2] == pytest.approx(35.0) and work[0, 2] == pytest.approx(150.0)
    assert idle[0, 1] == pytest.approx(route_idle(hand, [(1, 0)])) and idle[1, 2] == pytest.approx(60.0)
    assert idle[1, 1] == 0.0 and work[2, 2] == 0.0 and np.isinf(idle[2, 1])


@pytest.mark.parametrize("seed", range(6))
def test_insert_lines_completes_a_plan_at_the_cheapest_place(seed):
    rng = np.random.default_rng(seed)
    inst = random_matrix_instance(rng, 7, 3, break_triangle=bool(seed % 2))
    lost = [int(p) for p in rng.choice(np.arange(1, 8), 3, replace=False)]
    kept = [p for p in range(1, 8) if p not in lost]
    routes = [[(p, 0) for p in kept[:2]], [(p, 1) for p in kept[2:]]]
    out = insert_lines(inst, routes, lost)
    sol = Solution(tuple(tuple(r) for r in out))
    validate(inst, sol)
    assert len(out) == 3
    # the first insertion is the cheapest of every (route, gap, entrance), an empty machine included
    first = insert_lines(inst, routes, lost[:1])
    best = min(sum(route_idle(inst, r) for r in (routes + [[]])[:ri] + [r[:g] + [(lost[0], e)] + r[g:]]
                   + (routes + [[]])[ri + 1:]) for ri, r in enumerate(routes + [[]])
               for g in range(len(r) + 1) for e in (0, 1))
    assert sum(route_idle(inst, r) for r in first) == pytest.approx(best)


def test_insert_lines_respects_the_open_route_cap():
    inst = random_matrix_instance(np.random.default_rng(3), 5, 3)
    out = insert_lines(inst, [[(1, 0)]], [2, 3, 4, 5], open_routes=1)
    assert sum(1 for r in out if r) == 1 and sorted(p for p, _ in out[0]) == [1, 2, 3, 4, 5]
    validate(inst, Solution(tuple(tuple(r) for r in out)))


# -- machines at yards, with ready times --------------------------------------------------------
def yard_instance(seed: int, L: int = 6, M: int = 3, yards: int = 2, broken: bool = False):
    return random_matrix_instance(np.random.default_rng(seed), L, M, break_triangle=broken, yards=yards, ready=150.0)


@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("seed", range(4))
def test_split_tour_is_exact_per_machine_with_yards_and_ready_times(objective, seed):
    """Each piece is priced with its own machine's start, end and ready time; machines outside
    the order stay put at their empty route's cost; against every cut, by the evaluator."""
    inst = yard_instance(seed, broken=bool(seed % 2))
    steps = nearest_tour(inst)
    for order in ([2, 0, 1], [1, 2]):
        routes, val = split_tour(inst, steps, objective, order)
        sol = Solution(tuple(tuple(r) for r in routes))
        assert evaluate(inst, sol).value(objective) == pytest.approx(val, rel=1e-12)
        assert val == pytest.approx(every_cut(inst, steps, objective, order), rel=1e-12)
    assert split_tour(inst, [], objective)[1] == pytest.approx(
        evaluate(inst, Solution(((),) * inst.n_machines), check=False).value(objective))


def test_piece_costs_of_a_machine_are_its_route_idle():
    inst = yard_instance(11)
    steps = nearest_tour(inst)
    for k in range(inst.n_machines):
        idle, work = piece_costs(inst, steps, k)
        for a in range(len(steps) + 1):
            for b in range(a, len(steps) + 1):
                assert idle[a, b] == pytest.approx(route_idle(inst, steps[a:b], k), rel=1e-12)
        assert idle[2, 2] == inst.empty_idle[k]


@pytest.mark.parametrize("seed", range(6))
def test_insert_lines_from_each_machines_start_to_its_end(seed):
    rng = np.random.default_rng(seed)
    inst = yard_instance(100 + seed, L=7, broken=bool(seed % 2))
    lost = [int(p) for p in rng.choice(np.arange(1, 8), 3, replace=False)]
    kept = [p for p in range(1, 8) if p not in lost]
    routes = [[(p, 0) for p in kept[:2]], [(p, 1) for p in kept[2:]]]
    first = insert_lines(inst, routes, lost[:1])
    full = routes + [[]]

    def idle(plan):
        return sum(route_idle(inst, r, k) for k, r in enumerate(plan))

    best = min(idle(full[:ri] + [r[:g] + [(lost[0], e)] + r[g:]] + full[ri + 1:])
               for ri, r in enumerate(full) for g in range(len(r) + 1) for e in (0, 1))
    assert idle(first) == pytest.approx(best)
    validate(inst, Solution(tuple(tuple(r) for r in insert_lines(inst, routes, lost))))
    # one route of machine 2 only
    one = insert_lines(inst, [[]], [1, 2], open_routes=1, machines=[2])
    assert len(one) == 1 and sorted(p for p, _ in one[0]) == [1, 2]


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_nearest_fleet_and_start_plan_are_valid_and_start_plan_is_the_better(objective):
    from instances.plans.construct import nearest_fleet, start_plan

    for seed in range(5):
        inst = yard_instance(200 + seed, L=9, M=3, yards=3)
        fleet = nearest_fleet(inst, objective)
        validate(inst, Solution(tuple(tuple(r) for r in fleet)))
        plan = start_plan(inst, objective)
        split, _ = best_split(inst, nearest_tour(inst), objective)
        values = [evaluate(inst, Solution(tuple(tuple(r) for r in p))).value(objective) for p in (plan, fleet, split)]
        assert values[0] == pytest.approx(min(values[1:]))
    paper = random_matrix_instance(np.random.default_rng(1), 6, 2)
    assert start_plan(paper, objective) == best_split(paper, nearest_tour(paper), objective)[0]
