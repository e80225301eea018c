"""Markdown tables from campaign rows."""

from __future__ import annotations

import numpy as np
import pytest

from instances.errors import EdvrpError
from reports.campaign.tables import format_value, markdown_table


def test_markdown_table_formats_aligns_and_escapes():
    rows = [
        {"method": "oga", "farms": 30, "gap": 0.01234, "optimal": True},
        {"method": "a|b", "farms": np.int64(7), "gap": np.float64(0.5), "optimal": False},
        {"method": "rand", "farms": 3, "gap": None},
    ]
    text = markdown_table(rows, ["method", ("farms", "n"), ("gap", "mean gap"), "optimal"], floatfmt={"gap": ".2%"})
    assert text == (
        "| method |   n | mean gap | optimal |\n"
        "| ------ | --: | -------: | ------- |\n"
        "| oga    |  30 |    1.23% | yes     |\n"
        "| a\\|b   |   7 |   50.00% | no      |\n"
        "| rand   |   3 |          |         |\n"
    )


def test_float_format_and_missing_values():
    assert format_value(2.0 / 3.0, ".3f") == "0.667"
    assert format_value(float("nan"), missing="-") == "-"
    assert format_value(float("inf")) == "inf"
    assert format_value(12) == "12" and format_value("two\nlines") == "two lines"
    rows = [{"v": 1.23456}, {"v": float("nan")}]
    assert markdown_table(rows, ["v"], ".2f", missing="n/a").splitlines()[2:] == ["| 1.23 |", "|  n/a |"]


def test_bad_columns_or_format_are_edvrp_errors():
    with pytest.raises(EdvrpError, match="columns"):
        markdown_table([{"a": 1}], [])
    with pytest.raises(EdvrpError, match="floatfmt"):
        markdown_table([{"a": 1.0}], ["a"], floatfmt="%d")


def test_run_notes_are_markdown_beside_the_csvs(tmp_path):
    from reports.campaign.tables import read_notes

    assert read_notes(tmp_path / "none.md") == []
    (tmp_path / "n.md").write_text("Runs:\n\n- one `python -m x`\n")
    assert read_notes(tmp_path / "n.md") == ["Runs:", "", "- one `python -m x`"]


def test_the_committed_reports_embed_their_notes_files():
    from reports import REPORTS_DIR

    for name in ("bench_makespan", "bench_mip"):
        notes = (REPORTS_DIR / f"{name}_notes.md").read_text().strip()
        assert notes in (REPORTS_DIR / f"{name}.md").read_text(), name
