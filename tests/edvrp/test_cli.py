"""edvrp.cli: every subcommand's happy path and every kind of bad input (exit 2, one stderr line,
nothing written); solve with each kind of method, certify, GeoJSON import and export, CARPLIB import.

The CLI runs in this process through the ``cli`` and ``cli_fails`` fixtures (tests/conftest.py),
except one subprocess run of the console module.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import LineString

from edvrp.methods import method_names
from heuristics.simple import simple_plan
from instances.evaluate import evaluate
from instances.formats.carp import read_carp
from instances.formats.io import load_instance, load_solution, read_json, save_instance, save_matrix, save_solution
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.geometry.crs import FarmCRS
from instances.plans.construct import best_split, nearest_tour
from instances.solution import Solution
from instances.validate import validate
from models.brute import solve_brute
from tests.helpers import CARP, EXAMPLE_NAMES, EXAMPLES, Drawer, collection, naive_optimum, random_plan, rectangle


@pytest.fixture
def matrix_file(tmp_path):
    inst = random_matrix_instance(np.random.default_rng(2), 5, 2, break_triangle=True, name="m5")
    path = tmp_path / "m5.json"
    save_matrix(inst, path)
    return path


# -- happy paths ----------------------------------------------------------------
@pytest.mark.parametrize("sub", ["generate", "export", "evaluate", "solve", "render", "replan", "view", None])
def test_every_subcommand_has_help(cli, sub):
    argv = [sub, "--help"] if sub else ["--help"]
    code, out, _ = cli(*argv)
    assert code == 0
    assert out.startswith("usage: edvrp")
    if sub == "solve":
        assert "brute" in out and "L <= 8" in out


def test_solve_brute_on_matrix_file_is_optimal(cli, tmp_path, matrix_file):
    out_path = tmp_path / "sol.json"
    code, out, err = cli("solve", matrix_file, "--method", "brute", "--objective", "t",
                         "-o", out_path)
    assert code == 0, err
    inst = load_instance(matrix_file)
    sol = load_solution(out_path)
    want, _ = naive_optimum(inst, "time")
    assert sol.values["time"] == pytest.approx(want, rel=1e-9)
    assert evaluate(inst, sol).values == pytest.approx(sol.values, rel=1e-12)
    assert sol.objective == "time" and sol.method == "brute" and sol.instance == "m5"
    raw = read_json(out_path)  # the file is the result: the plan plus the solve's keys
    assert raw["status"] == "optimal" and raw["bound"] == pytest.approx(want, rel=1e-9) and raw["gap"] == 0.0
    assert raw["stats"]["dp_value"] == pytest.approx(want, rel=1e-9)
    assert f"time {want:.3f} s" in out and "status: optimal" in out


def test_solve_json_output(cli, matrix_file):
    code, out, _ = cli("solve", matrix_file, "--method", "brute", "--objective", "c", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["format"] == "edvrp-solution/1" and data["objective"] == "fuel"
    inst = load_instance(matrix_file)
    assert data["values"]["fuel"] == pytest.approx(solve_brute(inst, "fuel").values["fuel"], rel=1e-12)
    # Result.to_dict: the plan keys plus status, value, bound, gap, warm_start_accepted, stats
    assert {"instance", "routes", "values", "method", "seed", "runtime_s", "status", "value", "bound", "gap",
            "warm_start_accepted", "stats"} <= set(data)
    assert data["status"] == "optimal" and data["value"] == data["values"]["fuel"] == data["bound"]
    assert data["warm_start_accepted"] is None and data["method"] == "brute"


def test_evaluate_text_and_json(cli, tmp_path, matrix_file):
    inst = load_instance(matrix_file)
    sol = Solution([[(1, 0), (2, 1), (5, 0)], [(3, 1), (4, 0)]])
    save_solution(sol, tmp_path / "s.json")
    ev = evaluate(inst, sol)
    code, out, _ = cli("evaluate", matrix_file, tmp_path / "s.json", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["distance"] == pytest.approx(ev.values["distance"], rel=1e-12)
    assert data["time"] == pytest.approx(ev.values["time"], rel=1e-12)
    assert [m["fuel_l"] for m in data["machines"]] == pytest.approx(ev.fuel.tolist(), rel=1e-12)
    code, out, _ = cli("evaluate", matrix_file, tmp_path / "s.json")
    assert code == 0 and f"distance {ev.values['distance']:.3f} m" in out


def test_export_round_trip(cli, tmp_path, matrix_file):
    out_path = tmp_path / "again.json"
    code, _, _ = cli("export", matrix_file, "-o", out_path)
    assert code == 0
    a, b = load_instance(matrix_file), load_instance(out_path)
    assert np.array_equal(a.distance, b.distance) and a.machines == b.machines


def test_generate_tiny_farm_then_solve_brute_is_optimal(cli, tmp_path):
    pytest.importorskip("instances.generate.generator")
    farm = tmp_path / "farm.json"
    code, _, err = cli("generate", "--lines", 6, "--machines", 2, "--seed", 4, "-o", farm)
    assert code == 0, err
    matrix = tmp_path / "farm-m.json"
    assert cli("export", farm, "-o", matrix)[0] == 0
    inst = load_instance(farm)
    assert inst.n_lines == 6
    for obj in ("distance", "time"):
        want, _ = naive_optimum(inst, obj)
        for path in (farm, matrix):
            sol_path = tmp_path / f"{path.stem}-{obj}.json"
            code, _, err = cli("solve", path, "--method", "brute", "--objective", obj,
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
def test_bad_instance_files(cli_fails, tmp_path, matrix_file, what, fn, pattern):
    bad = mutated(matrix_file, tmp_path, fn)
    sol = tmp_path / "s.json"
    save_solution(Solution([[(1, 0), (2, 0), (3, 0), (4, 0), (5, 0)]]), sol)
    out = tmp_path / "out.json"
    cli_fails(["solve", bad, "--method", "brute", "--objective", "s", "-o", out], pattern, written=out)
    cli_fails(["export", bad, "-o", out], pattern, written=out)
    cli_fails(["evaluate", bad, sol], pattern)


def test_disconnected_matrix_message_names_the_entrance(cli_fails, tmp_path, matrix_file):
    def cut_off_line_4(d):  # entrance 1 of line 4 has no path anywhere
        for j in range(6):
            for a in (0, 1):
                if j != 4:
                    d["distance"][4][j][1][a] = None
                    d["distance"][j][4][a][1] = None
    bad = mutated(matrix_file, tmp_path, cut_off_line_4)
    cli_fails(["export", bad, "-o", tmp_path / "o.json"], "distance[0][4][0][1]: no passable path",
               written=tmp_path / "o.json")


def test_unreadable_and_malformed_files(cli_fails, tmp_path, matrix_file):
    out = tmp_path / "out.json"
    cli_fails(["export", tmp_path / "nope.json", "-o", out], "nope.json: cannot read file", written=out)
    cli_fails(["export", tmp_path, "-o", out], "cannot read file", written=out)
    garbled = write(tmp_path, "g.json", '{"format": "edvrp-matrix/1", "distance": [1, 2,')
    cli_fails(["export", garbled, "-o", out], "g.json: malformed JSON", written=out)
    binary = tmp_path / "b.json"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    cli_fails(["export", binary, "-o", out], "b.json: not a UTF-8 text file", written=out)
    top_list = write(tmp_path, "l.json", "[1, 2]")
    cli_fails(["export", top_list, "-o", out], "expected a JSON object", written=out)
    sol_as_inst = write(tmp_path, "si.json", {"format": "edvrp-solution/1", "routes": []})
    cli_fails(["export", sol_as_inst, "-o", out], "format 'edvrp-solution/1' is not one of",
               written=out)
    cli_fails(["evaluate", matrix_file, matrix_file], "is not 'edvrp-solution/1'")
    cli_fails(["evaluate", matrix_file, tmp_path / "gone.json"], "gone.json: cannot read file")


BAD_PLANS = [
    ([[(1, 0), (2, 0), (9, 1)], [(3, 0), (4, 0), (5, 0)]], "machine 1, step 3: line 9 does not exist"),
    ([[(1, 0), (2, 0), (3, 1)], [(3, 0), (4, 0), (5, 0)]], "line 3 is served twice (machine 1 and machine 2)"),
    ([[(1, 0), (2, 0)], [(3, 0), (5, 0)]], "line 4 is never served"),
    ([[(1, 0), (2, 2), (3, 0)], [(4, 0), (5, 0)]], "machine 1, step 2: entrance 2 of line 2 is not 0 or 1"),
    ([[(1, 0)], [(2, 0)], [(3, 0), (4, 0), (5, 0)]], "machine 3 does not exist"),
]


@pytest.mark.parametrize("routes,pattern", BAD_PLANS, ids=["unknown line", "twice", "never", "entrance",
                                                            "too many routes"])
def test_bad_plans(cli_fails, tmp_path, matrix_file, routes, pattern):
    sol = tmp_path / "s.json"
    save_solution(Solution(routes), sol)
    cli_fails(["evaluate", matrix_file, sol], pattern)
    cli_fails(["evaluate", matrix_file, sol], "s.json: ")
    out = tmp_path / "out.json"
    # a method that takes a warm start validates it (brute and rand refuse any warm start)
    cli_fails(["solve", matrix_file, "--method", "oga", "--objective", "s",
               "--warm-start", sol, "-o", out], pattern, written=out)


def test_bad_plan_json_shapes(cli_fails, tmp_path, matrix_file):
    for routes, pattern in [([[[1, 0, 1]]], "a step is [line, entrance]"), ([5], "'routes' must be a list"),
                            ([[["1", 0]]], "line = '1' is not an integer"), ([[[1, 0.5]]], "entrance = 0.5")]:
        sol = write(tmp_path, "s.json", {"format": "edvrp-solution/1", "routes": routes})
        cli_fails(["evaluate", matrix_file, sol], pattern)


def test_usage_errors_exit_2(cli_fails, tmp_path, matrix_file):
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
        cli_fails(argv, pattern, written=out)
    cli_fails(["solve", matrix_file, "--method", "brute", "--objective", "speed", "-o", out],
               "objective: 'speed' is not one of", written=out)
    cli_fails(["solve", matrix_file, "--method", "magic", "--objective", "s", "-o", out],
              "method: 'magic' is not one of", written=out)


def test_brute_refuses_large_input_via_cli(cli, cli_fails, tmp_path):
    big = tmp_path / "big.json"
    save_matrix(random_matrix_instance(np.random.default_rng(0), 9, 2), big)
    out = tmp_path / "out.json"
    cli_fails(["solve", big, "--method", "brute", "--objective", "s", "-o", out],
               "L = 9 lines exceeds the limit L <= 8", written=out)
    many = tmp_path / "many.json"
    save_matrix(random_matrix_instance(np.random.default_rng(0), 3, 5), many)
    cli_fails(["solve", many, "--method", "brute", "--objective", "s", "-o", out],
               "M = 5 machines exceeds the limit M <= 4", written=out)


def test_render_refuses_matrix_instance(cli_fails, tmp_path, matrix_file):
    out = tmp_path / "fig.png"
    cli_fails(["render", matrix_file, "-o", out], "render needs a farm", written=out)


def test_unwritable_output(cli_fails, tmp_path, matrix_file):
    out = tmp_path / "no" / "such" / "dir.json"
    # checked before any work (instances.formats.outputs)
    cli_fails(["export", matrix_file, "-o", out], "no/such does not exist", written=out)


def test_bad_farm_files(cli, cli_fails, tmp_path):
    """The same bad inputs in an edvrp-instance/1 farm: a field no road reaches (disconnected
    graph), bad machine parameters, a wrong tag."""
    pytest.importorskip("instances.formats.farmio")
    farm = tmp_path / "farm.json"
    assert cli("generate", "--lines", 3, "--machines", 2, "--seed", 0, "-o", farm)[0] == 0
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
        cli_fails(["export", path, "-o", out], pattern, written=out)
        cli_fails(["solve", path, "--method", "brute", "--objective", "t", "-o", out], pattern,
                   written=out)
        cli_fails(["render", path, "-o", tmp_path / "f.png"], pattern, written=tmp_path / "f.png")

# -- solve with the heuristics ---------------------------------------------------------------
@pytest.fixture(scope="module")
def farm_file(tmp_path_factory):
    inst = generate_instance(fields=2, machines=3, seed=2)
    path = tmp_path_factory.mktemp("oga") / "farm.json"
    save_instance(inst, path)
    return inst, path


def test_solve_help_lists_every_method(cli):
    code, out, _ = cli("solve", "--help")
    assert code == 0
    for name in method_names():
        assert f"  {name} " in out, name


@pytest.mark.parametrize("method, opts", [
    ("oga", ["--population", "20", "--generations", "5"]),
    ("ga-no-order", ["--population", "20", "--generations", "5"]),
    ("oga-greedy", ["--population", "20", "--generations", "5"]),
    ("oga-sort", ["--population", "20", "--generations", "5"]),
    ("rand", ["--plans", "300"]),
    ("memetic", ["--iterations", "5"]),
])
def test_solve_same_seed_same_plan(method, opts, farm_file, tmp_path, cli):
    inst, path = farm_file
    outs = []
    for run in range(2):
        out = tmp_path / f"{run}.json"
        code, stdout, err = cli("solve", path, "--method", method, "--objective", "t", "--seed", "3",
                                *opts, "-o", out, "--json")
        assert code == 0, err
        printed = json.loads(stdout)
        sol = load_solution(out)
        validate(inst, sol)
        assert printed["method"] == method and printed["seed"] == 3 and printed["status"] == "feasible"
        assert printed["routes"] == [[list(s) for s in r] for r in sol.routes]
        outs.append(sol.routes)
    assert outs[0] == outs[1]


def test_memetic_time_limit_alone_searches_until_it(farm_file, cli):
    inst, path = farm_file
    code, out, err = cli("solve", path, "--method", "memetic", "--objective", "time", "--time-limit", "1.5", "--json")
    assert code == 0, err
    printed = json.loads(out)
    assert printed["status"] == "time_limit" and printed["method"] == "memetic"


def test_rand_time_limit_and_bad_population(farm_file, cli, cli_fails):
    _, path = farm_file
    # 0.3 s, not less: the limit counts the loading too, and 0.05 s ran out there under a loaded CI run
    code, out, err = cli("solve", path, "--method", "rand", "--objective", "fuel", "--time-limit", "0.3", "--json")
    assert code == 0, err
    assert json.loads(out)["status"] == "time_limit" and json.loads(out)["stats"]["plans"] >= 1
    cli_fails(["solve", path, "--method", "oga", "--objective", "fuel", "--population", "0"], "--population")
    cli_fails(["solve", path, "--method", "oga", "--objective", "fuel", "--population", "1"], "population")


@pytest.mark.parametrize("method,option", [("mip", ["--population", "20"]), ("brute", ["--generations", "3"]),
                                           ("oga", ["--mip-gap", "0.1"]), ("rand", ["--threads", "2"]),
                                           ("routing", ["--plans", "10"])])
def test_an_option_the_method_does_not_take_is_bad_usage(farm_file, cli_fails, tmp_path, method, option):
    _, path = farm_file
    out = tmp_path / "o.json"
    cli_fails(["solve", path, "--method", method, "--objective", "time", *option, "-o", out],
              f"{option[0]}: not an option of method {method!r}", written=out)


def test_the_method_options_are_made_from_the_parameter_fields():
    """Each ``metadata["cli"]`` field of a registered parameter class is one ``solve`` option; the methods
    sharing it are those whose class has the field; its help names them."""
    import argparse
    import dataclasses

    from edvrp.cli import build_parser, method_options
    from edvrp.methods import METHODS

    opts = {o.flag: o for o in method_options()}
    assert list(opts) == ["--population", "--generations", "--plans", "--iterations", "--mip-gap", "--threads",
                          "--verbose"]
    for flag, o in opts.items():
        want = [(n, f.name) for n, m in METHODS.items() if m.params_type is not None
                for f in dataclasses.fields(m.params_type) if f.metadata.get("cli") == flag]
        assert list(o.fields) == want and o.help.startswith(", ".join(n for n, _ in want) + ": ")
    assert dict(opts["--population"].fields) == {n: "population" for n in ("oga", "ga-no-order", "oga-greedy",
                                                                              "oga-sort")}
    assert [n for n, _ in opts["--verbose"].fields] == ["mip", "routing"] and opts["--verbose"].kind == "switch"
    assert opts["--mip-gap"].kind == "number" and (opts["--threads"].kind, opts["--threads"].low) == ("int", 1)
    assert "until the limit" in opts["--plans"].help and "default 3000" in opts["--iterations"].help
    solve = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)).choices["solve"]
    text = solve.format_help()
    assert "method options:" in text and all(flag in text for flag in opts)


def test_time_limit_alone_gives_rand_and_memetic_a_time_budget_only():
    import edvrp
    from edvrp.cli import build_parser, params_from_options
    from edvrp.methods import get_method

    def params(*argv):
        args = build_parser().parse_args(["solve", "f.json", "--objective", "t", *argv])
        return params_from_options(get_method(args.method), args)

    assert params("--method", "rand").plans == 40_200
    assert params("--method", "rand", "--time-limit", "1").plans is None
    assert params("--method", "rand", "--time-limit", "1", "--plans", "5").plans == 5
    assert params("--method", "memetic", "--time-limit", "1").iterations is None
    assert params("--method", "oga", "--time-limit", "1").generations == 200  # both stop OGA
    assert params("--method", "mip", "--mip-gap", "0.5", "--threads", "2", "--verbose") == \
        edvrp.MipParams(mip_gap=0.5, threads=2, verbose=True)
    assert params("--method", "brute") is None


def test_a_warm_start_to_a_method_that_takes_none_is_bad_usage(farm_file, cli_fails, tmp_path):
    inst, path = farm_file
    start = tmp_path / "start.json"
    save_solution(simple_plan(inst), start)
    for method in ("brute", "rand"):
        cli_fails(["solve", path, "--method", method, "--objective", "time", "--warm-start", start],
                  f"--warm-start: method {method!r} does not use a warm start")

# -- solve with the exact methods ----------------------------------------------------------------
def test_solve_mip_json_in_a_subprocess(tmp_path) -> None:
    inst = random_matrix_instance(np.random.default_rng(8), 5, 2)
    path = tmp_path / "inst.json"
    save_instance(inst, path)
    start = Solution((((1, 0), (2, 0), (3, 0)), ((4, 0), (5, 0))), instance=inst.name)
    sp = tmp_path / "start.json"
    save_solution(start, sp)
    cmd = [sys.executable, "-m", "edvrp.cli", "solve", str(path), "--method", "mip", "--objective", "fuel",
           "--time-limit", "30", "--mip-gap", "0", "--warm-start", str(sp), "--json"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    for key in ("bound", "gap", "status", "warm_start_accepted", "stats"):
        assert key in d
    opt = solve_brute(inst, "fuel").values["fuel"]
    assert d["values"]["fuel"] == pytest.approx(opt, rel=1e-6)
    assert d["status"] == "optimal" and d["bound"] == pytest.approx(opt, rel=1e-6)
    assert d["warm_start_accepted"] in (True, False) and d["stats"]["model"] in ("fleet", "directed")
    assert isinstance(d["stats"]["cut_rounds"], int)


def test_solve_with_routing_and_warm_start(tmp_path, cli, cli_fails):
    rng = np.random.default_rng(6)
    inst = random_matrix_instance(rng, 6, 2, name="cli6")
    ipath = tmp_path / "inst.json"
    save_instance(inst, ipath)
    start = random_plan(rng, inst)
    spath = tmp_path / "start.json"
    save_solution(start, spath)
    code, stdout, err = cli("solve", ipath, "--method", "routing", "--objective", "fuel",
                            "--time-limit", "0.3", "--warm-start", spath, "--json")
    assert code == 0, err
    out = json.loads(stdout)
    assert out["method"] == "routing" and out["objective"] == "fuel"
    # the search starts from the better of the warm start and the constructive plan
    start_val = evaluate(inst, start).value("fuel")
    own = best_split(inst, nearest_tour(inst), "fuel")[1]
    assert out["warm_start_accepted"] is (start_val <= own)
    sol = Solution(out["routes"])
    validate(inst, sol)
    assert out["values"]["fuel"] == pytest.approx(evaluate(inst, sol).value("fuel"))
    assert out["values"]["fuel"] <= min(start_val, own) + 1e-9
    assert out["stats"]["start"] in ("warm_start", "greedy") and out["bound"] is None and out["gap"] is None
    cli_fails(["solve", ipath, "--method", "routing", "--objective", "time", "--time-limit", "-1"], "--time-limit")




# -- certify ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def farm(tmp_path_factory):
    inst = generate_instance(lines=5, machines=2, seed=4)
    path = tmp_path_factory.mktemp("certify") / "tiny.json"
    save_instance(inst, path)
    return inst, path


def test_certify_json(farm, cli, tmp_path):
    inst, path = farm
    out_sol = tmp_path / "best.json"
    code, out, err = cli("certify", path, "--objective", "s", "--time-limit", "60", "--json",
                         "-o", out_sol)
    assert code == 0, err
    d = json.loads(out)
    assert {"heuristic", "best", "bound", "gap", "status", "verdict", "exact"} <= set(d)
    opt = solve_brute(inst, "distance").value
    best = Solution(tuple(tuple(map(tuple, r)) for r in d["best"]["routes"]))
    assert d["best"]["value"] == pytest.approx(evaluate(inst, best).value("distance"), rel=1e-12)
    assert d["best"]["value"] == pytest.approx(opt, rel=1e-9)
    assert d["bound"] == pytest.approx(opt, rel=1e-6)
    h = d["heuristic"]["value"]
    assert d["gap"] == pytest.approx((h - d["bound"]) / h, abs=1e-12)
    # the MIP proves it, or the flow bound (models.flow_bound) did first and the MIP was skipped
    assert (d["exact"]["mip"]["status"] == "optimal" if "mip" in d["exact"] else d["bound_source"] == "flow")
    assert d["heuristic"]["method"] == "oga"
    assert d["status"] == "optimal" and d["verdict"] in ("proven_optimal", "improved")
    assert load_solution(out_sol).routes == best.routes
    assert read_json(out_sol)["status"] == "optimal"


def test_certify_summary_routing(farm, cli):
    _, path = farm
    code, out, err = cli("certify", path, "--objective", "time", "--exact", "routing",
                         "--time-limit", "2", "--seed", "3")
    assert code == 0, err
    assert "certify oga on tiny-l5-s4 (time)" in out and "models.bounds.lower_bound" in out and "routing " in out


@pytest.mark.parametrize("argv,msg", [
    (["--objective", "speed"], "objective"),
    (["--objective", "time", "--time-limit", "0"], "time_limit"),
])
def test_certify_bad_input(farm, cli, argv, msg):
    _, path = farm
    code, out, err = cli("certify", path, *argv)
    assert code == 2 and msg in err and len(err.strip().splitlines()) == 1 and out == ""


def test_certify_bad_choice_and_missing_file(farm, cli, tmp_path):
    _, path = farm
    code, _, err = cli("certify", path, "--objective", "time", "--exact", "gurobi")
    assert code == 2 and "--exact" in err
    code, _, err = cli("certify", tmp_path / "nope.json", "--objective", "time")
    assert code == 2 and "nope.json" in err

# -- GeoJSON: import -> solve -> export -> render ---------------------------------------------------
@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_example_end_to_end(cli, tmp_path, name):
    farm, sol, gj, png = (tmp_path / f"{name}{s}" for s in (".json", "-sol.json", "-plan.geojson", ".png"))
    code, out, _ = cli("import", "geojson", EXAMPLES / f"{name}.geojson", "--swath-width", 12,
                       "-o", farm)
    assert code == 0 and "EPSG:32" in out
    code, out, _ = cli("solve", farm, "--method", "oga", "--objective", "time", "--population", 20,
                       "--generations", 10, "-o", sol)
    assert code == 0
    code, out, _ = cli("export", farm, sol, "--geojson", gj)
    assert code == 0 and "lon/lat (WGS84)" in out
    code, _, _ = cli("render", farm, sol, "-o", png)
    assert code == 0 and png.stat().st_size > 10_000

    inst, plan = load_instance(farm), load_solution(sol)
    ev = evaluate(inst, plan)
    fc = read_json(gj)
    assert fc["edvrp"]["values"] == pytest.approx(ev.values, rel=1e-12)
    crs = FarmCRS.from_dict(inst.meta["crs"])
    legs = [f for f in fc["features"] if f["properties"]["kind"] == "leg"]
    routes = [f for f in fc["features"] if f["properties"]["kind"] == "route"]
    assert len(routes) == sum(1 for r in plan.routes if r)
    for route in routes:
        p = route["properties"]
        k = p["machine_index"]
        assert p["machine"] == inst.machines[k].name and p["lines"] == len(plan.routes[k])
        assert (p["idle_m"], p["work_m"], p["time_s"], p["fuel_l"]) == pytest.approx(
            (ev.idle[k], ev.work[k], ev.time[k], ev.fuel[k]), rel=1e-12)
        mine = [f["properties"] for f in legs if f["properties"]["machine_index"] == k]
        assert [q["order"] for q in mine] == list(range(1, 2 * len(plan.routes[k]) + 2))
        assert [q["leg"] for q in mine] == ["idle", "work"] * len(plan.routes[k]) + ["idle"]
        assert [(q["line"], q["entrance"]) for q in mine if q["leg"] == "work"] == list(plan.routes[k])
        for key in ("idle_m", "work_m", "time_s", "fuel_l"):
            assert sum(q[key] for q in mine) == pytest.approx(p[key], rel=1e-9)
        xy = crs.forward(np.array(route["geometry"]["coordinates"]))
        assert xy[0] == pytest.approx(inst.farm.depot, abs=1e-6) and xy[-1] == pytest.approx(inst.farm.depot, abs=1e-6)
        assert LineString(xy).length == pytest.approx(p["idle_m"] + p["work_m"], rel=1e-9)
    for f in legs:  # each leg's geometry is as long as its metres: idle legs follow the passable graph
        q = f["properties"]
        xy = crs.forward(np.array(f["geometry"]["coordinates"]))
        assert LineString(xy).length == pytest.approx(q["idle_m"] + q["work_m"], rel=1e-9, abs=1e-6)


def test_export_matrix_and_geojson_together_and_metric(cli, tmp_path):
    farm, matrix, gj = tmp_path / "f.json", tmp_path / "m.json", tmp_path / "f.geojson"
    assert cli("import", "geojson", EXAMPLES / "pond_field.geojson", "--swath-width", 24,
               "--headland", 30, "--machines", 2, "--seed", 4, "-o", farm)[0] == 0
    raw = read_json(farm)
    assert raw["headland"] == 30 and len(raw["machines"]) == 2 and raw["crs"]["epsg"] == 32615
    code, out, _ = cli("export", farm, "-o", matrix, "--geojson", gj, "--metric")
    assert code == 0 and "edvrp-matrix/1" in out and "metres" in out
    fc = read_json(gj)
    assert fc["crs"]["properties"]["name"] == "urn:ogc:def:crs:EPSG::32615"
    assert not any(f["properties"]["kind"] in ("leg", "route") for f in fc["features"])
    np.testing.assert_array_equal(load_instance(matrix).distance, load_instance(farm).distance)
    # the metric export imports back (its legacy crs member names the CRS) into the same farm
    again = tmp_path / "again.json"
    assert cli("import", "geojson", gj, "--swath-width", 24, "--headland", 30, "-o", again)[0] == 0
    np.testing.assert_allclose(load_instance(again).distance, load_instance(farm).distance, atol=1e-6)


def test_import_metric_file(cli, tmp_path):
    d = Drawer(metric=True)
    src, farm = tmp_path / "m.geojson", tmp_path / "m.json"
    src.write_text(json.dumps(collection(d.field(rectangle(0, 0, 240, 100)), d.depot((0, 0)))))
    code, out, _ = cli("import", "geojson", src, "--swath-width", 12, "--metric", "-o", farm)
    assert code == 0 and "5 lines" in out and "local metric frame" in out
    assert "crs" not in read_json(farm)
    code, out, _ = cli("export", farm, "--geojson", tmp_path / "m-out.geojson")
    assert code == 0 and "metres" in out


def _write(tmp_path, data, name="bad.geojson"):
    p = tmp_path / name
    p.write_text(json.dumps(data))
    return p


def test_bad_geojson_exit_2(cli_fails, tmp_path):
    d = Drawer()
    rect = rectangle(0, 0, 300, 200)
    out = tmp_path / "farm.json"
    cases = [
        (collection(d.field([(0, 0), (300, 200), (300, 0), (0, 200)]), d.depot((0, 0))),
         "bad.geojson: features[0]: not a valid polygon (Self-intersection"),
        (collection(d.field(rect), d.field(rectangle(300, 0, 330, 200), name="strip"), d.depot((0, 0))),
         "features[1] (field 'strip'): too small for one swath"),
        (collection(d.field(rect), d.depot((800, 100))), "features[1] (depot): 500 m from the nearest field"),
        (collection(d.field(rect), d.road([(400, 0), (400, 300)]), d.depot((400, 10))),
         "features[0]: not reachable from features[2] (depot)"),
        (collection(d.field(rect)), "bad.geojson: no depot"),
        (collection(d.depot((0, 0))), "bad.geojson: no field"),
        (collection(), "bad.geojson: no field"),
    ]
    for data, pattern in cases:
        cli_fails(["import", "geojson", _write(tmp_path, data), "--swath-width", 12, "-o", out],
                   pattern, out)
    garbled = tmp_path / "g.geojson"
    garbled.write_text("{ not json")
    cli_fails(["import", "geojson", garbled, "--swath-width", 12, "-o", out], "malformed JSON", out)
    good = _write(tmp_path, collection(d.field(rect), d.depot((0, 0))), "good.geojson")
    cli_fails(["import", "geojson", good, "--swath-width", 0, "-o", out], "--swath-width", out)
    cli_fails(["import", "geojson", good, "--swath-width", 12, "--fleet", "nope", "-o", out],
               "fleet: 'nope' is not one of", out)
    cli_fails(["import", "geojson", good, "--swath-width", 12, "--crs", "EPSG:4326", "--metric",
                        "-o", out], "--metric contradicts", out)


def test_bad_export_exit_2(cli, cli_fails, tmp_path):
    farm, gj = tmp_path / "f.json", tmp_path / "x.geojson"
    assert cli("import", "geojson", EXAMPLES / "two_fields.geojson", "--swath-width", 12, "-o", farm)[0] == 0
    cli_fails(["export", farm], "required: -o/--output or --geojson", gj)
    sol = tmp_path / "s.json"
    sol.write_text(json.dumps({"format": "edvrp-solution/1", "routes": [[[1, 0]], [], [], []]}))
    cli_fails(["export", farm, sol, "-o", tmp_path / "m.json"], "only written with --geojson",
               tmp_path / "m.json")
    cli_fails(["export", farm, sol, "--geojson", gj], "s.json: line 2 is never served", gj)
    matrix = tmp_path / "m.json"
    assert cli("export", farm, "-o", matrix)[0] == 0
    cli_fails(["export", matrix, "--geojson", gj], "GeoJSON needs a farm", gj)
    cli_fails(["export", farm, "--geojson", tmp_path / "no" / "x.geojson"], "does not exist",
               tmp_path / "no" / "x.geojson")


def test_import_help_mentions_the_defaults(cli):
    from instances.formats.geojson_in import MAX_DEPOT_GAP

    code, out, _ = cli("import", "geojson", "--help")
    assert code == 0
    text = " ".join(out.split())
    assert f"(default {MAX_DEPOT_GAP:g})" in text and "default 2 w" in text and "--swath-width" in text


def test_the_gis_walkthrough_runs(cli, tmp_path, monkeypatch):
    """The manual's GeoJSON -> rendered plan commands (docs/farms.md) run as written (from the repository root)."""
    import re
    import shlex
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    text = (root / "docs" / "farms.md").read_text()
    block = re.search(r"## GIS farms.*?```\n(.*?)```", text, re.S).group(1)
    commands = [shlex.split(line.split("#")[0]) for line in block.strip().splitlines()]
    assert [c[:2] for c in commands] == [["edvrp", "import"], ["edvrp", "solve"], ["edvrp", "export"],
                                         ["edvrp", "render"]]
    monkeypatch.chdir(tmp_path)
    (tmp_path / "instances").symlink_to(root / "instances")
    for argv in commands:
        assert cli(*argv[1:])[0] == 0, argv
    fc = read_json(tmp_path / "pond-plan.geojson")
    assert sum(f["properties"]["kind"] == "route" for f in fc["features"]) >= 1
    assert (tmp_path / "pond-plan.png").stat().st_size > 10_000

