"""``edvrp.certify``: run a heuristic, warm-start the exact solvers from its plan, certify its gap.

The heuristic runs through :func:`edvrp.solve` (OGA in the paper's
configuration by default, or an ablation variant); its
:class:`~instances.result.Result` is then certified by
:func:`models.certify.certify_plan` (MIP, routing or both, warm-started from
it, and the solver-free :func:`models.bounds.lower_bound`).

Time (``time_limit`` seconds for the whole call, imports included): the
solvers' and the heuristics' modules are imported first (numba and scipy: about
0.7 s of an idle machine, a floor under any limit), then the heuristic may use
:data:`HEURISTIC_SHARE` of it (it usually ends earlier, at its generation
budget); the exact solvers get what is left. When they end early without a
proof (a bound that converged, a solver left out on a large farm) and at least
:data:`TIME_LEFT_SHARE` of the limit (and :data:`TIME_LEFT_MIN_S`) remains, the
memetic search gets the rest, warm-started from the best plan (never worse):
the returned plan and its certified gap (``incumbent_gap``) are then its; the
heuristic's own certificate keeps its plan, with the better plan as incumbent.

The result is a :class:`~instances.result.Result` for the *best plan found*;
``stats`` (a :class:`models.certify.CertifyStats`) holds the heuristic's
result and its certificate. :func:`certify_dict` is the ``--json`` form and
:func:`certify_summary` the readable one.
"""

from __future__ import annotations

import logging
import time
from typing import TYPE_CHECKING, Any

from instances.errors import EdvrpError
from instances.instance import Instance
from instances.objectives import parse_objective
from instances.result import Result
from instances.stopping import Deadline, check_time_limit

if TYPE_CHECKING:  # models.certify is imported when certify runs (it pulls in the solvers)
    from models.certify import CertifyStats

log = logging.getLogger(__name__)

DEFAULT_TIME_LIMIT = 60.0
HEURISTIC_SHARE = 0.25
#: The other heuristic whose plan also starts the exact solvers, and its share of the time left.
DEFAULT_START_METHOD = "memetic"
START_SHARE = 0.15
#: the time the exact solvers leave goes to the memetic search when at least this share of the limit is left
#: (a 510-line distance certify at 300 s ended after 100 s: its flow bound had converged)
TIME_LEFT_SHARE = 0.05
#: ... and at least this many seconds (the search's import and kernel loading take up to a second on a busy
#: machine; a 1 s certify of a 5-line farm ended 0.86 s late)
TIME_LEFT_MIN_S = 5.0


def certify(instance: Instance, objective: str, heuristic: str = "oga", exact: str = "mip", *,
            time_limit: float | None = DEFAULT_TIME_LIMIT, seed: int = 0, params: Any = None,
            mip_params: Any = None, tolerance: float | None = None, use_simple_bound: bool = True,
            start_method: str | None = DEFAULT_START_METHOD) -> Result[CertifyStats]:
    """Run ``heuristic``, warm-start ``exact`` from its plan, and certify the heuristic's gap.

    Parameters
    ----------
    instance : Instance
    objective : {"distance", "time", "fuel"}
    heuristic : str
        A method the registry flags ``heuristic`` (:func:`heuristics`: the OGA family and
        ``memetic``).
    exact : {"mip", "routing", "both"}
    time_limit : float or None
        Seconds for the whole call; None: no limit (the MIP runs to
        optimality, routing gets 60 s).
    seed : int
        Seed of the heuristic (and the MIP's ``random_seed``).
    params : heuristics.params.OGAParams, optional
        Heuristic settings (default: the paper's).
    mip_params : models.mip.MipParams, optional
    tolerance : float, optional
        Certified gap at or below which the heuristic is proven optimal (default: the MIP's gap).
    use_simple_bound : bool
        Also use :func:`models.bounds.lower_bound` and keep the larger bound.
    start_method : str or None
        When it is not ``heuristic``: run it too (:data:`START_SHARE` of the time after the
        heuristic) and start the exact solvers from the better plan; the certificate stays the
        heuristic's. Default ``memetic`` (measured in ``reports/warm_start_memetic.md``: as the
        MIP's start it helped in half the cases and never hurt); None: the heuristic's plan only.

    Returns
    -------
    Result
        The best plan found; ``stats.start`` is the heuristic's result and
        ``stats.certificate`` its certified gap.
    """
    started = time.perf_counter()  # the time limit counts from here, imports included
    from edvrp.methods import get_method, solve

    objective = parse_objective(objective)
    names = heuristics()
    if heuristic not in names:
        raise EdvrpError(f"heuristic: {heuristic!r} is not one of {', '.join(names)}")
    limit = check_time_limit(time_limit)
    if limit is not None and limit <= 0:
        raise EdvrpError(f"time_limit: must be a positive number of seconds, got {time_limit!r}")
    deadline = Deadline(limit, start=started)
    # import the solvers and the heuristics first (numba, scipy: 0.3-1 s each on a loaded machine), so
    # the split below is made from the time really left, not overrun by a first import inside a share
    from models.certify import EXACT, certify_plan, load_solvers

    if exact not in EXACT:
        raise EdvrpError(f"exact: {exact!r} is not one of {', '.join(EXACT)}")
    load_solvers()
    for name in (heuristic,) if start_method is None else (heuristic, start_method):
        get_method(name).load()
    h_limit = None if limit is None else max(0.0, HEURISTIC_SHARE * deadline.remaining())
    h = solve(instance, objective, heuristic, time_limit=h_limit, seed=seed, params=params)
    log.info("%s: %s = %.6g in %.2f s", heuristic, objective, h.value, h.runtime_s)
    other = None
    if start_method is not None and start_method != heuristic and not deadline.expired():
        s_limit = None if limit is None else START_SHARE * deadline.remaining()
        other = solve(instance, objective, start_method, time_limit=s_limit, seed=seed)
        log.info("%s (start of the exact solvers): %.6g in %.2f s", start_method, other.value, other.runtime_s)
    res = certify_plan(instance, objective, h, exact=exact, deadline=deadline, seed=seed, mip_params=mip_params,
                       tolerance=tolerance, use_simple_bound=use_simple_bound, incumbent=other)
    return _use_time_left(instance, res, deadline, seed, tolerance, mip_params)


