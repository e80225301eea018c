"""Draw a farm instance and optionally a plan (matplotlib, Agg backend).

Fields are green, headlands lighter, working lines dashed, farm roads thick,
in-field passable links thin; entrance 0 is a white dot and entrance 1 a
black dot (as in the paper's figures); the depot is a star and every yard an orange square. Each machine's
route has its own colour: worked lines solid, idle legs dotted along their
real shortest passable paths. The legend names each machine with its idle
distance, time and fuel.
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
from instances.instance import Instance  # noqa: E402
from instances.outputs import atomic_write  # noqa: E402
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


def render(instance: Instance, solution: Solution | None, path: str | os.PathLike,
           title: str | None = None, dpi: int = 130) -> None:
    """Write a figure of the farm and the plan to ``path`` (format by its suffix, :func:`figure_format`).

    Written atomically (:func:`instances.outputs.atomic_write`).

    Raises
    ------
    EdvrpError
        When the instance has no farm geometry (a matrix instance) or the suffix is not an image format.
    """
    fmt = figure_format(path)
    farm = instance.farm
    if farm is None:
        raise EdvrpError(f"render needs a farm instance (edvrp-instance/1); {instance.name!r} is a distance matrix")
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

    handles = []
    if solution is not None:
        ev = evaluate(instance, solution)
        cmap = plt.get_cmap("tab10")
        for k, route in enumerate(solution.routes):
            mach = instance.machines[k]
            colour = cmap(k % 10)
            label = (f"{mach.name}: idle {ev.idle[k]:.0f} m, time {ev.time[k]:.0f} s, fuel {ev.fuel[k]:.2f} L"
                     if route else f"{mach.name}: stays in the garage")
            if not route:
                handles.append(ax.plot([], [], color=colour, lw=2.5, label=label)[0])
                continue
            prev, prev_exit = mach.start, 0
            for p, e in route:
                leg = farm.path_xy(prev, prev_exit, p, e)
                ax.plot(leg[:, 0], leg[:, 1], color=colour, lw=1.8, ls=(0, (1.5, 1.2)), zorder=4, alpha=0.9)
                a, b = farm.entrance_xy(p, e), farm.entrance_xy(p, 1 - e)
                ax.annotate("", xy=b, xytext=a, zorder=5,
                            arrowprops=dict(arrowstyle="-|>", color=colour, lw=2.4, shrinkA=0, shrinkB=0,
                                            mutation_scale=9))
                prev, prev_exit = p, 1 - e
            leg = farm.path_xy(prev, prev_exit, mach.end, 0)
            ax.plot(leg[:, 0], leg[:, 1], color=colour, lw=1.8, ls=(0, (1.5, 1.2)), zorder=4, alpha=0.9)
            handles.append(ax.plot([], [], color=colour, lw=2.5, label=label)[0])
        if title is None:
            v = ev.values
            title = (f"{instance.name}: {solution.method or 'plan'}"
                     + (f" ({solution.objective})" if solution.objective else "")
                     + f" - distance {v['distance']:.0f} m, time {v['time']:.0f} s, fuel {v['fuel']:.2f} L")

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
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.04), fontsize=8, ncol=2, frameon=False)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.margins(0.03)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"{instance.name}: {instance.n_lines} lines, {instance.n_machines} machines, "
                 f"w = {farm.swath_width:g} m", fontsize=9)
    fig.tight_layout()
    try:
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=fmt))
    finally:
        plt.close(fig)
