"""``edvrp.warm_start``: one method's plan starts another, within one time limit."""

from __future__ import annotations

import json

import pytest

from edvrp.warm_start import solve_warm
from instances.errors import EdvrpError
from instances.objectives import OBJECTIVES
from instances.result import Status
from instances.validate import validate
from models.brute import solve_brute


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_mip_started_from_oga_reaches_the_optimum_and_is_never_worse(tiny_farm, objective):
    from heuristics.params import OGAParams

    w = solve_warm(tiny_farm, objective, "mip", "oga", seed=2, start_params=OGAParams(population=10, generations=5))
    validate(tiny_farm, w.result.solution)
    assert w.start.method == "oga" and w.result.method == "mip"
    assert w.result.warm_start_accepted is not None
    assert w.result.value <= w.start.value + 1e-9
    best = solve_brute(tiny_farm, objective).value
    assert w.result.status == Status.OPTIMAL
    assert w.result.value == pytest.approx(best, rel=1e-6)


def test_routing_started_from_oga_keeps_the_start_when_given_no_time(tiny_farm):
    w = solve_warm(tiny_farm, "time", "routing", "oga", time_limit=0.0)
    validate(tiny_farm, w.result.solution)
    assert w.result.value <= w.start.value + 1e-9


def test_a_solver_without_warm_starts_is_refused(tiny_farm):
    with pytest.raises(EdvrpError, match="does not use a warm start"):
        solve_warm(tiny_farm, "distance", "rand", "oga")
    with pytest.raises(EdvrpError, match="not one of"):
        solve_warm(tiny_farm, "distance", "mip", "nope")


def test_cli_warm_start_method(cli, tmp_path, tiny_farm):
    from instances.formats.io import save_instance

    farm = tmp_path / "farm.json"
    save_instance(tiny_farm, farm)
    out = tmp_path / "sol.json"
    code, stdout, _ = cli("solve", farm, "--method", "mip", "--objective", "fuel", "--warm-start-method", "oga",
                          "--time-limit", "20", "-o", out)
    assert code == 0 and stdout.startswith("warm start: oga ")
    assert json.loads(out.read_text())["status"] == "optimal"
    best = solve_brute(tiny_farm, "fuel").value
    assert json.loads(out.read_text())["values"]["fuel"] == pytest.approx(best, rel=1e-6)
    code, _, err = cli("solve", farm, "--method", "mip", "--objective", "fuel", "--warm-start-method", "oga",
                       "--warm-start", out)
    assert code == 2 and "either a plan" in err and len(err.strip().splitlines()) == 1
    code, _, err = cli("solve", farm, "--method", "oga", "--objective", "fuel", "--warm-start-method", "bogus")
    assert code == 2 and "bogus" in err
