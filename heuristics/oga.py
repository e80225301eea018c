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

Random choices are drawn with numpy from the one Generator; the deterministic
heavy steps run as numba kernels (:mod:`heuristics.kernels`) when available,
else as the numpy reference operators (same operator results; scores equal up
to rounding, see the kernels module).

The returned :class:`~instances.result.Result` holds the best plan of the last
population, re-scored by the one evaluator; ``stats.history`` is the best
objective value of the initial population followed by that of each generation.

**Capacity (an extension of the paper).** On a capacitated instance the
operators are the paper's, unchanged (a chromosome is still order, entrances
and cut points); *decoding* a chromosome places each route's refill stops by
the refill programme (:func:`instances.plans.refill.place_refills` for the
chromosome's order and entrances, ``free_entrances=False``), and the fitness is
the objective value with those stops (:func:`heuristics.fasteval.capacitated_objective`,
compiled; it also serves the numpy path). The returned plan carries the stops.

**Distance profiles.** Machines that turn differently drive different d: a
chromosome is decoded and scored with each machine's legs on its own profile's
d (:meth:`~instances.instance.Instance.machine_distance`, the evaluator's
rule); the operators are the paper's, unchanged, and the greedy path compares
entrances on the machine's own d.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from heuristics import kernels
from heuristics import operators as op
from heuristics.chromosome import machine_of, random_population
from heuristics.fasteval import decoded_solution, population_objective
from heuristics.params import OGAParams
from instances.instance import Instance
from instances.objectives import objective_index, parse_objective
from instances.result import Result, Status, stopped_status
from instances.solution import Solution
from instances.stopping import Deadline
from instances.validate import validate

log = logging.getLogger(__name__)

#: Seconds below which OGA under a time limit runs its numpy operators rather than load its kernels:
#: the first call in a process loads the five kernels from numba's cache, 0.3-0.6 s (more on a busy
#: machine), and the first generation is scored before the deadline is first read.
KERNEL_LOAD_S = 1.0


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


def mutate(rng: np.random.Generator, instance: Instance, params: OGAParams, lines: np.ndarray,
           ent: np.ndarray, cuts: np.ndarray, mach: np.ndarray, delta: np.ndarray | None = None,
           fast: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Apply OGA's mutation operators to a population; returns (lines, ent, cuts, mach).

    Each operator runs on the whole population with "no change" choices in the
    rows it does not fire in (cheaper than gathering and scattering the rows).
    ``mach`` is :func:`~heuristics.chromosome.machine_of` of ``cuts``. With
    ``fast`` the transfer, sorting and greedy steps run as the compiled kernels
    of :mod:`heuristics.kernels` (same choices, same results).
    """
    P, L = lines.shape
    M = cuts.shape[1] + 1
    fire = rng.random((6, P)) < np.array([params.local_inversion, params.exchange, params.transfer,
                                          params.entrance_inversion,
                                          params.sorting if params.use_sorting else 0.0,
                                          params.greedy if params.use_greedy else 0.0])[:, None]
    no_machine = np.full(P, -1)
    if L > 1:
        i, j = op.draw_inversion(rng, P, L)
        lines, ent = op.inversion_pop(lines, ent, i, np.where(fire[0], j, i))
    if M > 1 and L > 1:
        i, j = op.draw_exchange(rng, cuts, L, mach)
        lines, ent = op.exchange_pop(lines, ent, i, np.where(fire[1], j, i))
        i, k, q = op.draw_transfer(rng, cuts, L, M, mach)
        k = np.where(fire[2], k, -1)
        if fast:
            lines, ent, cuts = kernels.transfer_rows(lines, ent, cuts, i, k, q)
        else:
            lines, ent, cuts = op.transfer_pop(lines, ent, cuts, i, k, q, mach)
        mach = machine_of(cuts, L)
    k = op.draw_machine(rng, cuts, L)
    ent = op.entrance_inversion_pop(ent, cuts, np.where(fire[3], k, no_machine), mach)
    if params.use_sorting:
        k = op.draw_machine(rng, cuts, L)
        k = np.where(fire[4], k, no_machine)
        if fast:
            lines, ent = kernels.sorting_rows(lines, ent, cuts, instance.line_field, instance.line_rank, k)
        else:
            lines, ent = op.sorting_pop(lines, ent, cuts, instance.line_field, instance.line_rank, k, mach)
    if params.use_greedy:  # each machine's greedy entrances on its own profile's d
        if fast:
            g = kernels.greedy_rows(lines, ent, cuts, *kernels.profile_args(instance), instance.start_flat)
        elif instance.has_profiles:
            g = op.greedy_pop(lines, ent, cuts, kernels.profile_flats(instance), delta, mach, instance.start_flat,
                              profile=instance.profiles)
        else:
            g = op.greedy_pop(lines, ent, cuts, instance.flat_distance, delta, mach, instance.start_flat)
        ent = np.where(fire[5][:, None], g, ent)
    return lines, ent, cuts, mach


def next_generation(rng: np.random.Generator, instance: Instance, params: OGAParams,
                    lines: np.ndarray, ent: np.ndarray, cuts: np.ndarray, values: np.ndarray,
                    mach: np.ndarray | None = None, delta: np.ndarray | None = None,
                    fast: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Selection, crossover and mutation: the offspring (lines, ent, cuts, mach), not yet scored."""
    P, L = lines.shape
    M = cuts.shape[1] + 1
    if mach is None:
        mach = machine_of(cuts, L)
    pairs = (P + 1) // 2
    par = roulette(rng, values, 2 * pairs)
    a, b = par[0::2], par[1::2]
    # children start as copies: first children of parent A, second of parent B
    idx = np.concatenate([a, b])[:P]
    nl, ne, nc = lines[idx], ent[idx], cuts[idx]
    do = np.flatnonzero(rng.random(pairs) < params.crossover)
    if do.size:
        # both children of each pair in one call: (A, B, choice) and (A, B, ~choice)
        from_b, u1 = op.draw_crossover(rng, do.size, L, M)
        u2 = rng.random((do.size, L + 1))
        a2, b2 = np.concatenate([a[do], a[do]]), np.concatenate([b[do], b[do]])
        choice, u = np.concatenate([from_b, ~from_b]), np.concatenate([u1, u2])
        if fast:
            out = kernels.crossover_rows(lines[a2], ent[a2], mach[a2], lines[b2], ent[b2], mach[b2],
                                         choice, u, M)
        else:
            out = op.crossover_pop(lines[a2], ent[a2], cuts[a2], lines[b2], ent[b2], cuts[b2],
                                   choice, u, mach[a2], mach[b2])
        dst = np.concatenate([do, do + pairs])
        keep = dst < P
        for arr, o in zip((nl, ne, nc), out):
            arr[dst[keep]] = o[keep]
    return mutate(rng, instance, params, nl, ne, nc, machine_of(nc, L), delta, fast)


def _scorer(instance: Instance, objective: str, fast: bool):
    """``f(lines, ent, cuts, mach) -> (P,)`` objective values (compiled or numpy)."""
    if not fast or instance.capacitated:  # capacitated: the refill programme's kernel (fasteval)
        return lambda li, en, cu, ma: population_objective(instance, li, en, cu, objective, ma)
    which = objective_index(objective)
    args = (*kernels.profile_args(instance), instance.line_length, instance.idle_speed, instance.work_speed,
            instance.idle_fuel, instance.work_fuel, *kernels.placement(instance), which)
    return lambda li, en, cu, ma: kernels.objective_rows(li, en, cu, *args)


@dataclass(frozen=True)
class OGAStats:
    """What an OGA run did (``Result.stats`` of :func:`solve_oga`).

    Attributes
    ----------
    history : tuple of float
        Best objective value of the initial population, then after each generation.
    generations : int
        Generations run (fewer than the budget when the time limit or an interrupt stopped it).
    evaluations : int
        Plans scored.
    compiled : bool
        Whether the compiled numba kernels ran (else the numpy reference operators,
        or the kernels as plain Python under ``NUMBA_DISABLE_JIT=1``).
    """

    history: tuple[float, ...]
    generations: int
    evaluations: int
    compiled: bool


def solve_oga(instance: Instance, objective: str, params: OGAParams | None = None, *, seed: int = 0,
              deadline: Deadline | None = None, warm_start: Solution | None = None,
              fast: bool | None = None) -> Result[OGAStats]:
    """Run OGA (or a variant, per ``params``) and return the best plan found.

    Parameters
    ----------
    instance : Instance
    objective : str
        distance, time or fuel (or an alias).
    params : OGAParams, optional
        Defaults to the paper's configuration; its generation budget stops the
        run unless the deadline comes first.
    seed : int
        Seed of the one source of randomness, ``numpy.random.default_rng(seed)``
        (reported as the result's seed).
    deadline : Deadline, optional
        Time limit and interrupt (polled once per generation).
    warm_start : Solution, optional
        A valid plan put into the initial population in place of one random
        plan; elitism keeps the best plan, so the result is never worse.
    fast : bool, optional
        Use the compiled kernels (:mod:`heuristics.kernels`); default: when numba
        is available (under a time limit only when they load without a
        first-ever compilation). Both paths take the same random choices; each
        is reproducible (same seed, same plan) on its own. ``True`` runs the
        kernels even when they are not compiled (``NUMBA_DISABLE_JIT=1``:
        plain Python, the compiled path's plan).

    Returns
    -------
    Result
        Status ``feasible`` (budget used), ``time_limit`` or ``interrupted``;
        ``stats`` an :class:`OGAStats`.
    """
    objective = parse_objective(objective)
    params = params or OGAParams()
    deadline = Deadline() if deadline is None else deadline
    seed = int(seed)
    rng = np.random.default_rng(seed)
    P, L, M = params.population, instance.n_lines, instance.n_machines
    lines, ent, cuts = random_population(rng, P, L, M)
    if warm_start is not None:
        validate(instance, warm_start)
        routes = tuple(warm_start.routes) + ((),) * (M - len(warm_start.routes))
        lines[0], ent[0], cuts[0] = Solution(routes).to_chromosome()
    mach = machine_of(cuts, L)
    delta = op.greedy_delta(kernels.profile_flats(instance) if instance.has_profiles else instance.flat_distance)
    if fast is None:
        # under a time limit, never pay a first-ever compilation (see kernels.loads_quickly), nor a load
        # from numba's cache that the time left cannot hold (KERNEL_LOAD_S)
        fast = (kernels.AVAILABLE if deadline.time_limit is None
                else kernels.loads_quickly() and (kernels.loaded_now() or deadline.remaining() >= KERNEL_LOAD_S))
    fast = bool(fast)  # True runs the row kernels even uncompiled (plain Python: the same plan, slowly)
    score_pop = _scorer(instance, objective, fast)
    values = score_pop(lines, ent, cuts, mach)
    history = [float(values.min())]
    evaluations = P
    done = 0
    for g in range(params.generations):
        if deadline.expired():
            log.info("OGA stopped after %d generations (%s)", g,
                     "interrupted" if deadline.interrupted() else "time limit")
            break
        nl, ne, nc, nm = next_generation(rng, instance, params, lines, ent, cuts, values, mach, delta,
                                         fast)
        nv = score_pop(nl, ne, nc, nm)
        evaluations += P
        best, worst = int(np.argmin(values)), int(np.argmax(nv))
        if values[best] < nv[worst]:
            nl[worst], ne[worst], nc[worst], nm[worst] = lines[best], ent[best], cuts[best], mach[best]
            nv[worst] = values[best]
        lines, ent, cuts, mach, values = nl, ne, nc, nm, nv
        history.append(float(values.min()))
        deadline.report(value=history[-1])
        done = g + 1
    b = int(np.argmin(values))
    status = Status.FEASIBLE if done == params.generations else stopped_status(deadline, Status.FEASIBLE)
    return Result.of(instance, decoded_solution(instance, objective, lines[b], ent[b], cuts[b]), objective,
                     status=status,
                     method=params.name, runtime_s=deadline.elapsed(), seed=seed,
                     warm_start_accepted=None if warm_start is None else True,
                     stats=OGAStats(tuple(history), done, evaluations, fast and kernels.AVAILABLE))
