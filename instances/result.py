r"""What every solve returns: one :class:`Result`, one :class:`Status` vocabulary.

Every method -- brute force, OGA and its variants, rand, the MIP, OR-Tools
routing, certify and any later one -- returns a :class:`Result`. Its plan is
validated and re-scored by the one evaluator (:mod:`instances.evaluate`) when
the result is built (:meth:`Result.of`), so ``value`` is never a solver's own
number. A lower ``bound`` (when the method proves one) gives the relative gap

.. math:: g = \frac{v - b}{v} \quad (g = 0 \text{ when } v = 0),

clamped to [0, 1] after the bound is clamped into [0, v]. Per-method facts
(cut rounds, generations, the routing status, ...) live in a typed ``stats``
object of the method, never in an untyped dict. ``Result`` is generic in that
type: ``Result[MipStats]`` is the MIP's, ``Result[None]`` one without stats, a
bare ``Result`` one of any method.

Status words (:class:`Status`):

* ``optimal`` -- proven optimal (gap within the method's tolerance);
* ``feasible`` -- a valid plan, nothing proven (heuristics that ran their
  iteration budget, routing);
* ``time_limit`` -- the time limit stopped the method before it finished;
* ``interrupted`` -- stopped by the user (Ctrl-C); the plan is the best so far;
* ``infeasible`` -- the model proved there is no plan (cannot happen for a
  valid instance; reported, never hidden);
* ``error`` -- the solver failed; the plan is the best one known before.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, fields, is_dataclass
from enum import Enum, StrEnum
from typing import Any, Generic, TypeVar, overload

from instances.errors import EdvrpError
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.solution import Route, Solution
from instances.stopping import Deadline

log = logging.getLogger(__name__)

#: The type of a method's ``Result.stats`` (a frozen dataclass of the method, or None).
StatsT = TypeVar("StatsT")
_S = TypeVar("_S")

#: A bound above the value by more than this (relative) is logged before it is clamped.
SUSPICIOUS_EXCESS = 1e-4


class Status(StrEnum):
    """The one status vocabulary of every method (see the module docstring)."""

    OPTIMAL = "optimal"
    FEASIBLE = "feasible"
    TIME_LIMIT = "time_limit"
    INTERRUPTED = "interrupted"
    INFEASIBLE = "infeasible"
    ERROR = "error"


def relative_gap(value: float, bound: float | None) -> float | None:
    """(value - bound) / value for a non-negative objective; None without a bound.

    The bound is clamped into [0, value] first (every objective is >= 0, and a
    bound above the value can only be rounding); a value of 0 has gap 0.
    """
    if bound is None or not math.isfinite(bound):
        return None
    if value <= 0:
        return 0.0
    b = min(max(0.0, float(bound)), float(value))
    return (value - b) / value


def clamp_bound(value: float, bound: float | None) -> float | None:
    """A bound clamped into [0, value] (None, -inf and NaN mean no bound); a clear excess is logged."""
    if bound is None or not math.isfinite(bound):
        return None
    b = max(0.0, float(bound))
    if b > value:
        if b - value > SUSPICIOUS_EXCESS * max(abs(value), 1.0):
            log.warning("bound %.9g exceeds the plan's value %.9g by more than rounding; clamped", b, value)
        b = float(value)
    return b


def _plain(v: object) -> Any:
    """``v`` with dataclasses as dicts, nested results as their summaries, tuples as lists."""
    if isinstance(v, Result):
        return v.summary()
    if is_dataclass(v) and not isinstance(v, type):
        return {f.name: _plain(getattr(v, f.name)) for f in fields(v)}
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, Enum):
        return v.value
    return v


def stats_dict(stats: object) -> dict[str, Any]:
    """A method's stats object as a JSON-able dict (dataclass fields, nested; None -> {})."""
    if stats is None:
        return {}
    if is_dataclass(stats) or isinstance(stats, dict):
        return _plain(stats)
    raise TypeError(f"stats must be a dataclass, got {type(stats).__name__}")


