"""instances.outputs: outputs checked before any work, written atomically, never over an input."""

from __future__ import annotations

import os

import pytest

from instances.errors import EdvrpError
from instances.outputs import atomic_write, check_outputs, write_text


def test_an_output_equal_to_an_input_is_refused_by_path_and_by_inode(tmp_path):
    src = tmp_path / "farm.json"
    src.write_text("{}")
    link = tmp_path / "alias.json"
    os.symlink(src, link)
    for same in (src, tmp_path / "." / "farm.json", link):
        with pytest.raises(EdvrpError, match="refusing to overwrite an input"):
            check_outputs([src], [("-o/--output", same)])
    assert src.read_text() == "{}"


def test_a_directory_or_a_missing_directory_is_refused(tmp_path):
    with pytest.raises(EdvrpError, match="is a directory"):
        check_outputs([], [("-o/--output", tmp_path)])
    with pytest.raises(EdvrpError, match="does not exist"):
        check_outputs([], [("--geojson", tmp_path / "nodir" / "x.geojson")])


def test_two_outputs_must_differ_and_all_are_checked_before_any_is_written(tmp_path):
    out = tmp_path / "m.json"
    with pytest.raises(EdvrpError, match="also the file of -o/--output"):
        check_outputs([], [("-o/--output", out), ("--geojson", out)])
    with pytest.raises(EdvrpError, match="--geojson"):
        check_outputs([], [("-o/--output", out), ("--geojson", tmp_path / "nodir" / "x.geojson")])
    assert not out.exists()
    check_outputs([tmp_path / "in.json", None], [("-o/--output", out), ("--geojson", None)])  # fine


def test_atomic_write_replaces_the_target_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "a.json"
    target.write_text("old")
    write_text(target, "new")
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]
    mode = target.stat().st_mode & 0o777
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask  # as a plain open() would give, not mkstemp's 0600


def test_a_failing_writer_leaves_the_target_and_the_directory_as_they_were(tmp_path):
    target = tmp_path / "a.json"
    target.write_text("old")

    def boom(tmp):
        tmp.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, boom)
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]


def test_the_temporary_keeps_the_suffix_for_format_by_suffix_writers(tmp_path):
    seen = []
    atomic_write(tmp_path / "fig.svg", lambda tmp: (seen.append(tmp.suffix), tmp.write_text("<svg/>")))
    assert seen == [".svg"]
    assert (tmp_path / "fig.svg").read_text() == "<svg/>"


def test_writing_into_a_directory_that_is_not_writable_is_one_clear_error(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root may write anywhere")
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o500)
    try:
        with pytest.raises(EdvrpError, match="cannot write file"):
            write_text(d / "x.json", "{}")
    finally:
        d.chmod(0o700)