# -- CARPLIB import -----------------------------------------------------------------------------
def test_import_carp_writes_matrix(tmp_path: Path, cli) -> None:
    out = tmp_path / "gdb1.json"
    code, stdout, _ = cli("import", "carp", CARP / "gdb1.dat", "--machines", "3", "-o", out)
    assert code == 0 and "22 lines" in stdout
    raw = read_json(out)
    assert raw["format"] == "edvrp-matrix/2" and raw["passable_lines"] is True  # demands and capacity kept
    inst = load_instance(out)
    assert inst.n_machines == 3 and inst.n_lines == 22 and inst.capacitated
    np.testing.assert_array_equal(inst.distance, read_carp(CARP / "gdb1.dat").distance)


def test_import_carp_speed_options(tmp_path: Path, cli) -> None:
    out = tmp_path / "k.json"
    assert cli("import", "carp", CARP / "kshs1.dat", "--work-speed", "2", "--idle-fuel", "0.5", "-o", out)[0] == 0
    m = load_instance(out).machines[0]
    assert (m.work_speed, m.idle_speed, m.work_fuel, m.idle_fuel) == (2.0, 1.0, 1.0, 0.5)


def test_import_carp_bad_file(tmp_path: Path, cli_fails) -> None:
    bad = tmp_path / "bad.dat"
    bad.write_text((CARP / "gdb1.dat").read_text().replace("DEPOSITO :   1", "DEPOSITO :   99"))
    out = tmp_path / "x.json"
    cli_fails(["import", "carp", bad, "-o", out], "bad.dat:33: DEPOSITO 99 is not a vertex 1..12", written=out)


