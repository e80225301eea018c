"""The heuristics with distance profiles: each machine on its own d, against brute force.

References: :func:`tests.helpers.capacitated_optimum` (every order and assignment, each
route's optimal entrances and stops on its machine's d; it works without capacity too) on
the tiny profile family :func:`instances.generate.random_matrix.tiny_profile_instance`
(two profiles; paper case, yards with ready times, non-metric, and ``capacity=True``:
tanks with refill stops), the one evaluator for the memetic search's move scores, and
an enumeration of every machine order and cut for the split.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from heuristics import kernels
from heuristics import memetic_kernels as mk
from heuristics import operators as op
from heuristics.baselines import solve_rand, solve_variant
from heuristics.chromosome import random_population
from heuristics.fasteval import decoded_solution, population_objective
from heuristics.memetic import MemeticParams, capacity_columns, kernel_machines, solve_memetic
from heuristics.oga import solve_oga
from heuristics.params import OGAParams, RandParams
from heuristics.simple import simple_plan
from instances.evaluate import evaluate, route_idle
from instances.generate.random_matrix import tiny_profile_instance
from instances.objectives import OBJECTIVES, objective_index
from instances.plans.refill import place_refills
from instances.plans.segments import optimal_entrances
from instances.solution import Solution
from instances.validate import validate
from tests.helpers import capacitated_optimum, split_by_enumeration

#: (seed, capacity) of tiny profile instances the enumeration solves quickly (L <= 5): 30 of each family.
PLAIN = [(s, False) for s in range(120) if tiny_profile_instance(s).n_lines <= 5][:30]
CAPACITY = [(s, True) for s in range(120) if tiny_profile_instance(s, True).n_lines <= 5][:30]
CASES = PLAIN + CAPACITY
QUICK = PLAIN[:6] + CAPACITY[:6]
MEMETIC = MemeticParams(iterations=30, population=8, offspring=8)
SMALL_OGA = OGAParams(population=20, generations=15)


@functools.cache
def instance(seed: int, capacity: bool):
    return tiny_profile_instance(seed, capacity)


@functools.cache
def optimum(seed: int, capacity: bool, objective: str) -> float:
    return capacitated_optimum(instance(seed, capacity), objective)


def close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))


def check(case, objective: str, result) -> bool:
    """Valid, its value the evaluator's, never below the optimum; True when optimal."""
    inst = instance(*case)
    validate(inst, result.solution)
    assert close(evaluate(inst, result.solution).value(objective), result.value)
    opt = optimum(*case, objective)
    assert result.value >= opt - 1e-9 * max(1.0, abs(opt)), (case, objective)
    return close(result.value, opt)


def test_the_family_has_profiles_and_30_instances_each():
    assert len(PLAIN) == 30 and len(CAPACITY) == 30
    for case in CASES:
        inst = instance(*case)
        assert inst.has_profiles and inst.n_profiles == 2
        assert inst.capacitated == case[1]


# --------------------------------------------------------------------------- the memetic search
def _memetic(cases, objective) -> None:
    for case in cases:
        inst = instance(*case)
        res = solve_memetic(inst, objective, MEMETIC, seed=case[0])
        assert res.stats.score_mismatches == 0
        assert check(case, objective, res), (case, objective, res.value, optimum(*case, objective))


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_memetic_search_reaches_the_optimum_with_profiles(objective):
    _memetic(QUICK, objective)


@pytest.mark.slow
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_memetic_search_reaches_the_optimum_on_60_profile_instances(objective):
    _memetic(CASES, objective)


def _state(inst, objective, tour, K=mk):
    """The memetic search's kernel state of ``inst`` loaded with the best split of ``tour`` (kernels ``K``:
    compiled, or :func:`heuristics.memetic_kernels.interpreted`)."""
    km = kernel_machines(inst, objective)
    cap = {}
    if inst.capacitated:
        qcap, used, gamma = capacity_columns(inst, objective)
        cap = dict(capacity=qcap, start_load=used, gamma=gamma, demand=np.array(inst.demand, float),
                   sites=np.array(inst.sites, np.int64))
    S, WS = K.new_state(inst.n_lines, inst.n_machines, np.array(kernels.profile_flats(inst)),
                        np.array(inst.line_length), km.alpha, km.beta, inst.line_field, km.off, km.em, km.node,
                        **cap)
    split = K.split_types_cap if inst.capacitated else K.split_types
    args = K.split_args_cap(S) if inst.capacitated else K.split_args(S)
    pieces, value = split(tour, *args, km.members, km.counts, objective == "time")
    K.load_routes(pieces, tour, S)
    return S, WS, km, value


