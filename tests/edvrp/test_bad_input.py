"""Red team: every command x every class of bad input is refused the same way.

Each case runs the CLI in-process (``edvrp.cli.main``) in a fresh directory holding good inputs
plus one bad one and asserts what the README promises: exit code 2, exactly one line on stderr
that names the bad file (and the field, or the option), no traceback, no warning logged, no new
file in the directory and every input byte-identical afterwards.

The table is the product of

* ``SLOTS``: every command with every input it reads (instance, plan, GeoJSON, CARPLIB file),
  as an argv template that is cheap when the input is good (``--method brute``, tiny farms);
* the bad-input classes: ``BAD_FILES`` (any JSON input: missing, a directory, empty, malformed,
  not UTF-8, not an object, nested 100 000 deep, nested 100 deep in one field; the ``edvrp-matrix/2``
  kind ``matrix2`` shares the matrix loader, so its number and shape classes are enough),
  not UTF-8, not an object, nested 100 000 deep, nested 100 deep in one field),
  ``BAD_FIELDS`` x ``VALUES`` (one number of a file replaced by 10**400, a 5000-digit integer,
  1e308, "2.5", true, NaN, Infinity, null, -1, 1e8), ``BAD_SHAPES`` (duplicate machine names,
  too many lines), ``BAD_CARP`` (text edits of a CARPLIB file) and ``BAD_OPTIONS``;
* for outputs, ``OUTPUT_TARGETS`` (every output option of every command) x ``SPECIAL_OUTPUTS``
  (a character device made with mknod when root, a FIFO, a socket, a directory, links to an
  input, a device, a FIFO or into a missing directory, a 300-character name): each refused
  with the target left as it was (``snapshot`` records links and special files without
  opening them); a link to a file is written at its target, and ``-`` is standard output
  where a run writes one file (``STDOUT_TARGETS``, ``DASH_REFUSED``).

To add a class, add a row to one of those lists; to add a command or an input, add a
:class:`Slot`. :func:`assert_refused` is the one check, for any argv (output classes too).
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import socket
import stat
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from edvrp.cli import main
from instances.formats.io import save_instance, save_matrix, save_solution
from instances.generate.generator import generate_instance
from instances.generate.random_matrix import random_matrix_instance
from instances.solution import Solution
from tests.helpers import Drawer, collection, rectangle

ROOT = Path(__file__).resolve().parents[2]
CARP = ROOT / "tests" / "data" / "carp" / "gdb1.dat"
BAD = "__BAD__"  # placeholder replaced by the raw JSON text of a bad value

# good inputs, all with 4 lines so that one plan fits the matrix and the farm; the farm has a yard where
# machine M1 starts and ends at 5 s, the matrix2 file (edvrp-matrix/2) two yards, ready times and line ids
GOOD = {"matrix": "m.json", "farm": "f.json", "solution": "s.json", "geojson": "g.geojson", "carp": "c.dat",
        "matrix2": "m2.json"}
# the bad input of each kind is written under this name (the message must name it)
BAD_NAME = {"matrix": "bad.json", "farm": "bad.json", "solution": "badplan.json", "geojson": "bad.geojson",
            "carp": "bad.dat", "matrix2": "bad.json"}
# a residual of the good farm and plan at 1 s and a plan of it (render --replan)
REPLAN = {"residual": "r0.json", "new": "s0.json", "at": "1"}


def _geojson() -> dict:
    draw = Drawer(metric=True)
    yard = draw.depot((200, 100))
    yard["properties"] = {"role": "yard", "name": "barn", "machines": ["M2"]}
    return collection(draw.field(rectangle(0, 0, 200, 100), name="strip", swath_angle_deg=0.0),
                      draw.depot((0, 0)), yard)


def _good_farm():
    from instances.formats.farmio import instance_from_farm_dict, instance_to_farm_dict

    d = instance_to_farm_dict(generate_instance(lines=4, machines=2, seed=1))
    x, y = d["fields"][0]["outline"][2]
    d["yards"] = [{"name": "barn", "point": [x + 10.0, y + 10.0]}]
    d["machines"][0].update(start="barn", end="barn", ready_s=5.0)
    return instance_from_farm_dict(d, "f.json")


@pytest.fixture(scope="module")
def good_dir(tmp_path_factory) -> Path:
    from instances.plans.residual import carry_over, residual_instance, simulate

    d = tmp_path_factory.mktemp("good")
    save_matrix(random_matrix_instance(np.random.default_rng(3), 4, 2, name="m"), d / GOOD["matrix"])
    farm = _good_farm()
    save_instance(farm, d / GOOD["farm"])
    plan = Solution([[(1, 0), (2, 1)], [(3, 0), (4, 1)]])
    save_solution(plan, d / GOOD["solution"])
    (d / GOOD["geojson"]).write_text(json.dumps(_geojson()))
    shutil.copy(CARP, d / GOOD["carp"])
    m2 = random_matrix_instance(np.random.default_rng(4), 4, 2, name="m2", yards=2, ready=50.0)
    from instances.instance import Instance

    m2 = Instance(m2.name, m2.line_length, m2.distance, m2.machines, line_ids=[11, 12, 13, 14])
    save_matrix(m2, d / GOOD["matrix2"])
    snap = simulate(farm, plan, float(REPLAN["at"]))
    res = residual_instance(farm, snap)
    save_matrix(res.instance, d / REPLAN["residual"])
    save_solution(carry_over(farm, snap, res), d / REPLAN["new"])
    return d


@pytest.fixture
def work(tmp_path, good_dir, monkeypatch) -> Path:
    monkeypatch.chdir(tmp_path)  # argv names files relative to the work directory
    for name in [*GOOD.values(), REPLAN["residual"], REPLAN["new"]]:
        shutil.copy(good_dir / name, tmp_path / name)
    return tmp_path


# -- the one check ------------------------------------------------------------------
def _entry(p: Path) -> bytes | tuple | None:
    st = p.lstat()
    if stat.S_ISLNK(st.st_mode):  # a link replaced by a regular file shows, and its target is not read
        return ("link", os.readlink(p))
    if stat.S_ISDIR(st.st_mode):
        return None
    if stat.S_ISREG(st.st_mode):
        return p.read_bytes()
    return ("special", stat.S_IFMT(st.st_mode), st.st_rdev)  # a FIFO is never opened: it would block


def snapshot(d: Path) -> dict[str, bytes | tuple | None]:
    """Every entry under ``d``: file bytes, None for a directory, the kind of a link, device, FIFO or socket."""
    return {str(p.relative_to(d)): _entry(p) for p in sorted(d.rglob("*"))}


def run(capsys, argv: list[str]) -> tuple[int, str, str]:
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse usage errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def assert_refused(capsys, caplog, d: Path, argv: list[str], names: list[str]) -> str:
    """Exit 2, one stderr line containing every string of ``names``, nothing written or changed."""
    before = snapshot(d)
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        code, out, err = run(capsys, argv)
    lines = err.strip().splitlines()
    assert code == 2, (argv, code, out, err[-2000:])
    assert "Traceback" not in err, err[-2000:]
    assert len(lines) == 1, err[-2000:]
    assert lines[0].startswith("edvrp"), lines[0]
    assert len(lines[0]) < 400, lines[0]
    for s in names:
        assert s in lines[0], (s, lines[0])
    assert not [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    assert snapshot(d) == before, "files were written or changed"
    return lines[0]


# -- commands and their inputs --------------------------------------------------------
@dataclass(frozen=True)
class Slot:
    """One input of one command: ``argv(files)`` with ``files[kind]`` the bad file."""

    name: str
    kinds: tuple[str, ...]  # the kinds of file this input takes
    argv: Callable[[dict[str, str]], list[str]]


def _inst(f: dict[str, str]) -> str:
    return f.get("matrix") or f.get("farm") or f.get("matrix2") or GOOD["matrix"]


def _farm(f: dict[str, str]) -> str:
    return f.get("farm", GOOD["farm"])


def _plan(f: dict[str, str]) -> str:
    return f.get("solution", GOOD["solution"])


INSTANCE = ("matrix", "farm")
INSTANCE2 = ("matrix", "farm", "matrix2")  # the commands that also take the edvrp-matrix/2 kind in the table
SLOTS = [
    Slot("export", INSTANCE, lambda f: ["export", _inst(f), "-o", "out.json"]),
    Slot("export-geojson", ("farm",), lambda f: ["export", _farm(f), "--geojson", "out.geojson"]),
    Slot("evaluate", INSTANCE2, lambda f: ["evaluate", _inst(f), GOOD["solution"]]),
    Slot("solve", INSTANCE2, lambda f: ["solve", _inst(f), "--method", "brute", "--objective", "s",
                                        "-o", "out.json"]),
    Slot("solve-rand", INSTANCE, lambda f: ["solve", _inst(f), "--method", "rand", "--plans", "10",
                                            "--objective", "t", "-o", "out.json"]),
    # huge distances once crashed routing and made the MIP and brute force misreport; now refused on load
    Slot("solve-mip", INSTANCE, lambda f: ["solve", _inst(f), "--method", "mip", "--objective", "t",
                                           "--time-limit", "2", "-o", "out.json"]),
    Slot("solve-routing", INSTANCE, lambda f: ["solve", _inst(f), "--method", "routing", "--objective", "s",
                                               "--time-limit", "1", "-o", "out.json"]),
    Slot("certify", INSTANCE, lambda f: ["certify", _inst(f), "--objective", "s", "--time-limit", "2",
                                         "-o", "out.json"]),
    Slot("render", ("farm",), lambda f: ["render", _farm(f), "-o", "out.png"]),
    Slot("export-geojson plan", ("solution",), lambda f: ["export", GOOD["farm"], _plan(f),
                                                          "--geojson", "out.geojson"]),
    Slot("evaluate plan", ("solution",), lambda f: ["evaluate", GOOD["matrix"], _plan(f)]),
    Slot("solve warm start", ("solution",), lambda f: ["solve", GOOD["farm"], "--method", "oga", "--population", "6",
                                                       "--generations", "2", "--objective", "t",
                                                       "--warm-start", _plan(f), "-o", "out.json"]),
    Slot("render plan", ("solution",), lambda f: ["render", GOOD["farm"], _plan(f), "-o", "out.png"]),
    Slot("import geojson", ("geojson",), lambda f: ["import", "geojson", f["geojson"], "--swath-width", "12",
                                                    "--metric", "-o", "out.json"]),
    Slot("import carp", ("carp",), lambda f: ["import", "carp", f["carp"], "--machines", "2", "-o", "out.json"]),
    # -o before --residual: the output classes below replace the first output option
    Slot("replan", INSTANCE2 + ("solution",), lambda f: [
        "replan", _inst(f), _plan(f), "--at", REPLAN["at"], "--objective", "t", "--method", "brute", "-o", "out.json",
        "--residual", "res.json"]),
]
JSON_KINDS = ("matrix", "farm", "solution", "geojson", "matrix2")


def _slots_for(kind: str) -> list[Slot]:
    return [s for s in SLOTS if kind in s.kinds]


@pytest.mark.parametrize("slot,kind", [pytest.param(s, k, id=f"{s.name}:{k}") for s in SLOTS for k in s.kinds])
def test_every_slot_accepts_its_good_input(capsys, work, slot, kind):
    """The table is honest: each argv runs (exit 0) on the good input, so a refusal is the bad input's."""
    code, out, err = run(capsys, slot.argv({kind: GOOD[kind]}))
    assert code == 0, (slot.name, kind, err[-2000:])


