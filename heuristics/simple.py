r"""A simple constructive plan: the documented baseline every method should beat.

1. **Order.** Lines are taken field by field (``line_field``), and across each
   field in order (``line_rank``), i.e. the way a farmer would sweep them.
2. **Split.** The sequence is cut into M contiguous blocks, one per machine,
   so that machine k's share of the total work length is about
   :math:`v^w_k / \sum_j v^w_j` (faster machines get more, the work times are
   roughly equal). A block may be empty when there are fewer lines than machines.
3. **Entrances (boustrophedon).** Each machine enters its first line at the
   end nearer where it starts (the depot, or its yard) and every next line at
   the end nearer to where it left the previous one (on its own distance
   profile's d, when machines turn differently); on parallel lines this is
   the back-and-forth pattern.

It looks at no objective and is deterministic.
"""

from __future__ import annotations

import numpy as np

from instances.evaluate import score
from instances.instance import Instance
from instances.solution import Solution


def sweep_order(instance: Instance) -> np.ndarray:
    """Line ids 1..L ordered by (field, rank across the field, id)."""
    ids = np.arange(1, instance.n_lines + 1)
    return ids[np.lexsort((ids, instance.line_rank[1:], instance.line_field[1:]))]


def split_by_work_speed(instance: Instance, order: np.ndarray) -> np.ndarray:
    """M-1 sorted cut positions giving machine k about a v_w[k]/sum(v_w) share of the work."""
    M = instance.n_machines
    lengths = instance.line_length[order]
    mid = np.cumsum(lengths) - lengths / 2  # a line goes to the block its midpoint falls in
    share = np.cumsum(instance.work_speed)[:-1] / instance.work_speed.sum()
    return np.searchsorted(mid, share * lengths.sum()).astype(np.int64) if M > 1 else np.zeros(0, np.int64)


def boustrophedon_entrances(instance: Instance, block: np.ndarray, start: int = 0,
                            machine: int | None = None) -> np.ndarray:
    """Entrance of each line in ``block``: the end nearer the current position (first: flat node ``start``),
    on ``machine``'s d (its profile's; None: :attr:`Instance.flat_distance`)."""
    D = instance.flat_distance if machine is None else instance.machine_flat(machine)
    here = int(start)  # the depot, or the machine's yard
    ents = np.zeros(block.size, dtype=np.int64)
    for i, p in enumerate(block):
        e = int(D[here, 2 * p + 1] < D[here, 2 * p])
        ents[i] = e
        here = 2 * p + 1 - e
    return ents


def simple_plan(instance: Instance) -> Solution:
    """The baseline plan (see module docstring), scored by the one evaluator."""
    order = sweep_order(instance)
    cuts = split_by_work_speed(instance, order)
    bounds = [0, *cuts.tolist(), order.size]
    ents = np.concatenate([boustrophedon_entrances(instance, order[a:b], instance.start_flat[k], k)
                           for k, (a, b) in enumerate(zip(bounds[:-1], bounds[1:]))])
    sol = Solution.from_chromosome(order, ents, cuts, method="simple", instance=instance.name)
    return score(instance, sol)


__all__ = ["simple_plan", "sweep_order", "split_by_work_speed", "boustrophedon_entrances"]
