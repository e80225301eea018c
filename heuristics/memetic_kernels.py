r"""Compiled kernels of the memetic search: exact split, optimal entrances, local search.

Everything here is the compiled (numba) twin of the numpy reference in
:mod:`instances.plans.segments` and :mod:`instances.plans.split`, plus the local search,
which has no reference (it is checked move by move against the evaluator).
The functions use only plain loops over arrays, so the module also runs as
plain Python: :func:`interpreted` loads a second copy of this file with the
compiler switched off (same code, same results, some 100 times slower). That
copy is what a time-limited solve uses when the compiled code is not cached
yet (a first-ever compilation takes tens of seconds); with
``NUMBA_DISABLE_JIT=1`` (or without numba) this module itself is that code
(:mod:`instances.compiled`).

State of the local search (one route per machine, route r = machine r):

* ``seq[r, 0 .. rlen[r] + 1]``: the lines of route r with machine r's start
  and end node at the ends (the depot 0 or a yard, an index beyond the lines:
  arrays of the lines, such as ``length``, are never read there); ``rof[x]``, ``pof[x]``: route and position of line x;
* ``V[p, PRE, r, i]`` (prefix): least idle from the depot through ``seq[r, 1..i]``
  with line ``seq[r, i]`` driven in direction 0 / 1 (an entry per direction), on
  distance profile p (below, ``V`` is one profile's ``V[p]``);
  ``V[SUF, r, i]`` (suffix): least idle from line ``seq[r, i]`` in direction e
  through the rest of the route back to the depot; ``V[RSUF, r, i]`` (reversed
  suffix): from the depot through ``seq[r, n..i]`` (the route driven
  backwards) ending with ``seq[r, i]``; ``V[RPRE, r, i]`` (reversed prefix): from
  ``seq[r, i]`` backwards through ``seq[r, i-1..1]`` to the depot;
* ``wcum[r, i]``: work length of ``seq[r, 1..i]``; ``rc[r] = (idle, work, cost)``;
* ``dirs[r, i]``: the optimal direction of ``seq[r, i]`` in its route;
  ``fcum[r, i]`` / ``rcum[r, i]``: idle of the legs up to position i with
  those directions, driven forwards / backwards (all lines flipped), per profile;
* ``bst[r, i]``, ``ben[r, i]``: first and last position of the run of lines
  of one field (``lf``, the instance's ``line_field``) around position i.

**Distance profiles.** Machine r drives the flat distances ``D[p]`` of its
profile p = ``node[r, PROFILE]`` (``S[DIST]`` is (P, 2N, 2N); P = 1 without
profiles). Route r's cost, idle and directions are on its own profile; its
vectors and ``fcum``/``rcum`` are kept on every profile, so a piece of route
r1 placed in route r2 is scored on r2's profile in O(1) as before: every
move's new route is scored with ``V[p]`` and ``D[p]`` of the machine that
drives it. Two machines exchange routes only within one profile in a move
(:func:`decide`), and across profiles by :func:`swap_machines` (each route's
head vector on the other profile). With P profiles a route rebuild costs P
times the vectors; a move costs the same.

On a capacitated state (``S[CAPON]``) ``rc[r, COST]`` is route r's cost with
its optimal refill stops (:func:`cap_cost`, the refill programme
:func:`refill_scan`), while the vectors stay those without stops: the move
scores they give are a filter, and :func:`stage` prices a move that passes it
exactly before it is recorded. Load is a segment attribute (``lcum``, prefix
demand per route: a new route's load in O(pieces)), and each route keeps its
refill programme's table (``S[RDP]``), from which a new route that starts with
the first lines of its machine's route resumes the programme.

The tuple ``S`` holds these arrays at the slots named by module constants
(``S[SEQ]``, ``S[VEC]``, ... ``S[NODE]``: :func:`new_state`), the tuple ``WS``
the move workspace (``WS[PIECES]`` .. ``WS[MOVE]``: pieces, counters, the "last
modified / last tried" stamps of the granular search); the slots of their small
arrays have names too (``rc[r, COST]``, ``counter[MISMATCHES]``, ...). Numba
compiles a module constant in as a literal, so ``S[SEQ]`` is ``S[0]``.

The vectors are the 2x2 segment algebra of :mod:`instances.plans.segments` with
the depot folded in, so a new route built from *pieces* of existing routes
(a prefix, a suffix, a reversed prefix or suffix: O(1) each; a short chain:
one step per line) is scored with optimal directions throughout, without
choosing any entrance. A longer inner segment is scored in O(1) from
``fcum``/``rcum`` with its inner lines in their current directions and its two
end lines free (:func:`seg_ext`): an upper bound of its exact 2x2 matrix, so a
move that looks improving is improving. Each move is scored by scalar code
written for it; an accepted move is recorded as a list of pieces per changed
route (:func:`setp`) and applied by :func:`apply_move`, which also checks that
the recomputed route costs equal the scored ones, or do not exceed a scored
upper bound (``counter[MISMATCHES]`` counts any mismatch; the tests require 0).

Performance notes (measured on this machine): scoring a move costs some
10-20 ns. Two things made it ten times slower and are avoided on purpose:
a generic interpreter of piece lists (about 75 ns per route), and numba's
reference counting of array arguments in branchy functions (atomic
increments at every call that numba's pruning cannot remove, numba issue
#2350): the local-search functions are compiled with ``_nrt=False`` (they
allocate nothing), see ``_hot``.
"""

from __future__ import annotations

import importlib.util
import sys
from types import ModuleType

import numpy as np

from instances import compiled

_INTERPRETED = bool(globals().get("_EDVRP_INTERPRETED", False))

#: True when these kernels are compiled (numba present and on, and not the interpreted copy).
AVAILABLE = compiled.AVAILABLE and not _INTERPRETED
_jit = compiled.jit(compiled=AVAILABLE)
#: A small helper compiled into its callers (no call overhead in the hot loops).
_inline = compiled.jit(compiled=AVAILABLE, inline="always")
#: A local-search function compiled without reference counting: it allocates nothing, and numba's
#: reference counting of the arrays it receives (atomic increments at every call that its pruning pass
#: cannot remove in branchy code, numba issue #2350) cost several times the moves it scores.
_hot = compiled.jit(compiled=AVAILABLE, _nrt=False)


INF = np.inf
#: Pieces per route in a move description.
MAX_PIECES = 6
#: Capacitated moves: share of the predicted refill surcharge (:func:`stage`) added to a move's score without
#: stops before the move is priced exactly.
SURCHARGE_SHARE = 1.0
#: Segments up to this many lines are scored exactly inside a move, longer ones by :func:`seg_ext`.
EXACT_LEN = 8

# Named slots of the state's small arrays (module constants: numba compiles them in as literals).
#: ``V[kind, r, i, direction]``: prefix, suffix, reversed suffix, reversed prefix (module docstring).
PRE, SUF, RSUF, RPRE = 0, 1, 2, 3
#: ``rc[r, :]``: route r's idle metres, work metres and cost.
IDLE, WORK, COST = 0, 1, 2
#: ``node[k, :]``: machine k's start node, end node, type and distance profile.
START, END, TYPE, PROFILE = 0, 1, 2, 3
#: ``counter``: move evaluations (the budget of :func:`local_search`) and score mismatches
#: (:func:`apply_move`; always 0 unless the move scoring has a bug).
EVALUATIONS, MISMATCHES = 0, 1
#: ``counter`` on a capacitated state (profile counts, read by the tests and the speed report; they decide
#: nothing): moves that reached the surcharge filter of :func:`stage`, moves that passed it, routes priced
#: exactly there (:func:`cap_cost`), the lines those pricings scanned (after the lines they resumed), the
#: moves staged, and the routes whose refill programme :func:`update_route` rebuilt.
FILTERED, PASSED, PRICED, PRICED_LINES, STAGED, REBUILT = 2, 3, 4, 5, 6, 7
COUNTER_SLOTS = 8
#: ``WS[RESUME]``: the position in ``order`` where :func:`local_search` resumes, and whether
#: the interrupted pass had improved (1) or not (0).
RESUME_AT, RESUME_IMPROVED = 0, 1
#: ``WS[MOVE]``: the staged move's number of changed routes (1 or 2), whether the two new
#: routes exchange machines (1) and whether its predicted costs are upper bounds (1) or exact (0).
MOVE_ROUTES, MOVE_FLIP, MOVE_BOUND = 0, 1, 2
#: ``WS[PIECES][t, k, :]``: piece k of changed route t is positions lo..hi of route ``route``,
#: driven backwards when ``rev`` is 1.
PIECE_ROUTE, PIECE_LO, PIECE_HI, PIECE_REV = 0, 1, 2, 3


# Slots of the state tuple ``S`` (:func:`new_state`; named index constants, not a named tuple: numba
# types a named tuple argument several microseconds slower at every call from Python). Per route r (=
# machine r) over positions 0 .. rlen[r] + 1, and per line x; see the module docstring.
SEQ = 0          #: (M, L+2) int: route r's lines at 1..rlen[r], machine r's start and end node at the ends
RLEN = 1         #: (M,) int: lines of each route
ROF = 2          #: (L+1,) int: route of line x
POF = 3          #: (L+1,) int: position of line x in its route
VEC = 4          #: (P, 4, M, L+2, 2): the head and tail vectors ``V[p, PRE | SUF | RSUF | RPRE, r, i, e]``
WCUM = 5         #: (M, L+2): work metres of seq[r, 1..i]
RC = 6           #: (M, 3): ``rc[r, IDLE | WORK | COST]``
DIST = 7         #: (P, 2N, 2N) flat idle distances ``D[p]`` of each profile (``Instance.profile_flat``)
LENGTH = 8       #: (L+1,) line lengths
ALPHA = 9        #: (M,) cost per idle metre
BETA = 10        #: (M,) cost per work metre
BUF = 11         #: (2, L+2) int: the two new routes of a move being applied
COUNTER = 12     #: (COUNTER_SLOTS,) int: ``counter[EVALUATIONS | MISMATCHES | FILTERED ..]``
DIRS = 13        #: (M, L+2) int: optimal direction of seq[r, i]
FCUM = 14        #: (P, M, L+2): idle on profile p of the legs up to position i with those directions, forwards
RCUM = 15        #: (P, M, L+2): the same driven backwards
BST = 16         #: (M, L+2) int: first position of the field block around position i
BEN = 17         #: (M, L+2) int: last position of that block
LINE_FIELD = 18  #: (L+1,) int: field of each line ``lf`` (the instance's ``line_field``)
OFF = 19         #: (M,) fixed cost of each machine (its ready time for the makespan, else 0)
EM = 20          #: (M,) idle metres of each machine's empty route
NODE = 21        #: (M, 4) int: ``node[k, START | END | TYPE | PROFILE]``
CAPON = 22       #: (1,) int: ``CAP_STOPS`` on a capacitated instance (route costs with their optimal refill
                 #: stops), ``CAP_TRIPS`` in trip mode (each route one trip, its load at most Q), else 0
QCAP = 23        #: (M,) capacity Q_k (inf: unlimited)
USED = 24        #: (M,) capacity already used at the start u_k
GAMMA = 25       #: (M,) cost of one refill stop (tau_k for the makespan, else 0)
DEMAND = 26      #: (L+1,) line demands q (q_0 = 0)
SITES = 27       #: (n_sites,) int: refill site nodes (the depot 0 or yards)
DPW = 28         #: (L+2, 6): the refill programme's workspace (:func:`refill_scan`)
SIGMA = 29       #: (M,) route r's refill surcharge (cost with stops - without) per stop it needs at least (0: none)
LCUM = 30        #: (M, L+2): demand of seq[r, 1..i] (capacitated; load as a segment attribute)
RDP = 31         #: (M, L+2, 6): route r's refill programme table ``W`` (:func:`refill_scan`, capacitated)
LBOK = 32        #: (M,) int: 1 when machine k's cost without stops is a lower bound of its cost with stops
PENALTY = 33     #: (1,) trip mode: cost per unit of load above a trip's capacity (inf: such a move is rejected)
TAIL = 34        #: (2, L+2, 2): a staged move's new route t without stops, idle after each line (:func:`nostop_tail`)
STATE_SLOTS = 35
#: ``S[CAPON][0]``: a capacitated state (every route priced with its optimal refill stops), and trip mode
#: (every route one trip between two visits of the one refill site; a route's load above its capacity Q costs
#: ``S[PENALTY][0]`` per unit, HGS's penalised excess load, O(pieces) per move from the prefix loads).
CAP_STOPS, CAP_TRIPS = 1, 2

# Slots of the move workspace ``WS``: the staged move (:func:`stage`, :func:`apply_move`) and the
# granular bookkeeping.
PIECES = 0       #: (2, MAX_PIECES, 4) int: ``P[t, k, PIECE_ROUTE | PIECE_LO | PIECE_HI | PIECE_REV]``
N_PIECES = 1     #: (2,) int: pieces ``cnt[t]`` of changed route t
ROUTES = 2       #: (2,) int: the machine ``rt[t]`` of changed route t
RESUME = 3       #: (2,) int: ``prog[RESUME_AT | RESUME_IMPROVED]``
MODIFIED = 4     #: (M,) int: step ``rmod[r]`` at which route r last changed
TESTED = 5       #: (L+1,) int: step at which line u was last tried (-1: never)
STEP = 6         #: (1,) int: the number of moves applied in this descent (``step[0]``)
PREDICTED = 7    #: (2,) the staged move's predicted cost ``pred[t]`` of changed route t
MOVE = 8         #: (3,) int: ``mv[MOVE_ROUTES | MOVE_FLIP | MOVE_BOUND]``
WORKSPACE_SLOTS = 9


