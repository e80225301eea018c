"""The compact matrix file: ``edvrp-matrix/1`` or ``/2`` in numpy's own ``.npz`` container.

A large instance's JSON matrix is big and slow (2000 lines: 523 MB of text);
the same instance as ``.npz`` is its arrays as they are in memory (float64,
128 MB for 2000 lines) and reads in a fraction of a second. The file is a zip
archive of ``.npy`` arrays (:func:`numpy.savez`, uncompressed; a compressed
archive, :func:`numpy.savez_compressed`, reads the same):

* ``header``: a 1-D ``uint8`` array, the UTF-8 bytes of a JSON object: every
  field of the JSON matrix file that is not an array here (``format``, ``name``,
  ``machines``, ``refill_sites``, ``machine_profile``, ``passable_lines``,
  ``source``, ``residual``);
* one array per array field, named after it: ``line_length`` and
  ``line_demand`` (float64), ``line_field``, ``line_rank``, ``line_ids``
  (int64) and ``distance`` (float64, (N, N, 2, 2); a missing path is ``inf``,
  JSON's ``null``) or ``profile_distance`` (float64, (P, N, N, 2, 2)).

The writer (:func:`save_npz`) builds on
:func:`~instances.formats.io.instance_to_matrix_dict` with ``arrays=True``: any
numpy array in that dict becomes an array of the file, the numeric lists of
:data:`ARRAY_FIELDS` too, everything else goes into the header, so a field added
there is carried as it is. Values are written and read exactly (float64 both
ways; the header's numbers by their shortest ``repr``): a round trip gives the
same instance bit for bit.

The reader (:func:`read_npz`) is bounded like the JSON reader
(:func:`~instances.formats.io.read_bytes`): only a regular file of at most
:func:`~instances.formats.io.input_cap` ``("instance")`` bytes, never opened
when it is a directory, device, FIFO or socket; each array's ``.npy`` header
(shape, dtype) is read and checked before any of its data: numbers only (float
or integer dtypes; object arrays are never unpickled), the shape its field
needs, at most :data:`~instances.formats.numbers.MAX_MATRIX_NODES` nodes and
:data:`~instances.formats.numbers.MAX_PROFILES` profiles, and all arrays
together at most the same cap in bytes (a compressed archive cannot unpack
past it). The arrays are read in pieces straight into their final arrays (the
file is never in memory as a whole). The dict it gives, the arrays wrapped as
:class:`~instances.formats.numbers.ParsedArray`, goes through
:func:`~instances.formats.io.instance_from_matrix_dict`, the JSON file's own
checks, so every problem is one line naming the file and the field.
"""

from __future__ import annotations

import io
import json
import math
import os
import zipfile
from pathlib import Path
from typing import IO, Any

import numpy as np

from instances.errors import EdvrpError
from instances.formats.numbers import (
    INT_MAX,
    MAX_MACHINES,
    MAX_MATRIX_NODES,
    MAX_PROFILES,
    ParsedArray,
    loads,
    number,
    show,
)
from instances.instance import Instance

#: The file name suffix that :func:`~instances.formats.io.load_instance` and ``save_matrix`` dispatch on.
NPZ_SUFFIX = ".npz"
#: The first bytes of a zip archive (a file of another name is recognised by them).
ZIP_MAGIC = b"PK\x03\x04"
#: The member holding the JSON header.
HEADER = "header"
#: Numeric list fields of the matrix dict written as arrays, with their dtype.
ARRAY_FIELDS: dict[str, type] = {"line_length": np.float64, "line_demand": np.float64, "line_field": np.int64,
                                 "line_rank": np.int64, "line_ids": np.int64}
