"""The heuristics on capacitated instances: valid plans with refill stops, never below the optimum.

References: :func:`tests.helpers.capacitated_optimum` (enumeration of every order
and assignment, each route with its optimal stops) on the tiny capacitated
family :func:`instances.generate.random_matrix.tiny_capacity_instance`, and
:func:`instances.plans.refill.place_refills` for the compiled refill programme.
"""

from __future__ import annotations

import functools
import itertools
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from heuristics import kernels
from heuristics import memetic_kernels as mk
from heuristics.baselines import solve_rand, solve_variant
from heuristics.fasteval import decoded_solution, population_objective
from heuristics.memetic import MemeticParams, capacity_columns, kernel_machines, solve_memetic
from heuristics.oga import solve_oga
from heuristics.params import OGAParams, RandParams
from instances.evaluate import evaluate
from instances.generate.random_matrix import tiny_capacity_instance
from instances.objectives import OBJECTIVES, objective_index
from instances.plans.refill import place_refills, route_weights
from instances.plans.segments import optimal_entrances
from instances.validate import validate
from tests.helpers import capacitated_optimum, capacitated_state, split_by_enumeration

ROOT = Path(__file__).resolve().parents[2]
#: Tiny capacitated instances whose optimum the enumeration finds in well under a second.
SEEDS = [s for s in range(80) if tiny_capacity_instance(s).n_lines <= 5][:30]
QUICK = SEEDS[:8]
MEMETIC = MemeticParams(iterations=30, population=8, offspring=8)
#: Memetic runs (of 30 per objective) that reach the optimum, as measured (30 of 30 for each objective).
MEMETIC_HITS = 30


def close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))


@functools.cache
def optimum(seed: int, objective: str) -> float:
    return capacitated_optimum(tiny_capacity_instance(seed), objective)


def check(seed: int, objective: str, result) -> bool:
    """The plan is valid, carries stops where needed, equals its value, is never below the optimum;
    True when it is optimal."""
    inst = tiny_capacity_instance(seed)
    validate(inst, result.solution)
    assert close(evaluate(inst, result.solution).value(objective), result.value)
    opt = optimum(seed, objective)
    assert result.value >= opt - 1e-9 * max(1.0, abs(opt)), (seed, objective)
    return close(result.value, opt)


# --------------------------------------------------------------------------- the refill programme
@pytest.mark.parametrize("fixed", [False, True])
def test_refill_kernel_equals_place_refills_on_random_routes(fixed):
    for seed in range(120):
        inst = tiny_capacity_instance(seed)
        rng = np.random.default_rng(seed)
        D, sites, q = np.array(inst.flat_distance), np.array(inst.sites, np.int64), np.array(inst.demand)
        for objective in OBJECTIVES:
            for k in range(inst.n_machines):
                lines = rng.permutation(np.arange(1, inst.n_lines + 1))[:rng.integers(1, inst.n_lines + 1)]
                ent = rng.integers(0, 2, lines.size)
                alpha, beta = route_weights(inst, objective, k)
                got = mk.refill_cost(lines.astype(np.int64), ent.astype(np.int64), fixed, D, sites, q,
                                     float(inst.capacity[k]), float(inst.start_load[k]), alpha, beta,
                                     int(inst.start_node[k]), int(inst.end_node[k]))
                ref = place_refills(inst, list(zip(lines.tolist(), ent.tolist())), objective, k,
                                    free_entrances=not fixed)
                assert ref is not None
                assert got == pytest.approx(ref.cost, rel=1e-12, abs=1e-12)


def test_refill_tables_price_every_piece():
    for seed in SEEDS[:12]:
        inst = tiny_capacity_instance(seed)
        tour = np.random.default_rng(seed).permutation(np.arange(1, inst.n_lines + 1)).astype(np.int64)
        for objective in OBJECTIVES:
            km = kernel_machines(inst, objective)
            qcap, used, gamma = capacity_columns(inst, objective)
            firsts = np.arange(inst.n_machines, dtype=np.int64)
            tables, which = mk.refill_tables(tour, np.array(inst.flat_distance)[None], km.node, km.alpha, qcap, used,
                                             gamma, np.array(inst.demand), np.array(inst.sites, np.int64), firsts)
            for k in range(inst.n_machines):
                for a, b in itertools.combinations(range(inst.n_lines + 1), 2):
                    ref = place_refills(inst, [(int(p), 0) for p in tour[a:b]], objective, k)
                    assert tables[which[k], a, b] == pytest.approx(ref.cost, rel=1e-12, abs=1e-12)




