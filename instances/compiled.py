"""The one switch of the compiled (numba) kernels: compiled, or the same functions as plain Python.

Every kernel of the project (:mod:`heuristics.memetic_kernels`,
:mod:`heuristics.kernels`, :mod:`models.makespan.pricing`) is written in plain loops
over numpy arrays, so it also runs uncompiled with the same results. It runs
uncompiled when numba is missing or when ``NUMBA_DISABLE_JIT=1`` (numba then
hands the plain function back: it has none of a dispatcher's attributes, so
callers ask :func:`loaded` and :func:`ready` here instead of reading them).
Interpreted, numpy checks every index; compiled, numba does not unless
``NUMBA_BOUNDSCHECK=1`` (``make test-boundscheck`` runs the kernel tests both
ways).
"""

from __future__ import annotations

import glob
import importlib
import inspect
import os
import sys
from collections.abc import Callable, Iterable
from types import ModuleType
from typing import Any

numba: ModuleType | None
try:  # numba is a declared dependency; without it every kernel runs as plain Python
    numba = importlib.import_module("numba")
except ImportError:  # pragma: no cover - exercised only without numba
    numba = None

#: True when kernels are compiled: numba is importable and its compiler is on.
AVAILABLE: bool = numba is not None and not numba.config.DISABLE_JIT


def jit(fn: Callable[..., Any] | None = None, *, compiled: bool = True, **options: Any) -> Any:
    """``numba.njit(cache=True, **options)``, or ``fn`` itself when not compiling.

    Parameters
    ----------
    fn : callable, optional
        The kernel; without it, a decorator is returned (``@jit(inline="always")``).
    compiled : bool
        False: return the plain function even when numba is on (an interpreted copy of a module).
    **options
        numba's options (``inline``, ``_nrt``, ...).
    """
    def deco(f: Callable[..., Any]) -> Any:
        if not (compiled and AVAILABLE) or numba is None:
            return f
        return numba.njit(cache=True, **options)(f)

    return deco if fn is None else deco(fn)


def is_compiled(fn: Any) -> bool:
    """True when ``fn`` is a numba dispatcher (not the plain function)."""
    return hasattr(fn, "py_func") and hasattr(fn, "signatures")


def loaded(fn: Any) -> bool:
    """True when the dispatcher ``fn`` has a compiled signature in this process (compiled or loaded)."""
    return is_compiled(fn) and bool(fn.signatures)


def cached(fn: Any) -> bool:
    """True when numba's on-disk cache holds ``fn`` compiled from its current source file.

    The index file (``<module>.<name>-<line>.py<version>.nbi`` in the
    dispatcher's public ``stats.cache_path``) must be newer than the source:
    numba rewrites the index whenever it compiles from a changed file. This
    errs on the safe side: a file restored to cached contents reads as not
    cached (the caller then runs interpreted or compiles, never loads stale code).
    """
    if not is_compiled(fn):
        return False
    try:
        cache_dir = fn.stats.cache_path
        source = inspect.getfile(fn.py_func)
    except (AttributeError, TypeError, OSError):  # pragma: no cover - no cache for this dispatcher
        return False
    stem = os.path.splitext(os.path.basename(source))[0]
    name = fn.py_func.__qualname__.replace("<", "").replace(">", "")
    line = fn.py_func.__code__.co_firstlineno
    pattern = f"{stem}.{name}-{line}.py{sys.version_info[0]}{sys.version_info[1]}*.nbi"
    index = glob.glob(os.path.join(glob.escape(cache_dir), pattern))
    try:
        return bool(index) and max(os.path.getmtime(f) for f in index) >= os.path.getmtime(source)
    except OSError:  # pragma: no cover - removed meanwhile
        return False


def ready(fns: Iterable[Any]) -> bool:
    """True when every kernel of ``fns`` runs compiled without compiling (loaded, or cached on disk).

    Under a time limit a method must not pay a first-ever compilation (10-60 s
    of CPU): it asks this first and otherwise runs its uncompiled code.
    """
    return AVAILABLE and all(loaded(f) or cached(f) for f in fns)


__all__ = ["AVAILABLE", "jit", "is_compiled", "loaded", "cached", "ready"]
