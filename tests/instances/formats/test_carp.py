"""CARPLIB reader: parsing, the passable graph and d*, JSON round trip, bad files.

Data: tests/data/carp/ (gdb1, kshs1, E25; see SOURCE.md there). Expected values
come from the files themselves (re-parsed here independently) and from the
shared collection's instances.csv / known_values.csv.
"""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.formats.carp import load_carp, parse_carp, read_carp, unit_machines
from instances.formats.io import load_instance, save_matrix
from tests.helpers import CARP

DATA = CARP

# name -> (lines, sum of required costs, non-required edges, depot vertex, URPP deadhead optimum)
EXPECTED = {
    "gdb1": (22, 252, 0, 1, 42),
    "kshs1": (15, 8705, 0, 1, 912),
    "E25": (28, 960, 7, 21, 390),
}


def _edges(text: str) -> list[tuple[int, int, float, bool]]:
    """(u, v, cost, required) straight from the text, independently of the reader."""
    out, required = [], True
    for line in text.splitlines():
        if "LISTA_ARISTAS_NOREQ" in line:
            required = False
        m = re.match(r"\s*\(\s*(\d+),\s*(\d+)\)\s*coste\s+(\d+)", line)
        if m:
            out.append((int(m[1]), int(m[2]), float(m[3]), required))
    return out


def _floyd(n: int, edges: list[tuple[int, int, float, bool]]) -> np.ndarray:
    """All-pairs shortest paths (1-based vertices -> 0-based rows) by plain Floyd-Warshall."""
    D = np.full((n, n), np.inf)
    np.fill_diagonal(D, 0.0)
    for u, v, c, _ in edges:
        D[u - 1, v - 1] = D[v - 1, u - 1] = min(D[u - 1, v - 1], c)
    for k in range(n):
        D = np.minimum(D, D[:, k : k + 1] + D[k : k + 1, :])
    return D


def _matching_deadhead(inst) -> float:
    """Chinese-postman deadhead: min perfect matching of odd-degree vertices under d.

    Valid as the URPP optimum when the required edges and the depot form one
    connected component (true for these files). Distances between vertices are
    read from the instance tensor d, so this checks d against the known value.
    """
    ends = np.array(inst.meta["carp"]["entrance_vertices"])
    where = {}
    for i, (u, v) in enumerate(ends, start=1):
        where.setdefault(int(u), (i, 0))
        where.setdefault(int(v), (i, 1))
    odd = [x for x, deg in enumerate(np.bincount(ends.ravel())) if deg % 2]
    dd = np.array([[inst.distance[where[x][0], where[y][0], where[x][1], where[y][1]] for y in odd] for x in odd])

    @cache
    def best(mask: int) -> float:
        if mask == 0:
            return 0.0
        i = (mask & -mask).bit_length() - 1
        rest = mask & ~(1 << i)
        return min(dd[i, j] + best(rest & ~(1 << j)) for j in range(len(odd)) if rest >> j & 1)

    return best((1 << len(odd)) - 1)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_lines_lengths_and_depot(name: str) -> None:
    path = DATA / f"{name}.dat"
    n_lines, total, n_noreq, depot, _ = EXPECTED[name]
    inst = read_carp(path)
    edges = _edges(path.read_text())
    req = [e for e in edges if e[3]]
    assert inst.name == name
    assert inst.n_lines == n_lines == len(req)
    assert inst.line_length[0] == 0
    assert inst.line_length.sum() == total == sum(c for _, _, c, _ in req)
    assert inst.line_length[1:].tolist() == [c for _, _, c, _ in req]
    assert inst.meta["carp"]["entrance_vertices"] == [[u, v] for u, v, _, _ in req]
    assert inst.meta["carp"]["depot_vertex"] == depot
    assert inst.meta["carp"]["n_deadhead_edges"] == n_noreq == len(edges) - len(req)
    assert inst.meta["passable_lines"] is True
    assert inst.n_machines == 1
    m = inst.machines[0]
    assert (m.work_speed, m.idle_speed, m.work_fuel, m.idle_fuel) == (1.0, 1.0, 1.0, 1.0)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_distance_is_the_shortest_path_metric_of_all_edges(name: str) -> None:
    path = DATA / f"{name}.dat"
    inst = read_carp(path)
    data = load_carp(path)
    D = _floyd(data.n_vertices, _edges(path.read_text()))
    ent = data.entrance_vertices()  # (L+1, 2), 0-based graph nodes
    expect = D[ent[:, None, :, None], ent[None, :, None, :]]  # [i, j, a, b]
    np.testing.assert_allclose(inst.distance, expect)
    d = inst.distance
    np.testing.assert_array_equal(d, d.transpose(1, 0, 3, 2))  # symmetric
    assert inst.obeys_triangle()
    # lines are passable (gdb/kshs have no other edges): crossing a line costs at most its length
    L = inst.n_lines
    own = d[np.arange(1, L + 1), np.arange(1, L + 1), 0, 1]
    assert (own <= inst.line_length[1:]).all()


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_matching_bound_from_d_equals_known_urpp_deadhead(name: str) -> None:
    assert _matching_deadhead(read_carp(DATA / f"{name}.dat")) == EXPECTED[name][4]


