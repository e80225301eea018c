"""Helpers shared by the tests (not a test module; fixtures live in ``tests/conftest.py``).

* paths of the test data and the repository;
* :func:`hand_instance` -- a two-line instance small enough to score by hand;
* :func:`naive_optimum` -- the optimum by enumerating every plan (L <= 4);
* :func:`assert_metric` -- the properties of a metric distance tensor;
* :func:`assert_no_edge_on_a_line` -- no passable edge crosses a working line;
* :func:`assert_proven_optimal` -- a solver's result is the proven optimum;
* :class:`Drawer`, :func:`feature`, :func:`collection`, :func:`rectangle` -- small GeoJSON farms;
* :func:`assert_population_ok`, :func:`two_rows_instance`, :func:`reference_greedy` -- OGA checks;
* :func:`random_plan` -- a uniformly random valid plan;
* :func:`json_blocks`, :func:`check_format_examples` -- the format examples of docs/ are true.
* :func:`run_replan_example` -- the re-planning recipe's commands run as written.
"""

from __future__ import annotations

import itertools
import json
import re
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from instances.evaluate import batch_evaluate, evaluate
from instances.instance import Instance
from instances.machines import Machine
from instances.objectives import objective_index
from instances.solution import Solution
from instances.validate import validate

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
DATA = Path(__file__).resolve().parent / "data"
CARP = DATA / "carp"
EXAMPLES = ROOT / "instances" / "data" / "examples"
EXAMPLE_NAMES = ("two_fields", "l_field_road", "pond_field")


# -- a hand-computed instance ------------------------------------------------------------
#: Points: depot O; line 1 (length 100) with ends 1a (entrance 0) and 1b (entrance 1); line 2
#: (length 50) with ends 2a, 2b. Symmetric distances as below, 1a-1b 100, 2a-2b 50.
HAND_PAIRS = {("O", "1a"): 10, ("O", "1b"): 30, ("O", "2a"): 20, ("O", "2b"): 40,
              ("1a", "2a"): 15, ("1a", "2b"): 25, ("1b", "2a"): 35, ("1b", "2b"): 5,
              ("1a", "1b"): 100, ("2a", "2b"): 50}


def capacitated_state(K: Any, inst: Instance, objective: str) -> tuple[Any, Any, Any]:
    """(kernel machines, S, WS): the memetic kernels' state ``K.new_state`` of a capacitated instance (``K`` the
    kernel module, compiled, or ``memetic_kernels.interpreted()``)."""
    from heuristics.memetic import capacity_columns, kernel_machines

    km = kernel_machines(inst, objective)
    qcap, used, gamma = capacity_columns(inst, objective)
    S, WS = K.new_state(inst.n_lines, inst.n_machines, np.array(inst.flat_distance), np.array(inst.line_length),
                        km.alpha, km.beta, inst.line_field, km.off, km.em, km.node, capacity=qcap, start_load=used,
                        gamma=gamma, demand=np.array(inst.demand), sites=np.array(inst.sites, np.int64))
    return km, S, WS


def hand_instance() -> Instance:
    """The hand example: machines (v_w, v_v, c_w, c_v) M1 (2, 5, 0.01, 0.004), M2 (1, 4, 0.008, 0.005).

    Symmetric distances: O-1a 10, O-1b 30, O-2a 20, O-2b 40, 1a-2a 15, 1a-2b 25,
    1b-2a 35, 1b-2b 5, 1a-1b 100, 2a-2b 50.
    """
    def point(i: int, a: int) -> str:
        return "O" if i == 0 else f"{i}{'ab'[a]}"

    def dist(u: str, v: str) -> float:
        return 0.0 if u == v else float(HAND_PAIRS.get((u, v), HAND_PAIRS.get((v, u))))

    d = np.array([[[[dist(point(i, a), point(j, b)) for b in (0, 1)] for a in (0, 1)]
                   for j in range(3)] for i in range(3)])
    machines = (Machine("M1", 2.0, 5.0, 0.01, 0.004), Machine("M2", 1.0, 4.0, 0.008, 0.005))
    return Instance("hand", np.array([0.0, 100.0, 50.0]), d, machines)


