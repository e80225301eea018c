"""``make demo`` end to end (on a tiny farm with small budgets): figures and a summary whose
numbers are the evaluator's, and the certification table consistent with brute force."""

from __future__ import annotations

import pytest

from heuristics.simple import simple_plan
from instances.evaluate import evaluate
from instances.formats.io import save_instance
from instances.generate.generator import generate_instance
from models.brute import solve_brute
from reports.studies.demo import load_default_farm, main


@pytest.fixture(scope="module")
def tiny_demo(tmp_path_factory):
    """The demo on a 6-line farm, OGA 30 x 10, 40 s per objective (the MIP proves these in ~1 s)."""
    tmp = tmp_path_factory.mktemp("demo")
    inst = generate_instance(lines=6, machines=2, seed=3)
    farm = tmp / "tiny.json"
    save_instance(inst, farm)
    out = tmp / "out"
    code = main(["--out", str(out), "--farm", str(farm), "--time-limit", "40",
                 "--population", "30", "--generations", "10"])
    return inst, out, code


def test_demo_writes_figures_and_summary(tiny_demo, capsys):
    inst, out, code = tiny_demo
    assert code == 0
    for png in ("farm.png", "simple_plan.png", "oga_distance.png", "oga_time.png", "oga_fuel.png",
                "convergence.png"):
        data = (out / png).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, png
    text = (out / "README.md").read_text()
    ev = evaluate(inst, simple_plan(inst))
    assert f"{inst.n_lines} working lines" in text
    assert f"s_P = {ev.values['distance']:.1f}" in text
    assert f"t_P = {ev.values['time']:.1f}" in text
    assert f"c_P = {ev.values['fuel']:.3f}" in text
    for k, m in enumerate(inst.machines):
        assert f"| {m.name} | {len(simple_plan(inst).routes[k])} | {ev.idle[k]:.1f} |" in text


def test_demo_certification_table(tiny_demo):
    inst, out, _ = tiny_demo
    text = (out / "README.md").read_text()
    table = text[text.index("| objective | OGA |"):].split("\n\n")[0].splitlines()[2:]
    assert len(table) == 3
    for row, obj in zip(table, ("distance", "time", "fuel")):
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[0].startswith(obj)
        opt = evaluate(inst, solve_brute(inst, obj)).value(obj)
        fmt = (lambda v: f"{v:.3f}") if obj == "fuel" else (lambda v: f"{v:.1f}")
        assert cells[2] == fmt(opt) and cells[3].split(" (")[0] == fmt(opt), (obj, cells)  # best plan and bound
        oga = float(cells[1])  # rounded: the status tells whether OGA's exact value is the optimum
        assert cells[8] == "optimal" and cells[5] in ("proven_optimal", "improved")
        if cells[5] == "improved":
            assert oga >= float(fmt(opt))
        else:
            assert cells[1] == fmt(opt)
        gap = float(cells[4].rstrip(" %")) / 100
        assert gap == pytest.approx(max(0.0, (oga - opt) / oga), abs=1e-4)


def test_demo_memetic_table_sets_both_gaps_against_the_better_bound(tiny_demo):
    """The memetic search finds the optimum of the tiny farm; its gap is 0 and OGA's is against the same bound."""
    inst, out, _ = tiny_demo
    assert (out / "memetic_time.png").read_bytes()[:4] == b"\x89PNG"
    text = (out / "README.md").read_text()
    table = text[text.index("| objective | OGA | certified gap | memetic |"):].split("\n\n")[0].splitlines()[2:]
    assert len(table) == 3
    for row, obj in zip(table, ("distance", "time", "fuel")):
        cells = [c.strip() for c in row.strip("|").split("|")]
        opt = evaluate(inst, solve_brute(inst, obj)).value(obj)
        fmt = (lambda v: f"{v:.3f}") if obj == "fuel" else (lambda v: f"{v:.1f}")
        assert cells[3] == fmt(opt) and cells[4] == "0.00 %", (obj, cells)  # memetic: the optimum
        assert cells[5] == fmt(opt) and cells[6] == fmt(opt)  # best plan, bound
        oga = float(cells[1])
        assert float(cells[2].rstrip(" %")) / 100 == pytest.approx(max(0.0, (oga - opt) / oga), abs=1e-4)


def test_default_farm_matches_its_generator_options():
    gen = pytest.importorskip("instances.generate.generator")
    inst, source = load_default_farm()
    assert inst.n_machines == 4 and [m.name for m in inst.machines] == ["M1", "M2", "M3", "M4"]
    fresh = gen.generate_instance(fields=4, fleet="paper4", seed=0)
    assert (inst.distance == fresh.distance).all() and inst.machines == fresh.machines
