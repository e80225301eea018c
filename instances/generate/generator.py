"""Paper-like random farms (after the farms of the authors' JPDS-NN code).

* Outline: a convex quadrilateral with one corner on each side of a W x W
  square, each corner 20-80 % along its side (away from the square's corners).
* Fields: a grid of random cuts of the outline joining opposite outline
  edges: 1 field = no cut, 2 = one cut, 4 = 2 x 2, 6 = 3 x 2, 3 = 2 x 2 with
  two neighbouring cells merged. Grid points are shared, so neighbouring
  fields share corners.
* Headland 2 w, w drawn from {12, 24} m; W drawn per (fields, w) (:data:`SIDE`,
  calibrated so that every (fields, w) cell has a median of about 40 nodes, the
  paper's "approximately 40", and at least 85 % of its farms within 30-50 nodes;
  :data:`PUBLIC_SIDE` are the ranges of the authors' public code, kept for the
  committed benchmark suites, which pass ``sides=PUBLIC_SIDE``).
* A farm where a field has 3 or fewer lines, or the farm fewer than 20, is
  redrawn.
* Depot: a random field corner.
* Tiny mode (``lines=N``): one small rectangular field with exactly N lines.
* Large farms (``size="large"``): the same construction on a bigger square,
  for scaling studies beyond the paper: 1 to :data:`MAX_LARGE_FIELDS` (80)
  fields on an nx x ny grid of cuts (:func:`large_grid`: the squarest grid of
  aspect nx / ny <= 3 with the fewest cells beyond N; the grids of
  :data:`LARGE_GRID` are exact), the nx ny - N surplus cells merged with a
  neighbour in their row (a field of two cells, as in the paper's 3-field
  farm), the square's side drawn per grid cell (:data:`LARGE_CELL`) so that a
  field has about 25 lines (about 50 lines on 2 fields, 100 on 4, 200 on 8,
  500 on 20, 2000 on 80). The farm roads are the fields' boundaries: the cuts
  are the grid's roads. ``size="paper"`` (the default) is unchanged, and so are
  the large farms of :data:`LARGE_GRID`'s field counts (no merge draws).

* Capacity (optional): ``capacity`` Q (every machine's tank or hopper),
  ``rate`` (the application rate per hectare of every field, in the user's
  unit: L/ha, kg/ha or t/ha; line i then needs q_i = rate x w x l_i / 10,000,
  in L, kg or t) and ``refill_s`` (s per refill stop), or a fleet ``preset``
  (:data:`PRESETS`; explicit values override the preset's). Machines refill at
  the depot. The presets are sized for paper-size farms: the tank must
  take the longest line of any of them (up to 3.6 ha: 1.5 km x 24 m), so
  ``sprayer`` is an 800 L tank at 200 L/ha (4 ha a tank), 600 s a refill, and
  ``spreader`` a 1.2 t hopper at 0.3 t/ha (4 ha a load), 900 s a refill. On the
  default farm (4 fields, seed 0: 32.6 ha for 4 machines) each machine then
  refills once or twice; ``--capacity 500`` (2.5 ha a tank) gives two to four
  refills there. (A field sprayer's 3,000 L tank at 200 L/ha covers 15 ha: on
  these farms it would rarely refill.) The capacity options draw no random
  number, so a farm with them has the same geometry and fleet as without.

All randomness comes from one ``numpy.random.default_rng(seed)`` passed down,
so the same seed and options give the same farm bit for bit.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from instances.errors import EdvrpError
from instances.formats.numbers import MAX_LINES, MAX_MACHINES
from instances.geometry.farm import Farm
from instances.geometry.pipeline import as_polygon, build_farm, fewest_lines_angle, line_count, working_area
from instances.instance import Instance
from instances.machines import Machine, random_machines
from instances.machines import fleet as named_fleet

log = logging.getLogger(__name__)

SWATH_WIDTHS = (12.0, 24.0)
FIELD_COUNTS = (1, 2, 3, 4, 6)

#: Side W of the square (m), uniform in [lo, hi], per (fields, w), as in the authors' public code.
#: Four cells miss the paper's size with them (100 seeds: 2 fields w 24 84 % of farms within 30-50
#: nodes, 3 fields w 12 83 %, 4 fields w 12 a median of 44, 6 fields w 12 a median of 51 and 44 %):
#: :data:`SIDE` recalibrates those four. The benchmark suites committed before the calibration
#: (reports/bench_*.csv, gaps, warm start, the oracle's farms) were generated with these.
PUBLIC_SIDE: dict[tuple[int, float], tuple[float, float]] = {
    (1, 12.0): (700, 800), (1, 24.0): (1300, 1500),
    (2, 12.0): (600, 700), (2, 24.0): (1100, 1400),
    (3, 12.0): (500, 700), (3, 24.0): (1000, 1300),
    (4, 12.0): (500, 550), (4, 24.0): (900, 1100),
    (6, 12.0): (550, 550), (6, 24.0): (900, 950),
}

#: The calibrated side ranges (the default): :data:`PUBLIC_SIDE` with the four cells that missed the
#: paper's size moved to where a sweep of fixed W over seeds 0..99 put the median at about 40 nodes
#: and 88-97 % of the farms within 30-50 (``reports/node_counts.md`` measures the result).
SIDE: dict[tuple[int, float], tuple[float, float]] = {
    **PUBLIC_SIDE,
    (2, 24.0): (1300, 1400),
    (3, 12.0): (530, 600),
    (4, 12.0): (460, 520),
    (6, 12.0): (430, 480),
}
#: Large farms: grid (columns, rows) of the field cuts for the field counts of the first large farms
#: (2-20); :func:`large_grid` gives these and a grid for every other count up to :data:`MAX_LARGE_FIELDS`.
LARGE_GRID: dict[int, tuple[int, int]] = {
    2: (2, 1), 3: (3, 1), 4: (2, 2), 6: (3, 2), 8: (4, 2), 9: (3, 3), 10: (5, 2), 12: (4, 3),
    15: (5, 3), 16: (4, 4), 20: (5, 4),
}
#: Most fields of a large farm (about 2000 lines, :data:`~instances.formats.numbers.MAX_LINES`).
MAX_LARGE_FIELDS = 80
#: Largest aspect nx / ny of a large farm's grid.
LARGE_ASPECT = 3
#: Large farms: side of the square per grid cell along its longer side (m), uniform in [lo, hi], per w.
LARGE_CELL: dict[float, tuple[float, float]] = {12.0: (420.0, 500.0), 24.0: (840.0, 1000.0)}
#: Large farms: mean lines per field with :data:`LARGE_CELL` (the cells scale with w, so either width; measured
#: over 5-80 fields and seeds 0-7: 23-30, the outline's random corners make a farm's total vary by +-35 %).
LARGE_LINES_PER_FIELD = 25.0
#: Large farms: the expected line count is kept at most this share of :data:`MAX_LINES` (see :func:`large_cell`).
LARGE_FILL = 0.95
SIZES = ("paper", "large")



@dataclass(frozen=True)
class LoadPreset:
    """A fleet preset: every machine's ``capacity`` and ``refill_s``, every field's ``rate`` per hectare
    (``unit`` names the unit of the capacity: the rate is ``unit``/ha)."""

    name: str
    capacity: float
    rate: float
    refill_s: float
    unit: str
    help: str


#: Fleet presets (see the module docstring): a few refills per machine on a paper-size farm.
PRESETS: dict[str, LoadPreset] = {
    "sprayer": LoadPreset("sprayer", 800.0, 200.0, 600.0, "L",
                          "800 L tanks at 200 L/ha (4 ha a tank), 600 s a refill"),
    "spreader": LoadPreset("spreader", 1.2, 0.3, 900.0, "t",
                           "1.2 t hoppers at 0.3 t/ha (4 ha a load), 900 s a refill"),
}


@dataclass(frozen=True)
class Loads:
    """What the machines carry: ``capacity`` Q, ``rate`` per hectare, ``refill_s`` (None = not set)."""

    capacity: float | None = None
    rate: float | None = None
    refill_s: float | None = None
    preset: str | None = None

    @property
    def any(self) -> bool:
        return self.capacity is not None or self.rate is not None or self.refill_s is not None


def load_options(preset: str | None = None, capacity: float | None = None, rate: float | None = None,
                 refill_s: float | None = None) -> Loads:
    """The capacity options of a preset with explicit values overriding its own (one place for the CLI)."""
    if preset is None:
        return Loads(capacity, rate, refill_s)
    if preset not in PRESETS:
        raise EdvrpError(f"--preset: {preset!r} is not one of {', '.join(PRESETS)}")
    p = PRESETS[preset]
    return Loads(p.capacity if capacity is None else capacity, p.rate if rate is None else rate,
                 p.refill_s if refill_s is None else refill_s, preset)


def with_loads(instance: Instance, loads: Loads, where: str = "generate") -> Instance:
    """A farm instance with every field at ``loads.rate`` and every machine's ``capacity`` and ``refill_s``
    (what ``loads`` leaves None stays as it is); refills at the depot.

    Raises
    ------
    EdvrpError
        On a negative rate or a non-positive capacity, or when a line needs more than the capacity.
    """
    from instances.formats.farmio import check_fits
    from instances.formats.numbers import DEMAND_MAX, number

    farm = instance.farm
    if farm is None:
        raise EdvrpError(f"{where}: instance {instance.name!r} has no farm geometry")
    if loads.rate is not None:
        rate = number(loads.rate, f"{where}: --rate", lo=0.0, hi=DEMAND_MAX, unit="per ha")
        farm = dataclasses.replace(farm, rates=(rate,) * farm.n_fields)
    change: dict[str, Any] = {}
    if loads.capacity is not None:
        change["capacity"] = loads.capacity
    if loads.refill_s is not None:
        change["refill_s"] = loads.refill_s
    try:
        fl = tuple(m.replace(**change) for m in instance.machines)
    except EdvrpError as exc:
        raise EdvrpError(f"{where}: --capacity/--refill-s: {exc}") from None
    if loads.rate is not None and loads.capacity is not None:
        try:
            check_fits(farm, fl, where)
        except EdvrpError as exc:  # the generator's one rate: name the option, not fields[k].rate
            raise EdvrpError(re.sub(r"fields\[\d+\]\.rate", "--rate", str(exc), count=1)) from None
    return farm.to_instance(fl, instance.name, dict(instance.meta))


MIN_FIELD_LINES = 4  # redraw when a field has 3 or fewer
MIN_FARM_LINES = 20
MAX_ATTEMPTS = 200


def random_outline(rng: np.random.Generator, side: float) -> np.ndarray:
    """Corners (4, 2) of a convex quadrilateral, one on each side of the square.

    Returned counter-clockwise as bottom, right, top, left corner.
    """
    s = rng.uniform(0.2, 0.8, 4) * side
    return np.array([[s[0], 0.0], [side, s[1]], [s[2], side], [0.0, s[3]]])


def _cuts(rng: np.random.Generator, n: int) -> np.ndarray:
    """n - 1 sorted cut fractions in (0, 1), cell k around [k/n, (k+1)/n]."""
    if n == 1:
        return np.array([0.0, 1.0])
    inner = (np.arange(1, n) + rng.uniform(-0.2, 0.2, n - 1)) / n
    return np.concatenate([[0.0], inner, [1.0]])


def _lerp(a: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    return a + t * (b - a)


def _intersect(p: np.ndarray, q: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Intersection of line pq with line rs (they cross inside the convex outline)."""
    d1, d2 = q - p, s - r
    den = d1[0] * d2[1] - d1[1] * d2[0]
    t = ((r[0] - p[0]) * d2[1] - (r[1] - p[1]) * d2[0]) / den
    return p + t * d1


