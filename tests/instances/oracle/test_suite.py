"""The regression oracle (instances/oracle/suite.py and instances/oracle/data/): the suite, its stored optima.

Default: every stored plan scores its optimum and passes the validator, brute
force agrees where L <= 8, the MIP re-proves the fastest few optima per
objective, the manifest round-trips, and :func:`gaps_against` scores any solve
function against the optima. Slow: the MIP re-proves every optimum. OGA's
tolerance on the suite is checked in tests/reports/studies/test_oracle_tolerance.py.
"""

from __future__ import annotations

import json

import pytest

from instances.evaluate import evaluate
from instances.formats.io import load_instance
from instances.objectives import OBJECTIVES
from instances.oracle.suite import ORACLE_DIR, SUITE, farm_specs, gaps_against, read_manifest, write_manifest
from instances.result import Status
from instances.solution import Solution
from instances.stopping import Deadline
from instances.validate import validate

ROWS = read_manifest()
FAST_MIP = {"distance": 3, "fuel": 3, "time": 2}  # the fastest n stored solves per objective


def _inst(row):
    return load_instance(ORACLE_DIR / row["file"])


def _ids(rows):
    return [f"{r['farm']}-{r['objective']}" for r in rows]


def test_suite_shape():
    specs = farm_specs()
    assert len(specs) == len(SUITE) >= 30
    for s in specs:
        assert 6 <= s["lines"] <= 20 and 1 <= s["fields"] <= 4 and 2 <= s["machines"] <= 4
        inst = load_instance(ORACLE_DIR / "farms" / f"{s['name']}.json")
        assert (inst.n_lines, inst.n_machines) == (s["lines"], s["machines"])
        assert len(set(inst.line_field[1:].tolist())) == s["fields"]
    # every objective has proven optima, makespan included
    for obj in OBJECTIVES:
        assert sum(r["objective"] == obj for r in ROWS) >= 15, obj
    provers = ("mip", "colgen", "branch-and-price")
    assert all(r["proven_by"].removesuffix("+brute") in provers for r in ROWS)
    assert all(r["proven_by"].endswith("+brute") == (r["lines"] <= 8) for r in ROWS)
    assert all(r["proven_by"].startswith("mip") for r in ROWS if r["objective"] != "time")


def test_stored_plans_score_their_optimum():
    for r in ROWS:
        inst = _inst(r)
        sol = Solution(r["routes"])
        validate(inst, sol)
        assert evaluate(inst, sol).value(r["objective"]) == pytest.approx(r["optimum"], rel=1e-12)
        if r["bound"] is not None:
            assert r["bound"] <= r["optimum"] * (1 + 1e-6)


def test_brute_force_agrees_where_small():
    from models.brute import solve_brute

    small = [r for r in ROWS if r["lines"] <= 8]
    assert len(small) >= 30
    for r in small:
        inst = _inst(r)
        assert evaluate(inst, solve_brute(inst, r["objective"]).solution).value(r["objective"]) == pytest.approx(
            r["optimum"], rel=1e-6), r["farm"]


def _fastest(obj, n):
    # the MIP's own fastest proofs: a pair proven in 0.6 s by the column-generation bound took the MIP alone 36 s
    return sorted((r for r in ROWS if r["objective"] == obj and r["proven_by"].startswith("mip")),
                  key=lambda r: r["solve_time_s"])[:n]


def _mip_reproduces(r, time_limit):
    from models.mip import solve_mip

    inst = _inst(r)
    res = solve_mip(inst, r["objective"], deadline=Deadline(time_limit))  # no warm start: on its own
    assert res.status == Status.OPTIMAL, (r["farm"], r["objective"], res.status)
    assert evaluate(inst, res.solution).value(r["objective"]) == pytest.approx(r["optimum"], rel=1e-6)


FAST_ROWS = [r for obj, n in FAST_MIP.items() for r in _fastest(obj, n)]


@pytest.mark.parametrize("row", FAST_ROWS, ids=_ids(FAST_ROWS))
def test_mip_reproduces_optimum_fast_subset(row):
    _mip_reproduces(row, time_limit=120)


@pytest.mark.slow
@pytest.mark.parametrize("row", ROWS, ids=_ids(ROWS))
def test_mip_reproduces_every_optimum(row):
    _mip_reproduces(row, time_limit=4 * row["solve_time_s"] + 60)


def test_manifest_round_trip(tmp_path):
    rows = [{"farm": "f", "file": "farms/f.json", "objective": "time", "optimum": 1.0 / 3, "proven_by": "mip",
             "solve_time_s": 2.5, "bound": 1.0 / 3, "lines": 6, "fields": 1, "machines": 2, "seed": 100,
             "routes": json.dumps([[[1, 0], [2, 1]], []])}]
    write_manifest(tmp_path / "m.csv", rows)
    (back,) = read_manifest(tmp_path / "m.csv")
    assert back["optimum"] == 1.0 / 3 and back["routes"] == (((1, 0), (2, 1)), ())
    assert back["lines"] == 6 and back["proven_by"] == "mip"


def test_gaps_against_scores_any_solve_function():
    rows = [r for r in ROWS if r["lines"] <= 7][:6]
    # the stored optimal plans themselves: gap 0; a Result or a Solution is accepted
    exact = gaps_against(lambda inst, obj: next(Solution(r["routes"]) for r in rows
                                                if r["objective"] == obj and inst.name == _inst(r).name), rows)
    assert [(g["farm"], g["objective"]) for g in exact] == [(r["farm"], r["objective"]) for r in rows]
    assert all(g["gap"] == pytest.approx(0.0, abs=1e-12) for g in exact)

    from heuristics.simple import simple_plan
    from models.brute import solve_brute

    brute = gaps_against(lambda inst, obj: solve_brute(inst, obj), rows)
    assert all(g["gap"] == pytest.approx(0.0, abs=1e-6) for g in brute)
    simple = gaps_against(lambda inst, obj: simple_plan(inst), rows, objectives=("time",))
    assert [g["objective"] for g in simple] == ["time"] * sum(r["objective"] == "time" for r in rows)
    for g in simple:
        assert g["value"] >= g["optimum"] * (1 - 1e-9)
        assert g["gap"] == pytest.approx((g["value"] - g["optimum"]) / g["value"])


def test_memetic_finds_the_proven_optima():
    """The memetic search at a small fixed budget (20 offspring, population 8, seed 0): measured
    93 of 93 pairs at the proven optimum (within 1e-6); the test allows 3 misses of at most 0.5 %."""
    from heuristics.memetic import MemeticParams, solve_memetic

    params = MemeticParams(iterations=20, population=8, offspring=8)
    misses = []
    for r in ROWS:
        res = solve_memetic(_inst(r), r["objective"], params, seed=0)
        gap = res.value / r["optimum"] - 1
        assert gap >= -1e-9, (r["farm"], r["objective"])  # never below a proven optimum
        if gap > 1e-6:
            misses.append((r["farm"], r["objective"], gap))
    assert len(misses) <= 3 and all(g <= 0.005 for *_, g in misses), misses
