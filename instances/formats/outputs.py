"""Writing outputs safely: only ever a regular file, never an input, never half-written, never debris.

The rule, for every output option of every command (``-o``, ``--residual``, ``--geojson``):

* An output is a regular file or a name that does not exist yet. An existing
  target that is anything else -- a directory, a character or block device
  (``/dev/null`` included), a FIFO, a socket -- is refused (an
  :class:`~instances.errors.EdvrpError`: exit code 2, one line naming the
  option and the file) before any work, and never opened.
* ``-`` is standard output, accepted only where the command run writes exactly
  one file (the caller says so: ``check_outputs(..., stdout=True)``); the file
  is complete before its first byte reaches standard output.
* A symlink is followed: the file is written atomically at the link's final
  target and the link stays a link. A dangling link is written at its target
  when the target's directory exists (as the shell's ``>`` does), else refused.
  The target obeys the rule above, so a link to a device is refused too.
* An output that is the same file as an input is refused, by path and by
  inode, through any links (``./x``, a symlink, a hard link).
* A name with a component longer than ``NAME_MAX`` bytes or a path of
  ``PATH_MAX`` bytes or more is refused.

:func:`check_outputs` applies the rule to every output of a command before
any work (a command with several outputs checks all before it writes any).
:func:`atomic_write` writes to a temporary file in the target's own directory
and renames it over the target at the end (a rename in one directory is
atomic); it re-checks the target just before the rename, so a target that
became a device, a FIFO, a link or a directory while the command ran is left
as it is (and the write refused). On any failure, Ctrl-C included, the
temporary is removed and the target is untouched.
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from instances.errors import EdvrpError

PathLike = str | os.PathLike

#: the output name that means standard output
STDOUT = "-"


def _conf(name: str, default: int) -> int:
    try:
        return int(os.pathconf("/", name))
    except (OSError, ValueError, AttributeError):
        return default


#: longest file name component (bytes) and longest path (bytes, with its terminating NUL) the system takes
NAME_MAX = _conf("PC_NAME_MAX", 255)
PATH_MAX = _conf("PC_PATH_MAX", 4096)


def is_stdout(path: PathLike | None) -> bool:
    """Whether an output name means standard output (``-``)."""
    return path is not None and os.fspath(path) == STDOUT


def _shown(p: PathLike) -> str:
    """A path for a one-line message: in full up to 80 characters, else its head and tail."""
    s = os.fspath(p)
    return s if len(s) <= 80 else f"{s[:40]}...{s[-20:]} ({len(s)} characters)"


def _name_problem(p: Path) -> str | None:
    raw = os.fsencode(p)
    if len(raw) >= PATH_MAX:
        return f"path too long ({len(raw)} bytes; at most {PATH_MAX - 1})"
    longest = max((len(c) for c in raw.split(b"/")), default=0)
    if longest > NAME_MAX:
        return f"file name too long ({longest} bytes; a name has at most {NAME_MAX})"
    return None


def _kind(mode: int) -> str | None:
    """What a non-regular file is (None for a regular file)."""
    if stat.S_ISREG(mode):
        return None
    for test, what in ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISSOCK, "a socket"), (stat.S_ISLNK, "a symbolic link")):
        if test(mode):
            return what
    return "not a regular file"


def _where(p: Path) -> Path:
    """Where writing ``p`` lands: its final target when it (or a directory on the way) is a link."""
    return Path(os.path.realpath(p))


def _target(label: str, p: Path) -> tuple[Path, os.stat_result | None]:
    """Check ``p`` as an output (see the module's rule) and return where it lands and its stat (None: new).

    ``label`` starts every message (the option, or the file itself).
    """
    problem = _name_problem(p)
    if problem is not None:
        raise EdvrpError(f"{label}{_shown(p)}: {problem}")
    try:
        st = os.stat(p)  # follows links: the target is what would be replaced
    except FileNotFoundError:
        st = None
    except OSError as exc:  # a loop of links, a file used as a directory, ENAMETOOLONG after links
        raise EdvrpError(f"{label}{_shown(p)}: cannot write there ({exc.strerror or exc})") from None
    where = _where(p)
    link = f" (a link to {_shown(where)})" if os.path.islink(p) else ""
    if st is not None:
        kind = _kind(st.st_mode)
        if kind == "a directory":
            raise EdvrpError(f"{label}{_shown(p)}{link} is a directory; give a file name")
        if kind is not None:
            raise EdvrpError(f"{label}{_shown(p)}{link} is {kind}, not a regular file; refusing to replace it")
        return where, st
    parent = where.parent if link else (p.parent if str(p.parent) else Path("."))
    if not parent.is_dir():
        raise EdvrpError(f"{label}{_shown(p)}{link}: directory {_shown(parent)} does not exist")
    return where, None


def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.resolve() == b.resolve():
            return True
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_outputs(inputs: Iterable[PathLike | None], outputs: Sequence[tuple[str, PathLike | None]], *,
                  stdout: bool = False, not_stdout: str = "this run writes more than one file") -> None:
    """Refuse, before any work, every output that breaks the module's rule.

    Parameters
    ----------
    inputs : paths (None entries are skipped)
        Every file the command reads.
    outputs : (option name, path) pairs (None paths are skipped)
        Every file the command would write, with the option that names it
        (for the message, e.g. ``"-o/--output"``).
    stdout : bool
        Whether ``-`` (standard output) is accepted: only where this run of
        the command writes exactly one file.
    not_stdout : str
        Why ``-`` is refused where it is (for the message).

    Raises
    ------
    EdvrpError
        One line naming the option and the file: not a regular file, a
        missing directory, an input, another output, an over-long name, or
        ``-`` where it is not accepted.
    """
    ins = [Path(p) for p in inputs if p is not None and not is_stdout(p)]
    seen: list[tuple[str, Path | None]] = []  # None: standard output
    for opt, raw in outputs:
        if raw is None:
            continue
        if is_stdout(raw):
            if not stdout:
                raise EdvrpError(f"{opt}: '-' (standard output) is not taken here: {not_stdout}; give a file name")
            for other_opt, other in seen:
                if other is None:
                    raise EdvrpError(f"{opt}: '-' is also the file of {other_opt}; give two different files")
            seen.append((opt, None))
            continue
        out = Path(raw)
        _target(f"{opt}: ", out)
        for inp in ins:
            if _same_file(out, inp):
                raise EdvrpError(f"{opt}: {out} is the input file {inp}; refusing to overwrite an input")
        for other_opt, other in seen:
            if other is not None and _same_file(out, other):
                raise EdvrpError(f"{opt}: {out} is also the file of {other_opt}; give two different files")
        seen.append((opt, out))


def _write_stdout(write: Callable[[Path], None]) -> None:
    """Write the whole file in a private temporary directory, then copy it to standard output."""
    with tempfile.TemporaryDirectory(prefix="edvrp-") as d:
        tmp = Path(d) / "stdout"
        write(tmp)
        data = tmp.read_bytes()
    sys.stdout.flush()
    buf = getattr(sys.stdout, "buffer", None)
    if buf is not None:
        buf.write(data)
        buf.flush()
    else:  # a text-only stream (a test's capture): every output but an image is UTF-8 text
        sys.stdout.write(data.decode("utf-8"))
        sys.stdout.flush()


def _guard(p: Path, where: Path) -> None:
    """Just before the rename: the target must still be a regular file or absent (a TOCTOU guard)."""
    try:
        st = os.lstat(where)
    except FileNotFoundError:
        return
    kind = _kind(st.st_mode)
    if kind is not None:
        raise EdvrpError(f"{_shown(p)}: became {kind} while the command ran; left as it is, nothing written")


def atomic_write(path: PathLike, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp)`` on a temporary file beside the target of ``path``, then rename it to the target.

    ``path`` ``-`` is standard output. The target is ``path``'s final target
    when it is a symlink (the link stays a link). The temporary keeps the
    target's suffix (writers that pick a format by it still work) and is
    removed on every failure path. The new file keeps the mode of the file it
    replaces, or gets the one a plain ``open(path, "w")`` would give.

    Raises
    ------
    EdvrpError
        The target breaks the module's rule (checked before writing and again
        just before the rename), or writing failed (e.g. no space, no
        permission).
    """
    if is_stdout(path):
        _write_stdout(write)
        return
    p = Path(path)
    where, st = _target("", p)
    suffix = where.suffix if len(where.suffix) <= 16 else ""
    try:  # the temporary's name stays within NAME_MAX whatever the target's length
        fd, tmp_name = tempfile.mkstemp(prefix=f".{where.name[:64]}.", suffix=f".tmp{suffix}", dir=where.parent)
    except OSError as exc:
        raise EdvrpError(f"{_shown(p)}: cannot write file ({exc.strerror or exc})") from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        if st is not None:
            mode = stat.S_IMODE(st.st_mode)
        else:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        _guard(p, where)
        os.replace(tmp, where)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise EdvrpError(f"{_shown(p)}: cannot write file ({exc.strerror or exc})") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: PathLike, text: str) -> None:
    """Write a text file atomically (:func:`atomic_write`; ``-`` is standard output)."""
    atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


__all__ = ["STDOUT", "NAME_MAX", "PATH_MAX", "is_stdout", "check_outputs", "atomic_write", "write_text"]