def grid_points(rng: np.random.Generator, outline: np.ndarray, nx: int, ny: int) -> np.ndarray:
    """(nx+1, ny+1, 2) grid of the outline cut by nx-1 and ny-1 straight cuts.

    Outline corners c0..c3 (counter-clockwise) are the grid's corners
    (0,0), (nx,0), (nx,ny), (0,ny). Each "vertical" cut joins a random point
    of edge c0c1 to a random point of edge c3c2, each "horizontal" cut a point
    of c0c3 to a point of c1c2; interior grid points are the cuts' crossings.
    """
    c0, c1, c2, c3 = outline
    tb, tt = _cuts(rng, nx), _cuts(rng, nx)  # along bottom (c0->c1) and top (c3->c2)
    sl, sr = _cuts(rng, ny), _cuts(rng, ny)  # along left (c0->c3) and right (c1->c2)
    g = np.empty((nx + 1, ny + 1, 2))
    for i in range(nx + 1):
        bot, top = _lerp(c0, c1, tb[i]), _lerp(c3, c2, tt[i])
        for j in range(ny + 1):
            left, right = _lerp(c0, c3, sl[j]), _lerp(c1, c2, sr[j])
            if j == 0:
                g[i, j] = bot
            elif j == ny:
                g[i, j] = top
            elif i == 0:
                g[i, j] = left
            elif i == nx:
                g[i, j] = right
            else:
                g[i, j] = _intersect(bot, top, left, right)
    return g


