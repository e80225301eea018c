"""reports.studies.external_carp: the classic CARP study (total cost = idle + required cost) and its section."""

from __future__ import annotations

from pathlib import Path

from instances.formats.carp import load_carp
from reports.campaign import read_rows
from reports.studies import external_carp
from tests.helpers import CARP


def _data(tmp_path: Path) -> Path:
    data = tmp_path / "external"
    (data / "carp_kshs").mkdir(parents=True)
    (data / "carp_gdb").mkdir(parents=True)
    (data / "carp_kshs" / "kshs1.dat").write_text((CARP / "kshs1.dat").read_text())
    (data / "carp_gdb" / "gdb1.dat").write_text((CARP / "gdb1.dat").read_text())
    (data / "known_values.csv").write_text(
        "family,instance,problem,k,value,status,source\n"
        "kshs,kshs1,URPP_deadhead,1,912,optimal,x\n"
        "kshs,kshs1,CARP_total_cost,,14661,optimal,x\n"
        "gdb,gdb1,CARP_total_cost,,316,optimal,x\n")
    return data


def test_pipeline_rows_are_valid_carp_costs_and_the_section_keeps_the_rest(tmp_path: Path) -> None:
    data = _data(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / "external.md").write_text("# External\n\nthe uncapacitated part\n")
    assert external_carp.main(["--data", str(data), "--families", "gdb,kshs", "--time-limit", "1",
                               "--bound-time-limit", "5", "--out", str(out), "--processes", "1"]) == 0
    rows = {r["instance"]: r for r in read_rows(out / "external_carp.csv")}
    assert set(rows) == {"gdb1", "kshs1"}
    for name, known in (("gdb1", 316.0), ("kshs1", 14661.0)):
        r = rows[name]
        assert r["required_cost"] == load_carp(data / f"carp_{r['family']}" / f"{name}.dat").required_cost
        assert r["ours"] == r["idle"] + r["required_cost"]
        assert r["ours"] >= known - 1e-6  # the known value is the optimum: no valid plan is below it
        assert r["known"] == known and r["known_status"] == "optimal" and r["set"] == r["family"]
        assert r["bound_converged"] is True and r["bound"] <= known + 1e-6  # a valid lower bound
        assert r["trips"] >= 1 and r["capacity"] > 0
    assert rows["gdb1"]["required_cost"] == 252.0
    md = (out / "external.md").read_text()
    assert md.startswith("# External\n\nthe uncapacitated part\n")
    assert md.count(external_carp.BEGIN) == 1 and "### Budget 1 s per instance, seed 1" in md
    assert "these rows ran at 1 s" in md and "| gdb: mean root gap of the bound <= 2 % |" in md
    # rebuilding replaces the section, and keeps what follows it
    (out / "external.md").write_text(md + "\n## Later section\n")
    assert external_carp.main(["--data", str(data), "--markdown-only", "--out", str(out)]) == 0
    again = (out / "external.md").read_text()
    assert again.count(external_carp.BEGIN) == 1 and again.endswith("## Later section\n")


def _row(name: str, s: str, known: float, ours: float, status: str = "optimal", bound: float | None = None) -> dict:
    fam = "beullens" if s in "CDEF" else s
    return {"instance": name, "time_limit": 5.0, "seed": 1, "set": s, "family": fam, "lines": 10, "capacity": 5.0,
            "required_cost": 100.0, "known": known, "known_status": status, "ours": ours,
            "reached": ours <= known, "gap": (ours - known) / known, "time_to_best_s": 1.0,
            "bound": bound, "bound_converged": bound is not None, "bound_time_limit": 2.0,
            "bound_gap": None if bound is None else (known - bound) / known, "load_avg_1m": 2.0}


def test_section_counts_and_targets() -> None:
    rows = [_row("gdb1", "gdb", 316, 316, bound=310), _row("gdb2", "gdb", 339, 340, bound=339),
            _row("C01", "C", 1000, 1000), _row("C02", "C", 1000, 1020), _row("E01", "E", 4910, 4910, "best_known")]
    text = "\n".join(external_carp.section(rows, "cmd"))
    # gdb: 2 instances, 2 optima, 1 reached; gaps 0 and 1/339; bound gaps 6/316 and 0
    assert "| gdb | 2 | 2 | 1 | 1 | 0.147 | 0.29 | 1.0 | 1.0 | 2 of 2 | 0.95 | 1.90 | 2.0 |" in text
    assert "| C | 2 | 2 | 1 | 1 | 1.000 | 2.00 |" in text
    assert "| E | 1 | 0 | 1 | 0 | 0.000 | 0.00 |" in text
    assert "| gdb: the proven optimum reached on every instance | 1 of 2 | **not met** |" in text
    # Beullens over C and E: mean gap (0 + 2 + 0) / 3 %, max 2 %, 1 of the 2 proven optima reached
    assert "| Beullens: mean gap <= 0.1 % | 0.667 % | **not met** |" in text
    assert "| Beullens: >= 85 of 91 proven values reached | 1 of 2 | **not met** |" in text
    assert "| gdb: mean root gap of the bound <= 2 % | 0.95 % | met |" in text
