"""``edvrp solve --method brute``: the exact brute-force oracle (L <= 8, M <= 4)."""

from __future__ import annotations

import argparse

from edvrp.methods import register
from instances.instance import Instance
from instances.solution import Solution


@register("brute", "exact optimum by dynamic programming over line subsets (L <= 8, M <= 4)")
def run(instance: Instance, objective: str, args: argparse.Namespace) -> Solution:
    """Solve exactly; larger instances are refused with an EdvrpError naming L or M."""
    from models.brute import solve_brute

    return solve_brute(instance, objective)
