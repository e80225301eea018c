"""JSON formats: ``edvrp-instance/1`` (farm), ``edvrp-matrix/1`` and ``/2``, ``edvrp-solution/1``.

``edvrp-matrix/2`` is ``/1`` plus where the machines are: yard nodes after the
lines in ``distance``, per-machine ``start``, ``end``, ``ready_s``, and the
top-level ``line_ids``. An instance that uses none of them is written as
``/1``, byte for byte as before; a ``/1`` file using them is refused.

Every loader raises :class:`EdvrpError` with one line naming the file, the
field and the problem. Every command that takes an instance accepts either
instance format (:func:`load_instance`).

Every input is read by :func:`read_bytes`: only a regular file (a symlink is
followed; a directory, device, FIFO or socket is refused at once, never
opened for reading, so a FIFO without a writer cannot hang a command), at
most :func:`input_cap` bytes of its kind (:data:`MAX_INPUT_MB`, or
``$EDVRP_MAX_INPUT_MB`` for every kind), checked with ``stat`` before
reading and again while reading (a file that grows is never read past the
cap). A matrix's ``distance`` is read row by row from the bytes into one float array
(:func:`_fast_matrix`), never as nested Python lists, and its size is
checked (:data:`~instances.formats.numbers.MAX_MATRIX_NODES`) before the array is
allocated.
"""

from __future__ import annotations

import json
import math
import os
import re
import stat
from pathlib import Path
from typing import Any

import numpy as np

from instances.errors import EdvrpError
from instances.formats.numbers import (
    MAX_MACHINES,
    MAX_MATRIX_NODES,
    MAX_PROFILES,
    ParsedArray,
    loads,
    number_array,
    rect_dims,
    show,
    to_array,
)
from instances.formats.numbers import _parse_int as parse_int
from instances.instance import Instance
from instances.machines import Machine
from instances.solution import Solution

FARM_FORMAT = "edvrp-instance/1"
MATRIX_FORMAT = "edvrp-matrix/1"
MATRIX_FORMAT_2 = "edvrp-matrix/2"
MATRIX_FORMATS = (MATRIX_FORMAT, MATRIX_FORMAT_2)
SOLUTION_FORMAT = "edvrp-solution/1"

#: Largest input file of each kind, in MB (10**6 bytes). A 2000-line matrix as
#: :func:`save_matrix` writes it is 523 MB (full float precision, one number a line).
MAX_INPUT_MB: dict[str, float] = {"instance": 1024.0, "solution": 64.0, "geojson": 64.0, "carp": 16.0,
                                  "json": 64.0}
#: Environment variable that sets the cap of every kind at once (MB).
MAX_INPUT_ENV = "EDVRP_MAX_INPUT_MB"
_MB = 1_000_000

_KINDS = {stat.S_IFDIR: "a directory", stat.S_IFCHR: "a character device", stat.S_IFBLK: "a block device",
          stat.S_IFIFO: "a FIFO (named pipe)", stat.S_IFSOCK: "a socket"}


def input_cap(kind: str) -> int:
    """The largest file (bytes) read as ``kind``: ``$EDVRP_MAX_INPUT_MB`` if set, else :data:`MAX_INPUT_MB`."""
    env = os.environ.get(MAX_INPUT_ENV)
    if env is not None and env.strip():
        try:
            mb = float(env)
        except ValueError:
            mb = math.nan
        if not (math.isfinite(mb) and mb > 0):
            raise EdvrpError(f"{MAX_INPUT_ENV} = {show(env)} is not a positive number of MB")
    else:
        mb = MAX_INPUT_MB.get(kind, MAX_INPUT_MB["json"])
    return int(mb * _MB)


def _not_regular(mode: int) -> str | None:
    """What a non-regular file is (``a directory``, ``a FIFO`` ..), None for a regular file."""
    if stat.S_ISREG(mode):
        return None
    return _KINDS.get(stat.S_IFMT(mode), "not a regular file")


def _too_big(p: Path, size: int | None, cap: int, kind: str) -> EdvrpError:
    """The cap's message: ``size`` from ``stat``, None when the file grew past the cap while read."""
    how = "more than" if size is None else f"{size / _MB:.3g} MB, more than"
    return EdvrpError(f"{p}: cannot read file ({how} the {cap / _MB:g} MB limit for {kind} files; "
                      f"set {MAX_INPUT_ENV} to raise it)")


