"""``edvrp import carp``: writes edvrp-matrix/1; bad input -> one stderr line, exit 2, no file."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from edvrp.cli import main
from instances.io import load_instance, read_json
from instances.readers.carp import read_carp

DATA = Path(__file__).resolve().parents[1] / "data" / "carp"


def test_import_carp_writes_matrix(tmp_path: Path, capsys) -> None:
    out = tmp_path / "gdb1.json"
    assert main(["import", "carp", str(DATA / "gdb1.dat"), "--machines", "3", "-o", str(out)]) == 0
    assert "22 lines" in capsys.readouterr().out
    raw = read_json(out)
    assert raw["format"] == "edvrp-matrix/1" and raw["passable_lines"] is True
    inst = load_instance(out)
    assert inst.n_machines == 3 and inst.n_lines == 22
    np.testing.assert_array_equal(inst.distance, read_carp(DATA / "gdb1.dat").distance)


def test_import_carp_speed_options(tmp_path: Path) -> None:
    out = tmp_path / "k.json"
    assert main(["import", "carp", str(DATA / "kshs1.dat"), "--work-speed", "2", "--idle-fuel", "0.5",
                 "-o", str(out)]) == 0
    m = load_instance(out).machines[0]
    assert (m.work_speed, m.idle_speed, m.work_fuel, m.idle_fuel) == (2.0, 1.0, 1.0, 0.5)


def test_import_carp_bad_file(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.dat"
    bad.write_text((DATA / "gdb1.dat").read_text().replace("DEPOSITO :   1", "DEPOSITO :   99"))
    out = tmp_path / "x.json"
    assert main(["import", "carp", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.dat:33: DEPOSITO 99 is not a vertex 1..12" in err[0]
    assert not out.exists()


def test_import_needs_a_format(capsys) -> None:
    try:
        main(["import"])
    except SystemExit as exc:
        assert exc.code == 2
    else:
        raise AssertionError("argparse should exit")
    assert "FORMAT" in capsys.readouterr().err
