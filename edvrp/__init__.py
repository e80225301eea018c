"""edvrp: the public API and the command line.

One call solves with any method and returns one :class:`Result`::

    import edvrp
    inst = edvrp.generate_instance(lines=6, machines=2, seed=1)
    res = edvrp.solve(inst, "time", "mip", time_limit=10)   # Result: value, bound, gap, status
    print(res.value, res.status, res.solution.routes)

Everything is importable from here, loaded lazily on first use (``import edvrp``
itself costs nothing; ``edvrp.render`` pulls in matplotlib only when touched).
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

#: public name -> module that defines it
_EXPORTS: dict[str, str] = {
    # problem model and formats
    "Instance": "instances.instance",
    "Solution": "instances.solution",
    "Machine": "instances.machines",
    "FLEETS": "instances.machines",
    "fleet": "instances.machines",
    "random_machines": "instances.machines",
    "OBJECTIVES": "instances.objectives",
    "parse_objective": "instances.objectives",
    "EdvrpError": "instances.errors",
    "InvalidSolution": "instances.errors",
    "load_instance": "instances.formats.io",
    "save_instance": "instances.formats.io",
    "save_matrix": "instances.formats.io",
    "load_solution": "instances.formats.io",
    "save_solution": "instances.formats.io",
    "save_result": "instances.formats.io",
    "generate_instance": "instances.generate.generator",
    "random_matrix_instance": "instances.generate.random_matrix",
    "read_geojson": "instances.formats.geojson_in",
    "parse_geojson": "instances.formats.geojson_in",
    "to_geojson": "instances.formats.geojson_out",
    "write_geojson": "instances.formats.geojson_out",
    # the one evaluator and the validator
    "Evaluation": "instances.evaluate",
    "evaluate": "instances.evaluate",
    "score": "instances.evaluate",
    "batch_evaluate": "instances.evaluate",
    "batch_objective": "instances.evaluate",
    "validate": "instances.validate",
    "is_valid": "instances.validate",
    # the one solve, its result and stopping rule
    "solve": "edvrp.methods",
    "method_names": "edvrp.methods",
    "solve_warm": "edvrp.warm_start",
    "WarmStarted": "edvrp.warm_start",
    "Result": "instances.result",
    "Status": "instances.result",
    "Deadline": "instances.stopping",
    "request_interrupt": "instances.stopping",
    # method parameters
    "OGAParams": "heuristics.params",
    "RandParams": "heuristics.params",
    "MipParams": "models.mip.params",
    "RoutingParams": "models.routing_params",
    # methods by their own functions
    "simple_plan": "heuristics.simple",
    "solve_brute": "models.brute",
    "solve_routing": "models.routing",
    "solve_mip": "models.mip",
    "solve_oga": "heuristics.oga",
    "solve_rand": "heuristics.baselines",
    "solve_variant": "heuristics.baselines",
    # constructive plans
    "nearest_tour": "instances.plans.construct",
    "split_tour": "instances.plans.construct",
    # re-planning mid-operation
    "replan": "edvrp.replanning",
    "Replan": "edvrp.replanning",
    "simulate": "instances.plans.residual",
    "residual_instance": "instances.plans.residual",
    "merge": "instances.plans.residual",
    # certificates and bounds
    "certify": "edvrp.certification",
    "certify_plan": "models.certify",
    "certify_value": "models.certificate",
    "lower_bound": "models.bounds",
    # the regression oracle
    "gaps_against": "instances.oracle.suite",
    "read_manifest": "instances.oracle.suite",
    # drawing
    "render": "instances.plotting.render",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'edvrp' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # cache: the next access is a plain lookup
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
