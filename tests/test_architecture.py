"""The import direction, read from the source: instances <- {heuristics, models} <- edvrp <- reports.

Every module of the five packages is parsed (``ast``) and every import is collected: top-level and
inside functions, ``from`` and relative imports, and the dynamic ones (``importlib.import_module``
with a literal name, and the name tables of lazy ``__init__`` modules such as ``edvrp._EXPORTS``).

* ``instances`` imports none of the others;
* ``heuristics`` and ``models`` import only ``instances`` (and never each other);
* ``edvrp`` imports ``instances``, ``heuristics`` and ``models`` (never ``reports``);
* ``reports`` may import all, and runs methods through ``edvrp.solve`` / ``edvrp.certify``:
  it imports no solver's own ``solve_*`` function.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests.helpers import ROOT

PACKAGES = ("instances", "heuristics", "models", "reports", "edvrp")
ALLOWED = {
    "instances": {"instances"},
    "heuristics": {"instances", "heuristics"},
    "models": {"instances", "models"},
    "edvrp": {"instances", "heuristics", "models", "edvrp"},
    "reports": set(PACKAGES),
}
#: A report that asks a solver's own function for what ``edvrp.solve`` does not offer, and why.
OWN_SOLVER_CALLS = {
    "reports/benchmarks/bench_oga.py": "times OGA's numpy path (solve_oga(fast=False)) against the kernels",
}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_import_call(node: ast.Call) -> bool:
    f = node.func
    name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
    return name in ("import_module", "__import__")


def imports_of(path: Path) -> set[tuple[str, int]]:
    """(imported module, line) of every import in the file, wherever it is."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out: set[tuple[str, int]] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update((a.name, node.lineno) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against this module's package
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            out.add((target, node.lineno))
        elif isinstance(node, ast.Call) and _is_import_call(node) and node.args:
            arg = node.args[0]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                out.add((arg.value, node.lineno))
        elif isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict):
            names = [t.id for t in node.targets if isinstance(t, ast.Name)]
            if any(n.upper().endswith("EXPORTS") for n in names):  # lazy re-export tables
                for v in node.value.values:
                    if isinstance(v, ast.Constant) and isinstance(v.value, str):
                        out.add((v.value, v.lineno))
    return out


def modules() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py") if ".venv" not in p.parts)


@pytest.mark.parametrize("package", PACKAGES)
def test_imports_follow_the_direction(package):
    bad = []
    for path in (p for p in modules() if p.relative_to(ROOT).parts[0] == package):
        for target, line in sorted(imports_of(path)):
            top = target.split(".")[0]
            if top in PACKAGES and top not in ALLOWED[package]:
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {target}")
    assert not bad, "\n".join(bad)


def _imported_names(path: Path) -> set[tuple[str, str, int]]:
    """(module, name, line) of every ``from heuristics|models... import name`` in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    return {(node.module, a.name, node.lineno) for node in ast.walk(tree)
            if isinstance(node, ast.ImportFrom) and not node.level and node.module
            and node.module.split(".")[0] in ("heuristics", "models") for a in node.names}


def test_reports_run_methods_through_edvrp():
    """One dispatch: a study or benchmark calls ``edvrp.solve`` (its checks, its re-scoring), not ``solve_X``."""
    bad = []
    for path in (p for p in modules() if p.relative_to(ROOT).parts[0] == "reports"):
        rel = str(path.relative_to(ROOT))
        for module, name, line in sorted(_imported_names(path)):
            if name.startswith("solve_") and rel not in OWN_SOLVER_CALLS:
                bad.append(f"{rel}:{line} imports {module}.{name}")
    assert not bad, "\n".join(bad)
    assert all((ROOT / rel).exists() for rel in OWN_SOLVER_CALLS)


def test_the_reader_sees_every_kind_of_import(tmp_path, monkeypatch):
    """The checker itself: nested, relative, dynamic and lazy-table imports are all found."""
    pkg = tmp_path / "models" / "sub"
    pkg.mkdir(parents=True)
    src = pkg / "mod.py"
    src.write_text(
        "import instances.formats.io\n"
        "from . import sibling\n"
        "from ..other import thing\n"
        "def f():\n"
        "    from heuristics.oga import solve_oga\n"
        "    import importlib\n"
        "    return importlib.import_module('reports.campaign')\n"
        "_EXPORTS = {'solve': 'edvrp.solve'}\n")
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    found = {t for t, _ in imports_of(src)}
    assert found == {"instances.formats.io", "models.sub", "models.other", "heuristics.oga", "importlib",
                     "reports.campaign", "edvrp.solve"}


def test_every_package_is_read():
    seen = {p.relative_to(ROOT).parts[0] for p in modules()}
    assert seen == set(PACKAGES)
    assert len(modules()) > 50
