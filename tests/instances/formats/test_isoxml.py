"""instances.formats.isoxml: ISO 11783-10 TASKDATA.XML (4.3) of a farm and a plan.

Every document is validated against the standard's XSD (tests/data/isoxml, the ISO 11783-10 V4-3
schema files) with lxml, and read back to the same lines (coordinates within 1e-7 degree), the
same entrances and the same order per machine.
"""

from __future__ import annotations

import datetime as dt
import os
from pathlib import Path

import numpy as np
import pytest
from lxml import etree  # a dev dependency: the XSD validation never skips

from heuristics.simple import simple_plan
from instances.errors import EdvrpError
from instances.formats.io import save_instance, save_matrix, save_solution
from instances.formats.isoxml import (
    PLN_BOUNDARY,
    PLN_HEADLAND,
    PLN_OBSTACLE,
    TASKDATA_FILE,
    read_isoxml,
    to_isoxml,
    write_isoxml,
)
from instances.generate.random_matrix import random_matrix_instance
from instances.geometry.crs import FarmCRS
from instances.plans.timeline import WORK, timeline
from instances.solution import Solution
from tests.helpers import EXAMPLE_NAMES, EXAMPLES

XSD = Path(__file__).resolve().parents[2] / "data" / "isoxml" / "ISO11783_TaskFile_V4-3.xsd"
START = dt.datetime(2027, 5, 1, 7, 30)


@pytest.fixture(scope="module")
def schema():
    return etree.XMLSchema(etree.parse(str(XSD)))


def assert_valid(schema, doc: bytes) -> None:
    ok = schema.validate(etree.fromstring(doc))
    assert ok, str(schema.error_log)


def shuffled_plan(inst, seed: int) -> Solution:
    """A valid plan with lines in a random order and random entrances over the machines."""
    rng = np.random.default_rng(seed)
    lines = rng.permutation(np.arange(1, inst.n_lines + 1))
    cuts = np.sort(rng.choice(np.arange(0, inst.n_lines + 1), inst.n_machines - 1))
    parts = np.split(lines, cuts)
    return Solution(tuple(tuple((int(p), int(rng.integers(2))) for p in part) for part in parts))


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_every_example_farm_validates_with_and_without_a_plan(geojson_examples, schema, name):
    inst = geojson_examples[name]
    assert_valid(schema, to_isoxml(inst, start=START))
    assert_valid(schema, to_isoxml(inst, simple_plan(inst), start=START))


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
@pytest.mark.parametrize("seed", [0, 1])
def test_read_back_gives_the_same_lines_entrances_and_order(geojson_examples, schema, tmp_path, name, seed):
    inst = geojson_examples[name]
    plan = shuffled_plan(inst, seed)
    path = write_isoxml(inst, plan, tmp_path, start=START)
    assert path == tmp_path / "TASKDATA" / TASKDATA_FILE
    assert_valid(schema, path.read_bytes())
    back = read_isoxml(tmp_path)
    assert back.version == (4, 3)
    crs = FarmCRS.from_dict(inst.meta["crs"])
    farm = inst.farm
    entered = {p: e for route in plan.routes for p, e in route}
    assert sorted(back.lines) == list(range(1, inst.n_lines + 1))
    for ln in farm.lines:
        g = back.lines[ln.id]
        e = entered[ln.id]
        a, b = crs.inverse(np.array([ln.entrances[e], ln.entrances[1 - e]]))
        assert g.entrance_a == e
        assert np.abs(np.array(g.a) - a).max() < 1e-7 and np.abs(np.array(g.b) - b).max() < 1e-7
        assert g.partfield == f"PFD{ln.field + 1}"
    # one task per machine, named after it, its lines in plan order with their entrances
    assert [t.name for t in back.tasks] == [m.name for m in inst.machines]
    assert [t.worker for t in back.tasks] == [m.name for m in inst.machines]
    routes = list(plan.routes) + [()] * (inst.n_machines - len(plan.routes))
    assert [t.route for t in back.tasks] == [tuple(r) for r in routes]
    # the planned start of each line is the evaluator's timeline (whole seconds), increasing along the route
    tl = timeline(inst, plan)
    for t, mt in zip(back.tasks, tl.machines):
        want = [(START + dt.timedelta(seconds=round(ev.start_s))).isoformat() for ev in mt.events
                if ev.kind == WORK]
        assert list(t.starts) == want and want == sorted(want)
    # every entrance is a field-access point; every field its boundary, in lon/lat
    assert len(back.access) == 2 * inst.n_lines
    names = [f.get("name") for f in inst.meta["source"]["fields"]]
    assert list(back.partfields.values()) == [(n or f"field {k + 1}")[:32] for k, n in enumerate(names)]
    for k, poly in enumerate(farm.fields):
        (ring,) = back.boundaries[f"PFD{k + 1}"]
        want = crs.inverse(np.array(poly.exterior.coords))
        assert np.abs(np.array(ring) - want).max() < 1e-7


