"""Turns (instances.geometry.turns): closed forms, an independent numeric reference, the passable area,
the farm's drivable d per turn profile and the headland check."""

from __future__ import annotations

import json
import math
from itertools import product
from pathlib import Path

import numpy as np
import pytest
import shapely

from instances.errors import EdvrpError
from instances.formats.farmio import instance_from_farm_dict
from instances.formats.io import load_instance
from instances.geometry.pipeline import build_farm
from instances.geometry.turns import (
    Pose,
    Segment,
    TurnPath,
    dubins_paths,
    entry_pose,
    exit_pose,
    fishtail_path,
    headland_turn_length,
    omega_turn_length,
    pi_turn_length,
    reeds_shepp_paths,
    reversed_path,
    shortest_turn,
    turn_paths,
)
from instances.machines import fleet

DEFAULT = Path(__file__).parents[3] / "instances" / "data" / "default_farm.json"
UP, DOWN = math.pi / 2, -math.pi / 2


# -- an integrator that shares nothing with the module ------------------------------------------
def integrate(start: Pose, steps: list[tuple[float, int, float]], r: float,
              n: int = 2001) -> tuple[float, float, float]:
    """End pose of controls (curvature sign -1/0/+1, gear, length) by composite Simpson quadrature of
    x' = g cos(theta), y' = g sin(theta), theta' = g k / r."""
    x, y, th = start.x, start.y, start.heading
    for k, g, ln in steps:
        s = np.linspace(0.0, ln, n)
        theta = th + g * k * s / r
        wts = np.ones(n)
        wts[1:-1:2], wts[2:-1:2] = 4.0, 2.0
        h = ln / (n - 1)
        x += g * float(wts @ np.cos(theta)) * h / 3
        y += g * float(wts @ np.sin(theta)) * h / 3
        th = th + g * k * ln / r
    return x, y, th


def controls(path: TurnPath) -> list[tuple[float, int, float]]:
    return [({"L": 1, "R": -1, "S": 0}[s.steer], s.gear, s.length) for s in path.segments]


def close(a: tuple[float, float, float], b: Pose, tol: float = 1e-6) -> bool:
    return math.hypot(a[0] - b.x, a[1] - b.y) <= tol and abs(math.remainder(a[2] - b.heading, 2 * math.pi)) <= tol


def random_pose(rng: np.random.Generator, span: float = 30.0) -> Pose:
    return Pose(float(rng.uniform(-span, span)), float(rng.uniform(-span, span)), float(rng.uniform(-4, 4)))


# -- closed forms ----------------------------------------------------------------------------------
@pytest.mark.parametrize("r", [4.0, 6.0, 9.0])
@pytest.mark.parametrize("s", [0.0, 3.0, 6.0, 12.0, 18.0, 24.0, 40.0])
def test_headland_turns_have_their_closed_forms(r, s):
    """Level U-turn from line 0 (heading up) to the line s to its right (heading down)."""
    start, goal = Pose(0.0, 0.0, UP), Pose(s, 0.0, DOWN)
    forward = dubins_paths(start, goal, r)[0].length
    back = turn_paths(start, goal, r, True)[0].length
    if s >= 2 * r:
        assert forward == pytest.approx(math.pi * r + s - 2 * r, abs=1e-9) == pi_turn_length(s, r)
    else:
        assert forward == pytest.approx(r * (3 * math.pi - 4 * math.asin((s + 2 * r) / (4 * r))), abs=1e-9)
        assert forward == pytest.approx(omega_turn_length(s, r), abs=1e-9)
    assert forward == pytest.approx(headland_turn_length(s, r), abs=1e-9)
    # with reversing: the fishtail (three-point) turn, pi r, when s < 2r; the pi turn beyond
    assert back == pytest.approx(headland_turn_length(s, r, True), abs=1e-9)
    assert back == pytest.approx(math.pi * r if s <= 2 * r else math.pi * r + s - 2 * r, abs=1e-9)


