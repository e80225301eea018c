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