def machine_cost(inst, objective, km, k, lines) -> float:
    """Machine k's cost of the route ``lines`` as the kernels price it, from the evaluator's pieces: its
    optimal entrances (and stops) on its own profile's d."""
    if inst.capacitated:
        got = place_refills(inst, [(int(p), 0) for p in lines], objective, k)
        plan = [()] * inst.n_machines
        stops = [()] * inst.n_machines
        plan[k], stops[k] = got.route, got.stops
        ev = evaluate(inst, Solution(tuple(plan), refills=tuple(stops)), check=False)
    else:
        steps, _ = optimal_entrances(inst, [int(p) for p in lines], k)
        plan = [()] * inst.n_machines
        plan[k] = tuple(steps)
        ev = evaluate(inst, Solution(tuple(plan)), check=False)
    return float({"distance": ev.idle, "time": ev.time, "fuel": ev.fuel}[objective][k])


def test_machine_cost_helper_is_the_kernel_route_cost():
    """The reference route cost above is what update_route stores (on the machine's profile)."""
    for case in CASES[::3]:
        inst = instance(*case)
        tour = np.random.default_rng(case[0]).permutation(np.arange(1, inst.n_lines + 1)).astype(np.int64)
        for objective in OBJECTIVES:
            S, _, km, value = _state(inst, objective, tour)
            costs = S[mk.RC][:, mk.COST]
            for k in range(inst.n_machines):
                lines = S[mk.SEQ][k, 1:S[mk.RLEN][k] + 1]
                assert costs[k] == pytest.approx(machine_cost(inst, objective, km, k, lines), rel=1e-9, abs=1e-9)
            assert (costs.max() if objective == "time" else costs.sum()) == pytest.approx(value, rel=1e-9,
                                                                                         abs=1e-9)


def _random_move(rng, S, WS, objective, mk=mk):
    """Stage one random move of the kernels ``mk`` with eps = -inf (every scored move is accepted): relocate,
    swap, 2-opt*, intra-route moves, or a route split to an idle machine. True when one was staged."""
    M = S[mk.RLEN].size
    rlen = S[mk.RLEN]
    is_max = objective == "time"
    eps = -np.inf
    used = [r for r in range(M) if rlen[r] > 0]
    kind = int(rng.integers(6))
    r1 = int(rng.choice(used))
    n1 = int(rlen[r1])
    others = [r for r in range(M) if r != r1]
    cur, oth = 1e300, 0.0
    if kind in (0, 1, 2) and others:
        r2 = int(rng.choice(others))
        n2 = int(rlen[r2])
        if kind == 0:
            s = int(rng.integers(1, n1 + 1))
            e = int(rng.integers(s, n1 + 1))
            return mk.try_relocate(r1, s, e, r2, int(rng.integers(0, n2 + 1)), cur, oth, S, WS, eps, is_max,
                                   mk.on_profile(S, r1), mk.on_profile(S, r2))
        if kind == 1 and n2 > 0:
            s1 = int(rng.integers(1, n1 + 1))
            s2 = int(rng.integers(1, n2 + 1))
            return mk.try_swap(r1, s1, int(rng.integers(s1, n1 + 1)), r2, s2, int(rng.integers(s2, n2 + 1)), cur,
                               oth, S, WS, eps, is_max, mk.on_profile(S, r1), mk.on_profile(S, r2))
        if kind == 2 and n2 > 0:  # 2-opt* and the others between lines u and v of two routes
            u = S[mk.SEQ][r1, int(rng.integers(1, n1 + 1))]
            v = S[mk.SEQ][r2, int(rng.integers(1, n2 + 1))]
            return mk.moves_inter(u, v, cur, oth, S, WS, eps, is_max)
        return False
    if kind == 3 and n1 >= 2:
        a = int(rng.integers(1, n1))
        return mk.try_reverse(r1, a, int(rng.integers(a + 1, n1 + 1)), cur, oth, S, WS, eps, is_max,
                              mk.on_profile(S, r1))
    if kind == 4 and n1 >= 3:
        s = int(rng.integers(1, n1 + 1))
        e = int(rng.integers(s, n1 + 1))
        g = [x for x in range(0, n1 + 1) if x < s - 1 or x > e]
        if not g:
            return False
        return mk.try_move_intra(r1, s, e, int(rng.choice(g)), cur, oth, S, WS, eps, is_max, mk.on_profile(S, r1))
    if kind == 5:
        u = S[mk.SEQ][r1, int(rng.integers(1, n1 + 1))]
        return mk.moves_empty(u, S, WS, eps, is_max) or mk.swap_machines(S, WS, eps, is_max)
    return False


