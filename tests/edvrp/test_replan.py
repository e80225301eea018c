"""edvrp.replan and ``edvrp replan`` / ``edvrp render --replan``: a breakdown at T, the residual instance,
the new plan and its certified gap, the combined values; bad input exits 2 with one line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from edvrp.replanning import replan
from instances.evaluate import evaluate
from instances.formats.io import load_instance, load_solution, read_json, save_instance, save_solution
from instances.generate.generator import generate_instance
from instances.plans.residual import carry_over, merge, residual_instance, simulate
from instances.solution import Solution
from models.brute import solve_brute


@pytest.fixture(scope="module")
def tiny():
    """An 8-line farm with three machines, M2 parked at a yard with a ready time, and its optimal makespan plan."""
    inst = generate_instance(lines=8, machines=3, seed=4)
    from instances.formats.farmio import instance_from_farm_dict, instance_to_farm_dict

    d = instance_to_farm_dict(inst)
    d["yards"] = [{"name": "barn", "point": [-30.0, 40.0]}]
    d["machines"][1].update(start="barn", end="barn", ready_s=60.0)
    inst = instance_from_farm_dict(d, "tiny.json")
    return inst, solve_brute(inst, "time").solution


@pytest.mark.parametrize("objective", ["time", "distance", "fuel"])
def test_replan_with_brute_force_is_optimal_on_the_residual_and_certified(tiny, objective):
    inst, plan = tiny
    T = evaluate(inst, plan).makespan / 2
    rp = replan(inst, plan, T, objective, "brute", unavailable=["M1"])
    r = rp.residual.instance
    assert rp.result.status.value == "optimal" and rp.gap == 0.0 and rp.bound_source == "method"
    assert rp.result.value == pytest.approx(solve_brute(r, objective).value)
    assert rp.result.value <= rp.carry_value * (1 + 1e-12)  # never worse than continuing the old plan
    served = sorted(p for route in rp.combined.routes for p, _ in route)
    assert served == list(range(1, inst.n_lines + 1))
    assert rp.before == evaluate(inst, plan).values
    if objective == "time":
        assert rp.combined.values["time"] == pytest.approx(max(T + rp.result.value, rp.combined.time.max()))
        assert rp.combined.values["time"] >= rp.before["time"] - 1e-9  # losing M1 at T costs time here
    d = rp.to_dict()
    assert d["new"]["gap"] == 0.0 and d["unavailable"] == ["M1"] and d["residual"]["lines"] == r.n_lines


def test_a_heuristic_replan_is_certified_by_the_combinatorial_bound(tiny):
    inst, plan = tiny
    rp = replan(inst, plan, 30.0, "time", "oga", seed=1)
    assert rp.bound_source == "combinatorial" and 0.0 <= rp.gap < 1.0
    assert rp.result.warm_start_accepted is True  # OGA starts from the old plan continued


def test_cli_replan_writes_the_residual_and_the_new_plan(cli, tmp_path, tiny):
    inst, plan = tiny
    save_instance(inst, tmp_path / "farm.json")
    save_solution(plan, tmp_path / "plan.json")
    T = evaluate(inst, plan).makespan / 2
    code, out, err = cli("replan", tmp_path / "farm.json", tmp_path / "plan.json", "--at", T, "--unavailable", "M3",
                         "--objective", "time", "--method", "brute", "--residual", tmp_path / "R.json",
                         "-o", tmp_path / "S.json")
    assert code == 0, err
    assert "certified gap of the new plan: 0.0000 %" in out and "combined (done + new)" in out
    raw = read_json(tmp_path / "R.json")
    assert raw["format"] == "edvrp-matrix/2" and raw["residual"]["unavailable"] == ["M3"] and raw["line_ids"]
    r = load_instance(tmp_path / "R.json")
    s = load_solution(tmp_path / "S.json")
    assert evaluate(r, s).values == pytest.approx(read_json(tmp_path / "S.json")["values"])
    snap = simulate(inst, plan, T, [2])
    res = residual_instance(inst, snap)
    assert np.array_equal(r.distance, res.instance.distance) and r.machines == res.instance.machines
    # --json
    code, out, err = cli("replan", tmp_path / "farm.json", tmp_path / "plan.json", "--at", T, "--objective", "s",
                         "--method", "brute", "--residual", tmp_path / "R2.json", "-o", tmp_path / "S2.json", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert set(d) >= {"before", "combined", "new", "carry_over", "residual", "routes", "done", "committed", "pool"}
    # render the three parts
    code, out, err = cli("render", tmp_path / "farm.json", tmp_path / "plan.json", "--replan", tmp_path / "S.json",
                         "--residual", tmp_path / "R.json", "--at", T, "-o", tmp_path / "fig.png")
    assert code == 0, err
    assert (tmp_path / "fig.png").stat().st_size > 10_000


@pytest.mark.parametrize("extra,msg", [
    (["--unavailable", "M9"], "--unavailable: 'M9' is not a machine"),
    (["--at", "inf"], "--at = Infinity is not finite"),
    (["--at", "1e12"], "--at = 1e+12 must be a number in [0, 1e+09] s"),
    (["--at", "1e6"], "nothing left to re-plan"),
    (["--unavailable", "M1", "M2", "M3"], "every machine is unavailable"),
    (["--method", "nope"], "method: 'nope' is not one of"),
])
def test_cli_replan_bad_input(cli_fails, tmp_path, tiny, extra, msg):
    inst, plan = tiny
    save_instance(inst, tmp_path / "farm.json")
    save_solution(plan, tmp_path / "plan.json")
    argv = ["replan", tmp_path / "farm.json", tmp_path / "plan.json", "--at", "100", "--objective", "time",
            "--method", "brute", "--residual", tmp_path / "R.json", "-o", tmp_path / "S.json"]
    for i in range(0, len(extra), 1):
        if extra[i] in argv and extra[i].startswith("--"):
            j = argv.index(extra[i])
            del argv[j:j + 2]
    cli_fails(argv + extra, msg, written=tmp_path / "R.json")
    assert not (tmp_path / "S.json").exists()


def test_render_replan_refuses_a_residual_of_another_time(cli_fails, tmp_path, tiny):
    inst, plan = tiny
    save_instance(inst, tmp_path / "farm.json")
    save_solution(plan, tmp_path / "plan.json")
    T = evaluate(inst, plan).makespan / 2
    snap = simulate(inst, plan, T, [0])
    res = residual_instance(inst, snap)
    from instances.formats.io import save_matrix

    save_matrix(res.instance, tmp_path / "R.json")
    save_solution(carry_over(inst, snap, res), tmp_path / "S.json")
    merge(inst, snap, res, carry_over(inst, snap, res))
    cli_fails(["render", tmp_path / "farm.json", tmp_path / "plan.json", "--replan", tmp_path / "S.json",
               "--residual", tmp_path / "R.json", "--at", T / 4, "-o", tmp_path / "fig.png"],
              "is not the residual of", written=tmp_path / "fig.png")
    cli_fails(["render", tmp_path / "farm.json", tmp_path / "plan.json", "--replan", tmp_path / "S.json",
               "-o", tmp_path / "fig.png"], "--replan needs", written=tmp_path / "fig.png")


def test_an_empty_plan_machine_and_routes_shorter_than_the_fleet(tiny):
    inst, plan = tiny
    short = Solution(tuple(r for r in plan.routes if r)[:1] and (tuple(s for r in plan.routes for s in r),))
    rp = replan(inst, short, 40.0, "time", "brute", unavailable=["M2"])
    assert sorted(p for r in rp.combined.routes for p, _ in r) == list(range(1, inst.n_lines + 1))


def test_replan_with_certify_hands_the_methods_plan_to_the_mip(tiny):
    inst, plan = tiny
    T = evaluate(inst, plan).makespan / 2
    rp = replan(inst, plan, T, "time", "routing", unavailable=["M1"], time_limit=8, certify="mip")
    best = solve_brute(rp.residual.instance, "time").value
    assert rp.method_result is not None and rp.method_result.method == "routing"
    assert rp.result.value <= rp.method_result.value * (1 + 1e-12)
    assert rp.result.value == pytest.approx(best, rel=1e-9) and rp.gap <= 1e-6 and rp.bound_source == "certify"
    assert rp.to_dict()["method"]["method"] == "routing"
    with pytest.raises(Exception, match="certify: 'x' is not one of"):
        replan(inst, plan, T, "time", "oga", certify="x")