def test_import_needs_a_format(cli) -> None:
    code, _, err = cli("import")
    assert code == 2 and "FORMAT" in err


# -- issue 12: outputs never clobber an input, never leave debris -------------------------------------
def _snapshot(d):
    return {p.name: p.read_bytes() for p in sorted(Path(d).iterdir()) if p.is_file()}


@pytest.fixture
def tiny_files(tmp_path, cli):
    """A tiny farm, its matrix, a plan, a CARP file and a GeoJSON example, all in tmp_path."""
    import shutil

    farm, matrix, plan = tmp_path / "farm.json", tmp_path / "m.json", tmp_path / "plan.json"
    assert cli("generate", "--lines", 6, "--machines", 2, "--seed", 1, "-o", farm)[0] == 0
    assert cli("export", farm, "-o", matrix)[0] == 0
    assert cli("solve", farm, "--method", "brute", "--objective", "t", "-o", plan)[0] == 0
    shutil.copy(Path(__file__).resolve().parents[1] / "data" / "carp" / "gdb1.dat", tmp_path / "g.dat")
    shutil.copy(Path(__file__).resolve().parents[2] / "instances" / "data" / "examples" / "two_fields.geojson",
                tmp_path / "f.geojson")
    return {"farm": farm, "matrix": matrix, "plan": plan, "carp": tmp_path / "g.dat",
            "geojson": tmp_path / "f.geojson"}


