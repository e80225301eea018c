"""The GeoJSON reader: projection, swath counts, holes, concave fields, roads and the depot, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import Geod
from shapely.geometry import LineString, Point, Polygon

from instances.errors import EdvrpError
from instances.formats.geojson_in import ROAD_SNAP, parse_geojson
from instances.formats.geojson_out import to_geojson
from instances.formats.io import read_json
from instances.geometry.crs import FarmCRS
from tests.helpers import EXAMPLE_NAMES, EXAMPLES, Drawer, collection, feature, rectangle

GEOD = Geod(ellps="WGS84")
W, H = 12.0, 24.0


def lines_xy(farm):
    return [LineString(ln.entrances) for ln in farm.lines]


def offset_of(ln, angle):
    n = np.array([-math.sin(angle), math.cos(angle)])
    return float(np.asarray(ln.entrances[0]) @ n)


# -- projection ------------------------------------------------------------------
def test_examples_record_their_utm_crs(geojson_examples):
    assert [geojson_examples[n].meta["crs"]["epsg"] for n in EXAMPLE_NAMES] == [32632, 32755, 32615]
    for inst in geojson_examples.values():
        off = inst.meta["crs"]["offset"]
        assert off[0] % 1000 == 0 and off[1] % 1000 == 0
        xy = np.concatenate([np.asarray(f.exterior.coords) for f in inst.farm.fields])
        assert xy.min() >= 0 and xy.max() < 5000  # small numbers in the farm frame


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_projected_distances_match_geodesic(geojson_examples, name):
    """Every pair of field vertices: UTM distance within 0.5 % (in fact < 0.05 %) of the geodesic."""
    inst = geojson_examples[name]
    raw = read_json(EXAMPLES / f"{name}.geojson")
    lonlat, xy = [], []
    fields = [f for f in raw["features"] if f["geometry"]["type"] == "Polygon"]
    for f, poly in zip(fields, inst.farm.fields):
        ring = np.asarray(f["geometry"]["coordinates"][0])[:-1]
        lonlat.append(ring)
        xy.append(np.asarray(poly.exterior.coords)[:-1])
    lonlat, xy = np.concatenate(lonlat), np.concatenate(xy)
    i, j = np.triu_indices(len(xy), 1)
    _, _, geo = GEOD.inv(lonlat[i, 0], lonlat[i, 1], lonlat[j, 0], lonlat[j, 1])
    proj = np.hypot(*(xy[i] - xy[j]).T)
    keep = geo > 1.0  # shared corners appear twice
    rel = np.abs(proj[keep] - geo[keep]) / geo[keep]
    assert rel.max() < 0.005
    assert rel.max() < 0.0005  # UTM scale factor within a zone: |k - 1| < 0.05 % here
    # working lines too: their lengths against the geodesic between their exported ends
    crs = FarmCRS.from_dict(inst.meta["crs"])
    for ln in inst.farm.lines[::5]:
        (lo0, la0), (lo1, la1) = crs.inverse(np.array(ln.entrances))
        assert ln.length == pytest.approx(GEOD.inv(lo0, la0, lo1, la1)[2], rel=0.005)


# -- swath count on a rectangle ---------------------------------------------------
@pytest.mark.parametrize("width, expected", [(100, 5), (108, 5), (109, 6), (60, 1), (49, 1), (73, 3)])
def test_swath_count_on_rectangle(width, expected):
    """A 240 m x b rectangle, w 12, h 24: ceil((b - 2 h) / w) lines along the long side, centred, w apart."""
    assert expected == max(1, math.ceil((width - 2 * H) / W))
    d = Drawer(metric=True)
    inst = parse_geojson(collection(d.field(rectangle(0, 0, 240, width)), d.depot((0, 0))), W, H, metric=True)
    farm = inst.farm
    assert farm.n_lines == expected
    ys = sorted(ln.entrances[0][1] for ln in farm.lines)
    first = H + 0.5 * ((width - 2 * H) - (expected - 1) * W)
    np.testing.assert_allclose(ys, first + W * np.arange(expected), atol=1e-9)
    for ln in farm.lines:
        assert ln.entrances[0][1] == pytest.approx(ln.entrances[1][1])  # along x, the long side
        assert ln.length == pytest.approx(240 - 2 * H)


def test_swath_count_in_lonlat_and_default_headland():
    """The same rule after the UTM projection (100 x 240 m drawn true-north in lon/lat), h = 2 w by default."""
    d = Drawer(lon0=8.3, lat0=47.1)
    inst = parse_geojson(collection(d.field(rectangle(0, 0, 100, 240)), d.depot((0, 0))), W)
    assert inst.farm.headland == 2 * W
    assert inst.n_lines == math.ceil((100 - 2 * 2 * W) / W) == 5
    assert all(ln.length == pytest.approx(240 - 4 * W, rel=1e-3) for ln in inst.farm.lines)


def test_swath_angle_property_is_a_true_direction():
    """swath_angle_deg is counted from true east: a 310 x 200 m field rotated 30 degrees."""
    rot = np.radians(30.0)
    R = np.array([[math.cos(rot), -math.sin(rot)], [math.sin(rot), math.cos(rot)]])
    shape = (np.array(rectangle(0, 0, 310, 200)) @ R.T).tolist()
    d = Drawer()
    for angle, count, azimuth in [(30.0, 13, 60.0), (120.0, 22, 150.0), (None, 13, 60.0)]:
        props = {} if angle is None else {"swath_angle_deg": angle}
        inst = parse_geojson(collection(d.field(shape, **props), d.depot((0, 0))), W)
        assert inst.n_lines == count == math.ceil(((310 if angle == 120 else 200) - 2 * 2 * W) / W)
        fc = to_geojson(inst)
        for f in fc["features"]:
            if f["properties"]["kind"] == "line":
                (lo0, la0), (lo1, la1) = f["geometry"]["coordinates"]
                az = GEOD.inv(lo0, la0, lo1, la1)[0] % 180.0
                assert az == pytest.approx(azimuth, abs=0.01)
        field = next(f for f in fc["features"] if f["properties"]["kind"] == "field")
        assert field["properties"]["swath_angle_deg"] % 180 == pytest.approx((90 - azimuth) % 180, abs=1e-3)


# -- holes and concave fields ----------------------------------------------------------
POND = [(150, 100), (250, 110), (240, 200), (160, 190)]


@pytest.mark.parametrize("pieces", ["all", "longest"])
def test_field_with_a_hole(pieces):
    d = Drawer(metric=True)
    inst = parse_geojson(collection(d.field(rectangle(0, 0, 400, 300), [POND]), d.depot((0, 0))),
                         W, H, metric=True, pieces=pieces)
    farm = inst.farm
    pond = Polygon(POND)
    for ln in lines_xy(farm):
        assert ln.distance(pond) >= H - 1e-6  # no line crosses the pond, nor its headland
    inner = pond.buffer(-1e-6)
    for p, q, kind in farm.edges_xy():
        assert LineString([p, q]).intersection(inner).length == 0, kind
    offsets = [round(offset_of(ln, farm.angles[0]), 6) for ln in farm.lines]
    split = [o for o in set(offsets) if offsets.count(o) == 2]
    if pieces == "longest":
        assert not split and farm.n_lines == 21
        return
    assert farm.n_lines == 21 + len(split) and len(split) == 13  # both sides of the pond are worked
    # from the end of a piece west of the pond to the facing end east of it: around the pond
    o = min(split, key=lambda v: abs(v - 150.0))  # the line through the pond's middle
    west, east = sorted((ln for ln in farm.lines if round(offset_of(ln, farm.angles[0]), 6) == o),
                        key=lambda ln: ln.entrances[0][0])
    a_w = 1 if west.entrances[1][0] > west.entrances[0][0] else 0
    a_e = 0 if east.entrances[0][0] < east.entrances[1][0] else 1
    path = LineString(farm.path_xy(west.id, a_w, east.id, a_e))
    straight = math.dist(west.entrances[a_w], east.entrances[a_e])
    assert path.intersection(inner).length == 0
    assert inst.distance[west.id, east.id, a_w, a_e] == pytest.approx(path.length)
    assert path.length > straight + 1.0


def test_concave_l_field():
    L = [(0, 0), (320, 0), (320, 140), (140, 140), (140, 305), (0, 305)]
    d = Drawer(metric=True)
    inst = parse_geojson(collection(d.field(L), d.depot((0, 0))), W, H, metric=True)
    farm = inst.farm
    field, area = farm.fields[0], farm.working_areas[0]
    assert area.equals(field.buffer(-H, join_style="mitre"))  # one piece, nothing dropped
    assert farm.n_lines == math.ceil((305 - 2 * H) / W) == 22  # along x across the L's height
    for ln in lines_xy(farm):
        assert area.buffer(1e-6).covers(ln)
    notch = field.convex_hull.difference(field).buffer(-1e-6)
    for p, q, kind in farm.edges_xy():
        assert LineString([p, q]).intersection(notch).length == 0, kind
    # lines at y = 26.5 + 12 k; those below the foot's working edge y = 140 - h run the whole foot
    first = H + 0.5 * ((305 - 2 * H) - 21 * W)
    foot = math.floor((140 - H - first) / W) + 1
    lengths = sorted(ln.length for ln in farm.lines)
    assert foot == 8 and lengths == pytest.approx([140 - 2 * H] * (22 - foot) + [320 - 2 * H] * foot)
    assert np.isfinite(inst.distance).all()


def test_concave_u_field_works_both_arms():
    """Lines across a U are cut by the notch; pieces='all' works both pieces, idle legs go round."""
    U = [(0, 0), (300, 0), (300, 262), (200, 262), (200, 100), (100, 100), (100, 262), (0, 262)]
    d = Drawer(metric=True)
    inst = parse_geojson(collection(d.field(U, swath_angle_deg=0), d.depot((0, 0))), W, H, metric=True)
    farm = inst.farm
    arms = [ln for ln in farm.lines if ln.entrances[0][1] > 100 + H]
    assert len(arms) % 2 == 0 and arms
    assert {round(ln.length, 6) for ln in arms} == {100 - 2 * H}
    notch = Polygon([(100, 100), (200, 100), (200, 262), (100, 262)]).buffer(-1e-6)
    for p, q, kind in farm.edges_xy():
        assert LineString([p, q]).intersection(notch).length == 0, kind
    left = min(arms, key=lambda ln: ln.entrances[1][0])
    right = next(ln for ln in arms if ln is not left and ln.entrances[0][1] == pytest.approx(left.entrances[0][1]))
    gap = right.entrances[0][0] - left.entrances[1][0]
    y = left.entrances[0][1]
    # round the notch's bottom (y = 100): horizontal travel >= gap, vertical >= 2 (y - 100) (Minkowski)
    assert inst.distance[left.id, right.id, 1, 0] >= math.hypot(gap, 2 * (y - 100)) - 1e-6


# -- roads and the depot ---------------------------------------------------------------
def test_road_and_depot_of_the_l_example(geojson_examples):
    inst = geojson_examples["l_field_road"]
    farm = inst.farm
    assert len(farm.roads) == 2
    assert farm.graph.points[farm.depot_node] == pytest.approx(farm.depot)
    kinds = {farm.graph.kinds[min(e), max(e)] for e in farm.graph.edges if farm.depot_node in e}
    assert kinds == {"road"}  # the depot is on the lane, not linked by a straight connector
    # every entrance of the east field reaches the depot only over the roads: d >= the lane length
    lane = farm.roads[1].length
    east = np.flatnonzero(inst.line_field == 1)
    assert inst.distance[0, east].min() > lane


def test_depot_off_the_field_gets_a_connector(geojson_examples):
    farm = geojson_examples["pond_field"].farm
    (e,) = farm.edges_xy("depot")
    assert math.dist(e[0], e[1]) == pytest.approx(farm.fields[0].exterior.distance(Point(farm.depot)), abs=1e-6)
    assert 24 < math.dist(e[0], e[1]) < 26.5  # drawn 25.2 m west of the edge


@pytest.mark.parametrize("short, ok", [(3.0, True), (ROAD_SNAP + 3.0, False)])
def test_road_end_near_a_boundary_is_joined(short, ok):
    d = Drawer(metric=True)
    fc = collection(d.field(rectangle(0, 0, 300, 200)), d.road([(150, -80), (150, -short)]), d.depot((150, -80)))
    if not ok:
        with pytest.raises(EdvrpError, match=r"features\[0\]: not reachable from features\[2\] \(depot\)"):
            parse_geojson(fc, W, H, metric=True)
        return
    farm = parse_geojson(fc, W, H, metric=True).farm
    assert tuple(farm.roads[0].coords[-1]) == pytest.approx((150.0, 0.0))


def test_multipolygon_feature_is_several_fields():
    d = Drawer()
    a, b = rectangle(0, 0, 200, 150), rectangle(200, 0, 420, 150)
    mp = feature("MultiPolygon", [[d.ring(a)], [d.ring(b)]], name="pair")
    inst = parse_geojson(collection(mp, d.depot((200, 0))), W)
    assert inst.farm.n_fields == 2
    assert [(f["feature"], f["part"], f["name"]) for f in inst.meta["source"]["fields"]] == \
        [(0, 0, "pair"), (0, 1, "pair")]
    assert set(inst.line_field[1:]) == {0, 1}


# -- bad input ---------------------------------------------------------------------
def _bad_cases():
    d = Drawer()
    m = Drawer(metric=True)
    rect = rectangle(0, 0, 300, 200)
    bowtie = [(0, 0), (300, 200), (300, 0), (0, 200)]
    return [
        ("self-intersecting", collection(d.field(bowtie, name="bow"), d.depot((0, 0))),
         r"features\[0\] \(field 'bow'\): not a valid polygon \(Self-intersection"),
        ("too small", collection(d.field(rect), d.field(rectangle(300, 0, 340, 200), name="strip"),
                                 d.depot((0, 0))),
         r"features\[1\] \(field 'strip'\): too small for one swath: nothing is left inside a 24 m headland"),
        ("no fields", collection(d.depot((0, 0))), r"no field: the file has no Polygon"),
        ("no depot", collection(d.field(rect)), r"no depot: add a Point feature"),
        ("depot far", collection(d.field(rect), d.depot((900, 100))),
         r"features\[1\] \(depot\): (599|600) m from the nearest field boundary or road \(at most 100 m\)"),
        ("depot on a lone road", collection(d.field(rect), d.road([(400, 0), (400, 300)]), d.depot((400, 10))),
         r"features\[0\]: not reachable from features\[2\] \(depot\) \(nearest: road features\[1\]\)"),
        ("depot in the crop", collection(d.field(rect), d.depot((150, 100))),
         r"features\[1\] \(depot\): lies inside the worked area of features\[0\]"),
        ("two depots", collection(d.field(rect), d.depot((0, 0)), d.depot((1, 0))),
         r"features\[2\]: a second depot \(the first is features\[1\]\)"),
        ("bad angle", collection(d.field(rect, swath_angle_deg="north"), d.depot((0, 0))),
         r"features\[0\]: property 'swath_angle_deg' = 'north' is not a number"),
        ("bad role", collection(d.field(rect), feature("Point", d.pts([(0, 0)])[0], role="depo")),
         r"features\[1\]: property 'role' = 'depo' is not one of field, depot, yard, road, derived"),
        ("point without role", collection(d.field(rect), feature("Point", d.pts([(0, 0)])[0])),
         r"features\[1\]: a Point must have \"role\": \"depot\""),
        ("metric as lonlat", collection(m.field(rect), m.depot((0, 0))),
         r"features\[0\]: \(300, 0\) is not a lon/lat position \(metric coordinates\? pass --metric"),
        ("overlap", collection(d.field(rect), d.field(rectangle(200, 0, 500, 200)), d.depot((0, 0))),
         r"features\[0\] and features\[1\] overlap \(\d+\.\d m\^2\): fields may share edges but not area"),
        ("not geojson", {"format": "edvrp-instance/1"}, r"type null is not 'FeatureCollection' or 'Feature'"),
        ("bad position", collection(feature("Polygon", [[[0, 0], [1, "x"], [1, 1], [0, 0]]]), d.depot((0, 0))),
         r"features\[0\].geometry.coordinates\[0\]\[1\]\[1\] = 'x' is not a number"),
        ("line string without role", collection(d.field(rect), feature("LineString", d.pts([(0, 0), (1, 1)]))),
         r"features\[1\]: a LineString must have \"role\": \"road\""),
    ]


@pytest.mark.parametrize("case, data, pattern", _bad_cases(), ids=[c[0] for c in _bad_cases()])
def test_bad_input_names_the_feature(case, data, pattern):
    with pytest.raises(EdvrpError, match=pattern) as exc:
        parse_geojson(data, W)
    assert "\n" not in str(exc.value)


def test_bad_options():
    d = Drawer()
    fc = collection(d.field(rectangle(0, 0, 300, 200)), d.depot((0, 0)))
    with pytest.raises(EdvrpError, match="--swath-width"):
        parse_geojson(fc, -1.0)
    with pytest.raises(EdvrpError, match="--crs: 'EPSG:999999' is not a known"):
        parse_geojson(fc, W, crs="EPSG:999999")
    with pytest.raises(EdvrpError, match="--metric contradicts the lon/lat CRS"):
        parse_geojson(fc, W, metric=True, crs="EPSG:4326")
    with pytest.raises(EdvrpError, match="--machines and --fleet"):
        parse_geojson(fc, W, machines=2, fleet="paper4")
    assert parse_geojson(fc, W, machines=3, seed=5).machines == \
        parse_geojson(fc, W, machines=3, seed=5).machines != parse_geojson(fc, W, machines=3, seed=6).machines


def test_working_area_falling_apart_warns(caplog):
    """A dumbbell whose neck is narrower than 2 h: only the larger bell is worked, and the user is told."""
    bell = [(0, 0), (200, 0), (200, 90), (260, 90), (260, 0), (400, 0), (400, 160), (260, 160), (260, 110),
            (200, 110), (200, 200), (0, 200)]
    d = Drawer(metric=True)
    with caplog.at_level("WARNING", logger="instances.formats.geojson_in"):
        inst = parse_geojson(collection(d.field(bell, name="dumbbell"), d.depot((0, 0))), W, H, metric=True)
    assert "features[0] (field 'dumbbell'): the working area falls apart" in caplog.text
    assert max(x for ln in inst.farm.lines for x, _ in ln.entrances) < 200  # the west bell only


# -- limits: vertices per ring and per file, GEOS failures, the UTM range ------------------------------
def _circle(n: int, r: float = 300.0) -> list[tuple[float, float]]:
    t = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return [(r * math.cos(a), r * math.sin(a)) for a in t]


def test_a_ring_at_the_vertex_cap_is_read_and_one_past_it_refused():
    from instances.formats.geojson_in import MAX_RING_VERTICES

    m = Drawer(metric=True)
    ring = _circle(MAX_RING_VERTICES)
    inst = parse_geojson(collection(m.field(ring, name="round"), m.depot(ring[0])), W, metric=True)
    assert len(inst.farm.fields[0].exterior.coords) == MAX_RING_VERTICES + 1  # kept as drawn, closed
    big = collection(m.field(_circle(MAX_RING_VERTICES + 1), name="round"), m.depot(ring[0]))
    with pytest.raises(EdvrpError, match=rf"^big.geojson: features\[0\].geometry.coordinates\[0\]: "
                                         rf"{MAX_RING_VERTICES + 1} positions, more than {MAX_RING_VERTICES} "
                                         r"in one ring or road"):
        parse_geojson(big, W, metric=True, where="big.geojson")


def test_a_50000_vertex_sawtooth_is_refused_before_any_geometry(monkeypatch):
    from instances.formats import geojson_in as geojson

    def no_geometry(*a, **k):
        raise AssertionError("the geometry was built")

    monkeypatch.setattr(geojson, "_field_polygon", no_geometry)
    m = Drawer(metric=True)
    top = [(600.0 - 600.0 * k / 24_999, 300.0 + 5.0 * (k % 2)) for k in range(25_000)]
    saw = [(0.0, 0.0), (600.0, 0.0), *top]
    with pytest.raises(EdvrpError, match=r"features\[0\].geometry.coordinates\[0\]: 25002 positions"):
        parse_geojson(collection(m.field(saw), m.depot((0, 0))), W, metric=True)


def test_the_file_vertex_cap_names_the_feature_that_passes_it():
    from instances.formats.geojson_in import MAX_FILE_VERTICES, MAX_RING_VERTICES

    m = Drawer(metric=True)
    per = MAX_RING_VERTICES
    k = MAX_FILE_VERTICES // per  # fields at the ring cap; the next one passes the file cap
    fields = [m.field([(x + 1000.0 * i, y) for x, y in _circle(per, 300.0)]) for i in range(k + 1)]
    with pytest.raises(EdvrpError, match=rf"f.geojson: features\[{k}\]: the file has more than "
                                         rf"{MAX_FILE_VERTICES} positions in its rings and roads"):
        parse_geojson(collection(*fields, m.depot((300, 0))), W, metric=True, where="f.geojson")


def test_a_geos_failure_is_one_line_naming_the_file_and_the_feature(monkeypatch):
    from shapely.errors import GEOSException

    from instances.formats import geojson_in as geojson

    def bad_alloc(poly, h):
        raise GEOSException("std::bad_alloc")

    monkeypatch.setattr(geojson, "working_area", bad_alloc)
    m = Drawer(metric=True)
    fc = collection(m.field(rectangle(0, 0, 300, 200), name="north"), m.depot((0, 0)))
    with pytest.raises(EdvrpError) as exc:
        parse_geojson(fc, W, metric=True, where="g.geojson")
    assert str(exc.value) == ("g.geojson: features[0] (field 'north'): the geometry cannot be built "
                              "(std::bad_alloc)")


@pytest.mark.parametrize("lat", [89.9993, -80.5, 84.01])
def test_a_field_outside_the_utm_range_names_the_file_and_the_feature(lat):
    d = Drawer(lon0=11.622, lat0=lat)
    fc = collection(d.depot((0, 0)), d.field(rectangle(0, 0, 30, 20), name="pole"))
    with pytest.raises(EdvrpError, match=r"^pole.geojson: features\[1\] \(field 'pole'\): \(11.622, "
                                         r"-?\d+\.\d+\) is outside the UTM range \(lon -180..180, lat -80..84\)"):
        parse_geojson(fc, W, where="pole.geojson")


# -- capacity: field rates, refill yards, machine tanks ---------------------------------------------------
def _tank_farm(**yard_props):
    d = Drawer(metric=True)
    yard = feature("Point", d.pts([(500, 0)])[0], role="yard", name="tap", **yard_props)
    return collection(d.field(rectangle(0, 0, 300, 200), name="wheat", rate=200),
                      d.field(rectangle(300, 0, 500, 200), name="barley"), d.depot((0, 0)), yard)


def test_field_rate_property_gives_the_line_demands():
    inst = parse_geojson(_tank_farm(refill=True), W, metric=True, capacity=500, refill_s=120)
    farm = inst.farm
    assert farm.rates == (200.0, None) and inst.capacitated
    for ln in farm.lines:  # q_i = rate x w x l_i / 10,000
        assert inst.demand[ln.id] == pytest.approx((200.0 if ln.field == 0 else 0.0) * W * ln.length / 1e4)
    assert inst.refill_sites == (0, inst.n_lines + 1)
    assert all(m.capacity == 500 and m.refill_s == 120 for m in inst.machines)


def test_default_rate_fills_the_fields_without_one_and_the_farm_file_keeps_it():
    from instances.formats.farmio import instance_from_farm_dict, instance_to_farm_dict

    inst = parse_geojson(_tank_farm(), W, metric=True, capacity=500, rate=50)
    assert inst.farm.rates == (200.0, 50.0) and inst.refill_sites == (0,)  # the yard is no refill site
    back = instance_from_farm_dict(instance_to_farm_dict(inst), "rt")
    assert np.array_equal(back.demand, inst.demand) and back.machines == inst.machines


def test_without_rates_and_capacities_the_import_is_as_before():
    fc = _tank_farm()
    fc["features"][0]["properties"].pop("rate")
    inst = parse_geojson(fc, W, metric=True)
    assert inst.line_demand is None and inst.refill_sites is None and inst.farm.rates == ()


@pytest.mark.parametrize("edit, kw, pattern", [
    (lambda fc: fc["features"][0]["properties"].update(rate=-2), {},
     r"^g: features\[0\] \(field 'wheat'\): property 'rate' = -2 must be >= 0"),
    (lambda fc: fc["features"][3]["properties"].update(refill="yes"), {},
     r"^g: features\[3\] \(yard 'tap'\): property 'refill' = 'yes' must be true or false$"),
    (lambda fc: None, {"capacity": 10},
     r"^g: features\[0\] \(field 'wheat'\): property 'rate' = 200: its line 1 \(252.0 m x 12 m\) needs 60.48, "
     r"more than the largest machine capacity 10"),
    (lambda fc: None, {"capacity": 1000, "rate": 1e4},
     r"^g: features\[1\] \(field 'barley'\): --rate = 10000: its line \d+ "),
    (lambda fc: None, {"capacity": -1}, r"^--capacity/--refill-s: machine '\w+': capacity = -1"),
])
def test_bad_capacity_input_names_the_feature(edit, kw, pattern):
    fc = _tank_farm()
    edit(fc)
    with pytest.raises(EdvrpError, match=pattern) as exc:
        parse_geojson(fc, W, metric=True, where="g", **kw)
    assert "\n" not in str(exc.value)
