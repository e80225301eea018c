r"""The Ordered Genetic Algorithm (OGA) and its ablation variants.

One generation, on the whole population at once (paper Sec. 2.2):

1. **selection** -- roulette wheel: P parents drawn with probability
   proportional to the fitness :math:`1/f` of the objective f;
2. **crossover** -- consecutive parents form pairs; with probability
   ``crossover`` a pair produces two children by :func:`~heuristics.operators.crossover_pop`
   (complementary machine choices), otherwise the children are copies;
3. **mutation** -- each child undergoes, each with its own probability and in
   this order, local inversion, inter-group exchange, inter-group transfer,
   entrance inversion, intra-group sorting (if ``use_sorting``) and the greedy
   path (if ``use_greedy``);
4. **elitism** -- if the best individual of the previous population is better
   than the weakest child, it replaces that child, so the best plan found is
   never lost and the best value per generation never increases.

The returned :class:`~instances.solution.Solution` is the best plan of the last
population, re-scored by the one evaluator; ``extra["history"]`` is the best
objective value of the initial population followed by that of each generation.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from heuristics import operators as op
from heuristics.chromosome import random_population, to_solution
from heuristics.params import OGAParams
from heuristics.fasteval import population_objective
from instances.evaluate import score
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.solution import Solution

log = logging.getLogger(__name__)


def roulette(rng: np.random.Generator, values: np.ndarray, n: int) -> np.ndarray:
    """Indices of ``n`` parents drawn with probability proportional to 1/value.

    Plans of value 0 (perfect) share all the probability when present.
    """
    with np.errstate(divide="ignore"):
        fit = 1.0 / values
    if np.isinf(fit).any():
        fit = np.isinf(fit).astype(float)
    c = np.cumsum(fit)
    idx = np.searchsorted(c, rng.random(n) * c[-1], side="right")
    return np.minimum(idx, values.size - 1)


def _apply(mask: np.ndarray, arrays: list[np.ndarray], fn) -> None:
    """Apply ``fn`` to the rows in ``mask`` of ``arrays`` in place.

    ``fn(rows, *arrays[rows])`` returns new values for the first arrays (the
    trailing ones, e.g. cut points, may be read-only inputs).
    """
    rows = np.flatnonzero(mask)
    if rows.size == 0:
        return
    out = fn(rows, *(a[rows] for a in arrays))
    for a, o in zip(arrays, out):
        a[rows] = o


def mutate(rng: np.random.Generator, instance: Instance, params: OGAParams,
           lines: np.ndarray, ent: np.ndarray, cuts: np.ndarray) -> None:
    """Apply OGA's mutation operators to a population in place."""
    P, L = lines.shape
    M = cuts.shape[1] + 1
    fire = rng.random((6, P)) < np.array([params.local_inversion, params.exchange, params.transfer,
                                          params.entrance_inversion,
                                          params.sorting if params.use_sorting else 0.0,
                                          params.greedy if params.use_greedy else 0.0])[:, None]

    def inversion(rows, li, en):
        i, j = op.draw_inversion(rng, rows.size, L)
        return op.inversion_pop(li, en, i, j)

    def exchange(rows, li, en, cu):
        i, j = op.draw_exchange(rng, cu, L)
        return op.exchange_pop(li, en, i, j)

    def transfer(rows, li, en, cu):
        i, k, q = op.draw_transfer(rng, cu, L, M)
        return op.transfer_pop(li, en, cu, i, k, q)

    def entrance(rows, en, cu):
        return (op.entrance_inversion_pop(en, cu, op.draw_machine(rng, cu, L)),)

    def sorting(rows, li, en, cu):
        return op.sorting_pop(li, en, cu, instance.line_field, instance.line_rank,
                              op.draw_machine(rng, cu, L))

    delta = op.greedy_delta(instance.flat_distance) if params.use_greedy else None

    def greedy(rows, en, li, cu):
        return (op.greedy_pop(li, en, cu, instance.flat_distance, delta),)

    if L > 1:
        _apply(fire[0], [lines, ent], inversion)
    if M > 1 and L > 1:
        _apply(fire[1], [lines, ent, cuts], exchange)
        _apply(fire[2], [lines, ent, cuts], transfer)
    _apply(fire[3], [ent, cuts], entrance)
    if params.use_sorting:
        _apply(fire[4], [lines, ent, cuts], sorting)
    if params.use_greedy:
        _apply(fire[5], [ent, lines, cuts], greedy)