@pytest.mark.parametrize("objective", OBJECTIVES)
def test_capacitated_split_equals_enumeration(objective):
    for seed in SEEDS[:16]:
        inst = tiny_capacity_instance(seed)
        tour = np.random.default_rng(seed).permutation(np.arange(1, inst.n_lines + 1)).astype(np.int64)
        km, S, _ = capacitated_state(mk, inst, objective)
        pieces, value = mk.split_types_cap(tour, *mk.split_args_cap(S), km.members, km.counts, objective == "time")
        assert value == pytest.approx(split_by_enumeration(inst, tour, objective), rel=1e-9, abs=1e-9)
        # the state loaded from the pieces prices each machine as the evaluator does
        mk.load_routes(pieces, tour, S)
        costs = S[mk.RC][:, mk.COST]
        assert (costs.max() if objective == "time" else costs.sum()) == pytest.approx(value, rel=1e-9, abs=1e-9)
        order = np.arange(inst.n_machines, dtype=np.int64)
        _, v_order = mk.split_order_cap(tour, *mk.split_args_cap(S), order, objective == "time")
        assert v_order >= value * (1 - 1e-12) - 1e-12


# --------------------------------------------------------------------------- the methods
def _memetic_hits(seeds, objective) -> int:
    hits = 0
    for seed in seeds:
        res = solve_memetic(tiny_capacity_instance(seed), objective, MEMETIC, seed=seed)
        assert res.stats.score_mismatches == 0
        hits += check(seed, objective, res)
        again = solve_memetic(tiny_capacity_instance(seed), objective, MEMETIC, seed=seed)
        assert (again.routes, again.solution.refills) == (res.routes, res.solution.refills)  # same seed, same plan
    return hits


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_memetic_search_is_valid_and_optimal_on_tiny_capacitated_instances(objective):
    assert _memetic_hits(QUICK, objective) == len(QUICK)


@pytest.mark.slow
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_memetic_search_reaches_the_optimum_on_30_capacitated_instances(objective):
    assert len(SEEDS) == 30
    assert _memetic_hits(SEEDS, objective) >= MEMETIC_HITS


def _oga_family(seeds, objective) -> None:
    small = OGAParams(population=20, generations=15)
    for seed in seeds:
        inst = tiny_capacity_instance(seed)
        for variant in ("oga", "ga-no-order"):
            check(seed, objective, solve_variant(inst, objective, variant, small, seed=seed))
        check(seed, objective, solve_oga(inst, objective, small, seed=seed, fast=False))
        check(seed, objective, solve_rand(inst, objective, RandParams(plans=300), seed=seed))


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_oga_family_and_rand_are_valid_and_never_below_the_optimum(objective):
    _oga_family(QUICK, objective)


@pytest.mark.slow
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_oga_family_and_rand_on_30_capacitated_instances(objective):
    _oga_family(SEEDS, objective)


def test_oga_fitness_is_the_value_with_stops():
    """The population scorer equals the evaluator's value of the decoded plan (stops by the programme)."""
    from heuristics.chromosome import random_population

    for seed in SEEDS[:10]:
        inst = tiny_capacity_instance(seed)
        lines, ent, cuts = random_population(np.random.default_rng(seed), 20, inst.n_lines, inst.n_machines)
        for objective in OBJECTIVES:
            vals = population_objective(inst, lines, ent, cuts, objective)
            for p in range(lines.shape[0]):
                plan = decoded_solution(inst, objective, lines[p], ent[p], cuts[p])
                assert [e for _, e in sum(plan.routes, ())] == ent[p].tolist()  # the genes' entrances kept
                assert evaluate(inst, plan).value(objective) == pytest.approx(vals[p], rel=1e-9, abs=1e-9)
            # the plain-Python kernel (what NUMBA_DISABLE_JIT runs) gives the same scores
            plain = getattr(kernels.objective_rows_cap, "py_func", None)
            if plain is not None:
                args = (*kernels.profile_args(inst), inst.line_length, inst.idle_speed, inst.work_speed,
                        inst.idle_fuel,
                        inst.work_fuel, *kernels.placement(inst), *kernels.capacity_args(inst))
                assert np.allclose(plain(lines, ent, cuts, *args, objective_index(objective)), vals, rtol=1e-12)


@pytest.mark.skipif(not mk.AVAILABLE, reason="kernels not compiled: nothing to compare")
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_capacitated_memetic_interpreted_equals_compiled(objective):
    budget = MemeticParams(iterations=6, population=6, offspring=6)
    for seed in QUICK[:4]:
        inst = tiny_capacity_instance(seed)
        a = solve_memetic(inst, objective, budget, seed=seed)
        b = solve_memetic(inst, objective, budget, seed=seed, _kernels=mk.interpreted())
        validate(inst, b.solution)
        assert a.stats.compiled and not b.stats.compiled
        assert (b.routes, b.solution.refills, b.value) == (a.routes, a.solution.refills, a.value)
        assert b.stats.evaluations == a.stats.evaluations


