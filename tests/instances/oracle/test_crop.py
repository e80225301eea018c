"""Cropped sub-instances and the small farms of the oracle."""

from __future__ import annotations

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.evaluate import evaluate, route_idle
from instances.generate.generator import PUBLIC_SIDE, generate_instance
from instances.oracle.crop import crop_lines, small_farm, split_lines
from instances.solution import Solution


@pytest.fixture(scope="module")
def full():
    return generate_instance(fields=2, machines=3, seed=7)


def test_crop_keeps_distances_lengths_and_fields(full):
    keep = [5, 2, 9]
    sub = crop_lines(full, keep)
    idx = [0] + keep
    assert sub.n_lines == 3 and sub.machines == full.machines
    for a, i in enumerate(idx):
        assert sub.line_length[a] == full.line_length[i]
        for b, j in enumerate(idx):
            assert np.array_equal(sub.distance[a, b], full.distance[i, j])
    # a route on the crop idles what the same route idles on the full farm
    assert route_idle(sub, [(1, 1), (3, 0), (2, 0)]) == route_idle(full, [(5, 1), (9, 0), (2, 0)])
    plan = Solution((((1, 1), (3, 0)), ((2, 0),), ()))
    assert evaluate(sub, plan).work.sum() == pytest.approx(full.line_length[keep].sum(), rel=1e-12)
    assert sub.obeys_triangle()
    assert sub.meta["crop"] == {"of": full.name, "lines": keep}


def test_crop_renumbers_fields_and_ranks(full):
    f = full.line_field
    a = [int(i) for i in np.flatnonzero(f == 1)[:2]]
    b = [int(i) for i in np.flatnonzero(f == 0)[1:4]]
    sub = crop_lines(full, a[::-1] + b)
    assert sub.line_field.tolist() == [-1, 0, 0, 1, 1, 1]
    assert sub.line_rank[1:3].tolist() == [1, 0]  # a reversed: original rank order kept
    assert sub.line_rank[3:].tolist() == [0, 1, 2]


@pytest.mark.parametrize("keep,msg", [([], "at least one"), ([1, 1], "distinct"), ([0], "not in"),
                                      ([10_000], "not in")])
def test_crop_bad_keep(full, keep, msg):
    with pytest.raises(EdvrpError, match=msg):
        crop_lines(full, keep)


def test_split_lines():
    rng = np.random.default_rng(0)
    for _ in range(50):
        c = split_lines(rng, 9, [3, 5, 4])
        assert sum(c) == 9 and all(1 <= x <= s for x, s in zip(c, [3, 5, 4]))
    with pytest.raises(EdvrpError):
        split_lines(rng, 2, [3, 3, 3])
    with pytest.raises(EdvrpError):
        split_lines(rng, 10, [3, 3, 3])


@pytest.mark.parametrize("fields,lines,machines", [(1, 6, 2), (3, 8, 3), (4, 12, 4)])
def test_small_farm(fields, lines, machines):
    inst = small_farm(fields, lines, machines, seed=11)
    again = small_farm(fields, lines, machines, seed=11)
    assert inst.n_lines == lines and inst.n_machines == machines
    assert len(set(inst.line_field[1:].tolist())) == fields
    assert np.array_equal(inst.distance, again.distance)
    assert inst.name == f"small-f{fields}-l{lines}-m{machines}-s11" and "generate_instance" in inst.meta["source"]
    # per field, the kept lines are neighbours on the original farm (consecutive ranks)
    full = generate_instance(fields=fields, machines=machines, seed=11, sides=PUBLIC_SIDE)
    kept = np.array(inst.meta["crop"]["lines"])
    for f in set(full.line_field[kept].tolist()):
        ranks = np.sort(full.line_rank[kept[full.line_field[kept] == f]])
        assert np.array_equal(ranks, np.arange(ranks[0], ranks[0] + ranks.size))


def test_cropping_keeps_demands_capacities_and_refill_sites():
    from instances.formats.farmio import instance_from_farm_dict

    d = {"format": "edvrp-instance/1", "swath_width": 12,
         "fields": [{"outline": [[0, 0], [300, 0], [300, 200], [0, 200]], "rate": 100}], "depot": [0, 0],
         "yards": [{"name": "shed", "point": [300, 200]}, {"name": "tap", "point": [300, 0], "refill": True}],
         "machines": [{"name": "A", "work_speed": 2, "idle_speed": 4, "work_fuel": 0.01, "idle_fuel": 0.005,
                       "start": "shed", "capacity": 60, "refill_s": 30}]}
    inst = instance_from_farm_dict(d, "f.json")
    L = inst.n_lines
    crop = crop_lines(inst, [5, 2, 9])
    assert crop.demand.tolist() == [0.0] + [inst.demand[p] for p in (5, 2, 9)]
    assert crop.refill_sites == (0, 3 + 2) and inst.refill_sites == (0, L + 2)  # yard 'tap' renumbered
    assert crop.machines[0].start == 3 + 1 and crop.capacity.tolist() == [60.0] and crop.refill_time.tolist() == [30]
    assert np.array_equal(crop.distance[4:, 4:], inst.distance[L + 1:, L + 1:])
    assert crop_lines(inst.without_capacity(), [5, 2]).line_demand is None
