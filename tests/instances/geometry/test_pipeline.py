"""The geometry pipeline (instances.geometry.pipeline, instances.geometry.farm): working areas, swath lines,
passable graph, d* (hand-checked cases)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import LineString, Polygon

from instances.errors import EdvrpError
from instances.geometry.pipeline import build_farm, fewest_lines_angle, swath_lines, working_area
from instances.machines import fleet
from tests.helpers import assert_no_edge_on_a_line


def two_rectangles():
    """Two 300 x 200 fields side by side sharing the edge x = 300; depot at (0, 0); w = 12."""
    return build_farm([[(0, 0), (300, 0), (300, 200), (0, 200)],
                       [(300, 0), (600, 0), (600, 200), (300, 200)]], 12, depot=(0, 0))


def test_working_area_is_the_field_shrunk_by_the_headland():
    area = working_area(Polygon([(0, 0), (300, 0), (300, 200), (0, 200)]), 24)
    assert area.bounds == pytest.approx((24, 24, 276, 176))
    assert area.area == pytest.approx(252 * 152)


def test_lines_follow_the_edge_giving_fewest_lines():
    area = Polygon([(0, 0), (300, 0), (300, 100), (0, 100)])
    assert fewest_lines_angle(area, 12) == pytest.approx(0.0)  # along the long side: 9 lines, not 25
    lines = swath_lines(area, 12)
    assert len(lines) == math.ceil(100 / 12)
    ys = [ln.coords[0][1] for ln in lines]
    assert np.allclose(np.diff(ys), 12)  # w apart, in order across the area
    assert ys[0] == pytest.approx((100 - 8 * 12) / 2)  # centred in the span
    for ln in lines:
        (x0, y0), (x1, y1) = ln.coords
        assert y0 == pytest.approx(y1) and x0 == pytest.approx(0) and x1 == pytest.approx(300)
    tall = swath_lines(Polygon([(0, 0), (100, 0), (100, 300), (0, 300)]), 12)
    assert len(tall) == 9 and all(ln.coords[0][0] == pytest.approx(ln.coords[1][0]) for ln in tall)


def test_concave_area_keeps_the_longest_piece():
    # U shape: horizontal lines through the two arms are cut in two; keep the longer (left, wider) arm
    u = Polygon([(0, 0), (300, 0), (300, 200), (250, 200), (250, 50), (100, 50), (100, 200), (0, 200)])
    lines = swath_lines(u, 10, angle=0.0)
    upper = [ln for ln in lines if ln.coords[0][1] > 50]
    assert upper and all(ln.coords[0][0] == pytest.approx(0) and ln.coords[1][0] == pytest.approx(100) for ln in upper)
    both = swath_lines(u, 10, angle=0.0, pieces="all")
    assert len(both) == len(lines) + len(upper)


def test_hand_computed_distances_on_two_rectangles():
    farm = two_rectangles()
    # working area 252 x 152 at headland 24: 13 lines per field, y = 28, 40, .., 172, x from 24 to 276
    assert farm.n_lines == 26 and [ln.field for ln in farm.lines] == [0] * 13 + [1] * 13
    assert farm.lines[0].entrances == ((24.0, 28.0), (276.0, 28.0))
    assert farm.lines[0].length == pytest.approx(252)
    d = farm.distance()
    assert d[0, 1, 0, 0] == pytest.approx(28 + 24)  # depot -> road up x = 0 -> connector
    assert d[0, 1, 0, 1] == pytest.approx(300 + 28 + 24)  # along y = 0, up x = 300, connector
    assert d[1, 2, 0, 0] == pytest.approx(12)  # headland link between neighbouring lines
    assert d[1, 2, 1, 1] == pytest.approx(12)
    assert d[1, 2, 0, 1] == pytest.approx(24 + 28 + 300 + 40 + 24)  # around the field: no crossing the crop
    assert d[1, 1, 0, 1] == pytest.approx(24 + 28 + 300 + 28 + 24)
    # field 1 line 14 entrance 0 is at x = 324, reached from line 1's entrance 1 over the shared road x = 300
    assert farm.lines[13].entrances[0] == (324.0, 28.0)
    assert d[1, 14, 1, 0] == pytest.approx(48)


def test_entrance_zero_on_one_side_and_ranks_in_order():
    farm = two_rectangles()
    for f in (0, 1):
        lines = [ln for ln in farm.lines if ln.field == f]
        assert [ln.rank for ln in lines] == list(range(len(lines)))
        x0 = {ln.entrances[0][0] for ln in lines}
        assert len(x0) == 1  # all entrance 0 on the same (left) side
        assert all(ln.entrances[1][0] > ln.entrances[0][0] for ln in lines)
    inst = farm.to_instance(fleet("paper4"))
    assert inst.line_field.tolist() == [-1] + [0] * 13 + [1] * 13
    assert inst.line_rank.tolist() == [0] + list(range(13)) * 2


def test_path_polyline_follows_the_graph():
    farm = two_rectangles()
    xy = farm.path_xy(1, 0, 2, 1)
    assert tuple(xy[0]) == farm.lines[0].entrances[0] and tuple(xy[-1]) == farm.lines[1].entrances[1]
    assert np.hypot(*np.diff(xy, axis=0).T).sum() == pytest.approx(farm.distance()[1, 2, 0, 1])


def test_concave_field_with_hole_and_roads():
    ell = Polygon([(0, 0), (400, 0), (400, 150), (150, 150), (150, 400), (0, 400)])
    holed = Polygon([(500, 0), (900, 0), (900, 300), (500, 300)], [[(620, 100), (720, 100), (720, 180), (620, 180)]])
    roads = [[(400, 0), (500, 0)], [(400, 150), (500, 150)]]
    for pieces in ("longest", "all"):
        farm = build_farm([ell, holed], 12, depot=(450, -40), roads=roads, pieces=pieces)
        inst = farm.to_instance(fleet("paper4"))
        d = inst.distance
        assert np.array_equal(d, d.transpose(1, 0, 3, 2))
        assert inst.obeys_triangle()
        hole = Polygon(holed.interiors[0])
        assert not any(LineString(ln.entrances).intersects(hole.buffer(24 - 1e-6)) for ln in farm.lines)
        assert_no_edge_on_a_line(farm)
        # the depot is off the roads: joined by a 40 m connector to (450, 0)
        assert min(d[0, j, 0, b] for j in range(1, inst.n_lines + 1) for b in (0, 1)) > 40
    with_both = build_farm([holed], 12, pieces="all").n_lines
    assert with_both > build_farm([holed], 12).n_lines  # the obstacle splits lines in two


def test_given_angle_is_used():
    farm = build_farm([[(0, 0), (300, 0), (300, 100), (0, 100)]], 12, angles=[math.pi / 2])
    assert farm.angles == (math.pi / 2,)
    assert all(ln.entrances[0][0] == pytest.approx(ln.entrances[1][0]) for ln in farm.lines)
    assert farm.n_lines == math.ceil((300 - 48) / 12)


@pytest.mark.parametrize("fields, message", [
    ([], "fields: at least one"),
    ([[(0, 0), (10, 10), (10, 0), (0, 10)]], "fields[0]: not a valid polygon"),
    ([[(0, 0), (1, 0)]], "fields[0]: outline needs at least 3 points"),
    ([[(0, 0), (40, 0), (40, 40), (0, 40)]], "no working line fits"),
])
def test_bad_geometry_names_the_field(fields, message):
    with pytest.raises(EdvrpError, match=message.replace("[", r"\[").replace("]", r"\]")):
        build_farm(fields, 12)


def test_bad_swath_and_headland():
    sq = [[(0, 0), (300, 0), (300, 300), (0, 300)]]
    with pytest.raises(EdvrpError, match="swath_width"):
        build_farm(sq, 0)
    with pytest.raises(EdvrpError, match="headland"):
        build_farm(sq, 12, headland=-1)


def test_the_line_crossing_check_catches_an_edge_along_a_line():
    farm = two_rectangles()
    assert_no_edge_on_a_line(farm)
    a, b = farm.entrance_nodes[3]
    farm.graph.add_edge(int(a), int(b), kind="line")  # a machine driving idle along line 3
    with pytest.raises(AssertionError):
        assert_no_edge_on_a_line(farm)


def test_disconnected_field_is_refused_naming_it():
    a = [(0, 0), (300, 0), (300, 200), (0, 200)]
    b = [(400, 0), (700, 0), (700, 200), (400, 200)]  # 100 m away, no road
    with pytest.raises(EdvrpError, match=r"fields\[1\]: entrance 0 of line 14 has no passable path to the depot"):
        build_farm([a, b], 12, depot=(0, 0))
    joined = build_farm([a, b], 12, depot=(0, 0), roads=[[(300, 100), (400, 100)]])
    assert joined.distance()[0, 14, 0, 0] == pytest.approx(300 + 100 + 100 + 72 + 24)


def test_zero_headland_puts_entrances_on_the_road():
    farm = build_farm([[(0, 0), (120, 0), (120, 60), (0, 60)]], 12, headland=0, depot=(0, 0))
    assert farm.n_lines == 5 and farm.lines[0].entrances == ((0.0, 6.0), (120.0, 6.0))
    d = farm.distance()
    assert d[0, 1, 0, 0] == pytest.approx(6) and d[0, 1, 0, 1] == pytest.approx(126)
    assert d[1, 2, 0, 0] == pytest.approx(12)
    assert_no_edge_on_a_line(farm)


def test_rates_give_demands_per_hectare_and_refill_yards_sites():
    sq = [(0, 0), (300, 0), (300, 200), (0, 200)]
    farm = build_farm([sq], 12, depot=(0, 0), rates=[150.0], yards=[("tap", (300, 0)), ("shed", (0, 200))],
                      yard_refill=[False, True])
    q = farm.line_demand()
    assert q is not None and q[0] == 0
    assert q[1:] == pytest.approx([150.0 * 12 * ln.length / 1e4 for ln in farm.lines])
    assert farm.refill_sites() == (0, farm.n_lines + 2)
    plain = build_farm([sq], 12, depot=(0, 0))
    assert plain.line_demand() is None and plain.refill_sites() is None and plain.rates == ()
    with pytest.raises(EdvrpError, match=r"rates: 2 given for 1 fields"):
        build_farm([sq], 12, rates=[1.0, 2.0])
    with pytest.raises(EdvrpError, match=r"fields\[0\]: rate = -1 must be >= 0"):
        build_farm([sq], 12, rates=[-1.0])
