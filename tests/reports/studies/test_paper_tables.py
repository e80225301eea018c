"""reports.studies.paper_tables: task grid, a worker row, and the report's ratios."""

from __future__ import annotations

import pytest

from reports.studies.paper_tables import (
    FIELDS,
    MACHINES,
    OBJ,
    PAPER_ABLATION,
    PAPER_TABLE1,
    farm_seed,
    make_tasks,
    report,
    run_task,
)


def test_task_grid_sizes():
    quick = make_tasks(2, 2, 40200, None)
    assert len(quick) == len(FIELDS) * len(MACHINES) * 2 * 5
    full = make_tasks(300, 60, 40200, None)
    n_cells = len(FIELDS) * len(MACHINES)
    assert sum(t["method"] == "rand" for t in full) == 300 * n_cells  # 4500 farms
    assert sum(t["method"] == "oga" for t in full) == 300 * n_cells  # shared with the ablation
    assert sum(t["method"] == "ga-no-order" for t in full) == 60 * n_cells  # 900 farms
    assert len({(t["fields"], t["machines"], t["rep"], t["method"]) for t in full}) == len(full)


def test_paper_ratios_match_the_issue():
    r = {o: PAPER_TABLE1["oga", o][i] / PAPER_TABLE1["rand", o][i] for i, o in enumerate(OBJ)}
    assert r == pytest.approx({"distance": 0.372, "time": 0.702, "fuel": 0.744}, abs=5e-4)
    g = {o: PAPER_ABLATION["ga-no-order", o][i] / PAPER_ABLATION["oga", o][i] for i, o in enumerate(OBJ)}
    assert g == pytest.approx({"distance": 2.14, "time": 1.26, "fuel": 1.21}, abs=5e-3)


def test_rand_worker_rows_are_rescored():
    rows = run_task({"fields": 1, "machines": 3, "rep": 0, "method": "rand", "rand_plans": 300,
                     "rand_seconds": None})
    assert [r["objective"] for r in rows] == list(OBJ)
    from instances.generate.generator import generate_instance
    inst = generate_instance(fields=1, machines=3, seed=farm_seed(1, 3, 0))
    assert all(r["plans"] == 300 and r["seed"] == farm_seed(1, 3, 0) for r in rows)
    assert rows[0]["nodes"] == inst.n_lines + 1
    assert rows[1]["time"] > 0 and rows[2]["fuel"] > 0


def _row(method, obj, rep, s, t, c):
    return {"fields": 1, "machines": 3, "rep": rep, "method": method, "objective": obj,
            "distance": s, "time": t, "fuel": c, "runtime_s": 0.5, "plans": 40200, "nodes": 40}


def test_report_ratios_and_verdicts():
    rows = []
    for rep in range(2):
        for obj in OBJ:
            rows.append(_row("rand", obj, rep, 100.0, 100.0, 100.0))
            rows.append(_row("oga", obj, rep, 50.0, 80.0, 90.0))
            for m, f in (("oga-greedy", 1.5), ("oga-sort", 1.2), ("ga-no-order", 2.0)):
                rows.append(_row(m, obj, rep, 50.0 * f, 80.0 * f, 90.0 * f))
    md = report(rows, "T", "cmd")
    assert "| distance (s) | 0.500 | 0.372 | 2-0-0 |" in md
    assert "| time (t) | 0.800 | 0.702 | 2-0-0 |" in md
    assert "| fuel (c) | 1.500 | 1.200 | 2.000 (1.21) | 2-0-0; 2-0-0; 2-0-0 |" in md
    assert "OGA ahead of rand on every objective: **yes**" in md
    assert "on every objective, by the mean: **yes**" in md
    rows.append(_row("rand", "fuel", 2, 1.0, 1.0, 1.0))  # a farm without OGA is left out
    assert "| fuel (c) | 0.900 | 0.744 | 2-0-0 |" in report(rows, "T", "cmd")
    for obj in OBJ:  # a third farm with both methods: counted, as a tie
        rows += [_row("rand", obj, 3, 1.0, 1.0, 1.0), _row("oga", obj, 3, 1.0, 1.0, 1.0)]
    assert "| fuel (c) | 0.900 | 0.744 | 2-1-0 |" in report(rows, "T", "cmd")


def _rows(values: dict[str, list[float]]) -> list[dict]:
    """Synthetic rows: method -> per-farm values of every objective (cell 1 x 3, reps 0..n-1)."""
    return [{"fields": 1, "machines": 3, "rep": i, "method": m, "objective": o, "distance": v, "time": v,
             "fuel": v, "runtime_s": 0.1, "plans": 1, "nodes": 40}
            for m, vs in values.items() for i, v in enumerate(vs) for o in OBJ]


def test_ratio_ci_is_the_ratio_of_the_means_inside_its_interval():
    from reports.studies.paper_tables import ratio_ci

    rows = _rows({"oga": [10.0, 20.0, 30.0, 40.0], "rand": [20.0, 40.0, 60.0, 80.0]})
    farms = {(1, 3, i) for i in range(4)}
    r, lo, hi, n = ratio_ci(rows, "oga", "rand", "time", farms)
    assert (r, lo, hi, n) == (pytest.approx(0.5), pytest.approx(0.5), pytest.approx(0.5), 4)  # exact ratio
    rows = _rows({"oga": [10.0, 25.0, 30.0, 35.0], "rand": [20.0, 40.0, 60.0, 80.0]})
    r, lo, hi, n = ratio_ci(rows, "oga", "rand", "time", farms)
    assert r == pytest.approx(100 / 200) and lo <= r <= hi and hi - lo > 0
    assert ratio_ci(rows, "oga", "rand", "time", farms) == (r, lo, hi, n)  # seeded


def test_the_report_has_the_intervals_the_cells_the_extras_and_the_figure(tmp_path):
    rows = _rows({m: [10.0 + i for i in range(5)] for m in ("rand", "oga", "oga-greedy", "oga-sort", "ga-no-order",
                                                              "routing")})
    md = report(rows, "t", "cmd", figure_path=tmp_path / "fig.png")
    assert "## Ratios with 95 % confidence intervals" in md and "| OGA / rand | 1.000 [1.000, 1.000]" in md
    assert "| routing / OGA |" in md and "## Per (fields, machines)" in md and "| 1 | 3 | 5 |" in md
    assert (tmp_path / "fig.png").read_bytes()[:4] == b"\x89PNG"


def test_extras_run_on_the_first_farms_of_each_cell_with_reproducible_budgets():
    from reports.studies.paper_tables import MEMETIC_ITERATIONS, ROUTING_SOLUTIONS

    tasks = make_tasks(4, 3, 40200, None, ("routing", "memetic"), extras_per_cell=2)
    extra = [t for t in tasks if t["method"] in ("routing", "memetic")]
    assert {t["rep"] for t in extra} == {0, 1} and len(extra) == 2 * 15 * 2
    assert len([t for t in tasks if t["method"] == "oga-sort"]) == 3 * 15
    mem = next(t for t in extra if t["method"] == "memetic")
    rout = next(t for t in extra if t["method"] == "routing")
    assert mem["memetic_params"] == {"iterations": MEMETIC_ITERATIONS}
    assert rout["routing_solutions"] == ROUTING_SOLUTIONS
    small = {**mem, "memetic_params": {"iterations": 20}}
    rows = run_task(small)
    assert [r["objective"] for r in rows] == ["distance", "time", "fuel"]
    assert all(r["plans"] == 20 and r["compiled"] in (True, False) for r in rows)
    assert [r["distance"] for r in run_task(small)] == [r["distance"] for r in rows]  # seeded: the same plans
