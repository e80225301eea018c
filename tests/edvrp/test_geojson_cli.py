"""``edvrp import geojson`` -> solve -> ``edvrp export --geojson`` -> render, and bad GeoJSON (exit 2)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from shapely.geometry import LineString

from edvrp.cli import main
from instances.crs import FarmCRS
from instances.evaluate import evaluate
from instances.io import load_instance, load_solution, read_json
from tests.instances.geojson_helpers import EXAMPLE_NAMES, EXAMPLES, Drawer, collection, rectangle


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def assert_bad(capsys, argv, pattern, written):
    code, out, err = run(capsys, *argv)
    assert code == 2, (argv, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert pattern in lines[0], lines[0]
    assert not written.exists()


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_example_end_to_end(capsys, tmp_path, name):
    farm, sol, gj, png = (tmp_path / f"{name}{s}" for s in (".json", "-sol.json", "-plan.geojson", ".png"))
    code, out, _ = run(capsys, "import", "geojson", EXAMPLES / f"{name}.geojson", "--swath-width", 12,
                       "-o", farm)
    assert code == 0 and "EPSG:32" in out
    code, out, _ = run(capsys, "solve", farm, "--method", "oga", "--objective", "time", "--population", 20,
                       "--generations", 10, "-o", sol)
    assert code == 0
    code, out, _ = run(capsys, "export", farm, sol, "--geojson", gj)
    assert code == 0 and "lon/lat (WGS84)" in out
    code, _, _ = run(capsys, "render", farm, sol, "-o", png)
    assert code == 0 and png.stat().st_size > 10_000

    inst, plan = load_instance(farm), load_solution(sol)
    ev = evaluate(inst, plan)
    fc = read_json(gj)
    assert fc["edvrp"]["values"] == pytest.approx(ev.values, rel=1e-12)
    crs = FarmCRS.from_dict(inst.meta["crs"])
    legs = [f for f in fc["features"] if f["properties"]["kind"] == "leg"]
    routes = [f for f in fc["features"] if f["properties"]["kind"] == "route"]
    assert len(routes) == sum(1 for r in plan.routes if r)
    for route in routes:
        p = route["properties"]
        k = p["machine_index"]
        assert p["machine"] == inst.machines[k].name and p["lines"] == len(plan.routes[k])
        assert (p["idle_m"], p["work_m"], p["time_s"], p["fuel_l"]) == pytest.approx(
            (ev.idle[k], ev.work[k], ev.time[k], ev.fuel[k]), rel=1e-12)
        mine = [f["properties"] for f in legs if f["properties"]["machine_index"] == k]
        assert [q["order"] for q in mine] == list(range(1, 2 * len(plan.routes[k]) + 2))
        assert [q["leg"] for q in mine] == ["idle", "work"] * len(plan.routes[k]) + ["idle"]
        assert [(q["line"], q["entrance"]) for q in mine if q["leg"] == "work"] == list(plan.routes[k])
        for key in ("idle_m", "work_m", "time_s", "fuel_l"):
            assert sum(q[key] for q in mine) == pytest.approx(p[key], rel=1e-9)
        xy = crs.forward(np.array(route["geometry"]["coordinates"]))
        assert xy[0] == pytest.approx(inst.farm.depot, abs=1e-6) and xy[-1] == pytest.approx(inst.farm.depot, abs=1e-6)
        assert LineString(xy).length == pytest.approx(p["idle_m"] + p["work_m"], rel=1e-9)
    for f in legs:  # each leg's geometry is as long as its metres: idle legs follow the passable graph
        q = f["properties"]
        xy = crs.forward(np.array(f["geometry"]["coordinates"]))
        assert LineString(xy).length == pytest.approx(q["idle_m"] + q["work_m"], rel=1e-9, abs=1e-6)


def test_export_matrix_and_geojson_together_and_metric(capsys, tmp_path):
    farm, matrix, gj = tmp_path / "f.json", tmp_path / "m.json", tmp_path / "f.geojson"
    assert run(capsys, "import", "geojson", EXAMPLES / "pond_field.geojson", "--swath-width", 24,
               "--headland", 30, "--machines", 2, "--seed", 4, "-o", farm)[0] == 0
    raw = read_json(farm)
    assert raw["headland"] == 30 and len(raw["machines"]) == 2 and raw["crs"]["epsg"] == 32615
    code, out, _ = run(capsys, "export", farm, "-o", matrix, "--geojson", gj, "--metric")
    assert code == 0 and "edvrp-matrix/1" in out and "metres" in out
    fc = read_json(gj)
    assert fc["crs"]["properties"]["name"] == "urn:ogc:def:crs:EPSG::32615"
    assert not any(f["properties"]["kind"] in ("leg", "route") for f in fc["features"])
    np.testing.assert_array_equal(load_instance(matrix).distance, load_instance(farm).distance)
    # the metric export imports back (its legacy crs member names the CRS) into the same farm
    again = tmp_path / "again.json"
    assert run(capsys, "import", "geojson", gj, "--swath-width", 24, "--headland", 30, "-o", again)[0] == 0
    np.testing.assert_allclose(load_instance(again).distance, load_instance(farm).distance, atol=1e-6)


def test_import_metric_file(capsys, tmp_path):
    d = Drawer(metric=True)
    src, farm = tmp_path / "m.geojson", tmp_path / "m.json"
    src.write_text(json.dumps(collection(d.field(rectangle(0, 0, 240, 100)), d.depot((0, 0)))))
    code, out, _ = run(capsys, "import", "geojson", src, "--swath-width", 12, "--metric", "-o", farm)
    assert code == 0 and "5 lines" in out and "local metric frame" in out
    assert "crs" not in read_json(farm)
    code, out, _ = run(capsys, "export", farm, "--geojson", tmp_path / "m-out.geojson")
    assert code == 0 and "metres" in out


def _write(tmp_path, data, name="bad.geojson"):
    p = tmp_path / name
    p.write_text(json.dumps(data))
    return p


def test_bad_geojson_exit_2(capsys, tmp_path):
    d = Drawer()
    rect = rectangle(0, 0, 300, 200)
    out = tmp_path / "farm.json"
    cases = [
        (collection(d.field([(0, 0), (300, 200), (300, 0), (0, 200)]), d.depot((0, 0))),
         "bad.geojson: features[0]: not a valid polygon (Self-intersection"),
        (collection(d.field(rect), d.field(rectangle(300, 0, 330, 200), name="strip"), d.depot((0, 0))),
         "features[1] (field 'strip'): too small for one swath"),
        (collection(d.field(rect), d.depot((800, 100))), "features[1] (depot): 500 m from the nearest field"),
        (collection(d.field(rect), d.road([(400, 0), (400, 300)]), d.depot((400, 10))),
         "features[0]: not reachable from features[2] (depot)"),
        (collection(d.field(rect)), "bad.geojson: no depot"),
        (collection(d.depot((0, 0))), "bad.geojson: no field"),
        (collection(), "bad.geojson: no field"),
    ]
    for data, pattern in cases:
        assert_bad(capsys, ["import", "geojson", _write(tmp_path, data), "--swath-width", 12, "-o", out],
                   pattern, out)
    garbled = tmp_path / "g.geojson"
    garbled.write_text("{ not json")
    assert_bad(capsys, ["import", "geojson", garbled, "--swath-width", 12, "-o", out], "malformed JSON", out)
    good = _write(tmp_path, collection(d.field(rect), d.depot((0, 0))), "good.geojson")
    assert_bad(capsys, ["import", "geojson", good, "--swath-width", 0, "-o", out], "--swath-width", out)
    assert_bad(capsys, ["import", "geojson", good, "--swath-width", 12, "--fleet", "nope", "-o", out],
               "fleet: 'nope' is not one of", out)
    assert_bad(capsys, ["import", "geojson", good, "--swath-width", 12, "--crs", "EPSG:4326", "--metric",
                        "-o", out], "--metric contradicts", out)


def test_bad_export_exit_2(capsys, tmp_path):
    farm, gj = tmp_path / "f.json", tmp_path / "x.geojson"
    assert run(capsys, "import", "geojson", EXAMPLES / "two_fields.geojson", "--swath-width", 12, "-o", farm)[0] == 0
    assert_bad(capsys, ["export", farm], "required: -o/--output or --geojson", gj)
    sol = tmp_path / "s.json"
    sol.write_text(json.dumps({"format": "edvrp-solution/1", "routes": [[[1, 0]], [], [], []]}))
    assert_bad(capsys, ["export", farm, sol, "-o", tmp_path / "m.json"], "only written with --geojson",
               tmp_path / "m.json")
    assert_bad(capsys, ["export", farm, sol, "--geojson", gj], "s.json: line 2 is never served", gj)
    matrix = tmp_path / "m.json"
    assert run(capsys, "export", farm, "-o", matrix)[0] == 0
    assert_bad(capsys, ["export", matrix, "--geojson", gj], "GeoJSON needs a farm", gj)
    assert_bad(capsys, ["export", farm, "--geojson", tmp_path / "no" / "x.geojson"], "cannot write file",
               tmp_path / "no" / "x.geojson")


def test_import_help_mentions_the_defaults(capsys):
    from instances.readers.geojson import MAX_DEPOT_GAP

    code, out, _ = run(capsys, "import", "geojson", "--help")
    assert code == 0
    text = " ".join(out.split())
    assert f"(default {MAX_DEPOT_GAP:g})" in text and "default 2 w" in text and "--swath-width" in text


def test_readme_walkthrough_runs(capsys, tmp_path, monkeypatch):
    """The README's GeoJSON -> rendered plan commands run as written (from the repository root)."""
    import re
    import shlex
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    text = (root / "README.md").read_text()
    block = re.search(r"## GIS farms.*?```\n(.*?)```", text, re.S).group(1)
    commands = [shlex.split(line.split("#")[0]) for line in block.strip().splitlines()]
    assert [c[:2] for c in commands] == [["edvrp", "import"], ["edvrp", "solve"], ["edvrp", "export"],
                                         ["edvrp", "render"]]
    monkeypatch.chdir(tmp_path)
    (tmp_path / "instances").symlink_to(root / "instances")
    for argv in commands:
        assert run(capsys, *argv[1:])[0] == 0, argv
    fc = read_json(tmp_path / "pond-plan.geojson")
    assert sum(f["properties"]["kind"] == "route" for f in fc["features"]) >= 1
    assert (tmp_path / "pond-plan.png").stat().st_size > 10_000
