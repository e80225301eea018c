"""The settings of the MIP (:class:`MipParams`): a light module, so the registry can name it cheaply.

Fields with ``metadata["cli"]`` are ``edvrp solve`` options (keys: :func:`edvrp.cli.method_options`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from instances.errors import EdvrpError

SUBTOUR_MODES = ("auto", "flow", "cuts", "tour")
#: switches of the directed model (:func:`models.mip.directed.build_pyomo`)
MODEL_OPTIONS = ("vehicle_flow", "leave_cuts", "reverse_cuts", "assign")


@dataclass(frozen=True)
class MipParams:
    """Settings of :func:`solve_mip` (frozen; bad values raise :class:`EdvrpError` naming the field).

    Attributes
    ----------
    mip_gap : float or None
        Relative gap at which HiGHS stops (default 1e-6).
    threads : int
        HiGHS threads (1 by default, for reproducibility).
    subtour : {"auto", "flow", "cuts", "tour"}
        ``auto``: the endpoint models where d is symmetric and metric, else
        the directed model with cuts; ``tour``: the endpoint models where they
        apply; ``cuts`` / ``flow``: the directed model with cuts / the flow.
    verbose : bool
        Echo the HiGHS log on the console.
    record_progress : bool
        Record when the best plan improved (``MipStats.progress``).
    highs_options : tuple of (name, value)
        Extra HiGHS options, applied last.
    idle_row : bool
        Fuel on the endpoint fleet model: first prove a bound on the one-route
        distance (the tour model, on :data:`models.mip.solve.IDLE_SHARE` of
        the time) and add it as a row on the total idle metres.
    model_options : tuple of (name, bool)
        Switches of the directed model (``vehicle_flow``, ``leave_cuts``,
        ``reverse_cuts``, ``assign``); setting any selects the directed model.
    """

    mip_gap: float | None = field(default=1e-6, metadata={"cli": "--mip-gap", "help": "relative MIP gap to stop at"})
    threads: int = field(default=1, metadata={"cli": "--threads", "help": "HiGHS threads", "min": 1})
    subtour: str = "auto"
    verbose: bool = field(default=False, metadata={"cli": "--verbose", "help": "show the solver's log"})
    record_progress: bool = False
    idle_row: bool = True
    highs_options: tuple[tuple[str, Any], ...] = ()
    model_options: tuple[tuple[str, bool], ...] = ()

    def __post_init__(self) -> None:
        if self.mip_gap is not None and (isinstance(self.mip_gap, bool) or not (
                isinstance(self.mip_gap, (int, float)) and math.isfinite(self.mip_gap) and self.mip_gap >= 0)):
            raise EdvrpError(f"mip_gap: {self.mip_gap!r} must be a non-negative number")
        if isinstance(self.threads, bool) or not isinstance(self.threads, int) or self.threads < 1:
            raise EdvrpError(f"threads: {self.threads!r} must be an integer >= 1")
        if self.subtour not in SUBTOUR_MODES:
            raise EdvrpError(f"subtour: {self.subtour!r} is not one of {', '.join(SUBTOUR_MODES)}")
        object.__setattr__(self, "highs_options", tuple(dict(self.highs_options).items()))
        opts = tuple(dict(self.model_options).items())
        for key, _ in opts:
            if key not in MODEL_OPTIONS:
                raise EdvrpError(f"model_options: {key!r} is not one of {', '.join(MODEL_OPTIONS)}")
        object.__setattr__(self, "model_options", opts)

    def replace(self, **changes: Any) -> MipParams:
        from dataclasses import replace

        return replace(self, **changes)


__all__ = ["MipParams", "SUBTOUR_MODES", "MODEL_OPTIONS"]
