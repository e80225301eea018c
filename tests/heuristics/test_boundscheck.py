"""The kernel tests once more as plain Python, where numpy checks every index (issue 30).

Compiled, numba checks no index: a kernel that read ``length[yard]``, one
past the array, passed every test and added whatever lay in memory to a
route's work. Run uncompiled (``NUMBA_DISABLE_JIT=1``), the same tests raise
``IndexError`` at such a read. ``make test-boundscheck`` also runs them, and
the pricing's, compiled with ``NUMBA_BOUNDSCHECK=1``.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from instances import compiled

ROOT = Path(__file__).resolve().parents[2]
#: The tests of the memetic and OGA kernels (the pricing's take minutes interpreted: make test-boundscheck).
KERNEL_TESTS = ("tests/heuristics/test_memetic_kernels.py", "tests/heuristics/test_kernels.py",
                "tests/heuristics/test_interpreted.py")


@pytest.mark.slow  # 14 s; CI runs the same tests uncompiled in make test-boundscheck (.ci/run)
@pytest.mark.skipif(not compiled.AVAILABLE, reason="this run is already uncompiled")
def test_the_kernel_tests_pass_with_every_index_checked():
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *KERNEL_TESTS], cwd=ROOT,
                         env=env, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stdout[-5000:] + out.stderr[-2000:]
    assert " passed" in out.stdout.splitlines()[-1]
