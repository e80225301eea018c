"""reports.studies.oracle_tolerance: OGA's gap on the regression oracle stays within the committed tolerance.

Default: the tolerance file's ``default`` configuration (fixed seed) stays within the committed
mean/max gap per objective, and a clearly worse OGA fails it. Slow: the paper configuration.
"""

from __future__ import annotations

import pytest

from instances.objectives import OBJECTIVES
from instances.oracle.suite import load_tolerance, read_manifest
from reports.studies.oracle_tolerance import CONFIGS, oga_gaps, summarise

ROWS = read_manifest()


def _within_tolerance(config):
    tol = load_tolerance()["configs"][config]
    assert (tol["population"], tol["generations"], tol["seeds"]) == tuple(CONFIGS[config][k] for k in (
        "population", "generations", "seeds"))
    got = summarise(oga_gaps(config))
    assert set(got) == set(OBJECTIVES)
    for obj, s in got.items():
        lim = tol["objectives"][obj]
        assert s["runs"] == lim["runs"], obj  # same suite as when the tolerance was measured
        assert s["mean"] <= lim["mean_tolerance"], (config, obj, s["mean"], lim["mean_tolerance"])
        assert s["max"] <= lim["max_tolerance"], (config, obj, s["max"], lim["max_tolerance"])


def test_oga_gap_within_tolerance_default_config():
    _within_tolerance("default")


@pytest.mark.slow
def test_oga_gap_within_tolerance_paper_config():
    _within_tolerance("paper")


def test_tolerance_catches_a_worse_oga():
    # OGA without generations (best random plan of its first population) must fail the tolerance
    tol = load_tolerance()["configs"]["default"]["objectives"]
    cfg = {"population": 100, "generations": 0, "seeds": [0]}
    rows = [r for r in ROWS if r["lines"] >= 10][:6] or ROWS[:6]
    worse = summarise(oga_gaps(cfg, rows))
    assert any(s["mean"] > tol[obj]["mean_tolerance"] for obj, s in worse.items())


def test_summarise():
    gaps = [{"objective": "time", "gap": 0.0}, {"objective": "time", "gap": 0.1}, {"objective": "fuel", "gap": 0.0}]
    s = summarise(gaps)
    assert set(s) == {"time", "fuel"}
    assert s["time"] == pytest.approx({"runs": 2, "mean": 0.05, "max": 0.1, "optimal_share": 0.5})
    assert s["fuel"]["optimal_share"] == 1.0


def test_the_memetic_entry_next_to_ogas():
    """Issue 13's oracle target: the memetic search at 1 s finds the proven optimum on >= 95 % of the pairs
    (the committed measurement; rebuilt by ``--configs memetic-1s``, timed, so not re-run here)."""
    entry = load_tolerance()["configs"]["memetic-1s"]
    assert {k: entry[k] for k in ("method", "time_limit", "seeds")} == CONFIGS["memetic-1s"]
    runs = sum(e["runs"] for e in entry["objectives"].values())
    hits = sum(e["runs"] * e["optimal_share"] for e in entry["objectives"].values())
    assert runs == len(ROWS) and hits >= 0.95 * runs