def open_input(path: str | os.PathLike, kind: str = "json") -> tuple[Any, os.stat_result, int]:
    """A regular file opened for reading (unbuffered), its ``fstat`` and the cap :func:`input_cap` ``(kind)``.

    Refused, as :func:`read_bytes` says: missing or unreadable, not a regular file (by ``stat`` before it is
    opened and by ``fstat`` after), or larger than the cap by ``stat``; a caller that reads it keeps to the cap.
    """
    p = Path(path)
    cap = input_cap(kind)
    try:
        st = os.stat(p)
        what = _not_regular(st.st_mode)
        if what:
            raise EdvrpError(f"{p}: cannot read file ({what}, not a regular file)")
        if st.st_size > cap:
            raise _too_big(p, st.st_size, cap, kind)
        # O_NONBLOCK: if the name became a FIFO since the stat, open() must not wait for a writer
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise EdvrpError(f"{p}: cannot read file ({exc.strerror or exc})") from None
    f = os.fdopen(fd, "rb", buffering=0)
    try:
        st = os.fstat(fd)
    except OSError as exc:
        f.close()
        raise EdvrpError(f"{p}: cannot read file ({exc.strerror or exc})") from None
    what = _not_regular(st.st_mode)
    if what:
        f.close()
        raise EdvrpError(f"{p}: cannot read file ({what}, not a regular file)")
    return f, st, cap


def read_bytes(path: str | os.PathLike, kind: str = "json") -> bytearray:
    """The bytes of a regular file of at most :func:`input_cap` ``(kind)`` bytes.

    Parameters
    ----------
    path : the file (a symlink is followed).
    kind : ``instance``, ``solution``, ``geojson``, ``carp`` or ``json``: which cap applies.

    Raises
    ------
    EdvrpError
        ``{path}: cannot read file (...)`` when it is missing, unreadable, not a
        regular file (directory, device, FIFO, socket: refused before it is
        opened), or larger than the cap (by ``stat``, or while reading).
    """
    p = Path(path)
    f, st, cap = open_input(p, kind)
    try:
        # read at most cap + 1 bytes into one buffer: a file that grows is never read past the cap
        buf = bytearray(min(st.st_size, cap) + 1)
        n = 0
        while True:
            if n == len(buf):
                if n > cap:
                    raise _too_big(p, None, cap, kind)
                buf.extend(bytes(min(len(buf), cap + 1 - len(buf))))  # /proc-like files report size 0
            with memoryview(buf) as view:
                got = f.readinto(view[n:])
            if not got:
                break
            n += got
        if n > cap:
            raise _too_big(p, None, cap, kind)
        del buf[n:]
        return buf
    except OSError as exc:
        raise EdvrpError(f"{p}: cannot read file ({exc.strerror or exc})") from None
    finally:
        f.close()


def read_text(path: str | os.PathLike, encoding: str = "utf-8", kind: str = "json") -> str:
    """Read a text file (:func:`read_bytes`); unreadable or undecodable files raise :class:`EdvrpError`."""
    p = Path(path)
    buf = read_bytes(p, kind)
    try:
        return str(buf, encoding)
    except UnicodeDecodeError:
        raise EdvrpError(f"{p}: not a {encoding.upper()} text file") from None


def read_json(path: str | os.PathLike, kind: str = "json") -> Any:
    """Read a JSON file; unreadable, malformed or too deeply nested files raise :class:`EdvrpError`.

    Integers of more than 40 digits come back as floats that the number
    check (:func:`instances.formats.numbers.number`) refuses by their size.
    """
    p = Path(path)
    return loads(read_text(p, kind=kind), str(p))


def write_json(path: str | os.PathLike, data: Any) -> None:
    """Write JSON atomically (:func:`instances.formats.outputs.write_text`: a half-written file never replaces a good
    one, and no temporary is left behind)."""
    from instances.formats.jsonstream import write_json as write_pieces

    # the same bytes as json.dumps(data, indent=1), written in pieces that a time limit's timer can stop
    write_pieces(path, data)


def _require(d: dict, key: str, where: str) -> Any:
    if key not in d:
        raise EdvrpError(f"{where}: missing field {key!r}")
    return d[key]


