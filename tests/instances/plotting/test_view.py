"""instances.plotting.view and ``edvrp view``: the plan page's data, that it is self-contained, the CLI.

The page's behaviour in a browser (markers at the timeline's positions, counts of routes and lines, a
screenshot) is tested in test_view_browser.py.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from instances.evaluate import evaluate
from instances.formats.io import load_solution, save_matrix, save_solution
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance, tiny_capacity_instance
from instances.plans.refill import refill_plan
from instances.plans.timeline import timeline
from instances.plotting.view import DATA_MARK, TITLE_MARK, page_data, plan_page, write_view
from instances.solution import Solution
from tests.helpers import random_plan


def page_json(html: str) -> dict:
    """The data embedded in a page."""
    m = re.search(r'<script id="edvrp-data" type="application/json">(.*?)</script>', html, re.S)
    assert m is not None
    return json.loads(m.group(1))


def _farm_case():
    inst = generate_instance(fields=2, machines=3, seed=1)
    routes = [[] for _ in range(3)]
    for ln in inst.farm.lines:  # field-wise boustrophedon; machine 3 stays home
        routes[ln.field].append((ln.id, ln.rank % 2))
    return inst, Solution(routes, method="fieldwise", objective="time")


def test_the_page_is_self_contained_and_carries_the_timeline(tmp_path):
    inst, sol = _farm_case()
    out = tmp_path / "plan.html"
    write_view(inst, sol, out)
    html = out.read_text()
    assert html.startswith("<!DOCTYPE html>") and TITLE_MARK not in html and DATA_MARK not in html
    # nothing fetched: no external script, style, image or font (the SVG namespace is a name, not a fetch)
    assert not re.search(r"<(link|img|iframe)\b|\bsrc=|@import|url\(|fetch\(|XMLHttpRequest", html)
    assert set(re.findall(r"https?://[^\s\"']+", html)) <= {"http://www.w3.org/2000/svg"}
    data = page_json(html)
    tl = timeline(inst, sol)
    ev = evaluate(inst, sol)
    assert data["makespan"] == pytest.approx(ev.makespan, abs=1e-3)
    assert len(data["farm"]["lines"]) == inst.n_lines and len(data["machines"]) == inst.n_machines
    for m, mt in zip(data["machines"], tl.machines):
        assert len(m["events"]) == len(mt.events)
        assert m["finish"] == pytest.approx(mt.finish_s, abs=1e-3) and m["lines"] == mt.lines
        for e, te in zip(m["events"], mt.events):
            assert (e["t0"], e["t1"]) == pytest.approx((te.start_s, te.end_s), abs=1e-3)
            assert np.allclose(e["p"], te.path, atol=0.006)
    assert data["machines"][2]["events"] == [] and data["machines"][2]["lines"] == 0


def test_a_title_or_name_cannot_break_out_of_the_page():
    inst, sol = _farm_case()
    fleet = tuple(m.replace(name=n) for m, n in zip(inst.machines, ["</script><b>x", "A&B", "M3"]))
    inst = inst.with_machines(fleet)
    html = plan_page(inst, timeline(inst, sol), "<i>title</i> & more")
    assert "<title>&lt;i&gt;title&lt;/i&gt; &amp; more</title>" in html
    assert html.count("</script>") == 2  # the data's own and the code's
    assert page_json(html)["machines"][0]["name"] == "</script><b>x"


def test_a_matrix_instance_gets_a_page_without_a_map():
    inst = random_matrix_instance(np.random.default_rng(3), 6, 2, yards=1, ready=30.0)
    sol = random_plan(np.random.default_rng(0), inst)
    data = page_data(inst, timeline(inst, sol), "m")
    assert data["farm"] is None and all("p" not in e for m in data["machines"] for e in m["events"])
    assert [m["finish"] for m in data["machines"]] == pytest.approx(evaluate(inst, sol).time.tolist(), abs=1e-3)


def test_refill_stops_are_events_of_the_page():
    inst = tiny_capacity_instance(2)
    sol = refill_plan(inst, random_plan(np.random.default_rng(2), inst), "time")
    data = page_data(inst, timeline(inst, sol), "cap")
    got = [sum(e["k"] == "r" for e in m["events"]) for m in data["machines"]]
    assert got == [len(sol.stops(k)) for k in range(inst.n_machines)] == [m["stops"] for m in data["machines"]]
    assert sum(got) > 0


# -- the CLI: edvrp view, edvrp render --gantt ---------------------------------------------------------
@pytest.fixture
def farm_files(tmp_path):
    from instances.formats.io import save_instance

    inst, sol = _farm_case()
    f, p = tmp_path / "farm.json", tmp_path / "plan.json"
    save_instance(inst, f)
    save_solution(sol, p)
    return f, p


def test_view_and_gantt_on_the_command_line(cli, cli_fails, tmp_path, farm_files):
    farm, plan = farm_files
    out = tmp_path / "plan.html"
    code, stdout, _ = cli("view", farm, plan, "-o", out)
    assert code == 0 and stdout.strip() == f"wrote {out}"
    assert len(page_json(out.read_text())["farm"]["lines"]) == _farm_case()[0].n_lines
    png = tmp_path / "g.png"
    assert cli("render", farm, plan, "--gantt", "-o", png)[0] == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = tmp_path / "plan.txt"
    cli_fails(["view", farm, plan, "-o", bad], "the page's file name must end in .html", written=bad)
    cli_fails(["view", farm, plan, "-o", plan], "", written=None)  # never over an input
    assert load_solution(plan).routes  # still the plan
    code, _, err = cli("view", farm, plan, "--at", 3, "-o", tmp_path / "x.html")
    assert code == 2 and "--residual and --at go with --replan" in err and not (tmp_path / "x.html").exists()
    code, _, err = cli("render", farm, "--gantt", "-o", tmp_path / "y.png")
    assert code == 2 and "--gantt needs a PLAN" in err


def test_view_and_gantt_of_a_replan_and_of_a_matrix(cli, tmp_path, farm_files):
    farm, plan = farm_files
    r, s = tmp_path / "R.json", tmp_path / "S.json"
    assert cli("replan", farm, plan, "--at", 300, "--unavailable", "M1", "--objective", "time", "--method",
               "oga-greedy", "--seed", 0, "--residual", r, "-o", s)[0] == 0
    out = tmp_path / "replan.html"
    assert cli("view", farm, plan, "--replan", s, "--residual", r, "--at", 300, "-o", out)[0] == 0
    data = page_json(out.read_text())
    assert data["at"] == 300 and data["machines"][0]["stopped"] == 300
    assert all(e["t1"] <= 300 for e in data["machines"][0]["events"])
    png = tmp_path / "rg.png"
    assert cli("render", farm, plan, "--replan", s, "--residual", r, "--at", 300, "--gantt", "-o", png)[0] == 0
    assert png.stat().st_size > 5_000
    # the residual is a matrix: a page without a map, and its Gantt chart
    m = tmp_path / "m.html"
    assert cli("view", r, s, "-o", m)[0] == 0 and page_json(m.read_text())["farm"] is None
    assert cli("render", r, s, "--gantt", "-o", tmp_path / "m.png")[0] == 0


def test_a_bad_plan_is_refused_and_nothing_is_written(cli_fails, tmp_path, farm_files):
    farm, _ = farm_files
    inst = random_matrix_instance(np.random.default_rng(3), 4, 2)
    mf = tmp_path / "m.json"
    save_matrix(inst, mf)
    bad = tmp_path / "bad.json"
    save_solution(Solution([[(1, 0)], []]), bad)  # lines 2.. unserved
    out = tmp_path / "p.html"
    cli_fails(["view", farm, bad, "-o", out], "bad.json", written=out)
