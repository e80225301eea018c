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

#: wall-clock assertions: `make test` runs these alone, not beside a parallel worker
pytestmark = pytest.mark.serial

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


def test_a_stopped_hard_stop_disarms_its_timer_and_a_late_signal_does_not_raise():
    """The timer stops the block; afterwards no timer is armed, the handler before it is back, and the block's
    handler called late (a signal delivered while the clean-up runs) returns quietly instead of raising."""
    import signal

    from instances.stopping import Deadline, DeadlineReached, hard_stop

    before = signal.getsignal(signal.SIGALRM)
    seen = []
    with pytest.raises(DeadlineReached), hard_stop(Deadline(3600.0)):
        seen.append(signal.getsignal(signal.SIGALRM))
        signal.setitimer(signal.ITIMER_REAL, 1e-6)  # the deadline "passes" now
        time.sleep(1.0)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert signal.getsignal(signal.SIGALRM) is before
    assert seen[0](signal.SIGALRM, None) is None
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)  # nor re-armed


def test_a_pricing_stopped_by_the_deadline_found_nothing_and_proved_nothing(hand, monkeypatch):
    """The column generation's pricing runs under its T's deadline: past it, an inexact outcome with no routes
    (no bound is claimed from it), and the makespan bound stays a bound with its plan the start."""
    import numpy as np

    from instances.stopping import Deadline
    from models.makespan.bounds import makespan_bound
    from models.makespan.colgen import ColgenAtHorizon, MakespanLP, _Counters
    from models.makespan.pricing import EXACT

    monkeypatch.setattr("models.bounds.TIMED_FROM_LINES", 0)  # the timer from 120 lines: here too
    lp = MakespanLP(hand)
    T = 1e9
    at = ColgenAtHorizon(T, lp.master, lp.pricer, lp.params, Deadline(0.0), _Counters())
    pi = np.ones(hand.n_lines)
    grid = np.array([T])
    out = at._stoppable(lp.pricer.price, 0, pi, 0.0, T, EXACT, None, grid=grid)
    assert not out.exact and out.routes == [] and out.front.tolist() == [-1.0]
    # with time the same pricing is exact and finds routes
    live = ColgenAtHorizon(T, lp.master, lp.pricer, lp.params, Deadline(60.0), _Counters())
    ok = live._stoppable(lp.pricer.price, 0, pi, 0.0, T, EXACT, None, grid=grid)
    assert ok.exact and ok.routes
    # the whole bound with no time left: still a bound (at most the optimum), its plan the start
    from models.brute import solve_brute

    opt = solve_brute(hand, "time").value
    res = makespan_bound(hand, Deadline(0.0))
    assert res.bound is not None and res.bound <= opt * (1 + 1e-9) and res.value >= opt * (1 - 1e-9)


def test_routing_returns_its_start_when_the_model_cannot_be_built_in_the_time_left(monkeypatch):
    """A model whose (estimated) build takes more than half the time left is not started: the start plan,
    status feasible (the search never ran: nothing is claimed), and a warm start is kept when it is the better."""
    import numpy as np

    import models.routing as routing
    from instances.generate.random_matrix import random_matrix_instance
    from instances.plans.construct import start_plan
    from instances.result import Status
    from instances.solution import Solution
    from instances.stopping import Deadline
    from instances.validate import validate

    inst = random_matrix_instance(np.random.default_rng(3), 8, 2)
    monkeypatch.setattr("models.bounds.TIMED_FROM_LINES", 0)
    monkeypatch.setattr(routing, "BUILD_S_PER_ENTRY", 1.0)  # 17 x 17 x 3 entries: 867 s estimated
    assert routing.build_seconds(inst, "time") == pytest.approx(17 * 17 * 3)
    res = routing.solve_routing(inst, "time", deadline=Deadline(60.0))
    validate(inst, res.solution)
    assert res.status is Status.FEASIBLE and res.stats.routing_status == "NOT_STARTED"
    assert res.solution.routes == routing.makespan_start(inst).routes
    own = Solution(tuple(tuple(r) for r in start_plan(inst, "fuel")))
    warm = Solution(((), tuple((p, 0) for p in range(1, 9))))  # one machine does all: worse than its own
    res = routing.solve_routing(inst, "fuel", deadline=Deadline(60.0), warm_start=warm)
    assert res.stats.routing_status == "NOT_STARTED" and res.stats.start == "greedy"
    assert res.value == pytest.approx(evaluate(inst, own).value("fuel"))
    assert res.value < evaluate(inst, warm).value("fuel")
    # with the time the estimate needs, the search runs
    monkeypatch.setattr(routing, "BUILD_S_PER_ENTRY", 1e-9)
    res = routing.solve_routing(inst, "time", deadline=Deadline(0.5))
    assert res.stats.routing_status not in ("NOT_STARTED", "NOT_BUILT")


