"""The paper-like farm generator: metric d*, reproducibility, sizes, tiny mode, options."""

from __future__ import annotations

import json

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.generate.generator import (
    FIELD_COUNTS,
    PUBLIC_SIDE,
    SIDE,
    SWATH_WIDTHS,
    field_polygons,
    generate_instance,
    random_outline,
)
from instances.machines import FLEETS
from tests.helpers import assert_metric, assert_no_edge_on_a_line


@pytest.mark.parametrize("fields, seed", [(1, 0), (2, 1), (3, 2), (3, 5), (4, 3), (6, 4), (6, 7)])
def test_generated_farms_are_metric_and_never_cross_lines(fields, seed):
    inst = generate_instance(fields=fields, seed=seed)
    farm = inst.farm
    assert_metric(inst)
    assert farm.n_fields == fields
    counts = np.bincount(inst.line_field[1:], minlength=fields)
    assert counts.min() >= 4 and inst.n_lines >= 20  # the redraw rule
    assert_no_edge_on_a_line(farm)
    # the depot is a field corner
    corners = {tuple(c) for f in farm.fields for c in f.exterior.coords}
    assert farm.depot in corners
    # neighbouring fields share corners: every field shares a corner with another one
    if fields > 1:
        for k, f in enumerate(farm.fields):
            others = {tuple(c) for m, g in enumerate(farm.fields) if m != k for c in g.exterior.coords}
            assert {tuple(c) for c in f.exterior.coords} & others
    # lines are parallel within each field and w apart across it
    w = farm.swath_width
    for k in range(fields):
        lines = [ln for ln in farm.lines if ln.field == k]
        dirs = np.array([np.subtract(ln.entrances[1], ln.entrances[0]) / ln.length for ln in lines])
        assert np.allclose(dirs, dirs[0], atol=1e-9)
        normal = np.array([-dirs[0][1], dirs[0][0]])
        offs = np.array([np.dot(ln.entrances[0], normal) for ln in lines])
        assert np.allclose(np.diff(offs), w)
        assert [ln.rank for ln in lines] == list(range(len(lines)))


def test_outline_corners_stay_away_from_the_square_corners():
    rng = np.random.default_rng(0)
    for _ in range(50):
        side = 1000.0
        o = random_outline(rng, side)
        along = np.array([o[0, 0], o[1, 1], o[2, 0], o[3, 1]])
        assert np.all(along >= 0.2 * side) and np.all(along <= 0.8 * side)
        assert (o[0, 1], o[1, 0], o[2, 1], o[3, 0]) == (0, side, side, 0)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6])
def test_field_grid_tiles_the_outline(n):
    from shapely.geometry import Polygon
    from shapely.ops import unary_union

    rng = np.random.default_rng(n)
    outline = random_outline(rng, 600.0)
    polys = [Polygon(p) for p in field_polygons(rng, outline, n)]
    assert len(polys) == n and all(p.is_valid for p in polys)
    assert sum(p.area for p in polys) == pytest.approx(Polygon(outline).area)
    assert unary_union(polys).symmetric_difference(Polygon(outline)).area < 1e-6


def test_same_seed_same_farm_bit_for_bit_other_seed_differs():
    a = generate_instance(fields=4, machines=3, seed=11)
    b = generate_instance(fields=4, machines=3, seed=11)
    c = generate_instance(fields=4, machines=3, seed=12)
    assert np.array_equal(a.distance, b.distance) and np.array_equal(a.line_length, b.line_length)
    assert a.machines == b.machines and a.meta == b.meta
    assert [f.wkb for f in a.farm.fields] == [f.wkb for f in b.farm.fields]
    assert a.distance.shape != c.distance.shape or not np.array_equal(a.distance, c.distance)
    assert a.machines != c.machines


def test_paper_size_farm_fields6_machines5_seed3():
    inst = generate_instance(fields=6, machines=5, seed=3)
    assert 30 <= inst.n_lines + 1 <= 50
    assert inst.n_machines == 5 and inst.farm.n_fields == 6
    lo, hi = SIDE[6, inst.farm.swath_width]
    assert lo <= inst.meta["drawn"]["side"] <= hi


@pytest.mark.parametrize("n", range(1, 7))
def test_tiny_mode_has_exactly_n_lines(n):
    inst = generate_instance(lines=n, machines=2, seed=n)
    assert inst.n_lines == n and inst.farm.n_fields == 1
    assert inst.line_rank[1:].tolist() == list(range(n))
    assert np.allclose(inst.line_length[1:], inst.line_length[1])
    assert_metric(inst)
    assert inst.meta["generator"]["lines"] == n


