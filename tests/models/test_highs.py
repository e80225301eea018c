"""models.highs: the one HiGHS set-up (quiet banner, options, the time-limit rule, start detection)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from models.highs import configured_highs, run_mip, set_time_limit, start_accepted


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


class RunHundredSeconds:
    """A model that has run 100 s so far: it records the options set on it."""

    def __init__(self) -> None:
        self.options: dict[str, float] = {}

    def getRunTime(self) -> float:  # noqa: N802 - HiGHS' name
        return 100.0

    def setOptionValue(self, name: str, value: float) -> None:  # noqa: N802 - HiGHS' name
        self.options[name] = value


def test_time_limit_counts_on_top_of_the_runs_so_far():
    """An LP run compares time_limit with the run time summed over every run(): the share goes on top of it."""
    h = RunHundredSeconds()
    assert set_time_limit(h, time.perf_counter() + 10.0)
    assert 108.0 < h.options["time_limit"] <= 109.0


def test_a_mip_run_gets_the_share_alone():
    """A MIP run compares time_limit with its own clock: the runs before it on the model do not count."""
    h = RunHundredSeconds()
    assert set_time_limit(h, time.perf_counter() + 10.0, mip=True)
    assert 8.0 < h.options["time_limit"] <= 9.0


def _market_split(h) -> None:
    """A market-split problem (Cornuejols-Dawande: 4 equality rows over 36 binaries, half of each row's sum):
    it keeps branch-and-bound busy for far longer than a test."""
    rng = np.random.default_rng(3)
    a = rng.integers(0, 100, (4, 36)).astype(float)
    h.addVars(36, np.zeros(36), np.ones(36))
    for row in a:
        rhs = float(np.floor(row.sum() / 2))
        h.addRow(rhs, rhs, 36, np.arange(36, dtype=np.int32), row)


def test_highs_times_a_mip_run_on_its_own_clock():
    # the rule above, checked on HiGHS itself: after 0.5 s of LP runs on the model, a MIP given a time_limit
    # of 0.4 runs until its own clock reaches it (HiGHS 1.16); on the summed clock it would stop at once
    import highspy

    h, lines = configured_highs(highs_options={"presolve": "off"})
    _market_split(h)
    while h.getRunTime() < 0.5:
        h.clearSolver()
        h.run()
    h.changeColsIntegrality(36, np.arange(36, dtype=np.int32), np.full(36, highspy.HighsVarType.kInteger))
    h.setOptionValue("time_limit", 0.4)
    before = h.getRunTime()
    ms, stop, _ = run_mip(h, None, lines)
    assert ms == highspy.HighsModelStatus.kTimeLimit and stop == "time_limit"
    assert h.getRunTime() - before > 0.3  # HiGHS' own clock ran to its limit (the summed one was past it)


def test_a_run_past_its_deadline_is_stopped_by_the_callbacks_and_reads_as_a_time_limit():
    # HiGHS overshoots its own limit on large models: the interrupt callbacks stop it at the deadline itself.
    # HiGHS' own limit is set 5 s away, so only the callbacks can stop the market split at the 0.3 s deadline
    # (without them it ends at 5 s with kTimeLimit)
    import highspy

    h, lines = configured_highs(highs_options={"presolve": "off"})
    _market_split(h)
    h.changeColsIntegrality(36, np.arange(36, dtype=np.int32),
                            np.full(36, highspy.HighsVarType.kInteger))
    assert set_time_limit(h, time.perf_counter() + 0.3, mip=True)
    h.setOptionValue("time_limit", 5.0)
    ms, stop, _ = run_mip(h, None, lines)
    assert ms == highspy.HighsModelStatus.kInterrupt and stop == "time_limit"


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


def test_solve_lp_equals_scipy_linprog_on_random_lps():
    """models.highs.solve_lp (HiGHS direct, used by the combinatorial bounds so that certify need not import
    scipy.optimize) gives scipy's linprog optimum, and None where linprog finds the LP infeasible; with scipy
    sparse rows it gives what it gives with dense ones."""
    from scipy.optimize import linprog
    from scipy.sparse import csr_matrix

    from models.highs import solve_lp

    rng = np.random.default_rng(5)
    infeasible = 0
    for _ in range(40):
        n, m_ub, m_eq = int(rng.integers(2, 8)), int(rng.integers(1, 5)), int(rng.integers(0, 3))
        c = rng.normal(size=n)
        a_ub, b_ub = rng.normal(size=(m_ub, n)), rng.normal(size=m_ub)
        a_eq, b_eq = rng.normal(size=(m_eq, n)), rng.normal(size=m_eq)
        lower = np.where(rng.random(n) < 0.2, -np.inf, 0.0)
        upper = np.where(rng.random(n) < 0.5, np.inf, rng.uniform(1, 3, size=n))
        lower = np.where(np.isfinite(upper) | np.isfinite(lower), lower, -5.0)  # keep it bounded below
        ref = linprog(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq if m_eq else None, b_eq=b_eq if m_eq else None,
                      bounds=list(zip(lower, upper)), method="highs")
        got = solve_lp(c, a_ub, b_ub, a_eq.reshape(m_eq, n), b_eq, lower, upper)
        a_ub[rng.random(a_ub.shape) < 0.3] = 0.0  # the same LP with some zeros, as dense and as sparse rows
        dense = solve_lp(c, a_ub, b_ub, a_eq.reshape(m_eq, n), b_eq, lower, upper)
        sparse = solve_lp(c, csr_matrix(a_ub), b_ub, csr_matrix(a_eq.reshape(m_eq, n)), b_eq, lower, upper)
        assert sparse == dense or (sparse is not None and dense is not None
                                   and sparse == pytest.approx(dense, rel=1e-9, abs=1e-9))
        if ref.status == 0:
            assert got == pytest.approx(ref.fun, rel=1e-9, abs=1e-9)
        else:
            infeasible += 1
            assert got is None
    assert 0 < infeasible < 40  # both cases were met
    # no time left (``until`` in the past): no answer rather than an unchecked one
    assert solve_lp(np.ones(2), np.ones((1, 2)), np.ones(1), np.zeros((0, 2)), np.zeros(0), np.zeros(2),
                    np.full(2, np.inf), until=time.perf_counter() - 1.0) is None
