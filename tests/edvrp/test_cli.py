"""The command line: happy paths and every kind of bad input (exit 2, one stderr line,
nothing written)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from edvrp.cli import main
from instances.evaluate import evaluate
from instances.io import load_instance, load_solution, read_json, save_matrix, save_solution
from instances.random_matrix import random_matrix_instance
from instances.solution import Solution
from models.brute import solve_brute
from tests.models.test_brute import naive_optimum


@pytest.fixture
def matrix_file(tmp_path):
    inst = random_matrix_instance(np.random.default_rng(2), 5, 2, break_triangle=True, name="m5")
    path = tmp_path / "m5.json"
    save_matrix(inst, path)
    return path


def run(capsys, *argv):
    """Exit code of the CLI (usage errors and --help leave argparse's SystemExit)."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def assert_bad(capsys, argv, pattern, tmp_path=None, written=None):
    code, out, err = run(capsys, *argv)
    assert code == 2, (argv, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert pattern in lines[0], lines[0]
    if written is not None:
        assert not written.exists()
        assert not written.with_name(written.name + ".tmp").exists()


# -- happy paths ----------------------------------------------------------------
@pytest.mark.parametrize("sub", ["generate", "export", "evaluate", "solve", "render", None])
def test_every_subcommand_has_help(capsys, sub):
    argv = [sub, "--help"] if sub else ["--help"]
    code, out, _ = run(capsys, *argv)
    assert code == 0
    assert out.startswith("usage: edvrp")
    if sub == "solve":
        assert "brute" in out and "L <= 8" in out


def test_solve_brute_on_matrix_file_is_optimal(capsys, tmp_path, matrix_file):
    out_path = tmp_path / "sol.json"
    code, out, err = run(capsys, "solve", matrix_file, "--method", "brute", "--objective", "t",
                         "-o", out_path)
    assert code == 0, err
    inst = load_instance(matrix_file)
    sol = load_solution(out_path)
    want, _ = naive_optimum(inst, "time")
    assert sol.values["time"] == pytest.approx(want, rel=1e-9)
    assert evaluate(inst, sol).values == pytest.approx(sol.values, rel=1e-12)
    assert sol.objective == "time" and sol.method == "brute" and sol.instance == "m5"
    assert sol.extra["status"] == "optimal"
    assert f"time {want:.3f} s" in out


def test_solve_json_output(capsys, matrix_file):
    code, out, _ = run(capsys, "solve", matrix_file, "--method", "brute", "--objective", "c", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["format"] == "edvrp-solution/1" and data["objective"] == "fuel"
    inst = load_instance(matrix_file)
    assert data["values"]["fuel"] == pytest.approx(solve_brute(inst, "fuel").values["fuel"], rel=1e-12)


def test_evaluate_text_and_json(capsys, tmp_path, matrix_file):
    inst = load_instance(matrix_file)
    sol = Solution([[(1, 0), (2, 1), (5, 0)], [(3, 1), (4, 0)]])
    save_solution(sol, tmp_path / "s.json")
    ev = evaluate(inst, sol)
    code, out, _ = run(capsys, "evaluate", matrix_file, tmp_path / "s.json", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["distance"] == pytest.approx(ev.values["distance"], rel=1e-12)
    assert data["time"] == pytest.approx(ev.values["time"], rel=1e-12)
    assert [m["fuel_l"] for m in data["machines"]] == pytest.approx(ev.fuel.tolist(), rel=1e-12)
    code, out, _ = run(capsys, "evaluate", matrix_file, tmp_path / "s.json")
    assert code == 0 and f"distance {ev.values['distance']:.3f} m" in out


def test_export_round_trip(capsys, tmp_path, matrix_file):
    out_path = tmp_path / "again.json"
    code, _, _ = run(capsys, "export", matrix_file, "-o", out_path)
    assert code == 0
    a, b = load_instance(matrix_file), load_instance(out_path)
    assert np.array_equal(a.distance, b.distance) and a.machines == b.machines


def test_generate_tiny_farm_then_solve_brute_is_optimal(capsys, tmp_path):
    pytest.importorskip("instances.generator")
    farm = tmp_path / "farm.json"
    code, _, err = run(capsys, "generate", "--lines", 6, "--machines", 2, "--seed", 4, "-o", farm)
    assert code == 0, err
    matrix = tmp_path / "farm-m.json"
    assert run(capsys, "export", farm, "-o", matrix)[0] == 0
    inst = load_instance(farm)
    assert inst.n_lines == 6
    for obj in ("distance", "time"):
        want, _ = naive_optimum(inst, obj)
        for path in (farm, matrix):
            sol_path = tmp_path / f"{path.stem}-{obj}.json"
            code, _, err = run(capsys, "solve", path, "--method", "brute", "--objective", obj,
                               "-o", sol_path)
            assert code == 0, err
            assert load_solution(sol_path).values[obj] == pytest.approx(want, rel=1e-9)


# -- bad input --------------------------------------------------------------------
def matrix_dict(path):
    return read_json(path)


def write(tmp_path, name, data):
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    return p


def mutated(matrix_file, tmp_path, fn, name="bad.json"):
    d = matrix_dict(matrix_file)
    fn(d)
    return write(tmp_path, name, d)


def _set(path, value):
    def fn(d):
        t = d
        for k in path[:-1]:
            t = t[k]
        if value is KeyError:
            del t[path[-1]]
        else:
            t[path[-1]] = value
    return fn


BAD_INSTANCES = [
    ("missing machine parameter", _set(("machines", 0, "idle_fuel"), KeyError), "missing parameter idle_fuel"),
    ("zero machine parameter", _set(("machines", 1, "work_speed"), 0), "work_speed = 0 must be a positive number"),
    ("negative machine parameter", _set(("machines", 0, "idle_speed"), -3.5), "idle_speed = -3.5 must be a positive"),
    ("non-number machine parameter", _set(("machines", 0, "work_fuel"), "lots"), "work_fuel = 'lots'"),
    ("no machines", _set(("machines",), []), "'machines' must be a non-empty list"),
    ("wrong format tag", _set(("format",), "edvrp-matrix/9"), "format 'edvrp-matrix/9' is not one of"),
    ("no format tag", _set(("format",), KeyError), "missing field 'format'"),
    ("negative distance", _set(("distance", 1, 2, 0, 1), -4.0), "distance[1][2][0][1]: negative distance -4.0"),
    ("no path (null)", _set(("distance", 3, 0, 1, 0), None), "distance[3][0][1][0]: no passable path"),
    ("ragged distance", _set(("distance", 2), [[1, 2]]), "distance: must be nested lists"),
    ("wrong shape", _set(("distance",), [[[[0, 0], [0, 0]]]]), "distance: shape (1, 1, 2, 2) should be (6, 6, 2, 2)"),
    ("non-positive line length", _set(("line_length", 2), 0), "line 2 has non-positive length"),
    ("bad line_field", _set(("line_field",), "x"), "line_field: must be a list of integers"),
]


@pytest.mark.parametrize("what,fn,pattern", BAD_INSTANCES, ids=[c[0] for c in BAD_INSTANCES])
def test_bad_instance_files(capsys, tmp_path, matrix_file, what, fn, pattern):
    bad = mutated(matrix_file, tmp_path, fn)
    sol = tmp_path / "s.json"
    save_solution(Solution([[(1, 0), (2, 0), (3, 0), (4, 0), (5, 0)]]), sol)
    out = tmp_path / "out.json"
    assert_bad(capsys, ["solve", bad, "--method", "brute", "--objective", "s", "-o", out], pattern, written=out)
    assert_bad(capsys, ["export", bad, "-o", out], pattern, written=out)
    assert_bad(capsys, ["evaluate", bad, sol], pattern)


def test_disconnected_matrix_message_names_the_entrance(capsys, tmp_path, matrix_file):
    def cut_off_line_4(d):  # entrance 1 of line 4 has no path anywhere
        for j in range(6):
            for a in (0, 1):
                if j != 4:
                    d["distance"][4][j][1][a] = None
                    d["distance"][j][4][a][1] = None
    bad = mutated(matrix_file, tmp_path, cut_off_line_4)
    assert_bad(capsys, ["export", bad, "-o", tmp_path / "o.json"], "distance[0][4][0][1]: no passable path",
               written=tmp_path / "o.json")


def test_unreadable_and_malformed_files(capsys, tmp_path, matrix_file):
    out = tmp_path / "out.json"
    assert_bad(capsys, ["export", tmp_path / "nope.json", "-o", out], "nope.json: cannot read file", written=out)
    assert_bad(capsys, ["export", tmp_path, "-o", out], "cannot read file", written=out)
    garbled = write(tmp_path, "g.json", '{"format": "edvrp-matrix/1", "distance": [1, 2,')
    assert_bad(capsys, ["export", garbled, "-o", out], "g.json: malformed JSON", written=out)
    binary = tmp_path / "b.json"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    assert_bad(capsys, ["export", binary, "-o", out], "b.json: not a UTF-8 text file", written=out)
    top_list = write(tmp_path, "l.json", "[1, 2]")
    assert_bad(capsys, ["export", top_list, "-o", out], "expected a JSON object", written=out)
    sol_as_inst = write(tmp_path, "si.json", {"format": "edvrp-solution/1", "routes": []})
    assert_bad(capsys, ["export", sol_as_inst, "-o", out], "format 'edvrp-solution/1' is not one of",
               written=out)
    assert_bad(capsys, ["evaluate", matrix_file, matrix_file], "is not 'edvrp-solution/1'")
    assert_bad(capsys, ["evaluate", matrix_file, tmp_path / "gone.json"], "gone.json: cannot read file")


BAD_PLANS = [
    ([[(1, 0), (2, 0), (9, 1)], [(3, 0), (4, 0), (5, 0)]], "machine 1, step 3: line 9 does not exist"),
    ([[(1, 0), (2, 0), (3, 1)], [(3, 0), (4, 0), (5, 0)]], "line 3 is served twice (machine 1 and machine 2)"),
    ([[(1, 0), (2, 0)], [(3, 0), (5, 0)]], "line 4 is never served"),
    ([[(1, 0), (2, 2), (3, 0)], [(4, 0), (5, 0)]], "machine 1, step 2: entrance 2 of line 2 is not 0 or 1"),
    ([[(1, 0)], [(2, 0)], [(3, 0), (4, 0), (5, 0)]], "machine 3 does not exist"),
]


@pytest.mark.parametrize("routes,pattern", BAD_PLANS, ids=["unknown line", "twice", "never", "entrance",
                                                            "too many routes"])
def test_bad_plans(capsys, tmp_path, matrix_file, routes, pattern):
    sol = tmp_path / "s.json"
    save_solution(Solution(routes), sol)
    assert_bad(capsys, ["evaluate", matrix_file, sol], pattern)
    assert_bad(capsys, ["evaluate", matrix_file, sol], "s.json: ")
    out = tmp_path / "out.json"
    assert_bad(capsys, ["solve", matrix_file, "--method", "brute", "--objective", "s",
                        "--warm-start", sol, "-o", out], pattern, written=out)


def test_bad_plan_json_shapes(capsys, tmp_path, matrix_file):
    for routes, pattern in [([[[1, 0, 1]]], "a step is [line, entrance]"), ([5], "'routes' must be a list"),
                            ([[["1", 0]]], "line = '1' is not an integer"), ([[[1, 0.5]]], "entrance = 0.5")]:
        sol = write(tmp_path, "s.json", {"format": "edvrp-solution/1", "routes": routes})
        assert_bad(capsys, ["evaluate", matrix_file, sol], pattern)


def test_usage_errors_exit_2(capsys, tmp_path, matrix_file):
    out = tmp_path / "out.json"
    for argv, pattern in [
        ([], "required: command"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
        (["solve", matrix_file, "--objective", "s"], "required: --method"),
        (["solve", matrix_file, "--method", "brute", "--objective", "s", "--threads", "0", "-o", out],
         "--threads"),
        (["generate", "--fields", "5", "-o", out], "--fields"),
        (["export", matrix_file], "required: -o/--output"),
    ]:
        assert_bad(capsys, argv, pattern, written=out)
    assert_bad(capsys, ["solve", matrix_file, "--method", "brute", "--objective", "speed", "-o", out],
               "objective: 'speed' is not one of", written=out)
    assert_bad(capsys, ["solve", matrix_file, "--method", "magic", "--objective", "s", "-o", out],
               "--method: 'magic' is not one of", written=out)


def test_brute_refuses_large_input_via_cli(capsys, tmp_path):
    big = tmp_path / "big.json"
    save_matrix(random_matrix_instance(np.random.default_rng(0), 9, 2), big)
    out = tmp_path / "out.json"
    assert_bad(capsys, ["solve", big, "--method", "brute", "--objective", "s", "-o", out],
               "L = 9 lines exceeds the limit L <= 8", written=out)
    many = tmp_path / "many.json"
    save_matrix(random_matrix_instance(np.random.default_rng(0), 3, 5), many)
    assert_bad(capsys, ["solve", many, "--method", "brute", "--objective", "s", "-o", out],
               "M = 5 machines exceeds the limit M <= 4", written=out)


def test_render_refuses_matrix_instance(capsys, tmp_path, matrix_file):
    out = tmp_path / "fig.png"
    assert_bad(capsys, ["render", matrix_file, "-o", out], "render needs a farm", written=out)


def test_unwritable_output(capsys, tmp_path, matrix_file):
    out = tmp_path / "no" / "such" / "dir.json"
    assert_bad(capsys, ["export", matrix_file, "-o", out], "cannot write file", written=out)


def test_bad_farm_files(capsys, tmp_path):
    """The same bad inputs in an edvrp-instance/1 farm: a field no road reaches (disconnected
    graph), bad machine parameters, a wrong tag."""
    pytest.importorskip("instances.farmio")
    farm = tmp_path / "farm.json"
    assert run(capsys, "generate", "--lines", 3, "--machines", 2, "--seed", 0, "-o", farm)[0] == 0
    base = read_json(farm)
    out = tmp_path / "out.json"

    def bad(fn):
        d = json.loads(json.dumps(base))
        fn(d)
        return write(tmp_path, "bad-farm.json", d)

    far_field = {"outline": [[5000, 0], [5200, 0], [5200, 120], [5000, 120]], "holes": []}
    cases = [
        (lambda d: d["fields"].append(far_field), "has no passable path to the depot"),
        (lambda d: d["machines"][1].__setitem__("idle_speed", 0), "idle_speed = 0 must be a positive number"),
        (lambda d: d["machines"][0].pop("work_fuel"), "missing parameter work_fuel"),
        (lambda d: d.__setitem__("format", "edvrp-instance/2"), "format 'edvrp-instance/2' is not one of"),
    ]
    for fn, pattern in cases:
        path = bad(fn)
        assert_bad(capsys, ["export", path, "-o", out], pattern, written=out)
        assert_bad(capsys, ["solve", path, "--method", "brute", "--objective", "t", "-o", out], pattern,
                   written=out)
        assert_bad(capsys, ["render", path, "-o", tmp_path / "f.png"], pattern, written=tmp_path / "f.png")