def test_depot_on_an_entrance_vertex_has_distance_zero() -> None:
    inst = read_carp(DATA / "gdb1.dat")  # line 1 is edge (1, 2) and the depot is vertex 1
    assert inst.meta["carp"]["entrance_vertices"][0] == [1, 2]
    assert inst.distance[0, 1, 0, 0] == 0.0
    assert inst.distance[0, 1, 0, 1] == 13.0


def test_matrix_json_round_trip(tmp_path: Path) -> None:
    inst = read_carp(DATA / "E25.dat", machines=3)
    out = tmp_path / "e25.json"
    save_matrix(inst, out)
    back = load_instance(out)
    assert back.name == "E25"
    np.testing.assert_array_equal(back.distance, inst.distance)
    np.testing.assert_array_equal(back.line_length, inst.line_length)
    assert back.machines == inst.machines == unit_machines(3)
    assert back.meta["passable_lines"] is True
    assert back.meta["source"] == "carp:E25.dat"


def test_explicit_fleet_and_bad_machine_count() -> None:
    fleet = unit_machines(2, work_speed=2.0, idle_speed=4.0, work_fuel=0.5, idle_fuel=0.25)
    inst = read_carp(DATA / "kshs1.dat", machines=fleet)
    assert inst.work_speed.tolist() == [2.0, 2.0] and inst.idle_speed.tolist() == [4.0, 4.0]
    with pytest.raises(EdvrpError, match="machines"):
        read_carp(DATA / "kshs1.dat", machines=0)


def test_stated_total_is_ignored_in_favour_of_the_edges() -> None:
    text = (DATA / "gdb1.dat").read_text().replace("COSTE_TOTAL_REQ : 252", "COSTE_TOTAL_REQ : 250")
    assert parse_carp(text, "g.dat").required_cost == 252


GOOD = """NOMBRE : tiny
VERTICES : 3
ARISTAS_REQ : 2
ARISTAS_NOREQ : 1
LISTA_ARISTAS_REQ :
( 1, 2) coste 5 demanda 1
( 2, 3) coste 4 demanda 1
LISTA_ARISTAS_NOREQ :
( 1, 3) coste 2
DEPOSITO : 1
"""


def test_tiny_text_parses() -> None:
    inst = parse_carp(GOOD, "tiny.dat").to_instance()
    assert inst.line_length.tolist() == [0.0, 5.0, 4.0]
    # from depot 1 to vertex 3 (entrance 1 of line 2): the deadhead edge (1, 3), 2
    assert inst.distance[0, 2, 0, 1] == 2.0
    # vertex 2 -> vertex 1 via 3 (4 + 2 = 6) is longer than the line itself (5)
    assert inst.distance[1, 1, 1, 0] == 5.0


