"""The README's examples are real: the format examples load and score as stated, the keys it documents
are the keys written, and the paths it names exist."""

from __future__ import annotations

import re

from tests.helpers import README, ROOT, check_format_examples, json_blocks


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
    import shlex

    from instances.evaluate import evaluate
    from instances.io import load_instance, load_solution

    text = README.read_text()
    block = re.search(r"## Recipe: re-planning after a breakdown\n.*?```\n(.*?)```", text, re.S).group(1)
    lines = [ln.split("#")[0].strip() for ln in block.strip().splitlines()]
    monkeypatch.chdir(tmp_path)
    farm = str(ROOT / "instances" / "data" / "default_farm.json")
    half = None
    for line in lines:
        argv = shlex.split(line)
        assert argv[0] == "edvrp"
        argv = [farm if a == "instances/data/default_farm.json" else a for a in argv[1:]]
        if "--at" in argv:
            argv[argv.index("--at") + 1] = repr(half)
        if "--time-limit" in argv:
            argv[argv.index("--time-limit") + 1] = "5"
        code, out, err = cli(*argv)
        assert code == 0, (line, err)
        if argv[0] == "evaluate":
            ms = evaluate(load_instance(farm), load_solution("plan.json")).makespan
            half = ms / 2
            assert f"time {ms:.3f} s" in out
        if argv[0] == "replan":
            assert "certified gap of the new plan" in out and "combined (done + new)" in out
    inst = load_instance(farm)
    r = load_instance("residual.json")
    assert r.line_ids is not None and r.n_machines == inst.n_machines - 1
    assert (tmp_path / "replan.png").stat().st_size > 10_000
