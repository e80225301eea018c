r"""External benchmarks: CARPLIB gdb, kshs and Beullens instances against known values.

Each CARPLIB file is read by :func:`instances.formats.carp.read_carp`: required
edges are the lines, every edge is passable, unit speeds and fuel rates (so
time = route length). Two parts, each one campaign (:mod:`reports.campaign`):

**distance** (one machine, every instance): our s_P with one machine is the
deadhead of the undirected rural postman tour, so the optimum must equal the
``URPP_deadhead`` value of ``known_values.csv``. The MIP (``edvrp.solve(..., "mip")``)
runs with a time limit; a value counts as *proven* when the re-evaluated plan
equals the known value and the MIP's bound (rounded up; all costs are integers)
reaches it. Beside it, an independent check that uses no solver of ours: the
Chinese-postman matching (required edges plus a minimum-weight perfect matching
of their odd-degree vertices under d; exact here because the required edges and
the depot are connected in every file), solved as a small MILP with
:func:`scipy.optimize.milp` on the instance tensor d.

The Beullens C/D and E/F files share their graphs and differ only in capacity,
which we do not model: D01 is the same EDVRP instance as C01 (identical d and
lengths, checked by a digest). Each distinct instance is solved once and its
result is reported for both names.

**makespan** (K = 2..5 identical machines, gdb and kshs): the MIP with the time
objective, warm-started from the best split of the distance-optimal tour into
K consecutive routes. Their ``MinMax_makespan`` is a lower bound
max(max_e c_e + d(0,u) + d(0,v), ceil(URPP_total / K)); our time t_k =
idle + work = the whole route length, the same quantity. Our bound is

.. math::

    \max\Bigl(\text{MIP bound},\ \max_i \min_e t(0 \to i_e \to 0),\
              \Bigl\lceil \frac{s^{LB} + W}{K} \Bigr\rceil\Bigr),

with s^LB the distance part's proven bound (one machine = any number of
machines under the triangle inequality) and W the total line length: the
makespan is at least the farthest line's round trip and at least the mean
route length, and integral (integer costs). The report also shows whether the
MIP's bound alone reaches theirs.

Usage::

    python -m reports.studies.external                      # everything (hours, see README)
    python -m reports.studies.external --part makespan --families gdb,kshs   # needs the distance rows
    python -m reports.studies.external --part distance --families gdb,kshs
    python -m reports.studies.external --families beullens --instances C01,E01 --time-limit 60
    python -m reports.studies.external --markdown-only      # rebuild external.md from the CSVs
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import logging
import math
import statistics
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from instances.evaluate import evaluate
from instances.formats.carp import load_carp, read_carp
from instances.instance import Instance
from instances.plans.construct import split_tour
from instances.solution import Solution
from instances.validate import validate
from reports import REPORTS_DIR
from reports.campaign import add_campaign_args, campaign_kwargs, read_rows, run_campaign

log = logging.getLogger(__name__)

ROOT = REPORTS_DIR.parent
DATA = ROOT.parent / "shared" / "external"
FAMILIES = {"gdb": "carp_gdb", "kshs": "carp_kshs", "beullens": "carp_beullens"}
KEY = ["part", "instance", "k"]


# -- data ----------------------------------------------------------------------
def known_values(data: Path) -> dict[tuple[str, str, int], float]:
    """(instance, problem, k) -> value from ``known_values.csv`` (k = 0 when empty)."""
    out = {}
    with open(data / "known_values.csv", newline="") as fh:
        for r in csv.DictReader(fh):
            out[(r["instance"], r["problem"], int(r["k"] or 0))] = float(r["value"])
    return out


def instance_files(data: Path, family: str) -> list[Path]:
    """The family's .dat files in natural order (gdb1, gdb2, ..., gdb23)."""
    return sorted((data / FAMILIES[family]).glob("*.dat"), key=lambda p: natural(p.stem))


def natural(name: str) -> tuple[str, int]:
    """Sort key: gdb2 before gdb10, C01 before D01."""
    head = name.rstrip("0123456789")
    return head, int(name[len(head):] or 0)


def digest(inst: Instance) -> str:
    """Identity of the EDVRP content (lengths and d) regardless of the name."""
    h = hashlib.sha1()
    h.update(np.ascontiguousarray(inst.line_length).tobytes())
    h.update(np.ascontiguousarray(inst.distance).tobytes())
    return h.hexdigest()[:12]