def test_machines_fleet_and_options():
    assert generate_instance(fields=1, seed=0).n_machines == 4
    paper = generate_instance(fields=2, seed=0, fleet="paper4")
    assert paper.machines == FLEETS["paper4"]
    assert generate_instance(fields=2, seed=0, fleet="paper4", machines=4).machines == FLEETS["paper4"]
    with pytest.raises(EdvrpError, match="fleet 'paper4' has 4 machines, not 3"):
        generate_instance(fields=2, seed=0, fleet="paper4", machines=3)
    with pytest.raises(EdvrpError, match="fleet"):
        generate_instance(fields=2, seed=0, fleet="nope")
    with pytest.raises(EdvrpError, match="fields: 5"):
        generate_instance(fields=5)
    with pytest.raises(EdvrpError, match="swath_width"):
        generate_instance(fields=2, swath_width=13)
    inst = generate_instance(fields=3, machines=2, seed=5, swath_width=12)
    assert inst.farm.swath_width == 12 and inst.farm.headland == 24
    assert inst.meta["generator"] == {"fields": 3, "machines": 2, "seed": 5, "swath_width": 12.0,
                                      "fleet": None, "lines": None}


@pytest.mark.parametrize("fields", [1, 4])
def test_generated_farm_tensor_is_a_metric(fields):
    assert_metric(generate_instance(fields=fields, machines=2, seed=fields))


def _nodes(fields, seeds, **kw):
    return np.array([generate_instance(fields=fields, machines=5, seed=s, **kw).n_lines + 1 for s in seeds])


def test_six_field_farms_have_the_papers_size():
    """Issue 16: `edvrp generate --fields 6 --machines 5 --seed S` gives 30-50 nodes for >= 85 of seeds 0..99
    (the public code's W gave 84: its 6-field, w = 12 cell had a median of 51 nodes)."""
    n = _nodes(6, range(100))
    assert ((n >= 30) & (n <= 50)).sum() >= 85 and 35 <= np.median(n) <= 45
    public = _nodes(6, range(100), sides=PUBLIC_SIDE)
    assert ((public >= 30) & (public <= 50)).sum() < 85


@pytest.mark.slow
@pytest.mark.parametrize("fields", FIELD_COUNTS)
@pytest.mark.parametrize("w", SWATH_WIDTHS)
def test_every_cell_has_the_papers_size(fields, w):
    """Every (fields, w) cell: median about 40 nodes, at least 85 % of 100 seeds within 30-50."""
    n = _nodes(fields, range(100), swath_width=w)
    assert np.mean((n >= 30) & (n <= 50)) >= 0.85 and 37 <= np.median(n) <= 43


def test_the_public_ranges_regenerate_the_committed_benchmark_farms():
    # the calibration moved four cells; the public ranges keep the farms every committed report was run on
    assert SIDE != PUBLIC_SIDE and {k for k in SIDE if SIDE[k] != PUBLIC_SIDE[k]} == {
        (2, 24.0), (3, 12.0), (4, 12.0), (6, 12.0)}
    inst = generate_instance(fields=6, machines=3, seed=63, sides=PUBLIC_SIDE)  # bench_mip's F=6, M=3 farm
    assert inst.n_lines == 53 and inst.meta["generator"]["sides"] == "public"
    assert generate_instance(fields=6, machines=3, seed=63).n_lines != 53


@pytest.mark.parametrize("fields, seed", [(2, 0), (8, 1), (20, 2)])
def test_large_farms(fields, seed):
    inst = generate_instance(fields=fields, machines=10, seed=seed, size="large")
    assert inst.farm.n_fields == fields and inst.n_machines == 10
    assert inst.name == f"farm-fL{fields}-m10-s{seed}" and inst.meta["generator"]["size"] == "large"
    counts = np.bincount(inst.line_field[1:], minlength=fields)
    assert counts.min() >= 4
    assert 15 * fields <= inst.n_lines <= 40 * fields  # about 25 lines per field
    assert_metric(inst)


def test_large_option_leaves_paper_farms_alone():
    a = generate_instance(fields=4, machines=3, seed=11)
    b = generate_instance(fields=4, machines=3, seed=11, size="paper")
    assert np.array_equal(a.distance, b.distance) and a.meta == b.meta and "size" not in a.meta["generator"]
    with pytest.raises(EdvrpError, match="size"):
        generate_instance(size="huge")
    for bad in (0, 81, True):
        with pytest.raises(EdvrpError, match="fields: .* must be 1 to 80 for large farms"):
            generate_instance(fields=bad, size="large")


