"""Experiments only: campaign infrastructure, studies and benchmarks.

* :mod:`reports.campaign` -- runner, progress, provenance, tables;
* :mod:`reports.studies` -- the campaigns behind the committed reports;
* :mod:`reports.benchmarks` -- speed and quality benchmarks.

The committed outputs (CSV, the source, and the markdown generated from it)
sit in this folder, :data:`REPORTS_DIR`.
"""

from __future__ import annotations

from pathlib import Path

#: The folder of the committed reports (CSV and markdown).
REPORTS_DIR = Path(__file__).resolve().parent
#: The repository root.
ROOT = REPORTS_DIR.parent
