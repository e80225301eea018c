"""instances.io: JSON round trips of edvrp-matrix/1 and edvrp-solution/1 (plans and results), and
malformed files raise EdvrpError, never another exception (fuzzed: every field, and the first
elements of every list, of a valid file replaced by each junk value in turn, or deleted)."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.io import (
    MATRIX_FORMAT,
    SOLUTION_FORMAT,
    instance_from_dict,
    instance_to_matrix_dict,
    load_instance,
    load_solution,
    read_json,
    save_matrix,
    save_result,
    save_solution,
    solution_from_dict,
)
from instances.random_matrix import random_matrix_instance
from instances.result import Result, Status
from instances.solution import Solution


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


def test_matrix_minimal_fields_only(tmp_path, hand):
    """A hand-written matrix needs only format, line_length, distance, machines."""
    inst = hand
    data = {"format": MATRIX_FORMAT, "name": "hand",
            "line_length": inst.line_length.tolist(), "distance": inst.distance.tolist(),
            "machines": [{"name": m.name, "work_speed": m.work_speed, "idle_speed": m.idle_speed,
                          "work_fuel": m.work_fuel, "idle_fuel": m.idle_fuel} for m in inst.machines]}
    (tmp_path / "h.json").write_text(json.dumps(data))
    back = load_instance(tmp_path / "h.json")
    assert np.array_equal(back.distance, inst.distance)
    assert back.line_field.tolist() == [-1, 0, 1]  # default: each line its own field


def test_matrix_null_entry_means_no_path(tmp_path, hand):
    inst = hand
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
                   runtime_s=0.25, instance="r3", values={"distance": 1.5, "time": 2.25, "fuel": 0.125})
    path = tmp_path / "s.json"
    save_solution(sol, path)
    raw = read_json(path)
    assert raw["format"] == SOLUTION_FORMAT
    assert raw["routes"] == [[[2, 1], [1, 0]], [], [[3, 0]]]
    # a plan file holds the plan only: what a solve found out is written by save_result
    assert set(raw) == {"format", "instance", "objective", "routes", "values", "method", "seed", "runtime_s"}
    back = load_solution(path)
    assert back.routes == (((2, 1), (1, 0)), (), ((3, 0),))
    for key in ("objective", "method", "seed", "runtime_s", "instance", "values"):
        assert getattr(back, key) == getattr(sol, key)
    save_solution(back, tmp_path / "s2.json")
    assert read_json(tmp_path / "s2.json") == raw


def test_non_finite_numbers_are_written_as_null(tmp_path):
    sol = Solution([[(1, 0)]], values={"distance": 1.5, "time": math.inf, "fuel": math.nan})
    save_solution(sol, tmp_path / "s.json")
    assert read_json(tmp_path / "s.json")["values"] == {"distance": 1.5, "time": None, "fuel": None}


def test_result_file_is_a_solution_file_with_the_solve_keys(tmp_path, hand):
    plan = Solution([[(1, 0), (2, 1)], []])
    res = Result.of(hand, plan, "distance", status=Status.OPTIMAL, method="brute", runtime_s=0.5, bound=35.0)
    path = tmp_path / "r.json"
    save_result(res, path)
    raw = read_json(path)
    assert raw["format"] == SOLUTION_FORMAT and raw["routes"] == [[[1, 0], [2, 1]], []]
    assert (raw["status"], raw["value"], raw["bound"], raw["gap"]) == ("optimal", 35.0, 35.0, 0.0)
    assert raw["warm_start_accepted"] is None and raw["stats"] == {}
    assert raw["values"] == pytest.approx(evaluate(hand, plan).values, rel=1e-12)
    # the solve keys are informative: reading the file back gives the plan (unknown keys ignored)
    back = load_solution(path)
    assert back.routes == res.routes and back.values == res.values and back.method == "brute"
    assert back.objective == "distance" and back.instance == "hand"
    extra = {**raw, "comment": "made by hand", "stats": {"anything": [1, 2]}}
    assert solution_from_dict(extra, "x.json").routes == res.routes


def test_solution_minimal_and_bad(tmp_path):
    (tmp_path / "a.json").write_text('{"format": "edvrp-solution/1", "routes": [[[1, 0]], []]}')
    assert load_solution(tmp_path / "a.json").routes == (((1, 0),), ())
    (tmp_path / "b.json").write_text('{"format": "edvrp-solution/1", "routes": [[[1, 0, 2]]]}')
    with pytest.raises(EdvrpError, match=r"routes\[0\]\[0\]"):
        load_solution(tmp_path / "b.json")
    (tmp_path / "c.json").write_text('{"format": "edvrp-matrix/1", "routes": []}')
    with pytest.raises(EdvrpError, match="format 'edvrp-matrix/1' is not 'edvrp-solution/1'"):
        load_solution(tmp_path / "c.json")


# -- fuzzed malformed files ----------------------------------------------------------------------
JUNK = [None, "x", [], {}, -1, 0, float("inf"), [[1]], [None], ["a"], True, [1.5], [[[[]]]], 1.5,
        [0, -1, 2, 3], [-1, 0, 0, 0], 10**400, -(10**400), 1e308, -1e308, "2.5", float("nan"), 1e-320,
        [1e308, 0], [10**400, 1]]
#: a shorter list for the slower farm and GeoJSON loaders (each load builds geometry)
FARM_JUNK = [None, "x", [], {}, -1, 0, True, [[1]], 10**400, 1e308, -1e308, "2.5", float("nan"), 1e-320,
             [1e308, 0], [0, 1e-300]]
DELETE = object()


def paths(d, pre=()):
    if pre:
        yield pre
    if isinstance(d, dict):
        for k, v in d.items():
            yield from paths(v, pre + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d[:2]):
            yield from paths(v, pre + (i,))


def mutate(base, path, value):
    d = copy.deepcopy(base)
    t = d
    for k in path[:-1]:
        t = t[k]
    if value is DELETE:
        if not isinstance(t, dict):
            return None
        del t[path[-1]]
    else:
        t[path[-1]] = value
    return d


def check_only_edvrp_errors(base, load, junk=JUNK):
    n_errors = n_ok = 0
    for path in list(paths(base)):
        for value in junk + [DELETE]:
            d = mutate(base, path, value)
            if d is None:
                continue
            try:
                load(d)
                n_ok += 1
            except EdvrpError as exc:
                assert "\n" not in str(exc)
                n_errors += 1
    return n_errors, n_ok


def test_matrix_loader_fuzz():
    inst = random_matrix_instance(np.random.default_rng(0), 3, 2)
    base = json.loads(json.dumps(instance_to_matrix_dict(inst)))
    n_errors, n_ok = check_only_edvrp_errors(base, lambda d: instance_from_dict(d, "m.json"))
    assert n_errors > 500 and n_ok > 0  # most junk is refused; e.g. a changed name is fine


def test_solution_loader_fuzz():
    inst = random_matrix_instance(np.random.default_rng(0), 3, 2)
    base = {"format": "edvrp-solution/1", "routes": [[[1, 0], [2, 1]], [[3, 0]]], "seed": 1,
            "values": {"distance": 1.0}}

    def load(d):
        evaluate(inst, solution_from_dict(d, "s.json"))

    n_errors, n_ok = check_only_edvrp_errors(base, load)
    assert n_errors > 50 and n_ok > 0


def test_farm_loader_fuzz():
    from instances.farmio import instance_from_farm_dict, instance_to_farm_dict
    from instances.generator import generate_instance

    base = json.loads(json.dumps(instance_to_farm_dict(generate_instance(lines=3, machines=2, seed=0))))
    n_errors, n_ok = check_only_edvrp_errors(base, lambda d: instance_from_farm_dict(d, "f.json"), FARM_JUNK)
    assert n_errors > 300 and n_ok > 0


def test_geojson_reader_fuzz():
    from instances.readers.geojson import parse_geojson
    from tests.helpers import Drawer, collection, rectangle

    draw = Drawer(metric=True)
    base = collection(draw.field(rectangle(0, 0, 200, 100), name="strip", swath_angle_deg=0.0),
                      draw.depot((0, 0)), draw.road([(0, 0), (-50, -50)]))
    base = json.loads(json.dumps(base))

    def load(d):
        parse_geojson(d, 12.0, metric=True, where="g.geojson")

    n_errors, n_ok = check_only_edvrp_errors(base, load, FARM_JUNK)
    assert n_errors > 100 and n_ok > 0


@pytest.mark.parametrize("text", ["", "{", "[]", "null", "3", '"edvrp-matrix/1"', '{"format": 3}'])
def test_top_level_junk(tmp_path, text):
    p = tmp_path / "j.json"
    p.write_text(text)
    with pytest.raises(EdvrpError, match="j.json"):
        load_instance(p)
