"""Optimal entrances of a line order and the 2x2 segment algebra, against enumeration."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from instances.evaluate import route_idle
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.plans.segments import (
    IDENTITY,
    close_route,
    concat,
    leg_matrix,
    minplus,
    optimal_entrances,
    piece_idle,
    segment_matrix,
)


def instances_for(seed: int):
    """A metric farm, a metric random matrix and a non-metric asymmetric random matrix."""
    rng = np.random.default_rng(seed)
    L = int(rng.integers(1, 8))
    farm = generate_instance(lines=max(L, 2), machines=2, seed=seed)
    metric = random_matrix_instance(rng, L, 2)
    broken = random_matrix_instance(rng, L, 2, break_triangle=True)
    # asymmetric as well: scale the forward legs of some pairs
    d = broken.distance.copy()
    mask = rng.random(d.shape[:2]) < 0.3
    mask[0, :] = mask[:, 0] = False
    d[mask] *= rng.uniform(1.0, 2.0, (mask.sum(), 2, 2))
    from instances.instance import Instance

    asym = Instance("asym", broken.line_length, d, broken.machines)
    return [farm, metric, asym]


def brute_route(inst, lines):
    """Smallest idle over all 2^n entrance choices of ``lines`` (and one minimiser)."""
    best = (np.inf, None)
    for ent in itertools.product((0, 1), repeat=len(lines)):
        steps = list(zip(lines, ent))
        v = route_idle(inst, steps)
        if v < best[0]:
            best = (v, steps)
    return best


def brute_segment(inst, lines):
    """S[a, b] by enumeration: inside idle with the first line in direction a, the last in b."""
    S = np.full((2, 2), np.inf)
    D = inst.flat_distance
    for ent in itertools.product((0, 1), repeat=len(lines)):
        inside = sum(D[2 * u + 1 - e, 2 * v + f] for u, e, v, f in zip(lines[:-1], ent[:-1], lines[1:], ent[1:]))
        a, b = ent[0], ent[-1]
        if len(lines) == 1 and a != b:
            continue
        S[a, b] = min(S[a, b], inside)
    return S


@pytest.mark.parametrize("seed", range(40))
def test_optimal_entrances_match_enumeration(seed):
    for inst in instances_for(seed):
        rng = np.random.default_rng(seed + 1000)
        lines = [int(x) for x in rng.permutation(np.arange(1, inst.n_lines + 1))]
        steps, idle = optimal_entrances(inst, lines)
        best, _ = brute_route(inst, lines)
        assert idle == pytest.approx(best, rel=1e-12, abs=1e-9)
        assert [p for p, _ in steps] == lines
        assert route_idle(inst, steps) == pytest.approx(idle, rel=1e-12, abs=1e-9)


def test_optimal_entrances_empty_and_single():
    inst = generate_instance(lines=3, machines=1, seed=0)
    assert optimal_entrances(inst, []) == ([], 0.0)
    steps, idle = optimal_entrances(inst, [2])
    assert idle == min(route_idle(inst, [(2, 0)]), route_idle(inst, [(2, 1)]))


@pytest.mark.parametrize("seed", range(30))
def test_segment_matrix_matches_enumeration(seed):
    for inst in instances_for(seed):
        rng = np.random.default_rng(seed + 7)
        lines = [int(x) for x in rng.permutation(np.arange(1, inst.n_lines + 1))]
        for a in range(len(lines)):
            for b in range(a + 1, min(len(lines), a + 5) + 1):
                seg = lines[a:b]
                np.testing.assert_allclose(segment_matrix(inst, seg), brute_segment(inst, seg), rtol=1e-12)


@pytest.mark.parametrize("seed", range(30))
def test_concatenation_is_the_segment_of_the_whole(seed):
    """S(AB) = S(A) (x) T (x) S(B) at every cut, and closing it gives the route's optimal idle."""
    for inst in instances_for(seed):
        rng = np.random.default_rng(seed + 11)
        lines = [int(x) for x in rng.permutation(np.arange(1, inst.n_lines + 1))]
        whole = segment_matrix(inst, lines)
        for cut in range(1, len(lines)):
            A, B = lines[:cut], lines[cut:]
            C = concat(inst, segment_matrix(inst, A), A[-1], segment_matrix(inst, B), B[0])
            np.testing.assert_allclose(C, whole, rtol=1e-12)
        best, _ = brute_route(inst, lines)
        assert close_route(inst, whole, lines[0], lines[-1]) == pytest.approx(best, rel=1e-12)