def _format_of(d: Any, where: str) -> str:
    """The ``format`` tag, spelled for messages (a non-string tag never matches a format)."""
    if not isinstance(d, dict):
        raise EdvrpError(f"{where}: expected a JSON object at the top level")
    fmt = _require(d, "format", where)
    return fmt if isinstance(fmt, str) and len(fmt) <= 40 else show(fmt)


def machines_from_list(items: Any, where: str, places: dict[str, int] | None = None) -> tuple[Machine, ...]:
    """The fleet of a file's ``machines`` list; errors name ``where`` (the file) and the machine.

    Machine names must be unique: per-machine output is keyed by name. With
    ``places`` (a farm file) a machine's ``start`` and ``end`` are names
    (``depot`` or a yard's), mapped to the numbers of ``places``.
    """
    if not isinstance(items, list) or not items:
        raise EdvrpError(f"{where}: 'machines' must be a non-empty list")
    out: list[Machine] = []
    first: dict[str, int] = {}
    for k, m in enumerate(items):
        if places is not None and isinstance(m, dict):
            m = dict(m)
            for key in ("start", "end"):
                if key in m:
                    v = m[key]
                    if not isinstance(v, str) or v not in places:
                        known = ", ".join(repr(n) for n in list(places)[:6])
                        raise EdvrpError(f"{where}: machines[{k}].{key} = {show(v)} is not a yard name "
                                         f"(one of {known}{', ...' if len(places) > 6 else ''})")
                    m[key] = places[v]
        try:
            mc = Machine.from_dict(m, k)
        except EdvrpError as exc:
            raise EdvrpError(f"{where}: {exc}") from None
        if mc.name in first:
            raise EdvrpError(f"{where}: machines[{k}]: name {show(mc.name)} is also the name of "
                             f"machines[{first[mc.name]}]; machine names must be unique")
        first[mc.name] = k
        out.append(mc)
    return tuple(out)


# -- matrix ------------------------------------------------------------------
def matrix_format(instance: Instance) -> str:
    """``edvrp-matrix/2`` when the instance has yards, placed machines, ``line_ids``, capacities or distance
    profiles (or machines with turn parameters), else ``/1``."""
    placed = (instance.n_yards or instance.line_ids is not None or any(m.placed or m.limited for m in instance.machines)
              or instance.line_demand is not None or instance.refill_sites is not None or instance.has_profiles
              or any(m.turn_key != (0.0, False) for m in instance.machines))
    return MATRIX_FORMAT_2 if placed else MATRIX_FORMAT


def instance_to_matrix_dict(instance: Instance, *, arrays: bool = False) -> dict[str, Any]:
    """The ``edvrp-matrix/1`` (or ``/2``, :func:`matrix_format`) form of an instance (field data included).

    ``arrays=True`` keeps the distance tensor a numpy array, for :func:`write_json`, which writes it row by
    row (the same bytes): the nested lists of a 2000-line matrix are 16M Python numbers built in one call
    that a time limit cannot stop, and freeing them takes half a second more.
    """
    out: dict[str, Any] = {
        "format": matrix_format(instance),
        "name": instance.name,
        "line_length": instance.line_length.tolist(),
    }
    if instance.profile_distance is None:
        out["distance"] = instance.distance if arrays else instance.distance.tolist()
    else:  # one tensor per profile instead of ``distance`` (the minimum, derived again on reading)
        out["profile_distance"] = instance.profile_distance if arrays else instance.profile_distance.tolist()
        out["machine_profile"] = instance.profiles.tolist()
    out |= {
        "machines": [m.to_dict() for m in instance.machines],
        "line_field": instance.line_field.tolist(),
        "line_rank": instance.line_rank.tolist(),
    }
    if instance.line_ids is not None:
        out["line_ids"] = instance.line_ids.tolist()
    if instance.line_demand is not None:
        out["line_demand"] = instance.line_demand.tolist()
    if instance.refill_sites is not None:
        out["refill_sites"] = list(instance.refill_sites)
    if "passable_lines" in instance.meta:
        out["passable_lines"] = bool(instance.meta["passable_lines"])
    if isinstance(instance.meta.get("source"), str):  # read back by instance_from_matrix_dict
        out["source"] = instance.meta["source"]
    if isinstance(instance.meta.get("residual"), dict):  # informative: what a residual was cut from
        out["residual"] = instance.meta["residual"]
    return out


