"""``edvrp solve --method mip``: the exact MIP (Pyomo + HiGHS through ``appsi_highs``).

``--time-limit S`` bounds the whole solve (default: none, run to optimality);
``--mip-gap G`` stops at relative gap G (default 1e-6); ``--threads N`` (default
1, for reproducibility); ``--warm-start SOL.json`` is handed to HiGHS as the MIP
start; ``--verbose`` shows the HiGHS log. ``--json`` carries ``extra``: status,
bound, gap, runtime_s, cut_rounds, warm_start_accepted.
"""

from __future__ import annotations

import argparse

from edvrp.methods import register
from instances.instance import Instance
from instances.solution import Solution


@register("mip", "exact MIP, Pyomo + HiGHS (--time-limit, --mip-gap, --threads, --warm-start; "
                 "reports status, bound, gap)")
def run(instance: Instance, objective: str, args: argparse.Namespace) -> Solution:
    """Solve with :func:`models.mip.solve_mip`."""
    from models.mip import solve_mip

    gap = getattr(args, "mip_gap", None)
    threads = getattr(args, "threads", None)
    return solve_mip(instance, objective,
                     time_limit=getattr(args, "time_limit", None),
                     mip_gap=1e-6 if gap is None else gap,
                     threads=1 if threads is None else int(threads),
                     warm_start=getattr(args, "warm_start", None),
                     verbose=bool(getattr(args, "verbose", False)),
                     seed=int(getattr(args, "seed", None) or 0))
