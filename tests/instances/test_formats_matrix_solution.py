"""JSON round trips of edvrp-matrix/1 and edvrp-solution/1."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.io import (MATRIX_FORMAT, SOLUTION_FORMAT, load_instance, load_solution, read_json,
                          save_matrix, save_solution)
from instances.random_matrix import random_matrix_instance
from instances.solution import Solution
from tests.instances.hand_example import hand_instance


@pytest.mark.parametrize("bt", [False, True])
def test_matrix_round_trip_is_exact(tmp_path, bt):
    inst = random_matrix_instance(np.random.default_rng(4), 7, 3, break_triangle=bt, name="r7")
    path = tmp_path / "m.json"
    save_matrix(inst, path)
    raw = read_json(path)
    assert raw["format"] == MATRIX_FORMAT
    assert np.asarray(raw["distance"]).shape == (8, 8, 2, 2)
    assert raw["line_length"][0] == 0 and len(raw["line_length"]) == 8
    back = load_instance(path)
    assert back.name == "r7"
    assert np.array_equal(back.distance, inst.distance)  # floats survive JSON bit for bit
    assert np.array_equal(back.line_length, inst.line_length)
    assert back.machines == inst.machines
    assert np.array_equal(back.line_field, inst.line_field)
    save_matrix(back, tmp_path / "m2.json")
    assert read_json(tmp_path / "m2.json") == raw


def test_matrix_minimal_fields_only(tmp_path):
    """A hand-written matrix needs only format, line_length, distance, machines."""
    inst = hand_instance()
    data = {"format": MATRIX_FORMAT, "name": "hand",
            "line_length": inst.line_length.tolist(), "distance": inst.distance.tolist(),
            "machines": [{"name": m.name, "work_speed": m.work_speed, "idle_speed": m.idle_speed,
                          "work_fuel": m.work_fuel, "idle_fuel": m.idle_fuel} for m in inst.machines]}
    (tmp_path / "h.json").write_text(json.dumps(data))
    back = load_instance(tmp_path / "h.json")
    assert np.array_equal(back.distance, inst.distance)
    assert back.line_field.tolist() == [-1, 0, 1]  # default: each line its own field


def test_matrix_null_entry_means_no_path(tmp_path):
    inst = hand_instance()
    dist = inst.distance.tolist()
    dist[2][0][1][0] = None
    dist[2][0][1][1] = None
    data = {"format": MATRIX_FORMAT, "line_length": inst.line_length.tolist(), "distance": dist,
            "machines": [m.to_dict() for m in inst.machines]}
    (tmp_path / "n.json").write_text(json.dumps(data))
    with pytest.raises(EdvrpError, match=r"distance\[2\]\[0\]\[1\]\[0\]: no passable path"):
        load_instance(tmp_path / "n.json")


def test_solution_round_trip(tmp_path):
    sol = Solution([[(2, 1), (1, 0)], [], [(3, 0)]], objective="time", method="brute", seed=7,
                   runtime_s=0.25, instance="r3",
                   values={"distance": 1.5, "time": 2.25, "fuel": 0.125},
                   extra={"status": "optimal", "bound": 2.25, "gap": math.inf})
    path = tmp_path / "s.json"
    save_solution(sol, path)
    raw = read_json(path)
    assert raw["format"] == SOLUTION_FORMAT
    assert raw["routes"] == [[[2, 1], [1, 0]], [], [[3, 0]]]
    assert raw["gap"] is None  # non-finite numbers are written as null (valid JSON)
    back = load_solution(path)
    assert back.routes == ((( 2, 1), (1, 0)), (), ((3, 0),))
    for key in ("objective", "method", "seed", "runtime_s", "instance", "values"):
        assert getattr(back, key) == getattr(sol, key)
    assert back.extra == {"status": "optimal", "bound": 2.25, "gap": None}
    save_solution(back, tmp_path / "s2.json")
    assert read_json(tmp_path / "s2.json") == raw


def test_solution_minimal_and_bad(tmp_path):
    (tmp_path / "a.json").write_text('{"format": "edvrp-solution/1", "routes": [[[1, 0]], []]}')
    assert load_solution(tmp_path / "a.json").routes == (((1, 0),), ())
    (tmp_path / "b.json").write_text('{"format": "edvrp-solution/1", "routes": [[[1, 0, 2]]]}')
    with pytest.raises(EdvrpError, match=r"routes\[0\]\[0\]"):
        load_solution(tmp_path / "b.json")
    (tmp_path / "c.json").write_text('{"format": "edvrp-matrix/1", "routes": []}')
    with pytest.raises(EdvrpError, match="format 'edvrp-matrix/1' is not 'edvrp-solution/1'"):
        load_solution(tmp_path / "c.json")
