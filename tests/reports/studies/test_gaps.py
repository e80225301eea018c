"""reports.studies.gaps: certified gaps of every method against one MIP bound per (farm, objective)."""

from __future__ import annotations

import pytest

from heuristics.params import OGAParams
from instances.generate.generator import generate_instance
from models.brute import solve_brute
from reports.campaign import read_rows, run_campaign
from reports.studies import gaps


def _tiny_task(objective: str) -> dict:
    """A gaps task on a farm small enough for brute force (the worker reads fields/machines/seed)."""
    t = gaps.make_tasks(1, mip_limit=10.0, routing_limit=0.3, params=OGAParams(population=10, generations=5),
                        rand_plans=50, fields=(1,), machines=(3,), objectives=(objective,))[0]
    return t


@pytest.fixture(scope="module")
def tiny(tmp_path_factory, monkeypatch_module):
    # the worker generates paper-size farms; here a tiny farm stands in for one (same code path)
    monkeypatch_module.setattr(gaps, "generate_instance",
                               lambda fields, machines, seed, **kw: generate_instance(lines=7, machines=machines,
                                                                                      seed=seed))
    tasks = [_tiny_task("fuel"), _tiny_task("distance")]
    csv = tmp_path_factory.mktemp("gaps") / "gaps.csv"
    rows = run_campaign(tasks, gaps.run_task, csv, key=gaps.KEY, processes=1, progress=False)
    inst = generate_instance(lines=7, machines=3, seed=tasks[0]["seed"])
    return rows, csv, inst


@pytest.fixture(scope="module")
def monkeypatch_module():
    mp = pytest.MonkeyPatch()
    yield mp
    mp.undo()


def test_every_method_is_certified_against_one_bound(tiny):
    rows, _, inst = tiny
    assert not any(r.get("error") for r in rows)
    for obj in ("fuel", "distance"):
        mine = [r for r in rows if r["objective"] == obj]
        assert [r["method"] for r in mine] == [m for m in gaps.METHODS if m != "memetic"]  # memetic: not asked
        opt = solve_brute(inst, obj).values[obj]
        bounds = {r["bound"] for r in mine}
        assert len(bounds) == 1  # computed once per (farm, objective), shared by every method
        bound = bounds.pop()
        assert bound is not None and bound <= opt * (1 + 1e-6)
        r0 = mine[0]
        assert r0["comb_bound"] <= opt * (1 + 1e-9)
        # the larger of the MIP's and the combinatorial bound, never above the best plan
        want = max(b for b in (r0["mip_bound"], r0["comb_bound"]) if b is not None)
        assert bound == pytest.approx(min(want, min(r["value"] for r in mine)))
        assert r0["bound_source"] == ("mip" if r0["mip_bound"] is not None and r0["mip_bound"] >= r0["comb_bound"]
                                      else "combinatorial")
        best = min(r["value"] for r in mine)
        for r in mine:
            assert r["value"] >= opt * (1 - 1e-9)
            assert r["gap"] == pytest.approx(max(0.0, (r["value"] - bound) / r["value"]))
            assert r["gap"] >= 0 and not r["bound_above_best"]
            assert r["proven"] == (r["gap"] <= gaps.PROVEN_TOL)
            assert r["best_known"] == best and r["ratio_to_best"] >= 1.0
        mip = next(r for r in mine if r["method"] == "mip")
        oga = next(r for r in mine if r["method"] == "oga")
        assert mip["value"] <= oga["value"] * (1 + 1e-12)  # warm-started with OGA: never worse
        if mip["mip_status"] == "optimal":  # 7 lines, 3 machines: the MIP proves it in time here
            assert mip["proven"] and mip["value"] == pytest.approx(opt, rel=1e-6)
            # a method is proven optimal exactly when it found the optimum
            for r in mine:
                assert r["proven"] == (r["value"] <= opt * (1 + 1e-6))


def test_markdown_is_generated_from_the_csv(tiny):
    rows, csv, _ = tiny
    back = read_rows(csv)
    md = gaps.report(back, "t", "cmd")
    assert md == gaps.report(rows, "t", "cmd")
    per_obj = gaps.by_objective(back)
    oga_fuel = next(r for r in per_obj if r["objective"] == "fuel" and r["method"] == "OGA")
    row = next(r for r in back if r["objective"] == "fuel" and r["method"] == "oga")
    assert oga_fuel["cases"] == 1 and oga_fuel["mean"] == pytest.approx(row["gap"])
    assert oga_fuel["max"] == pytest.approx(row["gap"]) and oga_fuel["proven"] == float(row["proven"])
    assert f"{row['gap']:.2%}" in md
    cells = gaps.by_cell(back)
    assert [(c["objective"], c["fields"], c["machines"]) for c in cells] == [("distance", 1, 3), ("fuel", 1, 3)]
    fuel = cells[1]
    assert fuel["oga_mean"] == pytest.approx(row["gap"]) and fuel["oga_max"] == pytest.approx(row["gap"])


def test_extension_adds_the_memetic_search_and_certifies_again(tiny, monkeypatch_module):
    """--extend: the earlier rows kept as they were, the memetic search added, one bound for all."""
    rows, _, inst = tiny
    tasks = gaps.extension_tasks(rows, memetic_limit=0.5, bound_limit=None)
    assert [(t["farm"], t["objective"]) for t in tasks] == [("f1-m3-r0", "fuel"), ("f1-m3-r0", "distance")]
    new = gaps.run_extension(tasks[0])
    assert [r["method"] for r in new] == list(gaps.METHODS)
    old = {r["method"]: r for r in rows if r["objective"] == "fuel"}
    opt = solve_brute(inst, "fuel").values["fuel"]
    bound = {r["bound"] for r in new}.pop()
    for r in new:
        if r["method"] != "memetic":
            assert r["value"] == old[r["method"]]["value"] and r["runtime_s"] == old[r["method"]]["runtime_s"]
        assert r["gap"] == pytest.approx(max(0.0, (r["value"] - bound) / r["value"]))
    mem = next(r for r in new if r["method"] == "memetic")
    assert mem["value"] == pytest.approx(opt, rel=1e-9)  # 7 lines: the memetic search finds the optimum
    assert mem["memetic_limit"] == 0.5 and all(r["best_known"] <= mem["value"] for r in new)


def test_extension_with_certify_uses_the_certificates_bound(tiny):
    """--extend --certify-limit: fuel (and time) tasks take the bound of certify_plan from the memetic plan."""
    rows, _, inst = tiny
    tasks = gaps.extension_tasks(rows, memetic_limit=0.5, bound_limit=None, certify_limit=20.0)
    assert [t["certify_limit"] for t in tasks] == [20.0, None]  # fuel certified, distance not
    new = gaps.run_extension(tasks[0])
    opt = solve_brute(inst, "fuel").values["fuel"]
    for r in new:
        assert r["certify_bound"] == pytest.approx(opt, rel=1e-6)  # 7 lines: certify proves the optimum
        assert r["bound"] <= opt * (1 + 1e-9) and r["certify_limit"] == 20.0
    assert next(r for r in new if r["method"] == "memetic")["proven"] is True
    text = gaps.report(new, "t", "cmd")
    assert "for fuel the certificate of the memetic plan (`models.certify.certify_plan`, 20 s" in text
