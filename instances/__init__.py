"""The EDVRP problem: machines, instances, plans, formats, evaluation, validation, farms."""

from __future__ import annotations

from instances.errors import EdvrpError, InvalidSolution
from instances.evaluate import Evaluation, batch_evaluate, batch_objective, evaluate, score
from instances.formats.io import load_instance, load_solution, save_instance, save_matrix, save_solution
from instances.instance import Instance
from instances.machines import FLEETS, Machine, fleet, random_machines
from instances.objectives import OBJECTIVES, parse_objective
from instances.solution import Solution
from instances.validate import is_valid, validate

__all__ = [
    "EdvrpError", "InvalidSolution", "Evaluation", "batch_evaluate", "batch_objective",
    "evaluate", "score", "Instance", "load_instance", "load_solution", "save_instance",
    "save_matrix", "save_solution", "FLEETS", "Machine", "fleet", "random_machines",
    "OBJECTIVES", "parse_objective", "Solution", "is_valid", "validate",
]
