"""The compiled kernels of the memetic search: twins of the numpy reference, a consistent local search."""

from __future__ import annotations

import numpy as np
import pytest

from heuristics import memetic_kernels as mk
from heuristics.memetic import kernel_machines
from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.objectives import OBJECTIVES
from instances.plans.segments import optimal_entrances, piece_idle
from instances.plans.split import optimal_split
from instances.solution import Solution
from tests.helpers import asymmetric


def cases(n: int, max_lines: int = 9):
    out = []
    for seed in range(n):
        rng = np.random.default_rng(seed)
        L = int(rng.integers(1, max_lines + 1))
        M = int(rng.integers(1, 6))
        kind = seed % 4
        if kind == 0:
            inst = generate_instance(lines=L, machines=M, seed=seed)
        elif kind == 1:
            inst = random_matrix_instance(rng, L, M, break_triangle=True)
        elif kind == 2:
            inst = asymmetric(rng, L, M)
        else:  # yards and ready times, metric or not
            inst = random_matrix_instance(rng, L, M, break_triangle=bool(seed % 8 == 7),
                                          yards=int(rng.integers(1, 4)), ready=150.0)
        out.append((inst, rng.permutation(np.arange(1, L + 1)).astype(np.int64)))
    return out


def fleet(inst, objective):
    km = kernel_machines(inst, objective)
    return km.alpha, km.beta, km.off, km.em, km.node


@pytest.mark.parametrize("seed", range(16))
def test_route_entrances_and_piece_table_match_the_reference(seed):
    for inst, tour in cases(4, 10)[seed % 4:seed % 4 + 1] + [(c[0], c[1]) for c in cases(16)[seed:seed + 1]]:
        D = np.array(inst.flat_distance)
        for k in [None, *range(inst.n_machines)]:
            sn, en = (0, 0) if k is None else (int(inst.start_node[k]), int(inst.end_node[k]))
            ent, idle = mk.route_entrances(tour, D, sn, en)
            steps, want = optimal_entrances(inst, tour.tolist(), k)
            assert idle == pytest.approx(want, rel=1e-12)
            assert list(zip(tour.tolist(), ent.tolist())) == steps
            table = mk.piece_idle_table(tour, D, sn, en)
            ref = piece_idle(inst, tour.tolist(), k)
            np.fill_diagonal(ref, 0.0)  # the kernels price an empty piece in the split
            np.testing.assert_allclose(table, ref, rtol=1e-12)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_split_kernels_match_the_reference(objective):
    for inst, tour in cases(40):
        km = kernel_machines(inst, objective)
        members, counts = km.members, km.counts
        D, ll = np.array(inst.flat_distance), np.array(inst.line_length)
        pieces, value = mk.split_types(tour, D[None], ll, *fleet(inst, objective), members, counts, objective == "time")
        ref = optimal_split(inst, tour.tolist(), objective)
        assert value == pytest.approx(ref.value, rel=1e-9, abs=1e-12)
        routes = [mk.route_entrances(tour[a:b], D, km.node[k, mk.START], km.node[k, mk.END])[0]
                  for k, (a, b) in enumerate(pieces)]
        plan = Solution(tuple(tuple(zip(tour[a:b].tolist(), e.tolist())) for (a, b), e in zip(pieces, routes)))
        assert evaluate(inst, plan).value(objective) == pytest.approx(value, rel=1e-9, abs=1e-12)
        # one machine order: never better than the exact split, equal to the reference for that order
        order = np.arange(inst.n_machines, dtype=np.int64)[::-1].copy()
        p_order, v_order = mk.split_order(tour, D[None], ll, *fleet(inst, objective), order, objective == "time")
        assert v_order >= value * (1 - 1e-12) - 1e-12
        routes = [mk.route_entrances(tour[a:b], D, km.node[k, mk.START], km.node[k, mk.END])[0]
                  for k, (a, b) in enumerate(p_order)]
        plan = Solution(tuple(tuple(zip(tour[a:b].tolist(), e.tolist())) for (a, b), e in zip(p_order, routes)))
        assert evaluate(inst, plan).value(objective) == pytest.approx(v_order, rel=1e-9, abs=1e-12)


