"""reports.campaign.provenance: the commit recorded with campaign rows."""

from __future__ import annotations

import subprocess

import pytest

from reports.campaign.provenance import ROOT, code_version


def test_code_version_is_head():
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    v = code_version()
    assert v in (head, head + "+dirty")
