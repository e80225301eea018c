"""The one HiGHS set-up of every model: options, time-limit rule, quiet banner, start detection.

Every MIP and LP of :mod:`models` is driven through ``highspy`` with the
functions here, so that threads, seeds, gap, logging, the time-limit rule and
the reading of "was the MIP start accepted" are decided in one place:

* :func:`configured_highs` -- a ``highspy.Highs`` with the banner kept off
  stdout (it would corrupt ``--json`` output), the log collected in a list,
  threads / seed / gap / extra options set;
* :func:`set_time_limit` -- give HiGHS 90 % of what is left until a deadline
  (it overshoots its own limit by a little on large models), and the deadline
  itself to the interrupt callbacks, which stop the run once it has passed should
  the 10 % margin not suffice (a time limit, not an interrupt);
* :func:`run` -- ``h.run()`` in a worker thread, so that the main thread stays
  responsive to Ctrl-C even while HiGHS computes for seconds without calling
  back (presolve, a large root LP): an interrupt is honoured within
  :data:`INTERRUPT_GRACE` seconds (HiGHS is left to stop at its next interrupt
  callback in the background, and that model is not used again);
* :func:`run_mip` -- one MIP run from an optional start, and what it ended with;
* :func:`end_status` -- our status word for a cut loop that ended cleanly;
* :func:`start_accepted` -- whether the log says the MIP start was feasible.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from typing import Any

import numpy as np

from instances.stopping import interrupt_requested

#: after an interrupt, seconds to wait for HiGHS to stop before leaving it to stop in the background
INTERRUPT_GRACE = 0.3
#: how often the waiting main thread looks at the interrupt flag
_POLL = 0.02
#: HiGHS runs abandoned after an interrupt (still stopping in the background)
_ABANDONED: list[threading.Thread] = []


def abandoned_runs() -> int:
    """How many abandoned HiGHS runs are still alive. A process must not finalise the interpreter under
    one (the C++ runtime aborts): the CLI ends with ``os._exit`` when this is not 0."""
    return sum(t.is_alive() for t in _ABANDONED)


def quiet_highs() -> Any:
    """A ``highspy.Highs`` made with stdout silenced: its constructor prints a banner there."""
    import highspy

    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            h = highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    return h


def configured_highs(verbose: bool = False, threads: int = 1, seed: int = 0, mip_gap: float | None = None,
                     highs_options: dict[str, Any] | None = None) -> tuple[Any, list[str]]:
    """A quiet HiGHS with the solve options set, and the list its log lines are collected in.

    The log is always collected (it is how :func:`start_accepted` reads the
    verdict on a MIP start); ``verbose`` also echoes it on the console.
    """
    h = quiet_highs()
    lines: list[str] = []
    h.setOptionValue("output_flag", True)
    h.setOptionValue("log_to_console", bool(verbose))
    h.setOptionValue("threads", int(threads))
    h.setOptionValue("random_seed", int(seed))
    if mip_gap is not None:
        h.setOptionValue("mip_rel_gap", float(mip_gap))
    for key, val in (highs_options or {}).items():
        h.setOptionValue(key, val)
    h.cbLogging.subscribe(lambda ev: lines.extend(str(ev.message).splitlines()))
    return h, lines


def solve_lp(cost: np.ndarray, a_ub: np.ndarray, b_ub: np.ndarray, a_eq: np.ndarray, b_eq: np.ndarray,
             lower: np.ndarray, upper: np.ndarray, integer: np.ndarray | None = None,
             infeasible: float | None = None, until: float | None = None) -> float | None:
    r"""The optimum of a small linear programme (dense arrays or scipy sparse matrices), or None when HiGHS ends
    without one (``infeasible`` when HiGHS proves that there is no feasible point, if given).

    .. math::

        \min c^\top x \quad\text{s.t.}\quad A_{ub} x \le b_{ub}, \quad A_{eq} x = b_{eq}, \quad
        \ell \le x \le u, \quad x_j \in \mathbb{Z} \ (j \in \text{integer})

    (``-inf`` / ``inf`` in ``lower`` / ``upper`` for no bound; one thread; stopped at ``until``, a
    ``perf_counter`` value, and then None). It is HiGHS' simplex that
    ``scipy.optimize.linprog(method="highs")`` runs too, without importing scipy.optimize (0.4-0.9 s,
    a fixed cost of every certify). With ``integer`` (a boolean mask of the columns) it is a MIP solved
    to a zero gap (no time limit: these are small), and the value is HiGHS' dual bound, then equal to its
    optimum; None unless HiGHS reports it optimal.
    """
    import highspy

    h = quiet_highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", 1)
    inf = highspy.kHighsInf
    n = len(cost)
    h.addVars(n, np.where(np.isfinite(lower), lower, -inf), np.where(np.isfinite(upper), upper, inf))
    h.changeColsCost(n, np.arange(n, dtype=np.int32), np.asarray(cost, dtype=np.float64))
    row_lo = np.concatenate([np.full(len(b_ub), -inf), b_eq])
    row_up = np.concatenate([b_ub, b_eq])
    if hasattr(a_ub, "tocsr") or hasattr(a_eq, "tocsr"):  # scipy sparse: rows as they are
        import scipy.sparse as sp

        a_sp = sp.vstack([sp.csr_matrix(a_ub), sp.csr_matrix(a_eq)]).tocsr()
        h.addRows(a_sp.shape[0], row_lo, row_up, a_sp.nnz, a_sp.indptr[:-1].astype(np.int32),
                  a_sp.indices.astype(np.int32), a_sp.data.astype(np.float64))
    else:
        a = np.vstack([a_ub, a_eq])
        rows, cols = np.nonzero(a)
        starts = np.searchsorted(rows, np.arange(len(a))).astype(np.int32)
        h.addRows(len(a), row_lo, row_up, len(rows), starts, cols.astype(np.int32), a[rows, cols].astype(np.float64))
    mip = integer is not None and bool(np.any(integer))
    if mip:
        cols_int = np.flatnonzero(integer).astype(np.int32)
        h.changeColsIntegrality(len(cols_int), cols_int, np.full(len(cols_int), highspy.HighsVarType.kInteger))
        h.setOptionValue("mip_rel_gap", 0.0)
        h.setOptionValue("mip_abs_gap", 0.0)
    if until is not None and math.isfinite(until) and not set_time_limit(h, until, mip=mip):
        return None
    h.run()
    status = h.getModelStatus()
    if status == highspy.HighsModelStatus.kInfeasible and infeasible is not None:
        return infeasible
    if status != highspy.HighsModelStatus.kOptimal:
        return None
    info = h.getInfo()
    return float(info.mip_dual_bound if mip else info.objective_function_value)


def set_time_limit(h: Any, until: float, mip: bool = False) -> bool:
    """Give HiGHS 90 % of the time left until ``until`` (a ``perf_counter`` value), and ``until`` itself to
    its interrupt callbacks (:func:`interruptible`) as a hard stop; False when no time is left.

    An LP run compares HiGHS' ``time_limit`` with the model object's run time summed over every ``run()``
    (``getRunTime``), so its limit is that sum plus the share: a cut loop that re-runs one model would
    otherwise stop early (the flow bound stopped at 11.6 s of a 20 s budget). A MIP run (``mip``) compares
    it with its own run's clock, so its limit is the share alone: with the sum, a makespan MIP after 6 s of
    LP rounds on the same model ran 5 s past the certify limit (and a test MIP after 2.3 s of LPs, given
    2 s, ran 5.05 s)."""
    r = until - time.perf_counter()
    if r <= 0:
        return False
    if math.isfinite(r):
        h.setOptionValue("time_limit", (0.0 if mip else h.getRunTime()) + max(0.05, 0.9 * r))
    h._edvrp_until = until
    return True


def _past_until(h: Any) -> bool:
    """The deadline of the last :func:`set_time_limit` has passed (HiGHS went past its own limit)."""
    return time.perf_counter() > getattr(h, "_edvrp_until", math.inf)


def interruptible(h: Any) -> None:
    """Subscribe HiGHS' interrupt callbacks to the process-wide interrupt flag (once per model)."""
    if getattr(h, "_edvrp_interruptible", False):
        return

    def stop(ev: Any) -> None:
        if interrupt_requested() or _past_until(h):
            ev.interrupt()

    for cb in (h.cbSimplexInterrupt, h.cbMipInterrupt, h.cbIpmInterrupt):
        cb.subscribe(stop)
    h._edvrp_interruptible = True


