"""instances.formats.npz: the compact matrix file (numpy .npz): exact round trips of every kind of matrix
instance (plain, yards and ready times, capacities, distance profiles, farm-derived), and every bad member,
dtype, shape or entry one line naming the file and the field, checked before the data is read."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.formats.io import instance_to_matrix_dict, load_instance
from instances.formats.npz import HEADER, is_npz, load_npz, npz_members, read_npz, save_npz
from instances.generate.random_matrix import (
    random_matrix_instance,
    tiny_capacity_instance,
    tiny_profile_instance,
)


def _same(a, b) -> None:
    """Two instances are the same: every field of their matrix dicts, arrays bit for bit."""
    da, db = instance_to_matrix_dict(a), instance_to_matrix_dict(b)
    assert json.dumps(da, sort_keys=True) == json.dumps(db, sort_keys=True)
    assert a.distance.tobytes() == b.distance.tobytes() and a.line_length.tobytes() == b.line_length.tobytes()


def _cases():
    yield random_matrix_instance(np.random.default_rng(4), 7, 3, name="r7")
    yield random_matrix_instance(np.random.default_rng(5), 9, 2, break_triangle=True, name="bt")
    yield random_matrix_instance(np.random.default_rng(6), 6, 3, yards=2, ready=500.0, name="yards")
    for seed in range(6):
        yield tiny_capacity_instance(seed)
    for seed in range(0, 24, 3):
        yield tiny_profile_instance(seed, capacity=bool(seed % 2))


@pytest.mark.parametrize("k", range(17))
def test_round_trip_is_exact_for_every_kind_of_instance(tmp_path, k):
    inst = list(_cases())[k]
    path = tmp_path / "m.npz"
    save_npz(inst, path)
    back = load_npz(path)
    _same(inst, back)
    assert back.has_profiles == inst.has_profiles and back.capacitated == inst.capacitated
    if inst.has_profiles:
        assert back.profile_distance.tobytes() == inst.profile_distance.tobytes()
        assert back.profiles.tolist() == inst.profiles.tolist()
    save_npz(back, tmp_path / "again.npz")
    with np.load(path) as a, np.load(tmp_path / "again.npz") as b:  # numpy reads it as it is, pickle off
        assert sorted(a.files) == sorted(b.files) and all(np.array_equal(a[f], b[f]) for f in a.files)


def test_members_are_the_arrays_and_a_json_header(tmp_path):
    inst = tiny_capacity_instance(1)
    members = npz_members(inst)
    head = json.loads(members[HEADER].tobytes())
    assert head["format"] == "edvrp-matrix/2" and head["name"] == inst.name
    assert "distance" not in head and "line_length" not in head and head["machines"][0]["capacity"] > 0
    assert members["distance"].dtype == np.float64 and members["distance"].shape == inst.distance.shape
    assert members["line_field"].dtype == np.int64 and members["line_demand"].dtype == np.float64
    assert np.array_equal(members["line_demand"], inst.line_demand)


def test_a_farm_round_trips_as_its_matrix(tmp_path):
    from instances.generate.generator import generate_instance

    farm = generate_instance(fields=2, machines=3, seed=1)
    save_npz(farm, tmp_path / "f.npz")
    back = load_npz(tmp_path / "f.npz")
    assert back.farm is None and back.distance.tobytes() == farm.distance.tobytes()
    assert back.line_field.tolist() == farm.line_field.tolist() and back.machines == farm.machines


def test_is_npz_by_suffix_or_magic(tmp_path):
    inst = random_matrix_instance(np.random.default_rng(1), 3, 1)
    save_npz(inst, tmp_path / "a.npz")
    (tmp_path / "b.bin").write_bytes((tmp_path / "a.npz").read_bytes())
    (tmp_path / "c.json").write_text("{}")
    assert is_npz(tmp_path / "a.npz") and is_npz(tmp_path / "b.bin") and is_npz("missing.NPZ")
    assert not is_npz(tmp_path / "c.json") and not is_npz(tmp_path / "missing.json") and not is_npz(tmp_path)
    assert load_npz(tmp_path / "b.bin").distance.tobytes() == inst.distance.tobytes()


# -- bad files ---------------------------------------------------------------------------------------------
def _write(path, members: dict[str, np.ndarray], compressed: bool = False) -> None:
    buf = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buf, **members)
    path.write_bytes(buf.getvalue())


def _header(members, **change):
    head = json.loads(members[HEADER].tobytes())
    head.update(change)
    for k in [k for k, v in change.items() if v is None]:
        del head[k]
    return np.frombuffer(json.dumps(head).encode(), dtype=np.uint8)


@pytest.fixture
def good():
    return npz_members(random_matrix_instance(np.random.default_rng(2), 4, 2, name="g"))


def _fails(tmp_path, members, pattern, compressed=False):
    path = tmp_path / "bad.npz"
    _write(path, members, compressed)
    with pytest.raises(EdvrpError, match=pattern) as exc:
        load_npz(path)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(str(path))
    return msg


def test_compressed_files_read_the_same(tmp_path, good):
    _write(tmp_path / "z.npz", good, compressed=True)
    _write(tmp_path / "u.npz", good)
    _same(load_npz(tmp_path / "z.npz"), load_npz(tmp_path / "u.npz"))


@pytest.mark.parametrize("edit, pattern", [
    (lambda m: m.update(distance=m["distance"].astype(object)), r"distance: dtype '\|O' is not a number type"),
    (lambda m: m.update(distance=m["distance"].astype(complex)), r"distance: dtype '<c16' is not a number type"),
    (lambda m: m.update(distance=m["distance"] > 1), r"distance: dtype '\|b1' is not a number type"),
    (lambda m: m.update(distance=m["distance"][:, :, :, 0]), r"distance: shape \(5, 5, 2\) is not \(L\+1\+Y\)"),
    (lambda m: m.update(distance=m["distance"][:4]), r"distance: shape \(4, 5, 2, 2\) is not"),
    (lambda m: m.update(distance=m["distance"][:4, :4]),
     r"distance: shape \(4, 4, 2, 2\) should be|distance|line_length"),
    (lambda m: m.update(line_length=m["line_length"][None]), r"line_length: shape \(1, 5\) is not \[0, l_1"),
    (lambda m: m.update(header=m[HEADER].astype(np.int16)), r"header: must be a 1-D uint8 array"),
    (lambda m: m.update(header=np.frombuffer(b"[1, 2]", dtype=np.uint8)), r"header: expected a JSON object"),
    (lambda m: m.update(header=np.frombuffer(b"{\"format\": ", dtype=np.uint8)), r"header"),
    (lambda m: m.update(header=np.frombuffer(b"\xff\xfe", dtype=np.uint8)), r"header: not UTF-8 text"),
    (lambda m: m.pop(HEADER), r"missing member 'header'"),
    (lambda m: m.pop("distance"), r"missing field 'distance'"),
    (lambda m: m.update(header=_header(m, format="edvrp-matrix/9")), r"format 'edvrp-matrix/9' is not"),
    (lambda m: m.update(header=_header(m, machines=[])), r"'machines' must be a non-empty list"),
    (lambda m: m.update(header=_header(m, distance=[[1]])), r"distance: both in the header and an array"),
    (lambda m: m.update(extra_field=np.array(["a"])), r"extra_field: dtype '<U1' is not a number type"),
])
def test_bad_members_are_one_line_naming_the_field(tmp_path, good, edit, pattern):
    edit(good)
    _fails(tmp_path, good, pattern)


@pytest.mark.parametrize("key, index, value, pattern", [
    ("distance", (1, 2, 0, 1), np.nan, r"distance\[1\]\[2\]\[0\]\[1\] = NaN is not a number"),
    ("distance", (1, 2, 0, 1), -np.inf, r"distance\[1\]\[2\]\[0\]\[1\] = -Infinity is not finite"),
    ("distance", (1, 2, 0, 1), -3.0, r"distance\[1\]\[2\]\[0\]\[1\]"),
    ("distance", (2, 0, 1, 0), np.inf, r"distance\[2\]\[0\]\[1\]\[0\]: no passable path"),
    ("line_length", (2,), np.inf, r"line_length\[2\] = Infinity is not finite"),
    ("line_field", (3,), 1.5, r"line_field\[3\] = 1.5 is not an integer"),
    ("line_field", (3,), 2e9, r"line_field\[3\]"),
])
def test_bad_entries_name_the_entry(tmp_path, good, key, index, value, pattern):
    arr = good[key].astype(np.float64)
    if key == "distance" and index == (2, 0, 1, 0):  # both ways, as JSON's null: the instance says no path
        arr[2, 0, 1, :] = np.inf
    else:
        arr[index] = value
    good[key] = arr
    _fails(tmp_path, good, pattern)


def test_other_dtypes_and_orders_read_as_float64(tmp_path, good):
    want = load_npz_members(tmp_path, good)
    good["distance"] = np.asfortranarray(good["distance"])
    good["line_length"] = good["line_length"].astype(">f8")
    good["line_field"] = good["line_field"].astype(np.int16)
    got = load_npz_members(tmp_path, good)
    _same(want, got)


def load_npz_members(tmp_path, members):
    _write(tmp_path / "x.npz", members)
    return load_npz(tmp_path / "x.npz")


def test_sizes_are_checked_before_the_data_is_read(tmp_path, good, monkeypatch):
    """A declared shape beyond the limits is refused from the .npy header alone (the data is never there)."""
    from instances.formats import npz, numbers

    def with_header(name: str, shape: tuple[int, ...], dtype="<f8") -> bytes:
        buf = io.BytesIO()
        np.lib.format.write_array_header_1_0(buf, {"descr": dtype, "fortran_order": False, "shape": shape})
        return buf.getvalue()

    def archive(path, extra: dict[str, bytes]):
        with zipfile.ZipFile(path, "w") as z:
            for k, v in good.items():
                if k not in extra:
                    with z.open(f"{k}.npy", "w") as f:
                        np.lib.format.write_array(f, v)
            for k, v in extra.items():
                z.writestr(f"{k}.npy", v)

    n = numbers.MAX_MATRIX_NODES + 1
    archive(tmp_path / "big.npz", {"distance": with_header("distance", (n, n, 2, 2))})
    with pytest.raises(EdvrpError, match=rf"big.npz: distance: {n} nodes \(depot, lines and yards\), more than"):
        load_npz(tmp_path / "big.npz")
    archive(tmp_path / "prof.npz", {"profile_distance": with_header("p", (99, 5, 5, 2, 2))})
    with pytest.raises(EdvrpError, match=r"profile_distance: 99 profiles, more than 16"):
        load_npz(tmp_path / "prof.npz")
    archive(tmp_path / "trunc.npz", {"distance": with_header("distance", (5, 5, 2, 2)) + b"\0" * 64})
    with pytest.raises(EdvrpError, match=r"trunc.npz: distance: the file ends inside the array \(64 of 800"):
        load_npz(tmp_path / "trunc.npz")
    archive(tmp_path / "long.npz", {"line_length": with_header("l", (5,)) + b"\0" * 48})
    with pytest.raises(EdvrpError, match=r"line_length: more data than its shape \(5,\) holds"):
        load_npz(tmp_path / "long.npz")
    archive(tmp_path / "obj.npz", {"distance": with_header("distance", (5, 5, 2, 2), "|O")})
    with pytest.raises(EdvrpError, match=r"distance: dtype '\|O' is not a number type"):
        load_npz(tmp_path / "obj.npz")
    # the arrays' declared bytes count against the instance cap (a compressed file cannot unpack past it)
    _write(tmp_path / "z.npz", {**good, "padding": np.zeros(10**6)}, compressed=True)  # 8 MB in 8 kB
    size = (tmp_path / "z.npz").stat().st_size
    assert size < 100_000
    monkeypatch.setenv("EDVRP_MAX_INPUT_MB", str(2 * size / 1e6))
    with pytest.raises(EdvrpError, match=r"z.npz: padding: the arrays hold 8 MB, more than the .* MB limit for "
                                         r"instance files"):
        load_npz(tmp_path / "z.npz")
    monkeypatch.delenv("EDVRP_MAX_INPUT_MB")
    d = npz.read_npz(tmp_path / "z.npz")  # an array of a field the reader does not know is passed on
    assert d["format"] == "edvrp-matrix/1" and d["padding"].array.shape == (10**6,)
    assert load_npz(tmp_path / "z.npz").n_lines == 4


def test_not_an_archive_and_stray_members(tmp_path, good):
    (tmp_path / "t.npz").write_text("{\"format\": \"edvrp-matrix/1\"}")
    with pytest.raises(EdvrpError, match=r"t.npz: not an npz file \(a zip archive of .npy arrays\)"):
        load_npz(tmp_path / "t.npz")
    path = tmp_path / "s.npz"
    _write(path, good)
    with zipfile.ZipFile(path, "a") as z:
        z.writestr("notes.txt", "hello")
    with pytest.raises(EdvrpError, match=r"s.npz: member 'notes.txt' is not a numpy array of a field"):
        load_npz(path)
    raw = bytearray((tmp_path / "t.npz").read_bytes())
    _write(path, good)
    data = bytearray(path.read_bytes())
    k = data.find(b"distance.npy")
    data[k + 200] ^= 0xFF  # a flipped byte inside the distance data: the CRC-32 fails
    path.write_bytes(bytes(data))
    with pytest.raises(EdvrpError, match=r"s.npz: distance: cannot read the array \(Bad CRC-32"):
        load_npz(path)
    del raw


def test_special_files_are_refused_at_once(tmp_path):
    import os

    os.mkfifo(tmp_path / "fifo.npz")
    with pytest.raises(EdvrpError, match=r"fifo.npz: cannot read file \(a FIFO \(named pipe\), not a regular"):
        read_npz(tmp_path / "fifo.npz")
    with pytest.raises(EdvrpError, match=r"d.npz: cannot read file \(a directory"):
        read_npz(tmp_path / "d.npz" if (tmp_path / "d.npz").mkdir() is None else None)
    with pytest.raises(EdvrpError, match=r"no.npz: cannot read file \(No such file"):
        read_npz(tmp_path / "no.npz")


def test_writing_is_atomic_and_never_over_a_device(tmp_path):
    inst = random_matrix_instance(np.random.default_rng(3), 3, 1)
    with pytest.raises(EdvrpError, match=r"character device"):
        save_npz(inst, "/dev/null")
    save_npz(inst, tmp_path / "m.npz")
    assert [p.name for p in tmp_path.iterdir()] == ["m.npz"]  # no temporary left


# -- wired in: load_instance, save_matrix, edvrp export / evaluate / solve ---------------------------------
def test_load_instance_and_save_matrix_dispatch_on_the_suffix_and_magic(tmp_path):
    from instances.formats.io import load_instance, read_json, save_matrix

    inst = tiny_capacity_instance(2)
    save_matrix(inst, tmp_path / "m.NPZ")
    assert (tmp_path / "m.NPZ").read_bytes()[:4] == b"PK\x03\x04"
    _same(load_instance(tmp_path / "m.NPZ"), inst)
    (tmp_path / "renamed.json").write_bytes((tmp_path / "m.NPZ").read_bytes())  # by its magic bytes
    _same(load_instance(tmp_path / "renamed.json"), inst)
    save_matrix(inst, tmp_path / "m.json")
    assert read_json(tmp_path / "m.json")["format"] == "edvrp-matrix/2"


def test_cli_export_npz_then_evaluate_and_solve_it(cli, tmp_path):
    from instances.formats.io import save_instance
    from instances.generate.generator import generate_instance

    farm = generate_instance(fields=2, machines=2, seed=3)
    save_instance(farm, tmp_path / "farm.json")
    code, out, err = cli("export", tmp_path / "farm.json", "-o", tmp_path / "m.npz")
    assert code == 0, err
    assert out.strip() == f"wrote {tmp_path / 'm.npz'} (edvrp-matrix/1, {farm.n_lines} lines)"
    back = load_npz(tmp_path / "m.npz")
    assert back.distance.tobytes() == farm.distance.tobytes() and back.machines == farm.machines
    code, out, err = cli("export", tmp_path / "m.npz", "-o", tmp_path / "m.json")  # and back to JSON
    assert code == 0, err
    code, _, err = cli("solve", tmp_path / "m.npz", "--method", "oga", "--objective", "time", "-o", tmp_path / "p.json")
    assert code == 0, err
    a = cli("evaluate", tmp_path / "m.npz", tmp_path / "p.json", "--json")
    b = cli("evaluate", tmp_path / "m.json", tmp_path / "p.json", "--json")
    assert a[0] == b[0] == 0 and json.loads(a[1]) == json.loads(b[1])


def test_cli_a_bad_npz_is_exit_2_one_line(cli_fails, tmp_path, good):
    good["distance"] = good["distance"].astype(object)
    _write(tmp_path / "bad.npz", good)
    plan = tmp_path / "p.json"
    plan.write_text('{"format": "edvrp-solution/1", "routes": [[[1, 0]]]}')
    cli_fails(["evaluate", tmp_path / "bad.npz", plan], "bad.npz: distance: dtype '|O' is not a number type")
    out = tmp_path / "o.npz"
    cli_fails(["export", tmp_path / "bad.npz", "-o", out], "bad.npz: distance: dtype", written=out)


def test_save_instance_writes_a_farm_to_an_npz_name_as_a_compact_matrix(tmp_path):
    """``edvrp generate -o X.npz`` once wrote JSON under that name; a .npz name is the compact matrix file."""
    from instances.formats.io import save_instance
    from instances.generate.generator import generate_instance

    farm = generate_instance(lines=5, machines=2, seed=1)
    path = tmp_path / "farm.npz"
    save_instance(farm, path)
    back = load_instance(path)
    assert path.read_bytes()[:2] == b"PK" and back.farm is None
    np.testing.assert_array_equal(back.distance, farm.distance)
