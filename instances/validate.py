"""Feasibility of a plan: every line exactly once, entrances in {0, 1}, at most M routes."""

from __future__ import annotations

from instances.errors import InvalidSolution
from instances.instance import Instance
from instances.solution import Solution


def validate(instance: Instance, solution: Solution) -> None:
    """Raise :class:`InvalidSolution` naming the offending line or machine.

    Machines are numbered 1..M in messages, in route order.
    """
    L, M = instance.n_lines, instance.n_machines
    if len(solution.routes) > M:
        raise InvalidSolution(
            f"routes: {len(solution.routes)} routes given but the instance has {M} machine(s); "
            f"machine {M + 1} does not exist"
        )
    served: dict[int, int] = {}
    for k, route in enumerate(solution.routes, start=1):
        for i, (p, e) in enumerate(route, start=1):
            if not 1 <= p <= L:
                raise InvalidSolution(f"machine {k}, step {i}: line {p} does not exist (lines are 1..{L})")
            if e not in (0, 1):
                raise InvalidSolution(f"machine {k}, step {i}: entrance {e} of line {p} is not 0 or 1")
            if p in served:
                raise InvalidSolution(f"line {p} is served twice (machine {served[p]} and machine {k})")
            served[p] = k
    missing = [p for p in range(1, L + 1) if p not in served]
    if missing:
        more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
        raise InvalidSolution(f"line {missing[0]} is never served{more}")


def is_valid(instance: Instance, solution: Solution) -> bool:
    """True when :func:`validate` passes."""
    try:
        validate(instance, solution)
    except InvalidSolution:
        return False
    return True
