"""Certify a heuristic plan: run it, warm-start exact solvers from it, bound its gap.

:func:`certify` runs the heuristic (OGA or an ablation variant, paper
configuration by default), hands its plan as the warm start to the MIP
(:func:`models.mip_solve.solve_mip`, which also proves a lower bound), the
OR-Tools routing model (:func:`models.routing.solve_routing`, plans only, no
bound) or both, and turns the best bound -- the MIP's or the solver-free
:func:`models.bounds.lower_bound`, whichever is larger -- into the
heuristic's certified gap with :func:`models.certificate.certify_value`.

Time budget (``time_limit`` seconds for the whole call): the heuristic gets
at most :data:`HEURISTIC_SHARE` of it (it usually ends earlier, at its
generation budget); the exact solvers get what is left. With ``exact="both"``
routing runs first on :data:`ROUTING_SHARE` of the remainder (it only
searches for plans) and the MIP gets the rest, warm-started from the better
of the heuristic's and routing's plans, so its bound certifies the best plan
of both.

Every value reported is re-scored by :func:`instances.evaluate.evaluate`.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

from instances.errors import EdvrpError
from instances.evaluate import evaluate
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.solution import Solution
from instances.validate import validate

log = logging.getLogger(__name__)

HEURISTICS = ("oga", "oga-greedy", "oga-sort", "ga-no-order")
EXACT = ("mip", "routing", "both")
DEFAULT_TIME_LIMIT = 60.0
HEURISTIC_SHARE = 0.25
ROUTING_SHARE = 1 / 3
MIN_SOLVER_SECONDS = 0.05  # below this an exact solver is skipped rather than overrunning the limit


@dataclass
class CertifyResult:
    """The outcome of :func:`certify`; :meth:`to_dict` is the ``--json`` form.

    Attributes
    ----------
    instance, objective : str
    heuristic : Solution
        The heuristic's plan (scored).
    best : Solution
        The best plan of all methods (the heuristic's on ties).
    bound : float or None
        The best lower bound: the MIP's or :func:`models.bounds.lower_bound`,
        whichever is larger (``bound_source``: ``mip`` or ``combinatorial``).
    gap : float or None
        The heuristic's certified gap (heuristic - bound) / heuristic.
    status : str
        ``proven_optimal``, ``improved`` (an exact solver found a better plan),
        ``gap`` (bounded, not proven) or ``no_bound``.
    certificate : dict
        :class:`models.certificate.Certificate` as a dict.
    solvers : dict
        Per exact solver: its plan (Solution) -- details in ``to_dict``.
    runtime_s, time_limit : float
    """

    instance: str
    objective: str
    heuristic: Solution
    best: Solution
    bound: float | None
    gap: float | None
    status: str
    certificate: dict[str, Any]
    solvers: dict[str, Solution] = field(default_factory=dict)
    runtime_s: float = 0.0
    time_limit: float | None = None
    bound_source: str | None = None

    @property
    def proven_optimal(self) -> bool:
        return self.status == "proven_optimal"

    def to_dict(self) -> dict[str, Any]:
        """JSON-able summary (values, bound, gap, status and per-solver details)."""
        obj = self.objective

        def plan(sol: Solution) -> dict[str, Any]:
            return {"method": sol.method, "value": sol.values[obj], "values": dict(sol.values),
                    "runtime_s": sol.runtime_s, "routes": [[list(s) for s in r] for r in sol.routes]}

        exact = {}
        for name, sol in self.solvers.items():
            keep = ("status", "bound", "gap", "runtime_s", "warm_start_accepted", "cut_rounds", "time_limit")
            exact[name] = {"value": sol.values[obj], "runtime_s": sol.runtime_s,
                           **{k: sol.extra[k] for k in keep if k in sol.extra}}
        return {
            "instance": self.instance, "objective": obj,
            "heuristic": {**plan(self.heuristic), "seed": self.heuristic.seed},
            "best": plan(self.best),
            "bound": self.bound, "bound_source": self.bound_source, "gap": self.gap, "status": self.status,
            "proven_optimal": self.proven_optimal,
            "incumbent_gap": self.certificate.get("incumbent_gap"),
            "exact": exact, "runtime_s": self.runtime_s, "time_limit": self.time_limit,
        }


def _scored(inst: Instance, sol: Solution, method: str) -> Solution:
    validate(inst, sol)
    return sol.replace(values=evaluate(inst, sol).values, method=sol.method or method, instance=inst.name)


def run_heuristic(inst: Instance, objective: str, heuristic: str, seed: int,
                  time_limit: float | None, params: Any = None) -> Solution:
    """The heuristic's plan (OGA paper configuration unless ``params``), within ``time_limit``."""
    from heuristics.baselines import solve_variant
    from heuristics.params import OGAParams

    p = params if params is not None else OGAParams()
    if time_limit is not None:
        p = p.replace(time_limit=time_limit if p.time_limit is None else min(p.time_limit, time_limit))
    return solve_variant(inst, objective, heuristic, p, rng=seed, seed=seed)


def certify(instance: Instance, objective: str, heuristic: str = "oga", exact: str = "mip",
            time_limit: float | None = DEFAULT_TIME_LIMIT, seed: int = 0, *, params: Any = None,
            mip_gap: float = 1e-6, tolerance: float | None = None,
            use_simple_bound: bool = True) -> CertifyResult:
    """Run ``heuristic``, warm-start ``exact`` from its plan, and certify the heuristic's gap.

    Parameters
    ----------
    instance : Instance
    objective : {"distance", "time", "fuel"}
    heuristic : {"oga", "oga-greedy", "oga-sort", "ga-no-order"}
    exact : {"mip", "routing", "both"}
    time_limit : float or None
        Seconds for the whole call (see the module docstring for the split);
        None: no limit (the MIP runs to optimality, routing gets
        :data:`DEFAULT_TIME_LIMIT` seconds).
    seed : int
        Seed of the heuristic (and the MIP's ``random_seed``).
    params : heuristics.params.OGAParams, optional
        Heuristic settings (default: the paper's).
    mip_gap : float
        Relative gap at which the MIP stops.
    tolerance : float, optional
        Certified gap at or below which the heuristic is proven optimal
        (default ``mip_gap``).
    use_simple_bound : bool
        Also use :func:`models.bounds.lower_bound` (line lengths, speeds and
        depot distances; no solver) and keep the larger bound. It is the only
        bound with ``exact="routing"`` and often beats a MIP stopped early on
        makespan.

    Returns
    -------
    CertifyResult
    """
    from models.bounds import lower_bound
    from models.certificate import certify_value

    t0 = time.perf_counter()
    objective = parse_objective(objective)
    if heuristic not in HEURISTICS:
        raise EdvrpError(f"heuristic: {heuristic!r} is not one of {', '.join(HEURISTICS)}")
    if exact not in EXACT:
        raise EdvrpError(f"exact: {exact!r} is not one of {', '.join(EXACT)}")
    if time_limit is not None and not (math.isfinite(time_limit) and time_limit > 0):
        raise EdvrpError(f"time_limit: must be a positive number of seconds, got {time_limit!r}")
    deadline = math.inf if time_limit is None else t0 + time_limit

    def left() -> float:
        return deadline - time.perf_counter()

    # Import the solvers first (pyomo alone takes seconds on a loaded machine), so the
    # split below is made from the time really left.
    import heuristics.baselines  # noqa: F401
    if exact in ("routing", "both"):
        import models.routing  # noqa: F401
    if exact in ("mip", "both"):
        import models.mip_solve  # noqa: F401
    h_limit = None if time_limit is None else max(0.0, HEURISTIC_SHARE * left())
    h = _scored(instance, run_heuristic(instance, objective, heuristic, seed, h_limit, params), heuristic)
    log.info("%s: %s = %.6g in %.2f s", heuristic, objective, h.values[objective], h.runtime_s or 0.0)
    best = h
    solvers: dict[str, Solution] = {}

    def better(sol: Solution) -> None:
        nonlocal best
        v, b = sol.values[objective], best.values[objective]
        if v < b - 1e-12 * max(1.0, b):
            best = sol

    if exact in ("routing", "both"):
        from models.routing import solve_routing

        r_limit = DEFAULT_TIME_LIMIT if time_limit is None else (left() * (ROUTING_SHARE if exact == "both" else 1.0))
        if r_limit >= MIN_SOLVER_SECONDS:
            r = solve_routing(instance, objective, time_limit=r_limit, warm_start=best)
            r = _scored(instance, r, "routing")
            r.extra["time_limit"] = r_limit
            solvers["routing"] = r
            better(r)
        else:
            log.warning("routing skipped: %.3f s left of the time limit", max(0.0, left()))
    bound = None
    if exact in ("mip", "both"):
        from models.mip_solve import solve_mip

        m_limit = None if time_limit is None else left()
        if m_limit is None or m_limit >= MIN_SOLVER_SECONDS:
            m = solve_mip(instance, objective, time_limit=m_limit, mip_gap=mip_gap, warm_start=best, seed=seed)
            m = _scored(instance, m, "mip")
            m.extra["time_limit"] = m_limit
            solvers["mip"] = m
            better(m)
            bound = m.extra.get("bound")
        else:
            log.warning("mip skipped: %.3f s left of the time limit", max(0.0, left()))
    source = "mip" if bound is not None else None
    if use_simple_bound:
        sb = lower_bound(instance, objective)
        if bound is None or sb > bound:
            bound, source = sb, "combinatorial"
    cert = certify_value(h.values[objective], bound, best.values[objective],
                         tolerance=mip_gap if tolerance is None else tolerance)
    return CertifyResult(instance.name, objective, h, best, cert.bound, cert.gap, cert.status, cert.to_dict(),
                         solvers, time.perf_counter() - t0, time_limit, source)


def summary(res: CertifyResult) -> str:
    """A readable multi-line summary of a :class:`CertifyResult`."""
    obj = res.objective
    unit = {"distance": "m", "time": "s", "fuel": "L"}[obj]
    hv, bv = res.heuristic.values[obj], res.best.values[obj]
    out = [f"certify {res.heuristic.method} on {res.instance} ({obj})",
           f"  heuristic   {hv:.4f} {unit}   ({res.heuristic.runtime_s or 0:.2f} s, seed {res.heuristic.seed})"]
    for name, sol in res.solvers.items():
        x = sol.extra
        bits = [f"status {x.get('status')}"]
        if x.get("bound") is not None:
            bits.append(f"bound {x['bound']:.4f}")
        if x.get("warm_start_accepted") is not None:
            bits.append(f"warm start {'accepted' if x['warm_start_accepted'] else 'rejected'}")
        out.append(f"  {name:<11} {sol.values[obj]:.4f} {unit}   ({sol.runtime_s or 0:.2f} s; {', '.join(bits)})")
    out.append(f"  best        {bv:.4f} {unit}   (from {res.best.method})")
    src = {"mip": "the MIP's", "combinatorial": "combinatorial (models.bounds.lower_bound)"}
    out.append(f"  bound       {'none' if res.bound is None else f'{res.bound:.4f} {unit}'}"
               + ("" if res.bound is None else f"   ({src.get(res.bound_source, res.bound_source)})"))
    gap = "n/a (no bound)" if res.gap is None else f"{100 * res.gap:.4f} %"
    out.append(f"  certified gap of the heuristic: {gap}")
    verdict = {"proven_optimal": "the heuristic's plan is proven optimal",
               "improved": "not optimal: an exact solver found a better plan",
               "gap": "not proven optimal within the time limit",
               "no_bound": "no bound; run with --exact mip or both"}[res.status]
    out.append(f"  status: {res.status} ({verdict})")
    out.append(f"  total {res.runtime_s:.2f} s" + ("" if res.time_limit is None else f" of {res.time_limit:g} s"))
    return "\n".join(out)
