"""reports.studies.warm_start: the worker on a tiny farm, the report generated from the CSV."""

from __future__ import annotations

import json
import math

import pytest

from models.brute import solve_brute
from reports.campaign import read_rows, run_campaign
from reports.studies import warm_start as ws


@pytest.fixture(scope="module")
def tiny_rows(tmp_path_factory):
    """A campaign of two tiny farms x one objective, tiny budgets, in this process."""
    tasks = ws.make_tasks(mid=((6, 2, 1), (7, 2, 2)), paper=(), limits={"mip": 4.0, "routing": 0.5},
                          oga={"population": 10, "generations": 5}, objectives=("fuel",))
    csv = tmp_path_factory.mktemp("ws") / "ws.csv"
    rows = run_campaign(tasks, ws.run_task, csv, key=ws.KEY, processes=1, progress=False)
    return tasks, rows, csv


def test_rows_per_task(tiny_rows):
    tasks, rows, _ = tiny_rows
    assert not any(r.get("error") for r in rows)
    assert len(rows) == 4 * len(tasks)
    for t in tasks:
        mine = [r for r in rows if r["farm"] == t["farm"]]
        assert sorted((r["solver"], r["start"]) for r in mine) == sorted(
            (s, m) for s in ws.SOLVERS for m in ws.STARTS)


def test_values_against_the_optimum_and_the_start(tiny_rows):
    tasks, rows, _ = tiny_rows
    for t in tasks:
        inst = ws.task_instance(t)
        opt = solve_brute(inst, "fuel").values["fuel"]
        for r in (r for r in rows if r["farm"] == t["farm"]):
            assert r["n_lines"] == inst.n_lines
            assert r["value"] >= opt * (1 - 1e-9)  # no plan beats the optimum
            assert r["oga_value"] >= opt * (1 - 1e-9)
            if r["start"] == "warm":
                # a warm run is never worse than its start, and has it from the beginning
                assert r["value"] <= r["oga_value"] * (1 + 1e-12)
                assert r["reach_start_s"] is not None and r["reach_start_s"] <= r["first_plan_s"] + 1e-9
                assert r["first_plan_total_s"] == pytest.approx(r["first_plan_s"] + r["oga_s"])
            else:
                assert r["first_plan_total_s"] == r["first_plan_s"]
            if r["solver"] == "mip" and r["bound"] is not None:
                assert r["bound"] <= opt * (1 + 1e-6)
                assert r["gap"] >= 0
            if r["status"] == "optimal" and r["solver"] == "mip":
                assert r["value"] == pytest.approx(opt, rel=1e-6)
                assert r["optimal_s"] == r["runtime_s"]
            # the recorded trace ends at (or above) the returned value and never goes up
            vals = [e[2] for e in json.loads(r["progress"]) if e[1] != "incumbent"]
            assert all(b <= a for a, b in zip(vals, vals[1:]))


def test_reach_time():
    prog = [[0.5, "solution", 10.0], [1.5, "solution", 8.0], [2.0, "solution", 7.0]]
    assert ws.reach_time(prog, 9.0) == 1.5
    assert ws.reach_time(prog, 8.0) == 1.5
    assert ws.reach_time(prog, 6.9) is None
    assert ws.reach_time([], 1.0) is None


def test_markdown_is_generated_from_the_csv(tiny_rows):
    _, rows, csv = tiny_rows
    md = ws.report(read_rows(csv), "t", "cmd")
    assert md == ws.report(rows, "t", "cmd")
    summary = ws.summarise(read_rows(csv))
    mip_all = next(s for s in summary if s["solver"] == "mip" and s["objective"] == "all")
    assert mip_all["cases"] == 2
    assert math.isclose(mip_all["helped"] + mip_all["tied"] + mip_all["hurt"], 1.0)
    # a number in the table is the median computed from the CSV rows
    warm = [r for r in rows if r["solver"] == "mip" and r["start"] == "warm"]
    cold = {r["farm"]: r for r in rows if r["solver"] == "mip" and r["start"] == "cold"}
    ratios = sorted(r["value"] / cold[r["farm"]]["value"] for r in warm)
    assert mip_all["ratio"] == pytest.approx(sum(ratios) / 2)
    assert f"{mip_all['ratio']:.4f}" in md
    assert "## mip" in md and "## routing" in md


def test_summary_counts_help_and_hurt():
    def row(farm, start, value):
        return {"kind": "mid", "solver": "routing", "farm": farm, "objective": "time", "start": start,
                "value": value, "n_lines": 15, "first_plan_s": 0.1, "first_plan_total_s": 0.2,
                "reach_start_s": None, "ratio_to_oga": value / 10.0, "gap": None, "status": "feasible",
                "optimal_s": None, "oga_value": 10.0, "progress": json.dumps([[0.1, start, value]])}
    rows = [row("a", "cold", 10.0), row("a", "warm", 9.0),   # helped
            row("b", "cold", 10.0), row("b", "warm", 11.0),  # hurt
            row("c", "cold", 10.0), row("c", "warm", 10.0),  # tied
            row("d", "cold", 10.0)]                          # no pair: ignored
    s = next(s for s in ws.summarise(rows) if s["objective"] == "all")
    assert s["cases"] == 3
    assert (s["helped"], s["tied"], s["hurt"]) == pytest.approx((1 / 3, 1 / 3, 1 / 3))
    assert s["ratio"] == pytest.approx(1.0)  # median of 0.9, 1.1, 1.0
    assert s["warm_beats"] == pytest.approx(1 / 3) and s["cold_beats"] == 0.0  # only a's warm run < 10
    assert s["warm_beat_s"] == pytest.approx(0.1)


def test_beat_time():
    prog = [[0.1, "start", 10.0], [1.5, "solution", 10.0], [2.0, "solution", 9.0]]
    assert ws.beat_time(prog, 10.0) == 2.0  # equal is not better
    assert ws.beat_time(json.dumps(prog), 10.0) == 2.0  # as stored in the CSV
    assert ws.beat_time(prog, 9.0) is None


def test_search_time_skips_start_and_greedy():
    assert ws.search_time([[0.0, "greedy", 9.0, None], [2.5, "plan", 8.0, 7.0]]) == 2.5
    assert ws.search_time(json.dumps([[0.0, "start", 9.0], [0.4, "solution", 8.0]])) == 0.4
    assert ws.search_time([[0.0, "greedy", 9.0, None]]) is None
