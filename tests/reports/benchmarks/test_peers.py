"""The peer benchmark (reports.benchmarks.peers): PyVRP against brute force, its plans, the bisection, CSV, report."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyvrp")

from instances.evaluate import evaluate  # noqa: E402
from instances.generate.generator import generate_instance  # noqa: E402
from instances.generate.random_matrix import random_matrix_instance  # noqa: E402
from instances.result import Status  # noqa: E402
from instances.solution import Solution  # noqa: E402
from instances.validate import validate  # noqa: E402
from models.brute import solve_brute  # noqa: E402
from models.routing import makespan_start  # noqa: E402
from reports.benchmarks.peers import pyvrp_model as pm  # noqa: E402
from reports.benchmarks.peers import report, runner, scaling  # noqa: E402
from reports.benchmarks.peers.__main__ import main  # noqa: E402

#: An iteration budget makes every PyVRP run below reproducible and independent of the machine's load.
ITERS = pm.PyVRPParams(max_iterations=300)


def _tiny(kind: str, s: int):
    """Ten farm instances (metric) and ten non-metric matrix instances, 6 lines, 2 different machines."""
    if kind == "farm":
        return generate_instance(lines=6, machines=2, seed=s)
    return random_matrix_instance(np.random.default_rng(100 + s), 6, 2, break_triangle=True)


@pytest.mark.parametrize("kind", ["farm", "matrix"])
@pytest.mark.parametrize("objective", ["distance", "fuel"])
def test_pyvrp_reaches_the_brute_force_optimum(kind, objective):
    hits = 0
    for s in range(10):
        inst = _tiny(kind, s)
        assert len({m.work_speed for m in inst.machines}) == 2  # a mixed fleet
        opt = solve_brute(inst, objective).value
        res = pm.solve_pyvrp(inst, objective, ITERS, time_limit=None, seed=0)
        assert res.value >= opt * (1 - 1e-9)
        hits += res.value <= opt * (1 + 1e-9)
    # measured: 10 of 10 for each kind and objective (300 iterations, seed 0)
    assert hits >= 9, f"{hits}/10 optimal"


@pytest.mark.parametrize("objective", ["distance", "fuel", "time"])
def test_translated_plans_are_valid_and_rescored(objective):
    for s in range(4):
        inst = _tiny("matrix" if s % 2 else "farm", s)
        res = pm.solve_pyvrp(inst, objective, ITERS, time_limit=None, seed=s)
        validate(inst, res.solution)
        assert res.value == pytest.approx(evaluate(inst, res.solution).value(objective), rel=1e-12)
        assert res.status is Status.FEASIBLE and res.method == "pyvrp"
        assert sorted(p for r in res.routes for p, _ in r) == list(range(1, inst.n_lines + 1))


def test_plan_round_trip_and_integer_costs():
    inst = _tiny("matrix", 3)
    plan = Solution((((3, 1), (1, 0)), ((2, 1), (6, 0), (5, 1), (4, 0))))
    for objective in ("distance", "fuel", "time"):
        model = pm.build_pyvrp(inst, objective)
        sol = pm.plan_to_pyvrp(model.data, plan)
        assert sol.is_complete() and pm.pyvrp_to_plan(inst, sol).routes == plan.routes
        ev = evaluate(inst, plan)
        cost = sol.duration() if objective == "time" else sol.distance()
        # the scaled integer model matches the evaluator within its rounding, (L + M) q / 2
        exact = {"distance": ev.distance_total, "fuel": ev.fuel_total, "time": float(ev.time.sum())}[objective]
        assert cost * model.resolution == pytest.approx(exact, abs=(inst.n_lines + 2) * model.resolution)
    # distance: all machines share one profile; fuel and time: one per machine
    assert pm.build_pyvrp(inst, "distance").profiles == 1 and pm.build_pyvrp(inst, "fuel").profiles == 2


def test_makespan_bisection_never_worse_than_its_first_plan():
    optimal = 0
    for s in range(10):
        inst = _tiny("matrix" if s % 2 else "farm", s)
        start = evaluate(inst, makespan_start(inst)).makespan
        res = pm.solve_pyvrp(inst, "time", ITERS, time_limit=None, seed=0)
        steps = res.stats.steps
        assert steps and res.stats.start == "split"
        found = [st.makespan for st in steps if st.feasible]
        # every feasible step improves on the one before, and the result is the last of them (or the start)
        assert found == sorted(found, reverse=True) and all(v < start for v in found)
        assert res.value == pytest.approx(min([start] + found), rel=1e-12)
        assert all(st.shift < start for st in steps)
        optimal += res.value <= solve_brute(inst, "time").value * (1 + 1e-9)
    # measured: 10 of 10
    assert optimal >= 8, f"{optimal}/10 optimal"


def test_warm_start_is_never_made_worse():
    inst = _tiny("farm", 2)
    for objective in ("distance", "fuel", "time"):
        start = solve_brute(inst, objective)
        res = pm.solve_pyvrp(inst, objective, pm.PyVRPParams(max_iterations=5), time_limit=None,
                             warm_start=start.solution)
        assert res.value <= start.value * (1 + 1e-12)


def test_csv_and_markdown_round_trip(tmp_path, monkeypatch):
    inst = _tiny("farm", 1)
    monkeypatch.setattr(runner, "load_farm", lambda farm: inst)
    path, md = tmp_path / "peers.csv", tmp_path / "peers.md"
    methods = [m for m in runner.METHODS if m != "memetic"]  # memetic's kernels are tested elsewhere
    notes = runner.run(["f1-m3"], [0.2], methods, path, mip_limit=5, warm_up=False)
    assert notes == []
    rows = runner.read_rows(path)
    # 3 objectives x (routing, pyvrp at 0.2 s; oga; mip)
    assert len(rows) == 12 and {r["method"] for r in rows} == {"routing", "pyvrp", "oga", "mip"}
    for r in rows:
        plan = runner.plan_of(r)
        assert r["value"] == pytest.approx(evaluate(inst, plan).value(r["objective"]), rel=1e-12)
        assert r["cpu_s"] >= 0 and r["wall_s"] > 0 and r["load1"] is not None
    best = report.best_known(rows)
    mips = [r for r in rows if r["method"] == "mip"]
    assert all(r["bound"] <= best[(r["farm"], r["objective"])] * (1 + 1e-9) for r in mips)
    assert all(r["note"].startswith("warm start: ") for r in mips)
    # resuming runs nothing new
    assert runner.run(["f1-m3"], [0.2], ["routing", "pyvrp", "oga", "mip"], path, mip_limit=5, warm_up=False) == []
    assert len(runner.read_rows(path)) == 12
    text = report.markdown(rows, notes, path, md)
    assert "--farms f1-m3 --budgets 0.2 --mip-limit 5" in text and "--report-only" in text
    assert "memetic" in text and "| f1-m3 |" in text
    summary = {(d["objective"], d["method"]): d for d in report.summary_rows(rows)}
    for obj in ("distance", "time", "fuel"):
        for m in ("routing", "pyvrp", "oga"):
            assert summary[(obj, m)]["ratio"] >= 1 - 1e-12
        assert summary[(obj, "routing")]["vs_routing"] == "-"
        assert summary[(obj, "pyvrp")]["vs_routing"] in ("1/0/0", "0/1/0", "0/0/1")
    assert main(["--report-only", "--csv", str(path), "--md", str(md)]) == 0
    assert md.read_text().startswith("# Peer benchmark")


def test_summary_counts_wins_and_ratios():
    def row(farm, obj, method, budget, value, bound=None):
        return {"farm": farm, "objective": obj, "method": method, "budget": budget, "value": value,
                "bound": bound, "cpu_s": 1.0, "wall_s": 1.0, "load1": 1.0, "lines": 10, "machines": 3,
                "status": "feasible"}

    rows = [row("f1-m3", "time", "routing", 1.0, 110.0), row("f1-m3", "time", "pyvrp", 1.0, 100.0),
            row("f1-m3", "time", "oga", None, 120.0), row("f1-m3", "time", "mip", 60.0, 105.0, 80.0),
            row("f2-m3", "time", "routing", 1.0, 200.0), row("f2-m3", "time", "pyvrp", 1.0, 200.0),
            row("f2-m3", "time", "oga", None, 190.0)]
    s = {d["method"]: d for d in report.summary_rows(rows)}
    assert s["pyvrp"]["vs_routing"] == "1/1/0" and s["routing"]["vs_pyvrp"] == "0/1/1"
    assert s["oga"]["vs_routing"] == "1/0/1"
    # best: 100 on f1 (pyvrp), 190 on f2 (oga)
    assert s["routing"]["ratio"] == pytest.approx((1.1 + 200 / 190) / 2)
    assert s["pyvrp"]["gap"] == pytest.approx(0.2) and s["pyvrp"]["n_bound"] == 1


def test_scaling_takes_instances_from_a_callable(tmp_path):
    path = tmp_path / "scaling.csv"

    def make(lines, seed):
        return generate_instance(lines=lines, machines=2, seed=seed)

    rows = scaling.run_scaling(make, lines=[4], budgets=[0.1], methods=["routing", "pyvrp"], objectives=["distance"],
                          path=path)
    assert [(r["lines"], r["method"]) for r in rows] == [(4, "routing"), (4, "pyvrp")]
    assert all(r["first_plan_s"] is not None and r["first_plan_s"] <= r["wall_s"] for r in rows)
    assert len(scaling.run_scaling(make, lines=[4], budgets=[0.1], methods=["routing", "pyvrp"],
                              objectives=["distance"], path=path)) == 2  # resumed: nothing new
    table = scaling.scaling_markdown(rows)
    assert "value after 0.1 s" in table and "|     4 |        2 | distance  | pyvrp" in table