# -- independent check ---------------------------------------------------------
def odd_matching(inst: Instance) -> tuple[float, list[tuple[int, int]]]:
    """Min-weight perfect matching of the odd-degree vertices of the lines, under d.

    The vertices are the lines' end vertices (``meta["carp"]["entrance_vertices"]``,
    1-based); the distance between two of them is read from the tensor d. Solved
    as a small MILP (:func:`scipy.optimize.milp`). Returns (weight, vertex pairs).
    """
    from scipy.optimize import Bounds, LinearConstraint, milp

    ends = np.asarray(inst.meta["carp"]["entrance_vertices"])
    where: dict[int, tuple[int, int]] = {}
    for i, (u, v) in enumerate(ends, start=1):
        where.setdefault(int(u), (i, 0))
        where.setdefault(int(v), (i, 1))
    odd = [x for x, deg in enumerate(np.bincount(ends.ravel())) if deg % 2]
    if not odd:
        return 0.0, []
    pairs = [(a, b) for a in range(len(odd)) for b in range(a + 1, len(odd))]
    cost = np.array([inst.distance[where[odd[a]][0], where[odd[b]][0], where[odd[a]][1], where[odd[b]][1]]
                     for a, b in pairs])
    A = np.zeros((len(odd), len(pairs)))
    for c, (a, b) in enumerate(pairs):
        A[a, c] = A[b, c] = 1
    res = milp(cost, constraints=LinearConstraint(A, 1, 1), integrality=np.ones(len(pairs)), bounds=Bounds(0, 1))
    if res.status != 0:
        raise RuntimeError(f"matching MILP failed: {res.message}")
    chosen = [(odd[a], odd[b]) for c, (a, b) in enumerate(pairs) if res.x[c] > 0.5]
    return float(round(res.fun, 6)), chosen


def matching_deadhead(inst: Instance) -> float:
    """Chinese-postman deadhead from d: the weight of :func:`odd_matching`.

    Equals the URPP deadhead when the required edges and the depot are connected.
    """
    return odd_matching(inst)[0]


def postman_plan(inst: Instance) -> Solution:
    """A one-machine plan from an Euler tour of lines + matching (Chinese postman).

    The lines plus one virtual edge per matched pair of odd vertices form an
    even multigraph; Hierholzer's algorithm walks it from the depot vertex and
    the lines, in walking order and direction, are the route (the evaluator
    then joins consecutive lines by shortest paths, at most the matched
    distances). Its idle distance is at most the matching weight, so when the
    required edges and the depot are connected it is an optimal plan.

    Raises
    ------
    ValueError
        When the lines and the depot are not one connected component.
    """
    ends = [tuple(map(int, e)) for e in inst.meta["carp"]["entrance_vertices"]]
    depot = int(inst.meta["carp"]["depot_vertex"])
    _, pairs = odd_matching(inst)
    # edge list: (u, v, line) with line 0 for a virtual matching edge
    edges = [(u, v, i) for i, (u, v) in enumerate(ends, start=1)] + [(x, y, 0) for x, y in pairs]
    adj: dict[int, list[int]] = {}
    for k, (u, v, _) in enumerate(edges):
        adj.setdefault(u, []).append(k)
        adj.setdefault(v, []).append(k)
    used = [False] * len(edges)
    stack: list[tuple[int, int | None]] = [(depot, None)]  # (vertex, edge used to get there)
    walk: list[tuple[int, int | None]] = []
    while stack:
        x, _ = stack[-1]
        nbrs = adj.get(x, [])
        while nbrs and used[nbrs[-1]]:
            nbrs.pop()
        if nbrs:
            k = nbrs.pop()
            used[k] = True
            u, v, _ = edges[k]
            stack.append((v if x == u else u, k))
        else:
            walk.append(stack.pop())
    if not all(used):
        raise ValueError("postman_plan: the lines and the depot are not connected")
    walk.reverse()  # vertices from the depot, each with the edge that reached it
    route = []
    for (prev, _), (_, k) in zip(walk[:-1], walk[1:]):
        u, v, line = edges[k]
        if line:
            route.append((line, 0 if prev == u else 1))
    return Solution((tuple(route),), method="postman")


# -- workers ---------------------------------------------------------------------
def _solve(inst: Instance, objective: str, time_limit: float,
           warm: Solution | None) -> tuple[Any, float, float]:
    """MIP solve (a Result, re-scored by the evaluator); returns (result, wall seconds, CPU seconds)."""
    import edvrp

    mip_version()  # fix the digest at the first import of the MIP in this process
    t0, c0 = time.perf_counter(), time.process_time()
    res = edvrp.solve(inst, objective, "mip", time_limit=time_limit, warm_start=warm)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return res, wall, cpu


_MIP_VERSION: str | None = None


def mip_version() -> str:
    """Digest of the MIP source files as this process first imported them.

    Taken once per process (at the first solve), so a row names the code that
    produced it even if the files change while a campaign runs.
    """
    global _MIP_VERSION
    if _MIP_VERSION is None:
        import models.mip as mip_module

        h = hashlib.sha1()
        for f in sorted(Path(mip_module.__file__).parent.glob("*.py")):
            h.update(f.read_bytes())
        _MIP_VERSION = h.hexdigest()[:10]
    return _MIP_VERSION


def trip_bound(inst: Instance) -> float:
    r"""The farthest single line's cheapest round trip, :math:`\max_i \tau_i / v_v + l_i / v_w`
    (:func:`models.bounds.machine_round_trips`; the machines are identical)."""
    from models.bounds import machine_round_trips

    m = inst.machines[0]
    return float(np.max(machine_round_trips(inst)[0, 1:] / m.idle_speed + inst.line_length[1:] / m.work_speed))


def _proven(value: float, bound: float | None, known: float | None) -> bool:
    if bound is None or known is None or not math.isfinite(bound):
        return False
    return abs(value - known) < 1e-6 and math.ceil(bound - 1e-6) >= value


