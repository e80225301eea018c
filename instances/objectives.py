"""The three objectives of the paper and their accepted names."""

from __future__ import annotations

from instances.errors import EdvrpError

#: Canonical objective names, in the order used by every value triple.
OBJECTIVES: tuple[str, ...] = ("distance", "time", "fuel")

_ALIASES = {
    "distance": "distance", "s": "distance", "idle": "distance",
    "time": "time", "t": "time", "makespan": "time",
    "fuel": "fuel", "c": "fuel",
}


def parse_objective(name: str) -> str:
    """Return the canonical objective name for ``name``.

    Accepts ``distance``/``s`` (total idle distance s_P), ``time``/``t``/
    ``makespan`` (t_P = max_k t_k) and ``fuel``/``c`` (total fuel c_P).
    """
    try:
        return _ALIASES[str(name).strip().lower()]
    except KeyError:
        raise EdvrpError(
            f"objective: {name!r} is not one of distance (s), time (t), fuel (c)"
        ) from None


def objective_index(name: str) -> int:
    """Column of ``name`` in a (distance, time, fuel) value triple."""
    return OBJECTIVES.index(parse_objective(name))
