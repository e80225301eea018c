"""Baselines: ``rand`` (best of many random plans) and OGA's ablation variants.

``rand`` is the paper's baseline: random plans (uniform order, entrances and
cut points, as OGA's initial population) for a budget, the best kept. The paper
gives it 1 s; for reproducible experiments the budget is a number of plans
(same seed, same plan), and a time budget is available for production use.

The variants are OGA with some "ordered" operators switched off:
GA-no-order (neither intra-group sorting nor the greedy path), OGA-greedy
(greedy path only) and OGA-sort (sorting only).
"""

from __future__ import annotations

import time

import numpy as np

from heuristics.chromosome import random_population, to_solution
from heuristics.fasteval import population_objective
from heuristics.oga import solve_oga
from heuristics.params import VARIANTS, OGAParams
from instances.errors import EdvrpError
from instances.evaluate import score
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.solution import Solution

#: Plans scored per batch by :func:`solve_rand`.
RAND_BATCH = 1000


def solve_rand(instance: Instance, objective: str, plans: int | None = None,
               seconds: float | None = None, rng: np.random.Generator | int | None = None,
               *, seed: int | None = None) -> Solution:
    """Best of random plans, for a budget of ``plans`` plans and/or ``seconds`` seconds.

    With both budgets the first one reached stops the search; at least one
    batch (up to ``RAND_BATCH`` plans) is always scored. Only a plan budget is
    reproducible. ``extra["plans"]`` is the number of plans scored.
    """
    objective = parse_objective(objective)
    if plans is None and seconds is None:
        raise EdvrpError("rand: give a budget (plans or seconds)")
    if plans is not None and (isinstance(plans, bool) or not isinstance(plans, (int, np.integer))
                              or plans < 1):
        raise EdvrpError(f"plans: must be an integer >= 1, got {plans!r}")
    if seconds is not None and (not isinstance(seconds, (int, float)) or not seconds >= 0):
        raise EdvrpError(f"seconds: must be a number >= 0, got {seconds!r}")
    if not isinstance(rng, np.random.Generator):
        if seed is None and rng is not None:
            seed = int(rng)
        rng = np.random.default_rng(rng)
    t0 = time.perf_counter()
    L, M = instance.n_lines, instance.n_machines
    best_val, best = np.inf, None
    done = 0
    while True:
        n = RAND_BATCH if plans is None else min(RAND_BATCH, plans - done)
        lines, ent, cuts = random_population(rng, n, L, M)
        vals = population_objective(instance, lines, ent, cuts, objective)
        i = int(np.argmin(vals))
        if vals[i] < best_val:
            best_val, best = float(vals[i]), (lines[i], ent[i], cuts[i])
        done += n
        if plans is not None and done >= plans:
            break
        if seconds is not None and time.perf_counter() - t0 >= seconds:
            break
    sol = to_solution(*best, objective=objective, method="rand", seed=seed,
                      instance=instance.name, runtime_s=time.perf_counter() - t0,
                      extra={"plans": done, "budget_plans": plans, "budget_seconds": seconds})
    return score(instance, sol)


def solve_variant(instance: Instance, objective: str, variant: str,
                  params: OGAParams | None = None, rng: np.random.Generator | int | None = None,
                  *, seed: int | None = None) -> Solution:
    """OGA or one of its ablation variants by name (oga, oga-greedy, oga-sort, ga-no-order).

    ``params`` supplies the other settings (population, probabilities...); the
    variant decides the two switches.
    """
    if variant not in VARIANTS:
        raise EdvrpError(f"variant: {variant!r} is not one of {', '.join(VARIANTS)}")
    sort, greedy = VARIANTS[variant]
    p = (params or OGAParams()).replace(use_sorting=sort, use_greedy=greedy)
    return solve_oga(instance, objective, p, rng, method=variant, seed=seed)


def oga_evaluations(params: OGAParams) -> int:
    """Plans OGA scores with ``params``: the initial population plus one per child."""
    return params.population * (params.generations + 1)