def _clobbering_commands(f):
    """(argv, the input the output would overwrite) for every command that reads and writes."""
    return [
        (["solve", f["farm"], "--method", "brute", "--objective", "t", "-o", f["farm"]], f["farm"]),
        (["solve", f["farm"], "--method", "oga", "--objective", "t", "--generations", 2,
          "--warm-start", f["plan"], "-o", f["plan"]], f["plan"]),
        (["export", f["farm"], "-o", f["farm"]], f["farm"]),
        (["export", f["farm"], f["plan"], "--geojson", f["plan"]], f["plan"]),
        (["certify", f["farm"], "--objective", "t", "--time-limit", 5, "-o", f["farm"]], f["farm"]),
        (["import", "carp", f["carp"], "-o", f["carp"]], f["carp"]),
        (["import", "geojson", f["geojson"], "--swath-width", 12, "-o", f["geojson"]], f["geojson"]),
        (["render", f["farm"], "-o", f["farm"]], f["farm"]),
    ]


def test_an_output_equal_to_an_input_is_refused_before_any_work(tiny_files, cli_fails):
    before = _snapshot(tiny_files["farm"].parent)
    for argv, victim in _clobbering_commands(tiny_files):
        line = cli_fails(argv, "refusing to overwrite an input" if argv[0] != "render" else "")
        assert str(victim) in line or argv[0] == "render", line
        assert _snapshot(tiny_files["farm"].parent) == before, argv  # inputs byte-identical, nothing new


