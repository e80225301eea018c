"""reports.benchmarks.bench_routing: the report's ratios and reproducing command come from the CSV rows."""

from __future__ import annotations

import csv

import pytest

from reports.benchmarks.bench_routing import FIELDS, grid_command, read_rows, summarise, write_markdown


def _rows() -> list[dict]:
    rows = []
    for farm, f, lines, oga, r1, bound in (("farm-f1-m3-s0", 1, 40, 100.0, 90.0, 80.0),
                                          ("farm-f2-m3-s0", 2, 35, 200.0, 220.0, None)):
        base = {"farm": farm, "fields": f, "machines": 3, "lines": lines, "objective": "time"}
        rows.append({**base, "method": "routing-1s", "time_limit": 1.0, "value": r1, "runtime_s": 1.0,
                     "status": "feasible"})
        rows.append({**base, "method": "oga", "time_limit": None, "value": oga, "runtime_s": 2.0,
                     "status": "heuristic"})
        rows.append({**base, "method": "mip", "time_limit": 20.0, "value": r1, "runtime_s": 20.0,
                     "status": "time_limit", "bound": bound})
    return rows


def test_summary_ratios_and_command(tmp_path):
    path = tmp_path / "b.csv"
    with open(path, "w", newline="") as fh:  # the benchmark's CSV layout: FIELDS, None as an empty cell
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        w.writerows({k: ("" if r.get(k) is None else r.get(k)) for k in FIELDS} for r in _rows())
    rows = read_rows(path)
    assert len(rows) == 6 and set(rows[0]) == set(FIELDS)
    summary, detail = summarise(rows)
    line = next(x for x in summary.splitlines() if "routing-1s" in x)
    cells = [c.strip() for c in line.strip("|").split("|")]
    # mean of 90/100 and 220/200; value / bound only where a bound exists (90/80)
    assert float(cells[3]) == pytest.approx((0.9 + 1.1) / 2, abs=1e-4)
    assert cells[6] == "1/0/1"
    assert float(cells[7]) == pytest.approx(90 / 80, abs=1e-3) and cells[8] == "1"
    cmd, mip, seed = grid_command(rows)
    assert "--fields 1,2 --machines 3 --seed 0 --objectives time --limits 1" in cmd
    assert mip == "20" and seed == "0"
    md = tmp_path / "b.md"
    write_markdown(rows, md)
    assert cmd in md.read_text() and "farm-f2-m3-s0" in md.read_text()
