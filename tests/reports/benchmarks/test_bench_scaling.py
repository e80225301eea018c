"""reports.benchmarks.bench_scaling: the table's gaps to routing, the machine rule, and one real run."""

from __future__ import annotations

import pytest

from reports.benchmarks.bench_scaling import Farm, Run, machines_for, main, table


def _run(method: str, value: float | None, limit: float = 1.0, objective: str = "time") -> Run:
    farm = Farm(20, 442, 10, 0.5, 7.8, "x.npz")
    return Run(farm, method, objective, limit, 2.0, 1.5, 0.3, 0.9, value, "time_limit", 900.0)


def test_table_gives_memetic_against_routing_on_the_same_farm_objective_and_limit():
    rows = table([_run("memetic", 95.0), _run("routing", 100.0), _run("memetic", 120.0, limit=10.0),
                  _run("memetic", None, objective="distance")])
    assert rows[2].split(" | ")[11] == "-5.0 %"
    assert rows[3].split(" | ")[11] == ""  # routing's own row
    assert rows[4].split(" | ")[11] == ""  # no routing run at 10 s
    assert rows[5].split(" | ")[10] == "-"  # no value
    assert rows[2].startswith("| 20 | 442 | 10 | memetic | time | 1 | 2.00 | 1.50 | 0.30 | 0.90 | 95.0 |")


def test_machines_rule():
    assert [machines_for(f, "auto") for f in (2, 20, 21, 80)] == [10, 10, 20, 20]
    assert machines_for(80, "7") == 7


@pytest.mark.slow
def test_one_small_run_end_to_end(tmp_path):
    """A 1-field farm, the memetic search for 0.3 s in a fresh process: a valid plan's value in the report."""
    from instances.generate.generator import generate_instance

    md = tmp_path / "scaling.md"
    main(["--fields", "1", "--machines", "2", "--methods", "memetic", "--objectives", "distance", "--limits", "0.3",
          "--out", str(tmp_path), "--markdown", str(md)])
    text = md.read_text()
    lines = generate_instance(fields=1, machines=2, seed=0, size="large").n_lines
    row = next(r for r in text.splitlines() if r.startswith("| 1 | ") and "memetic" in r)
    cells = row.split(" | ")
    assert cells[1] == str(lines) and cells[3] == "memetic" and float(cells[10]) > 0
    assert (tmp_path / "farm-fL1-m2-s0.npz").exists() and "bench_scaling --fields 1" in text