def run_local_search(inst, objective, tour, window=100, seed=0):
    alpha, beta, off, em, node = fleet(inst, objective)
    S, WS = mk.new_state(inst.n_lines, inst.n_machines, np.array(inst.flat_distance),
                         np.array(inst.line_length), alpha, beta, inst.line_field, off, em, node)
    order = np.arange(inst.n_machines, dtype=np.int64)
    pieces, start = mk.split_order(tour, *mk.split_args(S), order, objective == "time")
    mk.load_routes(pieces, tour, S)
    L = inst.n_lines
    G = min(8, L - 1)
    neigh = np.full((L + 1, max(G, 1)), -1, np.int64)
    rng = np.random.default_rng(seed)
    for u in range(1, L + 1):
        others = [v for v in range(1, L + 1) if v != u]
        if G > 0:
            neigh[u, :G] = rng.permutation(others)[:G]
    assert mk.local_search(rng.permutation(np.arange(1, L + 1)).astype(np.int64), neigh, window, S, WS,
                           1e-9, objective == "time", 10 ** 9)
    routes = [S[mk.SEQ][r, 1:S[mk.RLEN][r] + 1].copy() for r in range(inst.n_machines)]
    ends = [(node[k, mk.START], node[k, mk.END]) for k in range(inst.n_machines)]
    plan = Solution(tuple(tuple(zip(x.tolist(), mk.route_entrances(x, S[mk.DIST][0], *ends[k])[0].tolist()))
                          for k, x in enumerate(routes)))
    return S, plan, start


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_local_search_scores_every_move_exactly_and_only_improves(objective):
    """counter[MISMATCHES] == 0: every applied move's O(1) score equals the recomputed route costs;
    the final state is the evaluator's value of its plan, never worse than the start."""
    for inst, tour in cases(60, max_lines=14):
        S, plan, start = run_local_search(inst, objective, tour)
        assert S[mk.COUNTER][mk.MISMATCHES] == 0
        ev = evaluate(inst, plan)
        costs = S[mk.RC][:, mk.COST]
        value = costs.max() if objective == "time" else costs.sum()
        assert ev.value(objective) == pytest.approx(value, rel=1e-9, abs=1e-9)
        assert value <= start * (1 + 1e-12) + 1e-12


def test_local_search_on_a_paper_size_farm_with_a_short_window():
    inst = generate_instance(fields=3, machines=5, seed=11)
    tour = np.random.default_rng(0).permutation(np.arange(1, inst.n_lines + 1)).astype(np.int64)
    for objective in OBJECTIVES:
        S, plan, start = run_local_search(inst, objective, tour, window=5)
        assert S[mk.COUNTER][mk.MISMATCHES] == 0
        assert evaluate(inst, plan).value(objective) < start


def test_interpreted_copy_gives_the_same_results():
    inst = asymmetric(np.random.default_rng(4), 6, 3)
    tour = np.arange(1, 7, dtype=np.int64)
    py = mk.interpreted()
    assert not py.AVAILABLE and py is mk.interpreted()
    D, ll = np.array(inst.flat_distance), np.array(inst.line_length)
    km = kernel_machines(inst, "time")
    a = mk.split_types(tour, D[None], ll, *fleet(inst, "time"), km.members, km.counts, True)
    b = py.split_types(tour, D[None], ll, *fleet(inst, "time"), km.members, km.counts, True)
    assert a[1] == b[1] and np.array_equal(a[0], b[0])


def test_long_segments_are_scored_by_an_upper_bound_exact_for_short_ones():
    """seg_ext (inner directions kept) never beats the exact extension and equals it for 1-2 lines;
    on a route whose directions are optimal it is exact for the segment as it is driven now."""
    for inst, tour in cases(20, max_lines=14):
        if not inst.paper_case:
            continue
        alpha, beta = fleet(inst, "distance")[:2]
        S, WS = mk.new_state(inst.n_lines, 1, np.array(inst.flat_distance), np.array(inst.line_length),
                             alpha[:1], beta[:1], inst.line_field)
        pieces = np.array([[0, tour.size]], np.int64)
        mk.load_routes(pieces, tour, S)
        seq, V, D, dirs, fcum, rcum = S[mk.SEQ], S[mk.VEC][0], S[mk.DIST][0], S[mk.DIRS], S[mk.FCUM][0], S[mk.RCUM][0]
        n = tour.size
        # the fixed-direction legs add up to the optimal idle
        assert fcum[0, n + 1] == pytest.approx(S[mk.RC][0, mk.IDLE], rel=1e-12)
        for s in range(1, n + 1):
            for e in range(s, n + 1):
                for rev in (0, 1):
                    h = (V[mk.PRE, 0, s - 1, 0], V[mk.PRE, 0, s - 1, 1], seq[0, s - 1])
                    exact = mk.chain_ext(*h, seq, 0, s, e, rev, D)
                    bound = mk.seg_ext(*h, 0, s, e, rev, seq, dirs, fcum, rcum, D)
                    assert exact[2] == bound[2]
                    assert bound[0] >= exact[0] - 1e-9 and bound[1] >= exact[1] - 1e-9
                    if e - s < 2:
                        assert bound[:2] == pytest.approx(exact[:2], rel=1e-12)
                # the segment as driven now, closed with the rest of the route: the route's idle
                h = (V[mk.PRE, 0, s - 1, 0], V[mk.PRE, 0, s - 1, 1], seq[0, s - 1])
                b = mk.seg_ext(*h, 0, s, e, 0, seq, dirs, fcum, rcum, D)
                total = mk.join(b[0], b[1], b[2], V[mk.SUF, 0, e + 1, 0], V[mk.SUF, 0, e + 1, 1], seq[0, e + 1], D)
                assert total == pytest.approx(S[mk.RC][0, mk.IDLE], rel=1e-9)