def test_the_pond_is_an_obstacle_and_every_field_has_its_headland(geojson_examples, tmp_path):
    inst = geojson_examples["pond_field"]
    write_isoxml(inst, None, tmp_path, start=START)
    back = read_isoxml(tmp_path / "TASKDATA" / TASKDATA_FILE)
    (kinds,) = back.polygons.values()
    assert kinds.count(PLN_BOUNDARY) == 1 and kinds.count(PLN_OBSTACLE) == 1 and PLN_HEADLAND in kinds
    assert back.tasks == ()  # no plan: fields and lines only
    assert all(g.entrance_a == 0 for g in back.lines.values())
    two = read_isoxml(write_isoxml(geojson_examples["two_fields"], None, tmp_path / "two", start=START))
    assert len(two.partfields) == 2
    assert all(PLN_OBSTACLE not in k and PLN_HEADLAND in k for k in two.polygons.values())


def test_long_and_odd_names_are_cut_to_the_standards_32_characters(geojson_examples, schema):
    inst = geojson_examples["two_fields"]
    fields = [dict(f, name="Großer Acker \x07 " + "x" * 40) for f in inst.meta["source"]["fields"]]
    from dataclasses import replace

    odd = replace(inst, name="n" * 50, meta=dict(inst.meta, source=dict(inst.meta["source"], fields=fields)))
    doc = to_isoxml(odd, simple_plan(odd), start=START)
    assert_valid(schema, doc)
    assert "Großer Acker  xxxx".encode() in doc and b"\x07" not in doc


# -- bad input ------------------------------------------------------------------------------
def test_a_matrix_or_a_farm_without_coordinates_is_refused(tiny_farm, tmp_path):
    mat = random_matrix_instance(np.random.default_rng(0), 4, 2, name="m4")
    with pytest.raises(EdvrpError, match="ISOXML needs a farm with real coordinates; a distance matrix"):
        write_isoxml(mat, None, tmp_path / "a")
    with pytest.raises(EdvrpError, match="crs: the farm has no recorded coordinate reference system"):
        write_isoxml(tiny_farm, None, tmp_path / "b")
    assert sorted(os.listdir(tmp_path)) == []


def test_an_invalid_plan_is_refused_before_anything_is_written(geojson_examples, tmp_path):
    inst = geojson_examples["two_fields"]
    bad = Solution(((( 1, 0), (1, 1)),))
    with pytest.raises(EdvrpError):
        write_isoxml(inst, bad, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_the_directory_is_written_atomically(geojson_examples, tmp_path, monkeypatch):
    inst = geojson_examples["l_field_road"]
    # a directory called TASKDATA is the task-data directory itself
    p = write_isoxml(inst, None, tmp_path / "TASKDATA", start=START)
    assert p == tmp_path / "TASKDATA" / TASKDATA_FILE
    # an existing TASKDATA: the file is replaced, other files are left alone
    (tmp_path / "TASKDATA" / "OTHER.BIN").write_bytes(b"keep")
    p.write_text("old")
    write_isoxml(inst, simple_plan(inst), tmp_path, start=START)
    assert p.read_bytes().startswith(b'<?xml version="1.0" encoding="UTF-8"?>')
    assert (tmp_path / "TASKDATA" / "OTHER.BIN").read_bytes() == b"keep"
    assert sorted(os.listdir(tmp_path / "TASKDATA")) == ["OTHER.BIN", TASKDATA_FILE]
    # a failure while writing a new directory leaves nothing: no DIR, no temporary
    import instances.formats.isoxml as isoxml

    def broken(self, data):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "write_bytes", broken)
    with pytest.raises(EdvrpError, match="No space left on device"):
        isoxml.write_isoxml(inst, None, tmp_path / "new", start=START)
    assert sorted(os.listdir(tmp_path)) == ["TASKDATA"]