# -- brute force by enumeration ----------------------------------------------------------------
def naive_optimum(instance: Instance, objective: str) -> tuple[float, Solution]:
    """Enumerate all permutations x entrance vectors x splits (empty routes allowed).

    Splits are the M-1 sorted cut points in 0..L with repetition (a repeated cut
    is an empty route). Scored with the batch evaluator; the best plan is
    re-scored with the scalar evaluator.
    """
    L, M = instance.n_lines, instance.n_machines
    perms = np.array(list(itertools.permutations(range(1, L + 1))), dtype=np.int64)
    ents = np.array(list(itertools.product((0, 1), repeat=L)), dtype=np.int64)
    cuts = np.array(list(itertools.combinations_with_replacement(range(L + 1), M - 1)),
                    dtype=np.int64).reshape(-1 if M > 1 else 1, M - 1)
    P = len(perms) * len(ents) * len(cuts)
    ip, ie, ic = np.unravel_index(np.arange(P), (len(perms), len(ents), len(cuts)))
    vals = batch_evaluate(instance, perms[ip], ents[ie], cuts[ic])[:, objective_index(objective)]
    b = int(vals.argmin())
    best = Solution.from_chromosome(perms[ip[b]], ents[ie[b]], cuts[ic[b]])
    assert np.isclose(evaluate(instance, best).value(objective), vals[b], rtol=1e-12)
    return float(vals[b]), best


def random_plan(rng: np.random.Generator, instance: Instance) -> Solution:
    """A uniformly random plan: order, entrances and cut points (empty routes allowed)."""
    L, M = instance.n_lines, instance.n_machines
    lines = rng.permutation(np.arange(1, L + 1))
    ent = rng.integers(0, 2, L)
    cuts = np.sort(rng.integers(0, L + 1, M - 1))
    return Solution.from_chromosome(lines, ent, cuts)


# -- properties -----------------------------------------------------------------------------
def assert_metric(inst: Instance) -> None:
    """d[i][j][a][b] == d[j][i][b][a], finite, >= 0, zero on the diagonal, one depot point, triangle."""
    d = inst.distance
    n = inst.n_lines + 1
    assert d.shape == (n, n, 2, 2)
    assert np.allclose(d, d.transpose(1, 0, 3, 2))
    assert np.all(np.isfinite(d)) and np.all(d >= 0)
    assert np.allclose(d[np.arange(n), np.arange(n), [0], [0]], 0)  # d[i][i][a][a] = 0
    assert np.array_equal(d[0, :, 0], d[0, :, 1])  # the depot is one point
    assert inst.obeys_triangle(1e-9)


def assert_no_edge_on_a_line(farm: Any) -> None:
    """No passable edge overlaps or crosses a working line except at the line's two ends."""
    import shapely
    from shapely.geometry import LineString

    inner = []
    for wl in farm.lines:
        (x0, y0), (x1, y1) = wl.entrances
        t = 1e-6 / wl.length
        inner.append(LineString([(x0 + t * (x1 - x0), y0 + t * (y1 - y0)), (x1 - t * (x1 - x0), y1 - t * (y1 - y0))]))
    edges = farm.edges_xy()
    geoms = np.array([LineString([p, q]) for p, q, _ in edges])
    tree = shapely.STRtree(inner)
    hits = tree.query(geoms, predicate="intersects")
    assert hits.shape[1] == 0, [(edges[e], farm.lines[k].id) for e, k in hits.T[:5]]


def assert_proven_optimal(inst: Instance, res: Any, objective: str, optimum: float, *,
                          model: str | None = None, rel: float = 1e-6) -> None:
    """An exact solver's :class:`~instances.result.Result`: valid, re-scored, status optimal, the optimum,
    bound <= optimum <= value, gap within the solver's tolerance; ``model`` the MIP model that ran."""
    from instances.result import Status

    validate(inst, res.solution)
    value = evaluate(inst, res.solution).value(objective)
    assert res.value == res.values[objective] == pytest.approx(value, rel=1e-12)
    assert res.objective == objective
    assert res.status == Status.OPTIMAL, res.status
    assert value == pytest.approx(optimum, rel=rel, abs=1e-9)
    assert res.bound is not None and res.bound <= optimum * (1 + rel) + 1e-9
    assert optimum <= value * (1 + 1e-9) + 1e-9
    assert 0.0 <= res.gap <= 1e-5
    if model is not None:
        assert res.stats.model == model, res.stats


