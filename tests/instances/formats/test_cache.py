"""The d* cache of farm files (instances.formats.cache): same bits as a rebuild, never a failure."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from instances.formats import cache
from instances.formats.io import load_instance, read_json, save_instance
from instances.generate.generator import generate_instance

ROOT = Path(__file__).resolve().parents[3]
DEFAULT_FARM = ROOT / "instances" / "data" / "default_farm.json"
EXAMPLES = ROOT / "instances" / "data" / "examples"


@pytest.fixture
def cache_dir(tmp_path, monkeypatch) -> Path:
    d = tmp_path / "cache"
    monkeypatch.setenv("EDVRP_CACHE_DIR", str(d))
    return d


def _fresh(path: Path, monkeypatch) -> np.ndarray:
    """d* rebuilt without any cache."""
    with monkeypatch.context() as m:
        m.setenv("EDVRP_CACHE_DIR", "")
        return load_instance(path).distance


def _farm_file(name: str, tmp_path: Path) -> Path:
    """The default farm, or a GIS example (holes, roads, pieces) imported and saved as a farm file."""
    if name == "default":
        return DEFAULT_FARM
    from instances.formats.geojson_in import read_geojson

    path = tmp_path / f"{name}.json"
    save_instance(read_geojson(EXAMPLES / f"{name}.geojson", 12.0), path)
    return path


@pytest.mark.parametrize("name", ["default", "pond_field", "l_field_road", "two_fields"])
def test_a_hit_gives_the_rebuilt_distances_bit_for_bit(cache_dir, monkeypatch, tmp_path, name):
    path = _farm_file(name, tmp_path)
    want = _fresh(path, monkeypatch)
    first = load_instance(path)  # miss: computes and stores
    assert len(list(cache_dir.glob("*.dstar"))) == 1
    second = load_instance(path)  # hit
    for inst in (first, second):
        assert inst.distance.dtype == want.dtype and inst.distance.tobytes() == want.tobytes()
    assert np.array_equal(second.line_length, first.line_length)
    assert second.farm.n_lines == first.farm.n_lines
    # the farm's geometry is rebuilt as always: paths for render and export still work
    assert second.farm.path_xy(0, 0, 1, 1).shape[1] == 2


def test_generated_farms_reload_identically_through_the_cache(cache_dir, tmp_path):
    for seed in range(3):
        inst = generate_instance(fields=2, machines=2, seed=seed)
        path = tmp_path / f"f{seed}.json"
        save_instance(inst, path)
        for _ in range(2):  # miss, then hit
            assert load_instance(path).distance.tobytes() == inst.distance.tobytes()
    assert len(list(cache_dir.glob("*.dstar"))) == 3


def test_a_hit_does_not_import_scipy(cache_dir):
    code = ("import sys; from instances.formats.io import load_instance; load_instance(sys.argv[1]); "
            "print(any(m == 'scipy' or m.startswith('scipy.') for m in sys.modules))")
    env = dict(os.environ, PYTHONPATH=str(ROOT), EDVRP_CACHE_DIR=str(cache_dir))
    runs = [subprocess.run([sys.executable, "-c", code, str(DEFAULT_FARM)], env=env, cwd=ROOT,
                           capture_output=True, text=True, check=True).stdout.strip() for _ in range(2)]
    assert runs == ["True", "False"]  # the miss needs scipy's Dijkstra, the hit does not


def test_another_geometry_is_another_entry(cache_dir, tmp_path):
    d = read_json(DEFAULT_FARM)
    load_instance(DEFAULT_FARM)
    x, y = d["fields"][0]["outline"][0]
    d["fields"][0]["outline"][0] = [float(np.nextafter(x, np.inf)), y]  # one ulp: another farm
    moved = tmp_path / "moved.json"
    moved.write_text(json.dumps(d))
    load_instance(moved)
    assert len(list(cache_dir.glob("*.dstar"))) == 2
    d["machines"][0]["work_speed"] = 2.0  # the fleet does not change d*
    (tmp_path / "fleet.json").write_text(json.dumps(d))
    load_instance(tmp_path / "fleet.json")
    assert len(list(cache_dir.glob("*.dstar"))) == 2


@pytest.mark.parametrize("damage", ["truncated", "flipped byte", "garbage", "empty", "wrong shape"])
def test_a_corrupt_entry_is_rebuilt_and_rewritten(cache_dir, monkeypatch, damage):
    want = _fresh(DEFAULT_FARM, monkeypatch)
    load_instance(DEFAULT_FARM)
    entry, = cache_dir.glob("*.dstar")
    raw = entry.read_bytes()
    if damage == "truncated":
        bad = raw[: len(raw) // 2]
    elif damage == "flipped byte":
        bad = raw[:-100] + bytes([raw[-100] ^ 1]) + raw[-99:]
    elif damage == "garbage":
        bad = os.urandom(len(raw))
    elif damage == "empty":
        bad = b""
    else:  # a well-formed entry of another farm's size under this key
        other = np.zeros((3, 3, 2, 2))
        key = entry.stem
        entry.unlink()
        cache.store(key, other)
        bad = entry.read_bytes()
    entry.write_bytes(bad)
    assert load_instance(DEFAULT_FARM).distance.tobytes() == want.tobytes()
    assert entry.read_bytes() == raw  # rewritten with the right content
    assert not list(cache_dir.glob(".tmp-*"))


def test_an_unwritable_cache_means_no_cache(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("EDVRP_CACHE_DIR", str(blocker / "cache"))
    want = _fresh(DEFAULT_FARM, monkeypatch)
    assert load_instance(DEFAULT_FARM).distance.tobytes() == want.tobytes()
    assert blocker.read_text() == "not a directory"


def test_cache_off(tmp_path, monkeypatch):
    for off in ("", "off"):
        monkeypatch.setenv("EDVRP_CACHE_DIR", off)
        assert cache.cache_dir() is None
        load_instance(DEFAULT_FARM)
    monkeypatch.delenv("EDVRP_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_dir() == tmp_path / "xdg" / "edvrp"


def test_an_entry_that_is_not_a_regular_file_is_a_miss_not_a_hang(tmp_path, monkeypatch):
    import os
    import signal

    from instances.formats import cache

    monkeypatch.setenv("EDVRP_CACHE_DIR", str(tmp_path))
    os.mkfifo(tmp_path / "k1.dstar")
    (tmp_path / "k2.dstar").symlink_to("/dev/zero")
    old = signal.signal(signal.SIGALRM, lambda *a: pytest.fail("reading a cache entry hangs"))
    signal.alarm(20)
    try:
        assert cache.load("k1") is None
        assert cache.load("k2") is None
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    arr = np.arange(8.0).reshape(2, 2, 2)
    cache.store("k3", arr)
    assert np.array_equal(cache.load("k3"), arr)
    monkeypatch.setattr(cache, "MAX_ENTRY_BYTES", 10)
    assert cache.load("k3") is None  # over the size: never read