def distance_worker(task: dict) -> list[dict]:
    """One machine, distance objective: MIP value and bound beside the URPP deadhead.

    ``task["start"] == "postman"`` hands the MIP the postman plan as its start
    (then only the bound is the MIP's own work).
    """
    inst = read_carp(task["file"], 1)
    postman = postman_plan(inst)
    validate(inst, postman)
    postman_value = evaluate(inst, postman).values["distance"]
    warm = postman if task.get("start") == "postman" else None
    sol, wall, cpu = _solve(inst, "distance", task["time_limit"], warm)
    value = sol.value
    bound = sol.bound
    return [{
        "family": task["family"], "lines": inst.n_lines, "known": task["known"],
        "matching": matching_deadhead(inst), "postman": postman_value, "start": task.get("start"),
        "ours": value, "bound": bound,
        "status": sol.status.value, "proven": _proven(value, bound, task["known"]),
        "time_s": round(wall, 3), "cpu_s": round(cpu, 3), "time_limit": task["time_limit"],
        "cut_rounds": sol.stats.cut_rounds, "digest": digest(inst), "mip_version": mip_version(),
        "route": json.dumps([list(s) for s in sol.routes[0]]),
    }]


def makespan_worker(task: dict) -> list[dict]:
    """K identical machines, time objective: plan and bounds beside the MinMax lower bound."""
    inst = read_carp(task["file"], task["k"])
    route = [tuple(s) for s in json.loads(task["route"])]
    warm = Solution(tuple(tuple(r) for r in split_tour(inst, route, "time")[0]))
    validate(inst, warm)
    warm_value = evaluate(inst, warm).values["time"]
    sol, wall, cpu = _solve(inst, "time", task["time_limit"], warm)
    value = sol.value
    mip_bound = sol.bound
    W = float(inst.line_length.sum())
    mean_bound = math.ceil((math.ceil(task["distance_bound"] - 1e-6) + W) / task["k"] - 1e-9)
    trip = math.ceil(trip_bound(inst) - 1e-6)
    mip_ok = mip_bound is not None and math.isfinite(mip_bound)
    ours_bound = max(mean_bound, trip, math.ceil(mip_bound - 1e-6) if mip_ok else 0)
    return [{
        "family": task["family"], "lines": inst.n_lines, "known_lb": task["known"],
        "warm_start": warm_value, "ours": value, "mip_bound": mip_bound, "mean_bound": mean_bound, "trip_bound": trip,
        "bound": ours_bound, "status": sol.status.value,
        "proven": math.ceil(ours_bound - 1e-6) >= value - 1e-6,
        "time_s": round(wall, 3), "cpu_s": round(cpu, 3), "time_limit": task["time_limit"],
        "warm_start_accepted": sol.warm_start_accepted, "mip_version": mip_version(),
    }]


def makespan_certify_worker(task: dict) -> list[dict]:
    """K identical machines, time objective, the toolkit's certified path within ``time_limit`` s wall.

    The memetic search (``start_seconds``, warm-started from the split of the distance-optimal tour) gives
    the plan; :func:`models.certify.certify_plan` (makespan bound by column generation, then the MIP with
    that bound) certifies the better of it and the split. Our bound adds the closed forms (*trip*, *mean*).
    """
    import edvrp
    from heuristics.params import MemeticParams
    from instances.result import Result, Status
    from instances.stopping import Deadline
    from models.certify import certify_plan

    inst = read_carp(task["file"], task["k"])
    route = [tuple(s) for s in json.loads(task["route"])]
    t0, c0 = time.perf_counter(), time.process_time()
    clock = Deadline(task["time_limit"])
    warm = Solution(tuple(tuple(r) for r in split_tour(inst, route, "time")[0]))
    split = Result.of(inst, warm, "time", status=Status.FEASIBLE, method="split", runtime_s=0.0)
    mem = edvrp.solve(inst, "time", "memetic", params=MemeticParams(iterations=None), seed=0,
                      time_limit=task["start_seconds"] / task["time_limit"] * clock.remaining(), warm_start=warm)
    res = certify_plan(inst, "time", split, exact="mip", deadline=clock, seed=0, incumbent=mem)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    W = float(inst.line_length.sum())
    mean_bound = math.ceil((math.ceil(task["distance_bound"] - 1e-6) + W) / task["k"] - 1e-9)
    trip = math.ceil(trip_bound(inst) - 1e-6)
    cert = res.bound if res.bound is not None and math.isfinite(res.bound) else 0.0
    ours_bound = max(mean_bound, trip, math.ceil(cert - 1e-6))
    source = res.stats.bound_source if ours_bound == math.ceil(cert - 1e-6) else (
        "mean" if ours_bound == mean_bound else "trip")
    return [{
        "family": task["family"], "lines": inst.n_lines, "known_lb": task["known"],
        "warm_start": split.value, "memetic": mem.value, "ours": res.value, "certify_bound": res.bound,
        "mean_bound": mean_bound, "trip_bound": trip, "bound": ours_bound, "bound_source": source,
        "status": res.status.value, "proven": ours_bound >= res.value - 1e-6,
        "time_s": round(wall, 3), "cpu_s": round(cpu, 3), "time_limit": task["time_limit"],
        "start_seconds": task["start_seconds"], "mip_version": mip_version(),
    }]


