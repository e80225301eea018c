"""``edvrp solve --method {oga, ga-no-order, oga-greedy, oga-sort, rand}`` end to end."""

from __future__ import annotations

import json

import pytest

from edvrp.cli import main
from edvrp.methods import method_names
from instances.generator import generate_instance
from instances.io import load_solution, save_instance
from instances.validate import validate


@pytest.fixture(scope="module")
def farm_file(tmp_path_factory):
    inst = generate_instance(fields=2, machines=3, seed=2)
    path = tmp_path_factory.mktemp("oga") / "farm.json"
    save_instance(inst, path)
    return inst, path


def test_methods_are_registered():
    assert {"oga", "ga-no-order", "oga-greedy", "oga-sort", "rand"} <= set(method_names())


@pytest.mark.parametrize("method, opts", [
    ("oga", ["--population", "20", "--generations", "5"]),
    ("ga-no-order", ["--population", "20", "--generations", "5"]),
    ("oga-greedy", ["--population", "20", "--generations", "5"]),
    ("oga-sort", ["--population", "20", "--generations", "5"]),
    ("rand", ["--plans", "300"]),
])
def test_solve_same_seed_same_plan(method, opts, farm_file, tmp_path, capsys):
    inst, path = farm_file
    outs = []
    for run in range(2):
        out = tmp_path / f"{run}.json"
        assert main(["solve", str(path), "--method", method, "--objective", "t", "--seed", "3",
                     *opts, "-o", str(out), "--json"]) == 0
        printed = json.loads(capsys.readouterr().out)
        sol = load_solution(out)
        validate(inst, sol)
        assert printed["method"] == method and printed["seed"] == 3
        outs.append(sol.routes)
    assert outs[0] == outs[1]


def test_rand_time_limit_and_bad_population(farm_file, capsys):
    _, path = farm_file
    assert main(["solve", str(path), "--method", "rand", "--objective", "fuel", "--time-limit", "0.05"]) == 0
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main(["solve", str(path), "--method", "oga", "--objective", "fuel", "--population", "0"])
    assert e.value.code == 2
    assert main(["solve", str(path), "--method", "oga", "--objective", "fuel", "--population", "1"]) == 2
    assert "population" in capsys.readouterr().err
