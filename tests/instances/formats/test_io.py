"""instances.formats.io: JSON round trips of edvrp-matrix/1 and edvrp-solution/1 (plans and results), and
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
from instances.formats.io import (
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
from instances.generate.random_matrix import random_matrix_instance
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
    from instances.formats.farmio import instance_from_farm_dict, instance_to_farm_dict
    from instances.generate.generator import generate_instance

    base = json.loads(json.dumps(instance_to_farm_dict(generate_instance(lines=3, machines=2, seed=0))))
    n_errors, n_ok = check_only_edvrp_errors(base, lambda d: instance_from_farm_dict(d, "f.json"), FARM_JUNK)
    assert n_errors > 300 and n_ok > 0


def test_geojson_reader_fuzz():
    from instances.formats.geojson_in import parse_geojson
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


# -- inputs within bounds: regular files only, a size cap, a matrix read by rows ------------------------
def _slow_load(path):
    """The reference: the whole file parsed into nested lists (the loader before the row reader)."""
    from instances.formats.io import read_text
    from instances.formats.numbers import loads

    return instance_from_dict(loads(read_text(path, kind="instance"), str(path)), str(path))


def _outcome(load, path):
    try:
        inst = load(path)
    except EdvrpError as exc:
        return str(exc)
    return inst.distance.tobytes(), inst.line_length.tobytes(), inst.machines, inst.n_yards


@pytest.mark.parametrize("indent", [None, 1])
@pytest.mark.parametrize("yards", [0, 2])
def test_row_reader_gives_the_full_parse_array(tmp_path, indent, yards):
    from instances.formats.io import read_instance_json
    from instances.formats.numbers import ParsedArray

    inst = random_matrix_instance(np.random.default_rng(5), 9, 3, yards=yards, name="r9")
    path = tmp_path / "m.json"
    path.write_text(json.dumps(instance_to_matrix_dict(inst), indent=indent))
    raw = read_instance_json(path)
    assert isinstance(raw["distance"], ParsedArray)  # the row reader took it
    assert raw["distance"].array.shape == (10 + yards, 10 + yards, 2, 2)
    back = load_instance(path)
    assert back.distance.tobytes() == inst.distance.tobytes()  # bit for bit
    assert _outcome(load_instance, path) == _outcome(_slow_load, path)


ENTRY_JUNK = ["NaN", "Infinity", "-Infinity", "1" + "0" * 400, "9" * 5000, "1e400", "true", '"2.5"', "null",
              "-1", "1e8", "[1]", "{}", "01", "1.", "+1", "", "1 2", '"a]]]"', '"]],[[["', "[[[1]]]", "1]]],[[[2",
              '"\u00e9"', "\udcff"]


@pytest.mark.parametrize("junk", ENTRY_JUNK)
@pytest.mark.parametrize("where", [(0, 0, 0, 0), (3, 1, 0, 1), (4, 4, 1, 1)])
def test_row_reader_reports_as_the_full_parse(tmp_path, junk, where):
    """One entry of ``distance`` replaced by junk: the same outcome (message) as the full parse."""
    inst = random_matrix_instance(np.random.default_rng(6), 4, 2, name="r4")
    d = instance_to_matrix_dict(inst)
    i, j, a, b = where
    d["distance"][i][j][a][b] = "@@"
    path = tmp_path / "bad.json"
    text = json.dumps(d, indent=1).replace('"@@"', junk)
    path.write_bytes(text.encode("utf-8", "surrogateescape"))  # \udcff: the byte 0xff, not UTF-8
    got = _outcome(load_instance, path)
    assert got == _outcome(_slow_load, path)
    if junk in ("NaN", "true"):
        assert got == f"{path}: distance[{i}][{j}][{a}][{b}] = {junk} is not a number"


@pytest.mark.parametrize("edit", [
    lambda d: d.update(distance=d["distance"][:-1]),                      # one row short
    lambda d: d["distance"][2].pop(),                                     # a ragged row
    lambda d: d.update(distance=[]),                                      # empty
    lambda d: d.update(name="distance", note={"distance": [[[[1]]]]}),    # the key elsewhere too
    lambda d: d.update(distance=d["distance"], format="edvrp-matrix/9"),  # a bad tag
    lambda d: d.update(line_length=[0, -1, 2, 3, 4]),                     # a bad field before distance
])
def test_row_reader_shapes_and_order_as_the_full_parse(tmp_path, edit):
    inst = random_matrix_instance(np.random.default_rng(6), 4, 2, name="r4")
    d = instance_to_matrix_dict(inst)
    d["distance"][1][2][0][1] = "@@"  # and a bad number: whichever the full parse names first
    edit(d)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d).replace('"@@"', "NaN"))
    assert _outcome(load_instance, path) == _outcome(_slow_load, path)


def test_a_duplicate_distance_key_keeps_the_last(tmp_path):
    inst = random_matrix_instance(np.random.default_rng(6), 4, 2, name="r4")
    text = json.dumps(instance_to_matrix_dict(inst))
    path = tmp_path / "dup.json"
    path.write_text(text[:-1] + ', "distance": ' + json.dumps(np.zeros((2, 2, 2, 2)).tolist()) + "}")
    assert _outcome(load_instance, path) == _outcome(_slow_load, path)
    assert "shape (2, 2, 2, 2)" in _outcome(load_instance, path)


def test_declared_sizes_are_checked_before_allocation(tmp_path):
    from instances.formats.numbers import MAX_MACHINES, MAX_MATRIX_NODES

    inst = random_matrix_instance(np.random.default_rng(6), 2, 1, name="r2")
    d = instance_to_matrix_dict(inst)
    big = dict(d, distance=[[[[0, 0], [0, 0]]] * (MAX_MATRIX_NODES + 1)])
    (tmp_path / "wide.json").write_text(json.dumps(big))
    with pytest.raises(EdvrpError, match=rf"wide.json: distance\[0\]: {MAX_MATRIX_NODES + 1} entries .* "
                                         rf"more than {MAX_MATRIX_NODES}"):
        load_instance(tmp_path / "wide.json")
    many = dict(d, machines=[dict(d["machines"][0], name=f"M{k}") for k in range(MAX_MACHINES + 1)])
    (tmp_path / "fleet.json").write_text(json.dumps(many))
    with pytest.raises(EdvrpError, match=rf"fleet.json: machines: {MAX_MACHINES + 1} machines, more than"):
        load_instance(tmp_path / "fleet.json")
    long = dict(d, line_length=[0.0] + [1.0] * MAX_MATRIX_NODES)
    (tmp_path / "long.json").write_text(json.dumps(long))
    with pytest.raises(EdvrpError, match=r"long.json: line_length: 5002 entries"):
        load_instance(tmp_path / "long.json")


def test_special_files_are_refused_at_once(tmp_path):
    import os
    import signal
    import socket

    from instances.formats.io import read_bytes

    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    old = signal.signal(signal.SIGALRM, lambda *a: pytest.fail("reading a FIFO hangs"))
    signal.alarm(20)
    try:
        with pytest.raises(EdvrpError, match=r"fifo.json: cannot read file \(a FIFO \(named pipe\), not a regular"):
            load_instance(fifo)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    with pytest.raises(EdvrpError, match=r"cannot read file \(a character device, not a regular file\)"):
        read_bytes("/dev/zero")
    with pytest.raises(EdvrpError, match=r"d: cannot read file \(a directory, not a regular file\)"):
        read_bytes(tmp_path / "d" if (tmp_path / "d").mkdir() is None else None)
    sock = socket.socket(socket.AF_UNIX)
    try:
        sock.bind(str(tmp_path / "s.json"))
        with pytest.raises(EdvrpError, match=r"s.json: cannot read file \(a socket, not a regular file\)"):
            load_solution(tmp_path / "s.json")
    finally:
        sock.close()
    (tmp_path / "link.json").symlink_to("/dev/zero")
    with pytest.raises(EdvrpError, match=r"link.json: cannot read file \(a character device"):
        load_instance(tmp_path / "link.json")


def test_a_symlink_to_an_input_is_followed(tmp_path):
    inst = random_matrix_instance(np.random.default_rng(6), 3, 1, name="r3")
    save_matrix(inst, tmp_path / "m.json")
    (tmp_path / "link.json").symlink_to(tmp_path / "m.json")
    assert load_instance(tmp_path / "link.json").distance.tobytes() == inst.distance.tobytes()


def test_size_cap_is_checked_before_reading_and_overridable(tmp_path, monkeypatch):
    from instances.formats import io

    inst = random_matrix_instance(np.random.default_rng(6), 30, 1, name="r30")
    save_matrix(inst, tmp_path / "m.json")
    size = (tmp_path / "m.json").stat().st_size
    monkeypatch.setenv("EDVRP_MAX_INPUT_MB", str(size / 2e6))
    with pytest.raises(EdvrpError, match=rf"m.json: cannot read file \({size / 1e6:.3g} MB, more than the "
                                         r".* MB limit for instance files; set EDVRP_MAX_INPUT_MB"):
        load_instance(tmp_path / "m.json")
    monkeypatch.setenv("EDVRP_MAX_INPUT_MB", str(size / 1e6))  # exactly at the cap: read
    assert load_instance(tmp_path / "m.json").n_lines == 30
    monkeypatch.setenv("EDVRP_MAX_INPUT_MB", "lots")
    with pytest.raises(EdvrpError, match=r"EDVRP_MAX_INPUT_MB = 'lots' is not a positive number of MB"):
        load_instance(tmp_path / "m.json")
    monkeypatch.delenv("EDVRP_MAX_INPUT_MB")
    monkeypatch.setitem(io.MAX_INPUT_MB, "solution", 1e-6)  # the module constant, per kind
    save_solution(Solution([[(1, 0)]]), tmp_path / "s.json")
    with pytest.raises(EdvrpError, match=r"s.json: cannot read file .* limit for solution files"):
        load_solution(tmp_path / "s.json")
    assert load_instance(tmp_path / "m.json").n_lines == 30


def test_a_file_that_grows_is_not_read_past_the_cap(tmp_path, monkeypatch):
    """A file whose size ``stat`` reports 0 (as /proc files do) is still read at most cap + 1 bytes."""
    import os

    from instances.formats import io

    p = tmp_path / "big.json"
    p.write_bytes(b" " * 5000)
    real = os.fstat

    def zero_size(fd):
        st = real(fd)
        return os.stat_result((st.st_mode, st.st_ino, st.st_dev, st.st_nlink, st.st_uid, st.st_gid, 0,
                               st.st_atime, st.st_mtime, st.st_ctime))

    monkeypatch.setattr(io.os, "stat", lambda p: zero_size(os.open(p, os.O_RDONLY)))
    monkeypatch.setattr(io.os, "fstat", zero_size)
    monkeypatch.setenv("EDVRP_MAX_INPUT_MB", "0.001")  # 1000 bytes
    with pytest.raises(EdvrpError, match=r"big.json: cannot read file \(more than the 0.001 MB limit"):
        io.read_bytes(p)
    monkeypatch.setenv("EDVRP_MAX_INPUT_MB", "0.01")
    assert len(io.read_bytes(p)) == 5000