def run(h: Any) -> bool:
    """``h.run()`` in a worker thread; True when it finished, False when it was abandoned after an interrupt.

    The main thread waits in short sleeps, so Python's SIGINT handler runs at
    once; HiGHS stops at its next interrupt callback (:func:`interruptible`).
    If that has not happened :data:`INTERRUPT_GRACE` seconds after the
    interrupt, the run is abandoned: the caller must not use ``h`` again (it
    stops by itself in the background).
    """
    interruptible(h)
    worker = threading.Thread(target=h.run, name="highs", daemon=True)
    worker.start()
    noticed = None
    while worker.is_alive():
        worker.join(_POLL)
        if interrupt_requested():
            noticed = time.perf_counter() if noticed is None else noticed
            if time.perf_counter() - noticed > INTERRUPT_GRACE:
                _ABANDONED.append(worker)
                return False
    return True


def run_mip(h: Any, start_cols: Any, lines: list[str]) -> tuple[Any, str | None, float]:
    """One HiGHS MIP run, from ``start_cols`` (the incumbent's column values) when given.

    Returns ``(model_status, stop, dual_bound)``: ``stop`` is ``infeasible``,
    ``time_limit``, ``interrupted`` or ``error`` when the loop calling it must
    end without a new point (else None); ``dual_bound`` is -inf when HiGHS has
    none. ``lines`` is cleared first so it holds this run's log only. After an
    abandoned run (:func:`run`) the status is None and ``h`` must not be used again.
    """
    import highspy

    if start_cols is not None:
        sol = highspy.HighsSolution()
        sol.col_value = list(np.asarray(start_cols, dtype=float))
        sol.value_valid = True
        h.setSolution(sol)
    lines.clear()
    if not run(h):
        return None, "interrupted", -math.inf
    ms = h.getModelStatus()
    info = h.getInfo()
    if ms == highspy.HighsModelStatus.kInfeasible:
        return ms, "infeasible", -math.inf
    db = float(info.mip_dual_bound)
    db = db if math.isfinite(db) else -math.inf
    if info.primal_solution_status != 2:  # no feasible point
        return ms, _stop_word(ms), db
    return ms, None, db


