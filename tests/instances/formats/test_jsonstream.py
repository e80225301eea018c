"""instances.formats.jsonstream: the bytes of ``json.dumps(data, indent=1)``, written piece by piece."""

from __future__ import annotations

import json
import signal
import time

import numpy as np
import pytest

from instances.formats import jsonstream
from instances.formats.io import instance_to_matrix_dict, load_instance
from instances.formats.jsonstream import iter_json, write_json
from instances.stopping import Deadline, DeadlineReached, hard_stop

CASES = [
    1, 1.5, -0.0, "a\nb \"q\" é", None, True, [], {}, [[]], [1, [2]], [[1, 2], [3]], [[1, 2], []], [[1, None]],
    ["a", "b"], ["a, [b]"], [[1.5, True], [False, 2]], (1, (2, 3)), [float("inf"), float("nan")],
    {"a": [1, 2.5, True], "b": {"c": [], "d": {}}}, {1: 2, "x": [1]}, [{"x": [1]}, [1, 2]],
    [[[0.5, 1], [2, 3]], [[4, 5], [6, 7]]], [[1e-300, 1e16], [123456789012345678.0, 2.5e-7]],
]


@pytest.mark.parametrize("data", CASES, ids=range(len(CASES)))
def test_the_text_is_json_dumps_indent_1(data):
    assert "".join(iter_json(data)) == json.dumps(data, indent=1)


def test_numpy_arrays_are_written_as_their_lists(monkeypatch):
    monkeypatch.setattr(jsonstream, "PIECE_ITEMS", 7)  # every size: one piece, split rows, split deeper
    rng = np.random.default_rng(0)
    for _ in range(100):
        shape = tuple(int(s) for s in rng.integers(1, 5, size=rng.integers(1, 5)))
        a = rng.random(shape) * 1000 if rng.random() < 0.5 else rng.integers(-50, 100, shape)
        data = {"a": a, "b": a.tolist(), "c": [a.tolist(), {"x": a[:1]}], "empty": np.zeros((2, 0)),
                "flags": a > 0.5, "one": np.float64(2.5), "zero_d": np.array(3)}
        want = json.dumps({"a": a.tolist(), "b": a.tolist(), "c": [a.tolist(), {"x": a[:1].tolist()}],
                           "empty": [[], []], "flags": (a > 0.5).tolist(), "one": 2.5, "zero_d": 3}, indent=1)
        assert "".join(iter_json(data)) == want


def test_a_large_array_comes_in_pieces_of_at_most_piece_items_numbers(monkeypatch):
    monkeypatch.setattr(jsonstream, "PIECE_ITEMS", 100)
    a = np.arange(30 * 10 * 2 * 2, dtype=float).reshape(30, 10, 2, 2)
    pieces = list(iter_json({"distance": a}))
    assert "".join(pieces) == json.dumps({"distance": a.tolist()}, indent=1)
    assert max(p.count(".0") for p in pieces) == 40  # one row of 10 x 2 x 2 numbers per piece


def test_write_json_writes_what_the_old_writer_wrote(tmp_path, hand):
    d = instance_to_matrix_dict(hand)
    write_json(tmp_path / "a.json", d)
    assert (tmp_path / "a.json").read_text() == json.dumps(d, indent=1) + "\n"
    d_arrays = {**d, "distance": hand.distance, "line_length": hand.line_length}
    write_json(tmp_path / "b.json", d_arrays)
    assert (tmp_path / "b.json").read_bytes() == (tmp_path / "a.json").read_bytes()
    assert load_instance(tmp_path / "b.json").distance.tolist() == hand.distance.tolist()


def test_a_value_json_does_not_know_raises_and_leaves_no_file(tmp_path):
    with pytest.raises(TypeError):
        write_json(tmp_path / "x.json", {"a": [1, 2], "b": object()})
    assert list(tmp_path.iterdir()) == []


def test_a_timer_stops_the_writing_between_pieces_and_leaves_no_file(tmp_path, monkeypatch):
    """The deadline passes while the pieces are written: DeadlineReached, no file, no temporary (the timer
    is made to fire at a known piece, not at a wall-clock time)."""
    monkeypatch.setattr(jsonstream, "PIECE_ITEMS", 10)
    a = np.arange(400.0).reshape(40, 10)
    real = jsonstream._indented_numbers
    calls = []

    def piece(*args):
        calls.append(1)
        if len(calls) == 5:  # the deadline passes here: the timer's signal arrives now
            signal.setitimer(signal.ITIMER_REAL, 1e-6)
            time.sleep(1.0)  # the timer's handler raises from inside the sleep
        return real(*args)

    monkeypatch.setattr(jsonstream, "_indented_numbers", piece)
    with pytest.raises(DeadlineReached), hard_stop(Deadline(3600.0)):
        write_json(tmp_path / "m.json", {"distance": a})
    assert 5 <= len(calls) < 40
    assert list(tmp_path.iterdir()) == []
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
