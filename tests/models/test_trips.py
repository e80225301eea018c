"""The capacitated trip bound: never above the optimum, its pricing against enumeration of trips."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from instances.formats.carp import read_carp
from instances.generate.random_matrix import tiny_capacity_instance, tiny_profile_instance
from models.trips import TripBoundParams, trip_bound
from models.trips.bound import (
    _positions,
    crossings,
    cut_rhs,
    separate_capacity_cuts,
    trip_branch_and_bound,
    trip_classes,
)
from models.trips.pricing import price, price_ng, trip_cost
from tests.helpers import CARP, capacitated_optimum

SEEDS = [s for s in range(40) if tiny_capacity_instance(s).n_lines <= 5]


@pytest.mark.parametrize("objective", ["distance", pytest.param("fuel", marks=pytest.mark.slow)])  # 6-11 s each
@pytest.mark.parametrize("ng", [8, pytest.param(0, marks=pytest.mark.slow)])
def test_the_trip_bound_is_never_above_the_optimum(objective: str, ng: int) -> None:
    gaps, plain_gaps = [], []
    for seed in SEEDS:
        inst = tiny_capacity_instance(seed)
        got = trip_bound(inst, objective, params=TripBoundParams(ng=ng, drop_non_ng=seed % 2 == 1))
        plain = trip_bound(inst, objective, params=TripBoundParams(ng=ng, cut_rounds=0)).bound if ng else None
        best = capacitated_optimum(inst, objective)
        assert got.converged and got.bound is not None
        assert got.bound <= best * (1 + 1e-9) + 1e-9
        gaps.append((best - got.bound) / best)
        if plain is not None:
            assert got.bound >= plain - 1e-6 * max(1.0, abs(plain))  # cuts only tighten the LP
            plain_gaps.append((best - plain) / best)
    assert len(gaps) >= 25
    assert float(np.mean(gaps)) < 0.2  # the bound is not trivial (0.05 measured with ng = 8)
    if plain_gaps:
        assert float(np.mean(gaps)) <= float(np.mean(plain_gaps))


def _min_crossings(inst, inside: np.ndarray) -> int:
    """The fewest side changes of S over every plan: lines split into trips of at most the largest capacity
    (a relaxation of the real plans), each trip in its best order and directions."""
    L = inst.n_lines
    q = inst.demand[1:]
    top = float(np.max(inst.capacity))
    block: dict[int, int] = {}
    for mask in range(1, 1 << L):
        lines = [i + 1 for i in range(L) if mask >> i & 1]
        if float(q[[p - 1 for p in lines]].sum()) > top + 1e-9:
            continue
        block[mask] = min(crossings(inside, tuple(zip(order, ent)))
                          for order in itertools.permutations(lines)
                          for ent in itertools.product((0, 1), repeat=len(lines)))
    best = {0: 0}
    for mask in range(1, 1 << L):
        low = mask & -mask
        sub, cands = mask, []
        while sub:
            if sub & low and sub in block and (mask ^ sub) in best:
                cands.append(block[sub] + best[mask ^ sub])
            sub = (sub - 1) & mask
        if cands:
            best[mask] = min(cands)
    return best[(1 << L) - 1]


@pytest.mark.parametrize("seed", SEEDS[:10])
def test_capacity_cut_rhs_is_met_by_every_plan(seed: int) -> None:
    """Every node set S (no start, end or site in it): each plan changes side at least cut_rhs(S) times."""
    inst = tiny_capacity_instance(seed)
    label, count = _positions(inst)
    nodes = np.flatnonzero(label >= 0)
    rng = np.random.default_rng(seed)
    tight = 0
    for _ in range(40):
        inside = np.zeros(inst.flat_distance.shape[0], bool)
        inside[nodes[rng.random(nodes.size) < 0.5]] = True
        if not inside.any():
            continue
        rhs, least = cut_rhs(inst, inside), _min_crossings(inst, inside)
        assert rhs <= least
        tight += rhs == least
    assert tight > 0


@pytest.mark.parametrize("seed", SEEDS[:12])
def test_separated_cuts_are_violated_and_have_their_rhs(seed: int) -> None:
    inst = tiny_capacity_instance(seed)
    lp = trip_bound(inst, "distance", params=TripBoundParams(cut_rounds=0))
    for cut in separate_capacity_cuts(inst, lp.trips, lp.values, set()):
        assert cut.rhs == cut_rhs(inst, cut.inside)
        lhs = sum(x * crossings(cut.inside, steps) for (_, steps, _), x in zip(lp.trips, lp.values))
        assert lhs < cut.rhs - 1e-6


def _elementary_trips(cls, L: int):
    """Every elementary trip of a class (lines in any order and direction) within its capacity."""
    for n in range(1, L + 1):
        for lines in itertools.permutations(range(1, L + 1), n):
            if sum(int(cls.units[p - 1]) for p in lines) > cls.capacity:
                continue
            for ent in itertools.product((0, 1), repeat=n):
                yield tuple(zip(lines, ent))


@pytest.mark.parametrize("seed", SEEDS[:12])
def test_pricing_is_a_relaxation_of_the_elementary_trips(seed: int) -> None:
    inst = tiny_capacity_instance(seed)
    rng = np.random.default_rng(seed)
    pi = rng.uniform(0, 2, inst.n_lines) * float(inst.flat_distance.max())
    for cls in trip_classes(inst, "fuel"):
        want = min(trip_cost(cls, t) - sum(pi[p - 1] for p, _ in t) for t in _elementary_trips(cls, inst.n_lines))
        ng_all, _ = price_ng(cls, pi, ng=inst.n_lines)  # memory of every line: exactly the elementary trips
        assert ng_all == pytest.approx(want, rel=1e-9, abs=1e-9)
        ng2, trips = price_ng(cls, pi, ng=2)
        q, _ = price(cls, pi)
        assert q <= ng_all + 1e-9 and ng2 <= ng_all + 1e-9  # both relax the elementary trips
        for t in trips:
            assert t.reduced_cost == pytest.approx(t.cost - sum(pi[p - 1] for p, _ in t.steps), rel=1e-9, abs=1e-9)


def test_gdb1_bound_reaches_its_known_optimum() -> None:
    """gdb1 (CARPLIB; optimum 316 = required cost 252 + idle 64): 288 without cuts (289 with the master's
    trips that are no ng-routes fixed at 0), 316 with the capacity and odd cuts."""
    inst = read_carp(CARP / "gdb1.dat", capacitated=True)
    got = trip_bound(inst, "distance")
    plain = trip_bound(inst, "distance", params=TripBoundParams(cut_rounds=0))
    W = float(inst.line_length[1:].sum())
    assert got.converged and got.cuts > 0
    assert math.ceil(plain.bound + W - 1e-6) == 288
    ng_only = trip_bound(inst, "distance", params=TripBoundParams(cut_rounds=0, drop_non_ng=True))
    assert math.ceil(ng_only.bound + W - 1e-6) == 289  # without the master's trips that are no ng-routes
    assert math.ceil(got.bound + W - 1e-6) == 316


@pytest.mark.parametrize("objective", ["distance", "fuel"])
def test_branch_and_bound_stays_below_the_optimum_and_above_the_root(objective: str) -> None:
    """The branch-and-price bound on the tiny capacitated family: root <= bound <= brute force."""
    closed = 0
    for seed in SEEDS[:8]:
        inst = tiny_capacity_instance(seed)
        best = capacitated_optimum(inst, objective)
        got = trip_branch_and_bound(inst, objective, upper=best, max_nodes=200)
        assert got.bound is not None and got.root is not None
        assert got.root - 1e-9 <= got.bound <= best * (1 + 1e-9) + 1e-9
        closed += got.bound >= best * (1 - 1e-6)
    assert closed >= 3  # branching closes root gaps (not all: the trip model relaxes the ends)


def test_branching_rows_split_the_plans() -> None:
    """A node's master with a flow row: its bound is at least the root's, one side of the split holds the
    optimum (its bound is below it), and its trips meet the row unless the side is infeasible."""
    from models.trips.bound import FlowRow, _flows, flow_count

    for seed in SEEDS[:8]:
        inst = tiny_capacity_instance(seed)
        root = trip_bound(inst, "distance")
        label, count = _positions(inst)
        P = int(count)
        flows = _flows(label, P, root.trips, root.values)
        if not flows:
            continue
        (a, b), v = max(flows.items(), key=lambda kv: kv[1])
        best = capacitated_optimum(inst, "distance")
        sides = []
        for lo, hi in ((0.0, float(math.floor(v - 0.5))), (float(math.floor(v - 0.5)) + 1, math.inf)):
            row = FlowRow(label, P, a, b, lo, hi)
            got = trip_bound(inst, "distance", branch=[row], start_cuts=root.cut_list)
            assert got.converged and got.bound >= root.bound - 1e-6
            used = sum(x * flow_count(row, steps) for (_, steps, _), x in zip(got.trips, got.values))
            if not lo - 1e-6 <= used <= hi + 1e-6:  # only the artificial column (cost big M) meets the row
                assert got.bound > best
            sides.append(got.bound)
        assert min(sides) <= best * (1 + 1e-9) + 1e-9


@pytest.mark.parametrize("objective", ["distance", "fuel"])
def test_a_trip_count_split_keeps_the_optimum_on_one_side(objective: str) -> None:
    """For every split point t, the masters with N <= t and N >= t + 1 trips: each bound is at least the
    root's, the lesser one is below the optimum (one side holds an optimal plan), each LP keeps its range
    unless only the artificial column (cost big M) meets it, and a range below K trips has no plan."""
    tested = 0
    for seed in SEEDS[:16]:
        inst = tiny_capacity_instance(seed)
        root = trip_bound(inst, objective)
        best = capacitated_optimum(inst, objective)
        L = inst.n_lines
        K = math.ceil(float(inst.demand.sum()) / float(np.max(inst.capacity)) * (1 - 1e-12))
        assert trip_bound(inst, objective, trip_count=(0.0, K - 1.0)).bound == math.inf
        for t in range(K, L):
            sides = []
            for lo, hi in ((0.0, float(t)), (t + 1.0, math.inf)):
                got = trip_bound(inst, objective, start_cuts=root.cut_list, trip_count=(lo, hi))
                assert got.converged and got.bound >= root.bound - 1e-6
                n = sum(got.values)
                if not lo - 1e-6 <= n <= hi + 1e-6:
                    assert got.bound > best
                sides.append(got.bound)
            assert min(sides) <= best * (1 + 1e-9) + 1e-9, (seed, t)
            tested += 1
    assert tested >= 12


def _fielded_instance(seed: int):
    """Six lines of one machine in two random fields, 2.5-4 loads of work (LPs with fractional counts)."""
    from dataclasses import replace

    from instances.generate.random_matrix import random_matrix_instance, with_capacity

    rng = np.random.default_rng(7000 + seed)
    inst = random_matrix_instance(rng, 6, 1, break_triangle=bool(seed % 2), name=f"fielded{seed}")
    inst = with_capacity(rng, inst, float(rng.uniform(2.5, 4.0)))
    fields = rng.integers(0, 2, 6)  # any grouping of the lines: the crossings' parity holds for every set
    return replace(inst, line_field=np.r_[-1, fields], line_rank=np.r_[0, np.arange(6)])


@pytest.mark.parametrize("objective", ["distance", "fuel"])
def test_branching_on_fields_and_trips_stays_below_the_optimum(objective: str) -> None:
    """root <= bound <= brute force with the splits on the number of trips and on a field's (even)
    crossings; both kinds of split happen, and the branching closes gaps the flows alone leave."""
    splits = {"count": 0, "field": 0}
    closed = closed_flows_only = 0
    for seed in range(30):  # 26 and 27 need 25-30 splits on the count
        inst = _fielded_instance(seed)
        best = capacitated_optimum(inst, objective)
        got = trip_branch_and_bound(inst, objective, max_nodes=60)
        assert got.bound is not None and got.root is not None
        assert got.root - 1e-9 <= got.bound <= best * (1 + 1e-9) + 1e-9, (seed, objective)
        splits["count"] += got.count_splits
        splits["field"] += got.field_splits
        closed += got.bound >= best * (1 - 1e-6)
        flows = trip_branch_and_bound(inst, objective, max_nodes=60, aggregate_branching=False)
        closed_flows_only += flows.bound >= best * (1 - 1e-6)
    assert splits["count"] > 0 and splits["field"] > 0, splits
    assert closed >= closed_flows_only, (closed, closed_flows_only)


def _real_trips(cls, L: int):
    """Every elementary trip of a class whose real demand fits its real capacity."""
    for n in range(1, L + 1):
        for lines in itertools.permutations(range(1, L + 1), n):
            if sum(float(cls.demand[p - 1]) for p in lines) > cls.limit * (1 + 1e-9):
                continue
            for ent in itertools.product((0, 1), repeat=n):
                yield tuple(zip(lines, ent))


@pytest.mark.parametrize("seed", SEEDS[:12])
def test_real_load_pricing_is_exact_over_the_elementary_trips(seed: int) -> None:
    """With the real demands the ng-route labelling over every line equals the least reduced cost of the
    elementary trips within the real capacity; on the rounded units alone it is no higher (a relaxation)."""
    from dataclasses import replace

    inst = tiny_capacity_instance(seed)
    rng = np.random.default_rng(seed + 100)
    pi = rng.uniform(0, 2, inst.n_lines) * float(inst.flat_distance.max())
    for cls in trip_classes(inst, "fuel"):
        assert cls.demand is not None  # real demands: the family's are not integers
        coarse = replace(cls, units=np.maximum(1, cls.units // 3), capacity=max(1, cls.capacity // 3))
        want = min(trip_cost(cls, t) - sum(pi[p - 1] for p, _ in t) for t in _real_trips(cls, inst.n_lines))
        for c in (cls, coarse):  # the units' rounding does not matter with the real loads
            got, trips = price_ng(c, pi, ng=inst.n_lines)
            assert got == pytest.approx(want, rel=1e-9, abs=1e-9)
            for t in trips:
                assert sum(float(cls.demand[p - 1]) for p, _ in t.steps) <= cls.limit * (1 + 1e-9)
            units_only, _ = price_ng(replace(c, demand=None), pi, ng=inst.n_lines)
            assert units_only <= got + 1e-9
            heur, _ = price_ng(c, pi, ng=inst.n_lines, heuristic_labels=3)
            assert heur <= got + 1e-9  # the heuristic pass still reports a lower bound


PROFILE_SEEDS = [s for s in range(120) if tiny_profile_instance(s, capacity=True).n_lines <= 5][:32]


def _profile_bound_below_brute_force(seeds: list[int]) -> None:
    for seed in seeds:
        inst = tiny_profile_instance(seed, capacity=True)
        for objective in ("distance", "fuel", "time"):
            best = capacitated_optimum(inst, objective)
            root = trip_bound(inst, objective)
            assert root.converged and root.bound is not None
            assert root.bound <= best * (1 + 1e-9) + 1e-9, (seed, objective)
            got = trip_branch_and_bound(inst, objective, upper=best, max_nodes=50)
            assert got.bound is not None and got.bound <= best * (1 + 1e-9) + 1e-9, (seed, objective)


def test_trip_bound_with_profiles_and_capacity_is_below_brute_force() -> None:
    """Two distance profiles, capacity and stops (8 seeds by default): root and branching never above the optimum,
    for the three objectives."""
    _profile_bound_below_brute_force(PROFILE_SEEDS[:8])


@pytest.mark.slow
def test_trip_bound_with_profiles_and_capacity_is_below_brute_force_more_seeds() -> None:
    assert len(PROFILE_SEEDS) >= 30
    _profile_bound_below_brute_force(PROFILE_SEEDS)


@pytest.mark.parametrize("seed", SEEDS[:6])
def test_a_labelling_past_its_work_cap_answers_as_the_q_route_pricing(seed: int) -> None:
    """With max_work 1 the labelling stops at once and the q-route pricing answers (as on an overflow);
    the meter gets the work and time of each labelling; an uncapped run meters more work."""
    from models.trips.pricing import LabellingMeter

    inst = tiny_capacity_instance(seed)
    rng = np.random.default_rng(seed + 200)
    pi = rng.uniform(0, 2, inst.n_lines) * float(inst.flat_distance.max())
    for cls in trip_classes(inst, "distance"):
        capped, full = LabellingMeter(), LabellingMeter()
        got, _ = price_ng(cls, pi, ng=inst.n_lines, max_work=1, meter=capped)
        assert got == pytest.approx(price(cls, pi)[0], rel=1e-12, abs=1e-9)
        exact, _ = price_ng(cls, pi, ng=inst.n_lines, meter=full)
        assert got <= exact + 1e-9  # the q-routes relax the elementary trips
        assert capped.work == 2 and capped.seconds > 0  # the first extension past the cap stops it
        assert full.work > capped.work and full.seconds > 0


def test_the_work_cap_follows_the_time_left_and_the_measured_rate(monkeypatch) -> None:
    """No cap without a time limit; the default rate until 0.05 s are measured, then the meter's; a bound
    whose every labelling is capped (the q-route pricing throughout) stays below brute force."""
    import models.trips.bound as bound_module
    from instances.stopping import Deadline
    from models.trips.bound import DEFAULT_WORK_RATE, LABELLING_SHARE, work_cap
    from models.trips.pricing import NO_WORK_LIMIT, LabellingMeter

    assert work_cap(LabellingMeter(), Deadline(None)) == NO_WORK_LIMIT
    d = Deadline(100.0)
    fresh = work_cap(LabellingMeter(), d)
    assert 0.99 * LABELLING_SHARE * 100 * DEFAULT_WORK_RATE <= fresh <= LABELLING_SHARE * 100 * DEFAULT_WORK_RATE
    measured = work_cap(LabellingMeter(work=10 ** 9, seconds=1.0), d)
    assert 0.99 * LABELLING_SHARE * 100 * 1e9 <= measured <= LABELLING_SHARE * 100 * 1e9
    assert work_cap(LabellingMeter(work=10 ** 9, seconds=0.01), d) == pytest.approx(fresh, rel=0.01)
    monkeypatch.setattr(bound_module, "work_cap", lambda meter, deadline: 1)
    for seed in SEEDS[:6]:
        inst = tiny_capacity_instance(seed)
        got = trip_bound(inst, "distance", deadline=Deadline(600.0))
        assert got.bound is not None and got.bound <= capacitated_optimum(inst, "distance") * (1 + 1e-9) + 1e-9


def _greedy_cuts_one_by_one(instance, cols, x, max_cuts=20, tol=1e-4, max_size=60):
    """The cut separation's greedy growth with every candidate's right-hand side from scratch (cut_rhs)."""
    from models.trips.bound import _flows

    label, count = _positions(instance)
    P = int(count)
    W = np.zeros((P + 1, P + 1))
    for (a, b), v in _flows(label, P, cols, x).items():
        W[a, b] = W[b, a] = v
    nodes = np.flatnonzero(label >= 0)

    def rhs(inS):
        inside = np.zeros(instance.flat_distance.shape[0], bool)
        inside[nodes] = inS[label[nodes]]
        return cut_rhs(instance, inside), inside

    deg, found = W.sum(axis=1), {}
    for seed in range(P):
        inS = np.zeros(P, bool)
        inS[seed] = True
        cut, toS = deg[seed], W[:P, seed].copy()
        for _ in range(min(P - 1, max_size)):
            r, inside = rhs(inS)
            if cut - r < -tol and inS.tobytes() not in found:
                found[inS.tobytes()] = (cut - r, inside, r)
            cand = np.flatnonzero(~inS) if P <= 80 else np.flatnonzero(~inS & (toS > 1e-9))
            if cand.size == 0:
                break
            vals = []
            for v in cand:
                inS[v] = True
                vals.append(cut + deg[v] - 2 * toS[v] - rhs(inS)[0])
                inS[v] = False
            v = int(cand[int(np.argmin(vals))])
            inS[v] = True
            cut += deg[v] - 2 * toS[v]
            toS += W[:P, v]
    return [(inside.tobytes(), r) for _, inside, r in sorted(found.values(), key=lambda t: t[0])[:max_cuts]]


@pytest.mark.parametrize("seed", SEEDS[:10])
def test_the_cut_separation_equals_its_one_candidate_at_a_time_form(seed: int) -> None:
    """The vectorised growth (every candidate's demand and parity count at once) finds the same cuts, in the
    same order, as growing S with each candidate's right-hand side computed from scratch."""
    inst = tiny_capacity_instance(seed)
    root = trip_bound(inst, "distance", params=TripBoundParams(cut_rounds=0))
    rng = np.random.default_rng(seed)
    for x in (list(root.values), list(np.asarray(root.values) * rng.uniform(0.3, 1.0, len(root.values)))):
        got = separate_capacity_cuts(inst, root.trips, x, set())
        assert [(c.inside.tobytes(), c.rhs) for c in got] == _greedy_cuts_one_by_one(inst, root.trips, x)


# -- the makespan -------------------------------------------------------------------------------------------


MAKESPAN_SEEDS = [s for s in range(60) if tiny_capacity_instance(s).n_lines <= 5]


def test_the_makespan_trip_bound_is_never_above_the_optimum() -> None:
    """The trip LP of the makespan (machine time rows, working machines) on the tiny family (the paper's case,
    yards and ready times, sites at yards with stop times, part-loaded machines; metric and not): never above
    brute force, alone or from the combinatorial bound as its floor, and above the combinatorial bound on most
    instances (31 of 43 measured)."""
    from models.bounds import lower_bound

    above = 0
    gaps = []
    for seed in MAKESPAN_SEEDS:
        inst = tiny_capacity_instance(seed)
        best = capacitated_optimum(inst, "time")
        simple = lower_bound(inst, "time")
        got = trip_bound(inst, "time")
        floored = trip_bound(inst, "time", floor=simple)
        assert got.converged and floored.converged
        assert got.bound <= best * (1 + 1e-9) + 1e-9, seed
        assert floored.bound <= best * (1 + 1e-9) + 1e-9, seed
        assert floored.bound >= max(got.bound, simple) - 1e-6 * best  # the floor only tightens it
        above += got.bound > simple + 1e-6 * best
        gaps.append((best - got.bound) / best)
    assert len(MAKESPAN_SEEDS) >= 40
    assert above >= len(MAKESPAN_SEEDS) // 2, above
    assert float(np.mean(gaps)) < 0.15  # 0.082 measured


@pytest.mark.parametrize("objective", ["distance", "time"])
def test_a_trip_bound_stops_once_it_reaches_the_pruning_value(objective: str) -> None:
    """With ``prune`` (a branch-and-bound node's pruning value) the pricing stops as soon as the Lagrangian bound
    reaches it: that bound is at least ``prune``, below brute force, and came in no more rounds."""
    early = 0
    for seed in MAKESPAN_SEEDS[:12]:
        inst = tiny_capacity_instance(seed)
        best = capacitated_optimum(inst, objective)
        full = trip_bound(inst, objective, params=TripBoundParams(cut_rounds=0))
        assert full.converged and full.bound is not None
        target = 0.9 * full.bound
        got = trip_bound(inst, objective, params=TripBoundParams(cut_rounds=0), prune=target)
        assert got.bound is not None and target <= got.bound <= best * (1 + 1e-9) + 1e-9, seed
        assert got.rounds <= full.rounds
        early += got.rounds < full.rounds
    assert early >= 3


@pytest.mark.parametrize("rounds", [1, 2])
def test_a_stopped_makespan_trip_bound_is_still_a_bound(rounds: int) -> None:
    """Stopped after a few pricing rounds, the makespan's Lagrangian bound (time rows' duals scaled to T's
    coefficient, the working machines at their cheaper end) stays below brute force."""
    stopped = 0
    for seed in MAKESPAN_SEEDS[:20]:
        inst = tiny_capacity_instance(seed)
        best = capacitated_optimum(inst, "time")
        got = trip_bound(inst, "time", params=TripBoundParams(max_rounds=rounds))
        stopped += not got.converged
        if got.bound is not None:
            assert got.bound <= best * (1 + 1e-9) + 1e-9, (seed, rounds)
    assert stopped >= 5


def test_makespan_branching_on_class_trips_stays_below_the_optimum() -> None:
    """root <= bound <= brute force with the makespan's splits on a class's number of trips; they happen, and
    raise the bound on most instances the root leaves open (20 of 28 measured, 2 closed)."""
    splits = raised = open_at_root = 0
    for seed in MAKESPAN_SEEDS[:30]:
        inst = tiny_capacity_instance(seed)
        best = capacitated_optimum(inst, "time")
        got = trip_branch_and_bound(inst, "time", upper=best, max_nodes=100)
        assert got.bound is not None and got.root is not None
        assert got.root - 1e-9 <= got.bound <= best * (1 + 1e-9) + 1e-9, seed
        splits += got.class_splits
        if got.root < best * (1 - 1e-6):
            open_at_root += 1
            raised += got.bound > got.root + 1e-6 * best
    assert splits > 0 and open_at_root > 0
    assert raised >= open_at_root // 2, (raised, open_at_root)


def test_a_class_trip_split_keeps_the_optimum_on_one_side() -> None:
    """For a class and a split point t: the masters with at most t and at least t + 1 of its trips; each bound
    is at least the root's, the lesser is below the optimum, and each LP keeps its range unless only the
    artificial column (cost big M) meets it."""
    from models.trips.bound import ClassRow

    tested = 0
    for seed in MAKESPAN_SEEDS[:12]:
        inst = tiny_capacity_instance(seed)
        root = trip_bound(inst, "time")
        best = capacitated_optimum(inst, "time")
        for c in range(len(trip_classes(inst, "time"))):
            for t in range(0, 3):
                sides = []
                for lo, hi in ((0.0, float(t)), (t + 1.0, math.inf)):
                    got = trip_bound(inst, "time", start_cuts=root.cut_list, branch=[ClassRow(c, lo, hi)])
                    assert got.converged and got.bound >= root.bound - 1e-6 * best
                    n = sum(v for (cc, _, _), v in zip(got.trips, got.values) if cc == c)
                    if not lo - 1e-6 <= n <= hi + 1e-6:
                        assert got.bound > best
                    sides.append(got.bound)
                assert min(sides) <= best * (1 + 1e-9) + 1e-9, (seed, c, t)
                tested += 1
    assert tested >= 30


def test_a_makespan_master_at_its_floor_stops_pricing(monkeypatch) -> None:
    """A makespan master at its floor (a known bound) prices no trip: none can take T lower. From a floor above
    every plan the master starts there and the pricing never runs; with the optimum as the floor the bound is
    the optimum, converged."""
    import models.trips.bound as bound_module

    calls = []
    real = bound_module.price_ng

    def counted(*args, **kw):
        calls.append(1)
        return real(*args, **kw)

    monkeypatch.setattr(bound_module, "price_ng", counted)
    for seed in MAKESPAN_SEEDS[:16]:
        inst = tiny_capacity_instance(seed)
        best = capacitated_optimum(inst, "time")
        got = trip_bound(inst, "time", floor=best)
        assert got.converged and got.bound == pytest.approx(best, rel=1e-9)
        calls.clear()
        high = trip_bound(inst, "time", floor=10 * best)
        assert high.converged and high.bound == pytest.approx(10 * best) and not calls
        trip_bound(inst, "time")
        assert calls  # without a floor the pricing runs


def test_the_combinatorial_bound_with_trip_ranges_stays_below_the_optimum_of_those_plans() -> None:
    """`capacity_bound(..., trip_ranges)` (a node's floor in the makespan branching) against brute force over
    the plans whose machines drive the trips asked for: never above their optimum, inf when no plan has
    them, and no lower than the bound without ranges; higher on many (80 of 141 ranges measured)."""
    from instances.evaluate import evaluate
    from models.bounds import capacity_bound
    from tests.helpers import capacitated_plans

    checked = raised = asked = 0
    for seed in MAKESPAN_SEEDS[:24]:
        inst = tiny_capacity_instance(seed)
        M = inst.n_machines
        plain = capacity_bound(inst, "time")
        best: dict[tuple[int, ...], float] = {}  # each machine's trips with lines -> the least makespan
        for plan in capacitated_plans(inst, "time"):
            key = tuple(len([a for a, _ in plan.stops(k) if a > 0]) + 1 if plan.routes[k] else 0 for k in range(M))
            best[key] = min(best.get(key, math.inf), evaluate(inst, plan).value("time"))
        for k in range(M):
            for lo, hi in ((0.0, 1.0), (2.0, math.inf), (1.0, 1.0)):
                opt = min((v for key, v in best.items() if lo <= key[k] <= hi), default=math.inf)
                got = capacity_bound(inst, "time", [((k,), lo, hi)])
                assert got >= plain - 1e-9 * max(1.0, plain)
                asked += 1
                raised += got > plain + 1e-9
                if math.isinf(opt):
                    continue  # the optimal stops of each order may not reach every count: no claim
                assert got <= opt * (1 + 1e-9) + 1e-9, (seed, k, lo, hi)
                checked += 1
    assert checked >= 40 and raised >= asked // 3, (checked, raised, asked)