# -- markdown ----------------------------------------------------------------------
def _fmt(v: Any, nd: int = 1) -> str:
    if v is None or v == "":
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{nd}f}" if not v.is_integer() else f"{int(v)}"
    return str(v)


def _bound_reaches(bound: Any, value: float) -> bool:
    return bound is not None and math.isfinite(bound) and math.ceil(bound - 1e-6) >= value - 1e-6


def distance_section(rows: list[dict], aliases: dict[str, str], known: dict,
                     postman: dict[str, float]) -> list[str]:
    """Markdown lines for the distance part (rows of distinct instances plus aliases).

    ``postman`` maps instance -> evaluated idle distance of :func:`postman_plan`.
    """
    by = {r["instance"]: r for r in rows if r.get("part") == "distance" and not r.get("error")}
    table = ["| instance | L | known URPP_deadhead | matching | postman plan | MIP plan | MIP bound | status "
             "| plan = known | bound >= known | proven | wall s | CPU s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    fam_stats: dict[str, list[dict]] = {}
    fam_order = {f: i for i, f in enumerate(FAMILIES)}
    items = list(by.items()) + [(a, by[b]) for a, b in aliases.items() if b in by]
    items.sort(key=lambda it: (fam_order.get(it[1]["family"], 9), natural(it[0])))
    for name, r in items:
        label = name if name == r["instance"] else f"{name} (= {r['instance']})"
        kv = known.get((name, "URPP_deadhead", 1))
        plan_ok = kv is not None and abs(r["ours"] - kv) < 1e-6
        bound_ok = kv is not None and _bound_reaches(r["bound"], kv)
        pm = postman.get(r["instance"])
        fam_stats.setdefault(r["family"], []).append(
            {**r, "plan_ok": plan_ok, "bound_ok": bound_ok, "ok": plan_ok and bound_ok, "pm": pm, "kv": kv})
        table.append(f"| {label} | {r['lines']} | {_fmt(kv)} | {_fmt(r['matching'])} | {_fmt(pm)} "
                     f"| {_fmt(r['ours'])} | "
                     f"{_fmt(r['bound'], 2)} | {r['status']} | {_fmt(plan_ok)} | {_fmt(bound_ok)} | "
                     f"{_fmt(plan_ok and bound_ok)} | {_fmt(r['time_s'], 1)} | {_fmt(r.get('cpu_s'), 1)} |")
    limits = sorted({r["time_limit"] for r in by.values() if r.get("time_limit") is not None})
    summary = ["| family | values | distinct solves | MIP plan = known | MIP bound >= known | proven (both) "
               "| proven within 120 s wall | matching = known | postman plan = known | median wall s | max wall s "
               "| median CPU s |",
               "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for fam, rs in fam_stats.items():
        times = [x["time_s"] for x in rs]
        cpus = [x["cpu_s"] for x in rs if x.get("cpu_s") is not None]
        summary.append(
            f"| {fam} | {len(rs)} | {len({x['instance'] for x in rs})} | {sum(x['plan_ok'] for x in rs)} | "
            f"{sum(x['bound_ok'] for x in rs)} | {sum(x['ok'] for x in rs)} | "
            f"{sum(x['ok'] and x['time_s'] <= 120 for x in rs)} | "
            f"{sum(x['kv'] is not None and abs(x['matching'] - x['kv']) < 1e-6 for x in rs)} | "
            f"{sum(x['pm'] is not None and x['kv'] is not None and abs(x['pm'] - x['kv']) < 1e-6 for x in rs)} | "
            f"{statistics.median(times):.1f} | {max(times):.1f} | "
            f"{statistics.median(cpus) if cpus else float('nan'):.1f} |")
    errors = [r for r in rows if r.get("part") == "distance" and r.get("error")]
    head = ["## Distance, one machine = URPP deadhead", "",
            f"MIP without a start, time limit {', '.join(_fmt(t) for t in limits)} s per solve. *proven* = the "
            "MIP's plan (re-scored by the evaluator) equals the known value and the MIP's bound, rounded up "
            "(integer costs), reaches it. Two checks that use no solver of ours: *matching* = the Chinese-postman "
            "matching weight of the odd-degree vertices under our d; *postman plan* = the idle distance, by our "
            "evaluator, of the plan read off an Euler tour of lines + matching (validated).", ""]
    tail = ([f"Failed tasks: {len(errors)}", ""] + [f"* {r['instance']}: {r['error']}" for r in errors] + [""]
            if errors else [])
    return head + summary + [""] + tail + table + [""]


def retry_section(rows: list[dict]) -> list[str]:
    """Markdown lines for the distance instances not proven at first, solved again."""
    ok = [r for r in rows if not r.get("error")]
    limits = sorted({r["time_limit"] for r in ok})
    starts = sorted({str(r.get("start") or "none") for r in ok})
    n_plan = sum(abs(r["ours"] - r["known"]) < 1e-6 for r in ok)
    n_bound = sum(_bound_reaches(r["bound"], r["known"]) for r in ok)
    n_both = sum(abs(r["ours"] - r["known"]) < 1e-6 and _bound_reaches(r["bound"], r["known"]) for r in ok)
    out = ["### Not proven in the first run: solved again", "",
           f"The instances above whose value was not proven, solved again with time limit "
           f"{', '.join(_fmt(t) for t in limits)} s and MIP start {', '.join(starts)} (*postman*: the postman plan, "
           "which already has the known value, so here the MIP contributes only the bound). "
           f"Of {len(ok)}: plan = known {n_plan}, MIP bound >= known {n_bound}, proven {n_both}.", "",
           "| instance | L | known | start | MIP plan | MIP bound | status | proven | wall s | CPU s |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    fam_order = {f: i for i, f in enumerate(FAMILIES)}
    for r in sorted(ok, key=lambda r: (fam_order.get(r["family"], 9), natural(r["instance"]))):
        both = abs(r["ours"] - r["known"]) < 1e-6 and _bound_reaches(r["bound"], r["known"])
        out.append(f"| {r['instance']} | {r['lines']} | {_fmt(r['known'])} | {r.get('start') or 'none'} | "
                   f"{_fmt(r['ours'])} | {_fmt(r['bound'], 2)} | {r['status']} | {_fmt(both)} | "
                   f"{_fmt(r['time_s'], 1)} | {_fmt(r.get('cpu_s'), 1)} |")
    return out + [""]


def combined_summary(dist_rows: list[dict], retry_rows: list[dict], aliases: dict[str, str]) -> list[str]:
    """Per family: values proven in the first run, and in the first run or the retry (D/F twins counted)."""
    def proven(r: dict) -> bool:
        return not r.get("error") and abs(r["ours"] - r["known"]) < 1e-6 and _bound_reaches(r["bound"], r["known"])

    first = {r["instance"]: r for r in dist_rows if r.get("part") == "distance" and not r.get("error")}
    again = {r["instance"]: r for r in retry_rows if not r.get("error")}
    twins: dict[str, int] = {}
    for b in aliases.values():
        twins[b] = twins.get(b, 0) + 1
    out = ["### Combined", "",
           "| family | values | proven, first run (no start) | proven, first run or retry "
           "| of which within 120 s wall |",
           "|---|---|---|---|---|"]
    for fam in FAMILIES:
        rs = [r for r in first.values() if r["family"] == fam]
        if not rs:
            continue
        n = p1 = p2 = p120 = 0
        for r in rs:
            w = 1 + twins.get(r["instance"], 0)
            rr = again.get(r["instance"])
            ok1 = proven(r)
            ok2 = ok1 or (rr is not None and proven(rr))
            fast = (ok1 and r["time_s"] <= 120) or (rr is not None and proven(rr) and rr["time_s"] <= 120)
            n, p1, p2, p120 = n + w, p1 + w * ok1, p2 + w * ok2, p120 + w * fast
        out.append(f"| {fam} | {n} | {p1} | {p2} | {p120} |")
    return out + [""]


def makespan_section(rows: list[dict], best_s: dict[str, int] | None = None,
                     work: dict[str, float] | None = None) -> list[str]:
    """Markdown lines for the makespan part.

    ``best_s`` (instance -> best proven distance bound, from the distance part and
    its retry) and ``work`` (instance -> W) refresh the mean bound: a retry may
    have raised s_LB after the makespan task ran.
    """
    best_s, work = best_s or {}, work or {}
    rs = [r for r in rows if r.get("part") == "makespan"]
    ok_rows = []
    for r in (r for r in rs if not r.get("error")):
        s_lb, w = best_s.get(r["instance"]), work.get(r["instance"])
        if s_lb is not None and w is not None:
            mean = math.ceil((s_lb + w) / r["k"] - 1e-9)
            if mean > r["mean_bound"]:
                bound = max(r["bound"], mean)
                r = {**r, "mean_bound": mean, "bound": bound, "proven": bound >= r["ours"] - 1e-6}
        ok_rows.append(r)
    ok_rows.sort(key=lambda r: (natural(r["instance"]), r["k"]))
    table = ["| instance | K | L | their LB | split warm start | ours (plan) | MIP bound | trip | mean | our bound "
             "| ours >= theirs | MIP alone >= theirs | status | proven | wall s | CPU s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    n_ge = n_mip_ge = n_proven = 0
    gaps = []
    for r in ok_rows:
        ge = r["bound"] >= r["known_lb"] - 1e-6
        mip_ge = r["mip_bound"] is not None and math.ceil(r["mip_bound"] - 1e-6) >= r["known_lb"] - 1e-6
        n_ge += ge
        n_mip_ge += mip_ge
        n_proven += bool(r["proven"])
        gaps.append((r["ours"] - r["bound"]) / r["ours"] if r["ours"] else 0.0)
        table.append(f"| {r['instance']} | {r['k']} | {r['lines']} | {_fmt(r['known_lb'])} | {_fmt(r['warm_start'])} | "
                     f"{_fmt(r['ours'])} | {_fmt(r['mip_bound'], 2)} | {_fmt(r.get('trip_bound'))} "
                     f"| {_fmt(r['mean_bound'])} | "
                     f"{_fmt(r['bound'])} | {_fmt(ge)} | {_fmt(mip_ge)} | {r['status']} | {_fmt(r['proven'])} | "
                     f"{_fmt(r['time_s'], 1)} | {_fmt(r.get('cpu_s'), 1)} |")
    limits = sorted({r["time_limit"] for r in ok_rows})
    head = [
        "## Makespan, K identical machines (gdb, kshs)", "",
        "Their value is the `MinMax_makespan` lower bound of known_values.csv (not a published optimum). "
        "Ours: the MIP's plan (time objective, warm-started from the best split of the distance-optimal "
        "tour into K consecutive routes), the MIP's bound, two closed-form bounds of ours -- *trip* = the "
        "farthest line's cheapest round trip, *mean* = ceil((s_LB + W)/K) with s_LB the best proven distance "
        "bound (distance part or its retry) and W the total line length (the makespan is at least the mean "
        "route length, and integral) -- "
        "and *our bound* = the largest of the three. Their bound is the same closed form, so *ours >= theirs* "
        "follows once the distance bound reaches the URPP optimum; *MIP alone* shows what the MIP proves by "
        "itself.", "",
        f"Tasks run: {len(ok_rows)} (time limit {', '.join(_fmt(t) for t in limits)} s each); our bound >= their "
        f"lower bound in {n_ge}; the MIP bound alone in {n_mip_ge}; proven optimal (plan = our bound) in "
        f"{n_proven}; median gap (plan - our bound)/plan "
        f"{100 * statistics.median(gaps) if gaps else float('nan'):.1f} %; "
        f"failed tasks: {len(rs) - len(ok_rows)}.", ""]
    return head + table + [""]


def makespan_certify_section(rows: list[dict], mip_rows: list[dict]) -> list[str]:
    """Markdown lines for the certified makespan part, beside the MIP-only rows of the same (instance, K)."""
    rs = sorted((r for r in rows if not r.get("error")), key=lambda r: (natural(r["instance"]), r["k"]))
    if not rs:
        return []
    old = {(r["instance"], int(r["k"])): r for r in mip_rows if not r.get("error")}
    table = ["| instance | K | L | their LB | split | memetic | ours (plan) | our bound | source | gap % | proven "
             "| MIP-only plan | MIP-only bound | MIP-only gap % | wall s | CPU s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    gaps, old_gaps = [], []
    wins: dict[str, int] = {}
    for r in rs:
        gap = (r["ours"] - r["bound"]) / r["ours"] if r["ours"] else 0.0
        gaps.append(gap)
        wins[r["bound_source"]] = wins.get(r["bound_source"], 0) + 1
        o = old.get((r["instance"], int(r["k"])))
        og = None if o is None else ((o["ours"] - o["bound"]) / o["ours"] if o["ours"] else 0.0)
        if og is not None:
            old_gaps.append(og)
        table.append(f"| {r['instance']} | {r['k']} | {r['lines']} | {_fmt(r['known_lb'])} | {_fmt(r['warm_start'])} "
                     f"| {_fmt(r['memetic'])} | {_fmt(r['ours'])} | {_fmt(r['bound'])} | {r['bound_source']} "
                     f"| {100 * gap:.1f} | {_fmt(r['proven'])} | {_fmt(None if o is None else o['ours'])} "
                     f"| {_fmt(None if o is None else o['bound'])} | {'' if og is None else f'{100 * og:.1f}'} "
                     f"| {_fmt(r['time_s'], 1)} | {_fmt(r.get('cpu_s'), 1)} |")
    limits = sorted({r["time_limit"] for r in rs})
    starts = sorted({r["start_seconds"] for r in rs})
    n_proven = sum(bool(r["proven"]) for r in rs)
    tasks_k = Counter(int(r["k"]) for r in rs)
    proven_k = Counter(int(r["k"]) for r in rs if r["proven"])
    # the MIP-only rows may have run at another limit: say so, the columns are then not at equal time
    mip_limits = sorted({o["time_limit"] for o in old.values() if o.get("time_limit")})
    mip_budget = ("" if not mip_limits or mip_limits == limits else
                  f", run at {', '.join(_fmt(t) for t in mip_limits)} s (not at equal time with the "
                  f"{', '.join(_fmt(t) for t in limits)} s here)")
    head = [
        "## Makespan certified (memetic plan, column-generation bound and MIP), K identical machines", "",
        f"`makespan_certify_worker`: the memetic search for {', '.join(_fmt(x) for x in starts)} s (warm-started "
        "from the split of the distance-optimal tour), then `models.certify.certify_plan` (makespan bound by "
        "column generation, then the MIP with that bound as a row) in the rest of the "
        f"{', '.join(_fmt(t) for t in limits)} s wall; *our bound* = max(certify's bound, trip, mean) rounded up "
        "(integer costs), *source* which of them. Beside it the MIP-only row of the section below for the "
        f"same (instance, K){mip_budget}.", "",
        f"Tasks run: {len(rs)}; proven optimal in {n_proven}; median certified gap "
        f"{100 * statistics.median(gaps):.1f} % (MIP-only on the same tasks: "
        f"{100 * statistics.median(old_gaps) if old_gaps else float('nan'):.1f} %), worst {100 * max(gaps):.1f} %; "
        "bound that won: " + ", ".join(f"{k} {v}" for k, v in sorted(wins.items())) + ". Fleet sizes run: K = "
        + ", ".join(f"{k} ({proven_k[k]} of {n} proven)" for k, n in sorted(tasks_k.items()))
        + "; MIP source digest: "
        + ", ".join(sorted({str(r.get("mip_version") or "?") for r in rs})) + ".", ""]
    return head + table + [""]


def write_markdown(out_dir: Path, data: Path, command: str) -> Path:
    known = known_values(data)
    dist_rows = read_rows(out_dir / "external_distance.csv") if (out_dir / "external_distance.csv").exists() else []
    mk_rows = read_rows(out_dir / "external_makespan.csv") if (out_dir / "external_makespan.csv").exists() else []
    aliases, mismatched = {}, []
    for r in dist_rows:
        if r.get("family") == "beullens" and r["instance"][0] in "CE" and not r.get("error"):
            twin = {"C": "D", "E": "F"}[r["instance"][0]] + r["instance"][1:]
            twin_file = data / FAMILIES["beullens"] / f"{twin}.dat"
            if twin_file.exists() and digest(read_carp(twin_file)) == r["digest"]:
                aliases[twin] = r["instance"]
            else:
                mismatched.append(twin)
    lines = ["# External benchmarks (CARPLIB gdb, kshs, Beullens)", "",
             "Generated by `reports/external.py` from `external_distance.csv` and `external_makespan.csv` "
             "(do not edit by hand). Data: `../shared/external/` (see its README). Unit speeds and fuel "
             "rates, so time = route length; lines passable (deadheading along a required edge is allowed).",
             "", "Reproduce (see the README section *External benchmarks*): "
             "`python -m reports.studies.external --part distance --time-limit 120 --processes 2`, then "
             "`--part retry --retry-time-limit 120 --retry-start postman --processes 1`, then "
             "`--part makespan --families gdb,kshs --makespan-time-limit 30 --processes 1`; "
             f"this file was last written by `{command}`.", "",
             "Times are wall-clock seconds per solve (HiGHS, 1 thread) on a shared 2-core machine with other "
             "jobs running: pessimistic. The distance part and its retry were run on 13 Dec 2026 at about "
             "23:10-23:30 UTC with the endpoint tour model (`models/mip_tour.py`), load average about 3-5; the "
             "makespan part ran earlier under load average 8-17, when a solve got roughly 13-35 % of a core. "
             "The *CPU s* column is this process's CPU time in the solve.", ""]
    if aliases:
        lines += [f"Beullens D/F files are the same EDVRP instances as C/E (capacity differs only): each "
                  f"D/F row repeats the C/E solve ({len(aliases)} aliases; identical digests of d and lengths "
                  "are checked when the report is built).", ""]
    if mismatched:
        lines += [f"Not aliased (missing or different from their C/E twin): {', '.join(mismatched)}.", ""]
    postman = {}
    for r in dist_rows:
        if r.get("error"):
            continue
        if r.get("postman") is not None:
            postman[r["instance"]] = r["postman"]
        else:  # rows written before the postman column existed
            f = data / FAMILIES[r["family"]] / f"{r['instance']}.dat"
            if f.exists():
                inst = read_carp(f)
                postman[r["instance"]] = evaluate(inst, postman_plan(inst)).values["distance"]
    lines += distance_section(dist_rows, aliases, known, postman)
    retry_csv = out_dir / "external_distance_retry.csv"
    retry_rows = read_rows(retry_csv) if retry_csv.exists() else []
    if retry_rows:
        lines += retry_section(retry_rows)
        lines += combined_summary(dist_rows, retry_rows, aliases)
    if mk_rows:
        best_s: dict[str, int] = {}
        for r in dist_rows + retry_rows:
            if not r.get("error") and r.get("bound") is not None and math.isfinite(r["bound"]):
                best_s[r["instance"]] = max(best_s.get(r["instance"], 0), math.ceil(r["bound"] - 1e-6))
        work = {}
        for name in {r["instance"] for r in mk_rows}:
            fam = next((r["family"] for r in mk_rows if r["instance"] == name), "gdb")
            f = data / FAMILIES[fam] / f"{name}.dat"
            if f.exists():
                work[name] = load_carp(f).required_cost
        cert_csv = out_dir / "external_makespan_certify.csv"
        lines += makespan_certify_section(read_rows(cert_csv) if cert_csv.exists() else [], mk_rows)
        lines += makespan_section(mk_rows, best_s, work)
    path = out_dir / "external.md"
    from reports.studies import external_carp  # the capacitated section is that study's: keep it

    old = path.read_text() if path.exists() else ""
    if external_carp.BEGIN in old and external_carp.END in old:
        kept = external_carp.BEGIN + old.split(external_carp.BEGIN, 1)[1].split(external_carp.END, 1)[0]
        lines += ["", kept + external_carp.END]
    path.write_text("\n".join(lines) + "\n")
    return path


# -- main ------------------------------------------------------------------------------
def _select(data: Path, families: list[str], names: str | None) -> list[Path]:
    """The files to run: the families' files (Beullens: C and E only), filtered by name."""
    want = set(names.split(",")) if names else None
    files: list[Path] = []
    for fam in families:
        if fam not in FAMILIES:
            raise SystemExit(f"external: family {fam!r} is not one of {', '.join(FAMILIES)}")
        fs = instance_files(data, fam)
        if fam == "beullens":
            fs = [f for f in fs if f.stem[0] in "CE"]  # D = C, F = E (same instances)
        files += [f for f in fs if want is None or f.stem in want]
    return files


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, default=DATA, help=f"the shared external data (default {DATA})")
    p.add_argument("--part", choices=["distance", "makespan", "makespan-certify", "retry", "all"], default="all",
                   help="retry = rerun the distance instances not proven, with --retry-time-limit; "
                        "makespan-certify = the certified makespan (memetic + certify_plan) at --makespan-time-limit")
    p.add_argument("--families", default="gdb,kshs,beullens", help="comma list of gdb, kshs, beullens")
    p.add_argument("--instances", default=None,
                   help="comma list of instance names to run (default: all of the families; Beullens: C and E)")
    p.add_argument("--time-limit", type=float, default=120.0, help="seconds per distance solve (default 120)")
    p.add_argument("--makespan-time-limit", type=float, default=120.0, help="seconds per makespan solve (default 120)")
    p.add_argument("--retry-time-limit", type=float, default=600.0, help="seconds per retried solve (default 600)")
    p.add_argument("--retry-start", choices=["none", "postman"], default="none",
                   help="MIP start for retried solves: none, or the postman plan (the MIP then supplies the bound)")
    p.add_argument("--ks", default="2,3,4,5", help="fleet sizes for the makespan part")
    p.add_argument("--makespan-start-seconds", type=float, default=10.0,
                   help="makespan-certify: seconds of the memetic search before certify (default 10)")
    p.add_argument("--markdown-only", action="store_true", help="only rebuild external.md from the CSVs")
    add_campaign_args(p, default_out=ROOT / "reports")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    for name in ("pyomo", "models"):
        logging.getLogger(name).setLevel(logging.WARNING)
    out_dir = Path(args.out)
    command = "python -m reports.studies.external " + " ".join(argv if argv is not None else sys.argv[1:])
    if args.markdown_only:
        print(f"wrote {write_markdown(out_dir, args.data, command)}")
        return 0
    known = known_values(args.data)
    families = [f.strip() for f in args.families.split(",") if f.strip()]
    kw = campaign_kwargs(args, "external_distance.csv")
    kw.pop("csv_path")
    files = _select(args.data, families, args.instances)
    family_of = {f.stem: fam for fam in FAMILIES for f in instance_files(args.data, fam)}

    dist_tasks = [{"part": "distance", "instance": f.stem, "k": 1, "family": family_of[f.stem], "file": str(f),
                   "time_limit": args.time_limit, "known": known[(f.stem, "URPP_deadhead", 1)]} for f in files]
    dist_csv = out_dir / "external_distance.csv"
    if args.part in ("distance", "all"):
        dist_rows = run_campaign(dist_tasks, distance_worker, dist_csv, KEY, desc="external distance", **kw)
    else:  # makespan only: reuse the distance rows (tours and bounds) already in the CSV
        dist_rows = read_rows(dist_csv) if dist_csv.exists() else []
    if args.part == "retry":
        names = {f.stem for f in files}
        retry = [{**t, "part": "retry", "time_limit": args.retry_time_limit, "start": args.retry_start}
                 for t in dist_tasks
                 if any(r["instance"] == t["instance"] and not r.get("error") and not r["proven"]
                        and t["instance"] in names for r in dist_rows)]
        if retry:
            run_campaign(retry, distance_worker, out_dir / "external_distance_retry.csv", KEY,
                         desc="external retry", **kw)
        else:
            log.info("retry: every distance instance run so far is proven; nothing to retry")
    if args.part in ("makespan", "makespan-certify", "all"):
        done = {r["instance"]: r for r in dist_rows if not r.get("error")}
        missing = [f.stem for f in files if family_of[f.stem] in ("gdb", "kshs") and f.stem not in done]
        if missing:
            log.warning("makespan: no distance result yet for %s (run --part distance first); skipped",
                        ", ".join(missing))
        mk_tasks = []
        certify = args.part == "makespan-certify"
        for f in files:
            if family_of[f.stem] not in ("gdb", "kshs") or f.stem not in done:
                continue
            for k in (int(x) for x in args.ks.split(",")):
                mk_tasks.append({"part": args.part if certify else "makespan", "instance": f.stem, "k": k,
                                 "family": family_of[f.stem], "file": str(f),
                                 "time_limit": args.makespan_time_limit,
                                 "known": known[(f.stem, "MinMax_makespan", k)],
                                 "route": done[f.stem]["route"], "distance_bound": done[f.stem]["bound"],
                                 "start_seconds": args.makespan_start_seconds})
        if certify:
            run_campaign(mk_tasks, makespan_certify_worker, out_dir / "external_makespan_certify.csv", KEY,
                         desc="external makespan certify", **kw)
        else:
            run_campaign(mk_tasks, makespan_worker, out_dir / "external_makespan.csv", KEY,
                         desc="external makespan", **kw)
    print(f"wrote {write_markdown(out_dir, args.data, command)}")
    return 0


if __name__ == "__main__":
    from reports.campaign import run_main

    sys.exit(run_main(main))
