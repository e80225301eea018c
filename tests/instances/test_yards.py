"""Machines where they are: yards, per-machine starts, ends and ready times in the core and every format.

``edvrp-matrix/2`` (yard nodes, ``start``/``end``/``ready_s``, ``line_ids``; files without them stay
``/1`` byte for byte), the farm format's named yards, GeoJSON yard points, and the instance checks.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.evaluate import evaluate, route_idle
from instances.formats.io import instance_from_dict, instance_to_matrix_dict, load_instance, save_instance, save_matrix
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.instance import Instance
from instances.machines import Machine
from instances.solution import Solution
from tests.helpers import ROOT, Drawer, collection, rectangle


def yard_hand(hand: Instance) -> Instance:
    """The hand instance plus yard Y (node 3): 7 m from the depot, 12 m from 1a, 30 m from 1b, 25 m from 2a,
    40 m from 2b; M1 starts at Y at 10 s and ends at the depot, M2 starts and ends at Y."""
    far = {(0,): 7.0, (1, 0): 12.0, (1, 1): 30.0, (2, 0): 25.0, (2, 1): 40.0}
    d = np.zeros((4, 4, 2, 2))
    d[:3, :3] = hand.distance
    for j in (1, 2):
        for b in (0, 1):
            d[3, j, :, b] = far[(j, b)]
            d[j, 3, b, :] = far[(j, b)]
    d[3, 0] = d[0, 3] = 7.0
    m1, m2 = hand.machines
    return Instance("yard-hand", hand.line_length, d, (m1.replace(start=3, ready_s=10.0), m2.replace(start=3, end=3)))


def test_the_formulas_by_hand(hand):
    inst = yard_hand(hand)
    assert not inst.paper_case and not inst.at_depot and inst.n_yards == 1 and inst.n_lines == 2
    assert inst.start_node.tolist() == [3, 3] and inst.end_node.tolist() == [0, 3]
    assert inst.empty_idle.tolist() == [7.0, 0.0]  # Y -> depot; Y -> Y costs nothing
    ev = evaluate(inst, Solution([[(1, 0), (2, 1)], []]))
    # M1: Y->1a 12, 1b->2b 5, 2a->depot 20 = 37 m; t = 10 + 37/5 + 150/2 = 92.4 s; M2 stays at Y: 0
    assert ev.idle.tolist() == pytest.approx([37.0, 0.0])
    assert ev.time.tolist() == pytest.approx([92.4, 0.0])
    assert ev.fuel[0] == pytest.approx(37 / 5 * 0.004 + 75 * 0.01)
    ev = evaluate(inst, Solution([[], [(2, 0)]]), check=False)  # a part of a plan
    # M1 drives Y -> depot (7 m) at 10 s: t = 10 + 1.4; M2: Y->2a 25, 2b->Y 40 = 65 m, t = 65/4 + 50
    assert ev.idle.tolist() == pytest.approx([7.0, 65.0])
    assert ev.time.tolist() == pytest.approx([11.4, 66.25])
    assert ev.values["distance"] == pytest.approx(72.0) and ev.values["time"] == pytest.approx(66.25)
    # fewer routes than machines: the others stay put at their empty route's cost
    one = Solution([[(1, 0), (2, 1)]])
    assert evaluate(inst, one).values == evaluate(inst, Solution([[(1, 0), (2, 1)], []])).values
    assert route_idle(inst, [(2, 0)], 1) == pytest.approx(65.0) and route_idle(inst, [], 0) == 7.0


@pytest.mark.parametrize("bad,msg", [
    (dict(start=1), "start = 1 is line 1; it must be 0 (the depot) or a yard 3..3"),
    (dict(end=5), "end = 5 is node 5; it must be 0 (the depot) or a yard 3..3"),
])
def test_a_start_or_end_must_be_the_depot_or_a_yard(hand, bad, msg):
    inst = yard_hand(hand)
    with pytest.raises(EdvrpError) as err:
        inst.with_machines((inst.machines[0].replace(**bad), inst.machines[1]))
    assert "machines[0]: " + msg in str(err.value)
    with pytest.raises(EdvrpError, match="no yard"):
        hand.with_machines((hand.machines[0].replace(start=3), hand.machines[1]))


@pytest.mark.parametrize("value,msg", [(-1, "must be >= 0"), (float("nan"), "is not a number"),
                                       (float("inf"), "is not finite"), (2e9, "must be a number in"),
                                       ("10", "is not a number"), (True, "is not a number")])
def test_a_ready_time_is_a_finite_number_of_seconds(value, msg):
    with pytest.raises(EdvrpError, match="machine 'M1': ready_s = .* " + msg):
        Machine("M1", 2, 5, 0.01, 0.004, ready_s=value)
    with pytest.raises(EdvrpError, match="start = 1.5 is not an integer"):
        Machine("M1", 2, 5, 0.01, 0.004, start=1.5)


def test_a_yard_is_one_point(hand):
    inst = yard_hand(hand)
    d = np.array(inst.distance)
    d[3, 1, 0, 0] += 1.0  # leaving Y by "entrance 0" differs from entrance 1
    with pytest.raises(EdvrpError, match=r"distance\[3\]: yard 3's two entrances must be the same point"):
        Instance("x", inst.line_length, d, inst.machines)


def test_line_ids(hand):
    inst = Instance("x", hand.line_length, hand.distance, hand.machines, line_ids=[7, 3])
    assert inst.original_line(1) == 7 and inst.original_line(2) == 3 and inst.paper_case  # ids change no solver
    for ids, msg in (([7], "needs 2 entries"), ([3, 3], "3 appears twice"), ([0, 1], "not a line id")):
        with pytest.raises(EdvrpError, match=msg):
            Instance("x", hand.line_length, hand.distance, hand.machines, line_ids=ids)


# -- edvrp-matrix/2 ----------------------------------------------------------------------------------
def test_files_without_the_new_fields_are_matrix_1_byte_for_byte(tmp_path, hand):
    """The issue's promise: a /1 instance writes exactly as before (no start, end, ready_s, line_ids)."""
    save_matrix(hand, tmp_path / "a.json")
    text = (tmp_path / "a.json").read_text()
    d = json.loads(text)
    assert d["format"] == "edvrp-matrix/1" and "line_ids" not in d
    assert all(set(m) == {"name", "work_speed", "idle_speed", "work_fuel", "idle_fuel"} for m in d["machines"])
    save_matrix(load_instance(tmp_path / "a.json"), tmp_path / "b.json")
    assert (tmp_path / "b.json").read_text() == text
    # the committed oracle farms are /1 files: they load and write back unchanged
    for path in sorted((ROOT / "instances" / "oracle" / "data" / "farms").glob("*.json"))[:3]:
        inst = load_instance(path)
        assert inst.paper_case
        assert json.dumps(instance_to_matrix_dict(inst), indent=1) + "\n" == path.read_text()


