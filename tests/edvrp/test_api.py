"""The public API re-exports (lazy) resolve to the real objects."""

from __future__ import annotations

import subprocess
import sys

import edvrp


def test_every_export_resolves():
    from instances.evaluate import evaluate
    from models.brute import solve_brute

    for name in edvrp.__all__:
        assert getattr(edvrp, name) is not None, name
    assert edvrp.evaluate is evaluate
    assert edvrp.solve_brute is solve_brute


def test_import_is_cheap():
    code = "import sys, edvrp; print(any(m in sys.modules for m in ('numpy', 'matplotlib', 'scipy')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_api_end_to_end():
    inst = edvrp.random_matrix_instance(__import__("numpy").random.default_rng(0), 5, 2)
    best = edvrp.solve_brute(inst, "t")
    edvrp.validate(inst, best)
    base = edvrp.simple_plan(inst)
    assert best.values["time"] <= edvrp.evaluate(inst, base).values["time"]
