"""GeoJSON export (instances.formats.geojson_out): round trips of the examples, metric farms."""

from __future__ import annotations

import json

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.formats.geojson_in import parse_geojson, read_geojson
from instances.formats.geojson_out import dumps, to_geojson
from instances.formats.io import read_json
from instances.generate.generator import generate_instance
from instances.geometry.crs import FarmCRS
from tests.helpers import EXAMPLE_NAMES, EXAMPLES

W = 12.0


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_round_trip_geojson(geojson_examples, name, tmp_path):
    inst = geojson_examples[name]
    raw = read_json(EXAMPLES / f"{name}.geojson")
    fc = json.loads(dumps(to_geojson(inst)))
    kinds = [f["properties"]["kind"] for f in fc["features"]]
    assert kinds.count("line") == inst.n_lines and kinds.count("entrance") == 2 * inst.n_lines
    assert kinds.count("field") == inst.farm.n_fields and kinds.count("depot") == 1
    # the field outlines come back in lon/lat as drawn (to 1e-9 degree, ~0.1 mm)
    src = [f for f in raw["features"] if f["geometry"]["type"] == "Polygon"]
    out = [f for f in fc["features"] if f["properties"]["kind"] == "field"]
    for a, b in zip(src, out):
        assert len(a["geometry"]["coordinates"]) == len(b["geometry"]["coordinates"])
        for ra, rb in zip(a["geometry"]["coordinates"], b["geometry"]["coordinates"]):
            np.testing.assert_allclose(np.asarray(ra), np.asarray(rb), atol=1e-9)
        assert b["properties"]["name"] == a["properties"]["name"]
    # entrances: forward-projected back onto the farm's coordinates (to 1e-6 m)
    crs = FarmCRS.from_dict(inst.meta["crs"])
    ent = np.array([f["geometry"]["coordinates"] for f in fc["features"] if f["properties"]["kind"] == "entrance"])
    want = np.array([ln.entrances[a] for ln in inst.farm.lines for a in (0, 1)])
    np.testing.assert_allclose(crs.forward(ent), want, atol=1e-6)
    # the export is importable again (derived features skipped) and gives the same farm
    path = tmp_path / "out.geojson"
    path.write_text(dumps(fc))
    again = read_geojson(path, W)
    assert again.meta["crs"] == inst.meta["crs"]
    np.testing.assert_array_equal(again.line_field, inst.line_field)
    np.testing.assert_allclose(again.distance, inst.distance, atol=1e-5)
    # and so is a metric export in the UTM CRS (legacy crs member)
    metric = to_geojson(inst, lonlat=False)
    assert metric["crs"]["properties"]["name"] == f"urn:ogc:def:crs:EPSG::{crs.epsg}"
    again = parse_geojson(metric, W)
    np.testing.assert_allclose(again.distance, inst.distance, atol=1e-6)


def test_farm_without_crs_exports_metres():
    inst = generate_instance(fields=2, seed=3, swath_width=24.0)
    fc = to_geojson(inst)
    assert fc["edvrp"]["coordinates"] == "metres" and "crs" not in fc
    depot = next(f for f in fc["features"] if f["properties"]["kind"] == "depot")
    assert depot["geometry"]["coordinates"] == list(inst.farm.depot)
    with pytest.raises(EdvrpError, match="has no recorded CRS"):
        to_geojson(inst, lonlat=True)


# -- capacity: the refill stops of a plan, rates and refill yards read back ---------------------------------
def _sprayed_plan():
    from instances.plans.construct import start_plan
    from instances.plans.refill import refill_plan
    from instances.solution import Solution

    inst = generate_instance(fields=2, machines=2, seed=1, preset="sprayer", capacity=300)
    plan = refill_plan(inst, Solution(start_plan(inst.without_capacity(), "time")), "time")
    assert plan.n_stops >= 2
    return inst, plan


def test_refill_stops_are_features_with_their_site_line_and_loads():
    from instances.evaluate import evaluate

    inst, plan = _sprayed_plan()
    fc = json.loads(dumps(to_geojson(inst, plan)))
    stops = [f["properties"] for f in fc["features"] if f["properties"]["kind"] == "refill"]
    assert len(stops) == plan.n_stops
    ev = evaluate(inst, plan)
    for k in range(inst.n_machines):
        mine = [s for s in stops if s["machine_index"] == k]
        assert [(s["after_lines"], s["site"]) for s in mine] == list(plan.stops(k))
        assert [s["stop"] for s in mine] == list(range(1, len(mine) + 1))
        route = plan.routes[k]
        used = float(inst.start_load[k])
        prev = 0
        for s in mine:  # the capacity used before the stop: the lines since the last one
            used += sum(inst.demand[p] for p, _ in route[prev:s["after_lines"]])
            assert s["load_before"] == pytest.approx(used) and s["load_after"] == 0.0
            assert s["after_line"] == route[s["after_lines"] - 1][0] and s["site_name"] == "depot"
            assert s["time_s"] == inst.refill_time[k] and s["load_before"] <= s["capacity"]
            used, prev = 0.0, s["after_lines"]
        legs = [f["properties"] for f in fc["features"] if f["properties"]["kind"] == "leg"
                and f["properties"]["machine_index"] == k]
        assert sum("to_site" in g for g in legs) == sum("from_site" in g for g in legs) == len(mine)
        # legs and stops sum to the route's values (its time after the ready time)
        assert sum(g["idle_m"] for g in legs) == pytest.approx(ev.idle[k])
        assert sum(g["time_s"] for g in legs) + sum(s["time_s"] for s in mine) == pytest.approx(
            ev.time[k] - inst.machines[k].ready_s)
        route_f = [f["properties"] for f in fc["features"] if f["properties"]["kind"] == "route"
                   and f["properties"]["machine_index"] == k]
        assert route_f[0]["stops"] == len(mine)
    plain = json.loads(dumps(to_geojson(inst.without_capacity(), plan.replace(refills=()))))
    assert not any(f["properties"]["kind"] == "refill" for f in plain["features"])


def test_rates_and_refill_yards_survive_export_and_import():
    from tests.helpers import Drawer, collection, feature, rectangle

    d = Drawer(metric=True)
    fc = collection(d.field(rectangle(0, 0, 300, 200), rate=120), d.depot((0, 0)),
                    feature("Point", d.pts([(300, 0)])[0], role="yard", name="tap", refill=True))
    inst = parse_geojson(fc, W, metric=True, capacity=400)
    out = json.loads(dumps(to_geojson(inst)))
    back = parse_geojson(out, W, metric=True, capacity=400)
    assert back.farm.rates == (120.0,) and back.refill_sites == inst.refill_sites == (0, inst.n_lines + 1)
    assert np.array_equal(back.demand, inst.demand)