def test_omega_is_continuous_with_pi_and_seven_thirds_pi_r_on_the_spot():
    r = 6.0
    assert omega_turn_length(2 * r, r) == pytest.approx(pi_turn_length(2 * r, r))
    assert omega_turn_length(0.0, r) == pytest.approx(7 * math.pi * r / 3)
    with pytest.raises(EdvrpError):
        pi_turn_length(11.0, 6.0)


@pytest.mark.parametrize("s", [0.0, 4.0, 8.0, 12.0])
def test_fishtail_path_arrives_reversing_once(s):
    r = 6.0
    path = fishtail_path(Pose(0.0, 0.0, 0.0), s, r)
    assert path.length == pytest.approx(math.pi * r)
    assert close(integrate(Pose(0.0, 0.0, 0.0), controls(path), r), Pose(0.0, s, math.pi))
    assert path.cusps == (2 if s < 2 * r else 0)
    # it never reaches back past the line's end (x >= 0) nor more than r beyond it
    pts = path.points(0.01)
    assert pts[:, 0].min() >= -1e-9 and pts[:, 0].max() <= r + 1e-9


# -- the numeric reference ---------------------------------------------------------------------------
def test_every_closed_form_path_arrives_by_independent_integration():
    rng = np.random.default_rng(1)
    for _ in range(60):
        a, b, r = random_pose(rng), random_pose(rng), float(rng.uniform(2, 10))
        for path in dubins_paths(a, b, r)[:2] + reeds_shepp_paths(a, b, r)[:2]:
            assert close(integrate(a, controls(path), r), b, 1e-6), path.word
            assert all(s.gear == 1 for s in path.segments) or path in reeds_shepp_paths(a, b, r)


@pytest.mark.parametrize("reverse", [False, True])
def test_no_random_drivable_path_is_shorter_than_the_closed_form(reverse):
    """Dense random controls (up to 5 arcs and straights, gears +-1 when reversing): each one's end pose by
    quadrature; the closed form to that pose is never longer than the controls."""
    rng = np.random.default_rng(2 + reverse)
    r = 6.0
    start = Pose(0.0, 0.0, 0.0)
    slack = []
    for _ in range(400):
        steps = [(int(rng.integers(-1, 2)), int(rng.choice([-1, 1])) if reverse else 1,
                  float(rng.uniform(0, 3 * r))) for _ in range(int(rng.integers(1, 6)))]
        x, y, th = integrate(start, steps, r, n=401)
        best = turn_paths(start, Pose(x, y, th), r, reverse)[0].length
        total = sum(s[2] for s in steps)
        assert best <= total + 1e-6
        slack.append(total - best)
    assert min(slack) < 1e-6  # some random paths are optimal themselves (one arc, arc-straight ...)


def _shoot(start: Pose, goal: Pose, r: float, word: str, gears: tuple[int, ...], guesses) -> list[float]:
    """Lengths of every solution of the 3-segment ``word`` found by least squares from ``guesses``."""
    from scipy.optimize import least_squares

    k = [{"L": 1, "R": -1, "S": 0}[c] for c in word]

    def miss(v: np.ndarray) -> np.ndarray:
        x, y, th = integrate(start, list(zip(k, gears, v)), r, n=201)
        return np.array([x - goal.x, y - goal.y, r * math.remainder(th - goal.heading, 2 * math.pi)])

    out = []
    for g in guesses:
        sol = least_squares(miss, g, bounds=(0, 60 * r), xtol=1e-12, ftol=1e-12, gtol=1e-12)
        if np.abs(sol.fun).max() < 1e-6:
            out.append(float(sol.x.sum()))
    return out


def _dubins_reference(n: int, seed: int, grid: list[float]) -> None:
    rng = np.random.default_rng(seed)
    r = 5.0
    guesses = [np.array(g) * r for g in product(grid, repeat=3)]
    for _ in range(n):
        a, b = random_pose(rng, 20.0), random_pose(rng, 20.0)
        closed = dubins_paths(a, b, r)[0].length
        ref = []
        for word in ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL"):
            ref += _shoot(a, b, r, word, (1, 1, 1), guesses)
        assert ref, "the reference found no path"
        assert min(ref) >= closed - 1e-6
        assert min(ref) == pytest.approx(closed, abs=1e-5)