@pytest.mark.parametrize("make, message", [
    (lambda d: d.write_text("x"), "exists and is not a directory"),
    (lambda d: (d.mkdir(), (d / "TASKDATA").write_text("x")), "TASKDATA exists and is not a directory"),
    (lambda d: (d.mkdir(), (d / "TASKDATA").mkdir(), (d / "TASKDATA" / TASKDATA_FILE).mkdir()), "is a directory"),
])
def test_targets_that_are_not_directories_are_refused(geojson_examples, tmp_path, make, message):
    d = tmp_path / "out"
    make(d)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(EdvrpError, match=message):
        write_isoxml(geojson_examples["two_fields"], None, d)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_a_missing_parent_is_refused(geojson_examples, tmp_path):
    with pytest.raises(EdvrpError, match="does not exist"):
        write_isoxml(geojson_examples["two_fields"], None, tmp_path / "no" / "such")
    assert not (tmp_path / "no").exists()


# -- the command line -------------------------------------------------------------------------
@pytest.fixture
def pond_files(geojson_examples, tmp_path):
    inst = geojson_examples["pond_field"]
    farm, plan = tmp_path / "pond.json", tmp_path / "plan.json"
    save_instance(inst, farm)
    save_solution(shuffled_plan(inst, 3), plan)
    return farm, plan


def test_cli_export_isoxml(cli, schema, tmp_path, pond_files):
    farm, plan = pond_files
    code, out, err = cli("export", farm, plan, "--isoxml", tmp_path / "stick", "--start", "2027-05-01T07:30")
    assert code == 0, err
    path = tmp_path / "stick" / "TASKDATA" / TASKDATA_FILE
    assert out.startswith(f"wrote {path} (ISO 11783-10 task data 4.3, 1 partfields, 35 guidance lines, 4 tasks; ")
    assert_valid(schema, path.read_bytes())
    back = read_isoxml(path)
    assert back.tasks[0].starts[0].startswith("2027-05-01T07:")
    from instances.formats.io import load_solution

    assert [t.route for t in back.tasks] == [tuple(r) for r in load_solution(plan).routes]


@pytest.mark.parametrize("argv, message", [
    (["--isoxml", "-"], "--isoxml: '-' (standard output) is not taken here"),
    (["--isoxml", "{d}", "--start", "May 1st"], "--start: 'May 1st' is not a date and time"),
    (["-o", "-", "--isoxml", "{d}"], "-o/--output: '-' (standard output) is not taken here: --isoxml writes"),
    (["-o", "{d}.json", "--start", "2027-05-01"], "--start is the time 0 of the ISOXML tasks"),
])
def test_cli_bad_isoxml_options(cli, tmp_path, pond_files, argv, message):
    farm, _ = pond_files
    d = tmp_path / "out"
    code, out, err = cli("export", farm, *[a.format(d=d) for a in argv])
    assert code == 2 and message in err and err.count("\n") == 1
    assert not d.exists() and not Path(f"{d}.json").exists()


def test_cli_a_matrix_or_metric_farm_gets_one_error_line_and_nothing_written(cli, tiny_farm, tmp_path):
    mat = tmp_path / "m.json"
    save_matrix(random_matrix_instance(np.random.default_rng(0), 4, 2, name="m4"), mat)
    farm = tmp_path / "farm.json"
    save_instance(tiny_farm, farm)
    for src, message in [(mat, "a distance matrix has no geometry"), (farm, "no recorded coordinate reference")]:
        code, out, err = cli("export", src, "--isoxml", tmp_path / "out")
        assert code == 2 and err.startswith(f"edvrp: error: {src}: ") and message in err and err.count("\n") == 1
        assert not (tmp_path / "out").exists() and out == ""


def test_the_example_farm_file_size(geojson_examples):
    """The size quoted in docs/recipes/isoxml.md: pond_field (35 lines, 4 machines) with the simple plan."""
    inst = geojson_examples["pond_field"]
    doc = to_isoxml(inst, simple_plan(inst), start=START, software_version="0.1.0")
    assert 20_000 < len(doc) < 30_000
    assert EXAMPLES.exists()


def test_an_independent_reader_parses_it_when_installed(geojson_examples, tmp_path):
    """The PyPI ``isoxml`` package (xsdata bindings made from the ISO XSD), where installed: same order."""
    io = pytest.importorskip("isoxml.util.isoxml_io")
    inst = geojson_examples["pond_field"]
    plan = shuffled_plan(inst, 5)
    td = io.isoxml_from_text(write_isoxml(inst, plan, tmp_path, start=START).read_text())
    assert (td.version_major.value, td.version_minor.value) == ("4", "3")
    assert [[int(a.guidance_group_id_ref[3:]) for a in t.guidance_allocations] for t in td.tasks] == \
        [[p for p, _ in r] for r in list(plan.routes) + [()] * (inst.n_machines - len(plan.routes))]
