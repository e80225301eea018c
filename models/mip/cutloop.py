r"""The one cut loop of every MIP: LP rounds at the root, then solve-separate-resolve rounds.

HiGHS has no user cut callback for branch-and-cut, so subtour constraints are
added in rounds:

1. **LP rounds** -- the integer columns are relaxed, the LP is solved, the
   model separates violated whole-line cuts
   (:mod:`models.mip.separation`), they are added as rows, repeat until none
   is violated, ``max_lp_rounds`` or the model's share of the time
   (``lp_share``) is used. Each LP value is a valid bound.
2. **Integer rounds** -- integrality restored, HiGHS solves the MIP from the
   best plan so far (a MIP start), the model reads the integer point into a
   plan (subtours repaired by cheapest insertion) and the cuts it violates;
   cuts from HiGHS' improving incumbents are collected too. The loop ends
   when a round's point has no subtour (its status is HiGHS'), the time is up
   or the user interrupts. Every round's dual bound is a valid bound (the
   round solves a relaxation).

What differs between the directed model and the endpoint models is behind the
small :class:`CutModel` protocol. The best plan is kept by the evaluator's
value, so the loop never returns a plan worse than its start.

A HiGHS 1.16 quirk is guarded against: after presolve a MIP start can be
mis-priced ("feasible in the reduced space" with another objective) and HiGHS
then stops at it as "optimal" with a bound below it; when a round ends optimal
with a plan whose value differs from HiGHS' objective, the round is solved
again without the start.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from instances.evaluate import evaluate
from instances.instance import Instance
from instances.solution import Solution
from instances.stopping import Deadline
from models.highs import end_status, run, run_mip, set_time_limit, start_accepted

log = logging.getLogger(__name__)

Route = list[tuple[int, int]]
Cut = Hashable
#: on_event(event, value, bound): "plan" (a better plan, evaluator value) or "incumbent" (HiGHS' objective)
EventHook = Callable[[str, float, "float | None"], None]


class CutModel(Protocol):
    """What a model tells the cut loop (columns and rows already loaded into its HiGHS)."""

    instance: Instance
    objective: str
    #: HiGHS objective = scale x the evaluator's objective
    scale: float
    #: share of a finite remaining time that the LP rounds may use, and their maximum count
    lp_share: float
    max_lp_rounds: int
    #: True when every integer point is a plan (no subtour is possible: the flow model)
    complete: bool

    def integer_columns(self) -> np.ndarray:
        """Indices of the columns that are integer in the MIP."""

    def start_columns(self, plan: Sequence[Route]) -> np.ndarray:
        """Column values of a plan (one route per instance machine): a consistent MIP start."""

    def separate(self, x: np.ndarray) -> list[Cut]:
        """Cuts violated by a fractional LP point."""

    def subtour_cuts(self, x: np.ndarray) -> list[Cut]:
        """Cuts violated by an integer point (its subtours)."""

    def read(self, x: np.ndarray) -> tuple[list[Route], list[Cut]]:
        """The plan of an integer point (subtours repaired) and the cuts it violates."""

    def cut_row(self, cut: Cut) -> tuple[np.ndarray, np.ndarray, float, float]:
        """(column indices, coefficients, lower, upper) of a cut's row."""


@dataclass(frozen=True)
class LoopResult:
    """What :func:`run_cut_loop` ended with (bound in the evaluator's units, -inf if none)."""

    plan: list[Route]
    value: float
    source: str
    bound: float
    status: str
    lp_rounds: int
    cut_rounds: int
    n_cuts: int
    start_accepted: bool | None


def plan_value(instance: Instance, plan: Sequence[Sequence], objective: str) -> float:
    """The evaluator's value of a plan given as routes."""
    return evaluate(instance, Solution(tuple(tuple(r) for r in plan))).value(objective)


def _set_integrality(h: Any, cols: np.ndarray, integer: bool) -> None:
    import highspy

    if cols.size:
        kind = highspy.HighsVarType.kInteger if integer else highspy.HighsVarType.kContinuous
        h.changeColsIntegrality(cols.size, cols.astype(np.int32), np.full(cols.size, kind))


