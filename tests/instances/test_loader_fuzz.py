"""Malformed matrix and solution files raise EdvrpError, never another exception.

Every field (and the first elements of every list) of a valid file is replaced
by each junk value in turn, or deleted.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.io import instance_from_dict, instance_to_matrix_dict, solution_from_dict
from instances.random_matrix import random_matrix_instance

JUNK = [None, "x", [], {}, -1, 0, float("inf"), [[1]], [None], ["a"], True, [1.5], [[[[]]]], 1.5,
        [0, -1, 2, 3], [-1, 0, 0, 0], 10**400, -(10**400), 1e308, -1e308, "2.5", float("nan"), 1e-320,
        [1e308, 0], [10**400, 1]]
#: a shorter list for the slower farm and GeoJSON loaders (each load builds geometry)
FARM_JUNK = [None, "x", [], {}, -1, 0, True, [[1]], 10**400, 1e308, -1e308, "2.5", float("nan"), 1e-320,
             [1e308, 0], [0, 1e-300]]
DELETE = object()


def paths(d, pre=()):
    if pre:
        yield pre
    if isinstance(d, dict):
        for k, v in d.items():
            yield from paths(v, pre + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d[:2]):
            yield from paths(v, pre + (i,))


def mutate(base, path, value):
    d = copy.deepcopy(base)
    t = d
    for k in path[:-1]:
        t = t[k]
    if value is DELETE:
        if not isinstance(t, dict):
            return None
        del t[path[-1]]
    else:
        t[path[-1]] = value
    return d


def check_only_edvrp_errors(base, load, junk=JUNK):
    n_errors = n_ok = 0
    for path in list(paths(base)):
        for value in junk + [DELETE]:
            d = mutate(base, path, value)
            if d is None:
                continue
            try:
                load(d)
                n_ok += 1
            except EdvrpError as exc:
                assert "\n" not in str(exc)
                n_errors += 1
    return n_errors, n_ok


def test_matrix_loader_fuzz():
    inst = random_matrix_instance(np.random.default_rng(0), 3, 2)
    base = json.loads(json.dumps(instance_to_matrix_dict(inst)))
    n_errors, n_ok = check_only_edvrp_errors(base, lambda d: instance_from_dict(d, "m.json"))
    assert n_errors > 500 and n_ok > 0  # most junk is refused; e.g. a changed name is fine


def test_solution_loader_fuzz():
    inst = random_matrix_instance(np.random.default_rng(0), 3, 2)
    base = {"format": "edvrp-solution/1", "routes": [[[1, 0], [2, 1]], [[3, 0]]], "seed": 1,
            "values": {"distance": 1.0}}

    def load(d):
        evaluate(inst, solution_from_dict(d, "s.json"))

    n_errors, n_ok = check_only_edvrp_errors(base, load)
    assert n_errors > 50 and n_ok > 0


@pytest.mark.parametrize("text", ["", "{", "[]", "null", "3", '"edvrp-matrix/1"', '{"format": 3}'])
def test_top_level_junk(tmp_path, text):
    from instances.io import load_instance

    p = tmp_path / "j.json"
    p.write_text(text)
    with pytest.raises(EdvrpError, match="j.json"):
        load_instance(p)


def test_farm_loader_fuzz():
    from instances.farmio import instance_from_farm_dict, instance_to_farm_dict
    from instances.generator import generate_instance

    base = json.loads(json.dumps(instance_to_farm_dict(generate_instance(lines=3, machines=2, seed=0))))
    n_errors, n_ok = check_only_edvrp_errors(base, lambda d: instance_from_farm_dict(d, "f.json"), FARM_JUNK)
    assert n_errors > 300 and n_ok > 0


def test_geojson_reader_fuzz():
    from instances.readers.geojson import parse_geojson
    from tests.instances.geojson_helpers import Drawer, collection, rectangle

    draw = Drawer(metric=True)
    base = collection(draw.field(rectangle(0, 0, 200, 100), name="strip", swath_angle_deg=0.0),
                      draw.depot((0, 0)), draw.road([(0, 0), (-50, -50)]))
    base = json.loads(json.dumps(base))

    def load(d):
        parse_geojson(d, 12.0, metric=True, where="g.geojson")

    n_errors, n_ok = check_only_edvrp_errors(base, load, FARM_JUNK)
    assert n_errors > 100 and n_ok > 0
