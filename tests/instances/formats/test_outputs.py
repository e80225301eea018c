"""instances.formats.outputs: outputs checked before any work, written atomically, only ever a regular file."""

from __future__ import annotations

import os
import socket
import stat

import pytest

from instances.errors import EdvrpError
from instances.formats.outputs import NAME_MAX, PATH_MAX, atomic_write, check_outputs, write_text

#: a path over 80 characters is shown shortened, with its length (pytest-xdist's temporary paths are)
LENGTH = r"( \(\d+ characters\))?"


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
    fresh = tmp_path / "b.json"
    write_text(fresh, "x")
    assert fresh.stat().st_mode & 0o777 == 0o666 & ~umask


def test_a_replaced_file_keeps_its_mode(tmp_path):
    target = tmp_path / "private.json"
    target.write_text("old")
    target.chmod(0o600)
    write_text(target, "new")
    assert target.read_text() == "new" and target.stat().st_mode & 0o777 == 0o600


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


# -- only a regular file is ever replaced ------------------------------------------------------
def _special(d, what: str):
    """Make a non-regular file ``what`` in ``d``; returns its path and the S_IS* test it must still pass."""
    p = d / f"a-{what}"
    if what == "device":
        if os.geteuid() != 0:
            pytest.skip("mknod needs root")
        os.mknod(p, 0o600 | stat.S_IFCHR, os.makedev(1, 3))  # /dev/null's numbers
        return p, stat.S_ISCHR
    if what == "fifo":
        os.mkfifo(p)
        return p, stat.S_ISFIFO
    if what == "socket":
        sock = socket.socket(socket.AF_UNIX)
        try:
            sock.bind(str(p))
        except OSError:
            pytest.skip("socket path too long for AF_UNIX")
        finally:
            sock.close()
        return p, stat.S_ISSOCK
    p.mkdir()
    return p, stat.S_ISDIR


SPECIAL = {"device": "a character device", "fifo": "a FIFO", "socket": "a socket", "directory": "a directory"}


@pytest.mark.parametrize("what", SPECIAL)
@pytest.mark.parametrize("via_link", [False, True], ids=["itself", "a link to it"])
def test_a_target_that_is_not_a_regular_file_is_refused_and_left_as_it_is(tmp_path, what, via_link):
    special, still = _special(tmp_path, what)
    name = special
    if via_link:
        name = tmp_path / "link"
        os.symlink(special.name, name)
    with pytest.raises(EdvrpError, match=f"--residual: .*{name.name}.* is {SPECIAL[what]}"):
        check_outputs([], [("--residual", name)])
    # atomic_write checks again on its own (a FIFO is never opened: this would hang otherwise)
    with pytest.raises(EdvrpError, match=SPECIAL[what]):
        write_text(name, "{}")
    assert still(os.lstat(special).st_mode)
    assert not via_link or os.path.islink(name)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted({special.name, name.name})


def test_a_link_is_written_at_its_target_and_stays_a_link(tmp_path):
    (tmp_path / "sub").mkdir()
    target = tmp_path / "sub" / "real.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    os.symlink("sub/real.json", link)
    check_outputs([], [("-o/--output", link)])
    write_text(link, "new")
    assert os.path.islink(link) and os.readlink(link) == "sub/real.json"
    assert target.read_text() == "new"
    # the temporary was made beside the target, and is gone
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["real.json"]


def test_a_dangling_link_is_written_at_its_target_only_where_its_directory_exists(tmp_path):
    link = tmp_path / "link.json"
    os.symlink("fresh.json", link)
    check_outputs([], [("-o/--output", link)])
    write_text(link, "new")
    assert os.path.islink(link) and (tmp_path / "fresh.json").read_text() == "new"
    bad = tmp_path / "bad.json"
    os.symlink("nodir/x.json", bad)
    with pytest.raises(EdvrpError, match=rf"bad.json{LENGTH} .a link to .*nodir/x.json.*does not exist"):
        check_outputs([], [("-o/--output", bad)])
    with pytest.raises(EdvrpError, match="does not exist"):
        write_text(bad, "x")
    assert not (tmp_path / "nodir").exists()


def test_a_loop_of_links_is_one_clear_error(tmp_path):
    os.symlink("b", tmp_path / "a")
    os.symlink("a", tmp_path / "b")
    with pytest.raises(EdvrpError, match="-o/--output: .*a: cannot write there"):
        check_outputs([], [("-o/--output", tmp_path / "a")])


def test_over_long_names_are_refused_in_one_short_line(tmp_path):
    long_name = tmp_path / ("x" * 300 + ".json")
    with pytest.raises(EdvrpError, match="--geojson: .*file name too long") as info:
        check_outputs([], [("--geojson", long_name)])
    assert len(str(info.value)) < 200
    with pytest.raises(EdvrpError, match="file name too long"):
        write_text(long_name, "x")
    deep = tmp_path / "/".join(["d" * 200] * (PATH_MAX // 200 + 1)) / "x.json"
    with pytest.raises(EdvrpError, match="path too long"):
        check_outputs([], [("-o/--output", deep)])
    assert list(tmp_path.iterdir()) == []


def test_a_name_of_name_max_bytes_is_written(tmp_path):
    # the temporary beside it must not be longer than NAME_MAX
    target = tmp_path / ("y" * (NAME_MAX - 5) + ".json")
    check_outputs([], [("-o/--output", target)])
    write_text(target, "ok")
    assert target.read_text() == "ok" and len(list(tmp_path.iterdir())) == 1


def test_a_target_that_becomes_a_fifo_while_writing_is_left_as_it_is(tmp_path):
    target = tmp_path / "out.json"

    def swap(tmp):
        tmp.write_text("new")
        os.mkfifo(target)  # another process put a FIFO there meanwhile

    with pytest.raises(EdvrpError, match=rf"out.json{LENGTH}: became a FIFO"):
        atomic_write(target, swap)
    assert stat.S_ISFIFO(os.lstat(target).st_mode)
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_a_target_that_becomes_a_link_while_writing_is_left_as_it_is(tmp_path):
    target = tmp_path / "out.json"
    (tmp_path / "other.json").write_text("other")

    def swap(tmp):
        tmp.write_text("new")
        os.symlink("other.json", target)

    with pytest.raises(EdvrpError, match="became a symbolic link"):
        atomic_write(target, swap)
    assert os.path.islink(target) and (tmp_path / "other.json").read_text() == "other"


# -- "-" is standard output, where a command writes one file ---------------------------------------
def test_stdout_is_taken_only_where_the_caller_allows_it(tmp_path):
    check_outputs([], [("-o/--output", "-")], stdout=True)
    with pytest.raises(EdvrpError, match="-o/--output: '-' .standard output. is not taken here: two files"):
        check_outputs([], [("-o/--output", "-")], not_stdout="two files")
    with pytest.raises(EdvrpError, match="--geojson: '-' is also the file of -o/--output"):
        check_outputs([], [("-o/--output", "-"), ("--geojson", "-")], stdout=True)


def test_write_text_to_stdout_writes_the_whole_file_there_and_no_file(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    write_text("-", '{"a": 1}\n')
    assert capsys.readouterr().out == '{"a": 1}\n'
    assert list(tmp_path.iterdir()) == []

    def boom(tmp):
        tmp.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write("-", boom)
    assert capsys.readouterr().out == ""  # nothing of a half-written file reaches standard output