def test_an_output_that_is_the_same_file_by_another_name_is_refused(tiny_files, cli_fails):
    alias = tiny_files["farm"].parent / "alias.json"
    os.symlink(tiny_files["farm"], alias)
    before = tiny_files["farm"].read_bytes()
    cli_fails(["solve", tiny_files["farm"], "--method", "brute", "--objective", "t", "-o", alias],
              "refusing to overwrite an input")
    assert tiny_files["farm"].read_bytes() == before


def test_a_directory_as_output_is_refused_and_leaves_no_temporary(tiny_files, cli_fails, tmp_path):
    d = tmp_path / "adir"
    d.mkdir()
    f = tiny_files
    for argv in (["solve", f["farm"], "--method", "brute", "--objective", "t", "-o", d],
                 ["export", f["farm"], "-o", d],
                 ["certify", f["farm"], "--objective", "t", "--time-limit", 5, "-o", d],
                 ["import", "carp", f["carp"], "-o", d],
                 ["render", f["farm"], "-o", d]):
        cli_fails(argv, "adir")
        assert list(d.iterdir()) == [] and not (tmp_path / "adir.tmp").exists()
        assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name], argv


def test_a_command_with_two_outputs_checks_both_before_writing_either(tiny_files, cli_fails, tmp_path):
    out = tmp_path / "new-m.json"
    cli_fails(["export", tiny_files["farm"], "-o", out, "--geojson", tmp_path / "nodir" / "x.geojson"],
              "does not exist", written=out)
    assert not out.exists()


