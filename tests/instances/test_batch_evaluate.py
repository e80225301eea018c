"""Scalar and batch evaluators agree on many random plans (to 1e-9 relative)."""

from __future__ import annotations

import numpy as np
import pytest

from instances.evaluate import batch_evaluate, batch_machine_totals, batch_objective, evaluate
from instances.objectives import OBJECTIVES
from instances.random_matrix import random_matrix_instance
from instances.solution import Solution


def random_chromosomes(rng, P, L, M):
    lines = np.stack([rng.permutation(np.arange(1, L + 1)) for _ in range(P)])
    ents = rng.integers(0, 2, (P, L))
    cuts = np.sort(rng.integers(0, L + 1, (P, M - 1)), axis=1)
    # force some empty routes: repeated cuts and cuts at 0 and L
    if M > 1:
        cuts[: P // 4, 0] = 0
        cuts[P // 4 : P // 2, -1] = L
        cuts[P // 2 : 3 * P // 4] = cuts[P // 2 : 3 * P // 4, :1]
    return lines, ents, cuts


@pytest.mark.parametrize("L,M,bt", [(1, 1, False), (5, 1, False), (1, 3, False), (7, 3, True),
                                    (12, 4, False), (20, 6, True), (40, 5, False)])
def test_scalar_and_batch_agree(L, M, bt):
    rng = np.random.default_rng(L * 100 + M)
    inst = random_matrix_instance(rng, L, M, break_triangle=bt)
    P = 200
    lines, ents, cuts = random_chromosomes(rng, P, L, M)
    batch = batch_evaluate(inst, lines, ents, cuts)
    idle, work = batch_machine_totals(inst, lines, ents, cuts)
    n_empty = 0
    for p in range(P):
        sol = Solution.from_chromosome(lines[p], ents[p], cuts[p])
        assert len(sol.routes) == M
        n_empty += sum(1 for r in sol.routes if not r)
        ev = evaluate(inst, sol)
        want = [ev.values[o] for o in OBJECTIVES]
        np.testing.assert_allclose(batch[p], want, rtol=1e-9, atol=0)
        np.testing.assert_allclose(idle[p], ev.idle, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(work[p], ev.work, rtol=1e-9, atol=1e-12)
        # round trip of the chromosome encoding
        back = sol.to_chromosome()
        assert np.array_equal(back[0], lines[p]) and np.array_equal(back[1], ents[p])
        assert np.array_equal(back[2], cuts[p])
    if M > 1:
        assert n_empty > 0  # empty routes were exercised
    for k, o in enumerate(OBJECTIVES):
        assert np.array_equal(batch_objective(inst, lines, ents, cuts, o), batch[:, k])


def test_empty_routes_cost_nothing():
    rng = np.random.default_rng(5)
    inst = random_matrix_instance(rng, 4, 3)
    sol = Solution([[], [(3, 1), (1, 0), (2, 1), (4, 0)], []])
    ev = evaluate(inst, sol)
    assert ev.idle[0] == ev.idle[2] == ev.time[0] == ev.fuel[2] == 0.0
    assert ev.values["time"] == pytest.approx(ev.time[1])
    # fewer routes than machines: the missing machines stay home too
    short = evaluate(inst, Solution([[], [(3, 1), (1, 0), (2, 1), (4, 0)]]))
    assert short.values == pytest.approx(ev.values)


def test_objectives_match_formulas_per_machine():
    rng = np.random.default_rng(9)
    inst = random_matrix_instance(rng, 6, 3)
    sol = Solution([[(1, 0), (2, 1)], [(3, 0)], [(4, 1), (5, 1), (6, 0)]])
    ev = evaluate(inst, sol)
    d, ll = inst.distance, inst.line_length
    for k, r in enumerate(sol.routes):
        s = d[0, r[0][0], 0, r[0][1]] + d[r[-1][0], 0, 1 - r[-1][1], 0]
        s += sum(d[p, q, 1 - e, f] for (p, e), (q, f) in zip(r[:-1], r[1:]))
        w = sum(ll[p] for p, _ in r)
        m = inst.machines[k]
        assert ev.idle[k] == pytest.approx(s)
        assert ev.time[k] == pytest.approx(s / m.idle_speed + w / m.work_speed)
        assert ev.fuel[k] == pytest.approx(s / m.idle_speed * m.idle_fuel + w / m.work_speed * m.work_fuel)
    assert ev.values["distance"] == pytest.approx(ev.idle.sum())
    assert ev.values["time"] == pytest.approx(ev.time.max())
    assert ev.values["fuel"] == pytest.approx(ev.fuel.sum())
