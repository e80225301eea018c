r"""Optimality certificates: a heuristic's value against a proven lower bound.

Given the heuristic's value :math:`h`, the best plan value found by any
method :math:`u` (the incumbent, :math:`u \le h` when the exact solver was
warm-started from the heuristic) and a lower bound :math:`b` on the optimum
:math:`z^*` (:math:`b \le z^* \le u \le h`), the heuristic's *certified gap*

.. math::

    g_h = \frac{h - b}{h}

bounds its true relative gap :math:`(h - z^*) / h` from above; the heuristic is
*proven optimal* when :math:`g_h \le \tau` (the tolerance, by default the
MIP's relative gap). The incumbent's gap :math:`g_u = (u - b)/u` says how far
the exact search itself got.

Edge cases: every objective value is non-negative, so a bound below 0 is
raised to 0; a bound above the incumbent (the solver's rounding, e.g. HiGHS
reporting ``bound = u (1 + 1e-9)``) is lowered to the incumbent and flagged;
a value of 0 has gap 0 (nothing is below 0). No bound -> no gap.

:func:`models.bounds.lower_bound` is a cheap combinatorial lower bound (no
solver) that certifies something even when the MIP's bound is still weak;
callers take the larger of the two.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from instances.errors import EdvrpError
from instances.result import clamp_bound, relative_gap

DEFAULT_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Certificate:
    """What a bound proves about a heuristic value (see the module docstring).

    Attributes
    ----------
    heuristic, incumbent : float
        h and u (u = min(h, best found)).
    bound : float or None
        The bound used (after clamping to [0, u]); None when no bound is known.
    gap : float or None
        (h - b) / h, the heuristic's certified gap.
    incumbent_gap : float or None
        (u - b) / u.
    proven_optimal : bool
        gap <= tolerance.
    improved : bool
        The incumbent is better than the heuristic (so it is *not* optimal).
    bound_clamped : bool
        The given bound exceeded u and was lowered to it.
    tolerance : float
    """

    heuristic: float
    incumbent: float
    bound: float | None
    gap: float | None
    incumbent_gap: float | None
    proven_optimal: bool
    improved: bool
    bound_clamped: bool
    tolerance: float

    @property
    def status(self) -> str:
        """``proven_optimal``, ``improved`` (a better plan was found), ``gap`` or ``no_bound``."""
        if self.proven_optimal:
            return "proven_optimal"
        if self.improved:
            return "improved"
        return "gap" if self.bound is not None else "no_bound"

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "status": self.status}


def certify_value(heuristic: float, bound: float | None = None, incumbent: float | None = None,
                  tolerance: float = DEFAULT_TOLERANCE) -> Certificate:
    """The certificate of ``heuristic`` given a lower ``bound`` and the best value found.

    Parameters
    ----------
    heuristic : float
        The heuristic's (evaluated) objective value, >= 0.
    bound : float, optional
        A proven lower bound on the optimum (None or -inf: unknown).
    incumbent : float, optional
        The best plan value found by any method (default: the heuristic's).
    tolerance : float
        Relative gap at or below which the heuristic counts as proven optimal.

    Raises
    ------
    EdvrpError
        Negative or non-finite values, or a negative tolerance.
    """
    for name, v in (("heuristic", heuristic), ("incumbent", incumbent)):
        if v is not None and not (math.isfinite(v) and v >= 0):
            raise EdvrpError(f"{name}: objective values are finite and >= 0, got {v!r}")
    if not tolerance >= 0:
        raise EdvrpError(f"tolerance: must be >= 0, got {tolerance!r}")
    if bound is not None and math.isnan(bound):
        raise EdvrpError("bound: not a number")
    h = float(heuristic)
    u = h if incumbent is None else min(h, float(incumbent))
    improved = u < h - tolerance * max(h, 1e-300) if h > 0 else False
    if bound is None or bound == -math.inf:
        return Certificate(h, u, None, None, None, False, improved, False, float(tolerance))
    clamped = max(0.0, float(bound)) > u
    b = clamp_bound(u, bound)
    gap = relative_gap(h, b)
    return Certificate(h, u, b, gap, relative_gap(u, b), gap <= tolerance, improved, clamped, float(tolerance))
