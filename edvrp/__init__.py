"""edvrp: the public API and the command line.

Everything is importable from here, loaded lazily on first use (``import edvrp``
itself costs nothing; ``edvrp.render`` pulls in matplotlib only when touched)::

    import edvrp
    inst = edvrp.generate_instance(fields=4, fleet="paper4", seed=0)
    best = edvrp.solve_brute(edvrp.generate_instance(lines=6, machines=2), "time")
    print(edvrp.evaluate(inst, edvrp.simple_plan(inst)).values)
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
    "load_instance": "instances.io",
    "save_instance": "instances.io",
    "save_matrix": "instances.io",
    "load_solution": "instances.io",
    "save_solution": "instances.io",
    "generate_instance": "instances.generator",
    "random_matrix_instance": "instances.random_matrix",
    "read_geojson": "instances.readers.geojson",
    "parse_geojson": "instances.readers.geojson",
    "to_geojson": "instances.geojson_export",
    "write_geojson": "instances.geojson_export",
    # the one evaluator and the validator
    "Evaluation": "instances.evaluate",
    "evaluate": "instances.evaluate",
    "score": "instances.evaluate",
    "batch_evaluate": "instances.evaluate",
    "batch_objective": "instances.evaluate",
    "validate": "instances.validate",
    "is_valid": "instances.validate",
    # methods
    "simple_plan": "heuristics.simple",
    "solve_brute": "models.brute",
    "solve_routing": "models.routing",
    "OGAParams": "heuristics.params",
    "solve_oga": "heuristics.oga",
    "solve_rand": "heuristics.baselines",
    "solve_variant": "heuristics.baselines",
    "certify_value": "models.certificate",
    "lower_bound": "models.bounds",
    # reports
    "render": "reports.render",
    "certify": "reports.certify",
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
