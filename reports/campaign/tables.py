"""Markdown tables generated from campaign rows (the CSV is the source, markdown derived).

Report scripts read their rows (from :func:`reports.campaign.run_campaign` or
:func:`reports.campaign.read_rows`), aggregate them, and render the result with
:func:`markdown_table`, so a table can always be regenerated from the committed CSV.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from numbers import Integral, Real
from pathlib import Path
from typing import Any

from instances.errors import EdvrpError

__all__ = ["markdown_table", "format_value"]

Column = str | tuple[str, str]


def format_value(value: Any, floatfmt: str = ".3g", missing: str = "") -> str:
    """One cell: ``missing`` for None/NaN, ints as ints, other reals with ``floatfmt``.

    Booleans print as ``yes``/``no``; ``|`` in text is escaped so it cannot split a cell.
    """
    if value is None:
        return missing
    if hasattr(value, "item") and getattr(value, "ndim", None) == 0:
        value = value.item()  # numpy scalar
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, Integral):
        return str(int(value))
    if isinstance(value, Real):
        v = float(value)
        if math.isnan(v):
            return missing
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return format(v, floatfmt)
    return " ".join(str(value).split()).replace("|", "\\|")


def _is_number(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool) or (
        hasattr(value, "dtype") and getattr(value.dtype, "kind", "") in "iuf"
    )


def markdown_table(
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[Column],
    floatfmt: str | Mapping[str, str] = ".3g",
    missing: str = "",
) -> str:
    r"""A GitHub-flavoured markdown table of ``rows``.

    Parameters
    ----------
    rows
        Row dicts (e.g. from a campaign CSV, or aggregated from it).
    columns
        Column names, or ``(name, title)`` pairs to print a different header.
    floatfmt
        Format spec for non-integer numbers (``".3f"``, ``".1%"``...), or a mapping from
        column name to spec (columns not in it use ``".3g"``).
    missing
        Text for missing, None and NaN cells.

    Returns
    -------
    str
        The table, one line per row plus header and rule, ending in a newline. Columns
        whose cells are all numbers are right-aligned; cells are padded so the raw text
        lines up too.
    """
    if isinstance(columns, str) or not columns:
        raise EdvrpError("columns: give a non-empty list of column names")
    names: list[str] = []
    titles: list[str] = []
    for c in columns:
        if isinstance(c, tuple):
            if len(c) != 2:
                raise EdvrpError(f"columns: {c!r} must be a name or a (name, title) pair")
            names.append(str(c[0]))
            titles.append(str(c[1]).replace("|", "\\|"))
        else:
            names.append(str(c))
            titles.append(str(c).replace("|", "\\|"))
    if isinstance(floatfmt, str):
        fmts = {n: floatfmt for n in names}
    else:
        fmts = {n: floatfmt.get(n, ".3g") for n in names}
    for n, f in fmts.items():
        try:
            format(1.5, f)
        except (ValueError, TypeError):
            raise EdvrpError(f"floatfmt: {f!r} for column {n!r} is not a float format spec") from None

    cells = [[format_value(r.get(n), fmts[n], missing) for n in names] for r in rows]
    numeric = [
        any(r.get(n) is not None for r in rows)
        and all(r.get(n) is None or _is_number(r.get(n)) for r in rows)
        for n in names
    ]
    widths = [max([len(t), 3] + [len(row[j]) for row in cells]) for j, t in enumerate(titles)]

    def line(parts: Sequence[str]) -> str:
        padded = [p.rjust(w) if num else p.ljust(w) for p, w, num in zip(parts, widths, numeric)]
        return "| " + " | ".join(padded) + " |"

    rule = "| " + " | ".join(("-" * (w - 1) + ":") if num else ("-" * w) for w, num in zip(widths, numeric)) + " |"
    out = [line(titles), rule] + [line(row) for row in cells]
    return "\n".join(out) + "\n"


def publish(markdown: str, md_path: str | Path, csv_path: str | Path) -> int:
    """Write a report's markdown (generated from its CSV), echo it, and return exit code 0."""
    Path(md_path).write_text(markdown, encoding="utf-8")
    print(markdown)
    print(f"wrote {md_path} and {csv_path}")
    return 0


def append_row(path: str | Path, row: dict[str, Any], columns: Sequence[str]) -> None:
    """Append one row to a CSV with fixed ``columns`` (the header first when the file is new; None = empty)."""
    import csv

    path = Path(path)
    new = not path.exists()
    with open(path, "a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(columns))
        if new:
            w.writeheader()
        w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in columns})


def read_typed_rows(path: str | Path, ints: Sequence[str] = (), floats: Sequence[str] = ()) -> list[dict[str, Any]]:
    """The rows of a benchmark CSV with the named columns parsed (empty cells -> None); [] without a file."""
    import csv

    path = Path(path)
    if not path.exists():
        return []

    def parse(kind: type, x: str | None) -> Any:
        return None if x in ("", None, "None") else kind(x)

    out = []
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            for k in ints:
                r[k] = parse(int, r.get(k))
            for k in floats:
                r[k] = parse(float, r.get(k))
            out.append(r)
    return out


def read_text_rows(path: str | Path) -> list[dict[str, str]]:
    """The rows of a CSV file as strings ([] when the file does not exist yet)."""
    path = Path(path)
    if not path.exists():
        return []
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def read_notes(path: str | Path) -> list[str]:
    """The lines of a markdown notes file kept beside a report's CSVs ([] when there is none).

    Run narratives (what was run, with which commit, what was tried) are written by hand in
    markdown, not stored in Python; a report embeds them as they are.
    """
    path = Path(path)
    return path.read_text(encoding="utf-8").rstrip("\n").split("\n") if path.exists() else []


def optional_float(x: str | None) -> float | None:
    """A CSV cell as a float; None for an empty cell or "None"."""
    return None if x in (None, "", "None") else float(x)