# --------------------------------------------------------------------------- primitives
@_inline
def ext(h0, h1, h, v, D):  # pragma: no cover - compiled
    """Head vector after appending line v to a head ending with line h (vector (h0, h1))."""
    n0 = min(h0 + D[2 * h + 1, 2 * v], h1 + D[2 * h, 2 * v])
    n1 = min(h0 + D[2 * h + 1, 2 * v + 1], h1 + D[2 * h, 2 * v + 1])
    return n0, n1


@_inline
def join(h0, h1, h, t0, t1, t, D):  # pragma: no cover - compiled
    """Least idle of a head (vector, last line h) followed by a tail (vector, first line t)."""
    a = min(h0 + D[2 * h + 1, 2 * t] + t0, h0 + D[2 * h + 1, 2 * t + 1] + t1)
    b = min(h1 + D[2 * h, 2 * t] + t0, h1 + D[2 * h, 2 * t + 1] + t1)
    return min(a, b)


@_jit
def route_entrances(lines, D, sn, en):  # pragma: no cover - compiled
    """Optimal entrances of the order ``lines`` from node ``sn`` to node ``en`` (the depot 0 or a yard;
    twin of :func:`instances.plans.segments.optimal_entrances`)."""
    n = lines.size
    ent = np.zeros(n, np.int64)
    if n == 0:
        return ent, 0.0
    back = np.zeros((n, 2), np.int64)
    x0 = lines[0]
    g0 = D[2 * sn, 2 * x0]
    g1 = D[2 * sn, 2 * x0 + 1]
    for i in range(1, n):
        u = lines[i - 1]
        v = lines[i]
        a0 = g0 + D[2 * u + 1, 2 * v]
        b0 = g1 + D[2 * u, 2 * v]
        a1 = g0 + D[2 * u + 1, 2 * v + 1]
        b1 = g1 + D[2 * u, 2 * v + 1]
        back[i, 0] = 1 if b0 < a0 else 0
        back[i, 1] = 1 if b1 < a1 else 0
        g0 = min(a0, b0)
        g1 = min(a1, b1)
    x = lines[n - 1]
    t0 = g0 + D[2 * x + 1, 2 * en]
    t1 = g1 + D[2 * x, 2 * en]
    e = 1 if t1 < t0 else 0
    idle = min(t0, t1)
    for i in range(n - 1, -1, -1):
        ent[i] = e
        e = back[i, e]
    return ent, idle


# --------------------------------------------------------------------------- refill stops
@_inline
def site_leg(u, v, D, sites):  # pragma: no cover - compiled
    """Shortest leg from flat node u to flat node v through a refill site (``R(u, v)`` of
    :mod:`instances.plans.refill`)."""
    best = INF
    for t in range(sites.size):
        w = 2 * sites[t]
        c = D[u, w] + D[w, v]
        if c < best:
            best = c
    return best


@_hot
def refill_scan(rows, row, lo, n, fixed, ent, D, sites, demand, cap, used, al, ga, sn, W, keep):  # pragma: no cover
    r"""The refill programme of :func:`refill_scan_bounded` without a bound (every row computed)."""
    refill_scan_bounded(rows, row, lo, n, fixed, ent, D, sites, demand, cap, used, al, ga, sn, W, keep, W, 0.0, INF)


@_hot
def refill_scan_bounded(rows, row, lo, n, fixed, ent, D, sites, demand, cap, used, al, ga, sn, W, keep, tail, base,
                        limit):  # pragma: no cover - compiled
    r"""The refill programme of :mod:`instances.plans.refill` over the lines ``rows[row, lo .. lo+n-1]``.

    Compiled twin of :func:`instances.plans.refill.place_refills` (costs only):
    fills ``W[j, 0:2]`` with :math:`H_j[b]` (least cost ``al`` idle + ``ga``
    stops of the first j lines, a trip ending after line j driven in direction
    b; j = 1..n) from machine start node ``sn`` with capacity ``cap`` (inf:
    unlimited) and ``used`` of it taken at the start; ``W[i, 2:4]`` holds
    :math:`E_i[a]`, ``W[0, 4:6]`` the start through a site (a part-loaded
    machine, or a full one where that way is shorter). With ``fixed`` the
    entrances are ``ent[row, lo + i]`` (else free).
    A prefix programme: :math:`H_j` does not depend on the lines after j, so
    one scan prices every piece that starts at ``lo`` (:func:`refill_end`).
    Work O(n T) for trips of at most T lines.

    Resuming (``keep`` > 0): ``W`` already holds the programme of a route whose
    first ``keep`` lines are these (its rows 0..keep: :math:`H_j` for j <= keep,
    :math:`E_i` for i < keep, the start through a site); those rows are the same
    for any continuation, so only :math:`E_{keep}` (which depends on the next
    line) and the rows after it are computed, the same values as a full scan.

    Bounded (``limit`` < inf; :func:`stage`): ``tail[lo + j - 1, b]`` is a
    lower bound of the idle after line j driven in direction b (through the
    rest of the route, without stops: :func:`nostop_tail`), so that
    :math:`\mathrm{base} + \min_b H_j[b] + \mathrm{al}\,\mathrm{tail}[j, b]` bounds the
    route's cost from below (:math:`H_j[b]` is the least cost of any
    programme's first j lines with line j in direction b, and no leg through
    a site is shorter than the direct one, ``S[LBOK]``); the scan stops at the
    first row (from row ``keep``) whose bound exceeds ``limit``. Returns that
    row, or n + 1 when every row was computed.
    """
    if limit < INF and keep > 0 and keep <= n and tail_bound(W, keep, lo, tail, base, al) > limit:
        return keep
    tol = cap * 1e-9 if cap < INF else 0.0
    part = cap < INF  # through a site before the first line: part-loaded, or shorter on a non-metric d
    if keep == 0:
        x0 = rows[row, lo]
        for a in range(2):
            W[0, 2 + a] = INF
            W[0, 4 + a] = INF
            if fixed and ent[row, lo] != a:
                continue
            W[0, 2 + a] = al * D[2 * sn, 2 * x0 + a]
            if part:
                W[0, 4 + a] = al * site_leg(2 * sn, 2 * x0 + a, D, sites) + ga
    elif keep < n:
        refill_stop(rows, row, lo, keep, fixed, ent, D, sites, al, ga, W)
    for j in range(keep + 1, n + 1):
        h0 = INF
        h1 = INF
        load = 0.0
        s00 = 0.0
        s01 = INF
        s10 = INF
        s11 = 0.0
        for i in range(j - 1, -1, -1):
            u = rows[row, lo + i]
            load += demand[u]
            if load > cap + tol:
                break
            if i < j - 1:  # S_{i+1..j} = T(i, i+1) S_{i+2..j}
                v = rows[row, lo + i + 1]
                t00 = D[2 * u + 1, 2 * v]
                t01 = D[2 * u + 1, 2 * v + 1]
                t10 = D[2 * u, 2 * v]
                t11 = D[2 * u, 2 * v + 1]
                if fixed:
                    if ent[row, lo + i] != 0:
                        t00 = INF
                        t01 = INF
                    else:
                        t10 = INF
                        t11 = INF
                    if ent[row, lo + i + 1] != 0:
                        t00 = INF
                        t10 = INF
                    else:
                        t01 = INF
                        t11 = INF
                n00 = min(t00 + s00, t01 + s10)
                n01 = min(t00 + s01, t01 + s11)
                n10 = min(t10 + s00, t11 + s10)
                n11 = min(t10 + s01, t11 + s11)
                s00, s01, s10, s11 = n00, n01, n10, n11
            for src in range(2):  # the start of this trip: E_i, or at i = 0 through a site first
                if src == 0:
                    if i == 0 and not load <= cap - used + tol:
                        continue
                    e0 = W[i, 2]
                    e1 = W[i, 3]
                else:
                    if i > 0 or not part:
                        continue
                    e0 = W[0, 4]
                    e1 = W[0, 5]
                if e0 < INF:
                    c = e0 + al * s00
                    if c < h0:
                        h0 = c
                    c = e0 + al * s01
                    if c < h1:
                        h1 = c
                if e1 < INF:
                    c = e1 + al * s10
                    if c < h0:
                        h0 = c
                    c = e1 + al * s11
                    if c < h1:
                        h1 = c
        W[j, 0] = h0
        W[j, 1] = h1
        if limit < INF and tail_bound(W, j, lo, tail, base, al) > limit:
            return j
        if j < n:  # a stop after line j, into line j+1
            refill_stop(rows, row, lo, j, fixed, ent, D, sites, al, ga, W)
    return n + 1


@_inline
def tail_bound(W, j, lo, tail, base, al):  # pragma: no cover - compiled
    """Lower bound of a route's cost from row j of its programme (:func:`refill_scan_bounded`)."""
    i = lo + j - 1
    return base + min(W[j, 0] + al * tail[i, 0], W[j, 1] + al * tail[i, 1])


@_inline
def refill_stop(rows, row, lo, j, fixed, ent, D, sites, al, ga, W):  # pragma: no cover - compiled
    """:math:`E_j[a]` of :func:`refill_scan` (``W[j, 2:4]``): a stop after line j, from :math:`H_j` (``W[j, 0:2]``)
    through the best site into line j+1 entered at a."""
    h0 = W[j, 0]
    h1 = W[j, 1]
    x = rows[row, lo + j - 1]
    y = rows[row, lo + j]
    for a in range(2):
        W[j, 2 + a] = INF
        if fixed and ent[row, lo + j] != a:
            continue
        best = INF
        if h0 < INF:
            best = h0 + al * site_leg(2 * x + 1, 2 * y + a, D, sites) + ga
        if h1 < INF:
            best = min(best, h1 + al * site_leg(2 * x, 2 * y + a, D, sites) + ga)
        W[j, 2 + a] = best


@_inline
def refill_end(rows, row, lo, j, D, al, en, W):  # pragma: no cover - compiled
    """Cost of the first j lines of a :func:`refill_scan` as a whole route, ending at node ``en``."""
    x = rows[row, lo + j - 1]
    return min(W[j, 0] + al * D[2 * x + 1, 2 * en], W[j, 1] + al * D[2 * x, 2 * en])


@_jit
def refill_cost(lines, ent, fixed, D, sites, demand, cap, used, al, ga, sn, en):  # pragma: no cover - compiled
    """Least ``al`` idle + ``ga`` stops of the route ``lines`` with optimal refill stops (and entrances
    unless ``fixed``): :func:`refill_scan` on one route, the value of
    :func:`instances.plans.refill.place_refills` (inf when no placement fits)."""
    n = lines.size
    if n == 0:
        return al * D[2 * sn, 2 * en]
    W = np.empty((n + 1, 6))
    rows = lines.reshape(1, n)
    er = ent.reshape(1, n)
    refill_scan(rows, 0, 0, n, fixed, er, D, sites, demand, cap, used, al, ga, sn, W, 0)
    return refill_end(rows, 0, 0, n, D, al, en, W)


@_jit
def refill_tables(tour, D, node, alpha, qcap, used, gamma, demand, sites, firsts):  # pragma: no cover
    """Capacitated piece tables: ``tables[which[t], a, b]`` = least alpha idle + gamma stops of the piece
    tour[a:b] for machine ``firsts[t]`` (its refill stops and entrances optimal; one table per distinct
    start, end, profile, capacity, start load and weights; ``D`` is (P, 2N, 2N), machine k drives
    ``D[node[k, PROFILE]]``; diagonal 0: an empty piece is priced by the split)."""
    n = tour.size
    K = firsts.size
    which = np.zeros(K, np.int64)
    own = np.zeros(K, np.int64)
    P = 0
    for t in range(K):
        k = firsts[t]
        which[t] = -1
        for t2 in range(t):
            k2 = firsts[t2]
            if (node[k2, START] == node[k, START] and node[k2, END] == node[k, END] and qcap[k2] == qcap[k]
                    and used[k2] == used[k] and alpha[k2] == alpha[k] and gamma[k2] == gamma[k]
                    and node[k2, PROFILE] == node[k, PROFILE]):
                which[t] = which[t2]
                break
        if which[t] < 0:
            which[t] = P
            own[P] = t
            P += 1
    tables = np.full((P, n + 1, n + 1), INF)
    W = np.empty((n + 1, 6))
    rows = tour.reshape(1, n)
    for q in range(P):
        k = firsts[own[q]]
        for a in range(n + 1):
            tables[q, a, a] = 0.0
        Dk = D[node[k, PROFILE]]
        for a in range(n):
            refill_scan(rows, 0, a, n - a, False, rows, Dk, sites, demand, qcap[k], used[k], alpha[k], gamma[k],
                        node[k, START], W, 0)
            for j in range(1, n - a + 1):
                tables[q, a, a + j] = refill_end(rows, 0, a, j, Dk, alpha[k], node[k, END], W)
    return tables, which