@pytest.mark.slow
def test_capacitated_methods_run_with_numba_disabled():
    """NUMBA_DISABLE_JIT=1: the new kernels run as plain Python (memetic, OGA, rand) and give valid plans."""
    code = (
        "from heuristics.memetic import MemeticParams, solve_memetic\n"
        "from heuristics.oga import solve_oga\n"
        "from heuristics.baselines import solve_rand\n"
        "from heuristics.params import OGAParams, RandParams\n"
        "from heuristics import memetic_kernels as mk\n"
        "from instances.generate.random_matrix import tiny_capacity_instance\n"
        "from instances.validate import validate\n"
        "assert not mk.AVAILABLE\n"
        "for seed in (2, 3, 6):\n"
        "    inst = tiny_capacity_instance(seed)\n"
        "    for obj in ('distance', 'time', 'fuel'):\n"
        "        for r in (solve_memetic(inst, obj, MemeticParams(iterations=4, population=4, offspring=4), seed=1),\n"
        "                  solve_oga(inst, obj, OGAParams(population=8, generations=3), seed=1),\n"
        "                  solve_rand(inst, obj, RandParams(plans=50), seed=1)):\n"
        "            validate(inst, r.solution)\n"
        "print('ok')\n")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_the_capacity_rows_fall_back_to_their_python_body_while_not_compiled(monkeypatch) -> None:
    """Under a time limit a first-ever compilation would break it: uncompiled, the same values from the body."""
    import numpy as np

    from heuristics import kernels
    from heuristics.fasteval import population_objective
    from instances import compiled
    from instances.generate.random_matrix import tiny_capacity_instance

    if not compiled.is_compiled(kernels.objective_rows_cap):
        pytest.skip("NUMBA_DISABLE_JIT: there is nothing to fall back from")
    rng = np.random.default_rng(3)
    for seed in range(6):
        inst = tiny_capacity_instance(seed)
        L, M = inst.n_lines, inst.n_machines
        lines = np.stack([rng.permutation(np.arange(1, L + 1)) for _ in range(5)]).astype(np.int64)
        ent = rng.integers(0, 2, (5, L)).astype(np.int64)
        cuts = np.sort(rng.integers(0, L + 1, (5, M - 1)), axis=1).astype(np.int64)
        for objective in ("distance", "time", "fuel"):
            fast = population_objective(inst, lines, ent, cuts, objective)
            with monkeypatch.context() as m:
                m.setattr(compiled, "ready", lambda fns: False)
                assert kernels.capacity_rows() is kernels.objective_rows_cap.py_func
                slow = population_objective(inst, lines, ent, cuts, objective)
            np.testing.assert_allclose(slow, fast, rtol=1e-12)


# --------------------------------------------------------------------------- the local search's shortcuts
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_resumed_refill_programme_and_prefix_loads_equal_a_full_scan(objective):
    """A route priced from its machine's stored programme after the lines it keeps costs exactly what a
    full scan gives (interpreted kernels: the same code), and the prefix loads are the routes' demands."""
    K = mk.interpreted()
    for seed in SEEDS[:12]:
        inst = tiny_capacity_instance(seed)
        rng = np.random.default_rng(seed)
        tour = rng.permutation(np.arange(1, inst.n_lines + 1)).astype(np.int64)
        km, S, _ = capacitated_state(K, inst, objective)
        pieces, _ = K.split_types_cap(tour, *K.split_args_cap(S), km.members, km.counts, objective == "time")
        K.load_routes(pieces, tour, S)
        seq, rlen, buf = S[K.SEQ], S[K.RLEN], S[K.BUF]
        for k in range(inst.n_machines):
            n = int(rlen[k])
            demand = np.array(inst.demand)
            assert S[K.LCUM][k, n] == pytest.approx(demand[seq[k, 1:n + 1]].sum(), abs=1e-12)
            for keep in range(1, n + 1):
                rest = [x for x in rng.permutation(np.arange(1, inst.n_lines + 1)) if x not in seq[k, 1:keep + 1]]
                lines = list(seq[k, 1:keep + 1]) + rest[:int(rng.integers(0, len(rest) + 1))]
                buf[0, 1:len(lines) + 1] = lines
                full = K.cap_cost(buf, 0, len(lines), k, S, 0)
                assert K.cap_cost(buf, 0, len(lines), k, S, keep) == full


def test_site_bound_flag_means_the_cost_without_stops_is_a_lower_bound():
    """site_bound_ok is the definition (every leg through a site no shorter than the direct one), and where it
    holds a route's cost without stops never exceeds its cost with them."""
    K = mk.interpreted()
    flags = 0
    for seed in SEEDS:
        inst = tiny_capacity_instance(seed)
        D = np.array(inst.flat_distance)
        via = np.min([D[:, 2 * s, None] + D[None, 2 * s, :] for s in inst.sites], axis=0)
        km, S, _ = capacitated_state(K, inst, "distance")
        want = bool((via >= D - 1e-14 * max(np.abs(D).max(), 1.0)).all())
        assert list(S[K.LBOK]) == [int(want)] * inst.n_machines
        if not want:
            continue
        flags += 1
        rng = np.random.default_rng(seed)
        for k in range(inst.n_machines):
            lines = rng.permutation(np.arange(1, inst.n_lines + 1))[:int(rng.integers(1, inst.n_lines + 1))]
            _, plain = optimal_entrances(inst, [int(x) for x in lines], machine=k)
            capped = K.refill_cost(lines.astype(np.int64), np.zeros(lines.size, np.int64), False, D,
                                   S[K.SITES], S[K.DEMAND], S[K.QCAP][k], S[K.USED][k], 1.0, 0.0,
                                   km.node[k, mk.START], km.node[k, mk.END])
            assert plain <= capped + 1e-9
    assert flags > 0
