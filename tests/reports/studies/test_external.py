"""reports.studies.external: the independent matching check, the makespan bounds, the pipeline.

(The split of a tour across identical machines is instances.plans.construct.split_tour:
tests/instances/plans/test_construct.py.)
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from instances.evaluate import evaluate
from instances.formats.carp import load_carp, read_carp
from instances.validate import validate
from models.brute import solve_brute
from reports.campaign import read_rows
from reports.studies import external
from tests.helpers import CARP

DATA = CARP


@pytest.mark.parametrize("name,known", [("gdb1", 42.0), ("kshs1", 912.0), ("E25", 390.0)])
def test_matching_check_reproduces_known_deadhead(name: str, known: float) -> None:
    assert external.matching_deadhead(read_carp(DATA / f"{name}.dat")) == known


@pytest.mark.parametrize("name,known", [("gdb1", 42.0), ("kshs1", 912.0), ("E25", 390.0)])
def test_postman_plan_reaches_known_deadhead(name: str, known: float) -> None:
    inst = read_carp(DATA / f"{name}.dat")
    plan = external.postman_plan(inst)
    validate(inst, plan)  # every line exactly once, one machine
    assert evaluate(inst, plan).values["distance"] == known


def test_postman_plan_refuses_disconnected_lines() -> None:
    import dataclasses

    data = load_carp(DATA / "E25.dat")
    inst = data.to_instance()
    meta = dict(inst.meta, carp=dict(inst.meta["carp"], depot_vertex=99))  # a depot no line touches
    with pytest.raises(ValueError, match="not connected"):
        external.postman_plan(dataclasses.replace(inst, meta=meta))


def _tiny_carp(machines: int):
    import dataclasses

    data = load_carp(DATA / "kshs1.dat")
    sub = dataclasses.replace(data, required=data.required[:7], deadhead=data.required[7:])
    return sub.to_instance(machines)


def test_makespan_bounds_are_valid_on_a_tiny_carp_instance() -> None:
    one, two = _tiny_carp(1), _tiny_carp(2)
    s_opt = solve_brute(one, "distance").values["distance"]
    t_opt = solve_brute(two, "time").values["time"]
    trip = external.trip_bound(two)
    mean = math.ceil((s_opt + two.line_length.sum()) / 2)
    assert trip <= t_opt and mean <= t_opt


def test_trip_bound_is_the_farthest_lines_round_trip() -> None:
    two = _tiny_carp(2)
    # trip: the farthest line alone, entered at its better end (unit speeds: metres = seconds)
    d, L = two.distance, two.n_lines
    by_line = [min(d[0, i, 0, 0] + d[i, 0, 1, 0], d[0, i, 0, 1] + d[i, 0, 0, 0]) + two.line_length[i]
               for i in range(1, L + 1)]
    assert external.trip_bound(two) == max(by_line)


def test_distance_worker_row() -> None:
    row, = external.distance_worker({"part": "distance", "instance": "kshs1", "k": 1, "family": "kshs",
                                     "file": str(DATA / "kshs1.dat"), "time_limit": 30, "known": 912.0})
    assert row["ours"] == 912.0 and row["matching"] == 912.0 and row["proven"] is True
    assert row["status"] == "optimal" and math.ceil(row["bound"] - 1e-6) == 912


def test_pipeline_writes_csvs_and_markdown(tmp_path: Path, monkeypatch) -> None:
    data = tmp_path / "external"
    (data / "carp_kshs").mkdir(parents=True)
    (data / "carp_kshs" / "kshs1.dat").write_text((DATA / "kshs1.dat").read_text())
    (data / "known_values.csv").write_text(
        "family,instance,problem,k,value,status,source\n"
        "kshs,kshs1,URPP_deadhead,1,912,optimal,x\n"
        "kshs,kshs1,MinMax_makespan,2,4809,lower_bound,x\n")
    out = tmp_path / "out"
    out.mkdir()
    assert external.main(["--data", str(data), "--families", "kshs", "--ks", "2", "--time-limit", "30",
                          "--makespan-time-limit", "3", "--out", str(out), "--processes", "1"]) == 0
    dist = read_rows(out / "external_distance.csv")
    mk = read_rows(out / "external_makespan.csv")
    assert [r["instance"] for r in dist] == ["kshs1"] and dist[0]["proven"] is True
    assert [(r["instance"], r["k"]) for r in mk] == [("kshs1", 2)]
    assert mk[0]["bound"] >= 4809 and mk[0]["ours"] <= mk[0]["warm_start"]
    md = (out / "external.md").read_text()
    assert "| kshs1 | 15 | 912 | 912 | 912 | 912 | 912 | optimal | yes | yes | yes |" in md
    assert "| kshs | 1 | 1 | 1 | 1 | 1 | 1 | 1 | 1 |" in md


def test_retry_reruns_only_the_unproven(tmp_path: Path) -> None:
    data = tmp_path / "external"
    (data / "carp_kshs").mkdir(parents=True)
    for name in ("kshs1", "kshs2"):
        (data / "carp_kshs" / f"{name}.dat").write_text((DATA / "kshs1.dat").read_text().replace("kshs1", name))
    (data / "known_values.csv").write_text(
        "family,instance,problem,k,value,status,source\n"
        "kshs,kshs1,URPP_deadhead,1,912,optimal,x\nkshs,kshs2,URPP_deadhead,1,912,optimal,x\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / "external_distance.csv").write_text(
        "part,instance,k,family,lines,known,matching,ours,bound,status,proven,time_s\n"
        "distance,kshs1,1,kshs,15,912.0,912.0,1000.0,900.0,time_limit,False,1.0\n"
        "distance,kshs2,1,kshs,15,912.0,912.0,912.0,912.0,optimal,True,1.0\n")
    assert external.main(["--data", str(data), "--families", "kshs", "--part", "retry", "--retry-time-limit", "30",
                          "--retry-start", "postman",
                          "--out", str(out), "--processes", "1"]) == 0
    rows = read_rows(out / "external_distance_retry.csv")
    assert [(r["part"], r["instance"], r["time_limit"]) for r in rows] == [("retry", "kshs1", 30)]
    assert rows[0]["proven"] is True and rows[0]["ours"] == 912.0 and rows[0]["start"] == "postman"
    md = (out / "external.md").read_text()
    assert "| kshs1 | 15 | 912 | postman | 912 | 912 | optimal | yes |" in md
    assert "| kshs | 2 | 1 | 2 | 2 |" in md  # values, first run, first run or retry, within 120 s


def test_makespan_section_refreshes_the_mean_bound_from_a_better_distance_bound() -> None:
    row = {"part": "makespan", "instance": "gdb9", "k": 2, "lines": 51, "known_lb": 124.0, "warm_start": 139.0,
           "ours": 139.0, "mip_bound": None, "trip_bound": 37, "mean_bound": 121, "bound": 121, "status": "time_limit",
           "proven": False, "time_s": 30.0, "cpu_s": 9.0, "time_limit": 30.0}
    # W = 219 and s_LB = 28 (instead of 22): ceil((28 + 219) / 2) = 124
    md = "\n".join(external.makespan_section([row], {"gdb9": 28}, {"gdb9": 219.0}))
    assert "| gdb9 | 2 | 51 | 124 | 139 | 139 |  | 37 | 124 | 124 | yes | no | time_limit | no |" in md
    md_old = "\n".join(external.makespan_section([row]))
    assert "| gdb9 | 2 | 51 | 124 | 139 | 139 |  | 37 | 121 | 121 | no | no | time_limit | no |" in md_old


def test_makespan_certify_worker_proves_kshs1_with_three_machines_and_the_report_shows_it(tmp_path: Path) -> None:
    dist, = external.distance_worker({"part": "distance", "instance": "kshs1", "k": 1, "family": "kshs",
                                      "file": str(DATA / "kshs1.dat"), "time_limit": 30, "known": 912.0})
    task = {"part": "makespan-certify", "instance": "kshs1", "k": 3, "family": "kshs", "file": str(DATA / "kshs1.dat"),
            "time_limit": 30.0, "known": 3528.0, "route": dist["route"], "distance_bound": dist["bound"],
            "start_seconds": 3.0}
    row, = external.makespan_certify_worker(task)
    inst = read_carp(DATA / "kshs1.dat", 3)
    # the bound is valid: never above a plan, and at least their closed-form lower bound
    assert row["ours"] <= row["warm_start"] and row["bound"] <= row["ours"] + 1e-9
    assert row["bound"] >= row["known_lb"] and row["bound"] >= max(row["trip_bound"], row["mean_bound"])
    assert row["proven"] is True and row["bound_source"] in ("colgen", "branch-and-price", "mip")
    assert row["ours"] >= external.trip_bound(inst) - 1e-9
    lines = external.makespan_certify_section([{**task, **row}], [{**task, "part": "makespan", "ours": 4677.0,
                                                                    "bound": 3528.0}])
    text = "\n".join(lines)
    assert "Tasks run: 1; proven optimal in 1" in text and "MIP-only on the same tasks: 24.6 %" in text
    assert "Fleet sizes run: K = 3 (1 of 1 proven)" in text and "not at equal time" not in text
    # MIP-only rows at another limit than the certified ones: the section says the columns are not at equal time
    text = "\n".join(external.makespan_certify_section(
        [{**task, **row}], [{**task, "part": "makespan", "ours": 4677.0, "bound": 3528.0, "time_limit": 10.0}]))
    assert "run at 10 s (not at equal time with the 30 s here)" in text
