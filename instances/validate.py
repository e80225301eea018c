"""Feasibility of a plan: every line exactly once, entrances in {0, 1}, at most M routes.

On a capacitated instance also the loads: every refill stop is at a refill site,
between two of the route's lines (or before its first), in increasing order, and
every trip of machine k (from its start or a stop to the next stop or its end)
serves lines whose demands add up to at most Q_k; the first trip starts with
``start_load`` of it used.
"""

from __future__ import annotations

from instances.errors import InvalidSolution
from instances.instance import Instance
from instances.solution import Solution


def validate(instance: Instance, solution: Solution) -> None:
    """Raise :class:`InvalidSolution` naming the offending line or machine.

    Machines are numbered 1..M in messages, in route order.
    """
    L, M = instance.n_lines, instance.n_machines
    if len(solution.routes) > M:
        raise InvalidSolution(
            f"routes: {len(solution.routes)} routes given but the instance has {M} machine(s); "
            f"machine {M + 1} does not exist"
        )
    served: dict[int, int] = {}
    for k, route in enumerate(solution.routes, start=1):
        for i, (p, e) in enumerate(route, start=1):
            if not 1 <= p <= L:
                raise InvalidSolution(f"machine {k}, step {i}: line {p} does not exist (lines are 1..{L})")
            if e not in (0, 1):
                raise InvalidSolution(f"machine {k}, step {i}: entrance {e} of line {p} is not 0 or 1")
            if p in served:
                raise InvalidSolution(f"line {p} is served twice (machine {served[p]} and machine {k})")
            served[p] = k
    check_loads(instance, solution)
    missing = [p for p in range(1, L + 1) if p not in served]
    if missing:
        more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
        raise InvalidSolution(f"line {missing[0]} is never served{more}")


#: Relative slack of the load check: demands are sums of floats (rate x width x length).
LOAD_TOL = 1e-9


def check_loads(instance: Instance, solution: Solution) -> None:
    """Raise :class:`InvalidSolution` for a refill stop or a trip load that breaks the rules of the module docstring."""
    if not solution.refills and not instance.capacitated:
        return
    sites = set(instance.sites) if instance.refill_sites is not None or instance.capacitated else set()
    q = instance.demand
    for k, route in enumerate(solution.routes):
        stops = solution.stops(k)
        prev = -1
        for a, site in stops:
            if site not in sites:
                where = "no refill site" if not sites else f"refill sites are {sorted(sites)}"
                raise InvalidSolution(f"machine {k + 1}, refill after line {a}: node {site} is not a refill site "
                                      f"({where})")
            if not prev < a < max(len(route), 1):
                raise InvalidSolution(f"machine {k + 1}, refill after {a} lines: stops must be in increasing order "
                                      f"and before the route's last line ({len(route)} lines)")
            prev = a
        if not instance.capacitated:
            continue
        cap = float(instance.capacity[k])
        cuts = [0, *(a for a, _ in stops), len(route)]
        used = float(instance.start_load[k])
        for t, (lo, hi) in enumerate(zip(cuts[:-1], cuts[1:])):
            load = used + float(sum(q[p] for p, _ in route[lo:hi]))
            if load > cap * (1 + LOAD_TOL):
                first = route[lo][0] if hi > lo else None
                raise InvalidSolution(f"machine {k + 1}, trip {t + 1} (lines {route[lo][0] if first else '-'}.."
                                      f"{route[hi - 1][0] if hi > lo else '-'}): load {load:g} is more than its "
                                      f"capacity {cap:g}; it needs a refill stop")
            used = 0.0


def is_valid(instance: Instance, solution: Solution) -> bool:
    """True when :func:`validate` passes."""
    try:
        validate(instance, solution)
    except InvalidSolution:
        return False
    return True
