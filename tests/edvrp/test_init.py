"""edvrp (the package): the public API's lazy re-exports resolve to the real objects, importing is cheap."""

from __future__ import annotations

import importlib
import subprocess
import sys

import numpy as np
import pytest

import edvrp


def test_every_export_resolves():
    from instances.evaluate import evaluate
    from instances.result import Result, Status
    from models.brute import solve_brute

    for name in edvrp.__all__:
        assert getattr(edvrp, name) is not None, name
    assert edvrp.evaluate is evaluate
    assert edvrp.solve_brute is solve_brute
    assert edvrp.Result is Result and edvrp.Status is Status
    assert set(dir(edvrp)) >= set(edvrp.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        edvrp.nope  # noqa: B018


def test_no_export_is_a_module_in_any_access_order():
    # every export is a class, function or constant of the library, never a module, in any access order
    code = ("import edvrp, inspect\n"
            "bad = [n for n in edvrp.__all__ if inspect.ismodule(getattr(edvrp, n))]\n"
            "print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_type_checkers_see_every_export():
    # the `if TYPE_CHECKING:` imports of edvrp/__init__.py name exactly the lazy exports, from their modules
    import ast
    import pathlib

    tree = ast.parse(pathlib.Path(edvrp.__file__).read_text())
    block = next(n for n in tree.body if isinstance(n, ast.If) and getattr(n.test, "id", None) == "TYPE_CHECKING")
    names = [(a, n.module) for n in block.body if isinstance(n, ast.ImportFrom) for a in n.names]
    assert all(a.asname in (None, a.name) for a, _ in names)
    assert {a.name: module for a, module in names} == edvrp._EXPORTS


def test_import_is_cheap():
    code = "import sys, edvrp; print(any(m in sys.modules for m in ('numpy', 'matplotlib', 'scipy')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_api_end_to_end():
    inst = edvrp.random_matrix_instance(np.random.default_rng(0), 5, 2)
    best = edvrp.solve_brute(inst, "t")
    assert isinstance(best, edvrp.Result) and best.status == edvrp.Status.OPTIMAL
    edvrp.validate(inst, best.solution)
    base = edvrp.simple_plan(inst)
    assert best.values["time"] <= edvrp.evaluate(inst, base).values["time"]
    assert edvrp.solve_routing is importlib.import_module("models.routing").solve_routing
    assert "routing" in edvrp.method_names()
