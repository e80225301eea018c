"""edvrp.argtypes: the CLI's argparse value types (a bad value is a usage error, exit 2)."""

from __future__ import annotations

import argparse

import pytest

from edvrp.argtypes import nonneg_float, positive_int


def test_positive_int():
    assert positive_int("3") == 3 and positive_int("1") == 1
    for bad, msg in (("0", "must be at least 1"), ("-2", "must be at least 1"), ("1.5", "is not an integer"),
                     ("x", "is not an integer")):
        with pytest.raises(argparse.ArgumentTypeError, match=msg):
            positive_int(bad)


def test_nonneg_float():
    assert nonneg_float("0") == 0.0 and nonneg_float("2.5") == 2.5 and nonneg_float("inf") == float("inf")
    for bad, msg in (("-0.1", "must be >= 0"), ("nan", "must be >= 0"), ("ten", "is not a number")):
        with pytest.raises(argparse.ArgumentTypeError, match=msg):
            nonneg_float(bad)