def test_dubins_matches_a_shooting_reference_on_random_poses():
    """The reference: for the six Dubins words, solve the end-pose equations by least squares from a grid of
    starting lengths (quadrature, no closed form); its best length is >= the closed form (every solution
    drives) and equal to it within 1e-5 m (the closed form is optimal)."""
    _dubins_reference(3, 4, [0.5, 3.0])


@pytest.mark.slow
def test_dubins_matches_a_shooting_reference_on_many_random_poses():
    _dubins_reference(25, 7, [0.5, 2.0, 5.0])


def test_reeds_shepp_matches_a_shooting_reference_on_headland_poses():
    """As below on two poses, C|C|C words only (the fishtail family)."""
    _reeds_shepp_reference(2, ("LRL", "RLR"), 8)


@pytest.mark.slow
def test_reeds_shepp_matches_a_shooting_reference_on_more_headland_poses():
    _reeds_shepp_reference(4, ("LRL", "RLR", "LSL", "RSR", "LSR", "RSL"), 2)


def _reeds_shepp_reference(n: int, words: tuple[str, ...], seed: int) -> None:
    """U-turn poses (lines s apart, entrances up to 10 m out of level): the reference over C|C|C and CSC
    words with every gear pattern is >= the Reeds-Shepp length, and equal to it within 1e-5 m where the
    optimum has three pieces (four- and five-piece words are beyond this reference)."""
    rng = np.random.default_rng(seed)
    r = 6.0
    guesses = [np.array(g) for g in product([0.3 * r, 1.5 * r, 4 * r], repeat=3)]
    matched = 0
    for _ in range(n):
        s, dl = float(rng.uniform(0, 2 * r)), float(rng.uniform(-3, 3))
        a, b = Pose(0.0, 0.0, UP), Pose(s, dl, DOWN)
        best = reeds_shepp_paths(a, b, r)[0]
        closed = best.length
        ref = []
        for word, gears in product(words, product((1, -1), repeat=3)):
            ref += _shoot(a, b, r, word, gears, guesses[::3])
        assert min(ref) >= closed - 1e-6
        if len(best.segments) <= 3:  # the optimum is a word the reference searches
            assert min(ref) == pytest.approx(closed, abs=1e-5)
            matched += 1
    assert matched >= n // 2 + 1


def test_reversed_path_is_the_same_curve_driven_the_other_way():
    rng = np.random.default_rng(6)
    for _ in range(20):
        a, b = random_pose(rng), random_pose(rng)
        for path in (dubins_paths(a, b, 6.0)[0], reeds_shepp_paths(a, b, 6.0)[0]):
            back = reversed_path(path)
            e = back.end()
            assert close((e.x, e.y, e.heading), Pose(a.x, a.y, a.heading + math.pi), 1e-9)
            assert back.length == pytest.approx(path.length)
            assert np.allclose(back.points(0.1)[::-1][[0, -1]], path.points(0.1)[[0, -1]])


def test_shortest_turn_honours_the_inside_test():
    start, goal = Pose(0.0, 0.0, UP), Pose(12.0, 0.0, DOWN)
    # with reversing the single reverse half-circle below the line (into the crop) is as short as the pi turn
    above = shortest_turn(start, goal, 6.0, True, lambda p: bool((p[:, 1] >= -1e-9).all()))
    assert above is not None and above.length == pytest.approx(6 * math.pi)
    assert (above.points()[:, 1] >= -1e-9).all()
    assert shortest_turn(start, goal, 6.0, False, lambda p: False) is None


# -- on farms --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def default_farm():
    return load_instance(DEFAULT).farm


def _passable(farm, f):
    work = farm.working_areas[f]
    return farm.fields[f].difference(work)


