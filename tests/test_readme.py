"""The README is one page and true: the quick start is exactly the two commands, its Python example runs
and prints what it says, its method list, CLI table and links match the code and the files.

The format examples and the recipes live in docs/ and are checked by tests/test_docs.py."""

from __future__ import annotations

import contextlib
import io
import re

from tests.helpers import README, ROOT

MAX_LINES = 250


def test_readme_is_one_page():
    assert len(README.read_text().splitlines()) <= MAX_LINES


def test_quick_start_is_exactly_two_commands():
    text = README.read_text()
    quick = re.search(r"## Quick start\n\n```\n(.*?)```", text, re.S).group(1)
    assert quick.split("\n")[:-1] == ["make demo", "make test"]


def test_the_method_list_is_the_registry():
    import edvrp

    text = README.read_text()
    line = re.search(r"Methods \(`edvrp.method_names\(\)`\): (.*?)\. Objectives", text, re.S).group(1)
    assert re.findall(r"`([\w-]+)`", line) == edvrp.method_names()


def test_the_cli_table_is_the_cli():
    """Every subcommand of the CLI is in the table and every row is a subcommand (import by its formats)."""
    import argparse

    from edvrp.cli import build_parser

    def choices(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        return dict(sub.choices)

    top = choices(build_parser())
    want = {(name,) for name in top if name != "import"} | {("import", f) for f in choices(top["import"])}
    rows = re.findall(r"^\| `edvrp ([\w-]+)(?: (carp|geojson))?", README.read_text(), re.M)
    got = {(a,) if not b else (a, b) for a, b in rows}
    assert got == want


def test_the_python_example_runs(monkeypatch):
    """The example runs as written (with 1 s time limits) and its last line prints the method names."""
    import edvrp

    code = re.search(r"## Python example\n\n```python\n(.*?)```", README.read_text(), re.S).group(1)
    assert len(code.strip().splitlines()) <= 10
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(re.sub(r"time_limit=\d+", "time_limit=1", code), "README.md", "exec"), {})
    printed = out.getvalue().strip().splitlines()
    assert len(printed) == 4 and printed[-1] == str(edvrp.method_names())


def test_the_files_and_pages_the_readme_names_exist():
    text = README.read_text()
    named = set(re.findall(r"\]\(([\w/.-]+)\)", text)) | set(re.findall(r"\btests/[\w/]+\.py\b", text))
    named |= {p.rstrip("/") for p in re.findall(r"`((?:reports|instances|docs)/[\w/.-]*)`", text)}
    named.discard("reports/demo")  # what make demo writes
    missing = sorted(p for p in named if not (ROOT / p).exists())
    assert not missing, f"README names files that do not exist: {missing}"
