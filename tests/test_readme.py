"""The README's examples are real: the format examples load and score as stated, the keys it documents
are the keys written, and the paths it names exist."""

from __future__ import annotations

import re

from tests.helpers import README, ROOT, check_format_examples, json_blocks, run_replan_example


def test_readme_format_examples_are_true():
    """The farm, matrix (/1 and /2) and solution examples load and score as stated (shared with the docs' test)."""
    check_format_examples(json_blocks(README))


def test_quick_start_is_exactly_two_commands():
    text = README.read_text()
    quick = re.search(r"## Quick start\n\n```\n(.*?)```", text, re.S).group(1)
    assert quick.split("\n")[:-1] == ["make demo", "make test"]


def test_the_test_files_the_readme_names_exist():
    named = set(re.findall(r"\btests/[\w/]+\.py\b", README.read_text()))
    missing = sorted(p for p in named if not (ROOT / p).exists())
    assert not missing, f"README names test files that do not exist: {missing}"


def test_the_replan_worked_example_runs(cli, tmp_path, monkeypatch):
    """The recipe's commands (plan, a breakdown at half the makespan, re-plan, render, the OGA re-plan) run as
    written, with 5 s time limits; the breakdown time is half the makespan of the plan made here."""
    monkeypatch.chdir(tmp_path)
    run_replan_example(README.read_text(), cli, tmp_path)