@dataclass(frozen=True)
class Result(Generic[StatsT]):
    """The outcome of one solve (see the module docstring).

    Attributes
    ----------
    solution : Solution
        The plan, validated and re-scored (``solution.values`` are the evaluator's).
    objective : str
        ``distance``, ``time`` or ``fuel``.
    value : float
        The evaluator's value of ``objective`` for ``solution``.
    bound : float or None
        A proven lower bound on the optimum (clamped into [0, value]), None if none.
    gap : float or None
        (value - bound) / value; None without a bound.
    status : Status
    runtime_s : float
        Wall-clock seconds of the whole solve.
    method : str
    seed : int or None
        The seed of a randomised method (None for deterministic ones).
    warm_start_accepted : bool or None
        None when no warm start was given; else whether the method used it.
    stats : StatsT
        The method's typed statistics (a frozen dataclass), e.g. ``MipStats``; None for a
        method without any.
    instance : str or None
        The instance's name.
    """

    solution: Solution
    objective: str
    value: float
    bound: float | None
    gap: float | None
    status: Status
    runtime_s: float
    method: str
    seed: int | None = None
    warm_start_accepted: bool | None = None
    # keyword-only and without a default: StatsT has none (None is Result[None]'s, which `of` gives)
    stats: StatsT = field(kw_only=True)
    instance: str | None = field(default=None)

    @overload
    @classmethod
    def of(cls, instance: Instance, solution: Solution, objective: str, *, status: Status | str,
           method: str, runtime_s: float, bound: float | None = None, seed: int | None = None,
           warm_start_accepted: bool | None = None, stats: None = None) -> Result[None]: ...

    @overload
    @classmethod
    def of(cls, instance: Instance, solution: Solution, objective: str, *, status: Status | str,
           method: str, runtime_s: float, bound: float | None = None, seed: int | None = None,
           warm_start_accepted: bool | None = None, stats: _S) -> Result[_S]: ...

    @classmethod
    def of(cls, instance: Instance, solution: Solution, objective: str, *, status: Status | str,
           method: str, runtime_s: float, bound: float | None = None, seed: int | None = None,
           warm_start_accepted: bool | None = None, stats: Any = None) -> Result[Any]:
        """Build a result: validate and re-score ``solution`` with the one evaluator, clamp the bound.

        A plan that fails validation raises :class:`~instances.errors.InvalidSolution`:
        a solver's bug is never turned into a silently wrong answer.
        """
        from instances.evaluate import evaluate  # evaluate imports validate, which imports nothing of ours

        objective = parse_objective(objective)
        try:
            status = Status(status)
        except ValueError:
            raise EdvrpError(f"status: {status!r} is not one of {', '.join(s.value for s in Status)}") from None
        M = instance.n_machines
        routes = tuple(solution.routes) + ((),) * (M - len(solution.routes))
        plan = solution.replace(routes=routes)
        values = evaluate(instance, plan).values
        value = values[objective]
        b = clamp_bound(value, bound)
        plan = plan.replace(values=values, objective=objective, method=method, seed=seed,
                            runtime_s=float(runtime_s), instance=instance.name)
        return cls(plan, objective, value, b, relative_gap(value, b), status, float(runtime_s), method, seed,
                   warm_start_accepted, stats=stats, instance=instance.name)

    # -- conveniences ---------------------------------------------------------
    @property
    def values(self) -> dict[str, float]:
        """All three objective values of the plan (distance, time, fuel)."""
        return dict(self.solution.values or {})

    @property
    def routes(self) -> tuple[Route, ...]:
        return self.solution.routes

    @property
    def proven_optimal(self) -> bool:
        return self.status is Status.OPTIMAL

    def replace(self, **changes: Any) -> Result[StatsT]:
        """A copy with ``changes`` (dataclass fields); a new ``stats`` must be of the same type."""
        from dataclasses import replace

        return replace(self, **changes)

    def summary(self) -> dict[str, Any]:
        """The result without its plan and stats: method, status, value, values, bound, gap, runtime_s, seed."""
        return {"method": self.method, "status": self.status.value, "value": self.value, "values": self.values,
                "bound": self.bound, "gap": self.gap, "runtime_s": self.runtime_s, "seed": self.seed,
                "warm_start_accepted": self.warm_start_accepted}

    def to_dict(self) -> dict[str, Any]:
        """The ``edvrp-solution/1`` JSON of the plan plus the result's keys and ``stats``.

        Keys: format, instance, objective, routes, values, method, seed,
        runtime_s, status, value, bound, gap, warm_start_accepted, stats (the
        method's stats as an object).
        """
        from instances.formats.io import clean_json, solution_to_dict

        out = solution_to_dict(self.solution)
        out.update({"status": self.status.value, "value": self.value, "bound": self.bound, "gap": self.gap,
                    "warm_start_accepted": self.warm_start_accepted, "stats": stats_dict(self.stats)})
        return clean_json(out)


def stopped_status(deadline: Deadline | None, finished: Status | str) -> Status:
    """The status of a method that stopped: ``interrupted`` or ``time_limit`` when the
    :class:`~instances.stopping.Deadline` says so, else ``finished`` (what the method reached)."""
    if deadline is not None and deadline.interrupted():
        return Status.INTERRUPTED
    if deadline is not None and deadline.timed_out():
        return Status.TIME_LIMIT
    return Status(finished)


__all__ = ["Status", "Result", "StatsT", "relative_gap", "clamp_bound", "stats_dict", "stopped_status"]