def instance_from_matrix_dict(d: dict[str, Any], where: str = "matrix") -> Instance:
    """Parse ``edvrp-matrix/1`` or ``/2``; distances may not be negative or missing."""
    fmt = _format_of(d, where)
    if fmt not in MATRIX_FORMATS:
        raise EdvrpError(f"{where}: format {fmt!r} is not {MATRIX_FORMAT!r} or {MATRIX_FORMAT_2!r}")
    _check_sizes(d, where)
    lla = number_array(_require(d, "line_length", where), f"{where}: line_length", 1,
                       shape="a list of numbers [0, l_1, .., l_L]")
    # JSON has no infinity: a null entry means "no passable path", which Instance
    # rejects as a disconnected graph, naming the entry.
    prof = mp = None
    if d.get("profile_distance") is not None:
        if d.get("distance") is not None:
            raise EdvrpError(f"{where}: distance: give either distance or profile_distance (one tensor per "
                             "profile), not both")
        prof = number_array(d["profile_distance"], f"{where}: profile_distance", 5, null=math.inf,
                            shape="nested lists of numbers, P x (L+1+Y) x (L+1+Y) x 2 x 2")
        mp = number_array(_require(d, "machine_profile", where), f"{where}: machine_profile", 1, integer=True,
                          shape="a list of integers (one profile per machine)")
        da = prof[0] if prof.ndim == 5 and prof.shape[0] else prof
    else:
        if d.get("machine_profile") is not None:
            raise EdvrpError(f"{where}: machine_profile: needs profile_distance (one tensor per profile)")
        da = number_array(_require(d, "distance", where), f"{where}: distance", 4, null=math.inf,
                          shape="nested lists of numbers, (L+1+Y) x (L+1+Y) x 2 x 2")
    lf, lr = (None if d.get(k) is None else number_array(d[k], f"{where}: {k}", 1, integer=True,
                                                         shape="a list of integers (depot first)")
              for k in ("line_field", "line_rank"))
    ids = None if d.get("line_ids") is None else number_array(
        d["line_ids"], f"{where}: line_ids", 1, integer=True, shape="a list of integers (lines 1..L)")
    demand = None if d.get("line_demand") is None else number_array(
        d["line_demand"], f"{where}: line_demand", 1, shape="a list of numbers [0, q_1, .., q_L] (depot first)")
    sites = None if d.get("refill_sites") is None else number_array(
        d["refill_sites"], f"{where}: refill_sites", 1, integer=True, shape="a list of nodes (0 and/or yards)")
    items = _require(d, "machines", where)
    if fmt == MATRIX_FORMAT:  # /1 knows no yards or loads: say which field needs /2
        need = [f"{where}: {f}" for f in ("line_ids", "line_demand", "refill_sites", "profile_distance")
                if d.get(f) is not None]
        if isinstance(items, list):
            need += [f"{where}: machines[{k}].{f}" for k, m in enumerate(items) if isinstance(m, dict)
                     for f in ("start", "end", "ready_s", "capacity", "refill_s", "start_load", "turning_radius",
                               "reverse") if f in m]
        if lla.ndim == 1 and da.ndim == 4 and da.shape[0] > lla.size:
            need.append(f"{where}: distance ({da.shape[0]} nodes for {lla.size - 1} lines: yards)")
        if need:
            raise EdvrpError(f"{need[0]}: needs format {MATRIX_FORMAT_2!r} (the file says {MATRIX_FORMAT!r})")
    machines = machines_from_list(items, where)
    if "passable_lines" in d and not isinstance(d["passable_lines"], bool):
        raise EdvrpError(f"{where}: passable_lines = {show(d['passable_lines'])} is not true or false")
    meta = {k: d[k] for k in ("passable_lines", "source") if k in d}
    if isinstance(d.get("residual"), dict):
        meta["residual"] = d["residual"]
    try:
        return Instance(str(d.get("name", Path(where).stem)), lla, da, machines, lf, lr, None, meta, ids, demand,
                        None if sites is None else tuple(int(v) for v in sites), profile_distance=prof,
                        machine_profile=mp)
    except EdvrpError as exc:
        raise EdvrpError(f"{where}: {exc}") from None