def _cell(g: np.ndarray, i: int, j: int) -> list[tuple[float, float]]:
    return [tuple(g[i, j]), tuple(g[i + 1, j]), tuple(g[i + 1, j + 1]), tuple(g[i, j + 1])]


def large_grid(n_fields: int) -> tuple[int, int]:
    """The grid (nx, ny) of the cuts of a large farm of ``n_fields`` fields, nx >= ny.

    The grid with nx ny >= N cells, nx / ny <= :data:`LARGE_ASPECT`, the fewest
    surplus cells s = nx ny - N and then the smallest aspect; s < nx ny / 2, so
    merging s disjoint pairs of neighbouring cells gives exactly N fields. It
    is :data:`LARGE_GRID` on that table's counts (s = 0 there).

    Raises
    ------
    EdvrpError
        When ``n_fields`` is not 1 to :data:`MAX_LARGE_FIELDS`.
    """
    if isinstance(n_fields, bool) or not isinstance(n_fields, (int, np.integer)) \
            or not 1 <= n_fields <= MAX_LARGE_FIELDS:
        raise EdvrpError(f"fields: {n_fields!r} must be 1 to {MAX_LARGE_FIELDS} for large farms")
    n = int(n_fields)
    best: tuple[int, float, int, int] | None = None
    for ny in range(1, math.isqrt(n) + 1):
        for nx in range(ny, LARGE_ASPECT * ny + 1):
            if nx * ny >= n:
                key = (nx * ny - n, nx / ny, nx, ny)
                best = key if best is None or key < best else best
                break  # a wider grid only adds cells
    assert best is not None  # ny = 1, nx = n is in range for n <= 3; else ny = isqrt(n) fits
    return best[2], best[3]


