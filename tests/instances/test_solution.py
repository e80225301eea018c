"""Plans: the chromosome encoding round trip, step parsing, metadata."""

from __future__ import annotations

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.solution import Solution


@pytest.mark.parametrize("L,M", [(1, 1), (1, 3), (5, 1), (7, 3), (20, 6)])
def test_chromosome_round_trip_with_empty_routes(L, M):
    rng = np.random.default_rng(L * 100 + M)
    for _ in range(100):
        lines = rng.permutation(np.arange(1, L + 1))
        ents = rng.integers(0, 2, L)
        cuts = np.sort(rng.integers(0, L + 1, M - 1))
        sol = Solution.from_chromosome(lines, ents, cuts, method="x")
        assert len(sol.routes) == M and sol.method == "x"
        assert [p for r in sol.routes for p, _ in r] == lines.tolist()
        back = sol.to_chromosome()
        assert np.array_equal(back[0], lines) and np.array_equal(back[1], ents)
        assert np.array_equal(back[2], cuts)


def test_steps_are_normalised_and_bad_steps_name_the_place():
    sol = Solution([[[1, 0], (2.0, 1)], [], [(np.int64(3), 0)]])
    assert sol.routes == (((1, 0), (2, 1)), (), ((3, 0),)) and sol.n_machines == 3
    assert sol.steps() == [(0, 1, 0), (0, 2, 1), (2, 3, 0)]
    assert sol.replace(objective="time").objective == "time" and sol.objective is None
    with pytest.raises(EdvrpError, match=r"routes\[0\]\[1\]: a step is \[line, entrance\]"):
        Solution([[(1, 0), (2, 1, 0)]])
    with pytest.raises(EdvrpError, match=r"routes\[1\]\[0\]: line = '1' is not an integer"):
        Solution([[], [("1", 0)]])
    with pytest.raises(EdvrpError, match=r"entrance = true is not an integer"):
        Solution([[(1, True)]])


def test_a_plan_has_no_untyped_extra_dict():
    # what a solve found out lives in its Result (status, bound, gap, typed stats)
    assert not hasattr(Solution([]), "extra")
