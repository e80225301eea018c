"""Draw a farm instance and optionally a plan (matplotlib, Agg backend).

Fields are green, headlands lighter, working lines dashed, farm roads thick,
in-field passable links thin; entrance 0 is a white dot and entrance 1 a
black dot (as in the paper's figures); the depot is a star and every yard an
orange square. Each machine's route has its own colour: worked lines solid,
idle legs dotted along their real shortest passable paths. The legend names
each machine with its idle distance, time and fuel. A plan's refill stops
(capacitated instances) are drawn as the detour legs to and from the site,
dash-dotted in the machine's colour, and a diamond at the site labelled with
the machine and the stop's number (``A1.2``: machine A1's second stop); the
legend counts them. :func:`render_replan`
draws a re-plan: the done part faded, the committed lines hatched, the new
plan solid, stopped machines as crosses.
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import PathPatch  # noqa: E402
from matplotlib.path import Path as MplPath  # noqa: E402

from instances.errors import EdvrpError  # noqa: E402
from instances.evaluate import evaluate  # noqa: E402
from instances.formats.outputs import atomic_write  # noqa: E402
from instances.instance import Instance  # noqa: E402
from instances.solution import Solution  # noqa: E402


def _polygon_patch(poly, **kw) -> PathPatch:
    """A patch for a shapely polygon with holes."""
    verts, codes = [], []
    for ring in [poly.exterior, *poly.interiors]:
        xy = np.asarray(ring.coords)
        verts.extend(xy.tolist())
        codes.extend([MplPath.MOVETO] + [MplPath.LINETO] * (len(xy) - 2) + [MplPath.CLOSEPOLY])
    return PathPatch(MplPath(verts, codes), **kw)


def figure_format(path: str | os.PathLike) -> str:
    """The image format named by ``path``'s suffix (png, pdf, svg, ...); an unknown or missing one is an error.

    The figure is written to exactly ``path``: a name without a known suffix is
    refused rather than given one.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    kinds = FigureCanvasAgg(Figure()).get_supported_filetypes()
    fmt = Path(path).suffix.lower().lstrip(".")
    if fmt not in kinds:
        raise EdvrpError(f"-o/--output: {path}: the file name must end in an image format "
                         f"({', '.join('.' + k for k in sorted(kinds))})")
    return fmt


def _base(farm) -> tuple:
    """A figure with the fields, headlands, passable graph and working lines."""
    fig, ax = plt.subplots(figsize=(9, 9))
    for k, (field, area) in enumerate(zip(farm.fields, farm.working_areas)):
        ax.add_patch(_polygon_patch(field, facecolor="#cfe8c0", edgecolor="none", zorder=0))
        if not area.is_empty:
            ax.add_patch(_polygon_patch(area, facecolor="#9fd08a", edgecolor="#6aa155", lw=0.6, zorder=1))
        c = field.representative_point()
        ax.annotate(f"field {k}", (c.x, c.y), color="#3d6b2b", fontsize=8, ha="center", alpha=0.7, zorder=1)
    style = {"road": dict(color="#555555", lw=2.2, zorder=2),
             "connector": dict(color="#8c8c8c", lw=0.7, zorder=2),
             "headland": dict(color="#8c8c8c", lw=0.7, zorder=2),
             "depot": dict(color="#555555", lw=1.5, zorder=2)}
    for p, q, kind in farm.edges_xy():
        ax.plot([p[0], q[0]], [p[1], q[1]], solid_capstyle="round", **style.get(kind, style["road"]))
    for ln in farm.lines:
        (x0, y0), (x1, y1) = ln.entrances
        ax.plot([x0, x1], [y0, y1], color="#2f5d1f", lw=0.8, ls=(0, (4, 3)), zorder=3)
    return fig, ax


#: The gid of a refill stop's marker and of its detour legs (tests count them).
REFILL_GID, DETOUR_GID = "refill", "refill-leg"


def _refill_mark(ax, farm, site: int, label: str, colour, number: int, zorder: int = 8) -> None:
    """A diamond at refill site ``site`` and the stop's label (offset by its number, so stops at one site
    stay readable)."""
    x, y = farm.entrance_xy(site, 0)
    ax.scatter([x], [y], marker="D", s=70, color=colour, edgecolor="black", lw=0.8, zorder=zorder, gid=REFILL_GID)
    ax.annotate(label, (x, y), xytext=(8, -10 - 9 * ((number - 1) % 6)), textcoords="offset points", fontsize=7,
                color=colour, zorder=zorder, gid=REFILL_GID)


