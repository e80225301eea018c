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


# -- capacity: refill stops drawn ----------------------------------------------------------------------
def _capture(monkeypatch):
    """Keep the axes that render draws (its _finish still writes the figure)."""
    from instances.plotting import render as mod

    got = []
    real = mod._finish

    def keep(fig, ax, *a, **k):
        got.append((ax, [h.get_label() for h in a[0]]))
        return real(fig, ax, *a, **k)

    monkeypatch.setattr(mod, "_finish", keep)
    return got


def _stops_drawn(ax):
    from instances.plotting.render import DETOUR_GID, REFILL_GID

    marks = [c for c in ax.collections if c.get_gid() == REFILL_GID]
    labels = [t.get_text() for t in ax.texts if t.get_gid() == REFILL_GID]
    detours = [ln for ln in ax.lines if ln.get_gid() == DETOUR_GID]
    return marks, labels, detours


def _sprayed():
    from instances.plans.construct import start_plan
    from instances.plans.refill import refill_plan

    inst = generate_instance(fields=2, machines=2, seed=1, preset="sprayer", capacity=300)
    return inst, refill_plan(inst, Solution(start_plan(inst.without_capacity(), "time")), "time")


def test_render_draws_each_refill_stop_with_its_detour_and_number(tmp_path, monkeypatch):
    got = _capture(monkeypatch)
    inst, plan = _sprayed()
    render(inst, plan, tmp_path / "plan.png")
    ax, legend = got[-1]
    marks, labels, detours = _stops_drawn(ax)
    assert len(marks) == plan.n_stops >= 2 and len(detours) == 2 * plan.n_stops
    want = [f"{inst.machines[k].name}.{n}" for k in range(inst.n_machines) for n in range(1, len(plan.stops(k)) + 1)]
    assert labels == want
    assert f"refill stop (machine.n): {plan.n_stops}" in legend
    render(inst.without_capacity(), plan.replace(refills=()), tmp_path / "plain.png")
    assert _stops_drawn(got[-1][0]) == ([], [], [])


def test_render_replan_draws_the_stops_before_and_after_T(tmp_path, monkeypatch):
    from instances.evaluate import evaluate
    from instances.plans.residual import carry_over, residual_instance, simulate
    from instances.plotting.render import render_replan

    got = _capture(monkeypatch)
    inst, plan = _sprayed()
    T = 0.5 * evaluate(inst, plan).makespan
    snap = simulate(inst, plan, T)
    res = residual_instance(inst, snap)
    new = carry_over(inst, snap, res, "time")
    render_replan(inst, snap, res, new, tmp_path / "replan.png")
    marks, labels, detours = _stops_drawn(got[-1][0])
    before = sum(len(s.refills) for s in snap.machines)
    assert before >= 1 and len(marks) == before + new.n_stops and len(detours) == 2 * len(marks)
