r"""The best makespan lower bound the toolkit can prove within a deadline (and the plans found on the way).

:func:`makespan_bound` combines, in this order:

1. the combinatorial bound :func:`models.bounds.lower_bound` (no solver);
2. the set-partitioning LP bound by column generation
   (:func:`models.makespan.colgen.lp_bound`): bisection on T between the best bound
   so far and the start plan's makespan, each proven T a certificate
   :math:`t^* > T` (its first trial is :math:`T = (1 - 10^{-6})\,t(\text{start})`,
   which proves the start optimal whenever the LP is tight there);
3. price-and-branch (:func:`models.makespan.colgen.plan_from_columns`): the best plan
   made of the generated routes, a better plan when it beats the start (the
   bound is then rechecked against it: a plan within :math:`10^{-6}` of the
   bound is proven optimal);
4. when the LP converged below the plan and time is left, branch-and-price
   (:meth:`models.makespan.colgen.MakespanLP.branch_and_price`, elementary routes) on
   "is there a plan within :math:`(1 - 5\cdot10^{-7})\,t(\text{plan})`?": no
   proves the plan optimal, yes gives a better plan (and the question again).

Every bound reported is valid for the instance as given (no triangle
inequality or symmetry is assumed; a symmetric d only makes the pricing
faster), machines at yards with ready times included (each machine's routes
run from its start to its end after its ready time, :mod:`models.makespan.colgen`).
``stats.bound_method`` names the ingredient that gave the final bound.

Capacitated instances are taken as they are: the column generation's route
times are then lower bounds on the routes' times with their refill stops
(:class:`models.makespan.pricing.StopTerms`: at least
:math:`\max(0, \lceil (u_k + D) / Q_k \rceil - 1)` stops for a route of demand D,
each at least :math:`c_k = \tau_k + \delta_k / v^v_k` seconds, relaxed to the linear
:math:`c_k ((u_k + D) / Q_k - 1)`), lines a machine cannot take are never
offered to it, and every plan (the start's, the columns', branch-and-price's)
gets its optimal stops from :func:`instances.plans.refill.refill_plan` before the
evaluator scores it; a plan found that way is only a plan (the LP's
"feasible at T" is no plan within T), while every bound stays valid. When a
detour through a site saves more than a stop costs (some :math:`c_k < 0`, the
``valid`` flag of :func:`models.makespan.pricing.stop_terms`), the column
generation is skipped and the combinatorial bound is returned.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

from instances.evaluate import evaluate
from instances.instance import Instance
from instances.plans.construct import start_plan
from instances.plans.refill import refill_plan
from instances.result import Result, Status, stopped_status
from instances.solution import Solution
from instances.stopping import Deadline
from models.bounds import lower_bound
from models.makespan.colgen import ColgenParams, ColgenStats, MakespanLP, plan_from_columns
from models.makespan.pricing import Route, stop_terms

log = logging.getLogger(__name__)

#: Relative gap below which a plan counts as proven optimal (the MIP's default gap).
OPTIMAL_GAP = 1e-6
#: Names of :attr:`MakespanBoundStats.bound_method`.
BOUND_METHODS = ("combinatorial", "colgen", "branch-and-price")


@dataclass(frozen=True)
class BoundParams:
    """Settings of :func:`makespan_bound`."""

    colgen: ColgenParams = field(default_factory=ColgenParams)
    use_colgen: bool = True
    plan_share: float = 0.15      #: share of the time kept for price-and-branch and its rechecks
    plan_rounds: int = 2          #: price-and-branch rounds (each better plan is rechecked for optimality)
    branch: bool = True           #: branch-and-price when the LP converged below the plan
    seed: int = 0


@dataclass(frozen=True)
class MakespanBoundStats:
    """What each ingredient of :func:`makespan_bound` gave (``Result.stats``; CPU seconds of this process).

    Attributes
    ----------
    bound_method : str
        The ingredient that gave the final bound (:data:`BOUND_METHODS`).
    combinatorial : float
        :func:`models.bounds.lower_bound`.
    colgen : float or None
        The bound the column generation proved (None: not run).
    lp_feasible_at : float or None
        The smallest T at which the restricted master was feasible (the LP bound is at most that).
    plan_source : str
        ``start`` (the given plan), ``construct`` (:func:`instances.plans.construct.start_plan`),
        ``columns`` (price-and-branch) or ``branch-and-price``.
    """

    bound_method: str
    combinatorial: float
    colgen: float | None
    lp_feasible_at: float | None
    colgen_converged: bool
    colgen_stats: ColgenStats | None
    start_value: float
    plan_source: str
    branch_nodes: int
    cpu_s: float


def makespan_bound(instance: Instance, deadline: Deadline | None = None, start: Solution | None = None,
                   params: BoundParams = BoundParams()) -> Result[MakespanBoundStats]:
    """The best makespan bound provable before ``deadline`` (see the module docstring).

    Parameters
    ----------
    instance : Instance
    deadline : Deadline, optional
        Bounds the whole call and carries the interrupt flag (a valid bound is
        returned whenever it stops). Default: no limit.
    start : Solution, optional
        The best plan known (e.g. routing's or a heuristic's); without one,
        :func:`instances.plans.construct.start_plan`.

    Returns
    -------
    Result
        ``bound`` (<= t*), the best plan seen (``optimal`` when within
        :data:`OPTIMAL_GAP` of the bound), ``stats`` a :class:`MakespanBoundStats`.
    """
    deadline = Deadline() if deadline is None else deadline
    c0 = time.process_time()
    comb = lower_bound(instance, "time")
    if start is None:
        start = _with_stops(instance, tuple(tuple(r) for r in start_plan(instance, "time")))
        source = "construct"
    else:
        source = "start"
    M = instance.n_machines
    routes = tuple(start.routes) + ((),) * (M - len(start.routes))
    refills = tuple(start.stops(k) for k in range(M)) if instance.capacitated else ()
    start = Solution(tuple(tuple((int(p), int(e)) for p, e in r) for r in routes), refills=refills)
    value = start_value = evaluate(instance, start).makespan
    plan = start
    bound, method = comb, "combinatorial"
    cg = None
    bp_nodes = 0
    stops = stop_terms(instance)
    if stops is not None and not stops.valid:
        log.info("makespan bound: a detour through a site saves more than a stop costs; combinatorial bound only")
    if (value - bound > OPTIMAL_GAP * value and params.use_colgen and not deadline.expired()
            and (stops is None or stops.valid)):
        lp = MakespanLP(instance, params.colgen)
        lp.add_routes(list(start.routes))
        cg = lp.bisect(bound, value, deadline.sub(1.0 - params.plan_share))
        if cg.bound > bound:
            bound, method = cg.bound, "colgen"
        for _ in range(params.plan_rounds):
            if value - bound <= OPTIMAL_GAP * value or deadline.expired():
                break
            col = plan_from_columns(instance, lp.pool, value, deadline.sub(0.5), lb=bound, seed=params.seed)
            if col is None:
                break
            cand = _with_stops(instance, col.routes)
            v = evaluate(instance, cand).makespan
            if v >= value * (1 - 1e-12):
                break
            plan, value, source = cand, v, "columns"
            lp.add_routes(list(col.routes))
            # a better plan: try again to prove it optimal (and tighten the bracket below it)
            cg = lp.bisect(bound, value, deadline)
            if cg.bound > bound:
                bound, method = cg.bound, "colgen"
        # the LP converged below the plan: branch-and-price on "a plan within T?" at T just below the plan
        # (elementary routes): infeasible proves the plan optimal, feasible gives a better plan
        while (params.branch and cg is not None and cg.converged and value - bound > OPTIMAL_GAP * value
               and not deadline.expired()):
            T = value * (1.0 - 0.5 * OPTIMAL_GAP)
            status, routes_bp, nodes = lp.branch_and_price(T, deadline)
            bp_nodes += nodes
            log.info("branch-and-price at %.6g: %s after %d nodes", T, status, nodes)
            if status == "infeasible":
                bound, method = T, "branch-and-price"
            elif status == "feasible" and routes_bp is not None:
                cand = _with_stops(instance, routes_bp)
                v = evaluate(instance, cand).makespan
                if v >= value * (1 - 1e-12):
                    break
                plan, value, source = cand, v, "branch-and-price"
                lp.add_routes(list(routes_bp))
            else:
                break
    proven = value - bound <= OPTIMAL_GAP * value
    stats = MakespanBoundStats(method, comb, None if cg is None else cg.bound,
                               None if cg is None else cg.lp_feasible_at, bool(cg is not None and cg.converged),
                               None if cg is None else cg.stats, start_value, source, bp_nodes,
                               round(time.process_time() - c0, 3))
    status = Status.OPTIMAL if proven else stopped_status(deadline, Status.FEASIBLE)
    return Result.of(instance, plan, "time", status=status, method="colgen", runtime_s=deadline.elapsed(),
                     bound=min(bound, value), stats=stats)


def _with_stops(instance: Instance, routes: tuple[Route, ...]) -> Solution:
    """The plan of ``routes`` (their order and assignment), with its optimal refill stops when capacitated
    (:func:`instances.plans.refill.refill_plan`, the time objective; uncapacitated: the routes as they are)."""
    return refill_plan(instance, Solution(routes), "time")


__all__ = ["makespan_bound", "BoundParams", "MakespanBoundStats", "BOUND_METHODS", "OPTIMAL_GAP"]
