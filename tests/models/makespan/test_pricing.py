"""models.makespan.pricing: the orienteering pricing is exact (elementary), an upper bound (ng), its routes are real."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.instance import Instance
from instances.machines import random_machines
from models.brute import subset_routes
from models.makespan.colgen import route_times
from models.makespan.pricing import EXACT, FAST, FULL, Pricer, PricingParams, expand, zero_prize_closure
from models.mip.endpoints import is_symmetric


def asymmetric_instance(rng: np.random.Generator, L: int, M: int) -> Instance:
    """Random non-metric, asymmetric distances (depot entrances equal, as Instance requires)."""
    d = rng.uniform(10.0, 200.0, (L + 1, L + 1, 2, 2))
    d[0, :, 1, :] = d[0, :, 0, :]
    d[:, 0, :, 1] = d[:, 0, :, 0]
    for i in range(L + 1):
        d[i, i] = 0.0
    lengths = np.concatenate([[0.0], rng.uniform(20.0, 150.0, L)])
    return Instance("asym", lengths, d, random_machines(rng, M))


def test_a_detour_through_another_line_can_beat_the_direct_way_home() -> None:
    # found by the colgen validity test: without the triangle inequality the single-line route of a
    # line may be too long while a route reaching it through another line fits
    rng = np.random.default_rng(0)
    for _ in range(30):
        inst = asymmetric_instance(rng, 5, 2)
        pi = rng.uniform(0.0, 1.0, 5)
        T = float(rng.uniform(60.0, 200.0))
        for k in range(2):
            opt = brute_orienteering(inst, k, pi, T)
            for sym in (False,):
                out = Pricer(inst, sym, PricingParams(elementary=True)).price(k, pi, -1.0, T, EXACT)
                assert out.value == pytest.approx(opt, abs=1e-9)


def brute_orienteering(inst: Instance, k: int, pi: np.ndarray, T: float) -> float:
    """max(0, pi(S)) over non-empty line subsets S whose min-idle route from k's start to k's end takes machine k
    at most T from time 0 (its ready time included)."""
    L = inst.n_lines
    idle, _, _ = subset_routes(inst, int(inst.start_flat[k]), int(inst.end_flat[k]))
    masks = np.arange(1 << L)
    bits = (masks[:, None] >> np.arange(L)[None, :]) & 1
    t = inst.ready_s[k] + idle / inst.idle_speed[k] + (bits @ inst.line_length[1:]) / inst.work_speed[k]
    prize = bits @ pi
    ok = (t <= T * (1 + 1e-12)) & (masks > 0)
    return float(max(0.0, prize[ok].max())) if ok.any() else 0.0


def cases():
    rng = np.random.default_rng(2024)
    for i in range(75):
        L, M = int(rng.integers(1, 8)), int(rng.integers(1, 4))
        kind = i % 5
        if kind == 4:  # machines at yards with ready times, metric or not
            inst = random_matrix_instance(rng, L, M, break_triangle=bool(i % 2), machines=random_machines(rng, M),
                                          yards=int(rng.integers(1, 3)), ready=float(rng.choice([0.0, 60.0])))
        elif kind == 0:
            inst = random_matrix_instance(rng, L, M, machines=random_machines(rng, M))
        elif kind == 1:
            inst = random_matrix_instance(rng, L, M, break_triangle=True, machines=random_machines(rng, M))
        elif kind == 2:
            inst = asymmetric_instance(rng, L, M)
        else:
            inst = generate_instance(lines=max(L, 2), machines=M, seed=int(rng.integers(1000)))
        yield i, inst, rng


@pytest.mark.parametrize("elementary", [True, pytest.param(False, marks=pytest.mark.slow)])  # ng-routes: 8 s
def test_exact_pricing_bounds_the_orienteering_optimum(elementary: bool) -> None:
    for i, inst, rng in cases():
        L = inst.n_lines
        pricer = Pricer(inst, is_symmetric(inst), PricingParams(ng_start=1, ng_max=3, elementary=elementary))
        for _ in range(3):
            pi = rng.uniform(0.0, 1.0, L) * (rng.random(L) < 0.8)  # some lines without prize
            k = int(rng.integers(inst.n_machines))
            full = float(route_times(inst, tuple((p, 0) for p in range(1, L + 1)))[k])
            T = rng.uniform(0.2, 1.2) * full
            opt = brute_orienteering(inst, k, pi, T)
            out = pricer.price(k, pi, -1.0, T, EXACT)
            assert out.exact
            if elementary:
                assert out.value == pytest.approx(opt, abs=1e-9), (i, L)
            else:
                assert out.value >= opt - 1e-9, (i, L)
            for r in out.routes:  # real routes: time within T, prize as claimed
                assert route_times(inst, r)[k] <= T * (1 + 1e-9)


def test_threshold_returns_only_improving_routes_and_heuristic_routes_are_feasible() -> None:
    for _i, inst, rng in cases():
        L = inst.n_lines
        pricer = Pricer(inst, is_symmetric(inst), PricingParams(ng_start=1, ng_max=3))
        pi = rng.uniform(0.0, 1.0, L)
        k = int(rng.integers(inst.n_machines))
        T = 0.7 * float(route_times(inst, tuple((p, 0) for p in range(1, L + 1)))[k])
        opt = brute_orienteering(inst, k, pi, T)
        thr = 0.5 * opt
        for level in (FAST, FULL, EXACT):
            out = pricer.price(k, pi, thr, T, level)
            assert out.exact == (level == EXACT)
            for r in out.routes:
                assert route_times(inst, r)[k] <= T * (1 + 1e-9)
                assert sum(pi[p - 1] for p, _ in r) > thr
                if level != EXACT:
                    assert len({p for p, _ in r}) == len(r)  # heuristic routes are elementary
            if level != EXACT:
                assert out.value <= opt + 1e-9
            else:
                assert out.value >= opt - 1e-9
        # a threshold at the optimum leaves nothing to report
        strict = Pricer(inst, is_symmetric(inst), PricingParams(elementary=True))
        assert strict.price(k, pi, opt + 1e-6, T, EXACT).routes == []


def test_zero_prize_closure_paths_serve_the_folded_lines() -> None:
    rng = np.random.default_rng(7)
    inst = random_matrix_instance(rng, 6, 1, break_triangle=True)
    D = inst.flat_distance
    rho = 1.7
    zero = np.array([2, 4, 5])
    C, via = zero_prize_closure(D, inst.line_length, rho, zero)
    assert (C <= D + 1e-12).all()
    for u in range(D.shape[0]):
        for v in range(D.shape[0]):
            steps = expand(via, u, v)
            assert {p for p, _ in steps} <= set(zero.tolist())
            # the cost of the expanded path equals the closure
            cost, prev = 0.0, u
            for p, e in steps:
                cost += D[prev, 2 * p + e] + rho * inst.line_length[p]
                prev = 2 * p + 1 - e
            cost += D[prev, v]
            assert cost == pytest.approx(C[u, v], rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("buckets,ng", [(3, 0), (50, 2), (3000, 5), (800, 7)])
def test_bucketed_relaxation_bounds_the_orienteering_optimum_and_its_walks_are_real(buckets: int, ng: int) -> None:
    # coarse buckets merge many walks, small neighbourhoods allow revisits: still an upper bound, only looser
    for i, inst, rng in cases():
        L = inst.n_lines
        pricer = Pricer(inst, is_symmetric(inst), PricingParams(qroute_buckets=buckets, relax_ng=ng))
        for _ in range(3):
            pi = rng.uniform(0.0, 1.0, L) * (rng.random(L) < 0.8)
            k = int(rng.integers(inst.n_machines))
            full = float(route_times(inst, tuple((p, 0) for p in range(1, L + 1)))[k])
            T = inst.ready_s[k] + rng.uniform(0.2, 1.2) * full
            opt = brute_orienteering(inst, k, pi, T)
            grid = np.linspace(0.5 * T, T, 5)
            out = pricer.relaxed(k, pi, -1.0, T, grid=grid)
            assert out.exact
            assert out.value >= opt - 1e-9, (i, L)
            for g, Tg in enumerate(grid):
                assert max(out.front[g], 0.0) >= brute_orienteering(inst, k, pi, Tg) - 1e-9, (i, g)
            assert out.front[-1] == pytest.approx(out.value) or out.value == 0.0
            for r in out.routes:  # real, elementary walks within T
                assert route_times(inst, r)[k] <= T * (1 + 1e-9)
                assert len({p for p, _ in r}) == len(r)


def test_bucketed_relaxation_is_tight_when_routes_are_single_lines() -> None:
    # a budget that fits one line but never two: the relaxation cannot revisit, its bound is the optimum
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(40):
        inst = random_matrix_instance(rng, 4, 1, machines=random_machines(rng, 1))
        pi = rng.uniform(0.1, 1.0, 4)
        one = [float(route_times(inst, ((p, e),))[0]) for p in range(1, 5) for e in (0, 1)]
        two = min(float(route_times(inst, ((p, e), (q, f)))[0]) for p in range(1, 5) for q in range(1, 5)
                  if p != q for e in (0, 1) for f in (0, 1))
        T = 0.5 * (max(one) + two) if max(one) < two else None
        if T is None:
            continue
        checked += 1
        out = Pricer(inst, is_symmetric(inst)).relaxed(0, pi, -1.0, T)
        assert out.value == pytest.approx(brute_orienteering(inst, 0, pi, T))
    assert checked >= 5


def test_a_larger_neighbourhood_never_loosens_the_relaxation_on_a_farm() -> None:
    # ng memories are nested (n nearest within n + 1 nearest): with the same buckets the bound can only fall
    inst = generate_instance(fields=1, machines=3, seed=5)
    rng = np.random.default_rng(3)
    pi = rng.uniform(0.5, 1.0, inst.n_lines)
    T = 0.4 * float(route_times(inst, tuple((p, 0) for p in range(1, inst.n_lines + 1)))[0])
    values = [Pricer(inst, True, PricingParams(qroute_buckets=400, relax_ng=ng)).relaxed(0, pi, 0.0, T).value
              for ng in (0, 2, 5)]
    exact = Pricer(inst, True, PricingParams(elementary=True)).price(0, pi, 0.0, T, EXACT, max_seconds=2.0)
    assert values[0] >= values[1] - 1e-9 >= values[2] - 2e-9
    if exact.exact:
        assert values[2] >= exact.value - 1e-9
    assert values[0] > values[2]  # revisiting neighbours pays on one field: the memory matters


@pytest.mark.slow  # 10-23 s: the default run stays under 10 minutes (make test-all runs it)
@pytest.mark.parametrize("elementary", [True, False])
def test_completion_pruning_keeps_the_exact_pricing_exact_near_the_threshold(elementary: bool) -> None:
    # the completion bound (the relaxation run backwards) prunes labels that cannot beat the threshold;
    # with thresholds just below and above the optimum the answer and the per-budget front must not change
    for i, inst, rng in cases():
        L = inst.n_lines
        on = Pricer(inst, is_symmetric(inst), PricingParams(ng_start=1, ng_max=3, elementary=elementary,
                                                            completion_ng=int(rng.integers(0, 5)),
                                                            completion_buckets=int(rng.choice([40, 300, 1200]))))
        k = int(rng.integers(inst.n_machines))
        pi = rng.uniform(0.0, 1.0, L) * (rng.random(L) < 0.9)
        full = float(route_times(inst, tuple((p, 0) for p in range(1, L + 1)))[k])
        T = rng.uniform(0.3, 1.1) * full
        grid = np.linspace(0.8 * T, T, 5)
        opts = [brute_orienteering(inst, k, pi, float(g)) for g in grid]
        opt = opts[-1]
        for u in (0.6, 0.95, 0.999, 1.001):
            thr = u * opt
            out = on.price(k, pi, thr, T, EXACT, grid=grid)
            assert out.exact
            plain = on.price(k, pi, thr, T, EXACT, grid=grid, completion=False)  # the knapsack bound alone
            if elementary:  # the same answer with and without the completion table
                assert (out.value > thr + 1e-9) == (plain.value > thr + 1e-9), (i, u)
                np.testing.assert_allclose(np.maximum(out.front, thr), np.maximum(plain.front, thr), atol=1e-9)
            if opt > thr + 1e-9:
                if elementary:
                    assert out.value == pytest.approx(opt, abs=1e-9), (i, u)
                    assert out.routes
                else:
                    assert out.value >= opt - 1e-9, (i, u)
            elif elementary:
                assert out.routes == [], (i, u)
            for g, og in enumerate(opts):  # every budget's optimum above the threshold is in the front
                if og > thr + 1e-9:
                    assert out.front[g] >= og - 1e-9, (i, u, g)


def test_an_exact_labelling_out_of_work_early_runs_again_at_its_own_rate(monkeypatch) -> None:
    # a budget from a rate far below the real one (here 2·10^4 units per second; about 2·10^7 here) runs out
    # long before the time: the labelling runs once more at the rate it measured, and is then exact
    import models.makespan.pricing as pricing

    inst = generate_instance(lines=16, machines=2, seed=1)
    pi = np.random.default_rng(1).uniform(0.5, 1.0, inst.n_lines)
    T = 0.5 * float(route_times(inst, tuple((p, 0) for p in range(1, inst.n_lines + 1)))[0])
    params = PricingParams(dynamic_ng=False, ng_start=8)  # one labelling round (dynamic ng re-learns the rate)
    reference = Pricer(inst, is_symmetric(inst), params).price(0, pi, 0.0, T, EXACT)
    assert reference.exact and reference.extensions > 400_000  # more work than the slow budget allows

    def starved():
        pr = Pricer(inst, is_symmetric(inst), params)
        pr.rate = 2e4
        return pr.price(0, pi, 0.0, T, EXACT, max_seconds=20.0)

    again = starved()
    assert again.exact and again.value == pytest.approx(reference.value, abs=1e-9)
    monkeypatch.setattr(pricing, "RETRY_FASTER", float("inf"))  # no second run: the first one proves nothing
    assert not starved().exact


@pytest.mark.slow  # 10-23 s: the default run stays under 10 minutes (make test-all runs it)
def test_a_re_pricing_round_that_runs_out_keeps_the_bound_of_the_round_before(monkeypatch) -> None:
    # dynamic ng re-prices while the best route repeats a line; when such a round overflows, the round before
    # (smaller neighbourhoods: a relaxation too) still bounds OP_k, so the call stays exact with its value
    real = Pricer._bidirectional
    calls: list = []
    overflow = {"after_first": False}

    def recording(self, *a, **kw):
        out = real(self, *a, **kw)
        calls.append(out)
        if len(calls) > 1 and overflow["after_first"]:
            return replace(out[0], value=math.inf, routes=[], exact=False), None
        return out

    monkeypatch.setattr(Pricer, "_bidirectional", recording)
    checked = 0
    for i, inst, rng in cases():
        L = inst.n_lines
        params = PricingParams(ng_start=0, ng_max=3)
        for _ in range(3):
            pi = rng.uniform(0.0, 1.0, L)
            k = int(rng.integers(inst.n_machines))
            T = rng.uniform(0.5, 1.2) * float(route_times(inst, tuple((p, 0) for p in range(1, L + 1)))[k])
            overflow["after_first"] = False
            calls.clear()
            Pricer(inst, is_symmetric(inst), params).price(k, pi, -1.0, T, EXACT)
            if len(calls) < 2:
                continue  # one round: nothing to fall back on
            first = calls[0][0]
            overflow["after_first"] = True
            calls.clear()
            out = Pricer(inst, is_symmetric(inst), params).price(k, pi, -1.0, T, EXACT)
            assert out.exact and out.ran_out and out.value == pytest.approx(first.value, abs=1e-12), i
            assert out.value >= brute_orienteering(inst, k, pi, T) - 1e-9, i
            checked += 1
    assert checked >= 5  # the fallback really ran


def test_the_labelling_tightened_by_the_relaxation_still_bounds_the_orienteering_optimum() -> None:
    # the minimum of two upper bounds of one OP_k (value and front): never below the brute-force optimum
    tighter = 0
    for i, inst, rng in cases():
        L = inst.n_lines
        pricer = Pricer(inst, is_symmetric(inst), PricingParams(ng_start=0, ng_max=1, relax_ng=0,
                                                                qroute_buckets=20))
        pi = rng.uniform(0.0, 1.0, L)
        k = int(rng.integers(inst.n_machines))
        T = rng.uniform(0.3, 1.2) * float(route_times(inst, tuple((p, 0) for p in range(1, L + 1)))[k])
        grid = np.linspace(0.8 * T, T, 5)
        a = pricer.price(k, pi, 0.0, T, EXACT, grid=grid)
        b = pricer.relaxed(k, pi, 0.0, T, grid=grid)
        both = a.tightened(b)
        assert both.value <= min(a.value, b.value) + 1e-12
        tighter += both.value < max(a.value, b.value) - 1e-9
        for g, Tg in enumerate(grid):
            opt = brute_orienteering(inst, k, pi, float(Tg))
            assert both.front[g] == min(a.front[g], b.front[g])
            if opt > 1e-9:
                assert both.front[g] >= opt - 1e-9, (i, g)
        assert both.value >= brute_orienteering(inst, k, pi, T) - 1e-9, i
    assert tighter > 0  # the two bounds differ somewhere


def test_the_kernels_as_plain_python_price_exactly_as_compiled(monkeypatch) -> None:
    """Issue 30: every kernel of the pricing also runs as plain Python (``NUMBA_DISABLE_JIT=1``, no numba) with the
    compiled results, on machines at yards (starting and ending at one, or ending at another) with ready times."""
    import models.makespan.pricing as pricing
    from instances import compiled

    if not compiled.AVAILABLE:
        pytest.skip("kernels not compiled: nothing to compare")
    rng = np.random.default_rng(30)
    runs = []
    for i in range(4):
        L, M = 5 + i % 2, 2
        base = random_matrix_instance(rng, L, M, break_triangle=bool(i % 2), machines=random_machines(rng, M),
                                      yards=2, ready=40.0)
        m0, m1 = base.machines
        inst = Instance("yards", base.line_length, base.distance,
                        (m0.replace(start=L + 1, end=L + 1), m1.replace(end=L + 2)))
        for k in range(M):
            pi = rng.uniform(0.0, 1.0, L) * (rng.random(L) < 0.8)
            full = float(route_times(inst, tuple((p, 0) for p in range(1, L + 1)))[k])
            T = inst.ready_s[k] + 0.6 * full
            runs.append((inst, k, pi, T, np.linspace(0.5 * T, T, 4)))
    small = PricingParams(ng_start=1, ng_max=3, qroute_buckets=60, completion_buckets=60)

    def outcomes() -> list:
        out = []
        for inst, k, pi, T, grid in runs:
            pricer = Pricer(inst, is_symmetric(inst), small)
            out += [pricer.price(k, pi, 0.1, T, FAST), pricer.price(k, pi, 0.1, T, FULL),
                    pricer.price(k, pi, 0.1, T, EXACT, grid=grid), pricer.relaxed(k, pi, 0.1, T, grid=grid)]
        return out

    want = outcomes()
    for name, value in list(vars(pricing).items()):
        if compiled.is_compiled(value):
            monkeypatch.setattr(pricing, name, value.py_func)
    assert not compiled.is_compiled(pricing._label)
    got = outcomes()
    assert any(o.routes for o in want)
    for a, b in zip(want, got):
        assert (b.value, b.routes, b.exact, b.labels, b.extensions) == (a.value, a.routes, a.exact, a.labels,
                                                                         a.extensions)
        assert (a.front is None and b.front is None) or np.array_equal(a.front, b.front)
