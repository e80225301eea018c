"""``edvrp solve --method {oga,ga-no-order,oga-greedy,oga-sort,rand}``.

OGA and its variants take ``--population``, ``--generations`` (paper defaults
200 x 200), ``--seed`` and ``--time-limit``. ``rand`` takes ``--plans`` (a
reproducible budget; default: as many plans as OGA scores in the paper's
configuration, 40,200) or ``--time-limit`` seconds (the paper used 1 s); with
both, the first budget reached stops it.
"""

from __future__ import annotations

import argparse

from edvrp.methods import register
from instances.instance import Instance
from instances.solution import Solution


def params_from_args(args: argparse.Namespace):
    """OGAParams from the CLI options (unset options keep the paper's defaults)."""
    from heuristics.params import OGAParams

    changes = {}
    for opt in ("population", "generations", "time_limit"):
        v = getattr(args, opt, None)
        if v is not None:
            changes[opt] = v
    return OGAParams(**changes)


def _variant(name: str):
    def run(instance: Instance, objective: str, args: argparse.Namespace) -> Solution:
        from heuristics.baselines import solve_variant

        seed = getattr(args, "seed", 0)
        return solve_variant(instance, objective, name, params_from_args(args), seed, seed=seed)

    return run


register("oga", "Ordered Genetic Algorithm (paper defaults: population 200, 200 generations)")(_variant("oga"))
register("ga-no-order", "OGA without intra-group sorting and greedy path (ablation)")(_variant("ga-no-order"))
register("oga-greedy", "OGA with the greedy path but no intra-group sorting (ablation)")(_variant("oga-greedy"))
register("oga-sort", "OGA with intra-group sorting but no greedy path (ablation)")(_variant("oga-sort"))


@register("rand", "best of random plans (--plans N, default 40200, or --time-limit S)")
def run_rand(instance: Instance, objective: str, args: argparse.Namespace) -> Solution:
    from heuristics.baselines import oga_evaluations, solve_rand
    from heuristics.params import OGAParams

    plans = getattr(args, "plans", None)
    seconds = getattr(args, "time_limit", None)
    if plans is None and seconds is None:
        plans = oga_evaluations(OGAParams())
    seed = getattr(args, "seed", 0)
    return solve_rand(instance, objective, plans=plans, seconds=seconds, rng=seed, seed=seed)
