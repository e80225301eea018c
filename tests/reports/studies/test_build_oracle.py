"""reports.studies.build_oracle: the worker on one farm, which runs make the manifest, stale farms refused."""

from __future__ import annotations

import pytest

from instances.errors import EdvrpError
from instances.formats.io import save_matrix
from instances.oracle.crop import small_farm
from instances.oracle.suite import farm_specs
from reports.studies import build_oracle as bo


def _run(farm, obj, status="optimal", value=10.0, brute=None):
    return {"farm": farm, "objective": obj, "mip_status": status, "mip_value": value, "mip_bound": value,
            "mip_time_s": 1.0, "brute_value": brute, "routes": "[[[1,0]]]", "error": None}


def test_manifest_keeps_only_proven_and_brute_consistent():
    specs = farm_specs()[:2]
    a, b = specs[0]["name"], specs[1]["name"]
    for s in specs:
        s["file"] = f"farms/{s['name']}.json"
    runs = [_run(b, "time"), _run(a, "fuel", brute=10.0), _run(a, "distance", status="time_limit"),
            _run(a, "time", brute=10.5), _run(b, "distance"), {**_run(b, "fuel"), "error": "boom"},
            _run("not-in-suite", "time")]
    rows = bo.manifest_rows(runs, specs)
    assert [(r["farm"], r["objective"], r["proven_by"]) for r in rows] == [
        (a, "fuel", "mip+brute"), (b, "distance", "mip"), (b, "time", "mip")]


def _tiny_task(tmp_path, objective: str):
    """A 6-line farm written as the oracle's farms are, and its worker task."""
    inst = small_farm(2, 6, 2, seed=5)
    (tmp_path / "farms").mkdir()
    save_matrix(inst, tmp_path / "farms" / "x.json")
    return inst, {"farm": inst.name, "objective": objective, "file": "farms/x.json", "dir": str(tmp_path),
                  "time_limit": 60.0}


def test_worker_proves_a_tiny_farm(tmp_path):
    _, task = _tiny_task(tmp_path, "fuel")
    (row,) = bo.solve_task(task)
    assert row["mip_status"] == "optimal"
    assert row["mip_value"] == pytest.approx(row["brute_value"], rel=1e-6)
    assert row["start_value"] >= row["mip_value"] - 1e-9
    assert sum(len(r) for r in row["routes"]) == 6


def test_worker_proves_a_tiny_makespan_with_the_certifier(tmp_path):
    """Makespan: certify_plan from OGA's and the memetic plans; the prover is the bound that won."""
    inst, task = _tiny_task(tmp_path, "time")
    (row,) = bo.solve_task(task)
    assert row["mip_status"] == "optimal" and row["prover"] in ("colgen", "branch-and-price", "mip")
    assert row["mip_value"] == pytest.approx(row["brute_value"], rel=1e-6)
    assert row["mip_bound"] <= row["mip_value"] * (1 + 1e-9)
    (man,) = bo.manifest_rows([{**row, "mip_time_s": row["mip_time_s"]}],
                              [{"name": inst.name, "file": "farms/x.json", "lines": 6, "fields": 2, "machines": 2,
                                "seed": 5}])
    assert man["proven_by"] == f"{row['prover']}+brute"


def test_stale_farm_is_refused(tmp_path):
    spec = farm_specs()[0]
    (tmp_path / "farms").mkdir()
    other = small_farm(spec["fields"], spec["lines"], spec["machines"], spec["seed"] + 1)
    save_matrix(other, tmp_path / "farms" / f"{spec['name']}.json")
    with pytest.raises(EdvrpError, match="--fresh"):
        bo.write_farms(tmp_path)


def test_drop_unproven_keeps_only_optimal_rows(tmp_path):
    from reports.campaign import read_rows

    path = tmp_path / "runs.csv"
    path.write_text("farm,objective,mip_status,mip_value\n"
                    "a,time,optimal,1.5\n"
                    "a,fuel,time_limit,2.0\n"
                    "b,time,optimal,3.25\n"
                    "b,fuel,error,\n")
    assert bo.drop_unproven(path) == 2
    assert [(r["farm"], r["objective"], r["mip_value"]) for r in read_rows(path)] == [
        ("a", "time", 1.5), ("b", "time", 3.25)]
    assert bo.drop_unproven(tmp_path / "missing.csv") == 0