@pytest.mark.parametrize("compiled", [
    False, pytest.param(True, marks=pytest.mark.slow)])  # compiled: each move kernel is compiled for a call
@pytest.mark.parametrize("objective", OBJECTIVES)  # from Python (some 40 s when numba's cache is cold)
def test_memetic_move_scores_equal_the_evaluator_with_profiles(objective, compiled):
    """A staged move's predicted route costs are the evaluator's costs of the new routes, each on its
    machine's own profile (an upper bound where the kernel says so), and its delta is the evaluator's
    difference. The default run scores the moves with the interpreted kernels (the same code; the
    compiled search's own check, ``score_mismatches`` = 0, runs in the memetic tests)."""
    K = mk if compiled else mk.interpreted()
    moves = exact = 0
    for case in CASES:
        inst = instance(*case)
        rng = np.random.default_rng(case[0])
        tour = rng.permutation(np.arange(1, inst.n_lines + 1)).astype(np.int64)
        S, WS, km, _ = _state(inst, objective, tour, K)
        for _ in range(40):
            before = S[mk.RC][:, mk.COST].copy()
            if not _random_move(rng, S, WS, objective, K):
                continue
            nr = int(WS[mk.MOVE][mk.MOVE_ROUTES])
            rt = [int(r) for r in WS[mk.ROUTES][:nr]]
            pred = WS[mk.PREDICTED][:nr].copy()
            bound = WS[mk.MOVE][mk.MOVE_BOUND] == 1
            K.apply_move(S, WS)
            got = np.array([machine_cost(inst, objective, km, r, S[mk.SEQ][r, 1:S[mk.RLEN][r] + 1]) for r in rt])
            delta_kernel = pred.sum() - before[rt].sum()
            delta_eval = got.sum() - before[rt].sum()
            if bound:
                assert np.all(pred >= got - 1e-7 * (np.abs(got) + 1))
            else:
                np.testing.assert_allclose(pred, got, rtol=1e-9, atol=1e-9)
                assert delta_kernel == pytest.approx(delta_eval, rel=1e-9, abs=1e-9)
                exact += 1
            assert S[mk.COUNTER][mk.MISMATCHES] == 0
            moves += 1
    assert moves > 500 and exact > 400




@pytest.mark.parametrize("objective", OBJECTIVES)
def test_split_with_profiles_equals_enumeration(objective):
    for case in CASES:
        inst = instance(*case)
        tour = np.random.default_rng(case[0] + 1).permutation(np.arange(1, inst.n_lines + 1)).astype(np.int64)
        S, _, km, value = _state(inst, objective, tour)
        assert value == pytest.approx(split_by_enumeration(inst, tour, objective), rel=1e-9, abs=1e-9), case
        # one machine order: never better than the exact split
        order = np.arange(inst.n_machines, dtype=np.int64)[::-1].copy()
        if inst.capacitated:
            _, v_order = mk.split_order_cap(tour, *mk.split_args_cap(S), order, objective == "time")
        else:
            _, v_order = mk.split_order(tour, *mk.split_args(S), order, objective == "time")
        assert v_order >= value * (1 - 1e-12) - 1e-12


def test_route_entrances_on_each_profile_match_the_reference():
    for case in PLAIN:
        inst = instance(*case)
        tour = np.random.default_rng(case[0]).permutation(np.arange(1, inst.n_lines + 1)).astype(np.int64)
        D = np.array(kernels.profile_flats(inst))
        for k in range(inst.n_machines):
            ent, idle = mk.route_entrances(tour, D[inst.profile_of(k)], int(inst.start_node[k]),
                                           int(inst.end_node[k]))
            steps, want = optimal_entrances(inst, tour.tolist(), k)
            assert idle == pytest.approx(want, rel=1e-12)
            assert idle == pytest.approx(route_idle(inst, steps, k), rel=1e-12)