# -- any instance ------------------------------------------------------------
def instance_from_dict(d: Any, where: str = "instance") -> Instance:
    """Parse either instance format, by its ``format`` tag."""
    fmt = _format_of(d, where)
    if fmt in MATRIX_FORMATS:
        return instance_from_matrix_dict(d, where)
    if fmt == FARM_FORMAT:
        from instances.formats.farmio import instance_from_farm_dict  # geometry stack only when needed

        return instance_from_farm_dict(d, where)
    raise EdvrpError(f"{where}: format {fmt!r} is not one of {FARM_FORMAT!r}, {MATRIX_FORMAT!r}, "
                     f"{MATRIX_FORMAT_2!r}")


# -- reading a large matrix ----------------------------------------------------
_DECODER = json.JSONDecoder(parse_int=parse_int)  # the number rules of instances.formats.numbers.loads
_WS = re.compile(rb"[ \t\n\r]*")
_KEY_TAIL = re.compile(rb"[ \t\n\r]*:[ \t\n\r]*\[")
_ROW_END = re.compile(rb"\][ \t\n\r]*\][ \t\n\r]*\]")  # where a row of N x 2 x 2 lists closes
_NUMERIC_ONLY = re.compile(rb"[-+0-9.eE,\[\] \t\n\r]*")  # no null, NaN, true, string or object
_MARK = "\x00edvrp:distance"  # stands for the distance array in the rest of the file
_MARK_JSON = json.dumps(_MARK).encode()


def _distance_rows(buf: bytearray, i: int, where: str) -> tuple[ParsedArray, int] | None:
    """The array whose rows start at ``buf[i]`` (just after its ``[``) and where it ends, or None.

    Each row (one node's ``N x 2 x 2`` lists, up to its closing ``]]]``) is
    decoded on its own and parsed by the C JSON scanner, then checked and
    converted at once: neither the whole file as text nor nested lists of
    the whole matrix ever exist. The first entry that is not a number
    becomes the array's error (the message
    :func:`instances.formats.numbers.number_array` gives for the nested lists).
    None for anything the row reader does not take as it is (bad JSON or
    UTF-8, a ragged or empty array, too many nodes for the file): the caller
    then parses the file in full and reports as before.
    """
    out: np.ndarray | None = None
    error: EdvrpError | None = None
    r = n = 0
    i = _WS.match(buf, i).end()
    while True:
        m = _ROW_END.search(buf, i)
        if m is None:
            return None
        j = m.end()
        try:
            text = buf[i:j].decode("utf-8")
            row, end = _DECODER.raw_decode(text)
        except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
            return None
        if end != len(text):  # the row closed elsewhere (another nesting): not a row of N x 2 x 2
            return None
        a = None
        if _NUMERIC_ONLY.fullmatch(buf, i, j):
            # only numbers and lists: numpy converts and checks the nesting at C speed
            try:
                a = np.array(row, dtype=float)
            except (ValueError, OverflowError):
                a = None
            if a is not None and not (a.ndim == 3 and np.isfinite(a).all()):
                a = None
        if a is not None:
            flat, dims = None, list(a.shape)
        else:
            got = rect_dims(row, 3)
            if got is None:
                return None
            dims, flat = got
        if out is None:
            n = dims[0]
            # the declared size: every later row holds 4 n numbers of at least 2 characters each
            if n > MAX_MATRIX_NODES:
                raise EdvrpError(f"{where}: distance[0]: {n} entries (depot, lines and yards), "
                                 f"more than {MAX_MATRIX_NODES}")
            if n == 0 or dims != [n, 2, 2] or 8 * n * n > len(buf) - i:
                return None
            out = np.empty((n, n, 2, 2))
        if dims != [n, 2, 2] or r >= n:
            return None
        if error is None:
            try:
                out[r] = a if a is not None else to_array(flat, dims, f"{where}: distance[{r}]", null=math.inf)
            except EdvrpError as exc:  # reported when the rest of the file is sound (as before)
                error = exc
        del row, flat, a, text
        r += 1
        i = _WS.match(buf, j).end()
        c = buf[i:i + 1]
        if c == b"]":
            break
        if c != b",":
            return None
        i = _WS.match(buf, i + 1).end()
    if r != n:
        return None
    return ParsedArray(None if error else out, error), i + 1


