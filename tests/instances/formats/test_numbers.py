"""The one number check (instances.formats.numbers): what passes, what is refused and how it is named."""

from __future__ import annotations

import math

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.formats.numbers import INT_MAX, MAX_DEPTH, loads, number, number_array, show, text_number


@pytest.mark.parametrize("v,want", [(2, 2.0), (2.5, 2.5), (np.float32(0.5), 0.5), (np.int64(3), 3.0), (0, 0.0)])
def test_numbers_pass_as_floats(v, want):
    got = number(v, "f")
    assert got == want and type(got) is float


@pytest.mark.parametrize("v,message", [
    (True, "f = true is not a number"), (np.bool_(False), "f = false is not a number"),
    ("2.5", "f = '2.5' is not a number"), (None, "f = null is not a number"), ([1], "f = [1] is not a number"),
    (float("nan"), "f = NaN is not a number"), (float("inf"), "f = Infinity is not finite"),
    (10**400, "f = an integer of about 401 digits is too large"), (-(10**400), "too large"),
    ("x" * 10**6, "f = 'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx'... is not a number"),
])
def test_non_numbers_are_refused_in_one_short_line(v, message):
    with pytest.raises(EdvrpError) as exc:
        number(v, "f")
    assert message in str(exc.value) and "\n" not in str(exc.value) and len(str(exc.value)) < 200


def test_ranges():
    assert number(0.01, "v", lo=0.01, hi=100) == 0.01 and number(100, "v", lo=0.01, hi=100) == 100.0
    for bad in (0.0099, 100.01, 1e308):
        with pytest.raises(EdvrpError, match=r"v = .* must be a number in \[0\.01, 100\] m/s"):
            number(bad, "v", lo=0.01, hi=100, unit="m/s")
    with pytest.raises(EdvrpError, match="must be positive: a number in"):
        number(-1, "v", lo=0.01, hi=100)
    with pytest.raises(EdvrpError, match="w = 0 must be positive"):
        number(0, "w", lo=0, lo_open=True)
    with pytest.raises(EdvrpError, match="h = -1 must be >= 0"):
        number(-1, "h", lo=0)
    with pytest.raises(EdvrpError, match="x = 2e\\+07 must be a number of magnitude <= 1e\\+07 m"):
        number(2e7, "x", lo=-1e7, hi=1e7, unit="m")


def test_integers():
    assert number(3, "n", integer=True) == 3 and type(number(3.0, "n", integer=True)) is int
    with pytest.raises(EdvrpError, match="n = 0.5 is not an integer"):
        number(0.5, "n", integer=True)
    with pytest.raises(EdvrpError, match="magnitude <= 1e\\+09"):
        number(INT_MAX + 1, "n", integer=True)
    with pytest.raises(EdvrpError, match="n = 1e\\+308 must be an integer"):
        number(1e308, "n", integer=True)


def test_number_array():
    a = number_array([[[[0, 1.5], [2, 3]]]], "d", 4)
    assert a.shape == (1, 1, 2, 2) and a.dtype == float and a[0, 0, 0, 1] == 1.5
    assert number_array([1, None], "d", 1, null=math.inf).tolist() == [1.0, math.inf]
    for v, message in [
        ([[1, True]], "d[0][1] = true is not a number"), ([[1, "2.5"]], "d[0][1] = '2.5' is not a number"),
        ([[1, 2], [3, None]], "d[1][1] = null is not a number"), ([[1, 10**400]], "d[0][1] = an integer of about"),
        ([[1, 2], [3]], "d: must be nested"), ([1, 2], "d: must be nested"), ([[1, [2]]], "d[0][1] = [2] is not"),
        ([[float("nan")]], "d[0][0] = NaN"), ([[1, 2], [3, -math.inf]], "d[1][1] = -Infinity is not finite"),
        (5, "d: must be nested"),
    ]:
        with pytest.raises(EdvrpError) as exc:
            number_array(v, "d", 2)
        assert message in str(exc.value), (v, str(exc.value))
    with pytest.raises(EdvrpError, match=r"f\[2\] = 0.5 is not an integer"):
        number_array([-1, 0, 0.5], "f", 1, integer=True)


def test_loads_refuses_depth_and_keeps_huge_integers_short():
    assert loads("[" * MAX_DEPTH + "]" * MAX_DEPTH, "x") is not None
    with pytest.raises(EdvrpError, match=r"x: \[0\]\[0\].*nested deeper than 64 levels"):
        loads("[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1), "x")
    with pytest.raises(EdvrpError, match=r"x: a\.b\[0\]\[0\].*nested deeper"):
        loads('{"a": {"b": ' + "[" * 70 + "]" * 70 + "}, \"c\": 1}", "x")
    with pytest.raises(EdvrpError, match="x: malformed JSON \\(nested deeper than 64 levels\\)"):
        loads("[" * 100_000 + "]" * 100_000, "x")
    with pytest.raises(EdvrpError, match="x: malformed JSON"):
        loads("{", "x")
    big = loads("[" + "9" * 5000 + ", 12345678901234567890]", "x")
    assert show(big[0]) == "an integer of 5000 digits" and math.isinf(big[0])
    assert big[1] == 12345678901234567890 and type(big[1]) is int  # exact up to 40 digits
    with pytest.raises(EdvrpError, match="n = an integer of 5000 digits is too large"):
        number(big[0], "n")


@pytest.mark.parametrize("text,want", [("12", 12.0), (" 4.5 ", 4.5), ("-3", -3.0), ("1e3", 1000.0), (".5", 0.5)])
def test_text_numbers(text, want):
    assert text_number(text, "c") == want


@pytest.mark.parametrize("text,message", [
    ("1_0", "c '1_0' is not a number"), ("nan", "c 'nan' is not a number"), ("inf", "is not a number"),
    ("0x10", "is not a number"), ("1e400", "c = Infinity is not finite"), ("9" * 5000, "an integer of 5000 digits"),
])
def test_bad_text_numbers(text, message):
    with pytest.raises(EdvrpError) as exc:
        text_number(text, "c")
    assert message in str(exc.value) and len(str(exc.value)) < 200


def test_show_is_short():
    assert show([1, 2.5, "a"]) == "[1, 2.5, 'a']" and show(list(range(100))) == "a list of 100 items"
    assert show({"a": 1}) == "an object with 1 keys" and show(-math.inf) == "-Infinity"
    assert show(10**5000) .startswith("an integer of about 500")