# -- large farms up to 80 fields ----------------------------------------------------------------------------
def test_large_grid_is_the_table_and_fits_every_count():
    from instances.generate.generator import LARGE_ASPECT, LARGE_GRID, MAX_LARGE_FIELDS, large_grid

    assert {n: large_grid(n) for n in LARGE_GRID} == LARGE_GRID
    for n in range(1, MAX_LARGE_FIELDS + 1):
        nx, ny = large_grid(n)
        surplus = nx * ny - n
        assert ny <= nx <= LARGE_ASPECT * ny and 0 <= surplus < nx * ny / 2
        # no squarer grid with as few surplus cells
        assert not any(a * b - n == surplus and a / b < nx / ny and a <= LARGE_ASPECT * b
                       for b in range(1, n + 1) for a in range(b, n + 1) if a * b >= n)
    assert large_grid(80) == (10, 8) and large_grid(7) == (4, 2) and large_grid(13) == (5, 3)


@pytest.mark.parametrize("n, seed", [(5, 0), (7, 1), (13, 2), (37, 3), (57, 4), (80, 5)])
def test_large_fields_tile_the_outline_merged_cells_included(n, seed):
    from shapely.geometry import Polygon
    from shapely.ops import unary_union

    from instances.generate.generator import large_grid

    rng = np.random.default_rng(seed)
    outline = random_outline(rng, 5000.0)
    polys = [Polygon(p) for p in field_polygons(rng, outline, n, large=True)]
    assert len(polys) == n and all(p.is_valid and p.is_simple for p in polys)
    nx, ny = large_grid(n)
    sizes = sorted(len(p.exterior.coords) - 1 for p in polys)
    assert sizes.count(6) == nx * ny - n and sizes.count(4) == n - (nx * ny - n)  # merged pairs are hexagons
    assert sum(p.area for p in polys) == pytest.approx(Polygon(outline).area)
    assert unary_union(polys).symmetric_difference(Polygon(outline)).area < 1e-6 * Polygon(outline).area


def test_the_large_farms_of_the_first_table_are_unchanged():
    """The 2-20 field large farms (reports, the issue's 480-line farm) draw what they drew before 80 fields."""
    a = generate_instance(fields=20, machines=10, seed=2, size="large")
    assert a.n_lines == 442 and a.meta["drawn"] == {"swath_width": 24.0, "side": 4438.792914731299, "attempts": 1}
    assert a.line_length[1] == 727.4613894165313
    b = generate_instance(fields=8, machines=10, seed=1, size="large")
    assert b.n_lines == 270 and b.meta["drawn"]["side"] == 1984.1483828242992


def test_large_cell_shrinks_only_beyond_76_fields():
    from instances.generate.generator import LARGE_CELL, large_cell

    for w in SWATH_WIDTHS:
        assert all(large_cell(n, w) == LARGE_CELL[w] for n in range(1, 77))
        lo, hi = large_cell(80, w)
        assert lo == pytest.approx(0.95 * LARGE_CELL[w][0]) and hi == pytest.approx(0.95 * LARGE_CELL[w][1])


@pytest.mark.parametrize("fields, seed", [(1, 0), (7, 3), (13, 1)])
def test_large_farms_of_any_count(fields, seed):
    from instances.generate.generator import line_total

    inst = generate_instance(fields=fields, machines=3, seed=seed, size="large")
    assert inst.farm.n_fields == fields and inst.name == f"farm-fL{fields}-m3-s{seed}"
    counts = np.bincount(inst.line_field[1:], minlength=fields)
    assert counts.min() >= 4 and 15 * fields <= inst.n_lines <= 45 * fields
    assert_metric(inst)
    assert_no_edge_on_a_line(inst.farm)
    polys = [list(f.exterior.coords)[:-1] for f in inst.farm.fields]
    assert line_total(polys, inst.farm.swath_width) == inst.n_lines  # the pre-count is build_farm's count


def test_a_draw_with_too_many_lines_is_redrawn(monkeypatch):
    from instances.generate import generator

    first = generate_instance(fields=13, machines=2, seed=1, size="large")
    monkeypatch.setattr(generator, "MAX_LINES", first.n_lines - 1)
    again = generate_instance(fields=13, machines=2, seed=1, size="large")
    assert again.n_lines <= first.n_lines - 1 and again.meta["drawn"]["attempts"] > 1


@pytest.mark.slow
def test_eighty_fields_make_about_two_thousand_lines_the_same_for_the_same_seed():
    """``edvrp generate --size large --fields 80``: about 1900 lines (at most 2000), 7 s a farm on one core."""
    from instances.formats.numbers import MAX_LINES

    a = generate_instance(fields=80, machines=20, seed=1, size="large")
    assert a.farm.n_fields == 80 and a.n_machines == 20
    assert 1500 <= a.n_lines <= MAX_LINES and np.bincount(a.line_field[1:]).min() >= 4
    b = generate_instance(fields=80, machines=20, seed=1, size="large")
    assert np.array_equal(a.distance, b.distance) and a.machines == b.machines and a.meta == b.meta
    d = a.distance
    n = d.shape[0]
    rng = np.random.default_rng(0)  # the triangle inequality on a sample of entrance triples
    i, j, k = (rng.integers(n, size=2000) for _ in range(3))
    x, y, z = (rng.integers(2, size=2000) for _ in range(3))
    assert np.all(d[i, k, x, z] <= d[i, j, x, y] + d[j, k, y, z] + 1e-6 * (1 + d[i, k, x, z]))


