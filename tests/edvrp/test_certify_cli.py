"""``edvrp certify``: JSON keys and values re-scored, readable summary, bad input exits 2."""

from __future__ import annotations

import json

import pytest

from edvrp.cli import main
from instances.evaluate import evaluate
from instances.generator import generate_instance
from instances.io import load_solution, save_instance
from instances.solution import Solution
from models.brute import solve_brute


@pytest.fixture(scope="module")
def farm(tmp_path_factory):
    inst = generate_instance(lines=5, machines=2, seed=4)
    path = tmp_path_factory.mktemp("certify") / "tiny.json"
    save_instance(inst, path)
    return inst, path


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    return (code, *capsys.readouterr())


def test_certify_json(farm, capsys, tmp_path):
    inst, path = farm
    out_sol = tmp_path / "best.json"
    code, out, err = run(capsys, "certify", path, "--objective", "s", "--time-limit", "60", "--json",
                         "-o", out_sol)
    assert code == 0, err
    d = json.loads(out)
    assert {"heuristic", "best", "bound", "gap", "status", "exact"} <= set(d)
    opt = evaluate(inst, solve_brute(inst, "distance")).value("distance")
    best = Solution(tuple(tuple(map(tuple, r)) for r in d["best"]["routes"]))
    assert d["best"]["value"] == pytest.approx(evaluate(inst, best).value("distance"), rel=1e-12)
    assert d["best"]["value"] == pytest.approx(opt, rel=1e-9)
    assert d["bound"] == pytest.approx(opt, rel=1e-6)
    h = d["heuristic"]["value"]
    assert d["gap"] == pytest.approx((h - d["bound"]) / h, abs=1e-12)
    assert d["exact"]["mip"]["status"] == "optimal" and d["heuristic"]["method"] == "oga"
    assert load_solution(out_sol).routes == best.routes


def test_certify_summary_routing(farm, capsys):
    _, path = farm
    code, out, err = run(capsys, "certify", path, "--objective", "time", "--exact", "routing",
                         "--time-limit", "2", "--seed", "3")
    assert code == 0, err
    assert "certify oga on tiny-l5-s4 (time)" in out and "models.bounds.lower_bound" in out and "routing " in out


@pytest.mark.parametrize("argv,msg", [
    (["--objective", "speed"], "objective"),
    (["--objective", "time", "--time-limit", "0"], "time_limit"),
])
def test_certify_bad_input(farm, capsys, argv, msg):
    _, path = farm
    code, out, err = run(capsys, "certify", path, *argv)
    assert code == 2 and msg in err and len(err.strip().splitlines()) == 1 and out == ""


def test_certify_bad_choice_and_missing_file(farm, capsys, tmp_path):
    _, path = farm
    code, _, err = run(capsys, "certify", path, "--objective", "time", "--exact", "gurobi")
    assert code == 2 and "--exact" in err
    code, _, err = run(capsys, "certify", tmp_path / "nope.json", "--objective", "time")
    assert code == 2 and "nope.json" in err