def _stop_word(ms: Any) -> str:
    import highspy

    if ms == highspy.HighsModelStatus.kTimeLimit:
        return "time_limit"
    if ms == highspy.HighsModelStatus.kInterrupt:
        # stopped by the callback at the deadline (no interrupt asked for): a time limit
        return "interrupted" if interrupt_requested() else "time_limit"
    return "error"


def end_status(ms: Any) -> str:
    """The status of a cut loop that ended cleanly after a HiGHS run with model status ``ms``."""
    import highspy

    if ms == highspy.HighsModelStatus.kOptimal:
        return "optimal"
    return _stop_word(ms)


def start_accepted(lines: list[str]) -> bool | None:
    """Whether HiGHS' log says the MIP start was feasible (None if it says nothing).

    HiGHS 1.7-1.16 write one of "Assessing feasibility of MIP solution ...:
    feasible | infeasible", "MIP start solution is (in)feasible" or
    "User-supplied values of discrete variables (cannot) yield feasible solution".
    """
    for line in lines:
        low = line.strip().lower()
        if low.startswith("assessing feasibility of mip solution"):
            return not low.endswith("infeasible")
    for line in lines:
        low = line.strip().lower()
        if "solution" in low and ("user" in low or "mip start" in low):
            if "infeasible" in low or "cannot" in low:
                return False
            if "feasible" in low:
                return True
    return None


__all__ = ["quiet_highs", "configured_highs", "solve_lp", "set_time_limit", "run", "interruptible", "run_mip",
           "end_status", "start_accepted", "abandoned_runs", "INTERRUPT_GRACE"]