# -- GeoJSON farms ----------------------------------------------------------------------------------
class Drawer:
    """Metres in a local azimuthal equidistant frame (y = true north at the origin) -> lon/lat."""

    def __init__(self, lon0: float = 11.62, lat0: float = 48.21, metric: bool = False):
        from pyproj import Transformer

        self.metric = metric
        local = f"+proj=aeqd +lat_0={lat0} +lon_0={lon0} +datum=WGS84 +units=m"
        self._inv = Transformer.from_crs(local, "EPSG:4326", always_xy=True)

    def pts(self, xy: Sequence[Sequence[float]]) -> list[list[float]]:
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        if self.metric:
            return p.tolist()
        lon, lat = self._inv.transform(p[:, 0], p[:, 1])
        return np.column_stack([lon, lat]).tolist()

    def ring(self, xy: Sequence[Sequence[float]]) -> list[list[float]]:
        r = self.pts(xy)
        return r + [r[0]]

    def field(self, outer, holes=(), **props: Any) -> dict:
        return feature("Polygon", [self.ring(outer)] + [self.ring(h) for h in holes], role="field", **props)

    def depot(self, xy, **props: Any) -> dict:
        return feature("Point", self.pts([xy])[0], role="depot", **props)

    def road(self, xy, **props: Any) -> dict:
        return feature("LineString", self.pts(xy), role="road", **props)


def feature(geom_type: str, coords: Any, **props: Any) -> dict:
    return {"type": "Feature", "properties": props, "geometry": {"type": geom_type, "coordinates": coords}}


def collection(*features: dict, **members: Any) -> dict:
    return {"type": "FeatureCollection", **members, "features": list(features)}


def rectangle(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float]]:
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


# -- OGA ------------------------------------------------------------------------------------
def assert_population_ok(lines: np.ndarray, ent: np.ndarray, cuts: np.ndarray, L: int, M: int) -> None:
    """Every row is a permutation of 1..L with 0/1 entrances and M-1 sorted cuts in 0..L."""
    P = lines.shape[0]
    assert lines.shape == (P, L) and ent.shape == (P, L) and cuts.shape == (P, M - 1)
    assert (np.sort(lines, axis=1) == np.arange(1, L + 1)).all()
    assert np.isin(ent, (0, 1)).all()
    assert (np.diff(cuts, axis=1) >= 0).all() and (cuts >= 0).all() and (cuts <= L).all()


def two_rows_instance(n: int = 2, machines: int = 1) -> Instance:
    """n vertical lines x = 10 i, entrance 0 at y = 0 and entrance 1 at y = 100; depot (0, 0)."""
    pts = [(0.0, 0.0), (0.0, 0.0)] + [(10.0 * i, y) for i in range(1, n + 1) for y in (0.0, 100.0)]
    P = np.array(pts)
    D = np.linalg.norm(P[:, None] - P[None, :], axis=2)
    d = D.reshape(n + 1, 2, n + 1, 2).transpose(0, 2, 1, 3)
    fleet = tuple(Machine(f"M{k}", 2.0 + k, 5.0, 0.01, 0.005) for k in range(machines))
    return Instance("rows", np.r_[0.0, np.full(n, 100.0)], d, fleet,
                    line_field=np.r_[-1, np.zeros(n, int)], line_rank=np.r_[0, np.arange(n)])


def reference_greedy(instance: Instance, lines, ent, cuts) -> np.ndarray:
    """Plain-loop greedy path, straight from the paper's description (each machine from its start)."""
    d = instance.distance
    out = np.array(ent).copy()
    b = [0, *list(cuts), len(lines)]
    for k, (a, c) in enumerate(zip(b[:-1], b[1:])):
        x = None
        s = instance.machines[k].start
        for j in range(a, c):
            p = lines[j]
            c0, c1 = (d[s, p, 0, 0], d[s, p, 0, 1]) if x is None else (d[x[0], p, x[1], 0], d[x[0], p, x[1], 1])
            e = 1 if c1 < c0 else 0 if c0 < c1 else out[j]
            out[j] = e
            x = (p, 1 - e)
    return out