def test_render_writes_exactly_the_file_asked_for_and_refuses_unknown_formats(tiny_files, cli, cli_fails,
                                                                              tmp_path):
    for name in ("plan", "plan.xyz"):
        cli_fails(["render", tiny_files["farm"], "-o", tmp_path / name], "image format", written=tmp_path / name)
        assert not (tmp_path / f"{name}.png").exists()
    code, out, _ = cli("render", tiny_files["farm"], tiny_files["plan"], "-o", tmp_path / "plan.svg")
    assert code == 0 and out.strip() == f"wrote {tmp_path / 'plan.svg'}"
    assert (tmp_path / "plan.svg").read_text().lstrip().startswith("<?xml")


def _parsers(parser):
    """``parser`` and every sub-parser under it, depth first."""
    import argparse

    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                yield from _parsers(sub)


def test_no_parser_takes_an_abbreviated_option(cli_fails, matrix_file):
    from edvrp.cli import build_parser

    parsers = list(_parsers(build_parser()))
    assert len(parsers) == 12  # edvrp, its 9 commands, import's 2 formats
    assert [p.prog for p in parsers if p.allow_abbrev] == []
    # certify --warm-start X once ran as --warm-start-method X
    cli_fails(["certify", matrix_file, "--objective", "s", "--warm-start", "memetic"],
              "unrecognized arguments: --warm-start memetic")


