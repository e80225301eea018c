"""Which code produced a campaign row: the git commit of the solver packages.

:func:`code_version` is ``"<short sha>"``, with ``+dirty`` when ``instances/``,
``heuristics/`` or ``models/`` differ from that commit (uncommitted changes), or
``None`` outside a git checkout. Report scripts put it in every row so a table
says which code its numbers come from, also after a resumed run.
"""

from __future__ import annotations

import functools
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOLVER_DIRS = ("instances", "heuristics", "models")

__all__ = ["code_version"]


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


@functools.lru_cache(maxsize=1)
def code_version() -> str | None:
    """Short commit of HEAD, ``+dirty`` when the solver packages have uncommitted changes."""
    sha = _git("rev-parse", "--short", "HEAD")
    if sha is None:
        return None
    dirty = _git("status", "--porcelain", "--untracked-files=no", "--", *SOLVER_DIRS)
    return sha + ("+dirty" if dirty else "")