# -- the format examples of docs/ ------------------------------------------------------
def json_blocks(*paths: Path) -> list[dict]:
    """The ```json blocks of the markdown files ``paths``, parsed, in order."""
    return [json.loads(b) for p in paths for b in re.findall(r"```json\n(.*?)```", p.read_text(), re.S)]


def check_format_examples(blocks: Sequence[dict]) -> None:
    """The format examples among ``blocks`` are true.

    * the ``edvrp-matrix/1`` example and the ``edvrp-solution/1`` example (a plan of it) score as stated, the
      stated bound is brute force's optimum, and the documented keys are exactly the keys a result is written
      with (``edvrp solve --json`` / ``-o``);
    * the first ``edvrp-instance/1`` example (two fields) loads into the lines and distances the text states;
    * the ``edvrp-matrix/2`` example scores as stated, and the second ``edvrp-instance/1`` example (with a
      yard) loads with M2 at the barn.
    """
    from instances.formats.farmio import instance_from_farm_dict
    from instances.formats.io import instance_from_dict, solution_from_dict
    from models.brute import solve_brute

    by_format = {b["format"]: b for b in blocks}
    assert {"edvrp-instance/1", "edvrp-matrix/1", "edvrp-matrix/2", "edvrp-solution/1"} <= set(by_format)
    inst = instance_from_dict(by_format["edvrp-matrix/1"], "example")
    raw = by_format["edvrp-solution/1"]
    sol = solution_from_dict(raw, "example")
    assert evaluate(inst, sol).values == pytest.approx(sol.values, rel=1e-12)
    best = solve_brute(inst, sol.objective)
    assert raw["bound"] == pytest.approx(best.value) and raw["status"] == "optimal" and raw["gap"] == 0.0
    assert sol.values[sol.objective] == pytest.approx(raw["bound"]) == raw["value"]
    assert set(raw) == set(best.to_dict())
    assert set(raw["stats"]) == set(best.to_dict()["stats"])

    farms = [b for b in blocks if b["format"] == "edvrp-instance/1"]
    f = instance_from_farm_dict(farms[0], "example")
    d = f.distance
    assert f.n_lines == 26 and f.line_field.tolist() == [-1] + [0] * 13 + [1] * 13
    assert [ln.entrances for ln in f.farm.lines][13] == ((324.0, 28.0), (576.0, 28.0))
    assert (d[0, 1, 0, 0], d[1, 2, 0, 0], d[1, 2, 0, 1]) == pytest.approx((52, 12, 416))

    m2 = instance_from_dict(by_format["edvrp-matrix/2"], "example")
    ev = evaluate(m2, Solution([[(1, 0), (2, 1)], []]))
    assert ev.idle.tolist() == pytest.approx([37.0, 0.0]) and ev.time.tolist() == pytest.approx([92.4, 0.0])
    y = instance_from_farm_dict(farms[1], "example")
    L = y.n_lines
    assert y.n_yards == 1 and y.start_node.tolist() == [0, L + 1] and y.ready_s.tolist() == [0.0, 1800.0]


def run_replan_example(text: str, cli, tmp_path: Path) -> None:
    """The re-planning recipe's first command block in ``text`` (plan, a breakdown at half the makespan,
    re-plan, render, the OGA re-plan) runs as written with 5 s time limits, in ``tmp_path`` (the caller
    changes into it); the breakdown time is half the makespan of the plan made here."""
    import shlex

    from instances.formats.io import load_instance, load_solution

    block = re.search(r"Recipe: re-planning after a breakdown\n.*?```\n(.*?)```", text, re.S).group(1)
    lines = [ln.split("#")[0].strip() for ln in block.strip().splitlines()]
    farm = str(ROOT / "instances" / "data" / "default_farm.json")
    half = None
    for line in lines:
        argv = shlex.split(line)
        assert argv[0] == "edvrp"
        argv = [farm if a == "instances/data/default_farm.json" else a for a in argv[1:]]
        if "--at" in argv:
            argv[argv.index("--at") + 1] = repr(half)
        if "--time-limit" in argv:
            argv[argv.index("--time-limit") + 1] = "5"
        code, out, err = cli(*argv)
        assert code == 0, (line, err)
        if argv[0] == "evaluate":
            ms = evaluate(load_instance(farm), load_solution(tmp_path / "plan.json")).makespan
            half = ms / 2
            assert f"time {ms:.3f} s" in out
        if argv[0] == "replan":
            assert "certified gap of the new plan" in out and "combined (done + new)" in out
    inst = load_instance(farm)
    r = load_instance(tmp_path / "residual.json")
    assert r.line_ids is not None and r.n_machines == inst.n_machines - 1
    assert (tmp_path / "replan.png").stat().st_size > 10_000


