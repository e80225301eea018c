"""models.highs: the one HiGHS set-up (quiet banner, options, the time-limit rule, start detection)."""

from __future__ import annotations

import time

import pytest

from models.highs import configured_highs, set_time_limit, start_accepted


def option(h, name):
    """An option's value (highspy returns (status, value) in some versions)."""
    v = h.getOptionValue(name)
    return v[1] if isinstance(v, tuple) else v


def test_configured_highs_is_quiet_and_collects_its_log(capfd):
    h, lines = configured_highs(threads=1, seed=7, mip_gap=1e-4, highs_options={"presolve": "off"})
    assert capfd.readouterr().out == ""  # no banner on stdout: it would corrupt --json output
    assert option(h, "random_seed") == 7 and option(h, "mip_rel_gap") == pytest.approx(1e-4)
    assert option(h, "presolve") == "off" and option(h, "log_to_console") is False
    h.run()  # an empty model: HiGHS logs something
    assert capfd.readouterr().out == "" and lines


def test_time_limit_rule():
    h, _ = configured_highs()
    assert set_time_limit(h, time.perf_counter() + 10.0)
    assert 8.0 < option(h, "time_limit") <= 9.0  # 90 % of what is left
    assert set_time_limit(h, time.perf_counter() + 0.01) and option(h, "time_limit") == pytest.approx(0.05)
    assert not set_time_limit(h, time.perf_counter() - 1.0)
    assert set_time_limit(h, float("inf"))


@pytest.mark.parametrize("lines,verdict", [
    (["Assessing feasibility of MIP solution ...: feasible"], True),
    (["  Assessing feasibility of MIP solution ...: infeasible"], False),
    (["MIP start solution is feasible, objective value is 12"], True),
    (["MIP start solution is infeasible"], False),
    (["User-supplied values of discrete variables yield feasible solution"], True),
    (["User-supplied values of discrete variables cannot yield feasible solution"], False),
    (["Presolving model", "Solving MIP"], None),
    ([], None),
])
def test_start_accepted_reads_every_highs_wording(lines, verdict):
    assert start_accepted(lines) is verdict