def test_routing_does_not_start_a_matrix_the_time_left_cannot_cover(monkeypatch):
    import numpy as np

    import models.routing as routing
    from instances.generate.random_matrix import random_matrix_instance
    from instances.stopping import Deadline, DeadlineReached

    inst = random_matrix_instance(np.random.default_rng(3), 8, 2)
    monkeypatch.setattr(routing, "BUILD_S_PER_ENTRY", 1.0)
    with pytest.raises(DeadlineReached, match="17 x 17 matrix"):
        routing.build_model(inst, "distance", deadline=Deadline(60.0))
    assert routing.build_model(inst, "distance", deadline=Deadline()).routing is not None  # no limit: built


# (certify's case ended 2.31 and 2.33 s after its call at the end of a whole serial suite, never alone nor in
# tests/edvrp; `make test` runs this module in a process of its own now: the 5000-test heap is not there)
@pytest.mark.parametrize("entry", ["replan", "certify"])
def test_the_time_limit_counts_from_the_call_imports_included(monkeypatch, entry):
    """replan and certify start their clock on their first line: a slow step before their deadline (the
    solvers' imports took 0.4 s on a loaded machine, and replan --time-limit 30 ended at 30.38 s) is
    taken from the time the method gets, not added to it.

    certify imports its solvers and heuristics before it splits its time (numba and scipy: 0.7 s of an
    idle machine, 1-1.5 s of a loaded one, a floor no limit can go under), so it gets 2 s here: with 1 s
    it ended 1.49-1.86 s after its call in CI when OGA still loaded its kernels inside its 0.25 s share."""
    import edvrp.methods as methods
    from edvrp.certification import certify
    from edvrp.replanning import replan
    from instances.solution import Solution

    slow_s, limit = 0.3, (1.0 if entry == "replan" else 2.0)
    get_method = methods.get_method
    calls = iter(range(1000))

    def slow_get_method(name):
        if next(calls) == 0:  # the first look-up, before the deadline in replan
            time.sleep(slow_s)
        return get_method(name)

    given = []
    solve = methods.solve

    spans = []

    def spy(*args, **kwargs):
        given.append(kwargs.get("time_limit"))
        t0 = time.perf_counter() - t
        out = solve(*args, **kwargs)
        spans.append((args[2] if len(args) > 2 else kwargs.get("method"), kwargs.get("time_limit"),
                      round(t0, 3), round(time.perf_counter() - t, 3)))
        return out

    monkeypatch.setattr(methods, "get_method", slow_get_method)
    monkeypatch.setattr(methods, "solve", spy)
    inst = generate_instance(lines=5, machines=2, seed=4)
    t = time.perf_counter()
    if entry == "replan":
        plan = Solution((tuple((p, 0) for p in range(1, 6)), ()))
        replan(inst, plan, 1.0, "time", "oga", time_limit=limit)
    else:
        monkeypatch.setattr("edvrp.certification.heuristics", lambda: (slow_get_method("oga") and None) or ["oga"])
        certify(inst, "time", heuristic="oga", time_limit=limit)
    took = time.perf_counter() - t
    from edvrp.certification import HEURISTIC_SHARE

    share = 1.0 if entry == "replan" else HEURISTIC_SHARE
    assert given and given[0] is not None and given[0] <= share * (limit - slow_s) + 0.01
    assert took <= limit + 0.25, f"{took:.3f} s; the solves' limits and (start, end) offsets: {spans}"
