"""The MIP benchmark: a run into a new directory writes valid rows (against brute force)."""

from __future__ import annotations

import csv

import pytest

from instances.generate.generator import generate_instance
from models.brute import solve_brute
from reports.benchmarks import bench_mip


def test_a_ladder_run_into_a_new_directory_creates_it_and_proves_the_optimum(tmp_path):
    out = tmp_path / "new" / "bench_mip_ladder.csv"
    bench_mip.run_part("ladder", out, 20.0, 1, 4)  # the smallest rung: 4 lines, 3 machines, one seed
    rows = list(csv.DictReader(out.open()))
    opt = solve_brute(generate_instance(lines=4, machines=3, seed=0), "time").value
    assert [(r["lines"], r["status"]) for r in rows] == [("4", "optimal")]
    assert float(rows[0]["value"]) == pytest.approx(opt, rel=1e-6)