def _route(ax, farm, start: tuple[int, int], steps, end: tuple[int, int] | None, colour, *, work_lw: float = 2.4,
           idle_lw: float = 1.8, alpha: float = 0.9, arrows: bool = True, zorder: int = 4, stops=(),
           name: str = "", first_stop: int = 1, turn: tuple[float, bool] = (0.0, False)) -> int:
    """Draw steps from point ``start`` (node, entrance) to point ``end`` (None: stop after the last line).

    ``turn`` is the machine's (turning_radius, reverse): with a radius its transitions are drawn as it
    drives them (the headland turns' curves, :meth:`instances.geometry.farm.Farm.transition_xy`).

    ``stops`` are (after, site) refill stops of ``steps`` (sites as nodes of ``farm``): the leg before
    line ``after`` goes through the site, marked ``{name}.{n}`` from n = ``first_stop``. Returns the
    number of stops drawn."""
    via = dict(stops)
    prev = start
    n = first_stop - 1
    for i, (p, e) in enumerate(steps):
        site = via.get(i)
        if site is not None:  # the detour: to the site, the stop, on to the line
            n += 1
            for a, b in ((prev, (site, 0)), ((site, 0), (p, e))):
                leg = farm.transition_xy(a[0], a[1], b[0], b[1], *turn)
                ax.plot(leg[:, 0], leg[:, 1], color=colour, lw=idle_lw, ls=(0, (5, 1.5, 1, 1.5)), zorder=zorder,
                        alpha=alpha, gid=DETOUR_GID)
            _refill_mark(ax, farm, site, f"{name}.{n}", colour, n)
        else:
            leg = farm.transition_xy(prev[0], prev[1], p, e, *turn)
            ax.plot(leg[:, 0], leg[:, 1], color=colour, lw=idle_lw, ls=(0, (1.5, 1.2)), zorder=zorder, alpha=alpha)
        a, b = farm.entrance_xy(p, e), farm.entrance_xy(p, 1 - e)
        if arrows:
            ax.annotate("", xy=b, xytext=a, zorder=zorder + 1,
                        arrowprops=dict(arrowstyle="-|>", color=colour, lw=work_lw, shrinkA=0, shrinkB=0,
                                        mutation_scale=9, alpha=alpha))
        else:
            ax.plot([a[0], b[0]], [a[1], b[1]], color=colour, lw=work_lw, zorder=zorder, alpha=alpha,
                    solid_capstyle="butt")
        prev = (p, 1 - e)
    if end is not None:
        leg = farm.transition_xy(prev[0], prev[1], end[0], end[1], *turn)
        ax.plot(leg[:, 0], leg[:, 1], color=colour, lw=idle_lw, ls=(0, (1.5, 1.2)), zorder=zorder, alpha=alpha)
    return n - first_stop + 1


def _refill_handle(ax, handles: list, count: int) -> None:
    """The legend entry of the refill stops (when there are any)."""
    if count:
        handles.append(ax.scatter([], [], marker="D", s=40, color="grey", edgecolor="black",
                                  label=f"refill stop (machine.n): {count}"))


def _markers(ax, farm, handles: list) -> None:
    """Entrances, the depot and the yards, with their legend entries."""
    e0 = np.array([ln.entrances[0] for ln in farm.lines])
    e1 = np.array([ln.entrances[1] for ln in farm.lines])
    ax.scatter(e0[:, 0], e0[:, 1], s=16, facecolor="white", edgecolor="black", lw=0.7, zorder=6)
    ax.scatter(e1[:, 0], e1[:, 1], s=16, facecolor="black", edgecolor="black", lw=0.7, zorder=6)
    ax.scatter([farm.depot[0]], [farm.depot[1]], marker="*", s=320, color="#d62728", edgecolor="black",
               lw=0.8, zorder=7)
    handles.append(ax.scatter([], [], marker="*", s=120, color="#d62728", edgecolor="black", label="depot"))
    if farm.n_yards:
        yx = np.array(farm.yard_points)
        ax.scatter(yx[:, 0], yx[:, 1], marker="s", s=110, color="#ff9f1c", edgecolor="black", lw=0.8, zorder=7)
        for name, (x, y) in zip(farm.yard_names, farm.yard_points):
            ax.annotate(name, (x, y), xytext=(6, 6), textcoords="offset points", fontsize=8, zorder=7)
        handles.append(ax.scatter([], [], marker="s", s=60, color="#ff9f1c", edgecolor="black", label="yard"))
    handles.append(ax.scatter([], [], s=16, facecolor="white", edgecolor="black", label="entrance 0"))
    handles.append(ax.scatter([], [], s=16, facecolor="black", edgecolor="black", label="entrance 1"))