@pytest.mark.parametrize("key", [(6.0, False), (6.0, True), (9.0, False)])
def test_every_turn_of_the_default_farm_stays_in_the_headland(default_farm, key):
    dd = default_farm.drivable(*key)
    assert dd.turns
    regions = {f: _passable(default_farm, f) for f in range(default_farm.n_fields)}
    for (i, a, j, b), path in dd.turns.items():
        f = default_farm.lines[i - 1].field
        assert default_farm.lines[j - 1].field == f and a == b
        pts = path.points(0.01 * path.radius)  # 10 x denser than the selection sampled it
        gap = shapely.distance(regions[f], shapely.points(pts))
        assert gap.max() <= 0.01, (i, a, j, b, path.word)
        assert close(integrate(path.start, controls(path), path.radius), entry_pose(default_farm, j, b), 1e-6)
        assert dd.distance[i, j, a, b] == path.length == dd.distance[j, i, b, a]
    # the road routes are graph paths: out along the connector and in along the other
    xy = default_farm.transition_xy(1, 0, 30, 1, *key)
    assert np.allclose(xy[0], default_farm.entrance_xy(1, 0)) and np.allclose(xy[-1], default_farm.entrance_xy(30, 1))


def test_drivable_distance_is_symmetric_and_never_below_straight_d(default_farm):
    d0 = default_farm.distance()
    for key in [(4.0, False), (6.0, True)]:
        d = default_farm.drivable(*key).distance
        assert np.array_equal(d, d.transpose(1, 0, 3, 2))
        assert (d >= d0 - 1e-9).all()
        assert (d[0, :, 0] == d[0, :, 1]).all()


def test_radius_zero_is_todays_d_exactly(default_farm):
    inst = load_instance(DEFAULT)
    assert default_farm.drivable(0.0).distance is default_farm.distance()
    again = default_farm.to_instance(tuple(m.replace(turning_radius=0.0, reverse=True) for m in inst.machines))
    assert np.array_equal(again.distance, inst.distance) and again.profile_distance is None


def test_a_mixed_fleet_gets_one_profile_per_turn_key(default_farm):
    ms = fleet("paper4")
    ms = tuple(m.replace(turning_radius=r, reverse=v) for m, r, v in
               zip(ms, [0.0, 6.0, 6.0, 9.0], [False, False, False, True]))
    inst = default_farm.to_instance(ms)
    assert inst.n_profiles == 3
    assert list(inst.machine_profile) == [0, 1, 1, 2]
    assert np.array_equal(inst.machine_distance(0), default_farm.distance())
    assert np.array_equal(inst.machine_distance(3), default_farm.drivable(9.0, True).distance)
    assert np.array_equal(inst.distance, inst.profile_distance.min(axis=0))


def test_r6_on_12m_swaths_makes_adjacent_transitions_longer_than_12m():
    farm = build_farm([[(0, 0), (300, 0), (300, 160), (0, 160)]], 12, headland=24, depot=(0, 0), angles=[0.0])
    d0, d = farm.distance(), farm.drivable(6.0).distance
    pairs = [(ln.id, m.id) for ln in farm.lines for m in farm.lines if m.rank == ln.rank + 1]
    assert pairs
    for i, j in pairs:
        for a in (0, 1):
            assert d0[i, j, a, a] == pytest.approx(12.0)
            assert d[i, j, a, a] == pytest.approx(6 * math.pi)  # s = 2r: the pi turn, pi r
            assert d[i, j, a, a] > 12.0
    # two lines apart (s = 24 = 4r): pi r + 12
    assert d[1, 3, 0, 0] == pytest.approx(6 * math.pi + 12)
    # with r = 9 (s = 12 < 2r) forward only: the omega turn; reversing: the fishtail, 9 pi
    assert farm.drivable(9.0).distance[1, 2, 0, 0] == pytest.approx(omega_turn_length(12, 9))
    assert farm.drivable(9.0, True).distance[1, 2, 0, 0] == pytest.approx(9 * math.pi)


