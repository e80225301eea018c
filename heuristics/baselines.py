"""Baselines: ``rand`` (best of many random plans) and OGA's ablation variants.

``rand`` is the paper's baseline: random plans (uniform order, entrances and
cut points, as OGA's initial population) for a budget, the best kept. The paper
gives it 1 s; for reproducible experiments the budget is a number of plans
(same seed, same plan), and a time budget is available for production use.

The variants are OGA with some "ordered" operators switched off:
GA-no-order (neither intra-group sorting nor the greedy path), OGA-greedy
(greedy path only) and OGA-sort (sorting only).

On a capacitated instance a random plan is decoded as OGA decodes a
chromosome: each route's refill stops placed by the refill programme for its
order and entrances (:func:`heuristics.fasteval.decoded_solution`), scored with them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from heuristics.chromosome import random_population
from heuristics.fasteval import decoded_solution, population_objective
from heuristics.oga import OGAStats, solve_oga
from heuristics.params import VARIANTS, OGAParams, RandParams
from instances.errors import EdvrpError
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.result import Result, Status, stopped_status
from instances.solution import Solution
from instances.stopping import Deadline

#: Plans scored per batch by :func:`solve_rand`.
RAND_BATCH = 1000


@dataclass(frozen=True)
class RandStats:
    """What a ``rand`` run did: the number of plans scored."""

    plans: int


def solve_rand(instance: Instance, objective: str, params: RandParams | None = None, *, seed: int = 0,
               deadline: Deadline | None = None, warm_start: Solution | None = None) -> Result[RandStats]:
    """Best of random plans, for the plan budget of ``params`` and/or the deadline.

    With both budgets the first one reached stops the search; at least one
    batch (up to :data:`RAND_BATCH` plans) is always scored. Only a plan budget
    is reproducible. The plans are drawn from ``numpy.random.default_rng(seed)``.
    A warm start has no place in it: one given raises :class:`EdvrpError` (a
    method that cannot use one refuses it, see :func:`edvrp.solve`).
    """
    if warm_start is not None:
        raise EdvrpError("warm_start: method 'rand' does not use a warm start")
    objective = parse_objective(objective)
    params = RandParams() if params is None else params
    deadline = Deadline() if deadline is None else deadline
    plans = params.plans
    if plans is None and deadline.time_limit is None:
        raise EdvrpError("rand: give a budget (plans or a time limit)")
    seed = int(seed)
    rng = np.random.default_rng(seed)
    L, M = instance.n_lines, instance.n_machines
    best_val, best = np.inf, None
    done = 0
    while True:
        n = RAND_BATCH if plans is None else min(RAND_BATCH, plans - done)
        lines, ent, cuts = random_population(rng, n, L, M)
        vals = population_objective(instance, lines, ent, cuts, objective)
        i = int(np.argmin(vals))
        if best is None or vals[i] < best_val:
            best_val, best = float(vals[i]), (lines[i], ent[i], cuts[i])
        done += n
        if plans is not None and done >= plans:
            break
        if deadline.expired():
            break
    status = Status.FEASIBLE if plans is not None and done >= plans else stopped_status(deadline, Status.FEASIBLE)
    return Result.of(instance, decoded_solution(instance, objective, *best), objective, status=status, method="rand",
                     runtime_s=deadline.elapsed(), seed=seed, stats=RandStats(done))


def solve_variant(instance: Instance, objective: str, variant: str, params: OGAParams | None = None, *,
                  seed: int = 0, deadline: Deadline | None = None,
                  warm_start: Solution | None = None) -> Result[OGAStats]:
    """OGA or one of its ablation variants by name (oga, oga-greedy, oga-sort, ga-no-order).

    ``params`` supplies the other settings (population, probabilities...); the
    variant decides the two switches. The keywords are :func:`~heuristics.oga.solve_oga`'s.
    """
    if variant not in VARIANTS:
        raise EdvrpError(f"variant: {variant!r} is not one of {', '.join(VARIANTS)}")
    sort, greedy = VARIANTS[variant]
    p = (params or OGAParams()).replace(use_sorting=sort, use_greedy=greedy)
    return solve_oga(instance, objective, p, seed=seed, deadline=deadline, warm_start=warm_start)


def oga_evaluations(params: OGAParams) -> int:
    """Plans OGA scores with ``params``: the initial population plus one per child."""
    return params.population * (params.generations + 1)