# --------------------------------------------------------------------------- split
@_jit
def piece_idle_table(tour, D, sn, en):  # pragma: no cover - compiled
    """Twin of :func:`instances.plans.segments.piece_idle`: idle of every piece tour[a:b] with optimal directions,
    driven from node ``sn`` to node ``en`` (diagonal 0: an empty piece is priced by the split)."""
    n = tour.size
    out = np.full((n + 1, n + 1), INF)
    for a in range(n + 1):
        out[a, a] = 0.0
    for a in range(n):
        x = tour[a]
        # segment matrix of tour[a..b-1], first line direction p, last direction q
        s00 = 0.0
        s01 = INF
        s10 = INF
        s11 = 0.0
        for b in range(a + 1, n + 1):
            y = tour[b - 1]
            if b > a + 1:
                u = tour[b - 2]
                t00 = D[2 * u + 1, 2 * y]
                t01 = D[2 * u + 1, 2 * y + 1]
                t10 = D[2 * u, 2 * y]
                t11 = D[2 * u, 2 * y + 1]
                n00 = min(s00 + t00, s01 + t10)
                n01 = min(s00 + t01, s01 + t11)
                n10 = min(s10 + t00, s11 + t10)
                n11 = min(s10 + t01, s11 + t11)
                s00, s01, s10, s11 = n00, n01, n10, n11
            st0 = D[2 * sn, 2 * x]
            st1 = D[2 * sn, 2 * x + 1]
            en0 = D[2 * y + 1, 2 * en]
            en1 = D[2 * y, 2 * en]
            out[a, b] = min(min(st0 + s00 + en0, st0 + s01 + en1), min(st1 + s10 + en0, st1 + s11 + en1))
    return out


@_jit
def piece_tables(tour, D, node, firsts):  # pragma: no cover - compiled
    """Piece idle tables for the machines ``firsts`` (one per distinct (start, end, profile), shared; ``D``
    is (P, 2N, 2N), machine k drives ``D[node[k, PROFILE]]``): the tables and, per entry of ``firsts``, the
    index of its table."""
    n = tour.size
    K = firsts.size
    which = np.zeros(K, np.int64)
    own = np.zeros(K, np.int64)
    P = 0
    for t in range(K):
        k = firsts[t]
        which[t] = -1
        for t2 in range(t):
            k2 = firsts[t2]
            if (node[k2, START] == node[k, START] and node[k2, END] == node[k, END]
                    and node[k2, PROFILE] == node[k, PROFILE]):
                which[t] = which[t2]
                break
        if which[t] < 0:
            which[t] = P
            own[P] = t
            P += 1
    tables = np.empty((P, n + 1, n + 1))
    for q in range(P):
        k = firsts[own[q]]
        tables[q] = piece_idle_table(tour, D[node[k, PROFILE]], node[k, START], node[k, END])
    return tables, which


@_jit
def split_types(tour, D, length, alpha, beta, off, em, node, members, counts, is_max):  # pragma: no cover
    """Twin of the exact type-count DP of :func:`instances.plans.split.optimal_split`.

    ``members[t, :counts[t]]`` are the machines of type t (interchangeable:
    equal weights, offset, start, end and profile; ``D`` is (P, 2N, 2N) and
    machine k drives ``D[node[k, PROFILE]]``). Machine k's cost of a piece is
    ``off[k] + alpha[k] idle + beta[k] work`` (``off``: the ready time for the
    makespan), of an empty piece ``off[k] + alpha[k] em[k]``.
    Returns ``pieces`` (M, 2): machine k serves tour[pieces[k, 0]:pieces[k, 1]]
    (empty when equal), and the value.
    """
    tables, which = piece_tables(tour, D, node, members[:, 0].copy())
    return split_types_tables(tour, tables, which, alpha, length, alpha, beta, off, em, members, counts, is_max)


@_jit
def split_types_cap(tour, D, length, alpha, beta, off, em, node, qcap, used, gamma, demand, sites, members, counts,
                    is_max):  # pragma: no cover - compiled
    """:func:`split_types` on a capacitated instance: each piece costs ``off[k]`` + its optimal refill
    programme (alpha idle with detours + gamma stops, :func:`refill_tables`) + ``beta[k]`` work."""
    tables, which = refill_tables(tour, D, node, alpha, qcap, used, gamma, demand, sites, members[:, 0].copy())
    return split_types_tables(tour, tables, which, np.ones(alpha.size), length, alpha, beta, off, em, members,
                              counts, is_max)


