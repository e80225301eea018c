"""Every compiled kernel also runs as plain Python and gives the same results (issue 30).

The plain-Python path is what a time-limited solve runs on a fresh install
(empty numba cache) and what ``NUMBA_DISABLE_JIT=1`` runs on purpose; numpy
checks its indices, so it is also how reads past an array are found
(``make test-boundscheck``). Here the plain functions (a dispatcher's
``py_func``, or :func:`heuristics.memetic_kernels.interpreted`) run on tiny
instances with yards, machines ending at a yard and ready times, and must
reproduce the compiled run exactly: same plans, same values, same counters.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

from heuristics import kernels
from heuristics import memetic_kernels as mk
from heuristics.memetic import MemeticParams, solve_memetic
from heuristics.oga import solve_oga
from heuristics.params import OGAParams
from instances import compiled
from instances.formats.io import save_instance
from instances.objectives import OBJECTIVES
from instances.validate import validate
from tests.helpers import yard_instance

ROOT = Path(__file__).resolve().parents[2]
BUDGET = MemeticParams(iterations=6, population=6, offspring=6)
compiled_only = pytest.mark.skipif(not compiled.AVAILABLE, reason="kernels not compiled: nothing to compare")


def plain(monkeypatch: pytest.MonkeyPatch, module: ModuleType) -> None:
    """Replace every compiled kernel of ``module`` by its Python function (calls between kernels
    go through the module's globals, so they run as plain Python too)."""
    for name, value in list(vars(module).items()):
        if compiled.is_compiled(value):
            monkeypatch.setattr(module, name, value.py_func)


def test_interpreted_copy_is_plain_python():
    py = mk.interpreted()
    assert not py.AVAILABLE and py is mk.interpreted()
    assert not any(compiled.is_compiled(getattr(py, n)) for n in mk.ENTRY_POINTS)
    if not mk.AVAILABLE:  # NUMBA_DISABLE_JIT=1 or no numba: the module itself is the plain code
        assert py is mk


@compiled_only
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_memetic_search_interpreted_equals_compiled(objective):
    for seed in range(3):
        inst = yard_instance(seed, L=5 + seed)
        a = solve_memetic(inst, objective, BUDGET, seed=seed)
        b = solve_memetic(inst, objective, BUDGET, seed=seed, _kernels=mk.interpreted())
        validate(inst, b.solution)
        assert a.stats.compiled and not b.stats.compiled
        assert b.routes == a.routes and b.value == a.value
        for field in ("iterations", "educations", "evaluations", "restarts", "best_iteration", "score_mismatches"):
            assert getattr(b.stats, field) == getattr(a.stats, field), field
        assert a.stats.score_mismatches == 0


@compiled_only
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_oga_kernels_as_plain_python_equal_compiled(objective, monkeypatch):
    inst = yard_instance(5, L=8)
    p = OGAParams(population=16, generations=4)
    a = solve_oga(inst, objective, p, seed=2, fast=True)
    plain(monkeypatch, kernels)
    assert not compiled.is_compiled(kernels.objective_rows)
    b = solve_oga(inst, objective, p, seed=2, fast=True)
    assert b.routes == a.routes and b.stats.history == a.stats.history


def test_the_cli_solves_with_numba_disabled_as_compiled(tmp_path):
    """``NUMBA_DISABLE_JIT=1 edvrp solve ... --method memetic`` (an AttributeError before issue 30) gives the
    plan the compiled search gives at the same seed and iterations."""
    inst = yard_instance(11)
    path = tmp_path / "yards.json"
    save_instance(inst, path)
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-m", "edvrp.cli", "solve", str(path), "--method", "memetic",
                          "--objective", "time", "--iterations", "4", "--seed", "3", "--json"],
                         cwd=ROOT, capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout)
    want = solve_memetic(inst, "time", MemeticParams(iterations=4), seed=3)
    assert got["values"]["time"] == pytest.approx(want.value, rel=1e-12)
    assert [[list(s) for s in r] for r in want.routes] == got["routes"]
