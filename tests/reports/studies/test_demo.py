"""``make demo`` end to end (on a tiny farm with small budgets): figures and a summary whose
numbers are the evaluator's, and the certification tables (the spraying job's too) consistent with brute force."""

from __future__ import annotations

import numpy as np
import pytest

from heuristics.simple import simple_plan
from instances.evaluate import evaluate
from instances.formats.io import save_instance, save_matrix
from instances.generate.generator import generate_instance
from models.brute import solve_brute
from reports.studies.demo import SPRAY_CAPACITY, load_default_farm, main, section_spraying, spraying_job

#: The tiny farm's spraying tank (L): its 6 lines need 126 L each, two to a tank, so at least one refill.
TINY_TANK = 300


@pytest.fixture(scope="module")
def tiny_demo(tmp_path_factory):
    """The demo on a 6-line farm, OGA 30 x 10, 40 s per objective (the MIP proves these in ~1 s), without the
    spraying job (its makespan MIP would use all 40 s: :func:`test_demo_spraying_job` runs it with 1 s)."""
    tmp = tmp_path_factory.mktemp("demo")
    inst = generate_instance(lines=6, machines=2, seed=3)
    farm = tmp / "tiny.json"
    save_instance(inst, farm)
    out = tmp / "out"
    code = main(["--out", str(out), "--farm", str(farm), "--time-limit", "40",
                 "--population", "30", "--generations", "10", "--spray-capacity", "0", "--no-turns"])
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
        opt = solve_brute(inst, obj).value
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
        opt = solve_brute(inst, obj).value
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


def _table(text: str, header: str) -> list[list[str]]:
    rows = text[text.index(header):].split("\n\n")[0].splitlines()[2:]
    return [[c.strip() for c in row.strip("|").split("|")] for row in rows]


def test_demo_spraying_job(tiny_demo, tmp_path):
    """The spraying job's section on the tiny farm (1 s per objective): the memetic search finds the capacitated
    optimum (brute force); a bound proves it for distance and fuel, the makespan bound is below it; OGA's
    gap is against the same bound; every plan refills as its loads need and is drawn with its stops."""
    from heuristics.params import OGAParams

    inst, out, _ = tiny_demo
    assert "## The spraying job" not in (out / "README.md").read_text()  # --spray-capacity 0
    job = spraying_job(inst, TINY_TANK)
    assert job.capacitated and (job.demand[1:] > TINY_TANK / 3).all() and (job.demand[1:] <= TINY_TANK / 2).all()
    spray = section_spraying(inst, tmp_path, 1.0, 0, OGAParams(population=30, generations=10), TINY_TANK)
    assert spray.startswith("## The spraying job") and "300 L tank" in spray and "= 3 tank loads" in spray
    table = _table(spray, "| objective | OGA | certified gap | memetic |")
    assert len(table) == 3
    for cells, obj in zip(table, ("distance", "time", "fuel")):
        opt = solve_brute(job, obj)
        assert opt.solution.n_stops >= 1  # two lines a tank: three trips at least over two machines
        fmt = (lambda v: f"{v:.3f}") if obj == "fuel" else (lambda v: f"{v:.1f}")
        assert cells[3] == fmt(opt.value) and cells[5] == fmt(opt.value), (obj, cells)  # memetic: the optimum
        bound = float(cells[6].split(" (")[0])
        assert bound <= float(fmt(opt.value))
        if obj != "time":  # the trip covering LP, or the combinatorial bound's reach term, proves the tiny optimum
            assert cells[6] in (f"{fmt(opt.value)} (trips)", f"{fmt(opt.value)} (combinatorial)"), (obj, cells)
            assert cells[4] == "0.00 %", (obj, cells)
        for value, gap in ((float(cells[1]), cells[2]), (float(cells[3]), cells[4])):
            assert value >= float(fmt(opt.value))
            assert float(gap.rstrip(" %")) / 100 == pytest.approx((value - bound) / value, abs=1e-4)
        data = (tmp_path / f"spray_memetic_{obj}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    refills = _table(spray, "| machine | OGA distance |")
    assert [r[0] for r in refills] == [m.name for m in inst.machines]
    for j in range(1, 7):  # each plan: at least ceil(6 lines / 2 a tank) - (machines working) refills in all
        cells = [r[j] for r in refills]
        working = [c for c in cells if c != "-"]
        assert sum(int(c.split(" (")[0]) for c in working) >= 3 - len(working)
        assert sum(int(c.split("(")[1].split(" ")[0]) for c in working) == inst.n_lines


def test_the_default_spraying_job():
    """The default farm as a spraying job: 200 L/ha, 500 L tanks, 600 s a refill at the depot, 14 tank loads."""
    inst, _ = load_default_farm()
    job = spraying_job(inst)
    assert SPRAY_CAPACITY == 500 and job.refill_sites == (0,)
    assert (job.capacity == 500).all() and (job.refill_time == 600).all() and (job.start_load == 0).all()
    assert job.farm.rates == (200.0,) * 4
    area_ha = float((inst.line_length[1:] * inst.farm.swath_width).sum()) / 1e4
    assert job.demand.sum() == pytest.approx(200 * area_ha)
    assert int(np.ceil(job.demand.sum() / 500)) == 14


def test_demo_turns_section(tmp_path):
    """The turns section on a tiny farm file (2 s per certificate): three variants with their profiles, one row
    per (objective, variant), the drivable makespan plans drawn; a matrix file has no turns section."""
    from reports.studies.demo import section_turns, turn_farms

    farm = tmp_path / "tiny.json"
    save_instance(generate_instance(lines=5, machines=3, seed=4), farm)
    variants = turn_farms(farm)
    assert variants is not None and list(variants) == ["straight", "r = 6 m", "mixed"]
    assert variants["mixed"].n_profiles == 3 and variants["r = 6 m"].n_profiles == 1
    assert [m.turning_radius for m in variants["mixed"].machines] == [4.0, 6.0, 9.0]
    text = section_turns(farm, tmp_path, time_limit=2.0)
    rows = [r for r in text.splitlines() if r.startswith("| ") and "%" in r]
    assert len(rows) == 9
    for png in ("turns_r6_time.png", "turns_mixed_time.png", "turns_r6_time_gantt.png"):
        assert (tmp_path / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    matrix = tmp_path / "m.json"
    save_matrix(variants["straight"], matrix)
    assert turn_farms(matrix) is None and section_turns(matrix, tmp_path) == ""