def large_cell(n_fields: int, w: float) -> tuple[float, float]:
    """The range of a large farm's side per grid cell (m): :data:`LARGE_CELL`, shrunk on the largest farms.

    The range is scaled by s = min(1, F L_max / (N l)), with F = :data:`LARGE_FILL`, L_max =
    :data:`MAX_LINES` and l = :data:`LARGE_LINES_PER_FIELD`, so that the expected line count N l s
    stays at most about F L_max: s = 1 (the farms as before) up to 76 fields, 0.95 at 80 fields
    (about 1900 lines; a draw of more than L_max lines is redrawn before its geometry is built).
    """
    scale = min(1.0, LARGE_FILL * MAX_LINES / (n_fields * LARGE_LINES_PER_FIELD))
    lo, hi = LARGE_CELL[w]
    return lo * scale, hi * scale


def line_total(polys: list[list[tuple[float, float]]], w: float) -> int:
    """The working lines that :func:`~instances.geometry.pipeline.build_farm` draws on these fields
    (headland 2 w, the fewest-lines direction), counted without drawing them."""
    total = 0
    for k, p in enumerate(polys):
        area = working_area(as_polygon(p, f"fields[{k}]"), 2 * w)
        if not area.is_empty:
            total += line_count(area, w, fewest_lines_angle(area, w))
    return total