def test_field_blocks():
    inst = generate_instance(fields=3, machines=2, seed=1)
    lines = np.arange(1, inst.n_lines + 1, dtype=np.int64)  # field by field
    alpha, beta = fleet(inst, "time")[:2]
    S, _ = mk.new_state(inst.n_lines, 2, np.array(inst.flat_distance), np.array(inst.line_length), alpha, beta,
                        inst.line_field)
    mk.load_routes(np.array([[0, inst.n_lines], [0, 0]], np.int64), lines, S)
    bst, ben = S[mk.BST], S[mk.BEN]
    for i in range(1, inst.n_lines + 1):
        f = inst.line_field[lines[i - 1]]
        block = np.flatnonzero(inst.line_field[lines] == f) + 1
        assert (bst[0, i], ben[0, i]) == (block.min(), block.max())


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_bounded_pricing_is_exact_or_rejects_only_dearer_routes(objective):
    """The early stop of a capacitated move's pricing (stage): a route's cost without stops is a lower bound of
    its cost with them where no leg through a site is shorter (LBOK), and the bounded programme returns the
    exact cost unless that cost exceeds the limit (inf then, up to rounding), from a full scan or resumed after
    kept lines."""
    from instances.generate.random_matrix import tiny_capacity_instance
    from tests.helpers import capacitated_state

    K = mk.interpreted()  # the same code as the compiled kernels, without compiling these entry points
    checked = stopped = 0
    for seed in range(24):
        inst = tiny_capacity_instance(seed)
        km, S, _ = capacitated_state(K, inst, objective)
        rng = np.random.default_rng(seed)
        tour = rng.permutation(np.arange(1, inst.n_lines + 1)).astype(np.int64)
        pieces, _ = K.split_types_cap(tour, *K.split_args_cap(S), km.members, km.counts, objective == "time")
        K.load_routes(pieces, tour, S)
        seq, rlen, buf, tail = S[K.SEQ], S[K.RLEN], S[K.BUF], S[K.TAIL][0]
        for k in range(inst.n_machines):
            for _ in range(4):
                keep = int(rng.integers(0, rlen[k] + 1))
                rest = [x for x in rng.permutation(np.arange(1, inst.n_lines + 1)) if x not in seq[k, 1:keep + 1]]
                lines = list(seq[k, 1:keep + 1]) + rest[:int(rng.integers(0, len(rest) + 1))]
                n = len(lines)
                buf[0, 1:n + 1] = lines
                exact = K.cap_cost(buf, 0, n, k, S, 0)
                if S[K.LBOK][k] == 0 or exact == np.inf:
                    continue
                lb = K.nostop_tail(buf, 0, n, k, S, tail)
                assert lb <= exact + 1e-9 * (abs(exact) + 1)
                for limit in (lb - 1.0, 0.5 * (lb + exact), exact * (1 - 1e-6) - 1e-6, exact, np.inf):
                    cost, rows = K.cap_cost_bounded(buf, 0, n, k, S, keep, tail, limit)
                    assert 0 <= rows <= n - keep
                    checked += 1
                    if cost == np.inf:
                        stopped += 1
                        assert exact > limit - 1e-12 * (abs(limit) + 1)  # up to rounding (stage adds a margin)
                    else:
                        assert cost == exact and rows == n - keep
    assert checked > 200 and stopped > 20
