"""edvrp: the public API and the command line.

One call solves with any method and returns one :class:`Result`::

    import edvrp
    inst = edvrp.generate_instance(lines=6, machines=2, seed=1)
    res = edvrp.solve(inst, "time", "mip", time_limit=10)   # Result: value, bound, gap, status
    print(res.value, res.status, res.solution.routes)

Everything is importable from here, loaded lazily on first use (``import edvrp``
itself costs nothing; ``edvrp.render`` pulls in matplotlib only when touched). A type
checker reads the same names from their modules (the ``TYPE_CHECKING`` imports below), so
``edvrp.solve_mip(...)`` is a ``Result[MipStats]`` to it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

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
    "solve_mip": "models.mip.solve",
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

if TYPE_CHECKING:  # the lazy names as a type checker sees them (the same table as _EXPORTS, tests/edvrp/test_init.py)
    from edvrp.certification import certify as certify
    from edvrp.methods import method_names as method_names
    from edvrp.methods import solve as solve
    from edvrp.replanning import Replan as Replan
    from edvrp.replanning import replan as replan
    from edvrp.warm_start import WarmStarted as WarmStarted
    from edvrp.warm_start import solve_warm as solve_warm
    from heuristics.baselines import solve_rand as solve_rand
    from heuristics.baselines import solve_variant as solve_variant
    from heuristics.oga import solve_oga as solve_oga
    from heuristics.params import OGAParams as OGAParams
    from heuristics.params import RandParams as RandParams
    from heuristics.simple import simple_plan as simple_plan
    from instances.errors import EdvrpError as EdvrpError
    from instances.errors import InvalidSolution as InvalidSolution
    from instances.evaluate import Evaluation as Evaluation
    from instances.evaluate import batch_evaluate as batch_evaluate
    from instances.evaluate import batch_objective as batch_objective
    from instances.evaluate import evaluate as evaluate
    from instances.evaluate import score as score
    from instances.formats.geojson_in import parse_geojson as parse_geojson
    from instances.formats.geojson_in import read_geojson as read_geojson
    from instances.formats.geojson_out import to_geojson as to_geojson
    from instances.formats.geojson_out import write_geojson as write_geojson
    from instances.formats.io import load_instance as load_instance
    from instances.formats.io import load_solution as load_solution
    from instances.formats.io import save_instance as save_instance
    from instances.formats.io import save_matrix as save_matrix
    from instances.formats.io import save_result as save_result
    from instances.formats.io import save_solution as save_solution
    from instances.generate.generator import generate_instance as generate_instance
    from instances.generate.random_matrix import random_matrix_instance as random_matrix_instance
    from instances.instance import Instance as Instance
    from instances.machines import FLEETS as FLEETS
    from instances.machines import Machine as Machine
    from instances.machines import fleet as fleet
    from instances.machines import random_machines as random_machines
    from instances.objectives import OBJECTIVES as OBJECTIVES
    from instances.objectives import parse_objective as parse_objective
    from instances.oracle.suite import gaps_against as gaps_against
    from instances.oracle.suite import read_manifest as read_manifest
    from instances.plans.construct import nearest_tour as nearest_tour
    from instances.plans.construct import split_tour as split_tour
    from instances.plans.residual import merge as merge
    from instances.plans.residual import residual_instance as residual_instance
    from instances.plans.residual import simulate as simulate
    from instances.plotting.render import render as render
    from instances.result import Result as Result
    from instances.result import Status as Status
    from instances.solution import Solution as Solution
    from instances.stopping import Deadline as Deadline
    from instances.stopping import request_interrupt as request_interrupt
    from instances.validate import is_valid as is_valid
    from instances.validate import validate as validate
    from models.bounds import lower_bound as lower_bound
    from models.brute import solve_brute as solve_brute
    from models.certificate import certify_value as certify_value
    from models.certify import certify_plan as certify_plan
    from models.mip.params import MipParams as MipParams
    from models.mip.solve import solve_mip as solve_mip
    from models.routing import solve_routing as solve_routing
    from models.routing_params import RoutingParams as RoutingParams


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'edvrp' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # cache: the next access is a plain lookup
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