def _use_time_left(instance: Instance, res: Result[CertifyStats], deadline: Deadline, seed: int,
                   tolerance: float | None, mip_params: Any) -> Result[CertifyStats]:
    r"""The memetic search, warm-started from the best plan, in the time the exact solvers left (module docstring).

    The bound stays the solvers'; the certificate is recomputed with the better plan as incumbent,
    :math:`\mathrm{gap} = (v - b) / v` for the returned plan's value v and the bound b.
    """
    from dataclasses import replace

    from instances.result import Status
    from models.certificate import certify_value
    from models.certify import FINISH_RESERVE_PER_LINE_S, FINISH_RESERVE_S, certify_tolerance
    from models.mip import MipParams

    if (deadline.time_limit is None or res.status in (Status.OPTIMAL, Status.INTERRUPTED) or res.bound is None
            or deadline.interrupted()):
        return res
    if deadline.remaining() < max(TIME_LEFT_MIN_S, TIME_LEFT_SHARE * deadline.time_limit):
        return res
    import heuristics.memetic  # noqa: F401 - its import (numba) inside the time it is given would overrun it
    from edvrp.methods import solve
    from heuristics.params import MemeticParams

    left = deadline.remaining() - FINISH_RESERVE_S - FINISH_RESERVE_PER_LINE_S * instance.n_lines

    # no offspring budget: the search has the time left (its default 3000 offspring ended a 510-line
    # distance certify at 157 s of its 300 s)
    more = solve(instance, res.objective, DEFAULT_START_METHOD, time_limit=left, seed=seed,
                 warm_start=res.solution, params=MemeticParams(iterations=None))
    log.info("%s in the time left (%.2f s): %.6g (was %.6g)", DEFAULT_START_METHOD, left, more.value, res.value)
    st = res.stats
    solvers = st.solvers + ((f"{DEFAULT_START_METHOD} (time left)", more),)
    if not more.value < res.value - 1e-12 * max(1.0, abs(res.value)):
        return replace(res, stats=replace(st, solvers=solvers))
    tol = certify_tolerance(MipParams() if mip_params is None else mip_params, tolerance)
    cert = certify_value(st.start.value, res.bound, more.value, tolerance=tol)
    proven = cert.incumbent_gap is not None and cert.incumbent_gap <= tol
    status = Status.OPTIMAL if proven else (Status.INTERRUPTED if more.status is Status.INTERRUPTED
                                            else res.status)
    return Result.of(instance, more.solution, res.objective, status=status, method=more.method,
                     runtime_s=deadline.elapsed(), bound=res.bound, seed=more.seed, warm_start_accepted=None,
                     stats=replace(st, certificate=cert, solvers=solvers))


def heuristics() -> list[str]:
    """The methods :func:`certify` accepts: those the registry flags ``heuristic``."""
    from edvrp.methods import method_names

    return method_names(heuristic=True)