@_jit
def split_types_tables(tour, tables, which, scale, length, alpha, beta, off, em, members, counts,
                       is_max):  # pragma: no cover - compiled
    """The type-count DP of :func:`split_types` on given piece tables: type t's piece tour[a:b] costs
    ``off[k] + scale[k] tables[which[t], a, b] + beta[k] work`` (k its first member; ``scale`` is alpha
    for idle tables, ones for cost tables)."""
    n = tour.size
    M = alpha.size
    T = counts.size
    pieces = np.zeros((M, 2), np.int64)
    W = np.zeros(n + 1)
    for i in range(n):
        W[i + 1] = W[i] + length[tour[i]]
    radix = np.ones(T, np.int64)
    for t in range(1, T):
        radix[t] = radix[t - 1] * (counts[t - 1] + 1)
    n_states = radix[T - 1] * (counts[T - 1] + 1)
    f = np.full((n_states, n + 1), INF)
    f[0, 0] = 0.0
    from_t = np.full((n_states, n + 1), -1, np.int64)
    from_a = np.zeros((n_states, n + 1), np.int64)
    for s in range(n_states):
        for t in range(T):
            used = (s // radix[t]) % (counts[t] + 1)
            if used == counts[t]:
                continue
            s2 = s + radix[t]
            k = members[t, 0]
            al = alpha[k]
            sc = scale[k]
            be = beta[k]
            of = off[k]
            ce = of + al * em[k]
            idle = tables[which[t]]
            for a in range(n + 1):
                fa = f[s, a]
                if fa == INF:
                    continue
                # empty piece: the machine stays home (its empty route's cost)
                v = max(fa, ce) if is_max else fa + ce
                if v < f[s2, a]:
                    f[s2, a] = v
                    from_t[s2, a] = t
                    from_a[s2, a] = a
                for b in range(a + 1, n + 1):
                    c = of + sc * idle[a, b] + be * (W[b] - W[a])
                    v = max(fa, c) if is_max else fa + c
                    if v < f[s2, b]:
                        f[s2, b] = v
                        from_t[s2, b] = t
                        from_a[s2, b] = a
    s = n_states - 1
    b = n
    value = f[s, b]
    nxt = np.zeros(T, np.int64)
    while s != 0:
        t = from_t[s, b]
        a = from_a[s, b]
        k = members[t, nxt[t]]
        nxt[t] += 1
        pieces[k, 0] = a
        pieces[k, 1] = b
        s -= radix[t]
        b = a
    return pieces, value


@_jit
def split_order(tour, D, length, alpha, beta, off, em, node, order, is_max):  # pragma: no cover - compiled
    """Exact split for one machine order (order[0] takes the first piece), O(M n^2); costs as in
    :func:`split_types`."""
    tables, which = piece_tables(tour, D, node, order)
    return split_order_tables(tour, tables, which, alpha, length, alpha, beta, off, em, order, is_max)


@_jit
def split_order_cap(tour, D, length, alpha, beta, off, em, node, qcap, used, gamma, demand, sites, order,
                    is_max):  # pragma: no cover - compiled
    """:func:`split_order` on a capacitated instance (piece costs as in :func:`split_types_cap`)."""
    tables, which = refill_tables(tour, D, node, alpha, qcap, used, gamma, demand, sites, order)
    return split_order_tables(tour, tables, which, np.ones(alpha.size), length, alpha, beta, off, em, order, is_max)


@_jit
def split_order_tables(tour, tables, which, scale, length, alpha, beta, off, em, order, is_max):  # pragma: no cover
    """The one-order DP of :func:`split_order` on given piece tables (as :func:`split_types_tables`)."""
    n = tour.size
    M = alpha.size
    R = order.size
    pieces = np.zeros((M, 2), np.int64)
    W = np.zeros(n + 1)
    for i in range(n):
        W[i + 1] = W[i] + length[tour[i]]
    f = np.full(n + 1, INF)
    f[0] = 0.0
    choice = np.zeros((R, n + 1), np.int64)
    for r in range(R):
        k = order[r]
        idle = tables[which[r]]
        ce = off[k] + alpha[k] * em[k]
        g = np.full(n + 1, INF)
        for b in range(n + 1):
            g[b] = max(f[b], ce) if is_max else f[b] + ce
            choice[r, b] = b
        for a in range(n + 1):
            fa = f[a]
            if fa == INF:
                continue
            for b in range(a + 1, n + 1):
                c = off[k] + scale[k] * idle[a, b] + beta[k] * (W[b] - W[a])
                v = max(fa, c) if is_max else fa + c
                if v < g[b]:
                    g[b] = v
                    choice[r, b] = a
        f = g
    b = n
    for r in range(R - 1, -1, -1):
        a = choice[r, b]
        pieces[order[r], 0] = a
        pieces[order[r], 1] = b
        b = a
    return pieces, f[n]


# --------------------------------------------------------------------------- route state
@_hot
def update_route(r, S):  # pragma: no cover - compiled
    """Recompute route r's vectors (on every profile), directions, work, cost and line positions after its
    sequence changed. Its cost, idle and directions are those of machine r's own profile; the vectors and
    ``fcum``/``rcum`` of profile q price its pieces inside a route of a machine of profile q."""
    seq, rlen, rof, pof, V5, wcum, rc = S[SEQ], S[RLEN], S[ROF], S[POF], S[VEC], S[WCUM], S[RC]
    D3, length, alpha, beta = S[DIST], S[LENGTH], S[ALPHA], S[BETA]
    dirs, fcum3, rcum3, bst, ben, lf = S[DIRS], S[FCUM], S[RCUM], S[BST], S[BEN], S[LINE_FIELD]
    off, em, node = S[OFF], S[EM], S[NODE]
    n = rlen[r]
    seq[r, 0] = node[r, START]
    seq[r, n + 1] = node[r, END]
    wcum[r, 0] = 0.0
    for i in range(1, n + 2):
        v = seq[r, i]
        if i <= n:
            wcum[r, i] = wcum[r, i - 1] + length[v]
            rof[v] = r
            pof[v] = i
        else:  # the end node (the depot or a yard, index beyond length's L + 1 entries) has no work
            wcum[r, i] = wcum[r, i - 1]
    for q in range(D3.shape[0]):
        route_vectors(r, n, seq, V5[q], D3[q])
    p = node[r, PROFILE]
    V = V5[p]
    D = D3[p]
    if n == 0:
        rc[r, IDLE] = em[r]
        rc[r, WORK] = 0.0
        rc[r, COST] = off[r] + alpha[r] * em[r]
        return
    rc[r, IDLE] = V[PRE, r, n + 1, 0]
    rc[r, WORK] = wcum[r, n]
    rc[r, COST] = off[r] + alpha[r] * rc[r, IDLE] + beta[r] * rc[r, WORK]
    if S[CAPON][0] == 1:  # with its optimal refill stops (the vectors below stay those without stops)
        plain = rc[r, COST]
        rc[r, COST] = cap_cost(seq, r, n, r, S, 0)
        S[COUNTER][REBUILT] += 1
        W, table, lcum, demand = S[DPW], S[RDP], S[LCUM], S[DEMAND]
        for j in range(n + 1):  # its programme's rows: a move keeping its first lines resumes from them
            for c in range(6):
                table[r, j, c] = W[j, c]
        lcum[r, 0] = 0.0
        for i in range(1, n + 1):
            lcum[r, i] = lcum[r, i - 1] + demand[seq[r, i]]
        need = min_stops(route_load(seq, r, n, S[DEMAND]), S[QCAP][r], S[USED][r])
        S[SIGMA][r] = (rc[r, COST] - plain) / need if need > 0 and rc[r, COST] < INF else 0.0
    elif S[CAPON][0] == CAP_TRIPS:  # one trip: its prefix loads, its cost plus the penalty of its excess load
        lcum, demand = S[LCUM], S[DEMAND]
        lcum[r, 0] = 0.0
        for i in range(1, n + 1):
            lcum[r, i] = lcum[r, i - 1] + demand[seq[r, i]]
        rc[r, COST] += excess_cost(S, r, lcum[r, n])
    # optimal directions (back from the end) and the legs driven with them, forwards and backwards
    x = seq[r, n]
    z = 2 * seq[r, n + 1]
    dirs[r, n] = 1 if V[PRE, r, n, 1] + D[2 * x, z] < V[PRE, r, n, 0] + D[2 * x + 1, z] else 0
    for i in range(n, 1, -1):
        y = dirs[r, i]
        v = seq[r, i]
        u = seq[r, i - 1]
        a1 = V[PRE, r, i - 1, 1] + D[2 * u, 2 * v + y]
        dirs[r, i - 1] = 1 if a1 < V[PRE, r, i - 1, 0] + D[2 * u + 1, 2 * v + y] else 0
    dirs[r, 0] = 0
    dirs[r, n + 1] = 0
    for q in range(D3.shape[0]):
        Dq = D3[q]
        fcum = fcum3[q]
        rcum = rcum3[q]
        fcum[r, 0] = 0.0
        rcum[r, 0] = 0.0
        rcum[r, 1] = 0.0
        for i in range(1, n + 2):
            u = seq[r, i - 1]
            v = seq[r, i]
            fcum[r, i] = fcum[r, i - 1] + Dq[2 * u + 1 - dirs[r, i - 1], 2 * v + dirs[r, i]]
            if 2 <= i <= n:
                rcum[r, i] = rcum[r, i - 1] + Dq[2 * v + dirs[r, i], 2 * u + 1 - dirs[r, i - 1]]
    # runs of consecutive lines of one field (blocks)
    i = 1
    while i <= n:
        j = i
        while j < n and lf[seq[r, j + 1]] == lf[seq[r, i]]:
            j += 1
        for p in range(i, j + 1):
            bst[r, p] = i
            ben[r, p] = j
        i = j + 1


@_inline
def route_vectors(r, n, seq, V, D):  # pragma: no cover - compiled
    """Route r's four head and tail vectors ``V[PRE | SUF | RSUF | RPRE, r]`` on one profile's ``D``."""
    V[PRE, r, 0, 0] = 0.0
    V[PRE, r, 0, 1] = 0.0
    for i in range(1, n + 2):
        u = seq[r, i - 1]
        v = seq[r, i]
        h0, h1 = ext(V[PRE, r, i - 1, 0], V[PRE, r, i - 1, 1], u, v, D)
        V[PRE, r, i, 0] = h0
        V[PRE, r, i, 1] = h1
    V[SUF, r, n + 1, 0] = 0.0
    V[SUF, r, n + 1, 1] = 0.0
    for i in range(n, -1, -1):
        u = seq[r, i]
        v = seq[r, i + 1]
        for x in range(2):
            o = 2 * u + 1 - x
            V[SUF, r, i, x] = min(D[o, 2 * v] + V[SUF, r, i + 1, 0], D[o, 2 * v + 1] + V[SUF, r, i + 1, 1])
    # reversed: driven from the depot through seq[n], .., seq[1]
    V[RSUF, r, n + 1, 0] = 0.0
    V[RSUF, r, n + 1, 1] = 0.0
    for i in range(n, -1, -1):
        u = seq[r, i + 1]
        v = seq[r, i]
        h0, h1 = ext(V[RSUF, r, i + 1, 0], V[RSUF, r, i + 1, 1], u, v, D)
        V[RSUF, r, i, 0] = h0
        V[RSUF, r, i, 1] = h1
    V[RPRE, r, 0, 0] = 0.0
    V[RPRE, r, 0, 1] = 0.0
    for i in range(1, n + 2):
        u = seq[r, i]
        v = seq[r, i - 1]
        for x in range(2):
            o = 2 * u + 1 - x
            V[RPRE, r, i, x] = min(D[o, 2 * v] + V[RPRE, r, i - 1, 0], D[o, 2 * v + 1] + V[RPRE, r, i - 1, 1])


@_hot
def load_routes(pieces, tour, S):  # pragma: no cover - compiled
    """Set the state to the split ``pieces`` of ``tour`` (machine k serves tour[pieces[k,0]:pieces[k,1]])."""
    seq = S[SEQ]
    rlen = S[RLEN]
    M = rlen.size
    for r in range(M):
        a = pieces[r, 0]
        b = pieces[r, 1]
        n = b - a if b > a else 0
        for i in range(n):
            seq[r, i + 1] = tour[a + i]
        rlen[r] = n
        update_route(r, S)


@_inline
def build_route(P, t, cnt, seq, buf, b):  # pragma: no cover - compiled
    """Write the lines of the route described by ``P[t, :cnt]`` into buf[1..]; returns its length."""
    m = 0
    for k in range(cnt):
        r = P[t, k, PIECE_ROUTE]
        lo = P[t, k, PIECE_LO]
        hi = P[t, k, PIECE_HI]
        if lo > hi:
            continue
        if P[t, k, PIECE_REV] == 0:
            for p in range(lo, hi + 1):
                m += 1
                buf[b, m] = seq[r, p]
        else:
            for p in range(hi, lo - 1, -1):
                m += 1
                buf[b, m] = seq[r, p]
    return m


@_inline
def setp(P, t, k, r, lo, hi, rev):  # pragma: no cover - compiled
    """Piece k of changed route t: positions lo..hi of route r (rev: driven backwards)."""
    P[t, k, PIECE_ROUTE] = r
    P[t, k, PIECE_LO] = lo
    P[t, k, PIECE_HI] = hi
    P[t, k, PIECE_REV] = rev


@_inline
def rcost(S, k, idle, work, n):  # pragma: no cover - compiled
    """Machine k's cost off + alpha idle + beta work; an empty route (n == 0) drives its em idle metres."""
    if n == 0:
        return S[OFF][k] + S[ALPHA][k] * S[EM][k]
    return S[OFF][k] + S[ALPHA][k] * idle + S[BETA][k] * work


@_inline
def same_type(S, r1, r2):  # pragma: no cover - compiled
    """Machines r1 and r2 are interchangeable (same costs, start and end)."""
    return S[NODE][r1, TYPE] == S[NODE][r2, TYPE]


@_inline
def same_place(S, r1, r2):  # pragma: no cover - compiled
    """Machines r1 and r2 start at the same node and end at the same node (a route may change hands)."""
    node = S[NODE]
    return node[r1, START] == node[r2, START] and node[r1, END] == node[r2, END]


@_inline
def accept(c1, c2, old, cur, oth, is_max, eps):  # pragma: no cover - compiled
    """Whether new costs c1 + c2 of the changed routes (old: their sum now) improve the plan.

    Sums: the total decreases. Makespan (``cur`` the largest machine cost now,
    ``oth`` the largest outside the changed routes): lexicographic, the
    largest decreases, or stays and the total decreases.
    """
    new = c1 + c2
    if not is_max:
        return new < old - eps
    m = max(oth, max(c1, c2))
    if m < cur - eps:
        return True
    return m <= cur and new < old - eps


@_inline
def decide(ia, wa, na, ib, wb, nb, r1, r2, S, old, cur, oth, is_max, eps):  # pragma: no cover
    """New route a (idle, work, lines) for machine r1 and b for r2, or the other way round (only
    between machines of one start, end and distance profile, where the routes' idle stays the same).

    Returns (-1 reject | 0 accept | 1 accept with the machines exchanged, cost of r1, cost of r2).
    """
    c1 = rcost(S, r1, ia, wa, na)
    c2 = rcost(S, r2, ib, wb, nb)
    ok0 = accept(c1, c2, old, cur, oth, is_max, eps)
    if same_type(S, r1, r2) or not same_place(S, r1, r2) or S[NODE][r1, PROFILE] != S[NODE][r2, PROFILE]:
        return (0 if ok0 else -1), c1, c2
    f1 = rcost(S, r1, ib, wb, nb)
    f2 = rcost(S, r2, ia, wa, na)
    ok1 = accept(f1, f2, old, cur, oth, is_max, eps)
    if ok1:
        if not ok0:
            return 1, f1, f2
        if is_max:
            if max(f1, f2) < max(c1, c2) or (max(f1, f2) == max(c1, c2) and f1 + f2 < c1 + c2):
                return 1, f1, f2
        elif f1 + f2 < c1 + c2:
            return 1, f1, f2
    if ok0:
        return 0, c1, c2
    return -1, 0.0, 0.0


@_inline
def chain_ext(h0, h1, h, seq, r, s, e, rev, D):  # pragma: no cover - compiled
    """Extend a head through positions s..e of route r (rev: e down to s), exactly, one step per line."""
    if rev == 0:
        for p in range(s, e + 1):
            x = seq[r, p]
            h0, h1 = ext(h0, h1, h, x, D)
            h = x
    else:
        for p in range(e, s - 1, -1):
            x = seq[r, p]
            h0, h1 = ext(h0, h1, h, x, D)
            h = x
    return h0, h1, h


@_inline
def seg_ext(h0, h1, h, r, s, e, rev, seq, dirs, fcum, rcum, D):  # pragma: no cover - compiled
    """Extend a head through positions s..e of route r (rev: driven backwards) in O(1).

    Uses the segment's 2x2 matrix with its inner lines kept in their current
    (optimal) directions and only its two end lines free: an upper bound of
    the exact matrix (equal unless the inner directions should change), so a
    move scored with it that improves does improve. Exact for 1-2 lines.
    """
    if e < s:
        return h0, h1, h
    if rev == 0:
        f = seq[r, s]
        z = seq[r, e]
    else:
        f = seq[r, e]
        z = seq[r, s]
    # into the first line, in either direction
    t0 = min(h0 + D[2 * h + 1, 2 * f], h1 + D[2 * h, 2 * f])
    t1 = min(h0 + D[2 * h + 1, 2 * f + 1], h1 + D[2 * h, 2 * f + 1])
    k = e - s + 1
    if k == 1:
        return t0, t1, f
    if k == 2:
        n0 = min(t0 + D[2 * f + 1, 2 * z], t1 + D[2 * f, 2 * z])
        n1 = min(t0 + D[2 * f + 1, 2 * z + 1], t1 + D[2 * f, 2 * z + 1])
        return n0, n1, z
    if rev == 0:
        ea = 2 * seq[r, s + 1] + dirs[r, s + 1]  # entrance of the second line
        xb = 2 * seq[r, e - 1] + 1 - dirs[r, e - 1]  # exit of the last but one
        mid = fcum[r, e - 1] - fcum[r, s + 1]
    else:  # driven backwards: every inner line flipped
        ea = 2 * seq[r, e - 1] + 1 - dirs[r, e - 1]
        xb = 2 * seq[r, s + 1] + dirs[r, s + 1]
        mid = rcum[r, e - 1] - rcum[r, s + 1]
    a = min(t0 + D[2 * f + 1, ea], t1 + D[2 * f, ea]) + mid
    return a + D[xb, 2 * z], a + D[xb, 2 * z + 1], z


@_inline
def mid_ext(h0, h1, h, r, s, e, rev, seq, dirs, fcum, rcum, D):  # pragma: no cover - compiled
    """Extend a head through positions s..e of route r: exactly when short, else by :func:`seg_ext`.

    Returns (h0, h1, h, bound, steps): ``bound`` is 1 when the result is an
    upper bound; ``steps`` the work done (for the evaluation budget).
    """
    if e - s + 1 <= EXACT_LEN:
        h0, h1, h = chain_ext(h0, h1, h, seq, r, s, e, rev, D)
        return h0, h1, h, 0, max(e - s + 1, 0)
    h0, h1, h = seg_ext(h0, h1, h, r, s, e, rev, seq, dirs, fcum, rcum, D)
    return h0, h1, h, 1, 1


@_inline
def removal_idle(r, s, e, seq, rlen, V, D):  # pragma: no cover - compiled
    """Idle of route r without its positions s..e (0 when nothing is left)."""
    if s == 1 and e == rlen[r]:
        return 0.0
    return join(V[PRE, r, s - 1, 0], V[PRE, r, s - 1, 1], seq[r, s - 1],
                V[SUF, r, e + 1, 0], V[SUF, r, e + 1, 1], seq[r, e + 1], D)


@_inline
def _write(r, b, m, seq, rlen, buf):  # pragma: no cover - compiled
    for p in range(1, m + 1):
        seq[r, p] = buf[b, p]
    rlen[r] = m


@_hot
def apply_move(S, WS):  # pragma: no cover - compiled
    """Apply the move :func:`stage` recorded: rebuild routes ``rt[:nr]`` from the pieces ``P[t, :cnt[t]]``.

    With ``flip`` the two new routes exchange machines. ``pred`` holds the
    costs the move's scoring predicted for routes rt[0], rt[1] (exact, or an
    upper bound when ``mv[MOVE_BOUND]`` is 1); a recomputed cost that differs from an
    exact prediction, or exceeds a bound, is counted in ``counter[MISMATCHES]`` (a bug
    detector the tests read; it must stay 0). The move functions only record
    a move and return: a function that passes arrays on to another compiled
    call pays reference counting on every entry, ten times the cost of
    scoring the moves themselves (see the module docstring).
    """
    seq, rlen, rc, buf, counter = S[SEQ], S[RLEN], S[RC], S[BUF], S[COUNTER]
    P, cnt, rt, rmod, step, pred = WS[PIECES], WS[N_PIECES], WS[ROUTES], WS[MODIFIED], WS[STEP], WS[PREDICTED]
    mv = WS[MOVE]
    nr = mv[MOVE_ROUTES]
    flip = mv[MOVE_FLIP] == 1
    m0 = build_route(P, 0, cnt[0], seq, buf, 0)
    m1 = 0
    if nr == 2:
        m1 = build_route(P, 1, cnt[1], seq, buf, 1)
    if flip:
        _write(rt[0], 1, m1, seq, rlen, buf)
        _write(rt[1], 0, m0, seq, rlen, buf)
    else:
        _write(rt[0], 0, m0, seq, rlen, buf)
        if nr == 2:
            _write(rt[1], 1, m1, seq, rlen, buf)
    step[0] += 1
    for t in range(nr):
        r = rt[t]
        update_route(r, S)
        counter[EVALUATIONS] += rlen[r]  # the budget counts the O(n) rebuild too
        rmod[r] = step[0]
        want = pred[t]
        tol = 1e-7 * (abs(want) + 1.0)
        if rc[r, COST] > want + tol or (mv[MOVE_BOUND] == 0 and rc[r, COST] < want - tol):
            counter[MISMATCHES] += 1


@_hot
def cap_cost(rows, row, n, k, S, keep):  # pragma: no cover - compiled
    """Machine k's cost of the route ``rows[row, 1..n]`` with its optimal refill stops (:func:`cap_cost_bounded`
    without a bound)."""
    return cap_cost_bounded(rows, row, n, k, S, keep, S[DPW], INF)[0]


@_hot
def cap_cost_bounded(rows, row, n, k, S, keep, tail, limit):  # pragma: no cover - compiled
    """Machine k's cost of the route ``rows[row, 1..n]`` with its optimal refill stops and entrances:
    ``off[k]`` + the refill programme (alpha idle + gamma stops, :func:`refill_scan`) + beta work.
    Its first ``keep`` lines are machine k's current first lines: the programme resumes from route k's
    table (``S[RDP]``) after them, the same value as a full scan.

    With ``limit`` < inf and ``tail`` the route's idle bounds after each line
    (:func:`nostop_tail`): inf as soon as the programme shows that the cost
    exceeds ``limit`` (:func:`refill_scan_bounded`). Returns the cost and the
    rows of the programme computed."""
    if n == 0:
        return S[OFF][k] + S[ALPHA][k] * S[EM][k], 0
    length, node, W = S[LENGTH], S[NODE], S[DPW]
    if keep > 0:
        table = S[RDP]
        for j in range(keep + 1):
            for c in range(6):
                W[j, c] = table[k, j, c]
    D = S[DIST][node[k, PROFILE]]
    work = 0.0
    for p in range(1, n + 1):
        work += length[rows[row, p]]
    al = S[ALPHA][k]
    base = S[OFF][k] + S[BETA][k] * work
    stop = refill_scan_bounded(rows, row, 1, n, False, rows, D, S[SITES], S[DEMAND], S[QCAP][k], S[USED][k], al,
                               S[GAMMA][k], node[k, START], W, keep, tail, base, limit)
    if stop <= n:
        return INF, stop - keep
    return S[OFF][k] + refill_end(rows, row, 1, n, D, al, node[k, END], W) + S[BETA][k] * work, n - keep


@_inline
def nostop_tail(rows, row, n, k, S, tail):  # pragma: no cover - compiled
    """Machine k's route ``rows[row, 1..n]`` without stops: ``tail[i, b]``, the least idle after line i driven in
    direction b to k's end node (i = 1..n, optimal directions), and the route's least cost off + alpha idle +
    beta work. With ``S[LBOK][k]`` these are lower bounds of the same with stops (:func:`site_bound_ok`)."""
    if n == 0:
        return S[OFF][k] + S[ALPHA][k] * S[EM][k]
    node = S[NODE]
    D = S[DIST][node[k, PROFILE]]
    length = S[LENGTH]
    x = rows[row, n]
    en = 2 * node[k, END]
    tail[n, 0] = D[2 * x + 1, en]
    tail[n, 1] = D[2 * x, en]
    work = length[x]
    for i in range(n - 1, 0, -1):
        x = rows[row, i]
        y = rows[row, i + 1]
        work += length[x]
        for b in range(2):
            o = 2 * x + 1 - b
            tail[i, b] = min(D[o, 2 * y] + tail[i + 1, 0], D[o, 2 * y + 1] + tail[i + 1, 1])
    x = rows[row, 1]
    sn = 2 * node[k, START]
    idle = min(D[sn, 2 * x] + tail[1, 0], D[sn, 2 * x + 1] + tail[1, 1])
    return S[OFF][k] + S[ALPHA][k] * idle + S[BETA][k] * work


@_inline
def accept_limit(other, old, cur, is_max, eps):  # pragma: no cover - compiled
    """An upper bound of the costs c of one changed route that :func:`accept` can take when the other one's
    cost is at least ``other`` (inf: any), with a relative margin of 1e-9 for rounding."""
    if old == INF or other == -INF:
        return INF
    if other == INF:
        return -INF
    lim = old - eps - other
    if is_max:
        lim = min(cur, max(cur - eps, lim))
    return lim + 1e-9 * (abs(lim) + abs(old) + abs(other) + 1.0)


@_inline
def route_load(rows, row, n, demand):  # pragma: no cover - compiled
    """Demand of the lines rows[row, 1..n]."""
    load = 0.0
    for p in range(1, n + 1):
        load += demand[rows[row, p]]
    return load


@_inline
def min_stops(load, cap, used):  # pragma: no cover - compiled
    """Fewest refill stops a route of demand ``load`` needs (capacity ``cap``, ``used`` of it at the start):
    ceil((load + used) / cap) - 1, a lower bound (lines are not split between loads)."""
    if cap == INF or load + used <= cap * (1 + 1e-9):
        return 0
    return int(np.ceil((load + used) / cap * (1 - 1e-12))) - 1


@_inline
def surcharge(S, k, load):  # pragma: no cover - compiled
    """Predicted refill surcharge of machine k serving lines of demand ``load``: the stops it needs at least
    times k's current surcharge per stop (the fleet's mean when k's route needs none)."""
    need = min_stops(load, S[QCAP][k], S[USED][k])
    if need == 0:
        return 0.0
    sig = S[SIGMA][k]
    if sig <= 0.0:
        tot = 0.0
        cnt = 0
        for r in range(S[SIGMA].size):
            if S[SIGMA][r] > 0.0:
                tot += S[SIGMA][r]
                cnt += 1
        sig = tot / cnt if cnt > 0 else 0.0
    return SURCHARGE_SHARE * need * sig


@_inline
def excess_cost(S, k, load):  # pragma: no cover - compiled
    """Trip mode: the penalty ``S[PENALTY][0]`` per unit of ``load`` above machine k's capacity (0 within it,
    inf above it with an infinite penalty)."""
    over = load - S[QCAP][k] * (1 + 1e-9)
    if over <= 0.0:
        return 0.0
    return S[PENALTY][0] * (load - S[QCAP][k])


@_inline
def pieces_load(P, t, cnt, lcum):  # pragma: no cover - compiled
    """Demand of the new route described by ``P[t, :cnt]``: O(1) per piece from the routes' prefix loads."""
    load = 0.0
    for k in range(cnt):
        lo = P[t, k, PIECE_LO]
        hi = P[t, k, PIECE_HI]
        if lo <= hi:
            r = P[t, k, PIECE_ROUTE]
            load += lcum[r, hi] - lcum[r, lo - 1]
    return load


@_inline
def prefix_kept(P, t, cnt, k):  # pragma: no cover - compiled
    """How many first lines of the new route ``P[t, :cnt]`` are machine k's current first lines (its first
    piece a forward prefix of route k; else 0)."""
    if cnt == 0 or P[t, 0, PIECE_ROUTE] != k or P[t, 0, PIECE_LO] != 1 or P[t, 0, PIECE_REV] != 0:
        return 0
    return max(P[t, 0, PIECE_HI], 0)


@_hot
def price_move(S, WS, nr, flip, old, cur, oth, is_max, eps):  # pragma: no cover - compiled
    """The exact pricing of a capacitated move that passed the surcharge filter of :func:`stage` (its lower
    bounds there): (accepted, cost of route rt[0], cost of route rt[1]). Not inlined into the move functions
    (one copy instead of one per call site of :func:`stage`: it runs for some 5 % of the moves staged)."""
    P, cnt, rt, buf, seq, counter = WS[PIECES], WS[N_PIECES], WS[ROUTES], S[BUF], S[SEQ], S[COUNTER]
    m0 = build_route(P, 0, cnt[0], seq, buf, 0)
    m1 = 0
    if nr == 2:
        m1 = build_route(P, 1, cnt[1], seq, buf, 1)
    # new route t for machine rt[t]: buffer row b[t] of m[t] lines (with flip, the rows change machines)
    ba = 1 if nr == 2 and flip else 0
    ma = m1 if ba == 1 else m0
    mb = m0 if ba == 1 else m1
    tail, lbok = S[TAIL], S[LBOK]
    # lower bounds (where no leg through a site is shorter than the direct one, LBOK): each new route's
    # exact cost without stops, then, while its programme is scanned, the cost of its first j lines with
    # their stops plus the rest without stops (refill_scan_bounded). A move is rejected as soon as its
    # bounds cannot be accepted, which rejects only moves that the exact prices reject (the same moves,
    # values and evaluation counts as pricing both routes in full)
    lb1 = nostop_tail(buf, ba, ma, rt[0], S, tail[0]) if lbok[rt[0]] == 1 else -INF
    lb2 = 0.0
    if nr == 2:
        lb2 = nostop_tail(buf, 1 - ba, mb, rt[1], S, tail[1]) if lbok[rt[1]] == 1 else -INF
    lim = accept_limit(lb2, old, cur, is_max, eps) if lbok[rt[0]] == 1 else INF
    if lb1 > lim:
        counter[EVALUATIONS] += m0 + m1
        return False, 0.0, 0.0
    # each new route's programme resumes after the first lines it keeps of its machine's route
    keep = prefix_kept(P, ba, cnt[ba], rt[0])
    pred1, rows = cap_cost_bounded(buf, ba, ma, rt[0], S, keep, tail[0], lim)
    counter[PRICED] += 1
    counter[PRICED_LINES] += rows
    if nr == 2:
        lim = accept_limit(pred1, old, cur, is_max, eps) if lbok[rt[1]] == 1 else INF
        if pred1 == INF or lb2 > lim:
            counter[EVALUATIONS] += m0 + m1
            return False, 0.0, 0.0
        keep = prefix_kept(P, 1 - ba, cnt[1 - ba], rt[1])
        pred2, rows = cap_cost_bounded(buf, 1 - ba, mb, rt[1], S, keep, tail[1], lim)
        counter[PRICED] += 1
        counter[PRICED_LINES] += rows
    else:
        pred2 = 0.0
    counter[EVALUATIONS] += m0 + m1
    if not accept(pred1, pred2, old, cur, oth, is_max, eps):
        return False, 0.0, 0.0
    counter[STAGED] += 1
    return True, pred1, pred2


@_inline
def stage(S, WS, nr, flip, pred1, pred2, bound, old, cur, oth, is_max, eps):  # pragma: no cover - compiled
    """Record that the move described in ``P`` is to be applied (see :func:`apply_move`); True when staged.

    On a capacitated instance ``pred1``, ``pred2`` are the scores without stops.
    The move is dropped (False) unless they plus each new route's predicted
    refill surcharge (:func:`surcharge`, O(route)) are accepted (:func:`accept`
    against ``old``, ``cur``, ``oth``: the routes' costs with stops); then its
    routes are priced exactly, each with its optimal refill stops (:func:`cap_cost`:
    the refill programme re-run on the routes the move touches), and it is
    recorded only if those costs are accepted. With ``SURCHARGE_SHARE`` 0 and the
    triangle inequality through the sites the first test is a lower bound
    (a move it rejects cannot improve); with the default 1 it is a prediction.

    Where no leg through a site is shorter than the direct one (``S[LBOK]``),
    the exact pricing stops early: each new route's cost without stops
    (:func:`nostop_tail`, O(route)) bounds its cost with stops from below, and
    while a route's programme is scanned so does the cost of its first j
    lines with their stops plus the rest without stops
    (:func:`refill_scan_bounded`); a move is dropped as soon as these bounds
    cannot be accepted (:func:`accept_limit`). Such a move fails the exact test
    too, so the moves, values and evaluation counts are those of pricing both
    routes in full.
    """
    if S[CAPON][0] == CAP_TRIPS:  # trip mode: the scores plus the penalties of the new routes' excess loads
        P, cnt, rt, lcum = WS[PIECES], WS[N_PIECES], WS[ROUTES], S[LCUM]
        q0 = pieces_load(P, 0, cnt[0], lcum)
        if nr == 2:
            q1 = pieces_load(P, 1, cnt[1], lcum)
            if flip:
                q0, q1 = q1, q0
            pred2 = pred2 + excess_cost(S, rt[1], q1)
        pred1 = pred1 + excess_cost(S, rt[0], q0)
        if pred1 == INF or pred2 == INF or not accept(pred1, pred2, old, cur, oth, is_max, eps):
            return False
    elif S[CAPON][0] == CAP_STOPS:
        P, cnt, rt, lcum = WS[PIECES], WS[N_PIECES], WS[ROUTES], S[LCUM]
        # the scores without stops plus the predicted surcharges (the new routes' loads from the prefix
        # loads, O(pieces)): a move not accepted so is neither built nor priced
        q0 = pieces_load(P, 0, cnt[0], lcum)
        q1 = pieces_load(P, 1, cnt[1], lcum) if nr == 2 else 0.0
        if nr == 2 and flip:
            e1 = pred1 + surcharge(S, rt[0], q1)
            e2 = pred2 + surcharge(S, rt[1], q0)
        else:
            e1 = pred1 + surcharge(S, rt[0], q0)
            e2 = pred2 + (surcharge(S, rt[1], q1) if nr == 2 else 0.0)
        counter = S[COUNTER]
        counter[EVALUATIONS] += 1
        counter[FILTERED] += 1
        if not accept(e1, e2, old, cur, oth, is_max, eps):
            return False
        counter[PASSED] += 1
        ok, pred1, pred2 = price_move(S, WS, nr, flip, old, cur, oth, is_max, eps)
        if not ok:
            return False
        bound = 0
    WS[MOVE][MOVE_ROUTES] = nr
    WS[MOVE][MOVE_FLIP] = 1 if flip else 0
    WS[MOVE][MOVE_BOUND] = bound
    WS[PREDICTED][0] = pred1
    WS[PREDICTED][1] = pred2
    return True


@_inline
def on_profile(S, r):  # pragma: no cover - compiled
    """Machine r's profile's arrays ``(V, D, fcum, rcum)``: what its new routes are scored with. The move
    functions take them from their callers, which look them up once per route pair."""
    p = S[NODE][r, PROFILE]
    return S[VEC][p], S[DIST][p], S[FCUM][p], S[RCUM][p]


@_inline
def try_relocate(r1, s, e, r2, g, cur, oth, S, WS, eps, is_max, A, B):  # pragma: no cover - compiled
    """Move positions s..e of route r1 (either orientation) to another route r2 after its position g
    (``A``, ``B``: :func:`on_profile` of r1 and r2; each new route on its machine's d)."""
    seq, rlen, wcum, rc, counter = S[SEQ], S[RLEN], S[WCUM], S[RC], S[COUNTER]
    V1, D1 = A[0], A[1]
    V2, D2, fcum, rcum = B
    dirs = S[DIRS]
    n1 = rlen[r1]
    n2 = rlen[r2]
    k = e - s + 1
    i1 = removal_idle(r1, s, e, seq, rlen, V1, D1)
    wc = wcum[r1, e] - wcum[r1, s - 1]
    bi = INF
    brev = 0
    bound = 0
    for rev in range(2 if k > 1 else 1):
        h0, h1, h, bd, steps = mid_ext(V2[PRE, r2, g, 0], V2[PRE, r2, g, 1], seq[r2, g], r1, s, e, rev, seq, dirs,
                                       fcum, rcum, D2)
        x = join(h0, h1, h, V2[SUF, r2, g + 1, 0], V2[SUF, r2, g + 1, 1], seq[r2, g + 1], D2)
        counter[EVALUATIONS] += steps
        if x < bi:
            bi = x
            brev = rev
            bound = bd
    fl, p1, p2 = decide(i1, rc[r1, WORK] - wc, n1 - k, bi, rc[r2, WORK] + wc, n2 + k, r1, r2, S,
                        rc[r1, COST] + rc[r2, COST], cur, oth, is_max, eps)
    if fl < 0:
        return False
    P, cnt, rt = WS[PIECES], WS[N_PIECES], WS[ROUTES]
    rt[0] = r1
    rt[1] = r2
    setp(P, 0, 0, r1, 1, s - 1, 0)
    setp(P, 0, 1, r1, e + 1, n1, 0)
    cnt[0] = 2
    setp(P, 1, 0, r2, 1, g, 0)
    setp(P, 1, 1, r1, s, e, brev)
    setp(P, 1, 2, r2, g + 1, n2, 0)
    cnt[1] = 3
    return stage(S, WS, 2, fl == 1, p1, p2, bound, rc[r1, COST] + rc[r2, COST], cur, oth, is_max, eps)


@_inline
def try_swap(r1, s1, e1, r2, s2, e2, cur, oth, S, WS, eps, is_max, A, B):  # pragma: no cover - compiled
    """Exchange positions s1..e1 of r1 with positions s2..e2 of another route r2, each in its better orientation
    (``A``, ``B``: :func:`on_profile` of r1 and r2)."""
    seq, rlen, wcum, rc, counter = S[SEQ], S[RLEN], S[WCUM], S[RC], S[COUNTER]
    V1, D1 = A[0], A[1]
    V2, D2 = B[0], B[1]
    n1 = rlen[r1]
    n2 = rlen[r2]
    k1 = e1 - s1 + 1
    k2 = e2 - s2 + 1
    wc1 = wcum[r1, e1] - wcum[r1, s1 - 1]
    wc2 = wcum[r2, e2] - wcum[r2, s2 - 1]
    ia = INF
    ra = 0
    for rev in range(2 if k2 > 1 else 1):
        h0, h1, h = chain_ext(V1[PRE, r1, s1 - 1, 0], V1[PRE, r1, s1 - 1, 1], seq[r1, s1 - 1], seq, r2, s2, e2, rev,
                              D1)
        x = join(h0, h1, h, V1[SUF, r1, e1 + 1, 0], V1[SUF, r1, e1 + 1, 1], seq[r1, e1 + 1], D1)
        counter[EVALUATIONS] += 1
        if x < ia:
            ia = x
            ra = rev
    ib = INF
    rb = 0
    for rev in range(2 if k1 > 1 else 1):
        h0, h1, h = chain_ext(V2[PRE, r2, s2 - 1, 0], V2[PRE, r2, s2 - 1, 1], seq[r2, s2 - 1], seq, r1, s1, e1, rev,
                              D2)
        x = join(h0, h1, h, V2[SUF, r2, e2 + 1, 0], V2[SUF, r2, e2 + 1, 1], seq[r2, e2 + 1], D2)
        counter[EVALUATIONS] += 1
        if x < ib:
            ib = x
            rb = rev
    fl, p1, p2 = decide(ia, rc[r1, WORK] - wc1 + wc2, n1 - k1 + k2, ib, rc[r2, WORK] - wc2 + wc1, n2 - k2 + k1,
                        r1, r2, S, rc[r1, COST] + rc[r2, COST], cur, oth, is_max, eps)
    if fl < 0:
        return False
    P, cnt, rt = WS[PIECES], WS[N_PIECES], WS[ROUTES]
    rt[0] = r1
    rt[1] = r2
    setp(P, 0, 0, r1, 1, s1 - 1, 0)
    setp(P, 0, 1, r2, s2, e2, ra)
    setp(P, 0, 2, r1, e1 + 1, n1, 0)
    cnt[0] = 3
    setp(P, 1, 0, r2, 1, s2 - 1, 0)
    setp(P, 1, 1, r1, s1, e1, rb)
    setp(P, 1, 2, r2, e2 + 1, n2, 0)
    cnt[1] = 3
    return stage(S, WS, 2, fl == 1, p1, p2, 0, rc[r1, COST] + rc[r2, COST], cur, oth, is_max, eps)


@_inline
def try_move_intra(r, s, e, g, cur, oth, S, WS, eps, is_max, A):  # pragma: no cover - compiled
    """Move positions s..e of route r (either orientation) to after its position g (g outside s-1..e)."""
    seq, rlen, rc, alpha, beta, counter = S[SEQ], S[RLEN], S[RC], S[ALPHA], S[BETA], S[COUNTER]
    V, D, fcum, rcum = A  # route r's profile (:func:`on_profile`)
    dirs = S[DIRS]
    n = rlen[r]
    bi = INF
    brev = 0
    bound = 0
    for rev in range(2 if e > s else 1):
        if g > e:
            h0, h1, h, b1, c1 = mid_ext(V[PRE, r, s - 1, 0], V[PRE, r, s - 1, 1], seq[r, s - 1], r, e + 1, g, 0, seq,
                                        dirs, fcum, rcum, D)
            h0, h1, h, b2, c2 = mid_ext(h0, h1, h, r, s, e, rev, seq, dirs, fcum, rcum, D)
            x = join(h0, h1, h, V[SUF, r, g + 1, 0], V[SUF, r, g + 1, 1], seq[r, g + 1], D)
        else:
            h0, h1, h, b1, c1 = mid_ext(V[PRE, r, g, 0], V[PRE, r, g, 1], seq[r, g], r, s, e, rev, seq, dirs, fcum,
                                        rcum, D)
            h0, h1, h, b2, c2 = mid_ext(h0, h1, h, r, g + 1, s - 1, 0, seq, dirs, fcum, rcum, D)
            x = join(h0, h1, h, V[SUF, r, e + 1, 0], V[SUF, r, e + 1, 1], seq[r, e + 1], D)
        counter[EVALUATIONS] += c1 + c2
        if x < bi:
            bi = x
            brev = rev
            bound = max(b1, b2)
    c = S[OFF][r] + alpha[r] * bi + beta[r] * rc[r, WORK]
    if not accept(c, 0.0, rc[r, COST], cur, oth, is_max, eps):
        return False
    P, cnt = WS[PIECES], WS[N_PIECES]
    WS[ROUTES][0] = r
    if g > e:
        setp(P, 0, 0, r, 1, s - 1, 0)
        setp(P, 0, 1, r, e + 1, g, 0)
        setp(P, 0, 2, r, s, e, brev)
        setp(P, 0, 3, r, g + 1, n, 0)
    else:
        setp(P, 0, 0, r, 1, g, 0)
        setp(P, 0, 1, r, s, e, brev)
        setp(P, 0, 2, r, g + 1, s - 1, 0)
        setp(P, 0, 3, r, e + 1, n, 0)
    cnt[0] = 4
    return stage(S, WS, 1, False, c, 0.0, bound, rc[r, COST], cur, oth, is_max, eps)


@_inline
def try_swap_intra(r, s1, e1, s2, e2, cur, oth, S, WS, eps, is_max, A):  # pragma: no cover - compiled
    """Exchange positions s1..e1 and s2..e2 (e1 < s2) of route r, each in its better orientation."""
    seq, rlen, rc, alpha, beta, counter = S[SEQ], S[RLEN], S[RC], S[ALPHA], S[BETA], S[COUNTER]
    V, D, fcum, rcum = A  # route r's profile (:func:`on_profile`)
    dirs = S[DIRS]
    n = rlen[r]
    bi = INF
    ba = 0
    bb = 0
    bound = 0
    for rb in range(2 if e2 > s2 else 1):
        g0, g1, g = chain_ext(V[PRE, r, s1 - 1, 0], V[PRE, r, s1 - 1, 1], seq[r, s1 - 1], seq, r, s2, e2, rb, D)
        g0, g1, g, bd, c = mid_ext(g0, g1, g, r, e1 + 1, s2 - 1, 0, seq, dirs, fcum, rcum, D)
        counter[EVALUATIONS] += c
        for ra in range(2 if e1 > s1 else 1):
            h0, h1, h = chain_ext(g0, g1, g, seq, r, s1, e1, ra, D)
            x = join(h0, h1, h, V[SUF, r, e2 + 1, 0], V[SUF, r, e2 + 1, 1], seq[r, e2 + 1], D)
            counter[EVALUATIONS] += 1
            if x < bi:
                bi = x
                ba = ra
                bb = rb
                bound = bd
    c = S[OFF][r] + alpha[r] * bi + beta[r] * rc[r, WORK]
    if not accept(c, 0.0, rc[r, COST], cur, oth, is_max, eps):
        return False
    P, cnt = WS[PIECES], WS[N_PIECES]
    WS[ROUTES][0] = r
    setp(P, 0, 0, r, 1, s1 - 1, 0)
    setp(P, 0, 1, r, s2, e2, bb)
    setp(P, 0, 2, r, e1 + 1, s2 - 1, 0)
    setp(P, 0, 3, r, s1, e1, ba)
    setp(P, 0, 4, r, e2 + 1, n, 0)
    cnt[0] = 5
    return stage(S, WS, 1, False, c, 0.0, bound, rc[r, COST], cur, oth, is_max, eps)


@_inline
def try_reverse(r, a, b, cur, oth, S, WS, eps, is_max, A):  # pragma: no cover - compiled
    """2-opt inside route r: drive positions a..b in reverse order."""
    seq, rlen, rc, alpha, beta, counter = S[SEQ], S[RLEN], S[RC], S[ALPHA], S[BETA], S[COUNTER]
    V, D, fcum, rcum = A  # route r's profile (:func:`on_profile`)
    dirs = S[DIRS]
    h0, h1, h, bound, steps = mid_ext(V[PRE, r, a - 1, 0], V[PRE, r, a - 1, 1], seq[r, a - 1], r, a, b, 1, seq, dirs,
                                      fcum, rcum, D)
    x = join(h0, h1, h, V[SUF, r, b + 1, 0], V[SUF, r, b + 1, 1], seq[r, b + 1], D)
    counter[EVALUATIONS] += steps
    c = S[OFF][r] + alpha[r] * x + beta[r] * rc[r, WORK]
    if not accept(c, 0.0, rc[r, COST], cur, oth, is_max, eps):
        return False
    P, cnt = WS[PIECES], WS[N_PIECES]
    WS[ROUTES][0] = r
    setp(P, 0, 0, r, 1, a - 1, 0)
    setp(P, 0, 1, r, a, b, 1)
    setp(P, 0, 2, r, b + 1, rlen[r], 0)
    cnt[0] = 3
    return stage(S, WS, 1, False, c, 0.0, bound, rc[r, COST], cur, oth, is_max, eps)


@_inline
def segments_at(u, k, which, S):  # pragma: no cover - compiled
    """Positions (s, e) of candidate segment ``which`` at line u: 0..5 are the chains of k lines starting
    (even) or ending (odd) at u; 6, 7, 8 the field block of u, its part from u, its part up to u
    (only for blocks longer than 3 lines, and parts different from the block). (0, -1): none."""
    rlen, rof, pof = S[RLEN], S[ROF], S[POF]
    bst, ben = S[BST], S[BEN]
    r = rof[u]
    i = pof[u]
    n = rlen[r]
    if which == 0:
        s, e = i, i + k - 1
    elif which == 1:
        if k == 1:
            return 0, -1
        s, e = i - k + 1, i
    else:
        bs = bst[r, i]
        be = ben[r, i]
        if be - bs + 1 <= 3:
            return 0, -1
        if which == 2:
            s, e = bs, be
        elif which == 3:
            if i == bs or be - i + 1 <= 3:
                return 0, -1
            s, e = i, be
        else:
            if i == be or i - bs + 1 <= 3:
                return 0, -1
            s, e = bs, i
    if s < 1 or e > n:
        return 0, -1
    return s, e


@_hot
def moves_inter(u, v, cur, oth, S, WS, eps, is_max):  # pragma: no cover - compiled
    """Moves between line u and line v of another route (each new route on its machine's profile: the
    vectors of route r1's pieces on r2's profile and the other way round)."""
    seq, rlen, rof, pof, wcum, rc = S[SEQ], S[RLEN], S[ROF], S[POF], S[WCUM], S[RC]
    counter = S[COUNTER]
    r1 = rof[u]
    i = pof[u]
    r2 = rof[v]
    j = pof[v]
    n1 = rlen[r1]
    n2 = rlen[r2]
    A = on_profile(S, r1)
    B = on_profile(S, r2)
    # relocate chains of 1-3 lines starting or ending at u, and u's field block (or its part before or
    # after u), next to v (before or after it)
    for which in range(5):
        for k in range(1, 4 if which < 2 else 2):
            s, e = segments_at(u, k, which, S)
            if e < s:
                continue
            for g in range(j - 1, j + 1):
                if try_relocate(r1, s, e, r2, g, cur, oth, S, WS, eps, is_max, A, B):
                    return True
    # exchange chains of 1-2 lines starting at u and at v
    for k1 in range(1, 3):
        if i + k1 - 1 > n1:
            break
        for k2 in range(1, 3):
            if j + k2 - 1 > n2:
                break
            if try_swap(r1, i, i + k1 - 1, r2, j, j + k2 - 1, cur, oth, S, WS, eps, is_max, A, B):
                return True
    # 2-opt*: exchange route ends (see the kinds below)
    W1 = rc[r1, WORK]
    W2 = rc[r2, WORK]
    old = rc[r1, COST] + rc[r2, COST]
    node = S[NODE]
    ends = node[r1, END] == node[r2, END]  # kinds 0, 1 keep each route's start and swap its end
    # kinds 2, 3 drive parts backwards: the four ends must be one node
    one = ends and node[r1, START] == node[r2, START] and node[r1, START] == node[r1, END]
    V1, D1 = A[0], A[1]  # route a is r1's, route b r2's
    V2, D2 = B[0], B[1]
    for kind in range(4):
        if not (ends if kind < 2 else one):
            continue
        if kind == 0:  # A u v E / C B
            ia = join(V1[PRE, r1, i, 0], V1[PRE, r1, i, 1], seq[r1, i], V1[SUF, r2, j, 0], V1[SUF, r2, j, 1],
                      seq[r2, j], D1)
            wa = wcum[r1, i] + W2 - wcum[r2, j - 1]
            na = i + n2 - j + 1
            ib = join(V2[PRE, r2, j - 1, 0], V2[PRE, r2, j - 1, 1], seq[r2, j - 1],
                      V2[SUF, r1, i + 1, 0], V2[SUF, r1, i + 1, 1], seq[r1, i + 1], D2)
            wb = wcum[r2, j - 1] + W1 - wcum[r1, i]
            nb = j - 1 + n1 - i
        elif kind == 1:  # A E / C v u B
            ia = join(V1[PRE, r1, i - 1, 0], V1[PRE, r1, i - 1, 1], seq[r1, i - 1],
                      V1[SUF, r2, j + 1, 0], V1[SUF, r2, j + 1, 1], seq[r2, j + 1], D1)
            wa = wcum[r1, i - 1] + W2 - wcum[r2, j]
            na = i - 1 + n2 - j
            ib = join(V2[PRE, r2, j, 0], V2[PRE, r2, j, 1], seq[r2, j], V2[SUF, r1, i, 0], V2[SUF, r1, i, 1],
                      seq[r1, i], D2)
            wb = wcum[r2, j] + W1 - wcum[r1, i - 1]
            nb = j + n1 - i + 1
        elif kind == 2:  # A u v C^R / B^R E
            ia = join(V1[PRE, r1, i, 0], V1[PRE, r1, i, 1], seq[r1, i],
                      V1[RPRE, r2, j, 0], V1[RPRE, r2, j, 1], seq[r2, j], D1)
            wa = wcum[r1, i] + wcum[r2, j]
            na = i + j
            ib = join(V2[RSUF, r1, i + 1, 0], V2[RSUF, r1, i + 1, 1], seq[r1, i + 1],
                      V2[SUF, r2, j + 1, 0], V2[SUF, r2, j + 1, 1], seq[r2, j + 1], D2)
            wb = W1 - wcum[r1, i] + W2 - wcum[r2, j]
            nb = n1 - i + n2 - j
        else:  # E^R v u B / A C^R
            ia = join(V1[RSUF, r2, j, 0], V1[RSUF, r2, j, 1], seq[r2, j],
                      V1[SUF, r1, i, 0], V1[SUF, r1, i, 1], seq[r1, i], D1)
            wa = W2 - wcum[r2, j - 1] + W1 - wcum[r1, i - 1]
            na = n2 - j + 1 + n1 - i + 1
            ib = join(V2[PRE, r1, i - 1, 0], V2[PRE, r1, i - 1, 1], seq[r1, i - 1],
                      V2[RPRE, r2, j - 1, 0], V2[RPRE, r2, j - 1, 1], seq[r2, j - 1], D2)
            wb = wcum[r1, i - 1] + wcum[r2, j - 1]
            nb = i - 1 + j - 1
        counter[EVALUATIONS] += 2
        fl, p1, p2 = decide(ia, wa, na, ib, wb, nb, r1, r2, S, old, cur, oth, is_max, eps)
        if fl < 0:
            continue
        P, cnt, rt = WS[PIECES], WS[N_PIECES], WS[ROUTES]
        rt[0] = r1
        rt[1] = r2
        if kind == 0:
            setp(P, 0, 0, r1, 1, i, 0)
            setp(P, 0, 1, r2, j, n2, 0)
            setp(P, 1, 0, r2, 1, j - 1, 0)
            setp(P, 1, 1, r1, i + 1, n1, 0)
        elif kind == 1:
            setp(P, 0, 0, r1, 1, i - 1, 0)
            setp(P, 0, 1, r2, j + 1, n2, 0)
            setp(P, 1, 0, r2, 1, j, 0)
            setp(P, 1, 1, r1, i, n1, 0)
        elif kind == 2:
            setp(P, 0, 0, r1, 1, i, 0)
            setp(P, 0, 1, r2, 1, j, 1)
            setp(P, 1, 0, r1, i + 1, n1, 1)
            setp(P, 1, 1, r2, j + 1, n2, 0)
        else:
            setp(P, 0, 0, r2, j, n2, 1)
            setp(P, 0, 1, r1, i, n1, 0)
            setp(P, 1, 0, r1, 1, i - 1, 0)
            setp(P, 1, 1, r2, 1, j - 1, 1)
        cnt[0] = 2
        cnt[1] = 2
        if stage(S, WS, 2, fl == 1, p1, p2, 0, old, cur, oth, is_max, eps):
            return True
    return False


@_hot
def moves_intra(u, v, window, cur, oth, S, WS, eps, is_max):  # pragma: no cover - compiled
    """Moves between line u and line v of the same route."""
    rlen, rof, pof = S[RLEN], S[ROF], S[POF]
    r = rof[u]
    i = pof[u]
    j = pof[v]
    n = rlen[r]
    if abs(i - j) > window:
        return False
    A = on_profile(S, r)
    # relocate chains and field blocks at u to just after / before v
    for which in range(5):
        for k in range(1, 4 if which < 2 else 2):
            s, e = segments_at(u, k, which, S)
            if e < s or (j >= s and j <= e):
                continue
            for gi in range(2):
                g = j if gi == 0 else j - 1
                if g >= s - 1 and g <= e:
                    continue
                if try_move_intra(r, s, e, g, cur, oth, S, WS, eps, is_max, A):
                    return True
    # exchange chains of 1-2 lines at u and at v (each in its better orientation)
    for k1 in range(1, 3):
        for k2 in range(1, 3):
            if i < j:
                s1, e1, s2, e2 = i, i + k1 - 1, j, j + k2 - 1
            else:
                s1, e1, s2, e2 = j, j + k2 - 1, i, i + k1 - 1
            if e1 >= s2 or e2 > n:
                continue
            if try_swap_intra(r, s1, e1, s2, e2, cur, oth, S, WS, eps, is_max, A):
                return True
    # 2-opt: drive the stretch between u and v backwards (two ways to make them neighbours)
    lo = min(i, j)
    hi = max(i, j)
    if hi - lo >= 2:
        for shift in range(2):
            if try_reverse(r, lo + 1 - shift, hi - shift, cur, oth, S, WS, eps, is_max, A):
                return True
    return False


@_inline
def outside_max(rc, r1, r2):  # pragma: no cover - compiled
    """(largest cost, largest cost of a route other than r1 and r2)."""
    cur = 0.0
    oth = 0.0
    for r in range(rc.shape[0]):
        c = rc[r, COST]
        if c > cur:
            cur = c
        if r != r1 and r != r2 and c > oth:
            oth = c
    return cur, oth


@_hot
def moves_empty(u, S, WS, eps, is_max):  # pragma: no cover - compiled
    """Chains and field blocks at u to an idle machine, and the end of u's route after u to an idle machine."""
    seq, rlen, rof, pof, wcum, rc = S[SEQ], S[RLEN], S[ROF], S[POF], S[WCUM], S[RC]
    counter = S[COUNTER]
    M = rlen.size
    first = S[CAPON][0] == CAP_TRIPS  # trip mode: the idle routes are interchangeable, the first one is tried
    for r2 in range(M):
        if rlen[r2] != 0:
            continue
        r1 = rof[u]
        i = pof[u]
        n1 = rlen[r1]
        cur, oth = outside_max(rc, r1, r2)
        A = on_profile(S, r1)
        B = on_profile(S, r2)
        for which in range(5):
            for k in range(1, 4 if which < 2 else 2):
                s, e = segments_at(u, k, which, S)
                if e < s:
                    continue
                if try_relocate(r1, s, e, r2, 0, cur, oth, S, WS, eps, is_max, A, B):
                    return True
        node = S[NODE]
        if i < n1 and (node[r1, END] == node[r2, END] or node[r1, END] == node[r2, START]):
            # r1 keeps positions 1..i; r2 (from its start to its end) takes the rest, forwards when
            # the two end at one node, backwards (from r1's end) when r2 starts where r1 ends; each on its
            # machine's profile
            V1, D1 = A[0], A[1]
            V2, D2 = B[0], B[1]
            ia = join(V1[PRE, r1, i, 0], V1[PRE, r1, i, 1], seq[r1, i], 0.0, 0.0, node[r1, END], D1)
            b0 = INF
            b1 = INF
            if node[r1, END] == node[r2, END]:
                b0 = join(0.0, 0.0, node[r2, START], V2[SUF, r1, i + 1, 0], V2[SUF, r1, i + 1, 1], seq[r1, i + 1],
                          D2)
            if node[r1, END] == node[r2, START]:
                b1 = join(V2[RSUF, r1, i + 1, 0], V2[RSUF, r1, i + 1, 1], seq[r1, i + 1], 0.0, 0.0, node[r2, END],
                          D2)
            counter[EVALUATIONS] += 2
            ib = min(b0, b1)
            wa = wcum[r1, i]
            fl, p1, p2 = decide(ia, wa, i, ib, rc[r1, WORK] - wa, n1 - i, r1, r2, S,
                                rc[r1, COST] + rc[r2, COST], cur, oth, is_max, eps)
            if fl >= 0:
                P, cnt, rt = WS[PIECES], WS[N_PIECES], WS[ROUTES]
                rt[0] = r1
                rt[1] = r2
                setp(P, 0, 0, r1, 1, i, 0)
                cnt[0] = 1
                setp(P, 1, 0, r1, i + 1, n1, 1 if b1 < b0 else 0)
                cnt[1] = 1
                if stage(S, WS, 2, fl == 1, p1, p2, 0, rc[r1, COST] + rc[r2, COST], cur, oth, is_max, eps):
                    return True
        if first:
            break
    return False


@_hot
def moves_critical(S, WS, eps, budget):  # pragma: no cover - compiled
    """Makespan: every chain (1-3 lines) and field block of the longest route to every place of every
    other route, and every single-line exchange with another route. True once a move was found."""
    seq, rlen, rc, counter = S[SEQ], S[RLEN], S[RC], S[COUNTER]
    M = rlen.size
    c = 0
    for r in range(M):
        if rc[r, COST] > rc[c, COST]:
            c = r
    n = rlen[c]
    A = on_profile(S, c)
    for i in range(1, n + 1):
        u = seq[c, i]
        for r in range(M):
            if r == c:
                continue
            cur, oth = outside_max(rc, c, r)
            B = on_profile(S, r)
            for which in range(5):
                for k in range(1, 4 if which < 2 else 2):
                    if which == 1:
                        continue  # the chains ending at u are those starting earlier
                    s, e = segments_at(u, k, which, S)
                    if e < s:
                        continue
                    for g in range(rlen[r] + 1):
                        if try_relocate(c, s, e, r, g, cur, oth, S, WS, eps, True, A, B):
                            return True
            for p in range(1, rlen[r] + 1):
                if try_swap(c, i, i, r, p, p, cur, oth, S, WS, eps, True, A, B):
                    return True
        if counter[EVALUATIONS] > budget:
            return False
    return False


@_hot
def swap_machines(S, WS, eps, is_max):  # pragma: no cover - compiled
    """Two machines exchange their routes when that improves the plan; True when one pair does (machines of
    one start and end; a route's idle for the other machine is its head vector on that machine's profile)."""
    rlen, rc, counter, V5, node = S[RLEN], S[RC], S[COUNTER], S[VEC], S[NODE]
    P, cnt, rt = WS[PIECES], WS[N_PIECES], WS[ROUTES]
    M = rlen.size
    for r1 in range(M):
        for r2 in range(r1 + 1, M):
            if rlen[r1] == 0 and rlen[r2] == 0:
                continue
            if same_type(S, r1, r2) or not same_place(S, r1, r2):
                continue
            cur, oth = outside_max(rc, r1, r2)
            n1 = rlen[r1]
            n2 = rlen[r2]
            c1 = rcost(S, r1, V5[node[r1, PROFILE], PRE, r2, n2 + 1, 0], rc[r2, WORK], n2)
            c2 = rcost(S, r2, V5[node[r2, PROFILE], PRE, r1, n1 + 1, 0], rc[r1, WORK], n1)
            counter[EVALUATIONS] += 1
            if accept(c1, c2, rc[r1, COST] + rc[r2, COST], cur, oth, is_max, eps):
                rt[0] = r1
                rt[1] = r2
                setp(P, 0, 0, r1, 1, rlen[r1], 0)
                setp(P, 1, 0, r2, 1, rlen[r2], 0)
                cnt[0] = 1
                cnt[1] = 1
                if stage(S, WS, 2, True, c1, c2, 0, rc[r1, COST] + rc[r2, COST], cur, oth, is_max, eps):
                    return True
    return False


@_hot
def local_search(order, neigh, window, S, WS, eps, is_max, budget):  # pragma: no cover - compiled
    """First-improvement descent over the granular neighbourhoods until no move improves.

    ``order``: the lines in the order they are tried; ``neigh[u]``: the lines
    whose neighbourhood of u is explored (-1 padded); ``window``: largest
    position gap of a move inside one route. A pair (u, v) is skipped when
    neither route changed since u was last tried (HGS's bookkeeping). Stops
    early once the evaluation counter ``S[COUNTER][EVALUATIONS]`` exceeds ``budget`` and then
    resumes where it stopped on the next call (``WS[RESUME]``); returns True when a
    local optimum was reached.
    """
    rof, rc, counter = S[ROF], S[RC], S[COUNTER]
    prog, rmod, tested, step = WS[RESUME], WS[MODIFIED], WS[TESTED], WS[STEP]
    G = neigh.shape[1]
    L = order.size
    while True:
        improved = prog[RESUME_IMPROVED] == 1
        for idx in range(prog[RESUME_AT], L):
            u = order[idx]
            last = tested[u]
            tested[u] = step[0]
            for g in range(G):
                v = neigh[u, g]
                if v <= 0:
                    break
                r1 = rof[u]
                r2 = rof[v]
                if rmod[r1] <= last and rmod[r2] <= last:
                    continue
                cur, oth = outside_max(rc, r1, r2)
                if r1 != r2:
                    if moves_inter(u, v, cur, oth, S, WS, eps, is_max):
                        apply_move(S, WS)
                        improved = True
                elif moves_intra(u, v, window, cur, oth, S, WS, eps, is_max):
                    apply_move(S, WS)
                    improved = True
            if moves_empty(u, S, WS, eps, is_max):
                apply_move(S, WS)
                improved = True
            if counter[EVALUATIONS] > budget:
                prog[RESUME_AT] = idx + 1
                prog[RESUME_IMPROVED] = 1 if improved else 0
                return False
        prog[RESUME_AT] = L
        if not improved and is_max:
            while moves_critical(S, WS, eps, budget):
                apply_move(S, WS)
                improved = True
                if counter[EVALUATIONS] > budget:
                    prog[RESUME_IMPROVED] = 1
                    return False
        if swap_machines(S, WS, eps, is_max):
            apply_move(S, WS)
            improved = True
        prog[RESUME_AT] = 0
        prog[RESUME_IMPROVED] = 0
        if not improved:
            return True
        if counter[EVALUATIONS] > budget:
            return False


# --------------------------------------------------------------------------- set-up
#: The kernels the search calls from Python (the others are compiled into them).
ENTRY_POINTS = ("route_entrances", "piece_tables", "split_types", "split_order", "split_types_cap",
                "split_order_cap", "refill_cost", "update_route", "load_routes", "local_search")


def new_state(L: int, M: int, D: np.ndarray, length: np.ndarray, alpha: np.ndarray, beta: np.ndarray,
              line_field: np.ndarray | None = None, off: np.ndarray | None = None, em: np.ndarray | None = None,
              node: np.ndarray | None = None, capacity: np.ndarray | None = None,
              start_load: np.ndarray | None = None, gamma: np.ndarray | None = None,
              demand: np.ndarray | None = None, sites: np.ndarray | None = None, trips: bool = False):
    """Fresh (empty) state tuple S and workspace tuple WS for L lines and M machines (slots: ``SEQ`` ..
    ``DPW`` and ``PIECES`` .. ``MOVE``).

    ``D`` is the flat distance matrix (2N, 2N), or one per distance profile
    (P, 2N, 2N). Per machine k: cost ``off[k] + alpha[k] idle + beta[k] work``
    (default off 0), empty-route idle ``em[k]`` (default 0), ``node[k] =
    (start node, end node, type[, profile])`` (default the depot, machines of
    equal weights one type, profile 0): the paper's case by default. With ``capacity`` (Q_k, inf for
    unlimited) the state is capacitated: line ``demand``, ``start_load`` (default
    0), ``gamma[k]`` the cost of a stop (default 0) and the refill ``sites``
    (default the depot); every route is then priced with its optimal refill stops. With ``trips`` as well
    (trip mode, ``CAP_TRIPS``) every route is one trip instead: priced without stops plus ``S[PENALTY][0]``
    per unit of load above its capacity (default inf: a move that overloads a route is rejected).
    """
    off = np.zeros(M) if off is None else np.ascontiguousarray(off, dtype=np.float64)
    em = np.zeros(M) if em is None else np.ascontiguousarray(em, dtype=np.float64)
    if node is None:
        node = np.zeros((M, 3), np.int64)
        keys: dict = {}
        for k in range(M):
            node[k, TYPE] = keys.setdefault((float(alpha[k]), float(beta[k])), len(keys))
    node = np.ascontiguousarray(node, dtype=np.int64)
    if node.shape[1] == 3:  # no profile column: every machine drives profile 0
        node = np.ascontiguousarray(np.c_[node, np.zeros(M, np.int64)])
    D = np.ascontiguousarray(D, dtype=np.float64)
    if D.ndim == 2:
        D = D[None]
    P = D.shape[0]
    seq = np.zeros((M, L + 2), np.int64)
    rlen = np.zeros(M, np.int64)
    rof = np.zeros(L + 1, np.int64)
    pof = np.zeros(L + 1, np.int64)
    V = np.zeros((P, 4, M, L + 2, 2))
    wcum = np.zeros((M, L + 2))
    rc = np.zeros((M, 3))
    buf = np.zeros((2, L + 2), np.int64)
    counter = np.zeros(COUNTER_SLOTS, np.int64)
    S: list = [None] * STATE_SLOTS
    S[SEQ], S[RLEN], S[ROF], S[POF], S[VEC], S[WCUM], S[RC] = seq, rlen, rof, pof, V, wcum, rc
    S[DIST] = D
    S[LENGTH] = np.ascontiguousarray(length, dtype=np.float64)
    S[ALPHA] = np.ascontiguousarray(alpha, dtype=np.float64)
    S[BETA] = np.ascontiguousarray(beta, dtype=np.float64)
    S[BUF], S[COUNTER] = buf, counter
    S[DIRS], S[FCUM], S[RCUM] = np.zeros((M, L + 2), np.int64), np.zeros((P, M, L + 2)), np.zeros((P, M, L + 2))
    S[BST], S[BEN] = np.zeros((M, L + 2), np.int64), np.zeros((M, L + 2), np.int64)
    S[LINE_FIELD] = np.array(np.arange(-1, L) if line_field is None else line_field, dtype=np.int64)
    S[OFF], S[EM], S[NODE] = off, em, node
    S[CAPON] = np.array([0 if capacity is None else CAP_TRIPS if trips else CAP_STOPS], np.int64)
    S[QCAP] = np.full(M, INF) if capacity is None else np.ascontiguousarray(capacity, dtype=np.float64)
    S[USED] = np.zeros(M) if start_load is None else np.ascontiguousarray(start_load, dtype=np.float64)
    S[GAMMA] = np.zeros(M) if gamma is None else np.ascontiguousarray(gamma, dtype=np.float64)
    S[DEMAND] = np.zeros(L + 1) if demand is None else np.ascontiguousarray(demand, dtype=np.float64)
    S[SITES] = np.zeros(1, np.int64) if sites is None else np.ascontiguousarray(sites, dtype=np.int64)
    S[DPW] = np.zeros((L + 2, 6))
    S[SIGMA] = np.zeros(M)
    S[LCUM] = np.zeros((M, L + 2))
    S[RDP] = np.zeros((M, L + 2, 6))
    S[LBOK] = np.zeros(M, np.int64)
    S[PENALTY] = np.full(1, INF)
    S[TAIL] = np.zeros((2, L + 2, 2))
    if capacity is not None and not trips:
        S[LBOK][:] = site_bound_ok(D, S[SITES], node[:, PROFILE], S[ALPHA], S[GAMMA])
    WS: list = [None] * WORKSPACE_SLOTS
    WS[PIECES] = np.zeros((2, MAX_PIECES, 4), np.int64)
    WS[N_PIECES], WS[ROUTES], WS[RESUME] = np.zeros(2, np.int64), np.zeros(2, np.int64), np.zeros(2, np.int64)
    WS[MODIFIED], WS[TESTED], WS[STEP] = np.zeros(M, np.int64), np.full(L + 1, -1, np.int64), np.ones(1, np.int64)
    WS[PREDICTED], WS[MOVE] = np.zeros(2), np.zeros(3, np.int64)
    assert all(x is not None for x in S + WS)
    return tuple(S), tuple(WS)


def site_bound_ok(D: np.ndarray, sites: np.ndarray, profile: np.ndarray, alpha: np.ndarray,
                  gamma: np.ndarray) -> np.ndarray:
    r"""Per machine k, 1 when a route's cost without stops is a lower bound of its cost with stops (else 0).

    A stop replaces a leg d(u, v) by the leg through the best site
    :math:`\min_s d(u, s) + d(s, v)`, and the way out through a site first
    replaces d(start, x); with :math:`d(u, v) \le \min_s d(u, s) + d(s, v)` for
    all flat nodes u, v on k's profile (up to 1e-14 of the largest |d|),
    alpha_k >= 0 and a stop cost gamma_k >= 0, the least cost with stops is at
    least the least cost without them. Used by :func:`stage` to reject a move
    before its second route is priced.
    """
    P = D.shape[0]
    ok = np.zeros(P, np.int64)
    for p in range(P):
        Dp = D[p]
        tol = 1e-14 * max(float(Dp.max()), -float(Dp.min()), 1.0)
        via = np.full(Dp.shape, np.inf)
        for s in sites:
            np.minimum(via, Dp[:, 2 * s, None] + Dp[None, 2 * s, :], out=via)
        ok[p] = 1 if bool((via >= Dp - tol).all()) else 0
    return (ok[profile] * ((alpha >= 0) & (gamma >= 0))).astype(np.int64)


def split_args(S: tuple) -> tuple:
    """The state's arrays that :func:`split_types` and :func:`split_order` take after the tour: D, length,
    alpha, beta, off, em, node."""
    return S[DIST], S[LENGTH], S[ALPHA], S[BETA], S[OFF], S[EM], S[NODE]


def split_args_cap(S: tuple) -> tuple:
    """The state's arrays that :func:`split_types_cap` and :func:`split_order_cap` take after the tour:
    those of :func:`split_args`, then capacity, start load, stop cost, demand and sites."""
    return split_args(S) + (S[QCAP], S[USED], S[GAMMA], S[DEMAND], S[SITES])


def interpreted() -> ModuleType:
    """This module loaded once more with the compiler off (same code, run by the interpreter); the
    module itself when it is not compiled (``NUMBA_DISABLE_JIT=1``, no numba, or already the copy)."""
    if not AVAILABLE:
        return sys.modules[__name__]
    name = __name__ + "_interpreted"
    mod = sys.modules.get(name)
    if mod is None:
        spec = importlib.util.spec_from_file_location(name, __file__)
        mod = importlib.util.module_from_spec(spec)
        mod.__dict__["_EDVRP_INTERPRETED"] = True
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return mod
