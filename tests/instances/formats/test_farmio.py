"""The farm format edvrp-instance/1: round trips and bad input."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.formats.farmio import instance_from_farm_dict, instance_to_farm_dict
from instances.formats.io import load_instance, save_instance
from instances.generate.generator import generate_instance
from tests.helpers import EXAMPLE_NAMES

DEFAULT_FARM = Path(__file__).resolve().parents[3] / "instances" / "data" / "default_farm.json"


@pytest.mark.parametrize("kw", [dict(fields=3, machines=3, seed=2), dict(lines=4, machines=2, seed=1)])
def test_round_trip_gives_the_same_distances(tmp_path, kw):
    inst = generate_instance(**kw)
    path = tmp_path / "farm.json"
    save_instance(inst, path)
    back = load_instance(path)
    assert np.array_equal(back.distance, inst.distance)
    assert np.array_equal(back.line_length, inst.line_length)
    assert np.array_equal(back.line_field, inst.line_field) and np.array_equal(back.line_rank, inst.line_rank)
    assert back.machines == inst.machines and back.name == inst.name and back.meta == inst.meta
    assert instance_to_farm_dict(back) == json.loads(path.read_text())


def test_default_farm_is_the_seed0_paper4_farm():
    inst = load_instance(DEFAULT_FARM)
    fresh = generate_instance(fields=4, fleet="paper4", seed=0)
    assert np.array_equal(inst.distance, fresh.distance)
    assert inst.meta["generator"]["fleet"] == "paper4" and inst.farm.n_fields == 4


def test_hand_written_farm_with_defaults():
    d = {"format": "edvrp-instance/1", "swath_width": 12,
         "fields": [{"outline": [[0, 0], [300, 0], [300, 200], [0, 200]]}], "depot": [0, 0],
         "machines": [{"name": "A", "work_speed": 2, "idle_speed": 4, "work_fuel": 0.01, "idle_fuel": 0.005}]}
    inst = instance_from_farm_dict(d, "hand.json")
    assert inst.n_lines == 13 and inst.farm.headland == 24  # headland defaults to 2 w
    assert inst.distance[0, 1, 0, 0] == pytest.approx(52)


def _base() -> dict:
    return instance_to_farm_dict(generate_instance(lines=3, machines=1, seed=0))


@pytest.mark.parametrize("edit, message", [
    (lambda d: d.update(format="edvrp-instance/2"), "format 'edvrp-instance/2'"),
    (lambda d: d.pop("swath_width"), "missing field 'swath_width'"),
    (lambda d: d.update(swath_width=-3), "swath_width = -3 must be positive"),
    (lambda d: d.update(headland="wide"), "headland = 'wide' is not a number"),
    (lambda d: d.update(fields=[]), "'fields' must be a non-empty list"),
    (lambda d: d["fields"][0].pop("outline"), r"fields\[0\]: missing field 'outline'"),
    (lambda d: d["fields"][0]["outline"].__setitem__(1, [1, "x"]),
     r"fields\[0\].outline\[1\]\[1\] = 'x' is not a number"),
    (lambda d: d["fields"][0].update(outline=[[0, 0], [10, 10], [10, 0], [0, 10]]),
     r"fields\[0\]: not a valid polygon"),
    (lambda d: d["fields"][0].update(angle="steep"), r"fields\[0\].angle"),
    (lambda d: d.pop("depot"), "missing field 'depot'"),
    (lambda d: d.update(depot=[1]), "depot"),
    (lambda d: d.update(roads=[[[0, 0]]]), r"roads\[0\]: needs at least 2 points"),
    (lambda d: d.update(machines=[]), "'machines' must be a non-empty list"),
    (lambda d: d["machines"][0].update(idle_speed=0), "idle_speed"),
    (lambda d: d.update(pieces="some"), "'pieces'"),
])
def test_bad_farm_input_names_the_field(edit, message):
    d = copy.deepcopy(_base())
    edit(d)
    with pytest.raises(EdvrpError, match=message) as exc:
        instance_from_farm_dict(d, "bad.json")
    assert str(exc.value).startswith("bad.json") and "\n" not in str(exc.value)


def test_matrix_instance_cannot_be_written_as_a_farm():
    from instances.generate.random_matrix import random_matrix_instance

    with pytest.raises(EdvrpError, match="no farm geometry"):
        instance_to_farm_dict(random_matrix_instance(np.random.default_rng(0), 3, 1))


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_round_trip_geojson_farm_file(geojson_examples, name):
    inst = geojson_examples[name]
    back = instance_from_farm_dict(json.loads(json.dumps(instance_to_farm_dict(inst))), "rt")
    np.testing.assert_array_equal(back.distance, inst.distance)
    assert back.meta["crs"] == inst.meta["crs"] and back.meta["source"] == inst.meta["source"]


# -- limits: points per ring and per file, GEOS failures ------------------------------------------------
def _farm_dict() -> dict:
    return json.loads(json.dumps(instance_to_farm_dict(generate_instance(lines=4, machines=2, seed=1))))


def test_a_ring_over_the_vertex_cap_is_refused_before_it_is_read():
    from instances.formats.numbers import MAX_RING_VERTICES

    d = _farm_dict()
    d["fields"][0]["outline"] = [["not read", 0]] * (MAX_RING_VERTICES + 1)
    with pytest.raises(EdvrpError, match=rf"^f.json: fields\[0\].outline: {MAX_RING_VERTICES + 1} points, more "
                                         rf"than {MAX_RING_VERTICES} in one ring or road$"):
        instance_from_farm_dict(d, "f.json")


def test_the_file_vertex_cap_counts_rings_and_roads():
    from instances.formats.numbers import MAX_FILE_VERTICES, MAX_RING_VERTICES

    d = _farm_dict()
    n = MAX_FILE_VERTICES // MAX_RING_VERTICES
    d["roads"] = [[[0.0, float(k)]] * MAX_RING_VERTICES for k in range(n)]  # with the outline: over the cap
    with pytest.raises(EdvrpError, match=rf"^f.json: roads\[{n - 1}\]: the file has more than {MAX_FILE_VERTICES} "
                                         "points in its rings and roads up to here$"):
        instance_from_farm_dict(d, "f.json")


def test_a_geos_failure_names_the_file_and_the_field(monkeypatch):
    from shapely.errors import GEOSException

    from instances.formats import farmio

    real = farmio.Polygon
    calls = []

    def fails_second(*a, **k):
        calls.append(1)
        if len(calls) == 2:
            raise GEOSException("std::bad_alloc")
        return real(*a, **k)

    d = _farm_dict()
    d["fields"].append({"outline": [[5000, 5000], [5100, 5000], [5100, 5100], [5000, 5100]]})
    monkeypatch.setattr(farmio, "Polygon", fails_second)
    with pytest.raises(EdvrpError) as exc:
        instance_from_farm_dict(d, "f.json")
    assert str(exc.value) == "f.json: fields[1]: the geometry cannot be built (std::bad_alloc)"
