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
        [0, -1, 2, 3], [-1, 0, 0, 0]]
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


def check_only_edvrp_errors(base, load):
    n_errors = n_ok = 0
    for path in list(paths(base)):
        for value in JUNK + [DELETE]:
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
