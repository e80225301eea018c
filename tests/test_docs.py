"""The manual in docs/ is real: its format examples load and score as stated,
every page is in mkdocs.yml's nav and every nav entry is a page, and the repository files it names exist.

The strict build itself (broken links, anchors, API references) is ``make docs`` (``mkdocs build --strict``),
run by ``make test`` after ruff."""

from __future__ import annotations

import re

import pytest

from tests.helpers import DOCS, ROOT, check_format_examples, json_blocks, run_replan_example

PAGES = sorted(p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md"))


def nav_pages(nav) -> list[str]:
    """The page paths of a mkdocs nav (nested lists of {title: path or list} and bare paths)."""
    if isinstance(nav, str):
        return [nav]
    if isinstance(nav, dict):
        return [p for v in nav.values() for p in nav_pages(v)]
    return [p for item in nav for p in nav_pages(item)]


def test_docs_format_examples_are_true():
    """The examples of docs/formats.md (farm, matrix /1 and /2, solution) load and score as stated."""
    blocks = json_blocks(DOCS / "formats.md")
    assert [b["format"] for b in blocks] == ["edvrp-instance/1", "edvrp-instance/1", "edvrp-matrix/1",
                                             "edvrp-matrix/2", "edvrp-solution/1"]
    check_format_examples(blocks)
    # no other page carries a format example that escapes the check
    others = [p for p in DOCS.rglob("*.md") if p.name != "formats.md"]
    assert not [b for b in json_blocks(*others) if "format" in b]


def test_every_page_is_in_the_nav_and_every_nav_entry_is_a_page():
    yaml = pytest.importorskip("yaml")  # a dependency of mkdocs (the dev extra)
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    nav = nav_pages(config["nav"])
    assert len(nav) == len(set(nav)), "a page is twice in the nav"
    assert sorted(set(nav) - set(PAGES)) == [], "nav entries without a page"
    assert sorted(set(PAGES) - set(nav)) == [], "pages missing from mkdocs.yml's nav"


def test_the_files_the_docs_name_exist():
    named = set()
    for page in DOCS.rglob("*.md"):
        text = page.read_text()
        named |= set(re.findall(r"\btests/[\w/]+\.py\b", text))
        named |= set(re.findall(r"\breports/[\w/]+\.(?:md|csv)\b", text))
    # reports/out/ and reports/demo/ are where runs write (not committed)
    written = ("reports/out/", "reports/demo/")
    missing = sorted(p for p in named if not p.startswith(written) and not (ROOT / p).exists())
    assert not missing, f"docs name files that do not exist: {missing}"


def test_the_api_reference_names_modules_that_exist():
    """Every ``::: module`` of docs/reference/ is a module of the repository (the build resolves its members)."""
    pages = (DOCS / "reference").glob("*.md")
    targets = sorted({m for p in pages for m in re.findall(r"^::: ([\w.]+)", p.read_text(), re.M)})
    assert targets
    missing = [t for t in targets
               if not ((ROOT / t.replace(".", "/")).with_suffix(".py").exists()
                       or (ROOT / t.replace(".", "/") / "__init__.py").exists())]
    assert not missing, f"API reference entries without a module: {missing}"


def test_the_replan_recipe_runs(cli, tmp_path, monkeypatch):
    """docs/recipes/replan.md's commands run as written (5 s time limits)."""
    monkeypatch.chdir(tmp_path)
    run_replan_example((DOCS / "recipes" / "replan.md").read_text(), cli, tmp_path)
