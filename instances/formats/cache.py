"""A disk cache of the derived distances d* of farm files.

Loading a farm rebuilds its geometry (a few ms) and its shortest-path
distances d*, which need scipy's csgraph (importing it costs more than all
the rest of a load). The cache stores d* keyed by a SHA-256 of everything
that determines it: the farm's defining geometry (swath width, headland,
field rings, angles, depot, roads, pieces; floats by their exact ``repr``),
the source of the pipeline (``geometry.py``, ``graph.py``, ``farm.py``) and
the numpy, shapely/GEOS and scipy versions. A hit therefore returns exactly
the array a rebuild would compute, bit for bit; any change of code or
library is a miss.

Where: ``$EDVRP_CACHE_DIR`` if set (empty or ``off``: no cache), else
``$XDG_CACHE_HOME/edvrp`` or ``~/.cache/edvrp``. One file per farm,
``<key>.dstar``: a header line with the format, the shape and the SHA-256
of the payload, then the float64 array (little-endian). Files are written
to a temporary file in the same directory and renamed, so a reader never
sees half a file. A file that is unreadable, truncated or fails its
checksum is a miss (and is rewritten), and so is an entry that is not a
regular file or is larger than :data:`MAX_ENTRY_BYTES` (never read); a
directory that cannot be written just means no caching. Nothing here ever raises.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import logging
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

_MAGIC = b"edvrp-dstar/1"
#: Keep at most this many files; the oldest half goes when the cache grows past it.
MAX_ENTRIES = 2000
_PIPELINE = ("pipeline.py", "graph.py", "farm.py")  # of instances/geometry/
#: Largest entry read (bytes): d* of a farm at the line cap (2001 nodes and a few yards) and its header.
MAX_ENTRY_BYTES = 32 * 2100**2 + 4096
_code_key: str | None = None


def cache_dir() -> Path | None:
    """The cache directory, or None when caching is off."""
    env = os.environ.get("EDVRP_CACHE_DIR")
    if env is not None:
        return None if env.strip().lower() in ("", "off", "0", "none") else Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return None if base.startswith("~") else Path(base) / "edvrp"


def _code() -> str:
    """Hash of the pipeline's source and the library versions (once per process)."""
    global _code_key
    if _code_key is None:
        import shapely

        h = hashlib.sha256()
        here = Path(__file__).resolve().parents[1] / "geometry"
        for name in _PIPELINE:
            h.update((here / name).read_bytes())
        spec = importlib.util.find_spec("scipy")  # scipy's version without importing scipy
        if spec is not None and spec.origin:
            h.update((Path(spec.origin).parent / "version.py").read_bytes())
        h.update(f"{np.__version__} {shapely.__version__} {shapely.geos_version_string}".encode())
        _code_key = h.hexdigest()
    return _code_key


def farm_key(defining: Any) -> str | None:
    """The cache key of a farm's defining data (JSON-able, floats exact); None if it cannot be made."""
    try:
        text = json.dumps(defining, allow_nan=False, separators=(",", ":"))
        return hashlib.sha256((_code() + text).encode()).hexdigest()
    except (OSError, TypeError, ValueError) as exc:
        log.debug("no d* cache key: %s", exc)
        return None


def _read_entry(path: Path) -> bytes | None:
    """The bytes of a cache entry; None when it is not a regular file of at most MAX_ENTRY_BYTES.

    Stat first and open with O_NONBLOCK: a FIFO or a device planted in the
    cache directory is a miss, never a hang or an endless read.
    """
    import stat

    st = os.stat(path)
    if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_ENTRY_BYTES:
        return None
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        raw = f.read(MAX_ENTRY_BYTES + 1)
    return raw if len(raw) <= MAX_ENTRY_BYTES else None


def load(key: str | None) -> np.ndarray | None:
    """The cached array of ``key`` if present and intact, else None (the caller checks its shape)."""
    d = cache_dir()
    if key is None or d is None:
        return None
    path = d / f"{key}.dstar"
    try:
        raw = _read_entry(path)
    except OSError:
        return None
    if raw is None:
        log.debug("%s: not a regular file of at most %d bytes; rebuilding", path, MAX_ENTRY_BYTES)
        return None
    try:
        head, payload = raw.split(b"\n", 1)
        magic, dims, digest = head.split(b" ")
        shape = tuple(int(x) for x in dims.split(b","))
        if (magic != _MAGIC or len(payload) != 8 * int(np.prod(shape))
                or hashlib.sha256(payload).hexdigest().encode() != digest):
            raise ValueError("header, size or checksum mismatch")
        arr = np.frombuffer(payload, dtype="<f8").reshape(shape).astype(float)
    except ValueError as exc:
        log.debug("%s: corrupt d* cache entry (%s); rebuilding", path, exc)
        return None
    arr.setflags(write=False)
    return arr


def store(key: str | None, arr: np.ndarray) -> None:
    """Write ``arr`` under ``key`` atomically; any failure only means no caching."""
    d = cache_dir()
    if key is None or d is None:
        return
    payload = np.ascontiguousarray(arr, dtype="<f8").tobytes()
    head = b" ".join([_MAGIC, ",".join(map(str, arr.shape)).encode(), hashlib.sha256(payload).hexdigest().encode()])
    tmp = None
    try:
        d.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=".dstar")
        with os.fdopen(fd, "wb") as f:
            f.write(head + b"\n" + payload)
        os.replace(tmp, d / f"{key}.dstar")
        tmp = None
        _prune(d)
    except OSError as exc:
        log.debug("d* cache not written in %s: %s", d, exc)
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass


def _prune(d: Path) -> None:
    entries = list(d.glob("*.dstar"))
    if len(entries) > MAX_ENTRIES:
        entries.sort(key=lambda p: p.stat().st_mtime)
        for p in entries[: len(entries) // 2]:
            p.unlink(missing_ok=True)