def test_matrix_2_round_trip(tmp_path, hand):
    inst = yard_hand(hand)
    inst = Instance(inst.name, inst.line_length, inst.distance, inst.machines, line_ids=[4, 9])
    save_matrix(inst, tmp_path / "y.json")
    d = json.loads((tmp_path / "y.json").read_text())
    assert d["format"] == "edvrp-matrix/2" and d["line_ids"] == [4, 9]
    assert d["machines"][0]["start"] == 3 and d["machines"][0]["ready_s"] == 10.0 and "end" not in d["machines"][0]
    back = load_instance(tmp_path / "y.json")
    assert np.array_equal(back.distance, inst.distance) and back.machines == inst.machines
    assert back.line_ids.tolist() == [4, 9]
    sol = Solution([[(2, 1)], [(1, 0)]])
    assert evaluate(back, sol).values == evaluate(inst, sol).values


@pytest.mark.parametrize("edit,msg", [
    (lambda d: d["machines"][0].update(start=1), "machines[0]: start = 1 is line 1"),
    (lambda d: d["machines"][0].update(end=4), "machines[0]: end = 4 is node 4"),
    (lambda d: d["machines"][1].update(ready_s=-5), "machine 'M2': ready_s = -5 must be >= 0"),
    (lambda d: d["machines"][1].update(ready_s="soon"), "ready_s = 'soon' is not a number"),
    (lambda d: d["machines"][0].update(start=2.5), "start = 2.5 is not an integer"),
    (lambda d: d.update(line_ids=[1]), "line_ids: needs 2 entries"),
    (lambda d: d.update(format="edvrp-matrix/1"), "machines[0].start: needs format 'edvrp-matrix/2'"),
])
def test_bad_matrix_2_names_the_file_and_field(tmp_path, hand, edit, msg):
    d = instance_to_matrix_dict(yard_hand(hand))
    edit(d)
    with pytest.raises(EdvrpError) as err:
        instance_from_dict(d, "y.json")
    assert str(err.value).startswith("y.json: ") and msg in str(err.value), str(err.value)