def _merged_cells(rng: np.random.Generator, g: np.ndarray, surplus: int,
                  along_x: bool) -> list[list[tuple[float, float]]]:
    """The cells of grid ``g`` row by row, ``surplus`` disjoint pairs of neighbours merged into one field.

    A pair is two cells next to each other along the grid's longer side (index i
    when ``along_x``, else j), drawn uniformly among the pairs still free; its
    outline keeps the shared cut's two ends (collinear points, as the paper's
    3-field farm does). No random number is drawn when ``surplus`` is 0.
    """
    nx, ny = g.shape[0] - 1, g.shape[1] - 1
    step = (1, 0) if along_x else (0, 1)
    partner: dict[tuple[int, int], tuple[int, int]] = {}
    for _ in range(surplus):
        free = [(i, j) for j in range(ny) for i in range(nx)
                if i + step[0] < nx and j + step[1] < ny and (i, j) not in partner
                and (i + step[0], j + step[1]) not in partner]
        a = free[int(rng.integers(len(free)))]
        b = (a[0] + step[0], a[1] + step[1])
        partner[a], partner[b] = b, a
    out: list[list[tuple[float, float]]] = []
    for j in range(ny):
        for i in range(nx):
            if (i, j) not in partner:
                out.append(_cell(g, i, j))
            elif partner[i, j] > (i, j):  # the pair's first cell stands for both
                if along_x:
                    ring = [g[i, j], g[i + 1, j], g[i + 2, j], g[i + 2, j + 1], g[i + 1, j + 1], g[i, j + 1]]
                else:
                    ring = [g[i, j], g[i + 1, j], g[i + 1, j + 1], g[i + 1, j + 2], g[i, j + 2], g[i, j + 1]]
                out.append([tuple(p) for p in ring])
    return out


def field_polygons(rng: np.random.Generator, outline: np.ndarray, n_fields: int,
                   large: bool = False) -> list[list[tuple[float, float]]]:
    """Field outlines (counter-clockwise point lists) for 1, 2, 3, 4 or 6 fields (large: :data:`LARGE_GRID`)."""
    if large:
        shape = large_grid(n_fields)
        along_x = bool(rng.integers(2))
        nx, ny = shape if along_x else shape[::-1]
        g = grid_points(rng, outline, nx, ny)
        return _merged_cells(rng, g, shape[0] * shape[1] - n_fields, along_x)
    if n_fields not in FIELD_COUNTS:
        raise EdvrpError(f"fields: {n_fields} is not one of {', '.join(map(str, FIELD_COUNTS))}")
    along_x = bool(rng.integers(2))  # which way the single cut / the 3-wide row runs
    shape = {1: (1, 1), 2: (2, 1), 3: (2, 2), 4: (2, 2), 6: (3, 2)}[n_fields]
    nx, ny = shape if along_x else shape[::-1]
    g = grid_points(rng, outline, nx, ny)
    cells = {(i, j): _cell(g, i, j) for i in range(nx) for j in range(ny)}
    if n_fields != 3:
        return [cells[i, j] for j in range(ny) for i in range(nx)]
    # 2 x 2 with two neighbouring cells merged: merge along one side of the square.
    side = int(rng.integers(4))  # 0 bottom, 1 right, 2 top, 3 left row/column
    if side == 0:
        merged = [tuple(g[0, 0]), tuple(g[1, 0]), tuple(g[2, 0]), tuple(g[2, 1]), tuple(g[1, 1]), tuple(g[0, 1])]
        rest = [cells[0, 1], cells[1, 1]]
    elif side == 2:
        merged = [tuple(g[0, 1]), tuple(g[1, 1]), tuple(g[2, 1]), tuple(g[2, 2]), tuple(g[1, 2]), tuple(g[0, 2])]
        rest = [cells[0, 0], cells[1, 0]]
    elif side == 1:
        merged = [tuple(g[1, 0]), tuple(g[2, 0]), tuple(g[2, 1]), tuple(g[2, 2]), tuple(g[1, 2]), tuple(g[1, 1])]
        rest = [cells[0, 0], cells[0, 1]]
    else:
        merged = [tuple(g[0, 0]), tuple(g[1, 0]), tuple(g[1, 1]), tuple(g[1, 2]), tuple(g[0, 2]), tuple(g[0, 1])]
        rest = [cells[1, 0], cells[1, 1]]
    return [merged] + rest