def _finish(fig, ax, handles: list, title: str, path, fmt: str, dpi: int) -> None:
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.04), fontsize=8, ncol=2, frameon=False)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.margins(0.03)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    try:
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=fmt))
    finally:
        plt.close(fig)


def _farm_of(instance: Instance):
    if instance.farm is None:
        raise EdvrpError(f"render needs a farm instance (edvrp-instance/1); {instance.name!r} is a distance matrix")
    return instance.farm


def render(instance: Instance, solution: Solution | None, path: str | os.PathLike,
           title: str | None = None, dpi: int = 130) -> None:
    """Write a figure of the farm and the plan to ``path`` (format by its suffix, :func:`figure_format`).

    Written atomically (:func:`instances.formats.outputs.atomic_write`). Each machine's route runs from its
    start (the depot or its yard) to its end.

    Raises
    ------
    EdvrpError
        When the instance has no farm geometry (a matrix instance) or the suffix is not an image format.
    """
    fmt = figure_format(path)
    farm = _farm_of(instance)
    fig, ax = _base(farm)
    handles: list = []
    if solution is not None:
        ev = evaluate(instance, solution)
        cmap = plt.get_cmap("tab10")
        for k, route in enumerate(solution.routes):
            mach = instance.machines[k]
            colour = cmap(k % 10)
            n = len(solution.stops(k))
            label = (f"{mach.name}: idle {ev.idle[k]:.0f} m, time {ev.time[k]:.0f} s, fuel {ev.fuel[k]:.2f} L"
                     + (f", {n} refill{'s' if n > 1 else ''}" if n else "")
                     if route else f"{mach.name}: stays in the garage")
            if route:
                _route(ax, farm, (mach.start, 0), route, (mach.end, 0), colour, stops=solution.stops(k),
                       name=mach.name, turn=_turn(mach))
            handles.append(ax.plot([], [], color=colour, lw=2.5, label=label)[0])
        _refill_handle(ax, handles, solution.n_stops)
        if title is None:
            v = ev.values
            title = (f"{instance.name}: {solution.method or 'plan'}"
                     + (f" ({solution.objective})" if solution.objective else "")
                     + f" - distance {v['distance']:.0f} m, time {v['time']:.0f} s, fuel {v['fuel']:.2f} L")
    _markers(ax, farm, handles)
    _finish(fig, ax, handles, title or f"{instance.name}: {instance.n_lines} lines, {instance.n_machines} machines, "
            f"w = {farm.swath_width:g} m", path, fmt, dpi)


def _turn(machine) -> tuple[float, bool]:
    """A machine's (turning_radius, reverse)."""
    return float(getattr(machine, "turning_radius", 0.0)), bool(getattr(machine, "reverse", False))


def _stop_xy(farm, stop, turn: tuple[float, bool] = (0.0, False)) -> tuple[float, float]:
    """Where a machine (turning as ``turn`` says) stopped (:class:`instances.plans.residual.Stop`) on the farm."""
    if stop.kind == "work":
        a = np.array(farm.entrance_xy(*stop.src))
        b = np.array(farm.entrance_xy(*stop.dst))
        xy = a + stop.fraction * (b - a)
        return float(xy[0]), float(xy[1])
    leg = farm.transition_xy(stop.src[0], stop.src[1], stop.dst[0], stop.dst[1], *turn)
    seg = np.hypot(*np.diff(leg, axis=0).T) if len(leg) > 1 else np.zeros(0)
    if not seg.size or seg.sum() <= 0:
        return float(leg[0, 0]), float(leg[0, 1])
    target = stop.fraction * seg.sum()
    i = int(np.searchsorted(np.cumsum(seg), target))
    i = min(i, seg.size - 1)
    before = float(np.cumsum(seg)[i] - seg[i])
    t = (target - before) / seg[i] if seg[i] > 0 else 0.0
    xy = leg[i] + t * (leg[i + 1] - leg[i])
    return float(xy[0]), float(xy[1])