def _fast_matrix(buf: bytearray, where: str) -> Any | None:
    """The parsed file (its bytes) with its top-level ``distance`` read by :func:`_distance_rows`, or None.

    The rest of the file is parsed with a marker string in place of the
    array; only when that marker is then the top-level ``distance`` member
    (the last one, as JSON readers keep) is the result used, so it is the
    object a full parse gives. None: parse in full.
    """
    if buf.find(b"edvrp:distance") >= 0:  # the marker, raw or escaped: parse in full
        return None
    hi = len(buf)
    while True:
        k = buf.rfind(b'"distance"', 0, hi)
        if k < 0:
            return None
        m = _KEY_TAIL.match(buf, k + len(b'"distance"'))
        x = _WS.match(buf, m.end()).end() if m else 0
        if m and buf[x:x + 1] == b"[":  # nested lists: worth reading by rows
            break
        hi = k
    got = _distance_rows(buf, m.end(), where)
    if got is None:
        return None
    arr, end = got
    try:
        rest = (bytes(buf[:m.end() - 1]) + _MARK_JSON + bytes(buf[end:])).decode("utf-8")
    except UnicodeDecodeError:
        return None
    try:
        d = loads(rest, where)
    except EdvrpError:
        return None
    if type(d) is not dict or d.get("distance") != _MARK:
        return None
    d["distance"] = arr
    return d


def _check_sizes(d: Any, where: str) -> None:
    """A matrix file's declared sizes (nodes, machines), checked before its numbers are read."""
    if type(d) is not dict:
        return
    for key, most, what in (("line_length", MAX_MATRIX_NODES, "entries (depot and lines)"),
                            ("distance", MAX_MATRIX_NODES, "rows (depot, lines and yards)"),
                            ("profile_distance", MAX_PROFILES, "profiles"),
                            ("machines", MAX_MACHINES, "machines")):
        v = d.get(key)
        if type(v) is list and len(v) > most:
            raise EdvrpError(f"{where}: {key}: {len(v)} {what}, more than {most}")


def read_instance_json(path: str | os.PathLike) -> Any:
    """:func:`read_json` for an instance file (cap ``instance``), a matrix's ``distance`` read by rows.

    The result is the object a full parse gives, its ``distance`` a
    :class:`~instances.formats.numbers.ParsedArray`; any file the row reader does
    not take as it is is parsed in full (and reported as before). Peak
    memory: the file's bytes plus the array (a full parse: bytes, text and
    nested lists).
    """
    where = str(path)
    buf = read_bytes(path, kind="instance")
    try:
        d = _fast_matrix(buf, where)
        if d is not None:
            return d
        try:
            text = str(buf, "utf-8")
        except UnicodeDecodeError:
            raise EdvrpError(f"{Path(path)}: not a UTF-8 text file") from None
        del buf
        return loads(text, where)
    except MemoryError:
        raise EdvrpError(f"{where}: cannot read file (out of memory)") from None


def load_instance(path: str | os.PathLike) -> Instance:
    """Load an instance file in either format (regular files within the ``instance`` cap only); a compact
    matrix file (a name ending in ``.npz``, or zip magic bytes) by :func:`instances.formats.npz.load_npz`."""
    from instances.formats.npz import is_npz, load_npz

    try:
        if is_npz(path):
            return load_npz(path)
        return instance_from_dict(read_instance_json(path), str(path))
    except MemoryError:
        raise EdvrpError(f"{path}: cannot load the instance (out of memory)") from None


def save_matrix(instance: Instance, path: str | os.PathLike) -> None:
    """Write an instance as ``edvrp-matrix/1`` (``/2`` when it has yards, placed machines, line ids or loads);
    a name ending in ``.npz``: the compact matrix file (:func:`instances.formats.npz.save_npz`)."""
    from instances.formats.npz import NPZ_SUFFIX, save_npz

    if Path(path).suffix.lower() == NPZ_SUFFIX:
        save_npz(instance, path)
        return
    write_json(path, instance_to_matrix_dict(instance, arrays=True))


def save_instance(instance: Instance, path: str | os.PathLike) -> None:
    """Write a farm instance as ``edvrp-instance/1``, a matrix instance as ``edvrp-matrix/1`` (or ``/2``); a
    ``.npz`` name gets the compact matrix file (:func:`save_matrix`), farm or not."""
    if instance.farm is None or str(path).lower().endswith(".npz"):
        save_matrix(instance, path)
        return
    from instances.formats.farmio import instance_to_farm_dict

    write_json(path, instance_to_farm_dict(instance))


