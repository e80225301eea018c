"""Writing outputs safely: never over an input, never half-written, never leaving debris.

* :func:`check_outputs` -- before any work, every output path of a command is
  checked: not an existing directory, its directory exists, not the same file
  as any input (by path or by inode, so a symlink or ``./x`` spelling is
  caught), and no two outputs the same. A command with several outputs checks
  all of them before it writes any.
* :func:`atomic_write` -- the output is written to a temporary file in the
  target's own directory and renamed over the target at the end (a rename in
  one directory is atomic); on any failure, Ctrl-C included, the temporary is
  removed and the target is untouched.

Errors are :class:`~instances.errors.EdvrpError` naming the option and the file.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from instances.errors import EdvrpError

PathLike = str | os.PathLike


def _same_file(a: Path, b: Path) -> bool:
    if a.resolve() == b.resolve():
        return True
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_outputs(inputs: Iterable[PathLike | None], outputs: Sequence[tuple[str, PathLike | None]]) -> None:
    """Refuse outputs that would clobber an input, are directories, or have no directory.

    Parameters
    ----------
    inputs : paths (None entries are skipped)
        Every file the command reads.
    outputs : (option name, path) pairs (None paths are skipped)
        Every file the command would write, with the option that names it
        (for the message, e.g. ``"-o/--output"``).
    """
    ins = [Path(p) for p in inputs if p is not None]
    seen: list[tuple[str, Path]] = []
    for opt, raw in outputs:
        if raw is None:
            continue
        out = Path(raw)
        if out.is_dir():
            raise EdvrpError(f"{opt}: {out} is a directory; give a file name")
        parent = out.parent if str(out.parent) else Path(".")
        if not parent.is_dir():
            raise EdvrpError(f"{opt}: {out}: directory {parent} does not exist")
        for inp in ins:
            if _same_file(out, inp):
                raise EdvrpError(f"{opt}: {out} is the input file {inp}; refusing to overwrite an input")
        for other_opt, other in seen:
            if _same_file(out, other):
                raise EdvrpError(f"{opt}: {out} is also the file of {other_opt}; give two different files")
        seen.append((opt, out))


def atomic_write(path: PathLike, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it to ``path``.

    The temporary keeps ``path``'s suffix (writers that pick a format by it
    still work) and is removed on every failure path; the target keeps the
    permissions a plain ``open(path, "w")`` would give.
    """
    p = Path(path)
    if p.is_dir():
        raise EdvrpError(f"{p}: is a directory; give a file name")
    parent = p.parent if str(p.parent) else Path(".")
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{p.name}.", suffix=f".tmp{p.suffix}", dir=parent)
    except OSError as exc:
        raise EdvrpError(f"{p}: cannot write file ({exc.strerror or exc})") from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, p)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise EdvrpError(f"{p}: cannot write file ({exc.strerror or exc})") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: PathLike, text: str) -> None:
    """Write a text file atomically (:func:`atomic_write`)."""
    atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


__all__ = ["check_outputs", "atomic_write", "write_text"]