# -- bad files (any JSON input) ---------------------------------------------------------
def _deep_field(base: str) -> str:
    d = json.loads(base)
    d["note"] = json.loads("[" * 100 + "]" * 100)
    return json.dumps(d)


BAD_FILES: list[tuple[str, Callable[[str], str | bytes | None], str]] = [
    # (class, good file text -> bad content (None: missing, "/": a directory), message part)
    ("missing", lambda base: None, "cannot read file"),
    ("a directory", lambda base: "/", "cannot read file"),
    ("empty", lambda base: "", "malformed JSON"),
    ("malformed", lambda base: base[: len(base) // 2], "malformed JSON"),
    ("not UTF-8", lambda base: b"\xff\xfe{\x81}", "not a UTF-8 text file"),
    ("not an object", lambda base: "[1, 2]", "expected"),
    ("nested 100000 deep", lambda base: "[" * 100_000 + "]" * 100_000, "nested"),
    ("nested 100 deep in a field", _deep_field, "nested"),
]


def _write_bad(d: Path, kind: str, content: str | bytes | None) -> str:
    path = d / BAD_NAME[kind]
    if content == "/":
        path.mkdir()
    elif isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    return path.name


FILE_CASES = [pytest.param(slot, kind, cls, make, msg, id=f"{slot.name}:{kind}:{cls}")
              for kind in JSON_KINDS for slot in _slots_for(kind) for cls, make, msg in BAD_FILES
              # one instance kind is enough here (they share the reader)
              if not (kind in ("farm", "matrix2") and "matrix" in slot.kinds)]


@pytest.mark.parametrize("slot,kind,cls,make,msg", FILE_CASES)
def test_bad_file(capsys, caplog, work, slot, kind, cls, make, msg):
    name = _write_bad(work, kind, make((work / GOOD[kind]).read_text()))
    assert_refused(capsys, caplog, work, slot.argv({kind: name}), [name, msg])


# -- one bad number in a file -------------------------------------------------------------
VALUES = {
    "10**400": "1" + "0" * 400,
    "5000 digits": "9" * 5000,
    "1e308": "1e308",
    "string 2.5": '"2.5"',
    "true": "true",
    "NaN": "NaN",
    "-Infinity": "-Infinity",
    "null": "null",
    "-1": "-1",
    "1e8": "1e8",
}


@dataclass(frozen=True)
class Field:
    kind: str
    path: tuple  # keys into the good file's JSON
    label: str  # what the message must name
    accepts: tuple[str, ...] = ()  # values of VALUES that are legitimate here


BAD_FIELDS = [
    Field("matrix", ("distance", 1, 2, 0, 1), "distance[1][2][0][1]"),
    Field("matrix", ("line_length", 2), "line_length"),
    Field("matrix", ("machines", 0, "work_speed"), "work_speed"),
    Field("matrix", ("machines", 1, "idle_fuel"), "idle_fuel"),
    Field("matrix", ("line_field", 1), "line_field", accepts=("-1", "1e8")),
    Field("farm", ("fields", 0, "outline", 1, 0), "fields[0].outline[1]", accepts=("-1",)),
    Field("farm", ("depot", 1), "depot", accepts=("-1",)),
    Field("farm", ("swath_width",), "swath_width"),
    Field("farm", ("headland",), "headland", accepts=("null",)),
    Field("farm", ("fields", 0, "angle"), "fields[0].angle", accepts=("null", "-1")),
    Field("farm", ("machines", 1, "idle_speed"), "idle_speed"),
    Field("farm", ("machines", 0, "work_fuel"), "work_fuel"),
    Field("solution", ("routes", 0, 1, 0), "line"),
    Field("solution", ("routes", 1, 0, 1), "entrance"),
    Field("geojson", ("features", 0, "geometry", "coordinates", 0, 1, 0), "features[0]", accepts=("-1",)),
    Field("geojson", ("features", 1, "geometry", "coordinates", 1), "features[1]", accepts=("-1",)),
    Field("geojson", ("features", 0, "properties", "swath_angle_deg"), "swath_angle_deg", accepts=("null", "-1")),
    # where the machines are (issue 15)
    Field("matrix2", ("machines", 0, "start"), "start"),
    Field("matrix2", ("machines", 1, "end"), "end"),
    Field("matrix2", ("machines", 0, "ready_s"), "ready_s", accepts=("1e8",)),
    Field("matrix2", ("line_ids", 2), "line_ids", accepts=("1e8",)),
    Field("matrix2", ("distance", 5, 1, 0, 1), "distance[5][1][0][1]"),
    Field("farm", ("yards", 0, "point", 0), "yards[0].point[0]", accepts=("-1",)),
    Field("farm", ("machines", 1, "ready_s"), "ready_s", accepts=("1e8",)),
    Field("geojson", ("features", 2, "geometry", "coordinates", 0), "features[2]", accepts=("-1",)),
]


def _replace(base_text: str, path: tuple, raw: str) -> str:
    d = json.loads(base_text)
    t = d
    for k in path[:-1]:
        t = t[k]
    t[path[-1]] = BAD
    return json.dumps(d).replace(f'"{BAD}"', raw)


FIELD_CASES = [pytest.param(slot, f, vname, id=f"{slot.name}:{f.kind}:{f.label}={vname}")
               for f in BAD_FIELDS for slot in _slots_for(f.kind) for vname in VALUES if vname not in f.accepts]


@pytest.mark.parametrize("slot,field,vname", FIELD_CASES)
def test_bad_number(capsys, caplog, work, slot, field, vname):
    text = _replace((work / GOOD[field.kind]).read_text(), field.path, VALUES[vname])
    name = _write_bad(work, field.kind, text)
    assert_refused(capsys, caplog, work, slot.argv({field.kind: name}), [name, field.label])


# -- bad shapes: well-formed numbers, wrong content ------------------------------------------------
def _dup_names(text: str, name: str = "tractor") -> str:
    d = json.loads(text)
    d["machines"][1]["name"] = d["machines"][0]["name"] = name
    return json.dumps(d)


def _many_lines(text: str) -> str:
    d = json.loads(text)
    d["fields"][0]["outline"] = [[0, 0], [1000, 0], [1000, 1000], [0, 1000]]
    d["depot"], d["swath_width"], d["headland"] = [0, 0], 0.1, 1.0  # ~10 000 lines
    return json.dumps(d)


def _big_fleet(text: str) -> str:
    d = json.loads(text)
    d["machines"] = [dict(d["machines"][0], name=f"M{k}") for k in range(3)] + [{"name": 5, **{
        p: 1.0 for p in ("work_speed", "idle_speed", "work_fuel", "idle_fuel")}}]
    return json.dumps(d)


def _edit(path: tuple, value) -> Callable[[str], str]:
    """Set one member (raw JSON text when ``value`` is a str starting with '='), keep the rest."""
    def make(text: str) -> str:
        return _replace(text, path, value[1:]) if isinstance(value, str) and value.startswith("=") else \
            _replace(text, path, json.dumps(value))
    return make


LONG = "x" * 1_000_000  # a 1 MB string must not become a 1 MB message
BAD_SHAPES = [
    ("matrix", "duplicate machine names", _dup_names, "'tractor'"),
    ("farm", "duplicate machine names", _dup_names, "'tractor'"),
    ("farm", "10 000 lines", _many_lines, "lines"),
    ("farm", "swath 1e-320 m", _edit(("swath_width",), 1e-320), "swath_width"),
    ("matrix", "machine name not a string", _big_fleet, "machines[3]"),
    ("matrix", "1 MB work_speed string", _edit(("machines", 0, "work_speed"), LONG), "work_speed"),
    ("farm", "duplicate 1 MB machine names", lambda text: _dup_names(text, LONG), "machines[1]"),
    ("matrix", "1 MB format tag", _edit(("format",), LONG), "format"),
    ("matrix", "passable_lines not a bool", _edit(("passable_lines",), "yes"), "passable_lines"),
    ("farm", "1 MB pieces", _edit(("pieces",), LONG), "pieces"),
    ("farm", "crs offset 10**400", _edit(("crs",), '={"epsg": 32632, "offset": [1' + "0" * 400 + ", 0]}"),
     "crs.offset[0]"),
    ("farm", "crs epsg 'x'", _edit(("crs",), {"epsg": "x", "offset": [0, 0]}), "crs.epsg"),
    ("solution", "a step of 3 numbers", _edit(("routes", 0, 0), [1, 0, 1]), "routes[0][0]"),
    ("solution", "routes 10**400", _edit(("routes",), "=1" + "0" * 400), "routes"),
    ("geojson", "1 MB role", _edit(("features", 0, "properties", "role"), LONG), "role"),
    ("geojson", "1 MB type", _edit(("type",), LONG), "type"),
    ("geojson", "1 MB geometry type", _edit(("features", 0, "geometry", "type"), LONG), "geometry type"),
    # where the machines are (issue 15)
    ("matrix2", "a start that is a line node", _edit(("machines", 0, "start"), 2), "machines[0]: start = 2 is line 2"),
    ("matrix2", "an end beyond the yards", _edit(("machines", 1, "end"), 9), "machines[1]: end = 9 is node 9"),
    ("matrix2", "a yard that is two points", _edit(("distance", 6, 2, 0, 1), 3.0), "distance[6]: yard 6's"),
    ("matrix2", "line_ids twice the same", _edit(("line_ids", 1), 11), "line_ids: 11 appears twice"),
    ("matrix2", "line_ids 0", _edit(("line_ids", 0), 0), "line_ids: 0 is not a line id"),
    ("matrix2", "tagged edvrp-matrix/1", _edit(("format",), "edvrp-matrix/1"), "needs format 'edvrp-matrix/2'"),
    ("matrix2", "a 1 MB start string", _edit(("machines", 0, "start"), LONG), "start"),
    ("farm", "a machine at an unknown yard", _edit(("machines", 0, "start"), "nowhere"),
     "machines[0].start = 'nowhere' is not a yard name"),
    ("farm", "a yard called depot", _edit(("yards", 0, "name"), "depot"), "yards[0].name = 'depot' is reserved"),
    ("farm", "yards not a list", _edit(("yards",), 5), "'yards' must be a list"),
    ("farm", "a 1 MB yard name", _edit(("yards", 0, "name"), LONG), "yards[0].name"),
    ("geojson", "a yard without a name", _edit(("features", 2, "properties", "name"), None), "features[2] (yard)"),
    ("geojson", "a yard for an unknown machine", _edit(("features", 2, "properties", "machines"), ["M9"]),
     "'M9' is not a machine"),
]
SHAPE_CASES = [pytest.param(slot, kind, make, msg, id=f"{slot.name}:{kind}:{cls}")
               for kind, cls, make, msg in BAD_SHAPES for slot in _slots_for(kind)]


@pytest.mark.parametrize("slot,kind,make,msg", SHAPE_CASES)
def test_bad_shape(capsys, caplog, work, slot, kind, make, msg):
    name = _write_bad(work, kind, make((work / GOOD[kind]).read_text()))
    assert_refused(capsys, caplog, work, slot.argv({kind: name}), [name, msg])


# -- CARPLIB text -----------------------------------------------------------------------------
BIG = "9" * 5000
BAD_CARP = [
    # (class, old text, new text, message part); gdb1.dat: VERTICES on line 3, first edge line 11
    ("VERTICES 10**8 on a 33-line file", "VERTICES : 12", "VERTICES : 100000000", "bad.dat:3"),
    ("VERTICES 5000 digits", "VERTICES : 12", f"VERTICES : {BIG}", "bad.dat:3"),
    ("VERTICES 1e400", "VERTICES : 12", "VERTICES : 1e400", "bad.dat:3"),
    ("ARISTAS_REQ 5000 digits", "ARISTAS_REQ : 22", f"ARISTAS_REQ : {BIG}", "bad.dat:4"),
    ("CAPACIDAD 5000 digits", "CAPACIDAD : 5", f"CAPACIDAD : {BIG}", "bad.dat:7"),
    ("cost 5000 digits", "coste 13 ", f"coste {BIG} ", "bad.dat:11"),
    ("cost 1e400", "coste 13 ", "coste 1e400 ", "bad.dat:11"),
    ("cost 1e308", "coste 13 ", "coste 1e308 ", "bad.dat:11"),
    ("cost nan", "coste 13 ", "coste nan ", "bad.dat:11"),
    ("cost 1_3", "coste 13 ", "coste 1_3 ", "bad.dat:11"),
    ("demand 5000 digits", "coste 13 demanda 1", f"coste 13 demanda {BIG}", "bad.dat:11"),
    ("vertex 5000 digits", "( 1, 2)", f"( 1, {BIG})", "bad.dat:11"),
    ("DEPOSITO 5000 digits", "DEPOSITO :   1", f"DEPOSITO :   {BIG}", "bad.dat:33"),
    ("windy", "coste 13 demanda 1", "coste 13 14 demanda 1", "bad.dat:11"),
    ("1 MB of text after a list header", "LISTA_ARISTAS_REQ :", "LISTA_ARISTAS_REQ : " + "x" * 1_000_000,
     "bad.dat:10"),
    ("1 MB edge tail", "coste 13 demanda 1", "coste 13 " + "y" * 1_000_000, "bad.dat:11"),
    ("1 MB cost type", "TIPO_COSTES_ARISTAS : EXPLICITOS", "TIPO_COSTES_ARISTAS : " + "z" * 1_000_000, "bad.dat:8"),
]


@pytest.mark.parametrize("old,new,msg", [pytest.param(o, n, m, id=c) for c, o, n, m in BAD_CARP])
def test_bad_carp(capsys, caplog, work, old, new, msg):
    text = (work / GOOD["carp"]).read_text()
    assert old in text
    name = _write_bad(work, "carp", text.replace(old, new, 1))
    slot, = _slots_for("carp")
    assert_refused(capsys, caplog, work, slot.argv({"carp": name}), [msg])


# -- bad options --------------------------------------------------------------------------------
M, F, S, G, C = (GOOD[k] for k in ("matrix", "farm", "solution", "geojson", "carp"))
BAD_OPTIONS = [
    # (argv, message part)
    (["generate", "--lines", "4", "--machines", "2", "--seed", "-1", "-o", "out.json"], "--seed"),
    (["generate", "--lines", "100000", "--machines", "2", "-o", "out.json"], "lines"),
    (["generate", "--lines", "4", "--machines", "100000000", "-o", "out.json"], "machines"),
    (["solve", M, "--method", "rand", "--plans", "10", "--objective", "s", "--seed", "-1", "-o", "out.json"], "--seed"),
    (["solve", M, "--method", "memetic", "--iterations", "0", "--objective", "s", "-o", "out.json"], "--iterations"),
    (["solve", M, "--method", "oga", "--iterations", "5", "--objective", "s", "-o", "out.json"],
     "--iterations: not an option of method 'oga'"),
    (["certify", M, "--objective", "s", "--seed", "-1", "--time-limit", "2", "-o", "out.json"], "--seed"),
    (["import", "carp", C, "--work-speed", "0", "-o", "out.json"], "work_speed"),
    (["import", "carp", C, "--work-speed", "inf", "-o", "out.json"], "work_speed"),
    (["import", "carp", C, "--idle-speed", "1e9", "-o", "out.json"], "idle_speed"),
    (["import", "carp", C, "--idle-fuel", "5", "-o", "out.json"], "idle_fuel"),
    (["import", "carp", C, "--machines", "100000000", "-o", "out.json"], "machines"),
    (["import", "geojson", G, "--metric", "--swath-width", "nan", "-o", "out.json"], "--swath-width"),
    (["import", "geojson", G, "--metric", "--swath-width", "1e400", "-o", "out.json"], "--swath-width"),
    (["import", "geojson", G, "--metric", "--swath-width", "1e308", "-o", "out.json"], "--swath-width"),
    (["import", "geojson", G, "--metric", "--swath-width", "0.001", "-o", "out.json"], "--swath-width"),
    (["import", "geojson", G, "--metric", "--swath-width", "12", "--headland", "1e308", "-o", "out.json"],
     "--headland"),
    (["import", "geojson", G, "--metric", "--swath-width", "12", "--depot-gap", "inf", "-o", "out.json"],
     "depot"),
    (["import", "geojson", G, "--metric", "--swath-width", "12", "--machines", "100000000", "-o", "out.json"],
     "machines"),
]


@pytest.mark.parametrize("argv,msg", [pytest.param(a, m, id=" ".join(a[:1] + a[2:])[:60]) for a, m in BAD_OPTIONS])
def test_bad_option(capsys, caplog, work, argv, msg):
    assert_refused(capsys, caplog, work, argv, [msg])


def _replan(*extra: str, at: str = "1") -> list[str]:
    return ["replan", F, S, "--at", at, "--objective", "t", "--method", "brute", "-o", "out.json",
            "--residual", "res.json", *extra]


BAD_REPLAN_OPTIONS = [
    (_replan(at="-1"), "--at"),
    (_replan(at="nan"), "--at"),
    (_replan(at="inf"), "--at = Infinity is not finite"),
    (_replan(at="1e400"), "--at"),
    (_replan(at="2e9"), "--at = 2e+09 must be a number in [0, 1e+09] s"),
    (_replan(at="1e6"), "nothing left to re-plan"),
    (_replan("--unavailable", "M9"), "--unavailable: 'M9' is not a machine"),
    (_replan("--unavailable", "M1", "M2"), "every machine is unavailable"),
    (_replan("--unavailable", "x" * 100_000), "is not a machine"),
    (_replan("--method", "nope"), "method: 'nope' is not one of"),
    (_replan("--seed", "-1"), "--seed"),
    (_replan("--time-limit", "nan"), "--time-limit"),
    (_replan("--certify", "cplex"), "--certify"),
    (["render", F, S, "--replan", REPLAN["new"], "-o", "out.png"], "--replan needs"),
    (["render", F, S, "--at", "1", "-o", "out.png"], "go with --replan"),
]


@pytest.mark.parametrize("argv,msg", [pytest.param(a, m, id=f"{a[0]} {m}"[:60]) for a, m in BAD_REPLAN_OPTIONS])
def test_bad_replan_option(capsys, caplog, work, argv, msg):
    assert_refused(capsys, caplog, work, argv, [msg])


# -- outputs: never over an input, never a directory, never debris -----------------------------------
OUTPUT_OPTIONS = ("-o", "--geojson")


def _with_output(argv: list[str], new: str) -> list[str]:
    """``argv`` with its (first) output file replaced by ``new``."""
    i = next(i for i, a in enumerate(argv) if a in OUTPUT_OPTIONS)
    return argv[:i + 1] + [new] + argv[i + 2:]


def _an_input(argv: list[str]) -> str:
    """The first input file ``argv`` names (a file of the work directory that is not an output)."""
    outputs = {argv[i + 1] for i, a in enumerate(argv) if a in OUTPUT_OPTIONS}
    return next(a for a in argv if a in GOOD.values() and a not in outputs)


OUTPUT_CLASSES = {
    # -o equal to an input once overwrote it silently (solve, export, certify, import carp/geojson, render)
    "the input itself": (lambda d, argv: _an_input(argv), "refusing to overwrite an input"),
    "a link to the input": (lambda d, argv: (os.symlink(_an_input(argv), d / "alias"), "alias")[1],
                            "refusing to overwrite an input"),
    "./ spelling of the input": (lambda d, argv: "./" + _an_input(argv), "refusing to overwrite an input"),
    # a directory once left DIR.tmp behind (solve, export, certify, carp)
    "an existing directory": (lambda d, argv: ((d / "adir").mkdir(), "adir")[1], "is a directory"),
    # a missing directory once failed only after a first output was written (export -o m --geojson nodir/x)
    "a missing directory": (lambda d, argv: "nodir/out.x", "does not exist"),
}
def _good_argv(slot: Slot) -> list[str]:
    """The slot's argv with every input good (``files`` maps each kind to its good file)."""
    return slot.argv({k: GOOD[k] for k in slot.kinds})


OUTPUT_SLOTS = [s for s in SLOTS if any(a in OUTPUT_OPTIONS for a in _good_argv(s))]
OUTPUT_CASES = [pytest.param(slot, cls, id=f"{slot.name}:{cls}") for slot in OUTPUT_SLOTS for cls in OUTPUT_CLASSES]


@pytest.mark.parametrize("slot,cls", OUTPUT_CASES)
def test_bad_output(capsys, caplog, work, slot, cls):
    make, msg = OUTPUT_CLASSES[cls]
    argv = _good_argv(slot)
    target = make(work, argv)
    assert_refused(capsys, caplog, work, _with_output(argv, target), [msg, target.lstrip("./")])


def test_two_outputs_are_both_checked_before_either_is_written(capsys, caplog, work):
    assert_refused(capsys, caplog, work, ["export", GOOD["farm"], "-o", "new.json", "--geojson", "nodir/x.geojson"],
                   ["--geojson", "does not exist"])


REPLAN_OUTPUTS = [
    # (the --residual file, the -o file, message parts)
    (GOOD["farm"], "out.json", ["--residual", "refusing to overwrite an input"]),
    ("./" + GOOD["solution"], "out.json", ["--residual", "refusing to overwrite an input"]),
    ("same.json", "same.json", ["-o/--output", "also the file of --residual"]),
    ("nodir/r.json", "out.json", ["--residual", "does not exist"]),
    ("r.json", "nodir/s.json", ["-o/--output", "does not exist"]),
]


@pytest.mark.parametrize("residual,output,msg", REPLAN_OUTPUTS)
def test_replan_checks_both_outputs_before_it_writes(capsys, caplog, work, residual, output, msg):
    assert_refused(capsys, caplog, work, ["replan", GOOD["farm"], GOOD["solution"], "--at", "1", "--objective", "t",
                                          "--method", "brute", "--residual", residual, "-o", output], msg)


def _render_replan(residual: str = REPLAN["residual"], new: str = REPLAN["new"], at: str = REPLAN["at"]) -> list[str]:
    return ["render", GOOD["farm"], GOOD["solution"], "--replan", new, "--residual", residual, "--at", at,
            "-o", "out.png"]


def test_render_replan_accepts_its_good_inputs(capsys, work):
    code, out, err = run(capsys, _render_replan())
    assert code == 0, err[-2000:]


RENDER_REPLAN_CASES = [pytest.param(which, cls, make, msg, id=f"{which}:{cls}")
                       for which in ("residual", "new") for cls, make, msg in BAD_FILES] + [
    pytest.param("residual", "a residual of another time", None, "is not the residual of", id="residual:other time"),
    pytest.param("new", "a plan of the original", None, "line 4 does not exist", id="new:plan of the original"),
]


@pytest.mark.parametrize("which,cls,make,msg", RENDER_REPLAN_CASES)
def test_render_replan_refuses_bad_inputs(capsys, caplog, work, which, cls, make, msg):
    """The residual and the new plan of ``render --replan`` go through the same loaders as every input."""
    if make is None:
        if which == "residual":
            argv = _render_replan(at="0.5")  # the residual at 1 s is not the one at 0.5 s
        else:
            argv = _render_replan(new=GOOD["solution"])
        assert_refused(capsys, caplog, work, argv, [msg])
        return
    kind = "matrix2" if which == "residual" else "solution"
    name = _write_bad(work, kind, make((work / REPLAN[which]).read_text()))
    argv = _render_replan(**{which: name})
    assert_refused(capsys, caplog, work, argv, [name, msg])


@pytest.mark.parametrize("name", ["plan", "plan.xyz"])
def test_render_refuses_a_name_without_an_image_format(capsys, caplog, work, name):
    # render -o adir once said "wrote adir" but wrote adir.png; -o x.xyz was a traceback
    assert_refused(capsys, caplog, work, ["render", GOOD["farm"], "-o", name], ["image format", name])


# -- every output option: only a regular file is replaced (issue 24) ----------------------------------
OUT = "__OUT__"  # placeholder of the output under test
# (output option, argv with OUT where that output goes, the name suffix it needs, what a good file holds)
OUTPUT_TARGETS = [
    ("generate -o", ["generate", "--lines", "4", "--machines", "2", "-o", OUT], ".json", "edvrp-instance/1"),
    ("export -o", ["export", M, "-o", OUT], ".json", "edvrp-matrix/1"),
    ("export --geojson", ["export", F, S, "--geojson", OUT], ".geojson", "FeatureCollection"),
    ("solve -o", ["solve", M, "--method", "brute", "--objective", "s", "-o", OUT], ".json", "edvrp-solution/1"),
    ("certify -o", ["certify", M, "--objective", "s", "--time-limit", "2", "-o", OUT], ".json", "edvrp-solution/1"),
    ("replan -o", ["replan", F, S, "--at", REPLAN["at"], "--objective", "t", "--method", "brute",
                   "--residual", "res.json", "-o", OUT], ".json", "edvrp-solution/1"),
    ("replan --residual", ["replan", F, S, "--at", REPLAN["at"], "--objective", "t", "--method", "brute",
                           "--residual", OUT, "-o", "new.json"], ".json", "edvrp-matrix/2"),
    ("render -o", ["render", F, S, "-o", OUT], ".png", "PNG"),
    ("render --replan -o", ["render", F, S, "--replan", REPLAN["new"], "--residual", REPLAN["residual"],
                            "--at", REPLAN["at"], "-o", OUT], ".png", "PNG"),
    ("import carp -o", ["import", "carp", C, "--machines", "2", "-o", OUT], ".json", "edvrp-matrix/2"),
    ("import geojson -o", ["import", "geojson", G, "--swath-width", "12", "--metric", "-o", OUT], ".json",
     "edvrp-instance/1"),
]


def _put(argv: list[str], name: str) -> list[str]:
    return [name if a == OUT else a for a in argv]


def _first_input(argv: list[str]) -> str | None:
    return next((a for a in argv if a in GOOD.values() or a in REPLAN.values()), None)


def _out_device(d: Path, name: str = "null") -> str:
    """A character device with /dev/null's numbers in ``d`` (root only; the test is skipped otherwise)."""
    if os.geteuid() != 0:
        pytest.skip("mknod needs root")
    os.mknod(d / name, 0o600 | stat.S_IFCHR, os.makedev(1, 3))
    return name


def _out_socket(d: Path) -> str:
    sock = socket.socket(socket.AF_UNIX)
    try:
        sock.bind("sock")  # relative (the work directory): AF_UNIX paths are short
    except OSError:
        pytest.skip("cannot bind an AF_UNIX socket here")
    finally:
        sock.close()
    return "sock"


def _out_link(target: str, name: str = "link") -> str:
    os.symlink(target, name)
    return name


SPECIAL_OUTPUTS: dict[str, tuple[Callable[[Path, list[str], str], str], str]] = {
    # class -> (make(work dir, argv, suffix) -> the output name, message part)
    "a character device": (lambda d, argv, sfx: _out_device(d), "is a character device"),
    "a FIFO": (lambda d, argv, sfx: (os.mkfifo(d / "fifo"), "fifo")[1], "is a FIFO"),
    "a socket": (lambda d, argv, sfx: _out_socket(d), "is a socket"),
    "a directory": (lambda d, argv, sfx: ((d / "adir").mkdir(), "adir")[1], "is a directory"),
    "a link to an input": (lambda d, argv, sfx: _out_link(_first_input(argv)), "refusing to overwrite an input"),
    "a link to a device": (lambda d, argv, sfx: _out_link(_out_device(d)), "is a character device"),
    "a link to a FIFO": (lambda d, argv, sfx: (os.mkfifo(d / "fifo"), _out_link("fifo"))[1], "is a FIFO"),
    "a link into a missing directory": (lambda d, argv, sfx: _out_link("nodir/x" + sfx), "does not exist"),
    "a 300-character name": (lambda d, argv, sfx: "x" * (300 - len(sfx)) + sfx, "file name too long"),
}
SPECIAL_OUTPUT_CASES = [pytest.param(argv, sfx, cls, id=f"{opt}:{cls}")
                        for opt, argv, sfx, _ in OUTPUT_TARGETS for cls in SPECIAL_OUTPUTS
                        if not (cls == "a link to an input" and _first_input(argv) is None)]


@pytest.mark.parametrize("argv,sfx,cls", SPECIAL_OUTPUT_CASES)
def test_an_output_that_is_not_a_regular_file_is_refused(capsys, caplog, work, argv, sfx, cls):
    """Exit 2 before any work, one line naming the file; the device, FIFO, socket or link is left as it was."""
    make, msg = SPECIAL_OUTPUTS[cls]
    name = make(work, argv, sfx)
    option = {"-o": "-o/--output", "--residual": "--residual", "--geojson": "--geojson"}[argv[argv.index(OUT) - 1]]
    assert_refused(capsys, caplog, work, _put(argv, name), [option, msg, name[:40]])
    if (work / "null").exists():  # /dev/null's twin is still a character device (once it became a file)
        assert stat.S_ISCHR((work / "null").lstat().st_mode)
    if cls.startswith("a link"):
        assert (work / "link").is_symlink()


def _holds(path: Path, what: str) -> None:
    """``path`` is a complete good file of kind ``what`` (a format tag, a GeoJSON type, or PNG)."""
    data = path.read_bytes()
    if what == "PNG":
        assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 1000
        return
    doc = json.loads(data)
    assert doc.get("format", doc.get("type")) == what, (path, str(doc)[:200])
    if what.startswith("edvrp-instance") or what.startswith("edvrp-matrix"):
        from instances.formats.io import load_instance

        assert load_instance(path).n_lines >= 3  # the residual at 1 s keeps 3 of the 4 lines
    elif what.startswith("edvrp-solution"):
        from instances.formats.io import load_solution

        assert load_solution(path).routes


@pytest.mark.parametrize("exists", [True, False], ids=["an existing file", "a new file"])
@pytest.mark.parametrize("opt,argv,sfx,what", [pytest.param(*t, id=t[0]) for t in OUTPUT_TARGETS])
def test_an_output_that_is_a_link_is_written_at_its_target(capsys, work, opt, argv, sfx, what, exists):
    """The link stays a link (same target), the target gets the whole file, no temporary is left anywhere."""
    (work / "sub").mkdir()
    target = work / "sub" / f"real{sfx}"
    if exists:
        target.write_text("old")
    name = _out_link(f"sub/real{sfx}", f"link{sfx}")
    before = set(snapshot(work))
    code, out, err = run(capsys, _put(argv, name))
    assert code == 0, err[-2000:]
    assert (work / name).is_symlink() and os.readlink(work / name) == f"sub/real{sfx}"
    assert target.is_file() and not target.is_symlink()
    _holds(target, what)
    new = set(snapshot(work)) - before
    assert new <= {"sub/" + target.name, "res.json", "new.json"}, new  # no temporary, nothing else


STDOUT_TARGETS = [t for t in OUTPUT_TARGETS if not t[0].startswith(("replan", "render"))]


@pytest.mark.parametrize("opt,argv,sfx,what", [pytest.param(*t, id=t[0]) for t in STDOUT_TARGETS])
def test_dash_writes_the_one_file_to_stdout_and_nothing_else(capsys, work, opt, argv, sfx, what):
    before = snapshot(work)
    code, out, err = run(capsys, _put(argv, "-"))
    assert code == 0, err[-2000:]
    assert err == ""
    assert snapshot(work) == before  # no file called "-", no temporary
    (work / f"stdout{sfx}").write_text(out)
    _holds(work / f"stdout{sfx}", what)  # standard output is the file alone: it loads


DASH_REFUSED = [
    # (argv, message parts): `-` only where the run writes exactly one file, and it is all stdout carries
    (_put(OUTPUT_TARGETS[5][1], "-"), ["-o/--output", "'-'", "replan writes two files"]),
    (_put(OUTPUT_TARGETS[6][1], "-"), ["--residual", "'-'", "replan writes two files"]),
    (_put(OUTPUT_TARGETS[7][1], "-"), ["-o/--output", "'-'", "image format"]),
    (["export", F, "-o", "-", "--geojson", "x.geojson"], ["-o/--output", "'-'", "two files"]),
    (["export", F, "-o", "m.json", "--geojson", "-"], ["--geojson", "'-'", "two files"]),
    (["solve", M, "--method", "brute", "--objective", "s", "-o", "-", "--json"], ["--json", "-o -"]),
    (["certify", M, "--objective", "s", "--time-limit", "2", "-o", "-", "--json"], ["--json", "-o -"]),
]


@pytest.mark.parametrize("argv,msg", [pytest.param(a, m, id=" ".join(a[:1] + a[-3:])) for a, m in DASH_REFUSED])
def test_dash_is_refused_where_a_run_writes_more_than_one_thing(capsys, caplog, work, argv, msg):
    assert_refused(capsys, caplog, work, argv, msg)


# -- one stderr line for every refusal; no abbreviated options (issue 24) --------------------------------
ONE_LINE_REFUSALS = [
    # (argv, message parts)
    # abbreviations are unknown options: --warm-start was read as --warm-start-method, --time as --time-limit
    (["certify", M, "--objective", "s", "--warm-start", "memetic"], ["unrecognized arguments: --warm-start"]),
    (["solve", M, "--method", "brute", "--objective", "s", "--time", "1"], ["unrecognized arguments: --time 1"]),
    (_replan("--unavail", "M1"), ["unrecognized arguments: --unavail M1"]),
    (["import", "geojson", G, "--swath-width", "12", "--head", "5", "-o", "x.json"],
     ["unrecognized arguments: --head 5"]),
    (["--log", "DEBUG", "evaluate", M, S], ["invalid choice: 'DEBUG'"]),  # --log is not --log-level
    # a newline in a file name must not make the refusal two lines
    (["evaluate", "a\nb.json", S], ["a\\nb.json", "cannot read file"]),
]


@pytest.mark.parametrize("argv,msg", [pytest.param(a, m, id=" ".join(a[:3])) for a, m in ONE_LINE_REFUSALS])
def test_one_line_refusals(capsys, caplog, work, argv, msg):
    assert_refused(capsys, caplog, work, argv, msg)


def _plan_for_another_instance(d: Path, routes: list) -> str:
    doc = json.loads((d / GOOD["solution"]).read_text())
    doc.update(instance="another-farm", routes=routes)
    (d / "badplan.json").write_text(json.dumps(doc))
    return "badplan.json"


PLAN_USERS = [s for s in SLOTS if "solution" in s.kinds and s.name != "replan"] + [
    Slot("replan", ("solution",), lambda f: _replan_argv(f["solution"]))]


def _replan_argv(plan: str) -> list[str]:
    return ["replan", F, plan, "--at", "1", "--objective", "t", "--method", "brute", "-o", "out.json",
            "--residual", "res.json"]


@pytest.mark.parametrize("slot", [pytest.param(s, id=s.name) for s in PLAN_USERS])
def test_an_invalid_plan_for_another_instance_is_one_line(capsys, caplog, work, slot):
    """Once a warning and the error: now the error alone, saying where the plan came from."""
    name = _plan_for_another_instance(work, [[[1, 0], [9, 0]], [[2, 0]]])
    assert_refused(capsys, caplog, work, slot.argv({"solution": name}),
                   [name, "made for instance 'another-farm'"])


def test_a_valid_plan_for_another_instance_is_one_warning(capsys, caplog, work):
    name = _plan_for_another_instance(work, [[[1, 0], [2, 1]], [[3, 0], [4, 1]]])
    with caplog.at_level(logging.WARNING):
        code, out, err = run(capsys, ["evaluate", M, name])
    assert code == 0, err
    assert [r.getMessage() for r in caplog.records] == [
        f"{name}: plan was made for instance 'another-farm', scoring it on 'm'"]


def test_case_count():
    """The size of the table (reported in the issue's note)."""
    n = (len(FILE_CASES) + len(FIELD_CASES) + len(SHAPE_CASES) + len(BAD_CARP) + len(BAD_OPTIONS)
         + len(OUTPUT_CASES) + 3 + len(REPLAN_OUTPUTS) + len(RENDER_REPLAN_CASES) + len(BAD_REPLAN_OPTIONS)
         + len(SPECIAL_OUTPUT_CASES) + 2 * len(OUTPUT_TARGETS) + len(STDOUT_TARGETS) + len(DASH_REFUSED)
         + len(ONE_LINE_REFUSALS) + len(PLAN_USERS) + 1)
    assert n > 500


# -- the same in a real process: stderr has exactly the one line, logs included --------------------------
@pytest.mark.parametrize("cls", ["nested 100000 deep", "10**400"])
def test_bad_input_in_a_real_process(work, cls):
    if cls == "10**400":
        text = _replace((work / GOOD["matrix"]).read_text(), ("distance", 1, 2, 0, 1), VALUES[cls])
    else:
        text = "[" * 100_000 + "]" * 100_000
    (work / "bad.json").write_text(text)
    before = snapshot(work)
    proc = subprocess.run([sys.executable, "-m", "edvrp.cli", "solve", "bad.json", "--method", "brute",
                           "--objective", "s", "-o", "out.json"], cwd=work, capture_output=True, text=True,
                          timeout=120, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert proc.returncode == 2, proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "bad.json" in lines[0], proc.stderr[-2000:]
    assert snapshot(work) == before


# -- inputs within bounds (issue 24, item 2 and 3): special files, the size cap, declared sizes, big rings, ------
# -- the UTM range. Special files live outside the work directory: snapshot() reads every file it holds.
def _input_fifo(path: Path) -> None:
    os.mkfifo(path)


def _input_char_device(path: Path) -> None:
    import stat as st

    if os.geteuid() != 0:
        pytest.skip("mknod needs root")
    os.mknod(path, st.S_IFCHR | 0o600, os.makedev(1, 5))  # what /dev/zero is


def _input_link_to_dev_zero(path: Path) -> None:
    path.symlink_to("/dev/zero")


def _input_socket(path: Path) -> None:
    import socket as so

    s = so.socket(so.AF_UNIX)
    s.bind(str(path))
    s.close()  # the socket file stays


BAD_SPECIAL_INPUTS: list[tuple[str, Callable[[Path], None], str]] = [
    # (class, make the bad input at this path, message part); none may hang or read without end
    ("a FIFO without a writer", _input_fifo, "a FIFO (named pipe), not a regular file"),
    ("a character device (mknod)", _input_char_device, "a character device, not a regular file"),
    ("a symlink to /dev/zero", _input_link_to_dev_zero, "a character device, not a regular file"),
    ("a socket", _input_socket, "a socket, not a regular file"),
    ("a directory", lambda p: p.mkdir(), "a directory, not a regular file"),
]
SPECIAL_KINDS = JSON_KINDS + ("carp",)
SPECIAL_INPUT_CASES = [pytest.param(slot, kind, cls, make, msg, id=f"{slot.name}:{kind}:{cls}")
                       for kind in SPECIAL_KINDS for slot in _slots_for(kind) for cls, make, msg in BAD_SPECIAL_INPUTS
                       if not (kind in ("farm", "matrix2") and "matrix" in slot.kinds)]


class _InputHang(Exception):
    pass


def _refused_within(seconds: int, *args) -> str:
    """:func:`assert_refused`, failing (not hanging) if the command blocks for ``seconds``."""
    import signal

    def hang(*_):
        raise _InputHang(f"the command blocked for {seconds} s")

    old = signal.signal(signal.SIGALRM, hang)
    signal.alarm(seconds)
    try:
        return assert_refused(*args)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.mark.parametrize("slot,kind,cls,make,msg", SPECIAL_INPUT_CASES)
def test_special_input_is_refused_at_once(capsys, caplog, work, tmp_path_factory, slot, kind, cls, make, msg):
    bad = tmp_path_factory.mktemp("special") / BAD_NAME[kind]
    make(bad)
    _refused_within(30, capsys, caplog, work, slot.argv({kind: str(bad)}), [str(bad), msg])


# the cap of each kind of input (instances.formats.io.MAX_INPUT_MB), set just below the size of a good file
CAP_KIND = {"matrix": "instance", "farm": "instance", "matrix2": "instance", "solution": "solution",
            "geojson": "geojson", "carp": "carp"}
CAP_CASES = [pytest.param(slot, kind, id=f"{slot.name}:{kind}") for kind in SPECIAL_KINDS for slot in _slots_for(kind)
             if not (kind in ("farm", "matrix2") and "matrix" in slot.kinds)]


@pytest.mark.parametrize("slot,kind", CAP_CASES)
def test_input_over_its_size_cap(capsys, caplog, work, monkeypatch, slot, kind):
    from instances.formats import io

    name = BAD_NAME[kind]
    shutil.copy(work / GOOD[kind], work / name)
    size = (work / name).stat().st_size
    monkeypatch.setitem(io.MAX_INPUT_MB, CAP_KIND[kind], (size - 1) / 1e6)
    assert_refused(capsys, caplog, work, slot.argv({kind: name}), [name, "MB limit", CAP_KIND[kind]])


@pytest.mark.parametrize("value, msg", [("0.0001", "0.0001 MB limit"), ("none", "is not a positive number")])
def test_the_size_cap_is_set_by_the_environment(capsys, caplog, work, monkeypatch, value, msg):
    shutil.copy(work / GOOD["matrix"], work / "bad.json")
    monkeypatch.setenv("EDVRP_MAX_INPUT_MB", value)  # every kind at once
    names = ["bad.json", msg] if value[0].isdigit() else ["EDVRP_MAX_INPUT_MB", msg]
    assert_refused(capsys, caplog, work, ["evaluate", "bad.json", GOOD["solution"]], names)


def test_a_symlink_to_an_input_is_followed(capsys, work):
    (work / "link.json").symlink_to(work / GOOD["matrix"])
    (work / "plan-link.json").symlink_to(GOOD["solution"])
    code, out, err = run(capsys, ["evaluate", "link.json", "plan-link.json"])
    assert code == 0, err
    assert run(capsys, ["evaluate", GOOD["matrix"], GOOD["solution"]])[1] == out


def _huge_row(text: str) -> str:
    from instances.formats.numbers import MAX_MATRIX_NODES

    d = json.loads(text)
    d["distance"] = [[[[0, 0], [0, 0]]] * (MAX_MATRIX_NODES + 1)] + d["distance"][1:]
    return json.dumps(d)


def _huge_fleet(text: str) -> str:
    from instances.formats.numbers import MAX_MACHINES

    d = json.loads(text)
    d["machines"] = [dict(d["machines"][0], name=f"M{k}") for k in range(MAX_MACHINES + 1)]
    return json.dumps(d)


def _circle(n: int, r: float = 300.0) -> list[list[float]]:
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([r * np.cos(t), r * np.sin(t)]).tolist()


def _big_ring_geojson(text: str) -> str:
    d = json.loads(text)
    d["features"][0]["geometry"]["coordinates"] = [_circle(2001)]
    return json.dumps(d)


def _big_ring_farm(text: str) -> str:
    d = json.loads(text)
    d["fields"][0]["outline"] = _circle(2001)
    return json.dumps(d)


def _sawtooth_geojson(text: str) -> str:
    d = json.loads(text)
    top = [[600.0 - 600.0 * k / 24_999, 300.0 + 5.0 * (k % 2)] for k in range(25_000)]
    d["features"][0]["geometry"]["coordinates"] = [[[0.0, 0.0], [600.0, 0.0], *top, [0.0, 0.0]]]
    return json.dumps(d)


BAD_LIMITS = [
    # (kind, class, good text -> bad text, message part): sizes refused before the work they would cost
    ("matrix", "distance row of 5002 nodes", _huge_row, "distance[0]: 5002 entries (depot, lines and yards), more "
                                                        "than 5001"),
    ("matrix2", "distance row of 5002 nodes", _huge_row, "distance[0]: 5002 entries"),
    ("matrix", "1001 machines", _huge_fleet, "machines: 1001 machines, more than 1000"),
    ("geojson", "a 2001-vertex ring", _big_ring_geojson, "features[0].geometry.coordinates[0]: 2001 positions, "
                                                         "more than 2000 in one ring"),
    ("geojson", "a 50000-vertex sawtooth", _sawtooth_geojson, "features[0].geometry.coordinates[0]: 25002 positions"),
    ("farm", "a 2001-vertex outline", _big_ring_farm, "fields[0].outline: 2001 points, more than 2000"),
]
LIMIT_CASES = [pytest.param(slot, kind, make, msg, id=f"{slot.name}:{kind}:{cls}")
               for kind, cls, make, msg in BAD_LIMITS for slot in _slots_for(kind)]


@pytest.mark.parametrize("slot,kind,make,msg", LIMIT_CASES)
def test_input_over_a_size_limit(capsys, caplog, work, slot, kind, make, msg):
    name = BAD_NAME[kind]
    (work / name).write_text(make((work / GOOD[kind]).read_text()))
    assert_refused(capsys, caplog, work, slot.argv({kind: name}), [name, msg])


def _lonlat_field(lat: float) -> dict:
    d = Drawer(lon0=11.622, lat0=lat)
    return collection(d.field(rectangle(0, 0, 200, 100), name="pole"), d.depot((0, 0)))


@pytest.mark.parametrize("lat", [89.9993, -80.5])
def test_a_field_outside_the_utm_range(capsys, caplog, work, lat):
    (work / "bad.geojson").write_text(json.dumps(_lonlat_field(lat)))
    assert_refused(capsys, caplog, work, ["import", "geojson", "bad.geojson", "--swath-width", "12", "-o", "out.json"],
                   ["bad.geojson", "features[0] (field 'pole')", "is outside the UTM range"])


def test_a_geos_failure_on_import(capsys, caplog, work, monkeypatch):
    from shapely.errors import GEOSException

    from instances.formats import geojson_in as geojson

    def bad_alloc(poly, h):
        raise GEOSException("std::bad_alloc")

    monkeypatch.setattr(geojson, "working_area", bad_alloc)
    shutil.copy(work / GOOD["geojson"], work / "bad.geojson")
    assert_refused(capsys, caplog, work, ["import", "geojson", "bad.geojson", "--swath-width", "12", "--metric",
                                          "-o", "out.json"],
                   ["bad.geojson", "features[0] (field 'strip')", "the geometry cannot be built (std::bad_alloc)"])


def test_input_limit_case_count():
    """The size of this section of the table (reported in the issue's note)."""
    n = len(SPECIAL_INPUT_CASES) + len(CAP_CASES) + 2 + 1 + len(LIMIT_CASES) + 2 + 1
    assert n == 139
