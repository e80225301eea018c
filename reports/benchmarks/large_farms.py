"""Large farms for the scaling table of ``reports.benchmarks.peers`` (issue 13): about 50, 100, 200, 500 lines.

``python -m reports.benchmarks.peers --methods memetic --scaling reports.benchmarks.large_farms:large_farm``
runs the table on :func:`large_farm` (the generator's ``size="large"`` farms, 10 machines).
"""

from __future__ import annotations

from instances.generate.generator import generate_instance
from instances.instance import Instance

#: Requested line count -> fields of a large farm (about 25 lines per field).
FIELDS_FOR_LINES = {50: 2, 100: 4, 200: 8, 500: 20}
MACHINES = 10


def large_farm(lines: int, seed: int = 0) -> Instance:
    """The large farm closest to ``lines`` lines (:data:`FIELDS_FOR_LINES`) with :data:`MACHINES` machines."""
    fields = FIELDS_FOR_LINES.get(int(lines)) or min(FIELDS_FOR_LINES.values(), key=lambda f: abs(25 * f - lines))
    return generate_instance(fields=fields, machines=MACHINES, seed=seed, size="large")


__all__ = ["large_farm", "FIELDS_FOR_LINES"]
