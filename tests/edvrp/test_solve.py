"""edvrp.solve: the one call behind every registered method, its checks and its registry.

Every method runs on a 6-line farm for all three objectives: the exact ones return the brute-force
optimum (status optimal, bound = value), the others a validated, re-scored plan whose status and
bound are in the vocabulary of :class:`instances.result.Status`.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import subprocess
import sys

import pytest

from edvrp.methods import METHODS, Method, get_method, method_names, register, solve
from heuristics.params import MemeticParams, OGAParams, RandParams
from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.generate.generator import generate_instance
from instances.objectives import OBJECTIVES
from instances.result import Result, Status
from instances.validate import validate
from models.brute import solve_brute
from models.mip import MipParams
from models.routing_params import RoutingParams

#: small budgets so that every method takes well under a second on the 6-line farm
QUICK = {"oga": OGAParams(population=40, generations=30), "rand": RandParams(plans=2000),
         "memetic": MemeticParams(iterations=20, population=6, offspring=6)}
LIMIT = {"routing": 1.0}


@pytest.fixture(scope="module")
def farm6():
    return generate_instance(lines=6, machines=2, seed=11)


@pytest.fixture(scope="module")
def optima(farm6):
    return {obj: solve_brute(farm6, obj) for obj in OBJECTIVES}


def _params(name):
    m = get_method(name)
    if m.params_type is OGAParams:
        return QUICK["oga"]
    return QUICK.get(name)


def test_the_registry_has_every_method():
    assert {"brute", "oga", "ga-no-order", "oga-greedy", "oga-sort", "rand", "memetic", "mip",
            "routing"} <= set(method_names())
    assert method_names() == sorted(METHODS)
    assert {n for n in method_names() if get_method(n).exact} == {"brute", "mip"}
    assert {n for n in method_names() if not get_method(n).warm_start} == {"brute", "rand"}
    assert get_method("routing").default_time_limit == 10.0 and get_method("mip").default_time_limit is None
    assert get_method("mip").params_type is MipParams and get_method("routing").params_type is RoutingParams
    assert get_method("rand").params_type is RandParams and get_method("brute").params_type is None
    assert all(get_method(n).params_type is OGAParams for n in ("oga", "ga-no-order", "oga-greedy", "oga-sort"))
    assert all(get_method(n).help for n in method_names())


def test_each_method_declares_the_modules_its_run_imports():
    """certify imports a method's modules before it splits its time (Method.load): a module the run imports
    on first use that is not declared would be imported inside the method's share of the time."""
    import re

    for name, m in METHODS.items():
        imported = set(re.findall(r"from ((?:heuristics|models)\.[\w.]+) import", inspect.getsource(m.run)))
        assert imported and imported <= set(m.modules), (name, imported, m.modules)
    code = ("import sys; from edvrp.methods import METHODS; before = set(sys.modules); METHODS['oga'].load(); "
            "print(sorted({'heuristics.baselines', 'heuristics.kernels'} - set(sys.modules)), "
            "'heuristics.baselines' in before)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["[]", "False"]  # not imported with the registry, imported by load()


def test_the_capability_flags_say_what_certify_and_the_cli_offer():
    assert method_names(heuristic=True) == ["ga-no-order", "memetic", "oga", "oga-greedy", "oga-sort"]
    assert method_names(threads=True) == ["mip"]
    assert method_names(exact=True) == ["brute", "mip"]
    assert method_names(warm_start=False) == ["brute", "rand"]
    assert method_names(iterations=False) == ["brute", "mip"]
    # the flag names the parameter field of the budget, and that field exists
    for name in method_names(iterations=True):
        m = get_method(name)
        assert m.iterations in {f.name for f in dataclasses.fields(m.params_type)}, name
    assert get_method("memetic").iteration_budget(MemeticParams(iterations=7)) == 7
    with pytest.raises(TypeError, match="fast"):
        method_names(fast=True)


def test_routing_with_a_solution_limit_gets_no_default_time_limit(farm6):
    """The default 10 s is for a search that never stops; a solution budget is its own stop."""
    res = solve(farm6, "distance", "routing", params=RoutingParams(solution_limit=20))
    assert res.stats.time_limit is None
    assert solve(farm6, "distance", "routing", time_limit=0.5).stats.time_limit == pytest.approx(0.5, abs=0.1)


@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("name", method_names())
def test_every_method_on_a_six_line_farm(farm6, optima, name, objective):
    m = get_method(name)
    res = solve(farm6, objective, name, time_limit=LIMIT.get(name), seed=3, params=_params(name))
    assert isinstance(res, Result)
    validate(farm6, res.solution)
    assert res.values == evaluate(farm6, res.solution).values  # the one evaluator's numbers
    assert res.value == res.values[objective] and res.objective == objective
    assert res.method == res.solution.method and res.instance == farm6.name
    assert len(res.routes) == farm6.n_machines and res.runtime_s >= 0.0
    assert res.warm_start_accepted is None
    assert isinstance(res.status, Status)
    opt = optima[objective].value
    assert res.value >= opt * (1 - 1e-9)
    if m.exact:
        assert res.status == Status.OPTIMAL
        assert res.value == pytest.approx(opt, rel=1e-9)
        assert res.bound == pytest.approx(res.value, rel=1e-6) and res.gap == pytest.approx(0.0, abs=1e-6)
    else:
        assert res.status in (Status.FEASIBLE, Status.TIME_LIMIT)
        assert res.bound is None or res.bound <= res.value
        assert (res.gap is None) == (res.bound is None)
    if m.randomised:
        assert res.seed == 3
        again = solve(farm6, objective, name, time_limit=LIMIT.get(name), seed=3, params=_params(name))
        assert again.routes == res.routes  # same seed, same plan


@pytest.mark.parametrize("name", [n for n in method_names() if get_method(n).warm_start])
def test_a_warm_start_is_never_lost(farm6, optima, name):
    opt = optima["time"]
    res = solve(farm6, "time", name, time_limit=LIMIT.get(name), warm_start=opt.solution, params=_params(name))
    assert res.warm_start_accepted is not None
    assert res.value == pytest.approx(opt.value, rel=1e-9)


@pytest.mark.parametrize("name", ["brute", "rand"])
def test_methods_that_cannot_use_a_warm_start_refuse_one(farm6, optima, name):
    with pytest.raises(EdvrpError, match=f"warm_start: method {name!r} does not use a warm start"):
        solve(farm6, "time", name, warm_start=optima["time"].solution)


def test_a_warm_start_is_validated(farm6):
    from instances.errors import InvalidSolution
    from instances.solution import Solution

    with pytest.raises(InvalidSolution, match="line 6 is never served"):
        solve(farm6, "time", "oga", warm_start=Solution([[(p, 0) for p in range(1, 6)], []]))


def test_params_reach_the_method(farm6):
    assert solve(farm6, "time", "oga", params=OGAParams(population=10, generations=0)).stats.generations == 0
    assert solve(farm6, "time", "rand", params=RandParams(plans=7)).stats.plans == 7
    assert solve(farm6, "time", "memetic", params=MemeticParams(iterations=3)).stats.iterations == 3
    assert solve(farm6, "fuel", "mip", params=MipParams(subtour="flow")).stats.subtour == "flow"
    res = solve(farm6, "time", "routing", time_limit=0.2, params=RoutingParams(split_start=False))
    assert res.stats.start == "first_solution" and res.stats.time_limit == pytest.approx(0.2)
    # a variant keeps its own switches whatever the parameters say
    assert solve(farm6, "time", "ga-no-order", params=OGAParams(population=10, generations=1)).method == "ga-no-order"


def test_the_time_limit_stops_every_method(farm6):
    res = solve(farm6, "time", "oga", time_limit=0.0, params=OGAParams(population=10, generations=10_000))
    assert res.status == Status.TIME_LIMIT and res.stats.generations == 0
    res = solve(farm6, "fuel", "rand", time_limit=0.0, params=RandParams(plans=None))
    assert res.status == Status.TIME_LIMIT and res.stats.plans >= 1
    res = solve(farm6, "time", "mip", time_limit=0.0)
    assert res.status == Status.TIME_LIMIT
    validate(farm6, res.solution)


@pytest.mark.parametrize("kw,match", [
    ({"method": "magic"}, "method: 'magic' is not one of"),
    ({"objective": "speed"}, "objective"),
    ({"params": OGAParams()}, "params: method 'mip' takes MipParams, got OGAParams"),
    ({"method": "brute", "params": MipParams()}, "params: method 'brute' takes no parameters"),
    ({"method": "rand", "params": OGAParams()}, "params: method 'rand' takes RandParams"),
    ({"time_limit": -1}, "time_limit"),
    ({"time_limit": math.nan}, "time_limit"),
    ({"time_limit": "ten"}, "time_limit"),
    ({"time_limit": True}, "time_limit"),
    ({"seed": 1.5}, "seed"),
    ({"seed": True}, "seed"),
])
def test_bad_arguments_are_edvrp_errors(farm6, kw, match):
    args = {"objective": "time", "method": "mip", **kw}
    with pytest.raises(EdvrpError, match=match):
        solve(farm6, args.pop("objective"), args.pop("method"), **args)


def test_the_signature_is_the_issues():
    sig = inspect.signature(solve)
    assert [(p.name, p.kind, p.default) for p in sig.parameters.values()] == [
        ("instance", inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.empty),
        ("objective", inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.empty),
        ("method", inspect.Parameter.POSITIONAL_OR_KEYWORD, "oga"),
        ("time_limit", inspect.Parameter.KEYWORD_ONLY, None),
        ("seed", inspect.Parameter.KEYWORD_ONLY, 0),
        ("warm_start", inspect.Parameter.KEYWORD_ONLY, None),
        ("params", inspect.Parameter.KEYWORD_ONLY, None),
    ]
    assert sig.return_annotation in (Result, "Result")


def test_the_issues_command_shows_the_signature_and_result_is_exported():
    code = ("import edvrp, inspect, instances.result; print(inspect.signature(edvrp.solve)); "
            "print(edvrp.Result is instances.result.Result, edvrp.Status is instances.result.Status)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    sig, exported = out.strip().splitlines()
    assert sig.startswith("(instance: 'Instance', objective: 'str', method: 'str' = 'oga', *, time_limit: ")
    assert "seed: 'int' = 0, warm_start: " in sig and "params: 'Any' = None) -> 'Result'" in sig
    assert exported == "True True"


def test_building_the_registry_imports_no_solver_dependency():
    """Every parameter class lives in a light module: the registry (and the CLI's options) need no OR-Tools,
    Pyomo, HiGHS or numba; a method's imports count against its own run."""
    code = ("import sys, edvrp; edvrp.method_names(); import edvrp.cli; edvrp.cli.build_parser(); "
            "print(sorted(m for m in ('ortools', 'pyomo', 'highspy', 'numba') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.parametrize("module,name", [("heuristics.oga", "solve_oga"), ("heuristics.baselines", "solve_rand"),
                                         ("heuristics.baselines", "solve_variant"), ("models.brute", "solve_brute"),
                                         ("models.mip.solve", "solve_mip"), ("models.routing", "solve_routing")])
def test_every_direct_solver_has_the_one_keyword_tail(module, name):
    """``solve_X(instance, objective, [variant,] params=None, *, seed=0, deadline=None, warm_start=None)``."""
    import importlib

    sig = inspect.signature(getattr(importlib.import_module(module), name))
    ps = list(sig.parameters.values())
    assert [p.name for p in ps[:2]] == ["instance", "objective"]
    head = [p for p in ps if p.kind is not inspect.Parameter.KEYWORD_ONLY]
    assert head[-1].name == "params" and head[-1].default is None
    tail = [(p.name, p.default) for p in ps if p.kind is inspect.Parameter.KEYWORD_ONLY][:3]
    assert tail == [("seed", 0), ("deadline", None), ("warm_start", None)]
    assert "rng" not in sig.parameters and "time_limit" not in sig.parameters


def test_edvrp_solve_stays_the_function_whatever_is_imported_first():
    code = ("import edvrp; edvrp.method_names(); import edvrp.certification, edvrp.methods; "
            "print(callable(edvrp.solve), callable(edvrp.certify))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "True True"


def test_a_method_is_registered_once():
    with pytest.raises(ValueError, match="registered twice"):
        register(Method("oga", "again", OGAParams, lambda *a, **k: None))


def test_a_registered_method_runs_through_solve(farm6, monkeypatch):
    """Adding a method: a runner returning a Result, registered with its parameter class."""
    from heuristics.simple import simple_plan

    def run(instance, objective, params, *, deadline, seed, warm_start):
        return Result.of(instance, simple_plan(instance), objective, status=Status.FEASIBLE, method="simple",
                         runtime_s=deadline.elapsed())

    monkeypatch.setitem(METHODS, "simple", Method("simple", "the sweep baseline", None, run, warm_start=False))
    res = solve(farm6, "distance", "simple")
    assert res.method == "simple" and res.value == evaluate(farm6, simple_plan(farm6)).values["distance"]
    assert "simple" in method_names()

    def lying(instance, objective, params, *, deadline, seed, warm_start):  # a method reporting its own number
        return run(instance, objective, params, deadline=deadline, seed=seed, warm_start=warm_start).replace(value=1.0)

    monkeypatch.setitem(METHODS, "lying", Method("lying", "wrong value", None, lying, warm_start=False))
    with pytest.raises(AssertionError, match="reported 1.0 for a plan scoring"):
        solve(farm6, "distance", "lying")


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_a_method_without_profile_support_runs_on_the_min_d_relaxation(monkeypatch, objective):
    """A method registered with ``profiles=False`` gets ``without_profiles()``: its plan is re-scored (and its
    entrances re-chosen) on each machine's own d, never ``optimal``, and its bound (the relaxation's optimum
    for brute force) stays a valid bound."""
    from instances.generate.random_matrix import tiny_profile_instance
    from tests.helpers import capacitated_optimum

    monkeypatch.setitem(METHODS, "brute", dataclasses.replace(METHODS["brute"], profiles=False))
    lifted = 0
    for seed in (0, 2, 3, 4, 5, 6, 7, 11, 13, 14):
        inst = tiny_profile_instance(seed)
        best = capacitated_optimum(inst, objective)
        res = solve(inst, objective, "brute")
        assert res.status is Status.FEASIBLE
        assert res.value == pytest.approx(evaluate(inst, res.solution).value(objective), rel=1e-12)
        assert res.value >= best * (1 - 1e-9) - 1e-9
        relaxed = solve_brute(inst.without_profiles(), objective).value
        assert res.bound == pytest.approx(relaxed, rel=1e-12) and res.bound <= best * (1 + 1e-9) + 1e-9
        lifted += best > relaxed * (1 + 1e-9)
    assert lifted >= 3  # the profiles matter: the relaxation's optimum is below the instance's