# -- solutions ---------------------------------------------------------------
def clean_json(v: Any) -> Any:
    """``v`` with numpy scalars as Python numbers and non-finite floats as None (JSON has no inf/NaN)."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, (np.floating, np.integer)):
        return clean_json(v.item())
    if isinstance(v, dict):
        return {k: clean_json(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [clean_json(x) for x in v]
    return v


def _route_items(solution: Solution, k: int) -> list[Any]:
    """Route k as a file writes it: ``[line, entrance]`` steps with ``{"refill": site}`` stops between them."""
    out: list[Any] = []
    stops = dict(solution.stops(k))
    for i, (p, e) in enumerate(solution.routes[k]):
        if i in stops:
            out.append({"refill": stops[i]})
        out.append([p, e])
    return out


def _split_route(items: list[Any], k: int, where: str) -> tuple[list[Any], list[tuple[Any, Any]]]:
    """A file's route as its steps and its (after, site) stops; a stop is ``{"refill": site}``."""
    steps: list[Any] = []
    stops: list[tuple[Any, Any]] = []
    for i, s in enumerate(items):
        if isinstance(s, dict):
            if set(s) != {"refill"}:
                raise EdvrpError(f"{where}: routes[{k}][{i}]: a stop is {{\"refill\": site}}, got {show(s)}")
            if stops and stops[-1][0] == len(steps):
                raise EdvrpError(f"{where}: routes[{k}][{i}]: two refill stops in a row")
            stops.append((len(steps), s["refill"]))
        else:
            steps.append(s)
    if stops and stops[-1][0] == len(steps):
        raise EdvrpError(f"{where}: routes[{k}]: a refill stop after the route's last line (the machine goes "
                         "to its end)")
    return steps, stops


def solution_to_dict(solution: Solution) -> dict[str, Any]:
    """The ``edvrp-solution/1`` form of a plan (a solve's facts are added by ``Result.to_dict``)."""
    out: dict[str, Any] = {
        "format": SOLUTION_FORMAT,
        "instance": solution.instance,
        "objective": solution.objective,
        "routes": [_route_items(solution, k) for k in range(len(solution.routes))],
        "values": solution.values,
        "method": solution.method,
        "seed": solution.seed,
        "runtime_s": solution.runtime_s,
    }
    return clean_json(out)


def solution_from_dict(d: Any, where: str = "solution") -> Solution:
    """Parse ``edvrp-solution/1`` (only ``format`` and ``routes`` are required; a solve's other keys,
    such as ``status`` or ``stats``, are informative and not read)."""
    fmt = _format_of(d, where)
    if fmt != SOLUTION_FORMAT:
        raise EdvrpError(f"{where}: format {fmt!r} is not {SOLUTION_FORMAT!r}")
    routes = _require(d, "routes", where)
    if not isinstance(routes, list) or not all(isinstance(r, list) for r in routes):
        raise EdvrpError(f"{where}: 'routes' must be a list of routes, each a list of [line, entrance]")
    split = [_split_route(r, k, where) for k, r in enumerate(routes)]
    routes = [steps for steps, _ in split]
    refills = [stops for _, stops in split]
    try:
        return Solution(routes, refills=refills, objective=d.get("objective"), method=d.get("method"),
                        seed=d.get("seed"), runtime_s=d.get("runtime_s"),
                        instance=d.get("instance"), values=d.get("values"))
    except EdvrpError as exc:
        raise EdvrpError(f"{where}: {exc}") from None


def load_solution(path: str | os.PathLike) -> Solution:
    """Load an ``edvrp-solution/1`` file (regular files within the ``solution`` cap only)."""
    return solution_from_dict(read_json(path, kind="solution"), str(path))


def save_solution(solution: Solution, path: str | os.PathLike) -> None:
    """Write a plan as ``edvrp-solution/1``."""
    write_json(path, solution_to_dict(solution))


def save_result(result: Any, path: str | os.PathLike) -> None:
    """Write a :class:`~instances.result.Result` as ``edvrp-solution/1`` with its status, bound, gap and stats."""
    write_json(path, result.to_dict())
