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
