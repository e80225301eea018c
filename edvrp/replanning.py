"""``edvrp.replan``: a breakdown (or any change) at time T, and a new plan for what is left, with its gap.

:func:`replan` simulates the plan to T (:func:`instances.plans.residual.simulate`:
done lines, the line each available machine finishes, the lines dropped by
unavailable machines), cuts the residual instance
(:func:`instances.plans.residual.residual_instance`: the pool of lines, the machines
where they will be and when, as ``edvrp-matrix/2``), solves it with any
registered method through :func:`edvrp.solve` -- warm-started, where the method
takes one, from the old plan continued (:func:`instances.plans.residual.carry_over`),
so the new plan is never worse than patching the old one -- and merges the new
plan back (:func:`instances.plans.residual.merge`: the combined values of the whole
operation, every line served exactly once).

The new plan's **certified gap** is (v - b) / v with b the larger of the
method's bound (the MIP's, brute force's) and the solver-free
:func:`models.bounds.lower_bound` of the residual instance, so a heuristic's
plan is certified too (usually more loosely). With ``certify`` (``mip``,
``routing`` or ``both``) the method's plan is then handed to
:func:`models.certify.certify_plan` as its warm start, as ``edvrp certify``
does: the method gets :data:`METHOD_SHARE` of the time limit, the exact
solvers the rest; the new plan is the best plan found, certified by the best
bound.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.plans.residual import (
    Combined,
    Residual,
    Snapshot,
    carry_over,
    machine_indices,
    merge,
    residual_instance,
    simulate,
    summary,
)
from instances.result import Result, relative_gap
from instances.solution import Solution

log = logging.getLogger(__name__)

DEFAULT_METHOD = "oga"
#: with ``certify`` and a time limit: the method's share of it (the exact solvers get the rest)
METHOD_SHARE = 0.25


@dataclass(frozen=True)
class Replan:
    """What :func:`replan` found.

    Attributes
    ----------
    snapshot : Snapshot
        Every machine at T and the pool.
    residual : Residual
        The residual instance (``residual.instance``) and its map back to the original.
    result : Result
        The new plan, a solution of the residual instance (re-scored by the one evaluator).
    carry : Solution
        The old plan continued on the residual (the warm start where the method takes one).
    carry_value : float
        Its value of the objective.
    combined : Combined
        The whole operation: done + committed + new.
    before : dict
        The original plan's values (distance, time, fuel), as planned.
    bound : float or None
        The best lower bound on the residual objective (the method's or the combinatorial one).
    bound_source : str or None
        ``method``, ``certify`` (the exact solvers of ``certify``) or ``combinatorial``.
    gap : float or None
        The new plan's certified gap (value - bound) / value.
    method_result : Result or None
        With ``certify``: the method's own plan (``result`` is then the best plan found).
    runtime_s : float
        Wall-clock seconds of the whole re-plan.
    """

    snapshot: Snapshot
    residual: Residual
    result: Result
    carry: Solution
    carry_value: float
    combined: Combined
    before: dict[str, float]
    bound: float | None
    bound_source: str | None
    gap: float | None
    method_result: Result | None = None
    runtime_s: float = 0.0

    @property
    def objective(self) -> str:
        return self.result.objective

    def to_dict(self) -> dict[str, Any]:
        """The ``replan --json`` object (see the README)."""
        from instances.formats.io import clean_json

        r = self.result
        return clean_json({
            "instance": self.snapshot_instance, "objective": self.objective, **summary(self.snapshot),
            "before": self.before, "combined": self.combined.values,
            "carry_over": {"value": self.carry_value, "values": evaluate(self.residual.instance, self.carry).values},
            "new": {"method": r.method, "status": r.status.value, "value": r.value, "values": r.values,
                    "runtime_s": r.runtime_s, "bound": self.bound, "bound_source": self.bound_source,
                    "gap": self.gap, "warm_start_accepted": r.warm_start_accepted},
            "method": None if self.method_result is None else {
                "method": self.method_result.method, "value": self.method_result.value,
                "status": self.method_result.status.value, "runtime_s": self.method_result.runtime_s},
            "residual": {"name": self.residual.instance.name, "lines": self.residual.instance.n_lines,
                         "machines": [m.name for m in self.residual.instance.machines],
                         "yards": self.residual.instance.n_yards},
            "routes": [[list(s) for s in route] for route in self.combined.routes], "runtime_s": self.runtime_s,
        })

    @property
    def snapshot_instance(self) -> str | None:
        return self.residual.instance.meta.get("residual", {}).get("of")


def replan(instance: Instance, plan: Solution, at: float, objective: str, method: str = DEFAULT_METHOD, *,
           unavailable: Sequence[str] = (), time_limit: float | None = None, seed: int = 0,
           params: Any = None, warm: bool = True, certify: str | None = None,
           on_residual: Callable[[Residual], None] | None = None) -> Replan:
    """Re-plan ``plan`` of ``instance`` at time ``at`` (seconds) with ``unavailable`` machines (names) stopped.

    Parameters
    ----------
    instance, plan : the original instance and a valid plan of it.
    at : float
        T, in the plan's seconds (0 = when it starts).
    objective : the objective of the new plan (distance, time, fuel).
    method : any registered method (:func:`edvrp.method_names`), default ``oga``.
    unavailable : names of the machines that stop at T.
    time_limit, seed, params : as for :func:`edvrp.solve`.
    warm : start the method from the old plan continued, when it takes a warm start.
    certify : ``mip``, ``routing`` or ``both``: then certify the method's plan with these exact
        solvers (warm-started from it; :data:`METHOD_SHARE` of the time limit for the method).
    on_residual : called with the residual as soon as it is known, before the method runs (the CLI
        writes R.json there, inside the time limit: at 2000 lines the file takes seconds to write).

    Raises
    ------
    EdvrpError
        For an unknown machine name, a bad T, nothing left to plan or no machine left.
    """
    # the time limit counts from here: the imports below (models.bounds; models.certify with its solvers'
    # modules) took 0.4 s on a loaded machine, and a deadline started after them ended that much past the
    # command's limit (replan --time-limit 30 on 2000 lines: 30.38 s)
    started = time.perf_counter()
    from edvrp.methods import get_method, solve
    from instances.stopping import Deadline, DeadlineReached, check_time_limit, hard_stop
    from models.bounds import lower_bound, timed

    objective = parse_objective(objective)
    m = get_method(method)
    if certify is not None:
        from models.certify import EXACT

        if certify not in EXACT:
            raise EdvrpError(f"certify: {certify!r} is not one of {', '.join(EXACT)}")
    deadline = Deadline(check_time_limit(time_limit), start=started)
    off = machine_indices(instance, unavailable)
    before = evaluate(instance, plan).values
    snap = simulate(instance, plan, at, off)
    residual = residual_instance(instance, snap)
    if on_residual is not None:  # e.g. write it now: it does not depend on the new plan, and counts in the limit
        on_residual(residual)
    rinst = residual.instance
    carry = carry_over(instance, snap, residual, objective)
    carry_value = evaluate(rinst, carry).value(objective)
    log.info("replan at %.6g s: %s", snap.at, summary(snap))
    # the combinatorial bound before the method, inside the time limit (memoised: certify reuses it); it
    # polls no deadline (a minute at 600 lines and 10 machines), so a timer stops it there
    lb: float | None = None
    try:
        with hard_stop(deadline, timed(rinst)):
            lb = lower_bound(rinst, objective)
        deadline.report(bound=lb)  # the progress line (instances.progress): the residual's bound
    except DeadlineReached:
        log.warning("replan: the combinatorial bound ran out of time")
    share = METHOD_SHARE if certify is not None else 1.0
    limit = None if deadline.time_limit is None else deadline.remaining() * share
    result = solve(rinst, objective, method, time_limit=limit, seed=seed,
                   warm_start=carry if (warm and m.warm_start) else None, params=params)
    first = None
    source = "method" if result.bound is not None else None
    if certify is not None:
        from models.certify import certify_plan

        first = result
        result = certify_plan(rinst, objective, result, exact=certify, deadline=deadline.sub(1.0), seed=seed)
        src = result.stats.bound_source  # mip, or the makespan bound's colgen / branch-and-price
        source = None if src is None else ("combinatorial" if src == "combinatorial" else "certify")
    combined = merge(instance, snap, residual, result.solution)
    bound = result.bound
    if lb is not None and (bound is None or lb > bound):
        bound, source = lb, "combinatorial"
    bound = None if bound is None else min(bound, result.value)
    deadline.report(value=result.value, bound=bound)
    return Replan(snap, residual, result, carry, carry_value, combined, before, bound, source,
                  relative_gap(result.value, bound), first, deadline.elapsed())


def replan_summary(rp: Replan) -> str:
    """A readable summary of a :func:`replan`."""
    s = summary(rp.snapshot)
    r = rp.result
    unit = {"distance": "m", "time": "s", "fuel": "L"}[rp.objective]

    def values(v: dict[str, float]) -> str:
        return f"distance {v['distance']:.3f} m   time {v['time']:.3f} s   fuel {v['fuel']:.4f} L"

    off = ", ".join(s["unavailable"]) or "none"
    out = [f"replan of {rp.snapshot_instance} at T = {rp.snapshot.at:.3f} s ({rp.objective}); unavailable: {off}",
           f"  lines: {s['done']} done, {s['committed']} committed, {s['dropped']} dropped, "
           f"{s['pool']} to re-plan on {len(s['available'])} machines ({', '.join(s['available'])})",
           f"  before (as planned):     {values(rp.before)}",
           f"  old plan continued:      {rp.carry_value:.4f} {unit} on the residual",
           *([] if rp.method_result is None else [
               f"  {rp.method_result.method} plan ({rp.method_result.status.value}): "
               f"{rp.method_result.value:.4f} {unit}, then certified by the exact solvers"]),
           f"  new plan ({r.method}, {r.status.value}): {values(r.values)}   (residual, from T)",
           f"  combined (done + new):   {values(rp.combined.values)}"]
    if rp.gap is None:
        out.append("  certified gap of the new plan: n/a (no bound)")
    else:
        src = {"method": f"{r.method}'s bound", "certify": "the exact solvers' bound",
               "combinatorial": "models.bounds.lower_bound"}[rp.bound_source or ""]
        out.append(f"  certified gap of the new plan: {100 * rp.gap:.4f} % (bound {rp.bound:.4f} {unit}, {src})")
    out.append(f"  runtime {rp.runtime_s:.3f} s")
    for k, route in enumerate(rp.combined.routes):
        name = rp.snapshot.machines[k].name
        out.append(f"  {name}: " + (" ".join(f"{p}/{e}" for p, e in route) if route else "(no lines)"))
    return "\n".join(out)


__all__ = ["Replan", "replan", "replan_summary", "DEFAULT_METHOD"]