def next_generation(rng: np.random.Generator, instance: Instance, params: OGAParams,
                    lines: np.ndarray, ent: np.ndarray, cuts: np.ndarray, values: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Selection, crossover and mutation: the offspring population (not yet scored)."""
    P, L = lines.shape
    M = cuts.shape[1] + 1
    pairs = (P + 1) // 2
    par = roulette(rng, values, 2 * pairs)
    a, b = par[0::2], par[1::2]
    la, ea, ca = lines[a], ent[a], cuts[a]
    lb, eb, cb = lines[b], ent[b], cuts[b]
    c1 = [la.copy(), ea.copy(), ca.copy()]
    c2 = [lb.copy(), eb.copy(), cb.copy()]
    do = np.flatnonzero(rng.random(pairs) < params.crossover)
    if do.size:
        # both children of each pair in one call: (A, B, choice) and (A, B, ~choice)
        from_b, u1 = op.draw_crossover(rng, do.size, L, M)
        u2 = rng.random((do.size, L + 1))
        d2 = np.concatenate([do, do])
        out = op.crossover_pop(la[d2], ea[d2], ca[d2], lb[d2], eb[d2], cb[d2],
                               np.concatenate([from_b, ~from_b]), np.concatenate([u1, u2]))
        for arr1, arr2, o in zip(c1, c2, out):
            arr1[do] = o[:do.size]
            arr2[do] = o[do.size:]
    lines = np.concatenate([c1[0], c2[0]])[:P]
    ent = np.concatenate([c1[1], c2[1]])[:P]
    cuts = np.concatenate([c1[2], c2[2]])[:P]
    mutate(rng, instance, params, lines, ent, cuts)
    return lines, ent, cuts


def solve_oga(instance: Instance, objective: str, params: OGAParams | None = None,
              rng: np.random.Generator | int | None = None, *, method: str | None = None,
              seed: int | None = None) -> Solution:
    """Run OGA (or a variant, per ``params``) and return the best plan found.

    Parameters
    ----------
    instance : Instance
    objective : str
        distance, time or fuel (or an alias).
    params : OGAParams, optional
        Defaults to the paper's configuration.
    rng : numpy.random.Generator or int, optional
        The one source of randomness (an int seeds a new generator).
    method, seed : optional metadata for the returned Solution.

    Returns
    -------
    Solution
        Scored by :func:`instances.evaluate.score`; ``extra`` holds ``history``
        (best value of the initial population and after each generation),
        ``generations`` run, ``evaluations`` (plans scored) and ``params``.
    """
    objective = parse_objective(objective)
    params = params or OGAParams()
    if not isinstance(rng, np.random.Generator):
        if seed is None and rng is not None:
            seed = int(rng)
        rng = np.random.default_rng(rng)
    t0 = time.perf_counter()
    P, L, M = params.population, instance.n_lines, instance.n_machines
    lines, ent, cuts = random_population(rng, P, L, M)
    values = population_objective(instance, lines, ent, cuts, objective)
    history = [float(values.min())]
    evaluations = P
    done = 0
    for g in range(params.generations):
        if params.time_limit is not None and time.perf_counter() - t0 >= params.time_limit:
            log.info("OGA stopped by its time limit after %d generations", g)
            break
        nl, ne, nc = next_generation(rng, instance, params, lines, ent, cuts, values)
        nv = population_objective(instance, nl, ne, nc, objective)
        evaluations += P
        best, worst = int(np.argmin(values)), int(np.argmax(nv))
        if values[best] < nv[worst]:
            nl[worst], ne[worst], nc[worst], nv[worst] = lines[best], ent[best], cuts[best], values[best]
        lines, ent, cuts, values = nl, ne, nc, nv
        history.append(float(values.min()))
        done = g + 1
    b = int(np.argmin(values))
    sol = to_solution(lines[b], ent[b], cuts[b], objective=objective,
                      method=method or params.name, seed=seed, instance=instance.name,
                      runtime_s=time.perf_counter() - t0,
                      extra={"history": history, "generations": done, "evaluations": evaluations,
                             "params": params.to_dict()})
    return score(instance, sol)
