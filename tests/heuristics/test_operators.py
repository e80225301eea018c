"""OGA's operators on hand-made chromosomes (exact arrays) and on random populations."""

from __future__ import annotations

import numpy as np
import pytest

from heuristics import operators as op
from heuristics.chromosome import machine_of, random_population
from instances.generate.random_matrix import random_matrix_instance
from tests.helpers import assert_population_ok, reference_greedy, two_rows_instance

# T = (3,0) (1,1) | (4,1) (2,0) (5,1): machine 0 serves [3, 1], machine 1 serves [4, 2, 5]
LINES = np.array([3, 1, 4, 2, 5])
ENT = np.array([0, 1, 1, 0, 1])
CUTS = np.array([2])


def eq(a, b):
    return np.array_equal(np.asarray(a), np.asarray(b))


def test_local_inversion():
    li, en = op.local_inversion(LINES, ENT, 1, 3)
    assert eq(li, [3, 2, 4, 1, 5]) and eq(en, [0, 0, 1, 1, 1])
    li, en = op.local_inversion(LINES, ENT, 3, 1)  # order of i, j does not matter
    assert eq(li, [3, 2, 4, 1, 5])
    li, en = op.local_inversion(LINES, ENT, 2, 2)
    assert eq(li, LINES) and eq(en, ENT)
    li, en = op.local_inversion(LINES, ENT, 0, 4)
    assert eq(li, LINES[::-1]) and eq(en, ENT[::-1])


def test_inter_group_exchange():
    li, en = op.inter_group_exchange(LINES, ENT, 0, 4)
    assert eq(li, [5, 1, 4, 2, 3]) and eq(en, [1, 1, 1, 0, 0])
    assert eq(LINES, [3, 1, 4, 2, 5])  # input untouched


@pytest.mark.parametrize("i, k, q, lines, ent, cuts", [
    (0, 1, 1, [1, 4, 3, 2, 5], [1, 1, 0, 0, 1], [1]),  # 3 into machine 1 after 4
    (0, 1, 3, [1, 4, 2, 5, 3], [1, 1, 0, 1, 0], [1]),  # 3 to the end of machine 1
    (3, 0, 0, [2, 3, 1, 4, 5], [0, 0, 1, 1, 1], [3]),  # 2 to the front of machine 0
    (4, 0, 2, [3, 1, 5, 4, 2], [0, 1, 1, 1, 0], [3]),  # 5 to the end of machine 0
    (1, 0, 0, [3, 1, 4, 2, 5], [0, 1, 1, 0, 1], [2]),  # same machine: unchanged
])
def test_inter_group_transfer(i, k, q, lines, ent, cuts):
    li, en, cu = op.inter_group_transfer(LINES, ENT, CUTS, i, k, q)
    assert eq(li, lines) and eq(en, ent) and eq(cu, cuts)


def test_inter_group_transfer_three_machines_and_empty_target():
    # machines: [3] | [] | [1, 4, 2, 5]
    li, en, cu = op.inter_group_transfer(LINES, ENT, [1, 1], 3, 1, 0)
    assert eq(li, [3, 2, 1, 4, 5]) and eq(cu, [1, 2])
    li, en, cu = op.inter_group_transfer(LINES, ENT, [1, 1], 0, 2, 4)
    assert eq(li, [1, 4, 2, 5, 3]) and eq(cu, [0, 0])


def test_entrance_inversion():
    assert eq(op.entrance_inversion(ENT, CUTS, 1), [0, 1, 0, 1, 0])
    assert eq(op.entrance_inversion(ENT, CUTS, 0), [1, 0, 1, 0, 1])
    assert eq(op.entrance_inversion(ENT, CUTS, -1), ENT)


# fields: lines 1-3 in field 0 (ranks 0, 1, 2), lines 4-6 in field 1 (ranks 0, 1, 2)
FIELD = np.array([-1, 0, 0, 0, 1, 1, 1])
RANK = np.array([0, 0, 1, 2, 0, 1, 2])