def run_cut_loop(h: Any, lines: list[str], model: CutModel, deadline: Deadline, start: Sequence[Route],
                 start_value: float, start_source: str, start_is_warm: bool,
                 on_event: EventHook | None = None, static_bound: float = -math.inf) -> LoopResult:
    """Run the LP and integer rounds of ``model`` on ``h`` until proven, out of time or interrupted.

    Parameters
    ----------
    h, lines : highspy.Highs, list of str
        The configured HiGHS holding the model (:func:`models.highs.configured_highs`)
        and the list its log lines go to.
    start, start_value, start_source : plan, its evaluator value, where it came from
        The best plan so far: each integer round starts from the best plan.
    start_is_warm : bool
        The start is the user's warm start: read HiGHS' verdict on it.
    static_bound : float
        A bound known before any round (evaluator units).
    """
    import highspy

    objective = model.objective
    best_plan = [list(r) for r in start]
    best_val, source = start_value, start_source
    bound = static_bound
    seen: set[Cut] = set()
    accepted: bool | None = None
    lp_rounds = cut_rounds = 0
    status = "time_limit"

    def add_cuts(cuts: list[Cut]) -> int:
        new = [c for c in dict.fromkeys(cuts) if c not in seen]
        for c in new:
            idx, val, lo, hi = model.cut_row(c)
            h.addRow(lo, hi, idx.size, idx.astype(np.int32), val)
            seen.add(c)
        return len(new)

    # --- LP rounds -------------------------------------------------------------
    abandoned = False  # an interrupted HiGHS run left running in the background: h is not used again
    icols = model.integer_columns()
    if model.max_lp_rounds > 0 and not model.complete:
        _set_integrality(h, icols, False)
        lp_until = deadline.at if not math.isfinite(deadline.at) else (
            time.perf_counter() + model.lp_share * deadline.remaining())
        while lp_rounds < model.max_lp_rounds and not deadline.interrupted() and set_time_limit(h, lp_until):
            if not run(h):
                abandoned = True
                break
            if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
                break
            x = np.asarray(h.getSolution().col_value)
            bound = max(bound, float(h.getInfo().objective_function_value) / model.scale)
            if not add_cuts(model.separate(x)):
                break
            lp_rounds += 1
        log.info("LP rounds: %d, %d cut(s), bound %.6g", lp_rounds, len(seen), bound)
    if abandoned:
        return LoopResult(best_plan, best_val, source, bound, "interrupted", lp_rounds, 0, len(seen), accepted)
    _set_integrality(h, icols, True)

    # --- integer rounds --------------------------------------------------------
    pending: list[Cut] = []

    def on_solution(ev: Any) -> None:
        xx = np.asarray(ev.data_out.mip_solution)
        if model.complete:
            if on_event is not None:
                on_event("incumbent", float(ev.data_out.objective_function_value) / model.scale, None)
        else:
            pending.extend(model.subtour_cuts(xx))

    h.cbMipImprovingSolution.subscribe(on_solution)
    first, distrust = True, False
    while True:
        if deadline.interrupted():
            status = "interrupted"
            break
        if not set_time_limit(h, deadline.at, mip=True):
            status = "time_limit"
            break
        use_start = not distrust
        ms, stop, db = run_mip(h, model.start_columns(best_plan) if use_start else None, lines)
        if first and start_is_warm:
            accepted = start_accepted(lines)
        first = False
        prev_bound = bound
        if math.isfinite(db):
            bound = max(bound, db / model.scale)
        if stop is not None:
            status = stop
            break
        x = np.asarray(h.getSolution().col_value)
        plan, cuts = model.read(x)
        v = plan_value(model.instance, plan, objective)
        if not cuts and use_start and ms == highspy.HighsModelStatus.kOptimal:
            pv = float(h.getInfo().objective_function_value) / model.scale
            if abs(pv - v) > 1e-6 * max(1.0, abs(v)):
                log.warning("HiGHS reported %.9g for a plan scoring %.9g: solving again without the MIP start",
                            pv, v)
                distrust = True
                bound = prev_bound
                h.clearSolver()
                continue
        if v < best_val - 1e-12 * max(1.0, abs(best_val)):
            best_plan, best_val, source = plan, v, "repair" if cuts else "mip"
            if on_event is not None:
                on_event("plan", v, bound if math.isfinite(bound) else None)
        n_new = add_cuts(cuts + pending)
        pending.clear()
        if not cuts:
            status = end_status(ms)
            break
        cut_rounds += 1
        log.info("round %d: %d new cut(s), bound %.6g, best %.6g", cut_rounds, n_new, bound, best_val)
        if ms not in (highspy.HighsModelStatus.kOptimal, highspy.HighsModelStatus.kTimeLimit):
            status = end_status(ms)
            break
    if deadline.interrupted():
        status = "interrupted"
    return LoopResult(best_plan, best_val, source, bound, status, lp_rounds, cut_rounds, len(seen), accepted)


__all__ = ["CutModel", "LoopResult", "run_cut_loop", "plan_value"]
