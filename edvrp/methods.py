"""The solve-method registry behind ``edvrp solve --method NAME``.

Each method is a function ``run(instance, objective, options) -> Solution``
where ``options`` is the parsed ``argparse.Namespace`` of ``edvrp solve``
(seed, population, generations, plans, time_limit, mip_gap, threads,
warm_start (a Solution or None), verbose). The CLI re-scores every returned
plan with the one evaluator before it prints or writes anything.

Method families add themselves in :func:`_load`, one line each.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Callable

from instances.errors import EdvrpError
from instances.instance import Instance
from instances.solution import Solution

Runner = Callable[[Instance, str, argparse.Namespace], Solution]


@dataclass(frozen=True)
class Method:
    name: str
    run: Runner
    help: str


METHODS: dict[str, Method] = {}


def register(name: str, help: str) -> Callable[[Runner], Runner]:
    """Decorator: register ``fn`` as ``edvrp solve --method name``."""

    def deco(fn: Runner) -> Runner:
        METHODS[name] = Method(name, fn, help)
        return fn

    return deco


def _load() -> None:
    # Importing a family's adapter module registers its methods.
    import edvrp.method_brute  # noqa: F401
    import edvrp.method_mip  # noqa: F401
    import edvrp.method_oga  # noqa: F401
    import edvrp.method_routing  # noqa: F401


def get_method(name: str) -> Method:
    if not METHODS:
        _load()
    try:
        return METHODS[name]
    except KeyError:
        raise EdvrpError(f"--method: {name!r} is not one of {', '.join(sorted(METHODS))}") from None


def method_names() -> list[str]:
    if not METHODS:
        _load()
    return sorted(METHODS)
