"""The validator: errors name the offending line or machine; valid plans pass."""

from __future__ import annotations

import pytest

from instances.errors import InvalidSolution
from instances.solution import Solution
from instances.validate import is_valid, validate


@pytest.mark.parametrize("routes,message", [
    ([[(1, 0), (3, 1)], [(2, 0)]], r"machine 1, step 2: line 3 does not exist \(lines are 1..2\)"),
    ([[(1, 0)], [(0, 1), (2, 0)]], r"machine 2, step 1: line 0 does not exist"),
    ([[(1, 2)], [(2, 0)]], r"machine 1, step 1: entrance 2 of line 1 is not 0 or 1"),
    ([[(1, 0)], [(2, -1)]], r"machine 2, step 1: entrance -1 of line 2"),
    ([[(1, 0), (2, 0)], [(1, 1)]], r"line 1 is served twice \(machine 1 and machine 2\)"),
    ([[(2, 0), (2, 1)], []], r"line 2 is served twice \(machine 1 and machine 1\)"),
    ([[(1, 0)], []], r"line 2 is never served"),
    ([[], []], r"line 1 is never served \(and 1 more\)"),
    ([[(1, 0)], [(2, 0)], []], r"3 routes given but the instance has 2 machine\(s\); machine 3 does not exist"),
])
def test_invalid_plans_name_line_or_machine(hand, routes, message):
    inst = hand
    sol = Solution(routes)
    with pytest.raises(InvalidSolution, match=message):
        validate(inst, sol)
    assert not is_valid(inst, sol)


def test_valid_plans(hand):
    inst = hand
    for routes in ([[(1, 0), (2, 1)], []], [[], [(2, 1), (1, 1)]], [[(2, 0)], [(1, 0)]], [[(1, 0), (2, 0)]]):
        validate(inst, Solution(routes))
        assert is_valid(inst, Solution(routes))
