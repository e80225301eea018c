"""The README's examples are real: the format examples load and score as stated, the keys it documents
are the keys written, and the paths it names exist."""

from __future__ import annotations

import json
import re

import pytest

from instances.evaluate import evaluate
from instances.farmio import instance_from_farm_dict
from instances.io import instance_from_dict, solution_from_dict
from models.brute import solve_brute
from tests.helpers import README, ROOT


def json_blocks() -> list[dict]:
    return [json.loads(b) for b in re.findall(r"```json\n(.*?)```", README.read_text(), re.S)]


def test_readme_matrix_and_solution_examples_are_true():
    blocks = {b["format"]: b for b in json_blocks()}
    inst = instance_from_dict(blocks["edvrp-matrix/1"], "README")
    raw = blocks["edvrp-solution/1"]
    sol = solution_from_dict(raw, "README")
    assert evaluate(inst, sol).values == pytest.approx(sol.values, rel=1e-12)
    best = solve_brute(inst, sol.objective)
    assert raw["bound"] == pytest.approx(best.value) and raw["status"] == "optimal" and raw["gap"] == 0.0
    assert sol.values[sol.objective] == pytest.approx(raw["bound"]) == raw["value"]
    # the documented keys are exactly the keys a result is written with (edvrp solve --json / -o)
    assert set(raw) == set(best.to_dict())
    assert set(raw["stats"]) == set(best.to_dict()["stats"])


def test_readme_farm_example_is_true():
    farm = next(b for b in json_blocks() if b["format"] == "edvrp-instance/1")
    inst = instance_from_farm_dict(farm, "README")
    d = inst.distance
    assert inst.n_lines == 26 and inst.line_field.tolist() == [-1] + [0] * 13 + [1] * 13
    assert [ln.entrances for ln in inst.farm.lines][13] == ((324.0, 28.0), (576.0, 28.0))
    assert (d[0, 1, 0, 0], d[1, 2, 0, 0], d[1, 2, 0, 1]) == pytest.approx((52, 12, 416))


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


def test_the_yard_examples_are_true():
    """The edvrp-matrix/2 example scores as stated; the farm example with a yard loads with M2 at the barn."""
    from instances.evaluate import evaluate
    from instances.solution import Solution

    blocks = json_blocks()
    m2 = next(b for b in blocks if b["format"] == "edvrp-matrix/2")
    inst = instance_from_dict(m2, "README")
    ev = evaluate(inst, Solution([[(1, 0), (2, 1)], []]))
    assert ev.idle.tolist() == pytest.approx([37.0, 0.0]) and ev.time.tolist() == pytest.approx([92.4, 0.0])
    farm = [b for b in blocks if b["format"] == "edvrp-instance/1"][1]
    f = instance_from_farm_dict(farm, "README")
    L = f.n_lines
    assert f.n_yards == 1 and f.start_node.tolist() == [0, L + 1] and f.ready_s.tolist() == [0.0, 1800.0]
