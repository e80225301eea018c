"""The regression oracle (instances/data/oracle/): stored optima and OGA's tolerance.

Default: every stored plan scores its optimum and passes the validator, brute
force agrees where L <= 8, the MIP re-proves the fastest few optima per
objective, and OGA (the tolerance file's ``default`` configuration, fixed seed)
stays within the committed mean/max gap per objective. Slow: the MIP re-proves
every optimum, and OGA's paper configuration stays within its tolerance.
"""

from __future__ import annotations

import pytest

from instances.evaluate import evaluate
from instances.io import load_instance
from instances.solution import Solution
from instances.validate import validate
from reports.build_oracle import OBJECTIVES, ORACLE_DIR, SUITE, farm_specs, read_manifest
from reports.oracle_tolerance import load_tolerance, oga_gaps, summarise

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
    assert all(r["proven_by"] in ("mip", "mip+brute") for r in ROWS)
    assert all((r["proven_by"] == "mip+brute") == (r["lines"] <= 8) for r in ROWS)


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
        assert evaluate(inst, solve_brute(inst, r["objective"])).value(r["objective"]) == pytest.approx(
            r["optimum"], rel=1e-6), r["farm"]


def _fastest(obj, n):
    return sorted((r for r in ROWS if r["objective"] == obj), key=lambda r: r["solve_time_s"])[:n]


def _mip_reproduces(r, time_limit):
    from models.mip_solve import solve_mip

    inst = _inst(r)
    sol = solve_mip(inst, r["objective"], time_limit=time_limit)  # no warm start: on its own
    assert sol.extra["status"] == "optimal", (r["farm"], r["objective"], sol.extra["status"])
    assert evaluate(inst, sol).value(r["objective"]) == pytest.approx(r["optimum"], rel=1e-6)


FAST_ROWS = [r for obj, n in FAST_MIP.items() for r in _fastest(obj, n)]


@pytest.mark.parametrize("row", FAST_ROWS, ids=_ids(FAST_ROWS))
def test_mip_reproduces_optimum_fast_subset(row):
    _mip_reproduces(row, time_limit=120)


@pytest.mark.slow
@pytest.mark.parametrize("row", ROWS, ids=_ids(ROWS))
def test_mip_reproduces_every_optimum(row):
    _mip_reproduces(row, time_limit=4 * row["solve_time_s"] + 60)


def _within_tolerance(config):
    tol = load_tolerance()["configs"][config]
    got = summarise(oga_gaps(config))
    assert set(got) == set(OBJECTIVES)
    for obj, s in got.items():
        lim = tol["objectives"][obj]
        assert s["runs"] == lim["runs"], obj  # same suite as when the tolerance was measured
        assert s["mean"] <= lim["mean_tolerance"], (config, obj, s["mean"], lim["mean_tolerance"])
        assert s["max"] <= lim["max_tolerance"], (config, obj, s["max"], lim["max_tolerance"])


def test_oga_gap_within_tolerance_default_config():
    _within_tolerance("default")


@pytest.mark.slow
def test_oga_gap_within_tolerance_paper_config():
    _within_tolerance("paper")


def test_tolerance_catches_a_worse_oga():
    # OGA without generations (best random plan of its first population) must fail the tolerance
    tol = load_tolerance()["configs"]["default"]["objectives"]
    cfg = {"population": 100, "generations": 0, "seeds": [0]}
    rows = [r for r in ROWS if r["lines"] >= 10][:6] or ROWS[:6]
    worse = summarise(oga_gaps(cfg, rows))
    assert any(s["mean"] > tol[obj]["mean_tolerance"] for obj, s in worse.items())


def test_memetic_finds_the_proven_optima():
    """The memetic search at a small fixed budget (20 offspring, population 8, seed 0): measured
    93 of 93 pairs at the proven optimum (within 1e-6); the test allows 3 misses of at most 0.5 %."""
    from heuristics.memetic import MemeticParams, solve_memetic

    params = MemeticParams(iterations=20, population=8, offspring=8)
    misses = []
    for r in ROWS:
        res = solve_memetic(_inst(r), r["objective"], params, rng=0)
        gap = res.value / r["optimum"] - 1
        assert gap >= -1e-9, (r["farm"], r["objective"])  # never below a proven optimum
        if gap > 1e-6:
            misses.append((r["farm"], r["objective"], gap))
    assert len(misses) <= 3 and all(g <= 0.005 for *_, g in misses), misses
