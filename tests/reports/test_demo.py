"""``make demo`` end to end: figures and a summary whose numbers are the evaluator's."""

from __future__ import annotations

import pytest

from heuristics.simple import simple_plan
from instances.evaluate import evaluate
from reports.demo import load_default_farm, main


def test_demo_writes_figures_and_summary(tmp_path, capsys):
    assert main(["--out", str(tmp_path)]) == 0
    assert "wrote" in capsys.readouterr().out
    for png in ("farm.png", "simple_plan.png"):
        data = (tmp_path / png).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    text = (tmp_path / "README.md").read_text()
    inst, _ = load_default_farm()
    assert inst.n_machines == 4 and [m.name for m in inst.machines] == ["M1", "M2", "M3", "M4"]
    ev = evaluate(inst, simple_plan(inst))
    assert f"{inst.n_lines} working lines" in text
    assert f"s_P = {ev.values['distance']:.1f}" in text
    assert f"t_P = {ev.values['time']:.1f}" in text
    assert f"c_P = {ev.values['fuel']:.3f}" in text
    for k, m in enumerate(inst.machines):
        assert f"| {m.name} | {len(simple_plan(inst).routes[k])} | {ev.idle[k]:.1f} |" in text


def test_default_farm_matches_its_generator_options():
    gen = pytest.importorskip("instances.generator")
    inst, source = load_default_farm()
    fresh = gen.generate_instance(fields=4, fleet="paper4", seed=0)
    assert (inst.distance == fresh.distance).all() and inst.machines == fresh.machines