def test_solve_to_stdout_is_the_file_it_would_write(cli, tmp_path, matrix_file):
    code, out, err = cli("solve", matrix_file, "--method", "brute", "--objective", "s", "-o", "-")
    assert code == 0 and err == ""
    piped = tmp_path / "piped.json"
    piped.write_text(out)  # standard output holds the file alone
    code, _, _ = cli("solve", matrix_file, "--method", "brute", "--objective", "s", "-o", tmp_path / "f.json")
    assert code == 0
    a, b = read_json(piped), read_json(tmp_path / "f.json")
    assert a["format"] == "edvrp-solution/1" and a["routes"] == b["routes"] and a["values"] == b["values"]
    assert load_solution(piped).routes == load_solution(tmp_path / "f.json").routes
    assert not (Path.cwd() / "-").exists()


@pytest.mark.parametrize("argv", [["generate"], ["export"], ["solve"], ["certify"], ["import", "carp"],
                                  ["import", "geojson"]])
def test_the_help_of_every_output_that_takes_dash_says_so(cli, argv):
    code, out, _ = cli(*argv, "--help")
    assert code == 0 and "- for standard output" in " ".join(out.split())


# -- issue 12: Ctrl-C keeps the best plan ---------------------------------------------------------------
DEFAULT_FARM = Path(__file__).resolve().parents[2] / "instances" / "data" / "default_farm.json"