@pytest.mark.parametrize(
    "old,new,pattern",
    [
        ("DEPOSITO : 1\n", "", r"tiny\.dat: missing field DEPOSITO"),
        ("DEPOSITO : 1", "DEPOSITO : 9", r"tiny\.dat:10: DEPOSITO 9 is not a vertex 1\.\.3"),
        ("VERTICES : 3", "VERTICES : x", r"tiny\.dat:2: VERTICES 'x' is not a number"),
        ("( 2, 3) coste 4", "( 2, 4) coste 4", r"tiny\.dat:7: vertex 4 of edge \(2, 4\) is not in 1\.\.3"),
        ("( 2, 3) coste 4", "( 2, 3) coste 0", r"tiny\.dat:7: required edge \(2, 3\) has cost 0"),
        ("( 1, 3) coste 2", "( 1, 3) coste -2", r"tiny\.dat:9: edge \(1, 3\) has negative cost -2"),
        ("( 1, 3) coste 2", "( 1, 3) coste 2 3", r"tiny\.dat:9: edge \(1, 3\) has two costs 2 and 3 \(a windy file"),
        ("( 1, 2) coste 5 demanda 1", "( 1, 2) coste 5 demand 1", r"tiny\.dat:6: cannot read edge \(1, 2\)"),
        ("( 1, 2) coste 5", "( 1, 1) coste 5", r"tiny\.dat:6: edge \(1, 1\) is a loop"),
        ("ARISTAS_REQ : 2", "ARISTAS_REQ : 3", r"tiny\.dat:3: ARISTAS_REQ says 3 edges but 2 are listed"),
        ("NOMBRE : tiny", "NOMBRE : tiny\nVERTICES : 3", r"tiny\.dat:3: VERTICES repeated \(first on line 2\)"),
        ("NOMBRE : tiny", "garbage here", r"tiny\.dat:1: cannot read line 'garbage here'"),
        ("LISTA_ARISTAS_REQ :\n", "", r"tiny\.dat:5: edge line before LISTA_ARISTAS_REQ"),
        ("DEPOSITO : 1", "DEPOSITO : 1\n( 1, 3) coste 2", r"tiny\.dat:11: edge line before LISTA_ARISTAS"),
        ("( 1, 3) coste 2", "( 1, 3) coste 2\nTIPO_COSTES_ARISTAS : IMPLICITOS",
         r"tiny\.dat:10: TIPO_COSTES_ARISTAS 'IMPLICITOS' is not supported"),
    ],
)
def test_bad_files_name_file_line_and_problem(old: str, new: str, pattern: str) -> None:
    assert old in GOOD
    with pytest.raises(EdvrpError, match=pattern):
        parse_carp(GOOD.replace(old, new, 1), "tiny.dat")


def test_disconnected_graph_names_the_vertex() -> None:
    text = GOOD.replace("VERTICES : 3", "VERTICES : 5").replace("( 2, 3) coste 4", "( 4, 5) coste 4")
    with pytest.raises(EdvrpError, match=r"tiny\.dat:7: vertex 4 of required edge \(4, 5\) cannot be reached"):
        parse_carp(text, "tiny.dat").to_instance()


def test_unreadable_file_names_it(tmp_path: Path) -> None:
    with pytest.raises(EdvrpError, match=r"nope\.dat: cannot read file"):
        read_carp(tmp_path / "nope.dat")


def test_no_required_edges() -> None:
    text = GOOD.replace("( 1, 2) coste 5 demanda 1\n( 2, 3) coste 4 demanda 1\n", "").replace("ARISTAS_REQ : 2\n", "")
    with pytest.raises(EdvrpError, match=r"tiny\.dat:4: no required edges listed"):
        parse_carp(text, "tiny.dat")