def _plan(res: Result) -> dict[str, Any]:
    return {"method": res.method, "value": res.value, "values": res.values, "runtime_s": res.runtime_s,
            "status": res.status.value, "routes": [[list(s) for s in r] for r in res.routes]}


def certify_dict(res: Result[CertifyStats]) -> dict[str, Any]:
    """The ``certify --json`` object of a :func:`certify` result.

    Keys: ``instance``, ``objective``, ``heuristic`` and ``best`` (method,
    value, values, runtime_s, status, routes; the heuristic's with its seed),
    ``bound``, ``bound_source`` (``mip``, ``combinatorial``, ``colgen``,
    ``branch-and-price``, ``trips`` or ``flow``: which bound won), ``gap`` (the heuristic's certified gap),
    ``incumbent_gap`` (the best plan's), ``status`` (the best plan's status:
    ``optimal`` when proven), ``verdict`` (``proven_optimal``, ``improved``,
    ``gap``, ``no_bound``: what the bound says of the heuristic),
    ``proven_optimal`` (the heuristic), ``exact`` (per solver: value, status,
    bound, gap, runtime_s, warm_start_accepted, time_limit), ``runtime_s``,
    ``time_limit``.
    """
    from instances.formats.io import clean_json

    st = res.stats
    cert = st.certificate
    exact = {}
    for name, r in st.solvers:
        exact[name] = {"value": r.value, "status": r.status.value, "bound": r.bound, "gap": r.gap,
                       "runtime_s": r.runtime_s, "warm_start_accepted": r.warm_start_accepted,
                       "time_limit": getattr(r.stats, "time_limit", None)}
    return clean_json({
        "instance": res.instance, "objective": res.objective,
        "heuristic": {**_plan(st.start), "seed": st.start.seed},
        "best": _plan(res),
        "bound": res.bound, "bound_source": st.bound_source, "gap": cert.gap, "incumbent_gap": cert.incumbent_gap,
        "status": res.status.value, "verdict": st.verdict, "proven_optimal": cert.proven_optimal,
        "exact": exact, "runtime_s": res.runtime_s, "time_limit": st.time_limit,
    })


def certify_summary(res: Result[CertifyStats]) -> str:
    """A readable multi-line summary of a :func:`certify` result."""
    st = res.stats
    h = st.start
    unit = {"distance": "m", "time": "s", "fuel": "L"}[res.objective]
    out = [f"certify {h.method} on {res.instance} ({res.objective})",
           f"  heuristic   {h.value:.4f} {unit}   ({h.runtime_s:.2f} s, seed {h.seed}, {h.status.value})"]
    for name, r in st.solvers:
        bits = [f"status {r.status.value}"]
        if r.bound is not None:
            bits.append(f"bound {r.bound:.4f}")
        if r.warm_start_accepted is not None:
            bits.append(f"warm start {'accepted' if r.warm_start_accepted else 'not used'}")
        out.append(f"  {name:<11} {r.value:.4f} {unit}   ({r.runtime_s:.2f} s; {', '.join(bits)})")
    out.append(f"  best        {res.value:.4f} {unit}   (from {res.method})")
    src: dict[str | None, str] = {"mip": "the MIP's", "combinatorial": "combinatorial (models.bounds.lower_bound)",
                                  "colgen": "set-partitioning LP by column generation (models.makespan.bounds)",
                                  "branch-and-price": "branch-and-price (models.makespan.bounds)",
                                  "trips": "trip covering LP by column generation (models.trips)",
                                  "flow": "arc-flow LP with subtour cuts (models.flow_bound)"}
    out.append(f"  bound       {'none' if res.bound is None else f'{res.bound:.4f} {unit}'}"
               + ("" if res.bound is None else f"   ({src.get(st.bound_source, st.bound_source)})"))
    gap = "n/a (no bound)" if st.certificate.gap is None else f"{100 * st.certificate.gap:.4f} %"
    out.append(f"  certified gap of the heuristic: {gap}")
    verdict = {"proven_optimal": "the heuristic's plan is proven optimal",
               "improved": "not optimal: an exact solver found a better plan",
               "gap": "not proven optimal within the time limit",
               "no_bound": "no bound; run with --exact mip or both"}[st.verdict]
    out.append(f"  verdict: {st.verdict} ({verdict}); status of the best plan: {res.status.value}")
    out.append(f"  total {res.runtime_s:.2f} s" + ("" if st.time_limit is None else f" of {st.time_limit:g} s"))
    return "\n".join(out)


__all__ = ["certify", "certify_dict", "certify_summary", "heuristics", "DEFAULT_TIME_LIMIT", "HEURISTIC_SHARE",
           "TIME_LEFT_SHARE", "TIME_LEFT_MIN_S"]
