"""instances.plotting.gantt: one row per machine (idle, work, refill bars on the evaluator's clock), the makespan."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.generate.random_matrix import random_matrix_instance, tiny_capacity_instance
from instances.plans.refill import refill_plan
from instances.plans.timeline import IDLE, REFILL, WORK, timeline
from instances.plotting.gantt import GIDS, MAKESPAN_GID, gantt_figure, render_gantt
from tests.helpers import random_plan


def _bars(fig, kind):
    """(start, width, row) of every bar of ``kind``."""
    ax = fig.axes[0]
    out = []
    for c in ax.collections:
        if c.get_gid() == GIDS[kind]:
            for path in c.get_paths():
                xs, ys = path.vertices[:, 0], path.vertices[:, 1]
                out.append((float(xs.min()), float(xs.max() - xs.min()), round(float(ys.mean()))))
    return sorted(out)


@pytest.mark.parametrize("seed", range(6))
def test_the_bars_are_the_timelines_events(seed):
    inst = tiny_capacity_instance(seed)
    plan = refill_plan(inst, random_plan(np.random.default_rng(seed), inst), "time")
    tl = timeline(inst, plan)
    fig = gantt_figure(tl)
    try:
        M = inst.n_machines
        for kind in (IDLE, WORK, REFILL):
            want = sorted((e.start_s, e.duration_s, M - 1 - k) for k, mt in enumerate(tl.machines)
                          for e in mt.events if e.kind == kind and e.duration_s > 0)
            got = _bars(fig, kind)
            assert len(got) == len(want)
            assert np.allclose(np.array(got).reshape(-1, 3), np.array(want).reshape(-1, 3))
        lines = [ln for ln in fig.axes[0].lines if ln.get_gid() == MAKESPAN_GID]
        assert len(lines) == 1 and lines[0].get_xdata()[0] == pytest.approx(evaluate(inst, plan).makespan)
        assert len(fig.axes[0].get_yticks()) == M
    finally:
        plt.close(fig)


def test_render_gantt_writes_a_png_for_a_matrix_instance(tmp_path):
    inst = random_matrix_instance(np.random.default_rng(3), 8, 3, yards=1, ready=40.0)
    out = tmp_path / "g.png"
    render_gantt(inst, random_plan(np.random.default_rng(1), inst), out)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5_000


def test_a_bad_suffix_is_refused_and_nothing_is_written(tmp_path):
    inst = random_matrix_instance(np.random.default_rng(3), 4, 2)
    with pytest.raises(EdvrpError, match="must end in an image format"):
        render_gantt(inst, random_plan(np.random.default_rng(1), inst), tmp_path / "g.nope")
    assert not list(tmp_path.iterdir())
