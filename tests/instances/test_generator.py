"""The paper-like farm generator: metric d*, reproducibility, sizes, tiny mode, options."""

from __future__ import annotations

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.generator import SIDE, field_polygons, generate_instance, random_outline
from instances.machines import FLEETS
from tests.instances.test_farm_geometry import assert_no_edge_on_a_line


def assert_metric(inst) -> None:
    d = inst.distance
    assert np.array_equal(d, d.transpose(1, 0, 3, 2))  # d[i][j][a][b] == d[j][i][b][a]
    assert np.all(np.isfinite(d)) and np.all(d >= 0)
    assert inst.obeys_triangle(1e-9)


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
    with pytest.raises(EdvrpError, match="fields"):
        generate_instance(fields=7, size="large")