# -- random instances the kernel tests share ----------------------------------------------
def asymmetric(rng: np.random.Generator, L: int, M: int) -> Instance:
    """A non-metric, asymmetric random matrix (some forward legs scaled up)."""
    from instances.generate.random_matrix import random_matrix_instance

    base = random_matrix_instance(rng, L, M, break_triangle=True)
    d = base.distance.copy()
    mask = rng.random(d.shape[:2]) < 0.3
    mask[0, :] = mask[:, 0] = False
    d[mask] *= rng.uniform(1.0, 2.0, (int(mask.sum()), 2, 2))
    return Instance("asym", base.line_length, d, base.machines)


def yard_instance(seed: int, L: int = 7, M: int = 3) -> Instance:
    """Lines, 2 yards and ready times; machine 0 starts and ends at the first yard, the others end there
    (the end node is an index beyond the lines: the read of issue 30)."""
    from instances.generate.random_matrix import random_matrix_instance

    rng = np.random.default_rng(seed)
    base = random_matrix_instance(rng, L, M, yards=2, ready=100.0, break_triangle=bool(seed % 2))
    yard = L + 1
    machines = tuple(m.replace(start=yard, end=yard) if k == 0 else m.replace(end=yard)
                     for k, m in enumerate(base.machines))
    return Instance(f"yards-{seed}", base.line_length, base.distance, machines)


def capacitated_plans(instance: Instance, objective: str) -> Iterator[Solution]:
    """Every plan of a tiny capacitated instance (L <= 5) that :func:`capacitated_optimum` scores: every
    assignment and order of the lines, each route with its optimal refill stops and entrances for
    ``objective`` (:func:`instances.plans.refill.place_refills`, exact for a fixed order)."""
    from instances.plans.refill import place_refills

    L, M = instance.n_lines, instance.n_machines
    for perm in itertools.permutations(range(1, L + 1)):
        for cuts in itertools.combinations_with_replacement(range(L + 1), M - 1):
            bounds = [0, *cuts, L]
            routes, refills = [], []
            for k in range(M):
                got = place_refills(instance, [(p, 0) for p in perm[bounds[k]:bounds[k + 1]]], objective, k)
                if got is None:
                    break
                routes.append(got.route)
                refills.append(got.stops)
            else:
                yield Solution(tuple(routes), refills=tuple(refills))


def capacitated_optimum(instance: Instance, objective: str) -> float:
    """The optimum of a tiny capacitated instance (L <= 5) over :func:`capacitated_plans`."""
    return min((evaluate(instance, plan).value(objective) for plan in capacitated_plans(instance, objective)),
               default=float("inf"))


def split_by_enumeration(instance: Instance, tour: Sequence[int], objective: str) -> float:
    """The best split of the giant tour ``tour`` by enumeration: every machine order and cut points, each piece
    with its optimal entrances and refill stops on its machine's own d
    (:func:`instances.plans.refill.place_refills`), scored by the evaluator (the split DPs' reference)."""
    from instances.plans.refill import place_refills

    L, M = instance.n_lines, instance.n_machines
    best = float("inf")
    for order in itertools.permutations(range(M)):
        for cuts in itertools.combinations_with_replacement(range(L + 1), M - 1):
            bounds = [0, *cuts, L]
            routes: list = [()] * M
            refills: list = [()] * M
            for r, k in enumerate(order):
                got = place_refills(instance, [(int(p), 0) for p in tour[bounds[r]:bounds[r + 1]]], objective, k)
                routes[k], refills[k] = got.route, got.stops
            best = min(best, evaluate(instance, Solution(tuple(routes), refills=tuple(refills))).value(objective))
    return best