def _farm_dict(r: float, headland: float = 12.0) -> dict:
    return {"format": "edvrp-instance/1", "name": "t", "swath_width": 12, "headland": headland,
            "fields": [{"outline": [[0, 0], [200, 0], [200, 120], [0, 120]], "angle": 0.0}],
            "depot": [0, 0],
            "machines": [{"name": "small", "work_speed": 2, "idle_speed": 4, "work_fuel": 1, "idle_fuel": 1},
                         {"name": "combine", "work_speed": 2, "idle_speed": 4, "work_fuel": 1, "idle_fuel": 1,
                          "turning_radius": r}]}


def test_farm_file_turning_radius_builds_profiles():
    inst = instance_from_farm_dict(_farm_dict(6.0), "t.json")
    assert inst.n_profiles == 2 and list(inst.machine_profile) == [0, 1]
    i, j = 1, 2
    assert inst.machine_distance(1)[i, j, 0, 0] == pytest.approx(6 * math.pi)
    assert inst.machine_distance(0)[i, j, 0, 0] == pytest.approx(12.0)
    assert json.dumps(_farm_dict(6.0))  # plain JSON


def test_a_radius_wider_than_the_headland_is_an_error_naming_file_machine_and_field():
    with pytest.raises(EdvrpError, match=r"^t\.json: machines\[1\] \(combine\): turning_radius 13 m .*"
                                         r"12 m headland of fields\[0\]"):
        instance_from_farm_dict(_farm_dict(13.0), "t.json")


def test_turn_poses_leave_and_enter_along_the_lines(default_farm):
    ln = default_farm.lines[0]
    (x0, y0), (x1, y1) = ln.entrances
    out, into = exit_pose(default_farm, 1, 1), entry_pose(default_farm, 1, 0)
    assert (out.x, out.y) == (x1, y1) and (into.x, into.y) == (x0, y0)
    assert out.heading == pytest.approx(into.heading) == pytest.approx(math.atan2(y1 - y0, x1 - x0))
    assert Segment("S", 1, 2.0).length == 2.0


def _field_collection():
    from tests.helpers import Drawer, collection, rectangle

    d = Drawer(metric=True)
    return collection(d.field(rectangle(0, 0, 240, 120), swath_angle_deg=0), d.depot((0, 0)))


def test_geojson_turning_radius_and_reverse_apply_to_every_machine():
    from instances.formats.geojson_in import parse_geojson

    inst = parse_geojson(_field_collection(), 12.0, 24.0, metric=True, fleet="paper4", turning_radius=9.0,
                         reverse=True)
    assert all(m.turning_radius == 9.0 and m.reverse for m in inst.machines)
    assert inst.n_profiles == 1 and inst.profile_distance is None  # one profile: d is its d
    assert inst.distance[1, 2, 0, 0] == pytest.approx(9 * math.pi)  # s = 12 < 2r: the fishtail
    straight = parse_geojson(_field_collection(), 12.0, 24.0, metric=True, fleet="paper4")
    assert straight.distance[1, 2, 0, 0] == pytest.approx(12.0)


def test_geojson_radius_wider_than_the_headland_names_file_machine_and_field():
    from instances.formats.geojson_in import parse_geojson

    with pytest.raises(EdvrpError, match=r"^farm\.geojson: machines\[0\] \(\w+\): turning_radius 30 m is wider "
                                         r"than the 24 m headland of features\[0\]"):
        parse_geojson(_field_collection(), 12.0, 24.0, metric=True, fleet="paper4", turning_radius=30.0,
                      where="farm.geojson")
    with pytest.raises(EdvrpError, match="--turning-radius"):
        parse_geojson(_field_collection(), 12.0, 24.0, metric=True, fleet="paper4", turning_radius=-1.0)


def _mixed_plan(default_farm):
    from instances.solution import Solution

    ms = tuple(m.replace(turning_radius=r) for m, r in zip(fleet("paper4"), [0.0, 6.0, 9.0, 6.0]))
    inst = default_farm.to_instance(ms)
    lines = [ln.id for ln in default_farm.lines]
    routes = [[(i, k % 2) for k, i in enumerate(lines[q::4])] for q in range(4)]
    return inst, Solution(tuple(tuple(r) for r in routes))