def _interrupt_after(argv: list, seconds: float, out: Path) -> tuple[int, float, str]:
    """Run ``edvrp argv`` in a subprocess, send SIGINT once it has worked ``seconds``; (exit code,
    seconds from the signal to the exit, stderr)."""
    import signal
    import time

    proc = subprocess.Popen([sys.executable, "-m", "edvrp.cli", *map(str, argv)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(seconds)
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    return proc.returncode, time.perf_counter() - t0, err


@pytest.mark.serial
@pytest.mark.parametrize("method", ["routing", "mip"])
def test_ctrl_c_stops_within_a_second_and_writes_the_best_plan(method, tmp_path):
    out = tmp_path / "sol.json"
    code, delay, err = _interrupt_after(["solve", DEFAULT_FARM, "--method", method, "--objective", "time",
                                         "--time-limit", 60, "-o", out], 6.0, out)
    assert code == 130, err
    assert delay < 1.0 + 0.5, delay  # the issue's second, plus the subprocess' own reporting latency
    data = json.loads(out.read_text())
    assert data["status"] == "interrupted"
    inst = load_instance(DEFAULT_FARM)
    validate(inst, load_solution(out))
    assert data["value"] == pytest.approx(data["values"]["time"])
    assert [p.name for p in tmp_path.iterdir()] == ["sol.json"]  # no temporary left


@pytest.mark.serial
def test_ctrl_c_before_any_plan_writes_nothing(tmp_path, monkeypatch, cli):
    import instances.formats.io as io_module
    from instances.stopping import request_interrupt

    real = io_module.load_instance

    def load_then_interrupt(path):
        inst = real(path)
        request_interrupt()  # Ctrl-C while the instance was loading
        return inst

    monkeypatch.setattr("edvrp.cli.load_instance", load_then_interrupt)
    out = tmp_path / "sol.json"
    code, _, err = cli("solve", DEFAULT_FARM, "--method", "oga", "--objective", "t", "-o", out)
    assert code == 130 and "interrupted" in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


# -- issue 12: a warm start never loses -------------------------------------------------------------
def test_the_mip_warm_started_from_oga_is_not_worse_than_its_cold_start_on_the_default_farm():
    """The issue's case: makespan, default farm, a few seconds: warm from OGA returned 2026.45 where the
    cold MIP returned 1503.28, because the constructive plan was only built without a start."""
    import edvrp
    from instances.evaluate import evaluate
    from instances.plans.construct import best_split, nearest_tour
    from instances.solution import Solution

    inst = edvrp.load_instance(DEFAULT_FARM)
    oga = edvrp.solve(inst, "time", "oga")
    constructive = evaluate(inst, Solution(tuple(map(tuple, best_split(inst, nearest_tour(inst), "time")[0]))))
    warm = edvrp.solve(inst, "time", "mip", time_limit=2.5, warm_start=oga.solution)
    assert oga.value > 2000  # the start is the poor one of the issue
    assert warm.value <= min(oga.value, constructive.value("time")) * (1 + 1e-12)
    assert warm.warm_start_accepted is False and warm.stats.plan_source in ("greedy", "mip", "repair")


def test_oga_puts_the_warm_start_in_its_population_and_never_ends_worse(tiny_files, cli):
    import edvrp

    inst = edvrp.load_instance(DEFAULT_FARM)
    start = edvrp.solve(inst, "distance", "routing", time_limit=1)
    for method in ("oga", "ga-no-order"):
        res = edvrp.solve(inst, "distance", method, warm_start=start.solution,
                          params=edvrp.OGAParams(population=20, generations=3))
        assert res.value <= start.value * (1 + 1e-12) and res.warm_start_accepted is True


def test_rand_refuses_a_warm_start(tiny_files, cli_fails):
    cli_fails(["solve", tiny_files["farm"], "--method", "rand", "--objective", "t", "--warm-start",
               tiny_files["plan"]], "does not use a warm start")


def test_generate_with_a_turning_radius_writes_drivable_machines(cli, tmp_path):
    """``--turning-radius`` and ``--reverse`` give every machine its turns: the farm file carries them and its
    d is the drivable one (never shorter than straight d*, longer between adjacent 12 m swaths)."""
    straight, turned = tmp_path / "s.json", tmp_path / "t.json"
    assert cli("generate", "--fields", 1, "--swath-width", 12, "--seed", 2, "-o", straight)[0] == 0
    code, out, err = cli("generate", "--fields", 1, "--swath-width", 12, "--seed", 2, "--turning-radius", 9,
                         "--reverse", "-o", turned)
    assert code == 0, err
    d = json.loads(turned.read_text())
    assert all(m["turning_radius"] == 9.0 and m["reverse"] is True for m in d["machines"])
    a, b = load_instance(straight), load_instance(turned)
    assert b.machines[0].turn_key == (9.0, True) and not b.has_profiles
    assert (b.distance >= a.distance - 1e-9).all() and (b.distance > a.distance + 1.0).any()
