"""The README's format examples are real: they load, and the plan's values are the evaluator's."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from instances.evaluate import evaluate
from instances.io import instance_from_dict, solution_from_dict
from models.brute import solve_brute

README = Path(__file__).resolve().parents[2] / "README.md"


def json_blocks() -> list[dict]:
    return [json.loads(b) for b in re.findall(r"```json\n(.*?)```", README.read_text(), re.S)]


def test_readme_examples_are_true():
    blocks = {b["format"]: b for b in json_blocks()}
    inst = instance_from_dict(blocks["edvrp-matrix/1"], "README")
    sol = solution_from_dict(blocks["edvrp-solution/1"], "README")
    assert evaluate(inst, sol).values == pytest.approx(sol.values, rel=1e-12)
    assert sol.extra["bound"] == pytest.approx(solve_brute(inst, sol.objective).values[sol.objective])
    assert sol.values[sol.objective] == pytest.approx(sol.extra["bound"])


def test_quick_start_is_exactly_two_commands():
    text = README.read_text()
    quick = re.search(r"## Quick start\n\n```\n(.*?)```", text, re.S).group(1)
    assert quick.split("\n")[:-1] == ["make demo", "make test"]
