"""Exact MIP for the EDVRP (Pyomo + HiGHS): the public entry points.

The formulation lives in :mod:`models.mip_model`, the solve loop (limits,
warm starts, subtour cuts, bounds) in :mod:`models.mip_solve`.
"""

from __future__ import annotations

from models.mip_model import MipModel, build_model
from models.mip_solve import SUBTOUR_MODES, solve_mip

__all__ = ["MipModel", "build_model", "solve_mip", "SUBTOUR_MODES"]
