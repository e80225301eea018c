"""instances.progress: the progress line's text, the sink a Deadline carries, terminal and non-terminal streams."""

from __future__ import annotations

import io
import os
import pty

import pytest

from instances.progress import (
    LineDisplay,
    ProgressState,
    current_sink,
    format_progress,
    installed,
    is_terminal,
    terminal_display,
)
from instances.stopping import Deadline


class FakeTerminal(io.StringIO):
    """A text stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


class Recorder:
    """A sink that keeps every report."""

    def __init__(self) -> None:
        self.calls: list[tuple[float | None, float | None]] = []

    def report(self, value: float | None = None, bound: float | None = None) -> None:
        self.calls.append((value, bound))


def test_the_line_shows_best_bound_gap_and_elapsed():
    assert format_progress(ProgressState(), 0.04) == "best - | bound - | 0.0 s"
    assert format_progress(ProgressState(value=1234.5), 3.26, "m") == "best 1234.50 m | bound - | 3.3 s"
    st = ProgressState(value=200.0, bound=150.0)
    assert format_progress(st, 12.0, "s") == "best 200.00 s | bound 150.00 s | gap 25.000 % | 12.0 s"
    # a bound rounded past the value: gap 0, never negative
    assert "gap 0.000 %" in format_progress(ProgressState(value=10.0, bound=10.0000001), 1.0)
    # large values: 6 significant digits
    assert format_progress(ProgressState(value=12345678.9), 1.0) == "best 1.23457e+07 | bound - | 1.0 s"


def test_the_state_keeps_the_smallest_value_and_the_largest_bound():
    st = ProgressState()
    for v, b in [(10.0, None), (12.0, 3.0), (None, 2.0), (9.5, float("nan")), (float("nan"), 4.0)]:
        st.update(v, b)
    assert (st.value, st.bound) == (9.5, 4.0)


def test_a_deadline_reports_to_the_installed_sink_and_its_sub_deadlines_too():
    rec = Recorder()
    Deadline().report(value=1.0)  # no sink: nothing happens
    assert current_sink() is None
    with installed(rec):
        assert current_sink() is rec
        d = Deadline(5.0)
        d.report(value=7.0)
        d.sub(0.5).report(bound=3.0)
        Deadline(None, start=0.0).report(value=6.0, bound=4.0)
    assert current_sink() is None
    Deadline().report(value=1.0)  # made after the block: no sink
    assert rec.calls == [(7.0, None), (None, 3.0), (6.0, 4.0)]
    assert Deadline(1.0, start=0.0, progress=rec) == Deadline(1.0, start=0.0)  # the sink is not compared
    with installed(None):  # None installs nothing
        assert current_sink() is None


def test_a_terminal_gets_carriage_return_redraws_and_the_line_is_erased_at_the_end():
    term = FakeTerminal()
    t = [100.0]
    disp = terminal_display(term, unit="m", start=100.0)
    assert isinstance(disp, LineDisplay)
    disp.clock = lambda: t[0]
    disp.report(value=50.0)
    disp.report(value=60.0, bound=40.0)  # a worse value is not kept
    t[0] = 102.5
    disp.draw()
    assert term.getvalue() == "\rbest 50.00 m | bound 40.00 m | gap 20.000 % | 2.5 s\x1b[K"
    disp.close()
    assert term.getvalue().endswith("\r\x1b[K") and "\n" not in term.getvalue()


def test_no_display_when_not_a_terminal_or_quiet():
    assert terminal_display(io.StringIO()) is None
    assert terminal_display(FakeTerminal(), enabled=False) is None
    assert not is_terminal(object()) and is_terminal(FakeTerminal())
    closed = FakeTerminal()
    closed.close()
    assert is_terminal(closed)  # our fake ignores closing; a closed real stream raises, and is no terminal
    shut = io.StringIO()
    shut.close()
    assert not is_terminal(shut)


def test_nothing_is_written_when_nothing_was_drawn():
    term = FakeTerminal()
    disp = LineDisplay(term)
    with installed(disp):
        Deadline().report(value=3.0)
    assert term.getvalue() == ""  # closed before its first redraw: no line to erase
    assert disp.state.value == 3.0


def test_a_real_pseudo_terminal_is_a_terminal_and_gets_the_line():
    master, slave = pty.openpty()
    try:
        with os.fdopen(slave, "w", closefd=False) as stream:
            disp = terminal_display(stream, start=0.0)
            assert disp is not None
            disp.clock = lambda: 1.0
            disp.report(bound=2.0)
            disp.draw()
            disp.close()
        out = os.read(master, 1000).decode()
        assert out.startswith("\rbest - | bound 2.00 | 1.0 s") and out.endswith("\r\x1b[K")
    finally:
        os.close(master)
        os.close(slave)
@pytest.mark.parametrize("quiet", [False, True])
def test_the_cli_draws_only_on_a_terminal_without_quiet(quiet, monkeypatch, tmp_path):
    from edvrp import cli

    term = FakeTerminal()
    monkeypatch.setattr("sys.stderr", term)
    disp = cli.progress_display(quiet=quiet, objective="distance")
    assert (disp is None) == quiet
    monkeypatch.setattr("sys.stderr", io.StringIO())
    assert cli.progress_display(quiet=False, objective="distance") is None


@pytest.fixture
def m5(tmp_path):
    import numpy as np

    from instances.formats.io import save_matrix
    from instances.generate.random_matrix import random_matrix_instance

    path = tmp_path / "m5.json"
    save_matrix(random_matrix_instance(np.random.default_rng(2), 5, 2, name="m5"), path)
    return path


def _run(monkeypatch, stderr, argv):
    import json

    import instances.progress as progress
    from edvrp import cli

    made: list[LineDisplay] = []
    real = progress.terminal_display

    def recording(*a, **k):
        disp = real(*a, **k)
        if disp is not None:
            made.append(disp)
        return disp

    monkeypatch.setattr(progress, "terminal_display", recording)
    out = io.StringIO()
    monkeypatch.setattr("sys.stdout", out)
    monkeypatch.setattr("sys.stderr", stderr)
    code = cli.main([str(a) for a in argv])
    return code, json.loads(out.getvalue()), made


@pytest.mark.parametrize("command", ["certify", "replan"])
def test_certify_and_replan_report_their_final_value_and_bound_to_the_terminal_line(command, monkeypatch, m5,
                                                                                      tmp_path):
    term = FakeTerminal()
    if command == "certify":
        argv = ["certify", m5, "--objective", "distance", "--time-limit", "2", "--json"]
    else:
        from heuristics.simple import simple_plan
        from instances.formats.io import load_instance, save_solution

        plan = tmp_path / "plan.json"
        save_solution(simple_plan(load_instance(m5)), plan)
        argv = ["replan", m5, plan, "--at", "1", "--objective", "distance", "--method", "oga", "--time-limit", "3",
                "--certify", "mip", "--residual", tmp_path / "r.json", "-o", tmp_path / "s.json", "--json"]
    code, out, made = _run(monkeypatch, term, argv)
    assert code == 0
    assert len(made) == 1
    st = made[0].state
    if command == "certify":
        assert st.value == pytest.approx(out["best"]["value"], rel=1e-12)
        assert st.bound == pytest.approx(out["bound"], rel=1e-12)
    else:
        assert st.value == pytest.approx(out["new"]["value"], rel=1e-12)
        assert st.bound == pytest.approx(out["new"]["bound"], rel=1e-12)
    text = term.getvalue()
    # every redraw (however many the run's length allowed) starts with \r; the line is erased at the end
    assert text == "" or (text.startswith("\rbest ") and text.endswith("\r\x1b[K") and "\n" not in text)


@pytest.mark.parametrize("stderr, extra", [(io.StringIO(), []), (FakeTerminal(), ["--quiet"])])
def test_no_progress_line_off_a_terminal_or_with_quiet(stderr, extra, monkeypatch, m5):
    code, out, made = _run(monkeypatch, stderr, ["certify", m5, "--objective", "time", "--time-limit", "3", "--json",
                                                 *extra])
    assert code == 0 and out["best"]["value"] > 0
    assert made == [] and stderr.getvalue() == ""


def test_erase_line_clears_the_installed_display_for_a_message():
    from instances.progress import erase_line

    term = FakeTerminal()
    disp = LineDisplay(term, start=0.0, clock=lambda: 1.0)
    erase_line()  # nothing installed: nothing happens
    with installed(disp):
        erase_line()  # nothing drawn yet: nothing to erase
        assert term.getvalue() == ""
        disp.draw()
        erase_line()
        assert term.getvalue() == "\rbest - | bound - | 1.0 s\x1b[K\r\x1b[K"
