"""The parameters of OGA and its ablation variants, rand and the memetic search, validated once.

A field with ``metadata["cli"]`` is an ``edvrp solve`` option (keys: :func:`edvrp.cli.method_options`).

The defaults are the paper's (Sec. 3.1): population 200, 200 generations,
crossover 0.6, local inversion 0.5, inter-group exchange 0.5, inter-group
transfer 0.6, entrance inversion 0.5, intra-group sorting 0.8, greedy path 0.8.
The two "ordered" operators can be switched off for the ablation variants
(GA-no-order, OGA-greedy, OGA-sort).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

import numpy as np

from instances.errors import EdvrpError

_PROBS = ("crossover", "local_inversion", "exchange", "transfer", "entrance_inversion",
          "sorting", "greedy")

#: Variant name -> (use_sorting, use_greedy).
VARIANTS: dict[str, tuple[bool, bool]] = {
    "oga": (True, True),
    "oga-greedy": (False, True),
    "oga-sort": (True, False),
    "ga-no-order": (False, False),
}


@dataclass(frozen=True)
class OGAParams:
    """All OGA settings (frozen; bad values raise :class:`EdvrpError` naming the field).

    Attributes
    ----------
    population, generations : int
        Population size (>= 2) and number of generations (>= 0).
    crossover, local_inversion, exchange, transfer, entrance_inversion, sorting, greedy : float
        Per-individual probabilities in [0, 1] of crossover (per parent pair) and of
        each mutation operator (per offspring).
    use_sorting, use_greedy : bool
        Switches for intra-group sorting and the greedy path (the "ordered" operators).
    """

    population: int = field(default=200, metadata={"cli": "--population", "help": "GA population size", "min": 1})
    generations: int = field(default=200, metadata={"cli": "--generations", "help": "GA generations", "min": 1})
    crossover: float = 0.6
    local_inversion: float = 0.5
    exchange: float = 0.5
    transfer: float = 0.6
    entrance_inversion: float = 0.5
    sorting: float = 0.8
    greedy: float = 0.8
    use_sorting: bool = True
    use_greedy: bool = True

    def __post_init__(self) -> None:
        for name, low in (("population", 2), ("generations", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise EdvrpError(f"{name}: must be an integer >= {low}, got {v!r}")
        for name in _PROBS:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v <= 1.0:
                raise EdvrpError(f"{name}: probability must be a number in [0, 1], got {v!r}")
            object.__setattr__(self, name, float(v))
        for name in ("use_sorting", "use_greedy"):
            if not isinstance(getattr(self, name), bool):
                raise EdvrpError(f"{name}: must be true or false, got {getattr(self, name)!r}")

    @classmethod
    def variant(cls, name: str, **changes: Any) -> OGAParams:
        """Parameters of a named variant (oga, oga-greedy, oga-sort, ga-no-order)."""
        try:
            sort, greedy = VARIANTS[name]
        except KeyError:
            raise EdvrpError(f"variant: {name!r} is not one of {', '.join(VARIANTS)}") from None
        return cls(use_sorting=sort, use_greedy=greedy, **changes)

    @property
    def name(self) -> str:
        """The variant this parameter set corresponds to."""
        for n, flags in VARIANTS.items():
            if flags == (self.use_sorting, self.use_greedy):
                return n
        raise AssertionError("unreachable")  # pragma: no cover

    def replace(self, **changes: Any) -> OGAParams:
        """A validated copy with some fields changed."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise EdvrpError(f"{sorted(unknown)[0]}: not an OGA parameter")
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class RandParams:
    """The budget of ``rand`` (best of random plans), validated once.

    Attributes
    ----------
    plans : int or None
        Number of random plans to score (reproducible); None: no plan budget
        (then a time limit must stop it). The default is OGA's budget in the
        paper's configuration, 200 x (200 + 1) = 40,200 plans.
    """

    plans: int | None = field(default=40_200, metadata={
        "cli": "--plans", "help": "number of random plans", "min": 1,
        "with_time_limit": None})

    def __post_init__(self) -> None:
        v = self.plans
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
            raise EdvrpError(f"plans: must be an integer >= 1, got {v!r}")


@dataclass(frozen=True)
class MemeticParams:
    """Settings of :func:`solve_memetic` (frozen; bad values raise :class:`EdvrpError` naming the field).

    Attributes
    ----------
    iterations : int or None
        Offspring to generate (the reproducible budget); None: until the
        deadline (then a deadline is required).
    max_no_improve : int
        Offspring without a new best plan before the population restarts.
    population, offspring : int
        Minimum population size mu and generation size lambda (survivor
        selection runs at mu + lambda).
    initial : int or None
        Individuals of the first population (default ``2 * population``).
    elite, close : int
        Individuals protected by the biased fitness, and neighbours of the
        diversity contribution.
    neighbours : int
        Granular neighbourhood size (nearest lines per line).
    window : int
        Largest position gap of a move inside one route (bounds the cost of
        scoring an inner segment on very long routes).
    rebalance : int
        Split-and-descend rounds after each descent (0: none).
    """

    iterations: int | None = field(default=3000, metadata={
        "cli": "--iterations", "help": "offspring to generate", "min": 1,
        "with_time_limit": None})
    max_no_improve: int = 1000
    population: int = 15
    offspring: int = 25
    initial: int | None = None
    elite: int = 4
    close: int = 5
    neighbours: int = 15
    window: int = 120
    rebalance: int = 3

    def __post_init__(self) -> None:
        for name, low in (("max_no_improve", 1), ("population", 2), ("offspring", 1), ("elite", 0),
                          ("close", 1), ("neighbours", 1), ("window", 1), ("rebalance", 0)):
            _check_int(name, getattr(self, name), low)
        for name in ("iterations", "initial"):
            v = getattr(self, name)
            if v is not None:
                _check_int(name, v, 0 if name == "iterations" else 1)
        if self.elite > self.population:
            raise EdvrpError(f"elite: {self.elite} exceeds population {self.population}")

    def replace(self, **changes: Any) -> MemeticParams:
        """A validated copy with some fields changed."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise EdvrpError(f"{sorted(unknown)[0]}: not a memetic parameter")
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _check_int(name: str, v: Any, low: int) -> None:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
        raise EdvrpError(f"{name}: must be an integer >= {low}, got {v!r}")