def test_intra_group_sort_descending_run():
    # machine 0 = [3, 1, 2 | 5], machine 1 = [6, 4]
    lines, ent, cuts = [3, 1, 2, 5, 6, 4], [1, 0, 0, 0, 1, 1], [4]
    li, en = op.intra_group_sort(lines, ent, cuts, FIELD, RANK, 0)
    # run [3, 1, 2]: first rank 2 > last rank 1 -> descending; entrances alternate from 1
    assert eq(li, [3, 2, 1, 5, 6, 4]) and eq(en, [1, 0, 1, 0, 1, 1])
    li, en = op.intra_group_sort(lines, ent, cuts, FIELD, RANK, 1)
    assert eq(li, lines) and eq(en, [1, 0, 0, 0, 1, 0])


def test_intra_group_sort_ascending_and_separate_runs():
    # one machine: runs [1, 3] (field 0), [6, 4] (field 1), [2] (field 0), [5] (field 1)
    lines, ent, cuts = [1, 3, 6, 4, 2, 5], [1, 1, 0, 0, 1, 1], []
    li, en = op.intra_group_sort(lines, ent, cuts, FIELD, RANK, 0)
    # runs: [1, 3] asc (kept), [6, 4] desc (kept, ent 0,1), [2] alone, [5] alone
    assert eq(li, [1, 3, 6, 4, 2, 5]) and eq(en, [1, 0, 0, 1, 1, 1])
    li, en = op.intra_group_sort([2, 3, 1], [0, 0, 0], [], FIELD, RANK, 0)
    assert eq(li, [3, 2, 1]) and eq(en, [0, 1, 0])  # first rank 1 > last rank 0: descending
    li, en = op.intra_group_sort([1, 3, 2], [1, 1, 1], [], FIELD, RANK, 0)
    assert eq(li, [1, 2, 3]) and eq(en, [1, 0, 1])  # first rank 0 <= last rank 1 -> ascending


def test_intra_group_sort_does_not_cross_machines():
    # [2, 1] on machine 0 and [3] on machine 1, all field 0
    li, en = op.intra_group_sort([2, 1, 3], [0, 0, 0], [2], FIELD, RANK, 0)
    assert eq(li, [2, 1, 3]) and eq(en, [0, 1, 0])


def test_greedy_path_hand():
    inst = two_rows_instance(2, machines=2)
    # one machine: enter 1 at the bottom (nearer the depot), leave at the top, enter 2 at the top
    assert eq(op.greedy_path([1, 2], [1, 1], [2], inst.flat_distance), [0, 1])
    # two machines: each starts from the depot, so each enters at the bottom
    assert eq(op.greedy_path([1, 2], [1, 1], [1], inst.flat_distance), [0, 0])
    assert eq(op.greedy_path([2, 1], [1, 0], [2], inst.flat_distance), [0, 1])


@pytest.mark.parametrize("yards", [0, 2])
def test_greedy_matches_plain_loop_on_random_populations(yards):
    """Each machine's greedy path starts where it is: the depot, or its yard."""
    rng = np.random.default_rng(5)
    for _ in range(40):
        L, M = int(rng.integers(1, 10)), int(rng.integers(1, 5))
        inst = random_matrix_instance(rng, L, M, yards=yards)
        li, en, cu = random_population(rng, 20, L, M)
        g = op.greedy_pop(li, en, cu, inst.flat_distance, start=inst.start_flat)
        for p in range(20):
            assert eq(g[p], reference_greedy(inst, li[p], en[p], cu[p]))


def test_greedy_tie_keeps_entrance():
    inst = two_rows_instance(1)
    D = np.array(inst.flat_distance)
    D[0, 2] = D[0, 3] = 50.0  # depot equidistant from both ends of line 1
    assert eq(op.greedy_path([1], [1], [], D), [1])
    assert eq(op.greedy_path([1], [0], [], D), [0])


# crossover parents: A = [1, 2 | 3, 4, 5] (entrances 0), B = [4, 1, 5 | 3, 2] (entrances 1)
A = (np.array([1, 2, 3, 4, 5]), np.zeros(5, int), np.array([2]))
B = (np.array([4, 1, 5, 3, 2]), np.ones(5, int), np.array([3]))


def _u(**by_line):
    u = np.full(6, 0.5)
    for k, v in by_line.items():
        u[int(k[1:])] = v
    return u


