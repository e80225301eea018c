"""``--time-limit`` is a wall-clock promise for the whole command: loading counts, ``runtime_s`` is the
time from the command's start, and a command whose limit runs out before it has anything to write
exits 124 with nothing written (one stderr line)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

import edvrp.cli as cli_module
from edvrp import generate_instance
from instances import load_instance, save_instance, save_solution
from instances.evaluate import evaluate

#: how long the patched loader takes: longer than the limits below, so loading alone uses them up
SLOW_LOAD_S = 0.6


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    """A tiny farm and a plan of it (one machine does every line), in ``tmp_path``."""
    inst = generate_instance(lines=5, machines=2, seed=4)
    farm = tmp_path / "farm.json"
    save_instance(inst, farm)
    from instances.solution import Solution

    plan = tmp_path / "plan.json"
    save_solution(Solution((tuple((p, 0) for p in range(1, 6)), ())), plan)
    return {"farm": farm, "plan": plan, "dir": tmp_path}


@pytest.fixture
def slow_load(monkeypatch):
    """``load_instance`` in the CLI takes :data:`SLOW_LOAD_S` longer (a large file, a slow disk)."""
    def slow(path):
        time.sleep(SLOW_LOAD_S)
        return load_instance(path)

    monkeypatch.setattr(cli_module, "load_instance", slow)


def _commands(f: dict[str, Path], limit: str) -> dict[str, list[str]]:
    d = f["dir"]
    t = ["--time-limit", limit]
    return {
        "solve": ["solve", f["farm"], "--method", "oga", "--objective", "time", *t, "-o", d / "out.json"],
        "certify": ["certify", f["farm"], "--objective", "time", *t, "-o", d / "out.json"],
        "replan": ["replan", f["farm"], f["plan"], "--at", "1", "--objective", "time", *t,
                   "--residual", d / "r.json", "-o", d / "s.json"],
        "render": ["render", f["farm"], f["plan"], *t, "-o", d / "fig.png"],
        "export": ["export", f["farm"], *t, "-o", d / "m.json"],
        "export --geojson": ["export", f["farm"], f["plan"], *t, "--geojson", d / "g.geojson"],
    }


@pytest.mark.parametrize("command", ["solve", "certify", "replan", "render", "export", "export --geojson"])
def test_a_limit_used_up_by_loading_exits_124_and_writes_nothing(files, slow_load, cli, command):
    before = sorted(p.name for p in files["dir"].iterdir())
    code, out, err = cli(*_commands(files, "0.3")[command])
    assert code == cli_module.EXIT_TIME_LIMIT == 124, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--time-limit 0.3 s" in lines[0] and "nothing written" in lines[0], err
    assert "Traceback" not in err and out == ""
    assert sorted(p.name for p in files["dir"].iterdir()) == before  # no output, no temporary


@pytest.mark.parametrize("command", ["solve", "replan"])
def test_runtime_counts_loading(files, slow_load, cli, command):
    """The result's runtime_s is the wall time since the command started, the slow loading included."""
    argv = _commands(files, "30")[command]
    code, _, err = cli(*argv)
    assert code == 0, err
    written = files["dir"] / ("out.json" if command == "solve" else "s.json")
    doc = json.loads(written.read_text())
    assert doc["runtime_s"] >= SLOW_LOAD_S
    # the plan written is the evaluator's (the runtime change touched nothing else)
    inst = load_instance(files["dir"] / "r.json") if command == "replan" else load_instance(files["farm"])
    from instances import load_solution

    assert evaluate(inst, load_solution(written)).values == pytest.approx(doc["values"], rel=1e-12)


def test_export_and_render_within_their_limit_write_their_file(files, cli):
    argv = _commands(files, "60")
    assert cli(*argv["export"])[0] == 0 and (files["dir"] / "m.json").exists()
    assert cli(*argv["render"])[0] == 0 and (files["dir"] / "fig.png").stat().st_size > 1000


def test_process_start_is_the_console_scripts_origin():
    """The console script counts from the process start, before the CLI module was imported."""
    from instances.stopping import process_age

    age = process_age()
    assert age is not None
    assert abs(cli_module.STARTED - (time.perf_counter() - age)) < 0.05