def test_identity_and_associativity():
    rng = np.random.default_rng(3)
    for _ in range(50):
        A, B, C = (rng.uniform(0, 10, (2, 2)) for _ in range(3))
        np.testing.assert_array_equal(minplus(IDENTITY, A), A)
        np.testing.assert_array_equal(minplus(A, IDENTITY), A)
        np.testing.assert_allclose(minplus(minplus(A, B), C), minplus(A, minplus(B, C)))


def test_leg_matrix_reads_the_flat_distance():
    inst = random_matrix_instance(np.random.default_rng(1), 4, 1, break_triangle=True)
    D = inst.flat_distance
    T = leg_matrix(D, 2, 3)
    # line 2 driven in direction x leaves at entrance 1 - x; line 3 entered at y
    for x in (0, 1):
        for y in (0, 1):
            assert T[x, y] == inst.distance[2, 3, 1 - x, y]
    assert np.array_equal(leg_matrix(D, 0, 3)[0], leg_matrix(D, 0, 3)[1])  # the depot is one point


@pytest.mark.parametrize("seed", range(20))
def test_piece_idle_is_the_optimal_route_of_each_piece(seed):
    for inst in instances_for(seed):
        rng = np.random.default_rng(seed + 5)
        lines = [int(x) for x in rng.permutation(np.arange(1, inst.n_lines + 1))]
        P = piece_idle(inst, lines)
        n = len(lines)
        for a in range(n + 1):
            for b in range(n + 1):
                if b < a:
                    assert P[a, b] == np.inf
                elif b == a:
                    assert P[a, b] == 0.0
                else:
                    assert P[a, b] == pytest.approx(brute_route(inst, lines[a:b])[0], rel=1e-12)


@pytest.mark.parametrize("seed", range(20))
def test_entrances_piece_table_and_closing_per_machine_with_yards(seed):
    """Each machine from its start to its end (yards, non-metric every other seed): the optimal entrances
    against all 2^n direction choices by the evaluator's route_idle, every piece of piece_idle likewise,
    and close_route of the segment matrix."""
    rng = np.random.default_rng(500 + seed)
    inst = random_matrix_instance(rng, int(rng.integers(1, 7)), int(rng.integers(1, 4)),
                                  break_triangle=bool(seed % 2), yards=int(rng.integers(1, 4)), ready=50.0)
    lines = [int(x) for x in rng.permutation(np.arange(1, inst.n_lines + 1))]
    for k in range(inst.n_machines):
        def best(xs, k=k):
            return min(route_idle(inst, list(zip(xs, ent)), k) for ent in itertools.product((0, 1), repeat=len(xs)))

        steps, idle = optimal_entrances(inst, lines, k)
        assert idle == pytest.approx(best(lines), rel=1e-12)
        assert route_idle(inst, steps, k) == pytest.approx(idle, rel=1e-12)
        assert optimal_entrances(inst, [], k) == ([], float(inst.empty_idle[k]))
        P = piece_idle(inst, lines, k)
        for a in range(len(lines) + 1):
            assert P[a, a] == inst.empty_idle[k]
            for b in range(a + 1, len(lines) + 1):
                assert P[a, b] == pytest.approx(best(lines[a:b]), rel=1e-12)
        S = segment_matrix(inst, lines)
        assert close_route(inst, S, lines[0], lines[-1], k) == pytest.approx(idle, rel=1e-12)
