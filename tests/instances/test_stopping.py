"""instances.stopping: the Deadline every method polls, the process-wide interrupt, time-limit checks."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest

from instances.errors import EdvrpError
from instances.stopping import Deadline, check_time_limit, clear_interrupt, interrupt_requested, request_interrupt


def test_no_limit_never_expires_but_an_interrupt_stops_it():
    d = Deadline()
    assert d.time_limit is None and d.at == math.inf and d.remaining() == math.inf
    assert not d.expired() and not d.timed_out() and not d.interrupted()
    request_interrupt()
    try:
        assert interrupt_requested() and d.expired() and d.interrupted() and not d.timed_out()
        assert d.remaining() == 0.0
    finally:
        clear_interrupt()
    assert not interrupt_requested() and not d.expired()


def test_a_limit_counts_from_the_start():
    t0 = time.perf_counter()
    d = Deadline(30.0, start=t0 - 40.0)  # the caller's set-up time counts
    assert d.expired() and d.timed_out() and d.remaining() == 0.0 and d.elapsed() >= 40.0
    assert Deadline(0.0).expired()
    live = Deadline(60.0)
    assert not live.expired() and 0 < live.remaining() <= 60.0 and live.at == pytest.approx(live.start + 60.0)


def test_sub_deadlines_never_outlast_the_parent():
    parent = Deadline(100.0)
    half = parent.sub(0.5)
    assert 49.0 < half.time_limit <= 50.0
    assert parent.sub(1.0, seconds=3.0).time_limit == 3.0
    assert Deadline().sub(0.5).time_limit is None and Deadline().sub(1.0, seconds=2.0).time_limit == 2.0
    assert Deadline(0.0).sub(0.9).time_limit == 0.0


@pytest.mark.parametrize("bad", [-1, float("inf"), float("nan"), "ten", True, [1]])
def test_bad_time_limits_are_edvrp_errors(bad):
    with pytest.raises(EdvrpError, match="time_limit"):
        check_time_limit(bad)
    with pytest.raises(EdvrpError, match="time_limit"):
        Deadline(bad)


def test_good_time_limits():
    assert check_time_limit(None) is None and check_time_limit(0) == 0.0 and check_time_limit("2.5") == 2.5
    with pytest.raises(EdvrpError, match="budget"):
        check_time_limit(-1, name="budget")


def test_process_age_counts_from_the_process_start():
    """A process that sleeps 0.4 s before it asks is at least 0.4 s old (start-up counted too)."""
    import subprocess
    import sys

    from instances.stopping import process_age

    code = "import time; time.sleep(0.4); from instances.stopping import process_age; print(process_age())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parents[2]).stdout
    age = float(out)
    assert 0.4 <= age < 30.0
    here = process_age()
    assert here is not None and here > 0.0


def test_hard_stop_raises_in_code_that_does_not_poll():
    """A busy loop that never asks the deadline is stopped at it; the timer is disarmed afterwards."""
    import signal

    from instances.stopping import DeadlineReached, hard_stop

    with pytest.raises(DeadlineReached):
        with hard_stop(Deadline(0.2)):
            while True:
                pass
    assert signal.getitimer(signal.ITIMER_REAL)[0] == 0.0
    with hard_stop(Deadline(None)):  # no limit: a no-op
        assert signal.getitimer(signal.ITIMER_REAL)[0] == 0.0


def test_hard_stop_fires_again_when_its_first_stop_is_swallowed():
    """A stop that lands in a finaliser is swallowed (an unraisable exception); the timer fires again."""
    from instances.stopping import DeadlineReached, hard_stop

    swallowed = 0
    give_up = time.perf_counter() + 5.0
    with pytest.raises(DeadlineReached):
        with hard_stop(Deadline(0.1)):
            while time.perf_counter() < give_up:
                try:
                    while time.perf_counter() < give_up:
                        pass
                except DeadlineReached:
                    if swallowed:
                        raise
                    swallowed += 1  # the first stop lost, as in a __del__
    assert swallowed == 1
