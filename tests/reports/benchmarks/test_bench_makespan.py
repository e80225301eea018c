"""The certified-makespan benchmark: one row on a tiny farm against brute force, and the report from it."""

from __future__ import annotations

import csv

import pytest

from instances.generate.generator import generate_instance
from models.brute import solve_brute
from reports.benchmarks import bench_makespan as bm


@pytest.mark.slow
def test_a_ladder_row_is_a_valid_certificate_and_the_report_reads_it(tmp_path):
    inst = generate_instance(lines=6, machines=3, seed=0)
    opt = solve_brute(inst, "time").value
    row = bm._certify_row("ladder", "N6s0", 1, 3, 0, inst, 30.0, 1.0)
    assert set(row) == set(bm.COLUMNS)
    assert row["bound"] <= opt * (1 + 1e-9) and row["value"] >= opt * (1 - 1e-9)
    assert row["status"] == "optimal" and row["value"] == pytest.approx(opt, rel=1e-6)
    assert row["bound_source"] in ("colgen", "branch-and-price", "mip", "combinatorial")
    assert row["colgen_bound"] is not None and row["colgen_bound"] <= opt * (1 + 1e-9)
    with (tmp_path / "bench_makespan_ladder.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, bm.COLUMNS)
        w.writeheader()
        w.writerow(row)
    text = bm.report(tmp_path, tmp_path / "bench_makespan.md")
    assert "| 6 | 1 / 1 |" in text and "up to **6** lines" in text


def test_a_run_into_a_new_directory_creates_it_and_its_rows_are_valid(tmp_path):
    # the smallest ladder rung (4 lines, 3 machines, one seed) into a directory that does not exist yet
    out = tmp_path / "new" / "bench_makespan_ladder.csv"
    bm.run_part("ladder", out, 20.0, 0.2, 1, 4, None)
    rows = list(csv.DictReader(out.open()))
    opt = solve_brute(generate_instance(lines=4, machines=3, seed=0), "time").value
    assert [r["name"] for r in rows] == ["N4s0"]
    assert float(rows[0]["bound"]) <= opt * (1 + 1e-9) <= float(rows[0]["value"]) * (1 + 2e-9)
