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


# -- capacity: field rates, machine tanks, refill yards -------------------------------------------------
def _capacity_farm() -> dict:
    d = {"format": "edvrp-instance/1", "name": "tanks", "swath_width": 12,
         "fields": [{"outline": [[0, 0], [300, 0], [300, 200], [0, 200]], "rate": 200},
                    {"outline": [[300, 0], [500, 0], [500, 200], [300, 200]]}],
         "depot": [0, 0], "yards": [{"name": "tap", "point": [500, 0], "refill": True},
                                    {"name": "shed", "point": [300, 200]}],
         "machines": [{"name": "A", "work_speed": 2, "idle_speed": 4, "work_fuel": 0.01, "idle_fuel": 0.005,
                       "capacity": 100, "refill_s": 300, "start_load": 20},
                      {"name": "B", "work_speed": 2, "idle_speed": 4, "work_fuel": 0.01, "idle_fuel": 0.005,
                       "start": "shed", "end": "shed", "capacity": 80}]}
    return d


def test_field_rates_give_line_demands_and_yards_refill_sites():
    inst = instance_from_farm_dict(_capacity_farm(), "tanks.json")
    farm = inst.farm
    assert inst.capacitated and inst.line_demand is not None
    for ln in farm.lines:  # q_i = rate x w x l_i / 10,000 (m^2 -> ha); field 1 has no rate
        want = (200.0 if ln.field == 0 else 0.0) * 12 * ln.length / 1e4
        assert inst.demand[ln.id] == pytest.approx(want, rel=1e-12)
    assert inst.demand[1] == pytest.approx(200 * 12 * 252 / 1e4)  # 300 - 2 x 24 m headland = 252 m lines
    L = inst.n_lines
    assert inst.refill_sites == (0, L + 1)  # the depot and the yard 'tap' (not 'shed')
    assert inst.capacity.tolist() == [100.0, 80.0] and inst.refill_time.tolist() == [300.0, 0.0]
    assert inst.start_load.tolist() == [20.0, 0.0] and inst.machines[1].start == L + 2


def test_capacity_farm_round_trip(tmp_path):
    inst = instance_from_farm_dict(_capacity_farm(), "tanks.json")
    path = tmp_path / "tanks.json"
    save_instance(inst, path)
    text = json.loads(path.read_text())
    assert text["fields"][0]["rate"] == 200 and "rate" not in text["fields"][1]
    assert text["yards"][0]["refill"] is True and "refill" not in text["yards"][1]
    assert text["machines"][0]["capacity"] == 100 and text["machines"][1]["start"] == "shed"
    back = load_instance(path)
    assert np.array_equal(back.demand, inst.demand) and back.refill_sites == inst.refill_sites
    assert back.machines == inst.machines and instance_to_farm_dict(back) == text


def test_a_refill_yard_without_rates_is_a_site_and_nothing_else_changes():
    d = _capacity_farm()
    d["fields"][0].pop("rate")
    for m in d["machines"]:
        m.pop("capacity"), m.pop("refill_s", None), m.pop("start_load", None)
    inst = instance_from_farm_dict(d, "f.json")
    assert not inst.capacitated and inst.line_demand is None and inst.refill_sites == (0, inst.n_lines + 1)


def test_without_capacity_fields_the_farm_has_no_demands():
    inst = instance_from_farm_dict(_base(), "f.json")
    assert inst.line_demand is None and inst.refill_sites is None and not inst.capacitated
    assert "rate" not in json.dumps(instance_to_farm_dict(inst))


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["fields"][0].update(rate=-1), r"^bad.json: fields\[0\].rate = -1 must be >= 0"),
    (lambda d: d["fields"][0].update(rate="lots"), r"^bad.json: fields\[0\].rate = 'lots' is not a number"),
    (lambda d: d["yards"][0].update(refill="yes"), r"^bad.json: yards\[0\].refill = 'yes' must be true or false$"),
    (lambda d: d["machines"][0].update(capacity=0), r"^bad.json: machine 'A': capacity = 0 must be positive"),
    (lambda d: d["machines"][0].update(start_load=500), r"^bad.json: machine 'A': start_load = 500"),
    (lambda d: d["machines"][0].update(refill_s=-5), r"^bad.json: machine 'A': refill_s = -5"),
    (lambda d: d["fields"][0].update(rate=20000), r"^bad.json: fields\[0\].rate = 20000: its line 1 \(252.0 m x "
                                                   r"12 m\) needs 6048, more than the largest machine capacity 100"),
])
def test_bad_capacity_input_is_one_line_naming_the_field(edit, message):
    d = _capacity_farm()
    edit(d)
    with pytest.raises(EdvrpError, match=message) as exc:
        instance_from_farm_dict(d, "bad.json")
    assert "\n" not in str(exc.value)


def test_a_farm_instance_with_other_demands_is_not_written_as_a_farm():
    from instances.generate.random_matrix import with_capacity

    inst = with_capacity(np.random.default_rng(0), generate_instance(lines=4, machines=1, seed=0))
    with pytest.raises(EdvrpError, match="save it as edvrp-matrix/2"):
        instance_to_farm_dict(inst)
