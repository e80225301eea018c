"""heuristics.chromosome: machine of each position, segment bounds, random populations, plans."""

from __future__ import annotations

import numpy as np

from heuristics.chromosome import bounds, machine_of, random_population, to_solution
from tests.helpers import assert_population_ok


def test_machine_of():
    assert np.array_equal(machine_of(np.array([[2], [0], [5]]), 5), [[0, 0, 1, 1, 1], [1] * 5, [0] * 5])
    assert np.array_equal(machine_of(np.array([[1, 1, 3]]), 4), [[0, 2, 2, 3]])


def test_bounds_are_the_segments_of_the_cuts():
    starts, ends = bounds(np.array([[1, 1, 3], [0, 4, 4]]), 4)
    assert starts.tolist() == [[0, 1, 1, 3], [0, 0, 4, 4]]
    assert ends.tolist() == [[1, 1, 3, 4], [0, 4, 4, 4]]


def test_random_population_is_valid_reproducible_and_has_empty_routes():
    a = random_population(np.random.default_rng(4), 300, 6, 4)
    b = random_population(np.random.default_rng(4), 300, 6, 4)
    assert_population_ok(*a, 6, 4)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    starts, ends = bounds(a[2], 6)
    assert (ends == starts).any()  # some machine stays home in some plan
    sol = to_solution(a[0][0], a[1][0], a[2][0], method="oga")
    assert len(sol.routes) == 4 and sol.method == "oga"
    assert [p for r in sol.routes for p, _ in r] == a[0][0].tolist()
