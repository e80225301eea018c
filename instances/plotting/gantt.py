"""A Gantt chart of a plan (matplotlib, Agg backend): one row per machine, the makespan marked.

Each machine's row shows its events on the evaluator's clock (:mod:`instances.plans.timeline`): idle legs
light in the machine's colour, work in its full colour, refill stops black; the time before its ready time
is empty. A red line marks the makespan t_P (the latest finish), each row ends with its finish time t_k,
and in a re-plan a dashed line marks T and a cross where a stopped machine stopped. The colours are those
of :func:`instances.plotting.render.render` (machine k: ``tab10`` colour k).
"""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402

from instances.formats.outputs import atomic_write  # noqa: E402
from instances.instance import Instance  # noqa: E402
from instances.plans.timeline import IDLE, REFILL, WORK, Timeline, timeline  # noqa: E402
from instances.plotting.render import figure_format  # noqa: E402
from instances.solution import Solution  # noqa: E402

#: The gid of each kind of bar (tests count them).
GIDS = {IDLE: "gantt-idle", WORK: "gantt-work", REFILL: "gantt-refill"}
#: The gid of the makespan line.
MAKESPAN_GID = "gantt-makespan"


def machine_colour(k: int):
    """Machine k's colour (the render's and the plan page's: ``tab10`` colour k mod 10)."""
    return plt.get_cmap("tab10")(k % 10)


def gantt_figure(tl: Timeline, title: str | None = None):
    """The Gantt chart of ``tl`` as a matplotlib figure (rows top to bottom in machine order)."""
    M = len(tl.machines)
    fig, ax = plt.subplots(figsize=(10, 1.2 + 0.45 * max(M, 1)))
    span = tl.makespan
    for row, mt in enumerate(tl.machines):
        y = M - 1 - row
        colour = machine_colour(mt.machine)
        light = to_rgba(colour, 0.35)
        for kind, face in ((IDLE, light), (WORK, colour), (REFILL, "black")):
            bars = [(e.start_s, e.duration_s) for e in mt.events if e.kind == kind and e.duration_s > 0]
            if bars:
                ax.broken_barh(bars, (y - 0.35, 0.7), facecolors=face, edgecolor="none", gid=GIDS[kind])
        if mt.stopped_s is not None:
            ax.scatter([mt.stopped_s], [y], marker="X", s=80, color="black", zorder=4)
        if (mt.lines or mt.events) and mt.stopped_s is None:
            ax.annotate(f"{mt.finish_s:.0f} s", (mt.finish_s, y), xytext=(4, 0), textcoords="offset points",
                        va="center", fontsize=7)
    ax.axvline(span, color="#d62728", lw=1.5, gid=MAKESPAN_GID)
    ax.annotate(f"makespan t_P = {span:.0f} s ({span / 3600:.2f} h)", (span, M - 0.5), xytext=(-4, 2),
                textcoords="offset points", ha="right", va="bottom", fontsize=8, color="#d62728")
    if tl.at is not None:
        ax.axvline(tl.at, color="black", lw=1.0, ls="--")
        ax.annotate(f"re-plan at T = {tl.at:.0f} s", (tl.at, -0.6), xytext=(3, 0), textcoords="offset points",
                    fontsize=7, va="bottom")
    ax.set_yticks(range(M), [f"{mt.name} ({mt.lines} lines)" for mt in reversed(tl.machines)], fontsize=8)
    ax.set_ylim(-0.7, M - 0.3 + 0.4)
    ax.set_xlim(0, max(span, 1.0) * 1.08)
    ax.set_xlabel("time (s)")
    ax.grid(axis="x", color="#dddddd", lw=0.6)
    ax.set_axisbelow(True)
    handles = [plt.Rectangle((0, 0), 1, 1, color=to_rgba("grey", 0.35), label="idle (driving)"),
               plt.Rectangle((0, 0), 1, 1, color="grey", label="work (on a line)")]
    if any(e.kind == REFILL for mt in tl.machines for e in mt.events):
        handles.append(plt.Rectangle((0, 0), 1, 1, color="black", label="refill stop"))
    if any(mt.stopped_s is not None for mt in tl.machines):
        handles.append(ax.scatter([], [], marker="X", s=40, color="black", label="stopped at T"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.12 - 0.5 / max(M, 1)), ncol=4,
              fontsize=8, frameon=False)
    ax.set_title(title or f"{tl.instance}: Gantt chart, makespan {span:.0f} s", fontsize=9)
    fig.tight_layout()
    return fig


def write_gantt(tl: Timeline, path: str | os.PathLike, title: str | None = None, dpi: int = 130) -> None:
    """Write the Gantt chart of ``tl`` to ``path`` (format by its suffix), atomically."""
    fmt = figure_format(path)
    fig = gantt_figure(tl, title)
    try:
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=fmt))
    finally:
        plt.close(fig)


def render_gantt(instance: Instance, solution: Solution, path: str | os.PathLike, title: str | None = None,
                 dpi: int = 130) -> None:
    """Write the Gantt chart of ``solution`` on ``instance`` (any instance: no geometry needed)."""
    if title is None:
        title = (f"{instance.name}: {solution.method or 'plan'}"
                 + (f" ({solution.objective})" if solution.objective else "") + " - Gantt chart")
    write_gantt(timeline(instance, solution), path, title, dpi)


__all__ = ["gantt_figure", "write_gantt", "render_gantt", "machine_colour", "GIDS", "MAKESPAN_GID"]
