"""instances.plotting.render: drawing farms and plans."""

from __future__ import annotations

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.plotting.render import render
from instances.solution import Solution


def test_render_farm_and_plan_writes_a_png(tmp_path):
    inst = generate_instance(fields=2, machines=3, seed=1)
    routes = [[] for _ in range(3)]
    for ln in inst.farm.lines:  # field-wise boustrophedon; machine 3 stays home
        routes[ln.field].append((ln.id, ln.rank % 2))
    for sol, name in ((None, "farm.png"), (Solution(routes, method="fieldwise"), "plan.png")):
        out = tmp_path / name
        render(inst, sol, out)
        data = out.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_render_refuses_matrix_instances(tmp_path):
    inst = random_matrix_instance(np.random.default_rng(0), 4, 2)
    with pytest.raises(EdvrpError, match="render needs a farm instance"):
        render(inst, None, tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_render_a_plan_from_and_to_yards(tmp_path):
    """Machines at yards: the yards are drawn and each route runs from its machine's start to its end."""
    from instances.formats.farmio import instance_from_farm_dict, instance_to_farm_dict

    d = instance_to_farm_dict(generate_instance(lines=6, machines=2, seed=2))
    x, y = d["fields"][0]["outline"][2]
    d["yards"] = [{"name": "barn", "point": [x + 20.0, y + 20.0]}]
    d["machines"][1].update(start="barn", end="barn", ready_s=30.0)
    inst = instance_from_farm_dict(d, "yard-farm")
    out = tmp_path / "yards.png"
    render(inst, Solution([[(1, 0), (2, 1), (3, 0)], [(4, 1), (5, 0), (6, 1)]]), out)
    assert out.read_bytes()[:4] == b"\x89PNG" and out.stat().st_size > 10_000
