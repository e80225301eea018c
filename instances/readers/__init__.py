"""Readers for external instance formats (each returns an :class:`~instances.instance.Instance`).

* :mod:`instances.readers.carp` -- CARPLIB ``.dat`` arc-routing files (gdb, kshs, Beullens).
"""

from __future__ import annotations

from instances.readers.carp import CarpData, load_carp, parse_carp, read_carp, unit_machines

__all__ = ["CarpData", "load_carp", "parse_carp", "read_carp", "unit_machines"]
