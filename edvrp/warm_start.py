"""Warm-started solving: one method's plan is the start of another (``--warm-start-method``).

A heuristic finds a good plan fast; an exact solver (the MIP, routing) started
from it has a strong incumbent from its first second, which prunes the search
and often lets it prove optimality sooner. :func:`solve_warm` runs the two in
one time limit: the start method gets :data:`START_SHARE` of it (it may end
earlier, at its own budget), the solver what is left. The solver keeps the
start whenever it finds nothing better, so the result is never worse than the
start.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

from instances.errors import EdvrpError
from instances.instance import Instance
from instances.result import Result
from instances.stopping import Deadline, check_time_limit

log = logging.getLogger(__name__)

#: The start method's share of the time limit.
START_SHARE = 0.25


@dataclass(frozen=True)
class WarmStarted:
    """The two results of :func:`solve_warm`.

    Attributes
    ----------
    start : Result
        The start method's result (its plan is the warm start).
    result : Result
        The solver's result, warm-started from ``start``'s plan; never worse than it.
    """

    start: Result
    result: Result


def solve_warm(instance: Instance, objective: str, method: str, start_method: str, *,
               time_limit: float | None = None, seed: int = 0, params: Any = None,
               start_params: Any = None) -> WarmStarted:
    """Run ``start_method``, then ``method`` warm-started from its plan, within one time limit.

    Parameters
    ----------
    instance : Instance
    objective : {"distance", "time", "fuel"}
    method : str
        The solver (a registered method that takes a warm start).
    start_method : str
        The method whose plan starts it (e.g. ``memetic``, ``oga``, ``routing``).
    time_limit : float, optional
        Seconds for both together; the start method gets :data:`START_SHARE`.
    seed : int
        Seed of both.
    params, start_params : optional
        The two methods' parameter objects (default: their defaults).

    Returns
    -------
    WarmStarted
    """
    from edvrp.methods import get_method, solve

    if not get_method(method).warm_start:
        raise EdvrpError(f"--warm-start-method: method {method!r} does not use a warm start")
    limit = check_time_limit(time_limit)
    deadline = Deadline(limit)
    first = solve(instance, objective, start_method, seed=seed, params=start_params,
                  time_limit=None if limit is None else START_SHARE * limit)
    log.info("warm start from %s: %s = %.6g in %.2f s", start_method, objective, first.value, first.runtime_s)
    res = solve(instance, objective, method, seed=seed, params=params, warm_start=first.solution,
                time_limit=None if limit is None else deadline.remaining())
    if res.value > first.value + 1e-9 * max(1.0, abs(first.value)):
        raise AssertionError(f"{method}: warm-started result {res.value!r} is worse than its start {first.value!r}")
    return WarmStarted(first, res)