# -- capacity: --capacity, --rate, --refill-s, presets -------------------------------------------------------
def test_capacity_options_keep_the_farm_and_fleet_and_set_the_loads():
    from instances.formats.farmio import instance_to_farm_dict

    plain = generate_instance(fields=4, fleet="paper4", seed=0)
    inst = generate_instance(fields=4, fleet="paper4", seed=0, capacity=600, rate=150, refill_s=300)
    assert np.array_equal(inst.distance, plain.distance)
    assert [m.replace(capacity=None, refill_s=0.0) for m in inst.machines] == list(plain.machines)
    w = inst.farm.swath_width
    assert inst.demand[1:] == pytest.approx(150 * w * plain.line_length[1:] / 1e4)  # q_i = rate w l_i / 1e4
    assert inst.capacitated and inst.refill_sites == (0,) and set(inst.capacity) == {600.0}
    assert set(inst.refill_time) == {300.0}
    assert inst.meta["generator"] == {**plain.meta["generator"], "capacity": 600, "rate": 150, "refill_s": 300}
    assert "rate" not in json.dumps(instance_to_farm_dict(plain))  # without the options: as before


@pytest.mark.parametrize("preset", ["sprayer", "spreader"])
def test_presets_refill_a_few_times_on_the_default_farm(preset):
    from instances.generate.generator import PRESETS
    from instances.plans.construct import start_plan
    from instances.plans.refill import refill_plan
    from instances.solution import Solution
    from instances.validate import validate

    inst = generate_instance(fields=4, fleet="paper4", seed=0, preset=preset)
    p = PRESETS[preset]
    assert set(inst.capacity) == {p.capacity} and set(inst.refill_time) == {p.refill_s}
    assert inst.farm.rates == (p.rate,) * 4 and inst.meta["generator"]["preset"] == preset
    # loads of work per machine: 32.6 ha / 4 machines / 4 ha a load
    assert inst.demand.sum() / inst.capacity.sum() == pytest.approx(2.04, abs=0.01)
    plan = refill_plan(inst, Solution(start_plan(inst.without_capacity(), "time")), "time")
    validate(inst, plan)
    stops = [len(plan.stops(k)) for k in range(inst.n_machines)]
    assert min(stops) >= 1 and max(stops) <= 4
    over = generate_instance(fields=4, fleet="paper4", seed=0, preset=preset, capacity=p.capacity * 0.625)
    assert set(over.capacity) == {p.capacity * 0.625} and over.farm.rates == inst.farm.rates


def test_preset_farm_file_round_trip(tmp_path):
    from instances.formats.io import load_instance, save_instance

    inst = generate_instance(fields=2, seed=3, preset="sprayer", refill_s=120)
    save_instance(inst, tmp_path / "f.json")
    back = load_instance(tmp_path / "f.json")
    assert np.array_equal(back.demand, inst.demand) and back.machines == inst.machines and back.meta == inst.meta


@pytest.mark.parametrize("kw, message", [
    (dict(capacity=100), r"^--capacity: needs --rate"),
    (dict(capacity=100, rate=300, fields=1), r"^generate: --rate = 300: its line \d+ \(\d+\.\d m x \d+ m\) needs "),
    (dict(capacity=-5, rate=1), r"^generate: --capacity/--refill-s: machine '\w+': capacity = -5"),
    (dict(rate=-1), r"^generate: --rate = -1 must be >= 0"),
    (dict(preset="seeder"), r"^--preset: 'seeder' is not one of sprayer, spreader$"),
])
def test_bad_capacity_options(kw, message):
    with pytest.raises(EdvrpError, match=message):
        generate_instance(**({"seed": 0} | kw))


def test_cli_generate_with_a_preset_writes_the_loads(tmp_path, capsys):
    from edvrp.cli import main
    from instances.formats.io import load_instance

    out = tmp_path / "spray.json"
    assert main(["generate", "--fleet", "paper4", "--preset", "sprayer", "--capacity", "500", "-o", str(out)]) == 0
    assert "capacity 500 per machine" in capsys.readouterr().out
    inst = load_instance(out)
    assert set(inst.capacity) == {500.0} and set(inst.refill_time) == {600.0} and inst.farm.rates == (200.0,) * 4
    assert main(["generate", "--capacity", "100", "-o", str(tmp_path / "x.json")]) == 2
    assert "--capacity: needs --rate" in capsys.readouterr().err and not (tmp_path / "x.json").exists()
