"""The one evaluator: the paper's formulas by hand, and its four implementations held to the scalar one.

The hand example is :func:`tests.helpers.hand_instance`.
"""

from __future__ import annotations

import numpy as np
import pytest

from heuristics import kernels
from heuristics.chromosome import machine_of
from heuristics.fasteval import population_objective, population_values
from instances.evaluate import batch_evaluate, batch_machine_totals, batch_objective, evaluate, route_idle, score
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.objectives import OBJECTIVES
from instances.solution import Solution


# -- the formulas by hand ---------------------------------------------------------------------
def test_plan_a_one_machine_does_both_lines(hand):
    sol = Solution([[(1, 0), (2, 1)], []])
    ev = evaluate(hand, sol)
    # M1: O->1a 10, across line 1 to 1b, 1b->2b 5, across line 2 to 2a, 2a->O 20
    # s1 = 35, w1 = 150, t1 = 35/5 + 150/2 = 7 + 75 = 82
    # c1 = 7 * 0.004 + 75 * 0.01 = 0.028 + 0.75 = 0.778 ; M2 stays home: 0
    assert ev.idle.tolist() == pytest.approx([35.0, 0.0])
    assert ev.work.tolist() == pytest.approx([150.0, 0.0])
    assert ev.time.tolist() == pytest.approx([82.0, 0.0])
    assert ev.fuel.tolist() == pytest.approx([0.778, 0.0])
    assert ev.values == pytest.approx({"distance": 35.0, "time": 82.0, "fuel": 0.778})


def test_plan_b_each_machine_one_line(hand):
    sol = Solution([[(2, 0)], [(1, 1)]])
    ev = evaluate(hand, sol)
    # M1: O->2a 20, leaves at 2b, 2b->O 40: s1 = 60, w1 = 50
    #     t1 = 60/5 + 50/2 = 12 + 25 = 37, c1 = 12*0.004 + 25*0.01 = 0.298
    # M2: O->1b 30, leaves at 1a, 1a->O 10: s2 = 40, w2 = 100
    #     t2 = 40/4 + 100/1 = 10 + 100 = 110, c2 = 10*0.005 + 100*0.008 = 0.85
    assert ev.idle.tolist() == pytest.approx([60.0, 40.0])
    assert ev.time.tolist() == pytest.approx([37.0, 110.0])
    assert ev.fuel.tolist() == pytest.approx([0.298, 0.85])
    # s_P = 100, t_P = max(37, 110) = 110, c_P = 1.148
    assert ev.values == pytest.approx({"distance": 100.0, "time": 110.0, "fuel": 1.148})
    batch = batch_evaluate(hand, [[2, 1]], [[0, 1]], [[1]])
    assert batch[0].tolist() == pytest.approx([100.0, 110.0, 1.148], rel=1e-12)
    assert score(hand, sol).values == ev.values and score(hand, sol).instance == hand.name


def test_route_idle_by_hand(hand):
    # (2,0),(1,1): O->2a 20, 2b->1b 5, 1a->O 10 = 35
    assert route_idle(hand, [(2, 0), (1, 1)]) == pytest.approx(35.0)
    # (1,1),(2,1): O->1b 30, 1a->2b 25, 2a->O 20 = 75
    assert route_idle(hand, [(1, 1), (2, 1)]) == pytest.approx(75.0)
    assert route_idle(hand, []) == 0.0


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


