"""``edvrp.solve``: the one call behind every method, and the method registry.

Every method -- brute force, OGA and its ablation variants, rand, the MIP,
OR-Tools routing -- is registered here once, with its typed parameter class,
and run through :func:`solve`, which

* checks the parameters' type, the time limit and the warm start (a method
  that cannot use a warm start refuses one with a clear error);
* starts one :class:`~instances.stopping.Deadline` (the time limit, the
  interrupt flag) that the method polls;
* returns the method's :class:`~instances.result.Result`, whose plan the one
  evaluator has validated and re-scored (and :func:`solve` checks that once
  more: a method's own number is never reported).

Adding a method: write its solver with the keyword tail every direct solver has,
``solve_X(instance, objective, params=None, *, seed=0, deadline=None, warm_start=None)
-> Result`` (a solver that cannot use a warm start raises :class:`EdvrpError` when given
one), a :class:`Runner` that imports and calls it, and :func:`register` it with its
parameter class (a light module: no solver import; fields with ``metadata["cli"]`` become
``edvrp solve`` options) and its capability flags (``heuristic``, ``warm_start``, ``iterations``, ``threads``, ...):
``certify``, the CLI and every study and benchmark in ``reports/`` then offer it.
Solver modules are imported inside the runners, so ``import edvrp`` stays cheap
and a method's imports count against its own time limit only when it runs.

**Capacity.** A method registered with ``capacity=True`` takes a capacitated instance
(:attr:`Instance.capacitated`: tanks, hoppers, refill stops) as it is. Any other method
runs on its uncapacitated relaxation (:meth:`Instance.without_capacity`); its plan's
lines that exceed their machine's capacity move to machines that can take them
(:func:`instances.plans.refill.fit_capacities`) and every route gets its optimal refill
stops and entrances (:func:`instances.plans.refill.refill_plan`). Such a result is never
``optimal``; the relaxation's bound is kept only when d is metric (with a non-metric d a
detour through a site can be shorter than the direct leg, so the relaxation is no
relaxation) and a warm start is returned when it scores better.

**Distance profiles.** A method registered with ``profiles=True`` drives each machine on
its own profile's d (:meth:`Instance.machine_distance`: machines that turn differently).
Any other method runs on the relaxation :meth:`Instance.without_profiles` (d the
elementwise minimum over profiles: no plan costs more there, for any objective), its plan
re-scored on the machines' own d; every route then gets its best entrances (and refill
stops) for its machine's d (:func:`instances.plans.refill.refill_plan`). Such a result is
never ``optimal``; the relaxation's bound stays a valid bound.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Protocol

from instances.errors import EdvrpError
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.progress import current_sink
from instances.result import Result
from instances.solution import Solution
from instances.stopping import Deadline, check_time_limit
from instances.validate import validate


class Runner(Protocol):
    """How the registry runs a method: every direct solver's tail, ``solve_X(instance, objective,
    params=None, *, seed, deadline, warm_start)``.

    :func:`solve` passes the method's parameters (its defaults when none were given), the seed
    of its one ``numpy.random.Generator`` (and HiGHS' seed), the :class:`Deadline` it started and
    the validated warm start (None for a method registered with ``warm_start=False``).
    """

    def __call__(self, instance: Instance, objective: str, params: Any, *, seed: int, deadline: Deadline,
                 warm_start: Solution | None) -> Result: ...


@dataclass(frozen=True)
class Method:
    """A registered method.

    Attributes
    ----------
    name, help : str
    params_type : type or None
        The frozen dataclass of its settings (None: it has none).
    run : Runner
        ``run(instance, objective, params, *, seed, deadline, warm_start) -> Result``.
    exact : bool
        It proves optimality when it finishes (status ``optimal``, bound = value).
    warm_start : bool
        It can start from a given plan (and is then never worse than it).
    default_time_limit : float or None
        The time limit when neither a time limit nor an iteration budget is given
        (routing's search never stops on its own).
    randomised : bool
        Its result depends on the seed.
    heuristic : bool
        A heuristic whose plan :func:`edvrp.certify` certifies (the OGA family and the
        memetic search; ``rand`` is a baseline of random plans and not offered).
    iterations : str or None
        The field of ``params_type`` that holds its iteration budget, a reproducible stop
        (``generations``, ``iterations``, ``plans``, ``solution_limit``); None: it takes none.
    threads : bool
        It can use more than one thread (``params.threads``).
    capacity : bool
        It plans refill stops itself on a capacitated instance (else :func:`solve` runs it on
        the uncapacitated relaxation and places the stops; see the module docstring).
    profiles : bool
        It drives each machine on its own distance profile (else :func:`solve` runs it on the
        relaxation with the minimum d; see the module docstring).
    modules : tuple of str
        The modules its run imports on first use (:meth:`load` imports them ahead, so a caller that
        splits a time limit between methods splits the time really left).

    The flags are what the CLI and :func:`edvrp.certify` read (:func:`method_names`), so a
    new method is one :func:`register` call.
    """

    name: str
    help: str
    params_type: type | None
    run: Runner
    exact: bool = False
    warm_start: bool = True
    default_time_limit: float | None = None
    randomised: bool = False
    heuristic: bool = False
    iterations: str | None = None
    threads: bool = False
    capacity: bool = False
    profiles: bool = False
    modules: tuple[str, ...] = ()

    def load(self) -> None:
        """Import :attr:`modules` now (numba, scipy or OR-Tools: 0.3-1 s each on a loaded machine)."""
        for name in self.modules:
            importlib.import_module(name)

    def iteration_budget(self, params: Any) -> int | None:
        """The iteration budget ``params`` set (None: none, or the method takes none)."""
        return None if self.iterations is None or params is None else getattr(params, self.iterations)


METHODS: dict[str, Method] = {}


def register(method: Method) -> Method:
    """Add ``method`` to the registry (its name must be new)."""
    if method.name in METHODS:
        raise ValueError(f"method {method.name!r} is registered twice")
    METHODS[method.name] = method
    return method


def get_method(name: str) -> Method:
    """The registered method called ``name``; an unknown name is an :class:`EdvrpError`."""
    try:
        return METHODS[name]
    except KeyError:
        raise EdvrpError(f"method: {name!r} is not one of {', '.join(sorted(METHODS))}") from None


def method_names(**flags: bool) -> list[str]:
    """The registered names, sorted; ``flags`` keep the methods whose capability matches.

    E.g. ``method_names(heuristic=True)`` (what ``certify`` accepts) or
    ``method_names(warm_start=True)``; ``iterations=True``: those taking an iteration budget.
    """
    for flag in flags:
        if flag not in _FLAGS:
            raise TypeError(f"method_names: {flag!r} is not one of {', '.join(_FLAGS)}")
    return sorted(n for n, m in METHODS.items() if all(bool(getattr(m, f)) == v for f, v in flags.items()))


#: The capability flags of :class:`Method` that :func:`method_names` filters on.
_FLAGS = ("exact", "warm_start", "randomised", "heuristic", "iterations", "threads", "capacity", "profiles")


def solve(instance: Instance, objective: str, method: str = "oga", *, time_limit: float | None = None,
          seed: int = 0, warm_start: Solution | Result | None = None, params: Any = None) -> Result:
    """Solve ``instance`` for ``objective`` with ``method``; the one entry point of every method.

    Parameters
    ----------
    instance : Instance
    objective : {"distance", "time", "fuel"} (or s, t, c)
    method : str
        A registered method (:func:`method_names`): brute, oga, ga-no-order,
        oga-greedy, oga-sort, rand, memetic, mip, routing, ...
    time_limit : float, optional
        Wall-clock seconds for the whole solve (a production promise);
        experiments use the iteration budgets of ``params`` instead. Routing
        defaults to 10 s (its search never stops on its own) unless
        ``RoutingParams.solution_limit`` bounds it.
    seed : int
        Seed of the one ``numpy.random.Generator`` of randomised methods (and
        HiGHS' random seed for the MIP).
    warm_start : Solution or Result, optional
        A valid plan to start from (methods that cannot use one refuse it); a
        :class:`Result` stands for its plan.
    params : object, optional
        The method's parameter dataclass (``OGAParams``, ``RandParams``, ``MemeticParams``,
        ``MipParams``, ``RoutingParams``, ...); default: its defaults.

    Returns
    -------
    Result
        Status ``optimal``, ``feasible``, ``time_limit``, ``interrupted``,
        ``infeasible`` or ``error``; the plan validated and re-scored.
    """
    m = get_method(method)
    objective = parse_objective(objective)
    if params is None:
        params = m.params_type() if m.params_type is not None else None
    elif m.params_type is None:
        raise EdvrpError(f"params: method {method!r} takes no parameters, got {type(params).__name__}")
    elif not isinstance(params, m.params_type):
        raise EdvrpError(f"params: method {method!r} takes {m.params_type.__name__}, got {type(params).__name__}")
    if isinstance(warm_start, Result):  # a previous solve's result: its plan is the warm start
        warm_start = warm_start.solution
    if warm_start is not None:
        if not m.warm_start:
            raise EdvrpError(f"warm_start: method {method!r} does not use a warm start")
        validate(instance, warm_start)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise EdvrpError(f"seed: {seed!r} is not an integer")
    limit = check_time_limit(time_limit)
    if limit is None and m.iteration_budget(params) is None:
        limit = m.default_time_limit  # a search that never stops on its own gets its default seconds
    relax = Relaxed(capacity=instance.capacitated and not m.capacity, profiles=instance.has_profiles and not m.profiles)
    # a relaxation's values are not the instance's: its run reports no progress, its re-scored plan does
    deadline = Deadline(limit, progress=None) if relax.capacity or relax.profiles else Deadline(limit)
    if relax.capacity or relax.profiles:
        res = _on_relaxation(m, instance, objective, params, relax, deadline=deadline, seed=seed,
                             warm_start=warm_start)
    else:
        res = m.run(instance, objective, params, deadline=deadline, seed=seed, warm_start=warm_start)
    # the one evaluator once more: what a method reports is what its plan scores
    again = Result.of(instance, res.solution, objective, status=res.status, method=res.method,
                      runtime_s=res.runtime_s, bound=res.bound)
    if abs(again.value - res.value) > 1e-9 * max(1.0, abs(again.value)):
        raise AssertionError(f"{method}: reported {res.value!r} for a plan scoring {again.value!r}")
    sink = current_sink()
    if sink is not None and (relax.capacity or relax.profiles):
        sink.report(again.value, None)
    return res


#: Largest node count at which the relaxation's bound is kept after checking that d is metric (O(N^3)).
METRIC_CHECK_NODES = 600


@dataclass(frozen=True)
class Relaxed:
    """What :func:`solve` relaxes for a method that does not handle it: capacities, distance profiles."""

    capacity: bool
    profiles: bool


def _on_relaxation(m: Method, instance: Instance, objective: str, params: Any, relax: Relaxed, *,
                   deadline: Deadline, seed: int, warm_start: Solution | None) -> Result:
    """Run ``m`` on the relaxation ``relax`` says and make its plan a plan of ``instance`` (module docstring)."""
    from instances.evaluate import evaluate
    from instances.plans.refill import fit_capacities, refill_plan
    from instances.plans.segments import plan_entrances
    from instances.result import Status

    relaxed = instance.without_profiles() if relax.profiles else instance
    start = warm_start
    if relax.capacity:
        relaxed = relaxed.without_capacity()
        start = None if warm_start is None else warm_start.replace(refills=())
    res = m.run(relaxed, objective, params, deadline=deadline, seed=seed, warm_start=start)
    plan = res.solution
    if relax.capacity:
        plan = fit_capacities(instance, plan)
    if instance.capacitated:  # stops and entrances for the machines' own d
        plan = refill_plan(instance, plan, objective)
    else:
        plan = plan_entrances(instance, plan)
    status = Status.FEASIBLE if res.status is Status.OPTIMAL else res.status
    bound = res.bound
    if (relax.capacity and bound is not None
            and (instance.n_nodes > METRIC_CHECK_NODES or not instance.obeys_triangle())):
        bound = None
    accepted = res.warm_start_accepted
    if warm_start is not None and (evaluate(instance, warm_start).value(objective)
                                   < evaluate(instance, plan).value(objective)):
        plan, accepted = warm_start, True
    return Result.of(instance, plan, objective, status=status, method=res.method, runtime_s=res.runtime_s,
                     bound=bound, seed=res.seed, warm_start_accepted=accepted, stats=res.stats)


# -- the methods -------------------------------------------------------------------------------------
def _brute(instance: Instance, objective: str, params: None, *, seed: int, deadline: Deadline,
           warm_start: Solution | None) -> Result:
    from models.brute import solve_brute

    return solve_brute(instance, objective, params, seed=seed, deadline=deadline, warm_start=warm_start)


def _variant(name: str) -> Runner:
    def run(instance: Instance, objective: str, params: Any, *, seed: int, deadline: Deadline,
            warm_start: Solution | None) -> Result:
        from heuristics.baselines import solve_variant

        return solve_variant(instance, objective, name, params, seed=seed, deadline=deadline, warm_start=warm_start)

    return run


def _rand(instance: Instance, objective: str, params: Any, *, seed: int, deadline: Deadline,
          warm_start: Solution | None) -> Result:
    from heuristics.baselines import solve_rand

    return solve_rand(instance, objective, params, seed=seed, deadline=deadline, warm_start=warm_start)


def _mip(instance: Instance, objective: str, params: Any, *, seed: int, deadline: Deadline,
         warm_start: Solution | None) -> Result:
    from models.mip import solve_mip

    return solve_mip(instance, objective, params, seed=seed, deadline=deadline, warm_start=warm_start)


def _routing(instance: Instance, objective: str, params: Any, *, seed: int, deadline: Deadline,
             warm_start: Solution | None) -> Result:
    from models.routing import solve_routing

    return solve_routing(instance, objective, params, seed=seed, deadline=deadline, warm_start=warm_start)


def _memetic(instance: Instance, objective: str, params: Any, *, deadline: Deadline, seed: int,
             warm_start: Solution | None) -> Result:
    from heuristics.memetic import solve_memetic

    return solve_memetic(instance, objective, params, seed=seed, deadline=deadline, warm_start=warm_start)


def _register_all() -> None:
    # the params modules import no solver (numpy at most), so building the registry stays cheap
    from heuristics.params import MemeticParams, OGAParams, RandParams
    from models.mip.params import MipParams
    from models.routing_params import DEFAULT_TIME_LIMIT, RoutingParams

    register(Method("brute", "exact optimum by dynamic programming over line subsets (L <= 8, M <= 4)",
                    None, _brute, exact=True, warm_start=False, capacity=True, profiles=True,
                    modules=("models.brute",)))
    for name, text in (("oga", "Ordered Genetic Algorithm (paper defaults: population 200, 200 generations)"),
                       ("ga-no-order", "OGA without intra-group sorting and greedy path (ablation)"),
                       ("oga-greedy", "OGA with the greedy path but no intra-group sorting (ablation)"),
                       ("oga-sort", "OGA with intra-group sorting but no greedy path (ablation)")):
        register(Method(name, text, OGAParams, _variant(name), randomised=True, heuristic=True,
                        iterations="generations", capacity=True, profiles=True, modules=("heuristics.baselines",)))
    register(Method("rand", "best of random plans (--plans N, default 40200, or --time-limit S)", RandParams,
                    _rand, warm_start=False, randomised=True, iterations="plans", capacity=True, profiles=True,
                    modules=("heuristics.baselines",)))
    register(Method("memetic", "memetic search: giant tours, exact split over the fleet, local search with optimal "
                               "entrances (--iterations N, default 3000, or --time-limit S; --warm-start)",
                    MemeticParams, _memetic, randomised=True, heuristic=True, iterations="iterations",
                    capacity=True, profiles=True, modules=("heuristics.memetic",)))
    register(Method("mip", "exact MIP on HiGHS (endpoint tour/fleet models or the directed Pyomo model; "
                           "--time-limit, --mip-gap, --threads, --warm-start)",
                    MipParams, _mip, exact=True, threads=True, capacity=True, profiles=True,
                    modules=("models.mip",)))
    register(Method("routing", "OR-Tools routing model, entrances as disjunctions, guided local search "
                               "(--time-limit, default 10 s; --warm-start)",
                    RoutingParams, _routing, default_time_limit=DEFAULT_TIME_LIMIT,
                    iterations="solution_limit", capacity=True, profiles=True, modules=("models.routing",)))


_register_all()

__all__ = ["solve", "Method", "Relaxed", "METHODS", "register", "get_method", "method_names"]