def _corners(fields: list[list[tuple[float, float]]]) -> list[tuple[float, float]]:
    seen: dict[tuple[float, float], None] = {}
    for f in fields:
        for p in f:
            seen.setdefault(p, None)
    return list(seen)


def generate_farm(rng: np.random.Generator, fields: int = 4, swath_width: float | None = None,
                  lines: int | None = None,
                  sides: dict[tuple[int, float], tuple[float, float]] | None = None,
                  size: str = "paper") -> tuple[Farm, dict[str, Any]]:
    """A random farm and the drawn parameters (``swath_width``, ``side``, ``attempts``);
    ``sides`` the side ranges per (fields, w) (default :data:`SIDE`; paper size only),
    ``size`` ``paper`` or ``large``."""
    if size not in SIZES:
        raise EdvrpError(f"size: {size!r} is not one of {', '.join(SIZES)}")
    large = size == "large"
    if swath_width is None:
        w = float(SWATH_WIDTHS[int(rng.integers(len(SWATH_WIDTHS)))])
    else:
        w = float(swath_width)
        if w not in SWATH_WIDTHS and lines is None:
            raise EdvrpError(f"swath_width: {swath_width} is not one of 12, 24")
        if not w > 0:
            raise EdvrpError(f"swath_width: {swath_width} must be positive")
    if lines is not None:
        return _tiny_farm(rng, int(lines), w)
    if large:
        cells = max(large_grid(fields))
        lo, hi = (cells * x for x in large_cell(fields, w))
    else:
        if fields not in FIELD_COUNTS:
            raise EdvrpError(f"fields: {fields} is not one of {', '.join(map(str, FIELD_COUNTS))}")
        lo, hi = (SIDE if sides is None else sides)[fields, w]
    for attempt in range(1, MAX_ATTEMPTS + 1):
        side = float(rng.uniform(lo, hi))
        outline = random_outline(rng, side)
        polys = field_polygons(rng, outline, fields, large)
        if large and (n := line_total(polys, w)) > MAX_LINES:
            log.debug("attempt %d: %d lines, more than %d; redrawing", attempt, n, MAX_LINES)
            continue
        corners = _corners(polys)
        depot = corners[int(rng.integers(len(corners)))]
        farm = build_farm(polys, w, 2 * w, depot)
        counts = np.bincount([ln.field for ln in farm.lines], minlength=farm.n_fields)
        if counts.min() >= MIN_FIELD_LINES and farm.n_lines >= MIN_FARM_LINES:
            return farm, {"swath_width": w, "side": side, "attempts": attempt}
        log.debug("attempt %d: lines per field %s; redrawing", attempt, counts.tolist())
    raise EdvrpError(f"generate: no valid farm in {MAX_ATTEMPTS} draws for {fields} fields, w = {w}")


def _tiny_farm(rng: np.random.Generator, n: int, w: float) -> tuple[Farm, dict[str, Any]]:
    """One rectangular field whose working area is n w wide (exactly n lines)."""
    if not 1 <= n <= MAX_LINES:
        raise EdvrpError(f"lines: {n} must be 1 to {MAX_LINES}")
    h = 2 * w
    length = n * w + float(rng.uniform(4, 8)) * w  # longer than wide: lines run along it
    width = n * w + 2 * h
    total = length + 2 * h
    poly = [(0.0, 0.0), (total, 0.0), (total, width), (0.0, width)]
    depot = poly[int(rng.integers(4))]
    farm = build_farm([poly], w, h, depot)
    if farm.n_lines != n:  # the construction guarantees it; keep the promise checked
        raise EdvrpError(f"lines: tiny farm came out with {farm.n_lines} lines instead of {n}")
    return farm, {"swath_width": w, "side": total, "attempts": 1}