# -- one formula, four speeds -------------------------------------------------------------------
def random_chromosomes(rng, P, L, M):
    """P random plans; a quarter each with the first machine, the last machine, or all but the
    first staying home (cuts at 0, at L, repeated)."""
    lines = np.stack([rng.permutation(np.arange(1, L + 1)) for _ in range(P)])
    ents = rng.integers(0, 2, (P, L))
    cuts = np.sort(rng.integers(0, L + 1, (P, M - 1)), axis=1)
    if M > 1:
        cuts[: P // 4, 0] = 0
        cuts[P // 4 : P // 2, -1] = L
        cuts[P // 2 : 3 * P // 4] = cuts[P // 2 : 3 * P // 4, :1]
    return lines.astype(np.int64), ents.astype(np.int64), cuts.astype(np.int64)


def formula_values(inst, routes) -> list[float]:
    """(s_P, t_P, c_P) straight from the formulas (the paper's, with each machine's start, end and
    ready time), in plain Python."""
    d, ll = inst.distance, inst.line_length
    idle, times, fuel = 0.0, [0.0], 0.0
    routes = list(routes) + [()] * (inst.n_machines - len(routes))
    for k, r in enumerate(routes):
        m = inst.machines[k]
        if not r:
            s = 0.0 if m.start == m.end else d[m.start, m.end, 0, 0]
            w = 0.0
        else:
            s = d[m.start, r[0][0], 0, r[0][1]] + sum(d[p, q, 1 - e, f] for (p, e), (q, f) in zip(r[:-1], r[1:]))
            s += d[r[-1][0], m.end, 1 - r[-1][1], 0]
            w = sum(ll[p] for p, _ in r)
        idle += s
        times.append(m.ready_s + s / m.idle_speed + w / m.work_speed)
        fuel += s / m.idle_speed * m.idle_fuel + w / m.work_speed * m.work_fuel
    return [idle, max(times), fuel]


def _scalar(inst, lines, ents, cuts):
    """The scalar evaluator on the plans with their trailing home-staying machines left out."""
    out = []
    for p in range(len(lines)):
        routes = list(Solution.from_chromosome(lines[p], ents[p], cuts[p]).routes)
        while routes and not routes[-1]:
            routes.pop()
        ev = evaluate(inst, Solution(tuple(routes)))
        out.append([ev.values[o] for o in OBJECTIVES])
    return np.array(out)


def _batch(inst, lines, ents, cuts):
    batch = batch_evaluate(inst, lines, ents, cuts)
    for k, o in enumerate(OBJECTIVES):
        assert np.array_equal(batch_objective(inst, lines, ents, cuts, o), batch[:, k])
    return batch


def _fasteval(inst, lines, ents, cuts):
    vals = population_values(inst, lines, ents, cuts)
    mach = machine_of(cuts, inst.n_lines)
    for k, o in enumerate(OBJECTIVES):  # with the machine of each position given, as OGA does
        np.testing.assert_allclose(population_objective(inst, lines, ents, cuts, o, mach), vals[:, k],
                                   rtol=1e-12, atol=0)
    assert np.array_equal(population_objective(inst, lines, ents, cuts, "t"), vals[:, 1])  # an alias
    return vals


def _kernel(inst, lines, ents, cuts):
    if not kernels.AVAILABLE:
        pytest.skip("numba not installed")
    return np.stack([kernels.objective_rows(lines, ents, cuts, *kernels.profile_args(inst), inst.line_length,
                                            inst.idle_speed, inst.work_speed, inst.idle_fuel, inst.work_fuel,
                                            *kernels.placement(inst), which)
                     for which in range(3)], axis=1)


IMPLEMENTATIONS = {"scalar": _scalar, "batch": _batch, "fasteval": _fasteval, "kernel": _kernel}
#: (L, M, broken triangle, yards); yards > 0 also draws ready times, "ready" only ready times
CASES = [(1, 1, False, 0), (5, 1, False, 0), (1, 3, False, 0), (3, 6, True, 0), (7, 3, True, 0), (12, 4, False, 0),
         (20, 6, True, 0), (40, 5, False, 0), ("farm", 4, False, 0),
         (1, 1, False, 1), (1, 3, False, 2), (5, 1, True, 2), (7, 3, True, 3), (12, 4, False, 1), (20, 6, True, 4),
         (6, 3, False, "ready"), ("farm", 4, False, 2)]


def _case_id(c) -> str:
    return f"L{c[0]}-M{c[1]}{'-broken' if c[2] else ''}" + (f"-yards{c[3]}" if c[3] else "")


def placed(rng, inst, yards):
    """``inst`` with ``yards`` random yard points and its machines at random yards and ready times."""
    from instances.instance import Instance

    Y = 0 if yards == "ready" else yards
    n = inst.n_lines + 1
    if Y:
        pts = rng.uniform(0, 100, (Y, 2))
        # a yard is as far from everything as its distance to the depot plus a random detour (any d)
        extra = rng.uniform(0, 60, (Y, n, 2))
        d = np.zeros((n + Y, n + Y, 2, 2))
        d[:n, :n] = inst.distance
        base = inst.distance[0, :, 0, :]  # (n, 2) from the depot
        for y in range(Y):
            row = base + extra[y]  # (n, 2): to entrance b of node j
            row[0, 1] = row[0, 0]  # the depot is one point too
            d[n + y, :n] = row[:, None, :]  # the yard's two entrances are one point
            d[:n, n + y] = row[:, :, None]
            for z in range(Y):
                d[n + y, n + z] = 0.0 if y == z else float(np.linalg.norm(pts[y] - pts[z]))
        inst = Instance(inst.name, inst.line_length, d, inst.machines, inst.line_field, inst.line_rank,
                        inst.farm)
    nodes = np.r_[0, np.arange(n, n + Y)]
    fleet = tuple(m.replace(start=int(rng.choice(nodes)), end=int(rng.choice(nodes)),
                            ready_s=float(rng.uniform(0, 300))) for m in inst.machines)
    return inst.with_machines(fleet)


@pytest.mark.parametrize("L,M,bt,yards", CASES, ids=[_case_id(c) for c in CASES])
@pytest.mark.parametrize("impl", list(IMPLEMENTATIONS))
def test_every_implementation_agrees_with_the_scalar_evaluator(impl, L, M, bt, yards):
    """All three objectives of 200 random plans (heterogeneous fleets, empty routes, machines
    that stay home, non-metric d; machines at yards with ready times) to 1e-9 relative of
    :func:`instances.evaluate.evaluate`."""
    rng = np.random.default_rng([M, 0 if L == "farm" else L, 0 if not yards else 7])
    if L == "farm":
        inst = generate_instance(fields=2, machines=M, seed=5)
        L = inst.n_lines
    else:
        inst = random_matrix_instance(rng, L, M, break_triangle=bt)
    if yards:
        inst = placed(rng, inst, yards)
        assert not inst.paper_case
    P = 200
    lines, ents, cuts = random_chromosomes(rng, P, L, M)
    want = np.empty((P, 3))
    home = 0
    for p in range(P):
        sol = Solution.from_chromosome(lines[p], ents[p], cuts[p])
        assert len(sol.routes) == M
        home += sum(1 for r in sol.routes if not r)
        ev = evaluate(inst, sol)
        want[p] = [ev.values[o] for o in OBJECTIVES]
        if impl == "scalar":  # the scalar evaluator itself against the formulas written out
            np.testing.assert_allclose(want[p], formula_values(inst, sol.routes), rtol=1e-12, atol=0)
    if M > 1:
        assert home > 0  # machines that stay home were exercised
    got = IMPLEMENTATIONS[impl](inst, lines, ents, cuts)
    assert got.shape == (P, 3)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=0)


@pytest.mark.parametrize("L,M,bt,yards", [(1, 3, False, 0), (7, 3, True, 0), (20, 6, True, 0), (7, 3, True, 2),
                                          (1, 3, False, 1)])
def test_batch_machine_totals_are_the_scalar_per_machine_values(L, M, bt, yards):
    rng = np.random.default_rng(L * 100 + M)
    inst = random_matrix_instance(rng, L, M, break_triangle=bt)
    if yards:
        inst = placed(rng, inst, yards)
    lines, ents, cuts = random_chromosomes(rng, 100, L, M)
    idle, work = batch_machine_totals(inst, lines, ents, cuts)
    for p in range(100):
        ev = evaluate(inst, Solution.from_chromosome(lines[p], ents[p], cuts[p]))
        np.testing.assert_allclose(idle[p], ev.idle, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(work[p], ev.work, rtol=1e-9, atol=1e-12)