#: Fields whose entries must be integers (read as float64 with integer values, as the JSON reader gives them).
INTEGER_FIELDS = frozenset({"line_field", "line_rank", "line_ids", "refill_sites", "machine_profile"})
#: Fields where ``inf`` is a value (no passable path: JSON's ``null``).
INF_FIELDS = frozenset({"distance", "profile_distance"})
#: The number of dimensions of the known array fields, and how a message names their shape.
SHAPES: dict[str, tuple[int, str]] = {
    "line_length": (1, "[0, l_1, .., l_L]"), "line_demand": (1, "[0, q_1, .., q_L]"),
    "line_field": (1, "one field per node (depot first)"), "line_rank": (1, "one rank per node (depot first)"),
    "line_ids": (1, "one id per line"), "refill_sites": (1, "a list of nodes"),
    "machine_profile": (1, "one profile per machine"),
    "distance": (4, "(L+1+Y) x (L+1+Y) x 2 x 2"), "profile_distance": (5, "P x (L+1+Y) x (L+1+Y) x 2 x 2"),
}
#: Most members of a file.
MAX_MEMBERS = 64
#: Bytes read at a time into an array (a read never holds a second copy of a large array).
CHUNK = 1 << 24


def is_npz(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a compact matrix file: its suffix is ``.npz``, or it is a regular file that
    starts with the zip magic bytes (anything else, and any file that cannot be read, is left to the JSON reader)."""
    p = Path(path)
    if p.suffix.lower() == NPZ_SUFFIX:
        return True
    try:
        from instances.formats.io import _not_regular

        if _not_regular(os.stat(p).st_mode):
            return False
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
        try:
            return os.read(fd, len(ZIP_MAGIC)) == ZIP_MAGIC
        finally:
            os.close(fd)
    except OSError:
        return False


# -- writing -----------------------------------------------------------------------------------------------
def npz_members(instance: Instance) -> dict[str, np.ndarray]:
    """The arrays of the compact file of ``instance``: ``header`` (JSON bytes) and one per array field.

    Built on :func:`~instances.formats.io.instance_to_matrix_dict` (``arrays=True``): an ndarray value
    becomes a C-ordered array of its own dtype (float64 tensors stay float64), a numeric list of
    :data:`ARRAY_FIELDS` an array of that field's dtype, and everything else the JSON header.
    """
    from instances.formats.io import clean_json, instance_to_matrix_dict

    d = instance_to_matrix_dict(instance, arrays=True)
    arrays: dict[str, np.ndarray] = {}
    head: dict[str, Any] = {}
    for key, v in d.items():
        if isinstance(v, np.ndarray):
            arrays[key] = np.ascontiguousarray(v)
        elif key in ARRAY_FIELDS and isinstance(v, list):
            arrays[key] = np.asarray(v, dtype=ARRAY_FIELDS[key])
        else:
            head[key] = v
    if HEADER in arrays:  # pragma: no cover - the matrix dict has no such field
        raise AssertionError(f"the matrix dict has an array named {HEADER!r}")
    text = json.dumps(clean_json(head), allow_nan=False, separators=(",", ":"))
    return {HEADER: np.frombuffer(text.encode("utf-8"), dtype=np.uint8), **arrays}


def save_npz(instance: Instance, path: str | os.PathLike) -> None:
    """Write ``instance`` as a compact matrix file (uncompressed ``.npz``), atomically
    (:func:`~instances.formats.outputs.atomic_write`: never half a file, never over a device)."""
    from instances.formats.outputs import atomic_write

    members = npz_members(instance)

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:  # a file object: numpy adds no suffix to the temporary's name
            np.savez(f, allow_pickle=False, **members)

    atomic_write(path, write)


# -- reading -----------------------------------------------------------------------------------------------
def _open(path: str | os.PathLike, kind: str = "instance") -> IO[bytes]:
    """A regular file of at most ``input_cap(kind)`` bytes (by its ``fstat`` too), opened for buffered reading."""
    from instances.formats.io import _too_big, open_input

    raw, st, cap = open_input(path, kind)
    if st.st_size > cap:
        raw.close()
        raise _too_big(Path(path), st.st_size, cap, kind)
    return io.BufferedReader(raw)


def _shape_text(shape: tuple[int, ...]) -> str:
    return "(" + ", ".join(map(str, shape)) + (",)" if len(shape) == 1 else ")")


def _check_header(key: str, shape: tuple[int, ...], dtype: np.dtype, where: str) -> None:
    """A member's declared shape and dtype, before any of its data is read."""
    field = f"{where}: {key}"
    if dtype.hasobject or dtype.fields is not None or dtype.shape != () or dtype.kind not in "fiu":
        raise EdvrpError(f"{field}: dtype {dtype.str!r} is not a number type (float or integer arrays only)")
    if key == HEADER:
        if dtype != np.uint8 or len(shape) != 1:
            raise EdvrpError(f"{field}: must be a 1-D uint8 array (the UTF-8 bytes of a JSON object), "
                             f"got {dtype.str!r} {_shape_text(shape)}")
        return
    if key in SHAPES and len(shape) != SHAPES[key][0]:
        raise EdvrpError(f"{field}: shape {_shape_text(shape)} is not {SHAPES[key][1]}")
    if key in INF_FIELDS:
        nodes = shape[-4:-2]
        if shape[-2:] != (2, 2) or nodes[0] != nodes[1]:
            raise EdvrpError(f"{field}: shape {_shape_text(shape)} is not {SHAPES[key][1]}")
        if nodes[0] > MAX_MATRIX_NODES:
            raise EdvrpError(f"{field}: {nodes[0]} nodes (depot, lines and yards), more than {MAX_MATRIX_NODES}")
        if key == "profile_distance" and shape[0] > MAX_PROFILES:
            raise EdvrpError(f"{field}: {shape[0]} profiles, more than {MAX_PROFILES}")
    elif key == "machine_profile" and shape[0] > MAX_MACHINES:
        raise EdvrpError(f"{field}: {shape[0]} machines, more than {MAX_MACHINES}")
    elif key in SHAPES and shape[0] > MAX_MATRIX_NODES:
        raise EdvrpError(f"{field}: {shape[0]} entries, more than {MAX_MATRIX_NODES}")


def _npy_header(f: IO[bytes], key: str, where: str) -> tuple[tuple[int, ...], bool, np.dtype]:
    """(shape, fortran order, dtype) from the ``.npy`` header at the start of member stream ``f``."""
    fmt = np.lib.format
    try:
        version = fmt.read_magic(f)
        if version == (1, 0):
            shape, fortran, dtype = fmt.read_array_header_1_0(f)
        elif version == (2, 0):
            shape, fortran, dtype = fmt.read_array_header_2_0(f)
        else:
            raise ValueError(f"version {version[0]}.{version[1]} is not 1.0 or 2.0")
    except zipfile.BadZipFile as exc:  # a bad CRC-32 of a small member, read in one go
        raise EdvrpError(f"{where}: {key}: cannot read the array ({exc})") from None
    except (ValueError, OSError, EOFError) as exc:
        raise EdvrpError(f"{where}: {key}: not a numpy array (.npy): {exc}") from None
    return tuple(int(n) for n in shape), bool(fortran), np.dtype(dtype)


def _read_data(f: IO[bytes], shape: tuple[int, ...], fortran: bool, dtype: np.dtype, key: str,
               where: str) -> np.ndarray:
    """The array's data, read in :data:`CHUNK` pieces straight into the array."""
    arr = np.empty(shape[::-1] if fortran else shape, dtype=dtype)
    buf = arr.reshape(-1).view(np.uint8).data
    n = 0
    try:
        while n < len(buf):
            got = f.readinto(buf[n:n + CHUNK])  # type: ignore[attr-defined]
            if not got:
                raise EdvrpError(f"{where}: {key}: the file ends inside the array ({n} of {len(buf)} bytes; "
                                 "truncated)")
            n += got
        if f.read(1):
            raise EdvrpError(f"{where}: {key}: more data than its shape {_shape_text(shape)} holds")
    except (zipfile.BadZipFile, OSError, EOFError) as exc:  # a bad CRC-32, a damaged deflate stream
        raise EdvrpError(f"{where}: {key}: cannot read the array ({exc})") from None
    return arr.T if fortran else arr


def _checked(arr: np.ndarray, key: str, where: str) -> np.ndarray:
    """``arr`` as float64 (C order), every entry a number as the JSON reader requires: finite (``inf``
    allowed in :data:`INF_FIELDS`), an integer of at most ``INT_MAX`` in :data:`INTEGER_FIELDS`."""
    out = np.ascontiguousarray(arr, dtype=np.float64)
    integer = key in INTEGER_FIELDS
    if arr.dtype.kind == "f":
        bad = np.isnan(out) | ((out == -math.inf) if key in INF_FIELDS else ~np.isfinite(out))
    else:  # an integer beyond 2^53 would not read back exactly as a float
        bad = np.abs(out) > 2.0**53
    if integer:
        bad |= (out != np.round(out)) | (np.abs(out) > INT_MAX)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        at = "".join(f"[{i}]" for i in idx)
        v = arr[idx].item()
        number(v, f"{where}: {key}{at}", integer=integer)  # raises with the JSON reader's message
        raise EdvrpError(f"{where}: {key}{at} = {show(v)} is not a number it can read exactly")
    return out


def read_npz(path: str | os.PathLike) -> dict[str, Any]:
    """The matrix dict of a compact file: its header's fields and its arrays (as
    :class:`~instances.formats.numbers.ParsedArray`, float64), bounded and checked (module docstring).

    Raises
    ------
    EdvrpError
        One line naming the file and the field: not a regular file or over the cap, not a zip archive of
        ``.npy`` arrays, an array of the wrong dtype or shape, a non-number entry, a bad header.
    """
    from instances.formats.io import input_cap

    where = str(path)
    f = _open(path)
    try:
        try:
            z = zipfile.ZipFile(f)
        except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
            raise EdvrpError(f"{where}: not an npz file (a zip archive of .npy arrays): {exc}") from None
        with z:
            infos = z.infolist()
            if len(infos) > MAX_MEMBERS:
                raise EdvrpError(f"{where}: {len(infos)} members, more than {MAX_MEMBERS}")
            keys: dict[str, zipfile.ZipInfo] = {}
            for info in infos:
                name = info.filename
                if not name.endswith(".npy") or "/" in name or name[:-4] in keys or not name[:-4]:
                    raise EdvrpError(f"{where}: member {show(name)} is not a numpy array of a field "
                                     "(<field>.npy, once each)")
                keys[name[:-4]] = info
            if HEADER not in keys:
                raise EdvrpError(f"{where}: missing member {HEADER!r} (the JSON header)")
            cap, total = input_cap("instance"), 0
            d: dict[str, Any] = {}
            order = [HEADER] + [k for k in keys if k != HEADER]
            for key in order:
                try:
                    with z.open(keys[key]) as m:
                        shape, fortran, dtype = _npy_header(m, key, where)
                        _check_header(key, shape, dtype, where)
                        size = math.prod(shape) * dtype.itemsize
                        total += size
                        if key == HEADER and size > input_cap("json"):
                            raise EdvrpError(f"{where}: {key}: {size / 1e6:.3g} MB, more than the "
                                             f"{input_cap('json') / 1e6:g} MB limit of a JSON header")
                        if total > cap:
                            raise EdvrpError(f"{where}: {key}: the arrays hold {total / 1e6:.3g} MB, more than "
                                             f"the {cap / 1e6:g} MB limit for instance files")
                        arr = _read_data(m, shape, fortran, dtype, key, where)
                except (zipfile.BadZipFile, NotImplementedError, RuntimeError) as exc:  # e.g. encrypted, bad method
                    raise EdvrpError(f"{where}: {key}: cannot read the member ({exc})") from None
                if key == HEADER:
                    try:
                        text = arr.tobytes().decode("utf-8")
                    except UnicodeDecodeError:
                        raise EdvrpError(f"{where}: {HEADER}: not UTF-8 text") from None
                    head = loads(text, f"{where}: {HEADER}")
                    if type(head) is not dict:
                        raise EdvrpError(f"{where}: {HEADER}: expected a JSON object")
                    d.update(head)
                    continue
                if key in d:
                    raise EdvrpError(f"{where}: {key}: both in the header and an array")
                d[key] = ParsedArray(_checked(arr, key, where))
                del arr
            return d
    except MemoryError:
        raise EdvrpError(f"{where}: cannot read file (out of memory)") from None
    finally:
        f.close()


def load_npz(path: str | os.PathLike) -> Instance:
    """Load a compact matrix file: :func:`read_npz`, then the JSON matrix file's checks
    (:func:`~instances.formats.io.instance_from_matrix_dict`)."""
    from instances.formats.io import instance_from_matrix_dict

    return instance_from_matrix_dict(read_npz(path), str(path))


__all__ = ["ARRAY_FIELDS", "HEADER", "NPZ_SUFFIX", "is_npz", "load_npz", "npz_members", "read_npz", "save_npz"]