def render_replan(instance: Instance, snapshot, residual, new: Solution, path: str | os.PathLike,
                  title: str | None = None, dpi: int = 130) -> None:
    """Draw a re-plan (:mod:`instances.plans.residual`): per machine, in its colour, the **done** part faded, the
    **committed** line hatched (thick, dashed), the **new plan** solid with arrows from where the machine is
    free to its end; a machine that stopped is a black cross where it stopped, its dropped line circled.

    ``snapshot`` is the :class:`~instances.plans.residual.Snapshot` at T, ``residual`` its
    :class:`~instances.plans.residual.Residual` and ``new`` a plan of ``residual.instance``.
    """
    from instances.plans.residual import merge

    fmt = figure_format(path)
    farm = _farm_of(instance)
    combined = merge(instance, snapshot, residual, new)
    fig, ax = _base(farm)
    cmap = plt.get_cmap("tab10")
    handles: list = []
    where = {k: j for j, k in enumerate(residual.machines)}
    n_refills = 0
    for s in snapshot.machines:
        k = s.machine
        mach = instance.machines[k]
        colour = cmap(k % 10)
        start = (mach.start, 0)
        before = dict(s.refills)  # the stops done and committed by T
        drawn = 0
        if s.done:
            drawn = _route(ax, farm, start, s.done, None, colour, work_lw=4.5, idle_lw=1.2, alpha=0.4, arrows=False,
                           zorder=3, stops=[(a, v) for a, v in s.refills if a < len(s.done)], name=mach.name,
                           turn=_turn(mach))
        at = (s.done[-1][0], 1 - s.done[-1][1]) if s.done else start
        if s.committed:
            p, e = s.committed[0]
            site = before.get(len(s.done))
            hops = [(at, (p, e))] if site is None else [(at, (site, 0)), ((site, 0), (p, e))]
            for u, v in hops:
                leg = farm.transition_xy(u[0], u[1], v[0], v[1], *_turn(mach))
                ax.plot(leg[:, 0], leg[:, 1], color=colour, lw=1.6, ls=(0, (4, 2)), zorder=4, alpha=0.8,
                        gid=None if site is None else DETOUR_GID)
            if site is not None:
                drawn += 1
                _refill_mark(ax, farm, site, f"{mach.name}.{drawn}", colour, drawn)
            a, b = farm.entrance_xy(p, e), farm.entrance_xy(p, 1 - e)
            ax.plot([a[0], b[0]], [a[1], b[1]], color=colour, lw=5.0, ls=(0, (2, 1.2)), zorder=4, alpha=0.8,
                    solid_capstyle="butt")
        if s.available:
            j = where[k]
            route = new.routes[j] if j < len(new.routes) else ()
            rm = residual.instance.machines[j]
            drawn += _route(ax, farm, residual.point(rm.start), residual.original_route(route),
                            residual.point(rm.end), colour, name=mach.name, first_stop=drawn + 1,
                            stops=[(a, residual.point(v)[0]) for a, v in new.stops(j)], turn=_turn(mach))
            label = f"{mach.name}: done {len(s.done)}, committed {len(s.committed)}, new {len(route)}, " \
                    f"ends {combined.time[k]:.0f} s"
        else:
            if s.stop is not None:
                x, y = _stop_xy(farm, s.stop, _turn(mach))
                ax.scatter([x], [y], marker="X", s=160, color="black", zorder=8)
            if s.dropped is not None:
                a, b = np.array(farm.entrance_xy(s.dropped, 0)), np.array(farm.entrance_xy(s.dropped, 1))
                ax.plot(*np.array([a, b]).T, color="black", lw=6.0, alpha=0.25, zorder=3, solid_capstyle="round")
            label = f"{mach.name}: unavailable at {snapshot.at:.0f} s after {len(s.done)} lines" + (
                f" (line {s.dropped} back to the pool)" if s.dropped is not None else "")
        handles.append(ax.plot([], [], color=colour, lw=2.5, label=label)[0])
        n_refills += drawn
    _refill_handle(ax, handles, n_refills)
    handles.append(ax.plot([], [], color="grey", lw=4.5, alpha=0.4, label="done (by T)")[0])
    handles.append(ax.plot([], [], color="grey", lw=5.0, ls=(0, (2, 1.2)), alpha=0.8, label="committed")[0])
    handles.append(ax.plot([], [], color="grey", lw=2.4, label="new plan")[0])
    if snapshot.unavailable:
        handles.append(ax.scatter([], [], marker="X", s=60, color="black", label="stopped at T"))
    _markers(ax, farm, handles)
    v = combined.values
    _finish(fig, ax, handles, title or (
        f"{instance.name}: re-plan at {snapshot.at:.0f} s ({new.method or 'plan'}"
        + (f", {new.objective}" if new.objective else "") + f") - combined distance {v['distance']:.0f} m, "
        f"time {v['time']:.0f} s, fuel {v['fuel']:.2f} L"), path, fmt, dpi)
