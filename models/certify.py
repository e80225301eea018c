r"""Certify a plan: warm-start the exact solvers from it, prove a bound, say how far it can be.

:func:`certify_plan` takes a plan (usually a heuristic's
:class:`~instances.result.Result`), hands it as the warm start to the MIP
(:func:`models.mip.solve_mip`, which proves a lower bound), the OR-Tools
routing model (:func:`models.routing.solve_routing`, plans only) or both, and
turns the best bound -- the MIP's or the solver-free
:func:`models.bounds.lower_bound`, whichever is larger -- into the plan's
certified gap with :func:`models.certificate.certify_value`.

Makespan (``objective="time"`` with ``exact`` ``mip`` or ``both``): before the
MIP, :func:`models.makespan.bounds.makespan_bound` (set-partitioning LP by
column generation, price-and-branch, branch-and-price) runs from the best
plan on :data:`MAKESPAN_SHARE` of the time left; its plan competes like a
solver's (``solvers`` entry ``colgen``) and its bound is handed to the MIP
(a row on the makespan) and competes for the final bound. When it proves its
plan optimal the MIP is skipped. ``bound_source`` names the winner:
``mip``, ``combinatorial``, or the makespan bound's ingredient ``colgen`` /
``branch-and-price``, or ``trips``, or ``flow``.

Capacity (a capacitated instance, ``exact`` ``mip`` or ``both``): before the MIP, the trip covering
LP of :mod:`models.trips` (with its cuts, branched towards the best plan's value:
:func:`models.trips.trip_branch_and_bound`) runs on :data:`TRIP_SHARE` of the time left for distance and
fuel (:data:`TRIP_ALONE_SHARE` where the capacitated MIP does not run: above its size); its bound (the
least over the open nodes when it stops; the Lagrangian one when the root stops early) is handed on and
competes for the final bound (``trips``); when it proves the plan optimal the column generation and the
MIP are skipped. The capacitated makespan (the trip LP with its machine time rows, from the combinatorial
bound): where every plan needs a refill stop (:func:`models.bounds.stops_needed`), the trip bound runs on
:data:`TRIP_MAKESPAN_SHARE` and the column generation is left out (its stops are charged their least time
only: on the sprayer farms with stops it never rose above the combinatorial bound), unless the farm is
above :data:`TRIP_MAX_LINES` for the trip bound; where the tanks hold
every line together, the column generation's route LP runs first (it was the stronger there) and the trip
bound gets :data:`TRIP_AFTER_COLGEN_SHARE` of what it leaves.

Distance and fuel without capacity (``exact`` ``mip`` or ``both``): before the MIP, the arc-flow LP
with subtour cuts of :mod:`models.flow_bound` runs on :data:`FLOW_SHARE` of the time left; its bound is
handed to the MIP and competes for the final bound (``flow``). Above :data:`FLOW_ONLY_LINES` lines the
MIP is skipped (its model takes most of the time to build and its bound is the weaker one there) and the
flow bound has all the time left; for the makespan, above :data:`MAKESPAN_MIP_MAX_LINES` lines, likewise:
the MIP is not built and the column generation is left out as well (it gave no bound above the
combinatorial one on 510 and 1012 lines, nor on a 510-line sprayer farm): without capacity
:func:`models.flow_bound.makespan_flow_bound` (the flow LP's least idle distance of the plans with enough
working machines, charged in the time LP) has :data:`MAKESPAN_FLOW_SHARE` of the time left (``flow``); with
capacity the combinatorial bound (with its reach bound) stands alone. What they leave, :func:`edvrp.certify`
gives to the memetic search.

Time (one :class:`~instances.stopping.Deadline` for the whole call): with
``exact="both"`` routing runs first on :data:`ROUTING_SHARE` of what is left
(it only searches for plans) and the MIP gets the rest, warm-started from the
better plan, so its bound certifies the best plan of both. A solver left
with less than :data:`MIN_SOLVER_SECONDS` is skipped (logged) rather than
overrunning the limit. The solvers stop :data:`FINISH_RESERVE_S` (plus
:data:`FINISH_RESERVE_PER_LINE_S` a line) before the limit, which leaves time for the certificate, the
plan's re-evaluation and the caller's writing.

The returned :class:`~instances.result.Result` is the *best plan found*:
``value``, ``bound``, ``gap`` and ``status`` are the best plan's (``optimal``
when the bound proves it); the certificate of the given plan (its certified
gap, whether an exact solver improved on it) is in ``stats``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

from instances.errors import EdvrpError
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.result import Result, Status, stopped_status
from instances.solution import Solution
from instances.stopping import Deadline, DeadlineReached, hard_stop
from models.certificate import DEFAULT_TOLERANCE, Certificate, certify_value

log = logging.getLogger(__name__)

EXACT = ("mip", "routing", "both")
ROUTING_SHARE = 1 / 3
#: makespan: share of the time left (after routing) for models.makespan.bounds before the MIP
MAKESPAN_SHARE = 0.8
#: share of the time left that the capacitated trip bound may use before the MIP
TRIP_SHARE = 0.6
#: the same where the capacitated MIP is too large to run (what is left goes back to the heuristic)
TRIP_ALONE_SHARE = 0.9
#: the capacitated makespan whose plans need stops: share of the time left for the trip bound before the MIP (the
#: column generation is left out there); on spray-f4-s2605 its branching reached 3.41 % in 27 s, 2.11 % in 45 s
TRIP_MAKESPAN_SHARE = 0.9
#: the capacitated makespan whose plans need no stop: the trip bound's share of what the column generation leaves
TRIP_AFTER_COLGEN_SHARE = 0.6
#: largest farm for the trip bound: one compiled pricing call cannot be stopped by the clock
TRIP_MAX_LINES = 300
#: distance and fuel without capacity: share of the time left for the flow bound (models.flow_bound) before the MIP
FLOW_SHARE = 0.5
#: above this many lines (distance and fuel without capacity) the MIP is skipped and the flow bound gets its time:
#: on a 510-line farm at 60 s the MIP's bound was 21729 m after 33 s, the flow bound's 22089 m after 28 s
FLOW_ONLY_LINES = 300
#: above this many lines the makespan's MIP is skipped too and the column generation gets its time: on a 510-line,
#: 10-machine farm at 300 s the MIP's build ran 8.5 s past its share (the command ended at 308.75 s, 5.9 GB peak
#: RSS) and its bound was the combinatorial one handed to it
MAKESPAN_MIP_MAX_LINES = 300
#: above MAKESPAN_MIP_MAX_LINES, the makespan without capacity: the flow bound's share of the time left (the rest goes
#: to the memetic search): on 1012 lines at 60 s it reached 21538.7 s with this share and 21538.6 s with all the
#: time, and at 300 s the memetic search's 112 s after it took the plan from 22463.0 to 22405.7 s
MAKESPAN_FLOW_SHARE = 0.6
MIN_SOLVER_SECONDS = 0.05
#: seconds of a time limit kept for what follows the solvers (the certificate, re-scoring the plan, writing it),
#: plus FINISH_RESERVE_PER_LINE_S a line: at load 8 the CLI ended 0.16, 0.24 and 0.37 s after certify returned
#: on 510, 1012 and 1881 lines
FINISH_RESERVE_S = 0.1
FINISH_RESERVE_PER_LINE_S = 1.5e-4
#: routing's own limit when the whole call has none (guided local search never stops)
ROUTING_DEFAULT_SECONDS = 60.0


@dataclass(frozen=True)
class CertifyStats:
    """The certificate of a plan (``Result.stats`` of :func:`certify_plan`).

    Attributes
    ----------
    start : Result
        The certified plan (e.g. the heuristic's result), as given.
    certificate : Certificate
        Its certified gap against the best bound and the best plan found.
    solvers : tuple of (name, Result)
        Every exact solver's own result, in the order they ran.
    bound_source : str or None
        Which gave the bound: ``mip``, ``combinatorial`` (:func:`models.bounds.lower_bound`), for the
        makespan ``colgen`` / ``branch-and-price`` (:func:`models.makespan.bounds.makespan_bound`),
        ``trips`` (capacitated instances, :func:`models.trips.trip_bound`) or ``flow``
        (distance and fuel without capacity, :func:`models.flow_bound.flow_bound`).
    time_limit : float or None
    """

    start: Result
    certificate: Certificate
    solvers: tuple[tuple[str, Result], ...]
    bound_source: str | None
    time_limit: float | None

    @property
    def verdict(self) -> str:
        """``proven_optimal``, ``improved``, ``gap`` or ``no_bound`` (see :class:`Certificate`)."""
        return self.certificate.status

    def solver(self, name: str) -> Result | None:
        return dict(self.solvers).get(name)


def certify_tolerance(mip_params: Any, tolerance: float | None) -> float:
    """The certified gap at or below which a plan counts as proven: ``tolerance``, else the MIP's gap."""
    return (mip_params.mip_gap or DEFAULT_TOLERANCE) if tolerance is None else tolerance


def _stops_needed(instance: Instance) -> int:
    """The least number of refill stops of any plan (0: the machines' room left in their tanks holds every line's
    demand together; :func:`models.bounds.stops_needed` with every machine working)."""
    from models.bounds import capacity_terms, stops_needed

    return stops_needed(capacity_terms(instance), range(instance.n_machines))


def _capacitated(instance: Instance, relaxed: Result, fallback: Solution) -> Result:
    """The makespan bound of ``instance`` without its capacity (``relaxed``) as a result for ``instance``: the
    bound as it is, the plan with its optimal stops (:func:`instances.plans.refill.refill_plan`); a plan that
    cannot get them (a line over its machine's capacity) gives way to ``fallback`` (a plan of ``instance``)."""
    from instances.plans.refill import refill_plan
    from models.makespan.bounds import OPTIMAL_GAP

    try:
        plan = refill_plan(instance, Solution(relaxed.solution.routes), "time")
    except EdvrpError:
        plan = fallback

    res = Result.of(instance, plan, "time", status=relaxed.status, method=relaxed.method,
                    runtime_s=relaxed.runtime_s, bound=relaxed.bound, seed=relaxed.seed, stats=relaxed.stats)
    if res.status is Status.OPTIMAL and (res.bound is None or res.value - res.bound > OPTIMAL_GAP * res.value):
        res = res.replace(status=Status.FEASIBLE)  # optimal without capacity; with its stops, perhaps not
    return res


def _pricing_ready() -> bool:
    """Whether the makespan bound's compiled pricing runs without compiling first."""
    from models.makespan.pricing import kernels_ready

    return kernels_ready()


def load_solvers() -> None:
    """Import what :func:`certify_plan` always runs (the bounds, the MIP and scipy's graph module that both use:
    0.3-0.8 s on a loaded machine), so a caller splitting its time limit splits the time really left."""
    import scipy.sparse.csgraph  # noqa: F401  (the combinatorial bound's shortest paths; imported lazily there)

    import models.bounds
    import models.mip.solve  # noqa: F401


def certify_plan(instance: Instance, objective: str, start: Result, *, exact: str = "mip",
                 deadline: Deadline | None = None, seed: int = 0, mip_params: Any = None,
                 tolerance: float | None = None, use_simple_bound: bool = True,
                 use_makespan_bound: bool = True, incumbent: Result | None = None,
                 use_flow_bound: bool = True) -> Result[CertifyStats]:
    """Certify ``start``: warm-start ``exact`` from it and bound its gap (see the module docstring).

    Parameters
    ----------
    start : Result
        The plan to certify (any method's result for ``instance`` and ``objective``).
    exact : {"mip", "routing", "both"}
    deadline : Deadline, optional
        The clock of the whole call (default: no limit; the MIP then runs to
        optimality and routing gets :data:`ROUTING_DEFAULT_SECONDS`).
    seed : int
        The MIP's ``random_seed``.
    mip_params : models.mip.MipParams, optional
    tolerance : float, optional
        Certified gap at or below which the plan is proven optimal (default: the MIP's gap).
    use_simple_bound : bool
        Also use :func:`models.bounds.lower_bound` and keep the larger bound.
    use_makespan_bound : bool
        Makespan with the MIP: run :func:`models.makespan.bounds.makespan_bound` first (module docstring).
    incumbent : Result, optional
        Another plan known for the same objective (e.g. the memetic search's): the exact solvers
        start from the better of it and ``start`` (listed in ``stats.solvers`` under its method);
        the certificate remains ``start``'s.
    use_flow_bound : bool
        Distance and fuel without capacity, with the MIP: run :func:`models.flow_bound.flow_bound` first; the
        makespan without capacity above :data:`MAKESPAN_MIP_MAX_LINES` lines:
        :func:`models.flow_bound.makespan_flow_bound` in place of the column generation (module docstring).
    """
    from models.bounds import lower_bound, timed
    from models.mip import MipParams, solve_mip
    from models.mip.solve import prepare_mip

    objective = parse_objective(objective)
    if exact not in EXACT:
        raise EdvrpError(f"exact: {exact!r} is not one of {', '.join(EXACT)}")
    if start.objective != objective:
        raise EdvrpError(f"start: a plan for {start.objective}, certified for {objective}")
    whole = Deadline() if deadline is None else deadline
    # the solvers stop FINISH_RESERVE_S before the limit: the certificate, the plan's re-evaluation and the
    # caller's writing come after them, inside the limit (a 510-line makespan certify ended 0.35 s late)
    deadline = whole
    if whole.time_limit is not None:
        reserve = FINISH_RESERVE_S + FINISH_RESERVE_PER_LINE_S * instance.n_lines
        deadline = whole.sub(1.0, seconds=max(0.0, whole.remaining() - reserve))
    mip_params = MipParams() if mip_params is None else mip_params
    best = start
    deadline.report(value=start.value)
    solvers: list[tuple[str, Result]] = []
    skipped = False  # a solver left out for lack of time: the result stopped at the time limit
    # the combinatorial bound before the solvers, inside the deadline: it takes a fraction of a second on large
    # farms (0.28 s on a 52-line, 7-machine one), and after a solver that used all the time it ran past it
    # (it polls no deadline: at 600 lines with 10 machines the makespan's 1023 LPs take a minute, so a
    # timer stops it at the deadline and the solvers' bounds stand alone)
    # whether the makespan bound's kernels are compiled: asked first, as its import (0.24 s of a loaded machine at
    # 510 lines) came after a combinatorial bound stopped at the limit and ran the command past it
    pricing_ready = not (exact in ("mip", "both") and objective == "time" and use_makespan_bound
                         and deadline.time_limit is not None and not _pricing_ready())
    simple = None
    if use_simple_bound:
        try:
            with hard_stop(deadline, timed(instance)):
                simple = lower_bound(instance, objective)
            deadline.report(bound=simple)
        except DeadlineReached:
            log.warning("the combinatorial bound ran out of time")
    from models.mip.capacitated import MAX_LINES as MIP_CAPACITY_LINES

    # the capacitated MIP is for small farms: beyond its size the other bounds stand alone (not a skip for time)
    mip_fits = not (instance.capacitated and instance.n_lines > MIP_CAPACITY_LINES)
    use_flow = (exact in ("mip", "both") and objective in ("distance", "fuel") and use_flow_bound
                and not instance.capacitated)
    # large farms, distance and fuel: the MIP left out, the flow bound has its time (module docstring)
    flow_only = use_flow and instance.n_lines > FLOW_ONLY_LINES
    # large farms, makespan: the MIP left out as well (the column generation and the combinatorial bound stand)
    makespan_large = objective == "time" and instance.n_lines > MAKESPAN_MIP_MAX_LINES
    if exact in ("mip", "both") and mip_fits and not flow_only and not makespan_large:
        # the MIP model chosen and its module (Pyomo's, for the directed model: ~1 s) imported now, inside the
        # time the other solvers leave, not after them, where it would run past the deadline
        prepare_mip(instance, objective, mip_params, deadline)

    def better(res: Result) -> None:
        nonlocal best
        if res.value < best.value - 1e-12 * max(1.0, best.value):
            best = res
            deadline.report(value=res.value)

    if incumbent is not None:
        if incumbent.objective != objective:
            raise EdvrpError(f"incumbent: a plan for {incumbent.objective}, certified for {objective}")
        solvers.append((incumbent.method, incumbent))
        better(incumbent)

    if exact in ("routing", "both"):
        if deadline.time_limit is None:
            sub = Deadline(ROUTING_DEFAULT_SECONDS)
        else:
            sub = deadline.sub(ROUTING_SHARE if exact == "both" else 1.0)
        if sub.time_limit is not None and sub.time_limit >= MIN_SOLVER_SECONDS and not deadline.expired():
            from models.routing import solve_routing  # OR-Tools: 0.7 s to import on a loaded machine, only if it runs

            r = solve_routing(instance, objective, deadline=sub, warm_start=best.solution)
            solvers.append(("routing", r))
            better(r)
        else:
            skipped = True
            log.warning("routing skipped: %.3f s left of the time limit", deadline.remaining())
    bound = None
    source = None
    proven_by_colgen = False
    tol = certify_tolerance(mip_params, tolerance)

    def proves(b: float | None) -> bool:
        return b is not None and best.value - b <= tol * abs(best.value)

    def raise_bound(value: float | None, name: str, margin: float = 0.0) -> None:
        """Take ``value`` as the bound, named ``name`` and reported, where it beats the bound by ``margin``."""
        nonlocal bound, source
        if value is not None and (bound is None or value > bound * (1 + margin)):
            bound, source = value, name
            deadline.report(bound=bound)

    if not pricing_ready:
        # a first-ever compilation of the pricing kernels (tens of seconds) would break the time limit
        log.warning("makespan bound skipped: the pricing kernels are not compiled yet (run "
                    "python -c 'from models.makespan.pricing import compile_kernels; compile_kernels()' once)")
        use_makespan_bound = False
    # the capacitated makespan: with stops needed the trip bound leads and the column generation is left out
    # (at most the combinatorial bound on the five sprayer farms with stops, 45 s each on two of them); with
    # none needed the column generation's route LP leads (spray-f3-s2601: 777-785 s against the trip LP's 755 s)
    # and runs first
    loaded_makespan = objective == "time" and instance.capacitated
    stops_needed = loaded_makespan and _stops_needed(instance) > 0
    run_trips = (exact in ("mip", "both") and instance.capacitated and instance.n_lines <= TRIP_MAX_LINES)
    colgen_left_out = stops_needed and run_trips
    # large farms, makespan without capacity: the flow bound in place of the column generation (510 lines, 10
    # machines: 17448.9 s in 41 s against the combinatorial 17301.7 s; the column generation gave no bound above
    # the combinatorial one there in 128-141 s, and at 1012 lines the memetic search's 112 s in its place took the
    # plan from 22463.0 to 22405.7 s)
    run_makespan_flow = (exact in ("mip", "both") and objective == "time" and makespan_large and use_flow_bound
                         and not instance.capacitated)
    # large capacitated farms, makespan: the column generation left out too, its time to the memetic search (510
    # lines, 10 sprayers, 226 stops: 38 s for 17301.7 s, the bound of the farm without its tanks, against the
    # combinatorial 42370.2 s with the reach bound; once it ran to 64.8 s of a 60 s certify)
    colgen_too_large = makespan_large and instance.capacitated
    run_colgen = (exact in ("mip", "both") and objective == "time" and use_makespan_bound and not colgen_left_out
                  and not run_makespan_flow and not colgen_too_large)

    def trips() -> None:
        from models.trips import trip_branch_and_bound

        # the trip covering LP (models.trips), branched towards the best plan's value: the capacitated bound, a
        # share of what is left (valid wherever the branching stops); the makespan's starts from the
        # combinatorial bound
        if objective != "time":
            share = TRIP_SHARE if mip_fits else TRIP_ALONE_SHARE
        else:
            share = TRIP_MAKESPAN_SHARE if stops_needed else TRIP_AFTER_COLGEN_SHARE
        floor = simple if objective == "time" and simple is not None else 0.0
        tb = trip_branch_and_bound(instance, objective, deadline.sub(share), upper=best.value, floor=floor)
        log.info("trip bound %s (root %s, %d nodes, %d open, proven: %s)", tb.bound, tb.root, tb.nodes, tb.open,
                 tb.proven)
        # a makespan trip bound at its floor is the combinatorial bound's (to the node MIPs' tolerance): it is not
        # named the source
        if tb.bound is not None and (floor == 0.0 or tb.bound > floor * (1 + 1e-7)):
            raise_bound(tb.bound, "trips")

    def colgen() -> None:
        nonlocal proven_by_colgen
        from models.bounds import site_shortcut_free
        from models.makespan.bounds import BoundParams, makespan_bound

        sub = deadline.sub(1.0 if makespan_large else MAKESPAN_SHARE)
        if loaded_makespan and site_shortcut_free(instance):
            # no stop needed and no detour through a site shorter than the direct leg: the makespan of the
            # instance without capacity bounds this one's (models.bounds), and its route LP converges sooner
            # (spray-f3-s2601 in 36 s: 790.3 s converged, 785.0 s with the loads in the labels, not converged)
            c = _capacitated(instance, makespan_bound(instance.without_capacity(), sub,
                                                      start=Solution(best.solution.routes),
                                                      params=BoundParams(seed=seed)), best.solution)
        else:
            # capacity natively: labels carry their load and pay the least time of the stops they need, plans get
            # their stops from refill_plan (models.makespan.pricing.StopTerms)
            c = makespan_bound(instance, sub, start=best.solution, params=BoundParams(seed=seed))
        solvers.append(("colgen", c))
        better(c)
        raise_bound(c.bound, c.stats.bound_method)
        proven_by_colgen = c.status is Status.OPTIMAL
        log.info("makespan bound %.6g (%s), plan %.6g", c.bound, c.stats.bound_method, c.value)

    def makespan_flow() -> None:
        from models.flow_bound import makespan_flow_bound

        fb = makespan_flow_bound(instance, deadline.sub(MAKESPAN_FLOW_SHARE), plan=best.solution, upper=best.value)
        log.info("makespan flow bound %s (idle at least %s m; %s, %d rounds, %d cuts, %.2f s)", fb.bound, fb.lp,
                 fb.status, fb.rounds, fb.cuts, fb.seconds)
        raise_bound(fb.bound, "flow")

    if colgen_left_out and use_makespan_bound and exact in ("mip", "both"):
        log.info("makespan bound skipped: the plans need refill stops, the trip bound has the time")
    if run_makespan_flow and use_makespan_bound:
        log.info("makespan column generation skipped: above %d lines the makespan flow bound has the time",
                 MAKESPAN_MIP_MAX_LINES)
    if colgen_too_large and use_makespan_bound and exact in ("mip", "both"):
        log.info("makespan column generation skipped: above %d lines with capacity the combinatorial bound stands",
                 MAKESPAN_MIP_MAX_LINES)
    if loaded_makespan and not stops_needed:
        steps = [(run_colgen, colgen), (run_trips, trips)]
    else:
        steps = [(run_trips, trips), (run_makespan_flow, makespan_flow), (run_colgen, colgen)]
    for runs, step in steps:
        if runs and not deadline.expired() and not proves(bound):
            step()
    if use_flow and not deadline.expired():
        from models.flow_bound import flow_bound

        # the arc-flow LP with subtour cuts (models.flow_bound): every round's bound is valid; on large farms
        # it has the time the MIP would get (the MIP's bound is weaker there and its build takes most of it)
        fb = flow_bound(instance, objective, deadline.sub(1.0 if flow_only else FLOW_SHARE),
                        plan=best.solution)
        log.info("flow bound %s (%s, %d rounds, %d cuts, %.2f s)", fb.bound, fb.status, fb.rounds, fb.cuts,
                 fb.seconds)
        raise_bound(fb.bound, "flow")
    if exact in ("mip", "both") and proven_by_colgen:
        log.info("mip skipped: the makespan bound proves the plan optimal")
    elif exact in ("mip", "both") and source in ("flow", "trips") and proves(bound):
        log.info("mip skipped: the %s bound proves the plan optimal", "flow" if source == "flow" else "trip")
    elif exact in ("mip", "both") and not mip_fits:
        log.info("mip skipped: the capacitated model is for farms of at most %d lines", MIP_CAPACITY_LINES)
    elif exact in ("mip", "both") and flow_only:
        log.info("mip skipped: above %d lines the flow bound has the time (distance and fuel)", FLOW_ONLY_LINES)
    elif exact in ("mip", "both") and makespan_large:
        log.info("mip skipped: above %d lines the makespan bound has the time", MAKESPAN_MIP_MAX_LINES)
    elif exact in ("mip", "both"):
        if (deadline.time_limit is None or deadline.remaining() >= MIN_SOLVER_SECONDS) and not deadline.expired():
            m = solve_mip(instance, objective, mip_params, warm_start=best.solution, seed=seed,
                          deadline=deadline.sub(1.0), bound=bound)
            solvers.append(("mip", m))
            better(m)
            # the MIP's bound includes the one handed to it: it wins only when strictly larger
            raise_bound(m.bound, "mip", margin=1e-12)
        else:
            skipped = True
            log.warning("mip skipped: %.3f s left of the time limit", deadline.remaining())
    if simple is not None and (bound is None or simple > bound):
        bound, source = simple, "combinatorial"
    elif simple is not None and bound is not None and source == "mip" and simple >= bound * (1 - 1e-9):
        source = "combinatorial"  # the MIP's bound is the combinatorial one it started from (it added nothing)
    cert = certify_value(start.value, bound, best.value, tolerance=tol)
    proven = cert.incumbent_gap is not None and cert.incumbent_gap <= tol
    if proven:
        status = Status.OPTIMAL
    else:
        status = stopped_status(deadline, Status.TIME_LIMIT if skipped else Status.FEASIBLE)
        if status is not Status.TIME_LIMIT and whole.time_limit is not None and deadline.timed_out():
            status = Status.TIME_LIMIT
        if any(r.status is Status.INTERRUPTED for _, r in solvers) or deadline.interrupted():
            status = Status.INTERRUPTED
    stats = CertifyStats(start, cert, tuple(solvers), source, whole.time_limit)
    plan = Solution(best.solution.routes, refills=best.solution.refills)  # a capacitated plan keeps its stops
    return Result.of(instance, plan, objective, status=status, method=best.method,
                     runtime_s=whole.elapsed(), bound=cert.bound, seed=best.seed,
                     warm_start_accepted=None, stats=stats)


__all__ = ["certify_plan", "load_solvers", "CertifyStats", "EXACT", "ROUTING_SHARE", "MAKESPAN_SHARE", "TRIP_SHARE",
           "TRIP_ALONE_SHARE", "TRIP_MAKESPAN_SHARE", "TRIP_AFTER_COLGEN_SHARE",
           "FLOW_SHARE", "FLOW_ONLY_LINES", "MAKESPAN_MIP_MAX_LINES", "MAKESPAN_FLOW_SHARE", "MIN_SOLVER_SECONDS",
           "FINISH_RESERVE_S",
           "FINISH_RESERVE_PER_LINE_S"]
