"""JSON files written piece by piece: the bytes of ``json.dumps(data, indent=1)``, fast and stoppable.

``json.dumps(data, indent=1)`` of a 2000-line instance is one call of the pure-Python encoder (the C
encoder has no indentation) over 16 million numbers: tens of seconds, and the text is then written in
one more call. :func:`write_json` writes the same bytes from :func:`iter_json`'s pieces:

* a dict or a list is opened, its members written one by one, and closed, as ``indent=1`` lays them out;
* a list of numbers nested to one depth (``[[0.5, 1], [2, 3]]``, a distance row) of at most
  :data:`PIECE_ITEMS` numbers is encoded by the C encoder (``json.dumps`` without indentation), and its
  separators are then rewritten into ``indent=1``'s lines and indentation (plain ``str.replace`` calls:
  numbers hold no brackets, commas or spaces); a larger one is split into its members;
* a numpy array is written as its ``tolist()``, a piece of at most :data:`PIECE_ITEMS` numbers at a time;
* anything else (strings, ragged or mixed lists, dicts with keys that are not strings) goes to
  ``json.dumps(x, indent=1)`` with its lines indented to where it sits.

No piece takes long, so a timer (:func:`instances.stopping.hard_stop`, the CLI's time limit) stops the
writing between two pieces; the file itself is written by
:func:`instances.formats.outputs.atomic_write`, so a stopped or failed write leaves no file and no
temporary behind. Values JSON does not know raise ``TypeError`` as ``json.dumps`` does (non-finite
floats are written as ``NaN`` / ``Infinity``, as ``json.dumps`` writes them).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

#: the most numbers the C encoder writes in one call (a few milliseconds)
PIECE_ITEMS = 20_000

_LEAF = (int, float)  # bool is an int


def _sp(n: int) -> str:
    return " " * n


def _size_estimate(x: Any) -> int:
    """Numbers in ``x`` if it is as deep and as wide everywhere as along its first members (O(depth))."""
    n = 1
    while isinstance(x, (list, tuple)) and x:
        n *= len(x)
        x = x[0]
    return n


def _uniform_depth(x: list | tuple) -> int | None:
    """The depth of the numbers in ``x`` when all of them (ints, floats, bools; no None, no string) sit at
    one depth under non-empty lists; else None."""
    level: list[Any] = [x]
    depth = 0
    while True:
        if all(isinstance(v, (list, tuple)) for v in level):
            if not all(level):
                return None  # an empty list among them
            depth += 1
            level = [w for v in level for w in v]
            continue
        if all(isinstance(v, _LEAF) and not isinstance(v, (list, tuple)) for v in level):
            return depth
        return None


def _indented_numbers(compact: str, depth: int, b: int) -> str:
    """``json.dumps(x, indent=1)`` at indentation ``b`` from ``compact`` = ``json.dumps(x)`` of a list of
    numbers nested ``depth`` deep (see :func:`_uniform_depth`)."""
    assert compact[:depth] == "[" * depth and compact[-depth:] == "]" * depth
    body = compact[depth:len(compact) - depth]
    # the separator between two members at depth j: the previous member's closings, ",", the next one's openings
    for j in range(1, depth + 1):
        k = depth - j
        token = "]" * k + ", " + "[" * k
        closings = "".join("\n" + _sp(b + m) + "]" for m in range(depth - 1, j - 1, -1))
        openings = ("" if k == 0 else "[" + "".join("\n" + _sp(b + m) + "[" for m in range(j + 1, depth))
                    + "\n" + _sp(b + depth))
        body = body.replace(token, closings + ",\n" + _sp(b + j) + openings)
    head = "[" + "".join("\n" + _sp(b + m) + "[" for m in range(1, depth)) + "\n" + _sp(b + depth)
    tail = "".join("\n" + _sp(b + m) + "]" for m in range(depth - 1, -1, -1))
    return head + body + tail


def _fallback(x: Any, b: int) -> str:
    text = json.dumps(x, indent=1)
    return text if b == 0 else text.replace("\n", "\n" + _sp(b))  # a JSON string holds no raw newline


def iter_json(data: Any, b: int = 0) -> Iterator[str]:
    """The text of ``json.dumps(data, indent=1)`` (as if it started at indentation ``b``), in pieces."""
    if isinstance(data, np.ndarray):
        if data.ndim == 0 or data.size == 0 or data.dtype.kind not in "biuf":
            yield from iter_json(data.tolist(), b)
            return
        if data.size <= PIECE_ITEMS:  # numbers at one depth: no need to look
            yield _indented_numbers(json.dumps(data.tolist()), data.ndim, b)
            return
        yield "[\n"
        for i in range(data.shape[0]):
            if i:
                yield ",\n"
            yield _sp(b + 1)
            yield from iter_json(data[i], b + 1)
        yield "\n" + _sp(b) + "]"
        return
    if isinstance(data, dict):
        if not data or not all(isinstance(k, str) for k in data):
            yield _fallback(data, b)
            return
        yield "{\n"
        for i, (k, v) in enumerate(data.items()):
            yield (",\n" if i else "") + _sp(b + 1) + json.dumps(k) + ": "
            yield from iter_json(v, b + 1)
        yield "\n" + _sp(b) + "}"
        return
    if isinstance(data, (list, tuple)) and data:
        if _size_estimate(data) > PIECE_ITEMS or any(isinstance(v, (dict, np.ndarray)) for v in data):
            yield "[\n"
            for i, v in enumerate(data):
                if i:
                    yield ",\n"
                yield _sp(b + 1)
                yield from iter_json(v, b + 1)
            yield "\n" + _sp(b) + "]"
            return
        depth = _uniform_depth(data)
        if depth is not None:
            yield _indented_numbers(json.dumps(data), depth, b)
            return
    yield _fallback(data, b)


def write_json(path: str | os.PathLike, data: Any) -> None:
    """Write ``json.dumps(data, indent=1) + "\\n"`` atomically, piece by piece (module docstring); ``-`` is
    standard output (:func:`instances.formats.outputs.atomic_write`)."""
    from instances.formats.outputs import atomic_write

    def write(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8") as f:
            for piece in iter_json(data):
                f.write(piece)
            f.write("\n")

    atomic_write(path, write)


__all__ = ["write_json", "iter_json", "PIECE_ITEMS"]
