"""``edvrp solve --method routing``: the OR-Tools routing model (guided local search).

``--time-limit S`` bounds the whole solve (default 10 s: guided local search
never stops on its own); ``--warm-start SOL.json`` starts the search from a plan;
``--verbose`` shows the OR-Tools search log.
"""

from __future__ import annotations

import argparse

from edvrp.methods import register
from instances.instance import Instance
from instances.solution import Solution


@register("routing", "OR-Tools routing model, entrances as disjunctions, guided local search "
                     "(--time-limit, default 10 s; --warm-start)")
def run(instance: Instance, objective: str, args: argparse.Namespace) -> Solution:
    """Solve with :func:`models.routing.solve_routing` under ``--time-limit``."""
    from models.routing import DEFAULT_TIME_LIMIT, solve_routing

    limit = getattr(args, "time_limit", None)
    return solve_routing(instance, objective,
                         time_limit=DEFAULT_TIME_LIMIT if limit is None else limit,
                         warm_start=getattr(args, "warm_start", None),
                         log_search=bool(getattr(args, "verbose", False)))