def test_geojson_export_draws_the_curves_with_the_machines_own_distances(default_farm):
    from instances.evaluate import evaluate
    from instances.formats.geojson_out import to_geojson

    inst, sol = _mixed_plan(default_farm)
    ev = evaluate(inst, sol)
    legs = [f for f in to_geojson(inst, sol, lonlat=False)["features"] if f["properties"].get("kind") == "leg"]
    for k in range(4):
        idle = [f for f in legs if f["properties"]["machine_index"] == k and f["properties"]["leg"] == "idle"]
        assert sum(f["properties"]["idle_m"] for f in idle) == pytest.approx(float(ev.idle[k]), rel=1e-9)
        for f in idle:
            xy = np.asarray(f["geometry"]["coordinates"], dtype=float)
            drawn = float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0
            # a sampled curve is a little shorter than its arcs (chords r/20 long: < 0.01 %)
            assert drawn == pytest.approx(f["properties"]["idle_m"], rel=2e-4, abs=1e-6)
    # machine 1 (r = 6) drives curves: some leg has many points
    curved = [f for f in legs if f["properties"]["machine_index"] == 1 and f["properties"]["leg"] == "idle"]
    assert max(len(f["geometry"]["coordinates"]) for f in curved) > 20


def test_render_draws_the_curves(default_farm, tmp_path):
    import matplotlib.pyplot as plt

    from instances.plotting.render import _route, render

    inst, sol = _mixed_plan(default_farm)
    out = tmp_path / "plan.svg"
    render(inst, sol, out)
    assert out.stat().st_size > 0
    # machine 1 (r = 6): every idle leg drawn is the transition as it drives it, curves included
    fig, ax = plt.subplots()
    route = sol.routes[1]
    _route(ax, default_farm, (0, 0), route, (0, 0), "C1", turn=(6.0, False))
    drawn = [ln.get_xydata() for ln in ax.get_lines()]
    plt.close(fig)
    prev = (0, 0)
    curves = 0
    for p, e in route:
        want = default_farm.transition_xy(prev[0], prev[1], p, e, 6.0, False)
        assert any(x.shape == want.shape and np.allclose(x, want) for x in drawn)
        curves += (prev[0], prev[1], p, e) in default_farm.drivable(6.0).turns
        prev = (p, 1 - e)
    assert curves >= 1


def test_farm_file_round_trip_keeps_the_profiles(tmp_path):
    from instances.formats.farmio import instance_to_farm_dict

    inst = instance_from_farm_dict(_farm_dict(6.0), "t.json")
    d = instance_to_farm_dict(inst)
    assert d["machines"][1]["turning_radius"] == 6.0 and "turning_radius" not in d["machines"][0]
    again = instance_from_farm_dict(json.loads(json.dumps(d)), "t2.json")
    assert list(again.machine_profile) == [0, 1]
    assert np.array_equal(again.profile_distance, inst.profile_distance)


def test_a_crop_corner_between_two_samples_rejects_the_turn():
    """On this farm a reversing r = 12 m turn once cut a working-area corner by 7.8 cm between two of its
    sample points; the polyline test catches it."""
    from instances.generate.generator import generate_instance

    farm = generate_instance(fields=6, seed=5).farm
    dd = farm.drivable(12.0, True)
    for (i, _, _, _), path in dd.turns.items():
        region = _passable(farm, farm.lines[i - 1].field)
        assert shapely.distance(region, shapely.points(path.points(0.01 * path.radius))).max() <= 0.01


def test_a_tiny_radius_is_nearly_straight_and_samples_few_points():
    farm = build_farm([[(0, 0), (300, 0), (300, 160), (0, 160)]], 12, headland=24, depot=(0, 0), angles=[0.0])
    dd = farm.drivable(0.01)
    assert dd.distance[1, 2, 0, 0] == pytest.approx(12 + (math.pi - 2) * 0.01)
    assert dd.distance[1, 5, 0, 0] == pytest.approx(48 + (math.pi - 2) * 0.01)
    assert max(len(p.points()) for p in dd.turns.values()) < 200