# -- capacitated: the classic CARP -------------------------------------------------------------------
#: CARP_total_cost optima of ../shared/external/known_values.csv (rafaelmartinelli/CARPData.jl@1a58b6d, LB = UB)
CARP_OPTIMUM = {"gdb1": 316, "kshs1": 14661, "E25": 1615}


def _header(text: str, key: str) -> float:
    return float(re.search(rf"{key}\s*:\s*(\S+)", text)[1])


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_capacitated_import_keeps_the_demands_and_the_capacity(name):
    text = (DATA / f"{name}.dat").read_text(encoding="latin-1")
    demands = [float(m[1]) for m in re.finditer(r"demanda\s+(\d+)", text)]
    inst = read_carp(DATA / f"{name}.dat", machines=2, capacitated=True)
    assert inst.capacitated and inst.refill_sites == (0,)
    assert inst.demand.tolist() == [0.0] + demands  # line i = the i-th required edge
    assert inst.capacity.tolist() == [_header(text, "CAPACIDAD")] * 2 and inst.refill_time.tolist() == [0.0, 0.0]
    assert inst.start_load.tolist() == [0.0, 0.0]
    plain = read_carp(DATA / f"{name}.dat", machines=2)
    assert plain.line_demand is None and not plain.capacitated and np.array_equal(plain.distance, inst.distance)


def test_capacitated_import_round_trip_and_explicit_fleet(tmp_path):
    inst = read_carp(DATA / "kshs1.dat", machines=1, capacitated=True)
    save_matrix(inst, tmp_path / "k.json")
    back = load_instance(tmp_path / "k.json")
    assert np.array_equal(back.demand, inst.demand) and back.machines == inst.machines
    assert back.refill_sites == (0,)
    own = unit_machines(2)
    fleet = (own[0].replace(capacity=1e6), own[1])
    got = read_carp(DATA / "kshs1.dat", machines=fleet, capacitated=True)
    assert got.capacity.tolist() == [1e6, _header((DATA / "kshs1.dat").read_text(), "CAPACIDAD")]


def test_a_demand_over_the_capacity_names_the_line():
    text = GOOD.replace("VERTICES : 3\n", "VERTICES : 3\nCAPACIDAD : 0.5\n")
    with pytest.raises(EdvrpError, match=r"^tiny.dat:7: required edge \(1, 2\) has demand 1, more than the capacity "
                                         r"0.5 \(CAPACIDAD 0.5\); no vehicle can serve it$"):
        parse_carp(text, "tiny.dat").to_instance(capacitated=True)
    assert not parse_carp(GOOD, "tiny.dat").to_instance(capacitated=True).capacitated  # no CAPACIDAD


def _carp_total(inst, plan) -> float:
    """Idle distance (detours to the depot included) plus the required edges' costs (= the work distance)."""
    from instances.evaluate import evaluate

    ev = evaluate(inst, plan)
    assert ev.work.sum() == pytest.approx(inst.line_length.sum())
    return float(ev.idle.sum() + inst.line_length.sum())


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_no_valid_plan_beats_the_known_carp_optimum(name):
    from instances.plans.construct import nearest_tour
    from instances.plans.refill import refill_plan
    from instances.solution import Solution
    from instances.validate import validate

    inst = read_carp(DATA / f"{name}.dat", machines=1, capacitated=True)
    rng = np.random.default_rng(7)
    tours = [list(nearest_tour(inst))]
    tours += [[(int(p), 0) for p in rng.permutation(np.arange(1, inst.n_lines + 1))] for _ in range(30)]
    best = np.inf
    for tour in tours:
        plan = refill_plan(inst, Solution([tour]), "distance")
        validate(inst, plan)
        assert plan.n_stops >= int(np.ceil(inst.demand.sum() / inst.capacity[0])) - 1
        best = min(best, _carp_total(inst, plan))
    assert best >= CARP_OPTIMUM[name]
    assert best <= 1.5 * CARP_OPTIMUM[name]  # the nearest tour with optimal stops is a fair CARP plan