@pytest.mark.parametrize("from_b, u, lines, ent, cuts", [
    # machine 0 from B [4,1,5], machine 1 from A [3,4,5] -> kept [4,1,5 | 3]; 2 missing
    ([True, False], _u(x2=0.5), [4, 1, 2, 5, 3], [1, 1, 0, 1, 0], [4]),  # slot 2: before 5
    ([True, False], _u(x2=0.9), [4, 1, 5, 3, 2], [1, 1, 1, 0, 0], [3]),  # slot 4: at the end
    ([True, False], _u(x2=0.0), [2, 4, 1, 5, 3], [0, 1, 1, 1, 0], [4]),  # slot 0: in front
    # machine 0 from A [1,2], machine 1 from B [3,2] -> kept [1,2 | 3]; 4 and 5 missing
    ([False, True], _u(x4=0.1, x5=0.6), [4, 1, 2, 5, 3], [0, 0, 0, 0, 1], [3]),
    ([False, True], _u(x4=0.15, x5=0.1), [5, 4, 1, 2, 3], [0, 0, 0, 0, 1], [4]),  # same slot: by u
    ([False, False], _u(), [1, 2, 3, 4, 5], [0] * 5, [2]),  # all from A: a copy of A
    ([True, True], _u(), [4, 1, 5, 3, 2], [1] * 5, [3]),  # all from B
])
def test_crossover(from_b, u, lines, ent, cuts):
    li, en, cu = op.crossover(A, B, from_b, u)
    assert eq(li, lines) and eq(en, ent) and eq(cu, cuts)


def test_crossover_nothing_kept_uses_machine_of_u():
    a = (np.arange(1, 6), np.zeros(5, int), np.array([0]))  # [] | [1..5]
    b = (np.arange(1, 6), np.ones(5, int), np.array([5]))  # [1..5] | []
    li, en, cu = op.crossover(a, b, [False, True], [0.5, 0.1, 0.2, 0.3, 0.6, 0.7])
    assert eq(li, [1, 2, 3, 4, 5]) and eq(en, [0] * 5) and eq(cu, [3])


def test_operators_keep_random_populations_valid():
    rng = np.random.default_rng(11)
    for _ in range(30):
        L, M, P = int(rng.integers(1, 12)), int(rng.integers(1, 6)), 25
        random_matrix_instance(rng, L, M)  # draws as before: the same random populations
        li, en, cu = random_population(rng, P, L, M)
        assert_population_ok(li, en, cu, L, M)
        out = op.inversion_pop(li, en, *op.draw_inversion(rng, P, L))
        assert_population_ok(*out, cu, L, M)
        i, j = op.draw_exchange(rng, cu, L)
        m = machine_of(cu, L)
        r = np.arange(P)
        moved = i != j
        assert (m[r, i][moved] != m[r, j][moved]).all()
        assert_population_ok(*op.exchange_pop(li, en, i, j), cu, L, M)
        out = op.transfer_pop(li, en, cu, *op.draw_transfer(rng, cu, L, M))
        assert_population_ok(*out, L, M)
        assert_population_ok(li, op.entrance_inversion_pop(en, cu, op.draw_machine(rng, cu, L)), cu, L, M)
        field = rng.integers(0, 3, L + 1)
        rank = rng.permutation(L + 1)
        assert_population_ok(*op.sorting_pop(li, en, cu, field, rank, op.draw_machine(rng, cu, L)), cu, L, M)
        li2, en2, cu2 = random_population(rng, P, L, M)
        fb, u = op.draw_crossover(rng, P, L, M)
        child = op.crossover_pop(li, en, cu, li2, en2, cu2, fb, u)
        assert_population_ok(*child, L, M)


def test_transfer_changes_machine_loads_by_one():
    rng = np.random.default_rng(2)
    L, M, P = 9, 4, 200
    li, en, cu = random_population(rng, P, L, M)
    i, k, q = op.draw_transfer(rng, cu, L, M)
    _, _, cu2 = op.transfer_pop(li, en, cu, i, k, q)
    n1 = np.diff(np.c_[np.zeros(P, int), cu, np.full(P, L)], axis=1)
    n2 = np.diff(np.c_[np.zeros(P, int), cu2, np.full(P, L)], axis=1)
    src = machine_of(cu, L)[np.arange(P), i]
    expect = n1.copy()
    expect[np.arange(P), src] -= 1
    expect[np.arange(P), k] += 1
    assert (n2 == expect).all()