# --------------------------------------------------------------------------- OGA, rand, simple
def test_oga_scores_are_the_evaluator_values_with_profiles():
    """numpy scorer, compiled row kernel (and its capacitated twin) = evaluator of the decoded plan."""
    for case in CASES[::2]:
        inst = instance(*case)
        lines, ent, cuts = random_population(np.random.default_rng(case[0]), 16, inst.n_lines, inst.n_machines)
        for objective in OBJECTIVES:
            vals = population_objective(inst, lines, ent, cuts, objective)
            if not inst.capacitated:
                rows = kernels.objective_rows(lines, ent, cuts, *kernels.profile_args(inst), inst.line_length,
                                              inst.idle_speed, inst.work_speed, inst.idle_fuel, inst.work_fuel,
                                              *kernels.placement(inst), objective_index(objective))
                np.testing.assert_allclose(rows, vals, rtol=1e-12, atol=1e-9)
            for p in range(lines.shape[0]):
                plan = decoded_solution(inst, objective, lines[p], ent[p], cuts[p])
                assert evaluate(inst, plan).value(objective) == pytest.approx(vals[p], rel=1e-9, abs=1e-9)


def test_greedy_path_uses_each_machines_profile():
    for case in PLAIN:
        inst = instance(*case)
        rng = np.random.default_rng(case[0])
        lines, ent, cuts = random_population(rng, 20, inst.n_lines, inst.n_machines)
        want = kernels.greedy_rows(lines, ent, cuts, *kernels.profile_args(inst), inst.start_flat)
        got = op.greedy_pop(lines, ent, cuts, kernels.profile_flats(inst), start=inst.start_flat,
                            profile=inst.profiles)
        assert np.array_equal(got, want)
        # row by row: machine k takes the nearer entrance on its own d, ties keep the entrance
        for p in range(lines.shape[0]):
            bounds = [0, *cuts[p].tolist(), inst.n_lines]
            for k in range(inst.n_machines):
                D = inst.machine_flat(k)
                here = int(inst.start_flat[k])
                for j in range(bounds[k], bounds[k + 1]):
                    x = int(lines[p, j])
                    d0, d1 = D[here, 2 * x], D[here, 2 * x + 1]
                    e = 1 if d1 < d0 else (0 if d0 < d1 else int(ent[p, j]))
                    assert want[p, j] == e
                    here = 2 * x + 1 - e


def _oga_family(cases, objective) -> None:
    for case in cases:
        inst = instance(*case)
        for variant in ("oga", "ga-no-order"):
            check(case, objective, solve_variant(inst, objective, variant, SMALL_OGA, seed=case[0]))
        check(case, objective, solve_oga(inst, objective, SMALL_OGA, seed=case[0], fast=False))
        check(case, objective, solve_rand(inst, objective, RandParams(plans=300), seed=case[0]))


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_oga_family_and_rand_are_valid_and_never_below_the_optimum(objective):
    _oga_family(QUICK, objective)


@pytest.mark.slow
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_oga_family_and_rand_on_60_profile_instances(objective):
    _oga_family(CASES, objective)


def test_simple_plan_drives_each_machine_on_its_profile():
    for case in PLAIN:
        inst = instance(*case)
        plan = simple_plan(inst)
        validate(inst, plan)
        for k, route in enumerate(plan.routes):
            D = inst.machine_flat(k)
            here = int(inst.start_flat[k])
            for p, e in route:
                assert e == int(D[here, 2 * p + 1] < D[here, 2 * p])
                here = 2 * p + 1 - e


# --------------------------------------------------------------------------- through the front door
NATIVE = ("memetic", "oga", "ga-no-order", "oga-greedy", "oga-sort", "rand")


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_solve_runs_the_heuristics_natively_with_the_flag(objective, monkeypatch):
    """With ``profiles=True`` in their registry entries (the lead flips them in edvrp/methods.py),
    :func:`edvrp.solve` hands them the instance with its profiles: the memetic search is optimal, the
    others never below; without the flag they run on the min-d relaxation and are re-scored."""
    import dataclasses

    import edvrp
    from edvrp import methods

    for name in NATIVE:
        monkeypatch.setitem(methods.METHODS, name, dataclasses.replace(methods.METHODS[name], profiles=True))
    budgets = {"memetic": MEMETIC, "rand": RandParams(plans=300)}
    for case in QUICK:
        inst = instance(*case)
        for name in NATIVE:
            res = edvrp.solve(inst, objective, name, params=budgets.get(name, SMALL_OGA), seed=case[0])
            optimal = check(case, objective, res)
            assert optimal or name != "memetic", (case, name)
