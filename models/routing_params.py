"""The settings of the OR-Tools routing model (:class:`RoutingParams`): a light module.

The registry (:mod:`edvrp.methods`) and the CLI name and validate these settings without
importing OR-Tools, which :mod:`models.routing` loads only when routing runs. The strategy
names are OR-Tools' (``FirstSolutionStrategy``, ``LocalSearchMetaheuristic``); a test checks
them against its enums.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from instances.errors import EdvrpError

#: Default weight of the idle-time tie-breaker relative to the makespan.
DEFAULT_TIE_BREAK = 1e-2
#: Seconds of search when neither a time limit nor a solution limit is given (guided local search
#: never stops on its own).
DEFAULT_TIME_LIMIT = 10.0
#: OR-Tools' ``FirstSolutionStrategy`` names (without UNSET).
FIRST_SOLUTIONS = ("AUTOMATIC", "PATH_CHEAPEST_ARC", "PATH_MOST_CONSTRAINED_ARC", "EVALUATOR_STRATEGY", "SAVINGS",
                   "PARALLEL_SAVINGS", "SWEEP", "CHRISTOFIDES", "ALL_UNPERFORMED", "BEST_INSERTION",
                   "PARALLEL_CHEAPEST_INSERTION", "SEQUENTIAL_CHEAPEST_INSERTION", "LOCAL_CHEAPEST_INSERTION",
                   "LOCAL_CHEAPEST_COST_INSERTION", "GLOBAL_CHEAPEST_ARC", "LOCAL_CHEAPEST_ARC",
                   "FIRST_UNBOUND_MIN_VALUE")
#: OR-Tools' ``LocalSearchMetaheuristic`` names (without UNSET).
METAHEURISTICS = ("AUTOMATIC", "GREEDY_DESCENT", "GUIDED_LOCAL_SEARCH", "SIMULATED_ANNEALING", "TABU_SEARCH",
                  "GENERIC_TABU_SEARCH")


def check_search(first_solution: str, metaheuristic: str, gls_lambda: float | None,
                 solution_limit: int | None) -> None:
    """Raise :class:`EdvrpError` naming the field when a search setting is not OR-Tools'."""
    if str(first_solution).upper() not in FIRST_SOLUTIONS:
        raise EdvrpError(f"first_solution: {first_solution!r} is not one of {', '.join(FIRST_SOLUTIONS)}")
    if str(metaheuristic).upper() not in METAHEURISTICS:
        raise EdvrpError(f"metaheuristic: {metaheuristic!r} is not one of {', '.join(METAHEURISTICS)}")
    if solution_limit is not None and (isinstance(solution_limit, bool) or not isinstance(solution_limit, int)
                                       or solution_limit < 1):
        raise EdvrpError(f"solution_limit: must be an integer >= 1, got {solution_limit!r}")
    if gls_lambda is not None and (not math.isfinite(gls_lambda) or gls_lambda <= 0):
        raise EdvrpError(f"gls_lambda: must be a positive number, got {gls_lambda}")


@dataclass(frozen=True)
class RoutingParams:
    """Settings of :func:`models.routing.solve_routing` (frozen; bad values raise :class:`EdvrpError`
    naming the field).

    Attributes
    ----------
    first_solution, metaheuristic : str
        Names of OR-Tools' ``FirstSolutionStrategy`` and ``LocalSearchMetaheuristic``
        (:data:`FIRST_SOLUTIONS`, :data:`METAHEURISTICS`).
    tie_break : float
        Makespan only: weight of the idle-time tie-breaker (:func:`models.routing.build_model`).
    gls_lambda : float or None
        Guided local search lambda; None: per objective (:data:`models.routing.DEFAULT_GLS_LAMBDA`).
    verbose : bool
        Let OR-Tools log its search (to stderr).
    record_progress : bool
        Record when the evaluated value improved (``RoutingStats.progress``).
    split_start : bool
        Without a warm start, the makespan (and, when machines start or end at
        yards, every objective) starts from the constructive plan
        (:func:`models.routing.makespan_start`, :func:`instances.plans.construct.start_plan`).
    solution_limit : int or None
        Stop after this many solutions of the search: a reproducible budget for
        experiments (the search is single-threaded and deterministic); with no
        time limit it is the only stop.

    Fields with ``metadata["cli"]`` are ``edvrp solve`` options (keys: :func:`edvrp.cli.method_options`).
    """

    first_solution: str = "PATH_CHEAPEST_ARC"
    metaheuristic: str = "GUIDED_LOCAL_SEARCH"
    tie_break: float = DEFAULT_TIE_BREAK
    gls_lambda: float | None = None
    verbose: bool = field(default=False, metadata={"cli": "--verbose", "help": "show the solver's log"})
    record_progress: bool = False
    split_start: bool = True
    solution_limit: int | None = None

    def __post_init__(self) -> None:
        if isinstance(self.tie_break, bool) or not isinstance(self.tie_break, (int, float)) or not (
                math.isfinite(self.tie_break) and self.tie_break >= 0):
            raise EdvrpError(f"tie_break: must be a finite number >= 0, got {self.tie_break!r}")
        check_search(self.first_solution, self.metaheuristic, self.gls_lambda, self.solution_limit)


__all__ = ["RoutingParams", "check_search", "DEFAULT_TIE_BREAK", "DEFAULT_TIME_LIMIT", "FIRST_SOLUTIONS",
           "METAHEURISTICS"]
