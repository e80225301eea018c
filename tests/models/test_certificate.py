"""The gap certificate: hand-computed gaps, clamping, zero values, bad input."""

from __future__ import annotations

import math

import pytest

from instances.errors import EdvrpError
from models.certificate import certify_value


def test_gap_is_heuristic_minus_bound_over_heuristic():
    c = certify_value(110.0, bound=99.0, incumbent=100.0)
    assert c.gap == pytest.approx(11.0 / 110.0)
    assert c.incumbent_gap == pytest.approx(1.0 / 100.0)
    assert c.improved and not c.proven_optimal and c.status == "improved"


def test_bound_equal_to_heuristic_proves_optimality():
    c = certify_value(100.0, bound=100.0 - 1e-5, incumbent=100.0)
    assert c.proven_optimal and c.status == "proven_optimal" and c.gap == pytest.approx(1e-7)
    assert not certify_value(100.0, bound=99.0).proven_optimal
    assert certify_value(100.0, bound=99.0).status == "gap"


def test_tolerance_decides():
    assert certify_value(100.0, bound=99.0, tolerance=0.02).proven_optimal
    assert not certify_value(100.0, bound=99.0, tolerance=0.005).proven_optimal


def test_bound_above_incumbent_is_clamped():
    c = certify_value(100.0, bound=100.0 + 1e-9)
    assert c.bound == 100.0 and c.bound_clamped and c.gap == 0.0 and c.proven_optimal
    # clamped to the incumbent, not to the heuristic
    c = certify_value(100.0, bound=95.0 + 1e-9, incumbent=95.0)
    assert c.bound == 95.0 and c.gap == pytest.approx(0.05) and c.incumbent_gap == 0.0


def test_negative_bound_raised_to_zero_and_zero_values():
    c = certify_value(50.0, bound=-3.0)
    assert c.bound == 0.0 and c.gap == 1.0
    z = certify_value(0.0, bound=0.0)
    assert z.gap == 0.0 and z.proven_optimal and not z.improved


def test_no_bound():
    for b in (None, -math.inf):
        c = certify_value(10.0, bound=b, incumbent=9.0)
        assert c.bound is None and c.gap is None and not c.proven_optimal
        assert c.improved and c.status == "improved"
    assert certify_value(10.0).status == "no_bound"
    assert certify_value(10.0).to_dict()["status"] == "no_bound"


@pytest.mark.parametrize("kw", [{"heuristic": -1.0}, {"heuristic": math.nan}, {"heuristic": math.inf},
                                {"heuristic": 1.0, "incumbent": -2.0}, {"heuristic": 1.0, "bound": math.nan},
                                {"heuristic": 1.0, "tolerance": -1e-3}])
def test_bad_values_raise(kw):
    with pytest.raises(EdvrpError):
        certify_value(**kw)