def test_matrix_1_with_yard_rows_is_refused(hand):
    d = instance_to_matrix_dict(yard_hand(hand))
    for m in d["machines"]:
        m.pop("start", None), m.pop("end", None), m.pop("ready_s", None)
    d["format"] = "edvrp-matrix/1"
    with pytest.raises(EdvrpError, match="y.json: distance .4 nodes for 2 lines: yards.: needs format"):
        instance_from_dict(d, "y.json")
    d["format"] = "edvrp-matrix/2"
    assert instance_from_dict(d, "y.json").n_yards == 1


# -- farms ------------------------------------------------------------------------------------------
def farm_with_yards() -> dict:
    d = json.loads((ROOT / "instances" / "data" / "default_farm.json").read_text())
    d["yards"] = [{"name": "north", "point": [100.0, 900.0]}, {"name": "east", "point": [1100.0, 100.0]}]
    d["machines"][0].update(start="north", end="north", ready_s=600)
    d["machines"][1].update(end="east")
    return d


def test_farm_yards_by_name(tmp_path):
    inst = instance_from_dict(farm_with_yards(), "f.json")
    L = inst.n_lines
    assert inst.n_yards == 2 and inst.distance.shape[0] == L + 3
    assert inst.start_node.tolist() == [L + 1, 0, 0, 0] and inst.end_node.tolist() == [L + 1, L + 2, 0, 0]
    assert inst.farm.entrance_xy(L + 2, 0) == (1100.0, 100.0) and inst.farm.node_name(L + 1) == "north"
    d = inst.distance
    assert np.array_equal(d, d.transpose(1, 0, 3, 2)) and inst.obeys_triangle()
    # the yard is joined to the road: its distance to the depot is at least the straight line
    depot = np.array(inst.farm.depot)
    assert d[0, L + 1, 0, 0] >= np.hypot(*(depot - [100.0, 900.0])) - 1e-9
    save_instance(inst, tmp_path / "f.json")
    saved = json.loads((tmp_path / "f.json").read_text())
    assert saved["yards"] == farm_with_yards()["yards"]
    assert saved["machines"][0]["start"] == "north" and saved["machines"][1]["end"] == "east"
    back = load_instance(tmp_path / "f.json")
    assert np.array_equal(back.distance, d) and back.machines == inst.machines
    # as a matrix it is edvrp-matrix/2 with the same distances
    save_matrix(inst, tmp_path / "m.json")
    m = load_instance(tmp_path / "m.json")
    assert json.loads((tmp_path / "m.json").read_text())["format"] == "edvrp-matrix/2"
    assert np.array_equal(m.distance, d) and m.machines == inst.machines


