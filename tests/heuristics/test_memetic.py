"""The memetic search: brute-force optima on tiny instances, valid plans everywhere, seeds, warm starts, stops."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from heuristics.memetic import MemeticParams, MemeticStats, order_crossover, solve_memetic
from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance, tiny_yards_instance
from instances.objectives import OBJECTIVES
from instances.result import Status
from instances.solution import Solution
from instances.stopping import Deadline, clear_interrupt, request_interrupt
from instances.validate import validate
from models.brute import solve_brute
from tests.helpers import asymmetric

BUDGET = MemeticParams(iterations=20, population=8, offspring=8)
DATA = Path(__file__).resolve().parents[1] / "data" / "carp"


def tiny(seed: int):
    """Tiny instances for brute force: metric farms, non-metric and asymmetric matrices, mixed fleets."""
    rng = np.random.default_rng(seed)
    L = int(rng.integers(2, 9))
    M = int(rng.integers(1, 5))
    kind = seed % 3
    if kind == 0:
        return generate_instance(lines=L, machines=M, seed=seed)
    if kind == 1:
        return random_matrix_instance(rng, L, M, break_triangle=True)
    return asymmetric(rng, L, M)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_reaches_the_brute_force_optimum(objective):
    """Measured: 60/60 per objective at this budget; the test allows 57/60 (95 %)."""
    hits = 0
    for seed in range(60):
        inst = tiny(seed)
        res = solve_memetic(inst, objective, BUDGET, seed=seed)
        opt = solve_brute(inst, objective).values[objective]
        assert res.value >= opt * (1 - 1e-9) - 1e-9  # never below the optimum: it is a real plan
        hits += res.value <= opt * (1 + 1e-9) + 1e-9
        assert res.stats.score_mismatches == 0
    assert hits >= 57


def tiny_yards(seed: int):
    """Tiny instances with 1-3 yards and ready times up to 150 s: metric and non-metric matrices, random
    (mixed) fleets and identical machines (:func:`instances.generate.random_matrix.tiny_yards_instance`)."""
    return tiny_yards_instance(seed)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_reaches_the_brute_force_optimum_with_yards_and_ready_times(objective):
    """Issue 15: per-machine starts, ends, ready times and empty-route costs (t_k = ready_k + s_k/v_v +
    w_k/v_w). Measured: 40/40 per objective at this budget; the test allows 38/40."""
    hits = 0
    for seed in range(40):
        inst = tiny_yards(seed)
        assert not inst.paper_case or inst.n_yards == 0
        res = solve_memetic(inst, objective, BUDGET, seed=seed)
        validate(inst, res.solution)
        opt = solve_brute(inst, objective).values[objective]
        assert res.value >= opt * (1 - 1e-9) - 1e-9
        hits += res.value <= opt * (1 + 1e-9) + 1e-9
        assert res.stats.score_mismatches == 0
    assert hits >= 38


@pytest.mark.parametrize("shape", [(1, 1), (1, 3), (2, 1), (3, 6), (9, 2)])
def test_valid_result_on_small_shapes(shape):
    L, M = shape
    inst = random_matrix_instance(np.random.default_rng(L * 7 + M), L, M, break_triangle=True)
    for objective in OBJECTIVES:
        res = solve_memetic(inst, objective, BUDGET, seed=1)
        validate(inst, res.solution)
        assert len(res.routes) == M
        assert res.value == evaluate(inst, res.solution).value(objective)
        assert res.method == "memetic" and res.seed == 1 and res.status is Status.FEASIBLE
        assert res.warm_start_accepted is None
        assert isinstance(res.stats, MemeticStats)


@pytest.fixture(scope="module")
def farm():
    return generate_instance(fields=4, machines=5, seed=3)


def test_same_seed_same_plan(farm):
    p = MemeticParams(iterations=30, population=6, offspring=6)
    for objective in OBJECTIVES:
        a = solve_memetic(farm, objective, p, seed=7)
        b = solve_memetic(farm, objective, p, seed=7)
        assert a.routes == b.routes and a.value == b.value and a.seed == b.seed == 7
        assert a.stats.iterations == 30 and a.stats.score_mismatches == 0


def test_warm_start_is_never_worse(farm):
    rng = np.random.default_rng(0)
    lines = rng.permutation(np.arange(1, farm.n_lines + 1))
    start = Solution((tuple((int(p), 0) for p in lines),))  # one machine, all entrances 0
    brief = MemeticParams(iterations=0, population=2, offspring=1, initial=1, elite=1)
    for objective in OBJECTIVES:
        v0 = evaluate(farm, start).value(objective)
        res = solve_memetic(farm, objective, brief, seed=0, warm_start=start)
        assert res.warm_start_accepted is True
        assert res.value <= v0
    # a start that is already the optimum stays optimal
    inst = tiny(4)
    for objective in OBJECTIVES:
        opt = solve_brute(inst, objective)
        res = solve_memetic(inst, objective, brief, seed=0, warm_start=opt.solution)
        assert res.value <= opt.values[objective] * (1 + 1e-12)


def test_warm_start_must_be_valid(farm):
    with pytest.raises(EdvrpError):
        solve_memetic(farm, "time", BUDGET, warm_start=Solution((((1, 0),),)))


def test_interrupt_returns_the_best_plan_so_far(farm):
    request_interrupt()
    try:
        res = solve_memetic(farm, "time", MemeticParams(iterations=None), deadline=Deadline(30.0))
    finally:
        clear_interrupt()
    validate(farm, res.solution)
    assert res.status is Status.INTERRUPTED
    assert res.stats.iterations == 0


def test_time_limit_status(farm):
    res = solve_memetic(farm, "fuel", MemeticParams(iterations=None), deadline=Deadline(0.2))
    assert res.status is Status.TIME_LIMIT
    validate(farm, res.solution)


def test_no_budget_at_all_is_refused(farm):
    with pytest.raises(EdvrpError, match="iterations"):
        solve_memetic(farm, "time", MemeticParams(iterations=None))


def test_carp_instance_with_passable_lines():
    from instances.formats.carp import read_carp

    inst = read_carp(DATA / "gdb1.dat", machines=3)
    for objective in OBJECTIVES:
        res = solve_memetic(inst, objective, BUDGET, seed=0)
        validate(inst, res.solution)
        assert res.stats.score_mismatches == 0


@pytest.mark.parametrize("field,value", [("iterations", -1), ("population", 1), ("offspring", 0),
                                         ("neighbours", 0), ("window", 0), ("max_no_improve", 0),
                                         ("initial", 0), ("rebalance", -1), ("population", 2.5),
                                         ("iterations", True)])
def test_bad_params_name_the_field(field, value):
    with pytest.raises(EdvrpError, match=field):
        MemeticParams(**{field: value})
    with pytest.raises(EdvrpError, match="elite"):
        MemeticParams(population=3, elite=4)
    with pytest.raises(EdvrpError, match="colour"):
        MemeticParams().replace(colour=1)


def test_order_crossover_is_a_permutation_keeping_a_slice():
    rng = np.random.default_rng(0)
    for _ in range(200):
        L = int(rng.integers(1, 30))
        a = rng.permutation(np.arange(1, L + 1))
        b = rng.permutation(np.arange(1, L + 1))
        c = order_crossover(rng, a, b)
        assert sorted(c.tolist()) == list(range(1, L + 1))
        same = c == a
        if L >= 2:
            assert same.any()


def test_compiled_kernels_are_ready_after_compiling():
    from heuristics.memetic import compile_kernels, kernels_ready

    compile_kernels()
    assert kernels_ready()
    res = solve_memetic(tiny(3), "time", BUDGET, deadline=Deadline(30.0))
    assert res.stats.compiled


@pytest.mark.parametrize("make", [
    "generate_instance(fields=2, machines=3, seed=1)",
    # issue 30's case: 7 lines, 2 yards, machines ending at yard 8 (its index is beyond the lines)
    "yard_instance(1)",
])
def test_without_a_cache_a_time_limited_solve_runs_interpreted(tmp_path, make):
    """A fresh process with an empty numba cache: no compilation under a time limit, still a plan."""
    import json
    import os
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[2]
    code = ("import json; from heuristics.memetic import kernels_ready, solve_memetic, MemeticParams; "
            "from instances.generate.generator import generate_instance; from instances.stopping import Deadline; "
            "from tests.helpers import yard_instance; "
            "from instances.validate import validate; ready = kernels_ready(); "
            f"inst = {make}; "
            "r = solve_memetic(inst, 'time', MemeticParams(iterations=None), deadline=Deadline(0.5)); "
            "validate(inst, r.solution); "
            "print(json.dumps([ready, r.stats.compiled, r.status.value]))")
    out = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=True,
                         env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)})
    assert json.loads(out.stdout.strip().splitlines()[-1]) == [False, False, "time_limit"]


@pytest.mark.parametrize("capacity", [False, True])
def test_the_first_plan_of_a_large_farm_is_the_sweep_baseline(monkeypatch, capacity):
    """While the kernels load, a farm above QUICK_FIRST_LINES lines gets the O(L log L) sweep plan (the numpy
    split is O(M L^2): seconds at 2000 lines); a valid plan, with its stops on a capacitated instance."""
    import numpy as np

    from heuristics import memetic
    from instances.generate.random_matrix import random_matrix_instance, with_capacity
    from instances.validate import validate

    inst = random_matrix_instance(np.random.default_rng(2), 12, 3)
    if capacity:
        inst = with_capacity(np.random.default_rng(3), inst, 2.5, sites="depot", refill_s=0.0, part_loaded=False)
    monkeypatch.setattr(memetic, "QUICK_FIRST_LINES", 10)
    calls = []
    monkeypatch.setattr(memetic, "_numpy_plan", lambda *a: calls.append(a))
    plan = memetic._first_plan(inst, "time")
    validate(inst, plan)
    assert not calls and (not capacity or plan.n_stops >= 1)
    monkeypatch.setattr(memetic, "QUICK_FIRST_LINES", 12)
    memetic._first_plan(inst, "time")
    assert len(calls) == 1


# Values and move evaluations of the capacitated search at commit fd9a03c (before the early stop of the exact
# pricing, heuristics.memetic_kernels.stage): a pure speed-up, so the same seed gives the same plan and the same
# evaluation count (4 offspring, seed 1).
CAPACITY_PLANS = [
    ("tiny", 1, "distance", 362.3147359066226, 165428),
    ("tiny", 6, "fuel", 1.5130215868720853, 46059),
    ("tiny", 9, "time", 234.47585649907148, 75481),
    ("tiny", 10, "fuel", 3.733746275118458, 73335),
    ("g12", 5, "distance", 4595.124631629407, 927240),
    ("g12", 5, "time", 1385.1004009336216, 546725),
]


@pytest.mark.parametrize("kind,seed,objective,value,evaluations", CAPACITY_PLANS)
def test_capacitated_search_is_the_same_as_before_its_speed_ups(kind, seed, objective, value, evaluations):
    from instances.generate.random_matrix import tiny_capacity_instance, with_capacity

    if kind == "tiny":
        inst = tiny_capacity_instance(seed)
    else:
        inst = with_capacity(np.random.default_rng(seed), generate_instance(lines=12, machines=3, seed=seed), trips=3)
    res = solve_memetic(inst, objective, MemeticParams(iterations=4), seed=1)
    assert res.value == value and res.stats.evaluations == evaluations
    assert res.stats.score_mismatches == 0


def test_no_split_starts_with_less_time_left_than_the_longest_split(monkeypatch):
    """A split polls no deadline (0.8 s at 1012 lines with tanks), so under a time limit none starts with less
    time left than the longest split so far and the engine's margin (splits made slow here: 40 ms each)."""
    import time as time_module

    import heuristics.memetic as memetic_module

    real = memetic_module._Engine._split
    starts = []

    def slow(self, tour, order):
        starts.append((self.deadline.remaining(), self.split_s, self.margin))
        time_module.sleep(0.04)
        return real(self, tour, order)

    memetic_module.load_kernels()  # loaded before the clock starts (else the first plan may be all there is)
    monkeypatch.setattr(memetic_module._Engine, "_split", slow)
    inst = generate_instance(fields=2, machines=3, seed=11)
    res = solve_memetic(inst, "time", MemeticParams(iterations=None), seed=1, deadline=Deadline(0.8))
    validate(inst, res.solution)
    assert len(starts) >= 5 and res.status is Status.TIME_LIMIT
    for left, longest, margin in starts[1:]:  # the first split makes the first plan, whatever the time
        assert longest >= 0.04 and left >= longest + margin - 1e-3, (left, longest, margin)
