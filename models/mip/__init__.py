"""The exact MIP of the EDVRP on HiGHS: three models, one cut loop, one separator.

* :mod:`models.mip.solve` -- :func:`solve_mip` (model choice, start, result) and :class:`MipStats`;
* :mod:`models.mip.params` -- :class:`MipParams`;
* :mod:`models.mip.tour` -- distance, one route on line endpoints (symmetric metric d);
* :mod:`models.mip.fleet` -- fuel and makespan on line endpoints (symmetric metric d);
* :mod:`models.mip.directed` -- the directed Pyomo model for any d;
* :mod:`models.mip.cutloop` -- LP and integer cut rounds shared by all three;
* :mod:`models.mip.separation` -- the whole-line subtour separator;
* :mod:`models.mip.endpoints` -- the endpoint graph; :mod:`models.mip.vehicles` -- model vehicles.

Names are loaded on first use, so ``models.mip.params`` imports nothing heavy.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {"solve_mip": "models.mip.solve", "MipStats": "models.mip.solve", "MipParams": "models.mip.params",
            "SUBTOUR_MODES": "models.mip.params", "MODEL_OPTIONS": "models.mip.params"}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'models.mip' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
