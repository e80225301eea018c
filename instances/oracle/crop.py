"""Sub-instances of a farm: only some of its lines need working (small farms for the oracle).

:func:`crop_lines` keeps a chosen set of working lines of an instance and the
rows/columns of d* between them. The other lines stay part of the farm's
passable graph (their headlands and roads are still driven on), so every kept
distance is still the shortest passable path of the same geometry pipeline:
a cropped instance is the EDVRP of the same farm when only those lines are due.

:func:`small_farm` draws one such instance from a paper-like farm of
:func:`instances.generate.generator.generate_instance`: per field, a block of
neighbouring lines (consecutive ``line_rank``), so each field of the small
farm looks like a narrow strip of the original field.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from instances.errors import EdvrpError
from instances.instance import Instance


def crop_lines(instance: Instance, keep: Sequence[int], name: str | None = None) -> Instance:
    """The instance restricted to lines ``keep`` (1-based line ids, in the new order).

    Parameters
    ----------
    instance : Instance
    keep : sequence of int
        Distinct line ids in 1..L; new line ``i`` (1-based) is ``keep[i-1]``.
    name : str, optional
        Name of the new instance (default ``<name>-crop<len(keep)>``).

    Returns
    -------
    Instance
        Line lengths, d*, field ids and ranks of the kept lines (fields
        renumbered 0.. in order of first appearance, ranks 0.. within each
        field in the original rank order); no farm geometry (it is a matrix
        instance); ``meta["crop"]`` records the kept original ids. The kept lines'
        demands, the machines' capacities and the refill sites (yards renumbered
        like the machines' starts and ends) are kept.
    """
    keep = [int(k) for k in keep]
    L = instance.n_lines
    if not keep:
        raise EdvrpError("keep: at least one line is needed")
    if len(set(keep)) != len(keep):
        raise EdvrpError("keep: line ids must be distinct")
    bad = [k for k in keep if not 1 <= k <= L]
    if bad:
        raise EdvrpError(f"keep: line {bad[0]} is not in 1..{L}")
    idx = np.array([0] + keep)
    # yards stay (renumbered after the kept lines), and so do the machines' starts and ends
    yards = list(range(L + 1, instance.n_nodes))
    nodes = np.array([0] + keep + yards)
    dist = instance.distance[np.ix_(nodes, nodes)]
    shift = len(keep) - L  # yard L+y becomes len(keep)+y
    machines = tuple(m.replace(start=m.start and m.start + shift, end=m.end and m.end + shift)
                     for m in instance.machines)
    field = instance.line_field[idx].copy()
    renum = {f: i for i, f in enumerate(dict.fromkeys(field[1:].tolist()))}
    field[1:] = [renum[f] for f in field[1:].tolist()]
    rank = np.full(idx.size, -1, dtype=int)
    old_rank = instance.line_rank[idx]
    for f in renum.values():
        pos = np.flatnonzero(field == f)
        pos = pos[pos > 0]
        rank[pos[np.argsort(old_rank[pos], kind="stable")]] = np.arange(pos.size)
    meta = {"crop": {"of": instance.name, "lines": keep}}
    demand = None if instance.line_demand is None else instance.demand[idx].copy()
    sites = None if instance.refill_sites is None else tuple(v and v + shift for v in instance.refill_sites)
    return Instance(name or f"{instance.name}-crop{len(keep)}", instance.line_length[idx].copy(), dist,
                    machines, field, rank, None, meta, None, demand, sites)


def split_lines(rng: np.random.Generator, total: int, sizes: Sequence[int]) -> list[int]:
    """Random numbers of lines per field, each >= 1 and <= the field's size, summing to ``total``."""
    sizes = [int(s) for s in sizes]
    if not len(sizes) <= total <= sum(sizes):
        raise EdvrpError(f"lines: {total} cannot be split over fields of {sizes} lines (1 each at least)")
    counts = [1] * len(sizes)
    for _ in range(total - len(sizes)):
        room = [i for i, s in enumerate(sizes) if counts[i] < s]
        counts[room[int(rng.integers(len(room)))]] += 1
    return counts


def small_farm(fields: int, lines: int, machines: int, seed: int,
               swath_width: float | None = None) -> Instance:
    """A small farm: a paper-like farm with ``lines`` of its lines kept, spread over its fields.

    The farm is ``generate_instance(fields=fields, machines=machines, seed=seed,
    swath_width=swath_width)``; a second generator seeded with ``seed`` picks how
    many lines each field keeps (at least one each) and, per field, where its
    block of consecutive lines starts.

    Returns
    -------
    Instance
        Named ``small-f{fields}-l{lines}-m{machines}-s{seed}``; ``meta["source"]``
        states the recipe, so the file says how to rebuild it.
    """
    from instances.generate.generator import PUBLIC_SIDE, generate_instance

    # the oracle's farms were built before the generator's calibration: they stay its public ranges
    full = generate_instance(fields=fields, machines=machines, seed=seed, swath_width=swath_width,
                             sides=PUBLIC_SIDE)
    rng = np.random.default_rng([int(seed), 1])
    fids = sorted(set(full.line_field[1:].tolist()))
    by_field = []
    for f in fids:
        ids = np.flatnonzero(full.line_field == f)
        ids = ids[ids > 0]
        by_field.append(ids[np.argsort(full.line_rank[ids], kind="stable")].tolist())
    counts = split_lines(rng, int(lines), [len(b) for b in by_field])
    keep: list[int] = []
    for block, n in zip(by_field, counts):
        start = int(rng.integers(len(block) - n + 1))
        keep.extend(block[start:start + n])
    name = f"small-f{fields}-l{lines}-m{machines}-s{seed}"
    inst = crop_lines(full, keep, name)
    sw = "" if swath_width is None else f", swath_width={swath_width:g}"
    source = (f"instances.oracle.crop.small_farm(fields={fields}, lines={lines}, machines={machines}, seed={seed}"
              f"{sw}): lines {keep} of generate_instance(fields={fields}, machines={machines}, seed={seed}{sw})")
    inst.meta["source"] = source
    return inst
