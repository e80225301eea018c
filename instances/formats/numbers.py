"""The one check of the numbers read from files, and their documented ranges.

Every reader (matrix, farm, plan, GeoJSON, machine parameters, CARPLIB text)
takes its numbers through :func:`number` (one value), :func:`number_array`
(nested lists) or :func:`text_number` (a decimal in a text file). A number
must be a JSON number (not a bool, not a string such as ``"2.5"``, not null),
finite and within the field's range; the error is one line naming the field
and showing the value in short (a 5000-digit integer is shown by its digit
count, never converted in full).

Ranges (documented in the README):

* distances, line lengths, swath width, headland, CARP costs: <= :data:`LENGTH_MAX` m
  (a swath at least :data:`SWATH_MIN` m);
* farm coordinates (local metres, or metres of the farm's CRS minus its offset):
  ``|x|, |y| <=`` :data:`COORD_MAX` m; projected GeoJSON coordinates and CRS
  offsets: ``<=`` :data:`OFFSET_MAX` m; swath angles: ``|a| <= 10`` rad in a
  farm file, ``<= 360`` degrees in GeoJSON;
* speeds in [:data:`SPEED_MIN`, :data:`SPEED_MAX`] m/s, fuel rates in
  [:data:`FUEL_MIN`, :data:`FUEL_MAX`] L/s (the paper's fleet: 2.5-6 m/s and
  0.005-0.01 L/s; CARP unit machines: 1 and 1);
* machine ready times in [0, :data:`READY_MAX`] s;
* at most :data:`MAX_LINES` working lines and :data:`MAX_MACHINES` machines
  made from a few numbers (a farm, a CARPLIB file, ``--machines``); a matrix
  file lists at most :data:`MAX_MACHINES` machines and :data:`MAX_MATRIX_NODES`
  nodes (depot, lines and yards);
* at most :data:`MAX_RING_VERTICES` positions in a ring or road of a farm and
  :data:`MAX_FILE_VERTICES` in a whole farm or GeoJSON file.

With these bounds every sum the evaluator forms (at most 2 L + 1 legs of at
most 1e7 m at >= 0.01 m/s) stays far below the float range.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from itertools import chain
from numbers import Integral, Real
from typing import Any

import numpy as np

from instances.errors import EdvrpError

#: Longest distance, line length, swath width or headland (m).
LENGTH_MAX = 1e7
#: Narrowest swath (m): lines are w apart, so w bounds their number per metre.
SWATH_MIN = 0.1
#: Largest |x| or |y| of a farm coordinate (m).
COORD_MAX = 1e7
#: Largest |swath angle| of a farm file (rad) and of a GeoJSON ``swath_angle_deg`` (degrees).
ANGLE_MAX, ANGLE_DEG_MAX = 10.0, 360.0
#: Largest |offset| of a farm's CRS and |x|, |y| of projected GeoJSON input (m).
OFFSET_MAX = 1e8
#: Machine speeds (m/s).
SPEED_MIN, SPEED_MAX = 0.01, 100.0
#: Machine fuel rates (L/s).
FUEL_MIN, FUEL_MAX = 1e-6, 1.0
#: Most working lines of a farm or a CARPLIB file (d* has (L+1)^2 x 4 entries).
MAX_LINES = 2000
#: Most machines made from a count (``--machines``) or listed in a matrix file.
MAX_MACHINES = 1000
#: Most nodes (depot + lines + yards) of a matrix file's ``distance``: checked before its
#: (N, N, 2, 2) float array (800 MB at the cap) is allocated.
MAX_MATRIX_NODES = 5001
#: Most distance profiles (distinct turn parameters) in one instance: each is a full (N, N, 2, 2) tensor.
MAX_PROFILES = 16
#: Most positions of one ring or road of a farm (GeoJSON or ``edvrp-instance/1``; the boundary graph
#: grows faster than linearly with them), and of all rings and roads of one file.
MAX_RING_VERTICES, MAX_FILE_VERTICES = 2000, 10_000
#: Largest |v| of an integer field (line numbers, field ids, counts).
INT_MAX = 10**9
#: Latest ready time of a machine (s): about 31 years, far beyond any season.
READY_MAX = 1e9
#: Largest line demand and machine capacity (any unit: litres, kg, t).
DEMAND_MAX = 1e9
#: Deepest nesting of a JSON file (our formats need 8).
MAX_DEPTH = 64
#: Integers with more digits than this are read as floats (exactly: out of every range anyway).
_INT_DIGITS = 40


class _BigInt(float):
    """An integer literal of more than ``_INT_DIGITS`` digits: its float value, shown by its size."""

    digits: int

    def __new__(cls, text: str) -> _BigInt:
        self = super().__new__(cls, float(text))  # float() has no digit limit; inf beyond 1e308
        self.digits = len(text.lstrip("-"))
        return self

    def __repr__(self) -> str:
        return f"an integer of {self.digits} digits"


def show(v: Any) -> str:
    """A short spelling of a JSON value for an error message (never the whole of a huge value)."""
    if v is None:
        return "null"
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, _BigInt):
        return repr(v)
    if isinstance(v, Integral):
        n = int(v)
        if abs(n) >= 10**_INT_DIGITS:
            return f"an integer of about {int(n.bit_length() * math.log10(2)) + 1} digits"
        return str(n)
    if isinstance(v, Real):
        f = float(v)
        if math.isnan(f):
            return "NaN"
        if math.isinf(f):
            return "Infinity" if f > 0 else "-Infinity"
        short = f"{f:.6g}"
        return short if float(short) == f else repr(f)  # 2e+07, 0.5, else every digit
    if isinstance(v, str):
        return repr(v) if len(v) <= 40 else repr(v[:37]) + "..."
    if isinstance(v, (list, tuple)):
        if len(v) <= 6 and not any(isinstance(x, (list, tuple, dict)) for x in v):
            text = "[" + ", ".join(show(x) for x in v) + "]"
            if len(text) <= 60:
                return text
        return f"a list of {len(v)} items"
    if isinstance(v, dict):
        return f"an object with {len(v)} keys" if v else "{}"
    return type(v).__name__


def _range_text(lo: float, hi: float, lo_open: bool, unit: str) -> str:
    u = f" {unit}" if unit else ""
    if lo == 0 and lo_open and hi == math.inf:
        return "a positive number"
    if lo == 0 and not lo_open and hi == math.inf:
        return "a number >= 0"
    if hi == math.inf:
        return f"a number {'>' if lo_open else '>='} {lo:g}{u}"
    if lo == -math.inf:
        return f"a number <= {hi:g}{u}"
    if lo == -hi:
        return f"a number of magnitude <= {hi:g}{u}"
    left = "(" if lo_open else "["
    return f"a number in {left}{lo:g}, {hi:g}]{u}"


def number(v: Any, where: str, *, lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False,
           integer: bool = False, unit: str = "") -> float:
    """``v`` as a float after the one check; errors read ``{where} = {value} must be ...``.

    Parameters
    ----------
    v : a value read from a file (or a Python/numpy number).
    where : the field, e.g. ``"m.json: machines[0].work_speed"``.
    lo, hi, lo_open : the range ``lo <= v <= hi`` (``lo < v`` when ``lo_open``).
    integer : the value must be a whole number (``2.0`` is accepted).
    unit : shown after the range in the message.

    Returns
    -------
    float (an int when ``integer``).

    Raises
    ------
    EdvrpError
        For a bool, a string, null, a list, a non-finite or out-of-range number.
    """
    want = "an integer" if integer else "a number"
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, Real):
        raise EdvrpError(f"{where} = {show(v)} is not {want}")
    try:
        f = float(v)
    except OverflowError:  # an int beyond the float range
        f = math.inf if v > 0 else -math.inf
    if math.isnan(f):
        raise EdvrpError(f"{where} = {show(v)} is not {want}")
    rng = _range_text(lo, hi, lo_open, unit)
    bounded = lo > -math.inf or hi < math.inf
    if math.isinf(f):
        why = "is not finite" if isinstance(v, float) and not isinstance(v, _BigInt) else "is too large"
        raise EdvrpError(f"{where} = {show(v)} {why}" + (f": it must be {rng}" if bounded else ""))
    if integer and not f.is_integer():
        raise EdvrpError(f"{where} = {show(v)} is not an integer")
    if integer and abs(f) > INT_MAX:
        raise EdvrpError(f"{where} = {show(v)} must be an integer of magnitude <= {INT_MAX:g}")
    if lo == 0 and (f < 0 or (lo_open and f == 0)):
        raise EdvrpError(f"{where} = {show(v)} must be {'positive' if lo_open else '>= 0'}")
    if lo > 0 and f <= 0:
        raise EdvrpError(f"{where} = {show(v)} must be positive: {rng}")
    if f < lo or (lo_open and f == lo) or f > hi:
        raise EdvrpError(f"{where} = {show(v)} must be {rng}")
    return int(f) if integer else f


def _index(idx: tuple[int, ...]) -> str:
    return "".join(f"[{i}]" for i in idx)


@dataclass(frozen=True)
class ParsedArray:
    """A nested-list field already read into an array (the matrix loader's ``distance``, read row by row).

    :func:`number_array` returns ``array`` (or raises ``error``, the first
    entry's problem, exactly as it would have for the nested lists).
    """

    array: np.ndarray | None
    error: EdvrpError | None = None


def rect_dims(v: Any, ndim: int) -> tuple[list[int], list] | None:
    """(dims, flat entries) of ``ndim`` levels of rectangular nested lists, None for any other shape."""
    level, dims = [v], []
    for _ in range(ndim):  # C-level map/chain: a 300-line matrix has 362 404 entries
        if set(map(type, level)) != {list}:
            return None
        sizes = set(map(len, level))
        if len(sizes) != 1:
            return None
        dims.append(sizes.pop())
        level = list(chain.from_iterable(level))
    return dims, level


def to_array(level: list, dims: list[int], where: str, *, null: float | None = None,
             integer: bool = False) -> np.ndarray:
    """The flat entries ``level`` of :func:`rect_dims` as a float array of shape ``dims``, each checked."""
    kinds = set(map(type, level))
    nulls = null is not None and type(None) in kinds
    arr = None
    if kinds <= ({float, int, type(None)} if null is not None else {float, int}):
        try:
            arr = np.array([null if x is None else x for x in level] if nulls else level, dtype=float)
        except OverflowError:  # an int beyond the float range: named below
            arr = None
    if arr is not None:
        bad = ~np.isfinite(arr)
        if nulls:
            bad &= np.fromiter((x is not None for x in level), dtype=bool, count=len(level))
        if integer:
            bad |= (arr != np.round(arr)) | (np.abs(arr) > INT_MAX)
    if arr is None or bad.any():
        for k, x in enumerate(level):
            if not (x is None and null is not None):
                number(x, f"{where}{_index(np.unravel_index(k, dims))}", integer=integer)
        raise AssertionError("unreachable: an entry failed the check above")  # pragma: no cover
    return arr.reshape(dims)


def number_array(v: Any, where: str, ndim: int, *, null: float | None = None, integer: bool = False,
                 shape: str = "nested lists of numbers") -> np.ndarray:
    """Nested lists of JSON numbers (``ndim`` levels, rectangular) as a float array.

    Each entry must be a number as :func:`number` requires (ranges are the
    caller's, checked vectorised on the array); a JSON ``null`` entry becomes
    the float ``null`` when one is given (``inf``: no passable path), else it
    is refused. Errors name the entry,
    ``{where}[i][j] = true is not a number``; a wrong nesting reads
    ``{where}: must be {shape}``. A :class:`ParsedArray` (read by the loader
    already) gives its array or raises its error.
    """
    bad_shape = f"{where}: must be {shape}"
    if isinstance(v, ParsedArray):
        if v.error is not None:
            raise v.error
        if v.array is None or v.array.ndim != ndim:
            raise EdvrpError(bad_shape)
        return v.array
    got = rect_dims(v, ndim)
    if got is None:
        raise EdvrpError(bad_shape)
    return to_array(got[1], got[0], where, null=null, integer=integer)


def check_upper(arr: np.ndarray, where: str, hi: float, what: str, unit: str = "m") -> None:
    """Refuse the first entry of ``arr`` above ``hi`` (``where[i][j]: 2e+07 m is more than ...``)."""
    over = np.argwhere(arr > hi)
    if over.size:
        idx = tuple(int(i) for i in over[0])
        raise EdvrpError(f"{where}{_index(idx)}: {what} {float(arr[idx]):g} {unit} is more than {hi:g} {unit}")


# -- text numbers (CARPLIB) -------------------------------------------------------------
_DECIMAL = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def text_number(text: str, where: str, **bounds: Any) -> float:
    """A decimal number written in a text file, then :func:`number` (no ``1_0``, ``nan``, ``inf``)."""
    t = text.strip()
    if not _DECIMAL.fullmatch(t):
        raise EdvrpError(f"{where} {show(t)} is not a number")
    v: float = _BigInt(t) if "." not in t and "e" not in t.lower() and len(t.lstrip("+-")) > _INT_DIGITS \
        else float(t)
    return number(v, where, **bounds)


# -- JSON text --------------------------------------------------------------------------
def _parse_int(text: str) -> int | float:
    return int(text) if len(text) <= _INT_DIGITS else _BigInt(text)


def _depth_over(data: Any, limit: int) -> bool:
    """True when ``data`` nests more than ``limit`` containers (itself counted).

    Level by level, without recursion, with C-level ``map``/``chain`` over
    each level (a 300-line matrix has 362 404 numbers).
    """
    level, depth = [data], 1
    while level:
        if depth > limit:
            return True
        if set(map(type, level)) == {list}:
            children = list(chain.from_iterable(level))
        else:
            children = list(chain.from_iterable(v.values() if type(v) is dict else v for v in level))
        kinds = set(map(type, children))
        if list not in kinds and dict not in kinds:
            return False
        level = children if kinds <= {list, dict} else [x for x in children if type(x) is list or type(x) is dict]
        depth += 1
    return False


def _deep_path(data: Any, limit: int) -> str:
    """Where ``data`` (nested too deep) goes too deep: its first 8 keys, e.g. ``note[0][0]...``."""
    path: list[str] = []
    v = data
    while len(path) < 8:
        items = v.items() if type(v) is dict else enumerate(v)
        for key, x in items:
            if (type(x) is list or type(x) is dict) and _depth_over(x, limit - len(path) - 1):
                path.append(f".{key}" if type(v) is dict else f"[{key}]")
                v = x
                break
        else:
            break
    return "".join(path).lstrip(".") + ("..." if len(path) == 8 else "")


def loads(text: str, where: str) -> Any:
    """Parse JSON text; malformed, too deeply nested input raises :class:`EdvrpError` naming ``where``.

    Integers of more than 40 digits are read as (possibly infinite) floats
    that :func:`number` refuses by their size, so no integer is ever
    converted beyond Python's digit limit.
    """
    try:
        data = json.loads(text, parse_int=_parse_int)
    except json.JSONDecodeError as exc:
        raise EdvrpError(f"{where}: malformed JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})") from None
    except RecursionError:
        raise EdvrpError(f"{where}: malformed JSON (nested deeper than {MAX_DEPTH} levels)") from None
    if type(data) is list or type(data) is dict:
        if _depth_over(data, MAX_DEPTH):
            path = _deep_path(data, MAX_DEPTH)
            raise EdvrpError(f"{where}: {path or 'the top level'}: nested deeper than {MAX_DEPTH} levels")
    return data