@pytest.mark.parametrize("edit,msg", [
    (lambda d: d["machines"][0].update(start="south"), "machines[0].start = 'south' is not a yard name"),
    (lambda d: d["machines"][0].update(start=3), "machines[0].start = 3 is not a yard name"),
    (lambda d: d["yards"].append({"name": "north", "point": [0, 0]}), "yards[2].name = 'north' is also the name"),
    (lambda d: d["yards"].append({"name": "depot", "point": [0, 0]}), "yards[2].name = 'depot' is reserved"),
    (lambda d: d["yards"][0].update(point=[1, "x"]), "yards[0].point[1] = 'x' is not a number"),
    (lambda d: d["yards"][0].pop("point"), "yards[0]: missing field 'point'"),
    (lambda d: d.update(yards={"a": 1}), "'yards' must be a list"),
    (lambda d: d["machines"][2].update(ready_s=-1), "ready_s = -1 must be >= 0"),
])
def test_bad_farm_yards_name_the_field(edit, msg):
    d = farm_with_yards()
    edit(d)
    with pytest.raises(EdvrpError) as err:
        instance_from_dict(d, "f.json")
    assert str(err.value).startswith("f.json: ") and msg in str(err.value), str(err.value)


def test_farm_without_yards_is_written_as_before(tmp_path):
    inst = generate_instance(lines=5, machines=2, seed=1)
    save_instance(inst, tmp_path / "a.json")
    d = json.loads((tmp_path / "a.json").read_text())
    assert "yards" not in d and all("start" not in m and "ready_s" not in m for m in d["machines"])


# -- GeoJSON -------------------------------------------------------------------------------------------
def _yard_geojson(**yard_props):
    draw = Drawer(metric=True)
    return collection(draw.field(rectangle(0, 0, 200, 100), name="strip", swath_angle_deg=0.0),
                      draw.depot((0, 0)), draw.depot((200, 100)) | {"properties": {"role": "yard", **yard_props}})


def test_geojson_yard_points_and_the_machines_parked_there(tmp_path):
    from instances.formats.geojson_in import parse_geojson
    from instances.formats.geojson_out import to_geojson

    inst = parse_geojson(_yard_geojson(name="barn", machines="M2, M3"), 12.0, metric=True)
    L = inst.n_lines
    assert inst.n_yards == 1 and inst.farm.yard_names == ("barn",)
    assert inst.start_node.tolist() == [0, L + 1, L + 1, 0] == inst.end_node.tolist()
    fc = to_geojson(inst, Solution([[], [(p, 0) for p in range(1, L + 1)], [], []]))
    yard = [f for f in fc["features"] if f["properties"]["kind"] == "yard"]
    assert yard[0]["properties"] == {"role": "yard", "kind": "yard", "name": "barn", "machines": ["M2", "M3"]}
    legs = [f for f in fc["features"] if f["properties"]["kind"] == "leg"]
    assert legs[0]["properties"]["from_line"] == L + 1 and legs[-1]["properties"]["to_line"] == L + 1
    # an exported plan imports again with its yard
    again = parse_geojson(fc, 12.0, metric=True)
    assert again.start_node.tolist() == inst.start_node.tolist()


@pytest.mark.parametrize("props,msg", [
    ({}, "property 'name' = null must be a non-empty string"),
    ({"name": "depot"}, "'depot' is reserved"),
    ({"name": "barn", "machines": ["M9"]}, "'M9' is not a machine of the fleet"),
    ({"name": "barn", "machines": 5}, "property 'machines' = 5 must be a list"),
])
def test_bad_geojson_yards_name_the_feature(props, msg):
    from instances.formats.geojson_in import parse_geojson

    with pytest.raises(EdvrpError, match="features\\[2\\]") as err:
        parse_geojson(_yard_geojson(**props), 12.0, metric=True)
    assert msg in str(err.value)


def test_random_yard_instances_are_valid_and_reproducible():
    a = random_matrix_instance(np.random.default_rng(3), 5, 3, yards=2, ready=60.0)
    b = random_matrix_instance(np.random.default_rng(3), 5, 3, yards=2, ready=60.0)
    assert np.array_equal(a.distance, b.distance) and a.machines == b.machines
    assert a.n_yards == 2 and (a.ready_s < 60).all()
    plain = random_matrix_instance(np.random.default_rng(3), 5, 3)
    assert plain.paper_case and np.array_equal(plain.distance, a.distance[:6, :6])