def generate_instance(fields: int = 4, machines: int | None = None, seed: int = 0,
                      swath_width: float | None = None, fleet: str | None = None,
                      lines: int | None = None,
                      sides: dict[tuple[int, float], tuple[float, float]] | None = None,
                      size: str = "paper", capacity: float | None = None, rate: float | None = None,
                      refill_s: float | None = None, preset: str | None = None) -> Instance:
    """A paper-like random farm instance.

    Parameters
    ----------
    fields : 1, 2, 3, 4 or 6 (ignored in tiny mode).
    machines : number of random machines; default the fleet's size, or 4. With
        ``fleet`` it must equal the fleet's size.
    seed : seed of the one random generator.
    swath_width : w in m (12 or 24); default drawn.
    fleet : a named fleet (``paper4``) instead of random machines.
    lines : tiny mode: one small field with exactly this many lines.
    sides : side ranges of the square per (fields, w); default the calibrated :data:`SIDE`
        (:data:`PUBLIC_SIDE` regenerates the farms of the committed benchmark suites).
    size : ``paper`` (default) or ``large`` (see the module docstring; the
        name gets an ``L`` after the field count, e.g. ``farm-fL20-m10-s0``).
    capacity, rate, refill_s, preset : what the machines carry (see the module
        docstring): Q per machine, the rate per hectare of every field, seconds
        per refill stop, or a :data:`PRESETS` name whose values the others override.

    The options are recorded in ``Instance.meta["generator"]`` (``size`` only
    for large farms and the capacity options only when given, so other farms
    keep their metadata).
    """
    loads = load_options(preset, capacity, rate, refill_s)
    if loads.capacity is not None and loads.rate is None:
        raise EdvrpError("--capacity: needs --rate (the fields' application rate per hectare) or a --preset; "
                         "without it the lines have no demand")
    if machines is not None and (isinstance(machines, bool) or not 1 <= int(machines) <= MAX_MACHINES):
        raise EdvrpError(f"machines: {machines} must be 1 to {MAX_MACHINES}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise EdvrpError(f"seed: {seed!r} must be an integer >= 0")
    fleet_machines: tuple[Machine, ...] | None = None
    if fleet is not None:
        fleet_machines = named_fleet(fleet)
        if machines is not None and int(machines) != len(fleet_machines):
            raise EdvrpError(f"machines: fleet {fleet!r} has {len(fleet_machines)} machines, not {machines}")
    rng = np.random.default_rng(seed)
    farm, drawn = generate_farm(rng, fields, swath_width, lines, sides, size)
    if fleet_machines is not None:
        fl = fleet_machines
    else:
        fl = random_machines(rng, 4 if machines is None else int(machines))
    options = {"fields": None if lines is not None else int(fields),
               "machines": None if machines is None else int(machines), "seed": int(seed),
               "swath_width": None if swath_width is None else float(swath_width),
               "fleet": fleet, "lines": None if lines is None else int(lines)}
    if sides is not None and lines is None:
        options["sides"] = "public" if sides == PUBLIC_SIDE else {f"{f},{w:g}": list(r) for (f, w), r in sides.items()}
    if size == "large" and lines is None:
        options["size"] = size
    if loads.any:
        options.update({k: v for k, v in dataclasses.asdict(loads).items() if v is not None})
    if lines is not None:
        name = f"tiny-l{lines}-s{seed}"
    elif size == "large":
        name = f"farm-fL{fields}-m{len(fl)}-s{seed}"
    else:
        name = f"farm-f{fields}-m{len(fl)}-s{seed}"
    meta = {"generator": options, "drawn": drawn}
    inst = farm.to_instance(fl, name, meta)
    return with_loads(inst, loads) if loads.any else inst
