"""Figures of plans: route maps, Gantt charts of trucks and drones, delivery-time histograms.

Everything draws on a :class:`matplotlib.figure.Figure` made without ``pyplot``, so it
works headless (Agg) and leaves no global figure state behind. Every plotting function
takes an optional ``ax`` to draw into and returns the axes it drew on.
"""

from __future__ import annotations

import io
import itertools
import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure, SubFigure
from matplotlib.patches import Patch
from matplotlib.patches import Polygon as PolygonPatch

from planner.evaluation.evaluator import Evaluation
from planner.io.files import write_text_atomic
from planner.model.instance import Instance, Point
from planner.model.solution import Solution

#: Stop labels are drawn only up to this many parking points (beyond, they clutter).
MAX_LABELLED_STOPS = 40


def truck_colours(instance: Instance) -> dict[str, Any]:
    """A distinct colour per truck id, in instance order (tab10, then tab20)."""
    cmap = colormaps["tab10" if len(instance.trucks) <= 10 else "tab20"]
    return {t.id: cmap(i % cmap.N) for i, t in enumerate(instance.trucks)}


def _new_axes(ax: Axes | None, size: tuple[float, float]) -> Axes:
    if ax is not None:
        return ax
    return Figure(figsize=size, layout="constrained").add_subplot()


def _sortie_path(
    instance: Instance, pp: Point, cust: Point, path: Sequence[Point] | None
) -> list[Point]:
    if path is not None:
        return list(path)
    length, shortest = instance.geometry.shortest_path(pp, cust)
    return list(shortest) if math.isfinite(length) else [pp, cust]


def plot_routes(
    instance: Instance,
    solution: Solution,
    evaluation: Evaluation | None = None,
    ax: Axes | None = None,
    title: str | None = None,
) -> Axes:
    """Map of a plan: buildings, depot, parking points, customers, routes and drone spokes.

    Parameters
    ----------
    instance, solution
        The plan to draw; routes or sorties with unknown ids are skipped.
    evaluation
        When given, the title reports score and makespan and unserved customers are marked.
    ax
        Axes to draw into; a new figure is made when None.
    title
        Overrides the default title ``"NAME — METHOD"``.

    Returns
    -------
    Axes
        One line per truck route (label ``"truck ID"``) is in ``ax.lines``; drone spokes
        are a :class:`LineCollection` per truck.
    """
    ax = _new_axes(ax, (8.0, 8.0))
    colours = truck_colours(instance)
    for i, o in enumerate(instance.obstacles):
        ax.add_patch(
            PolygonPatch(
                np.asarray(o.polygon),
                closed=True,
                facecolor="0.6",
                edgecolor="0.35",
                zorder=1,
                label="building" if i == 0 else None,
            )
        )

    pp_xy = {p.id: p.xy for p in instance.parking_points}
    cust_xy = {c.id: c.xy for c in instance.customers}
    spokes: dict[str, list[list[Point]]] = {t.id: [] for t in instance.trucks}
    for s in solution.sorties:
        if s.truck in spokes and s.parking_point in pp_xy and s.customer in cust_xy:
            spokes[s.truck].append(
                _sortie_path(instance, pp_xy[s.parking_point], cust_xy[s.customer], s.path)
            )
    for tid, segs in spokes.items():
        if segs:
            ax.add_collection(
                LineCollection(
                    segs,
                    colors=[colours[tid]],
                    linewidths=0.8,
                    linestyles="--",
                    alpha=0.7,
                    zorder=2,
                )
            )

    trucks = {t.id: t for t in instance.trucks}
    for route in solution.routes:
        if route.truck not in trucks:
            continue
        truck = trucks[route.truck]
        pts = np.array([truck.start, *(pp_xy[p] for p in route.stops if p in pp_xy), truck.end])
        ax.plot(
            pts[:, 0],
            pts[:, 1],
            "-",
            color=colours[truck.id],
            lw=2.0,
            zorder=3,
            label=f"truck {truck.id}",
        )
        for a, b in itertools.pairwise(pts):
            if np.hypot(*(b - a)) > 1e-9:
                mid = a + 0.55 * (b - a)
                ax.annotate(
                    "",
                    xy=tuple(mid),
                    xytext=tuple(a + 0.45 * (b - a)),
                    arrowprops={"arrowstyle": "-|>", "color": colours[truck.id], "lw": 2.0},
                    zorder=3,
                )

    if instance.customers:
        cxy = np.array([c.xy for c in instance.customers])
        ax.scatter(cxy[:, 0], cxy[:, 1], s=10, c="0.15", zorder=4, label="customer")
    if evaluation is not None:
        missed = np.array([c.xy for c in instance.customers if c.id not in evaluation.delivery_min])
        if len(missed):
            ax.scatter(
                missed[:, 0], missed[:, 1], s=40, marker="x", c="red", zorder=5, label="not served"
            )
    if instance.parking_points:
        pxy = np.array([p.xy for p in instance.parking_points])
        ax.scatter(
            pxy[:, 0],
            pxy[:, 1],
            s=60,
            marker="^",
            c="white",
            edgecolors="black",
            zorder=5,
            label="parking point",
        )
        if len(pxy) <= MAX_LABELLED_STOPS:
            for p in instance.parking_points:
                ax.annotate(
                    p.id, p.xy, xytext=(4, 4), textcoords="offset points", fontsize=7, zorder=6
                )
    depots = np.unique(np.array([xy for t in instance.trucks for xy in (t.start, t.end)]), axis=0)
    ax.scatter(depots[:, 0], depots[:, 1], s=90, marker="s", c="black", zorder=6, label="depot")

    if title is None:
        title = f"{instance.name} — {solution.method}"
        if evaluation is not None:
            title += f"\nscore {evaluation.score:.2f}, makespan {evaluation.makespan_min:.1f} min"
            title += "" if evaluation.feasible else f" (infeasible: {len(evaluation.violations)})"
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.85)
    return ax


def _save_axes(ax: Axes, path_png: str | os.PathLike[str], dpi: int) -> None:
    buf = io.BytesIO()
    fig = ax.figure
    root = fig.figure if isinstance(fig, SubFigure) else fig  # matplotlib >= 3.8
    root.savefig(buf, format="png", dpi=dpi)
    write_text_atomic(path_png, buf.getvalue())


def save_route_plot(
    instance: Instance,
    solution: Solution,
    path_png: str | os.PathLike[str],
    *,
    evaluation: Evaluation | None = None,
    title: str | None = None,
    dpi: int = 120,
) -> None:
    """Draw :func:`plot_routes` on a new figure and write it as PNG atomically."""
    _save_axes(plot_routes(instance, solution, evaluation, title=title), path_png, dpi)


def plot_gantt(
    instance: Instance, solution: Solution, evaluation: Evaluation, ax: Axes | None = None
) -> Axes:
    """Timeline of a plan: per truck a row of driving and parked time, per drone its sorties.

    Parameters
    ----------
    instance, solution
        The plan; ``solution.sorties`` maps sortie timings to trucks and drones.
    evaluation
        Its :func:`~planner.evaluation.evaluator.evaluate` result (``stops``,
        ``sortie_times``, ``route_min``).
    ax
        Axes to draw into; a new figure is made when None.

    Returns
    -------
    Axes
        One ``broken_barh`` collection per row kind and row; rows top-down: each truck,
        then its drones.
    """
    colours = truck_colours(instance)
    rows: list[str] = []
    for t in instance.trucks:
        rows.append(f"{t.id}")
        rows.extend(f"{t.id} drone {d}" for d in range(t.drones))
    ax = _new_axes(ax, (10.0, max(2.5, 0.35 * len(rows) + 1.0)))
    y_of = {name: len(rows) - 1 - i for i, name in enumerate(rows)}

    for t in instance.trucks:
        drive: list[tuple[float, float]] = []
        park: list[tuple[float, float]] = []
        clock = 0.0
        for visit in (v for v in evaluation.stops if v.truck == t.id):
            drive.append((clock, visit.arrive_min - clock))
            park.append((visit.arrive_min, visit.depart_min - visit.arrive_min))
            clock = visit.depart_min
        end = evaluation.route_min.get(t.id, clock)
        if math.isfinite(end):
            drive.append((clock, end - clock))
        y = y_of[t.id]
        ax.broken_barh(drive, (y - 0.35, 0.7), facecolors=[colours[t.id]])
        ax.broken_barh(
            park, (y - 0.35, 0.7), facecolors="white", edgecolors=[colours[t.id]], hatch="///"
        )

    bars: dict[str, list[tuple[float, float]]] = {}
    for timing in evaluation.sortie_times:
        s = solution.sorties[timing.index]
        bars.setdefault(f"{s.truck} drone {s.drone}", []).append(
            (timing.start_min, timing.end_min - timing.start_min)
        )
    for name, spans in bars.items():
        if name in y_of:
            truck = name.split(" drone ")[0]
            ax.broken_barh(
                spans,
                (y_of[name] - 0.3, 0.6),
                facecolors=[colours[truck]],
                edgecolors="black",
                linewidth=0.4,
                alpha=0.8,
            )

    ax.set_yticks(range(len(rows)), rows[::-1], fontsize=8)
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ax.set_xlabel("time (min)")
    ax.set_title(
        f"{instance.name} — {solution.method}: makespan {evaluation.makespan_min:.1f} min",
        fontsize=10,
    )
    ax.legend(
        handles=[
            Patch(facecolor="0.4", label="driving"),
            Patch(facecolor="white", edgecolor="0.4", hatch="///", label="parked"),
            Patch(facecolor="0.7", edgecolor="black", label="sortie"),
        ],
        loc="upper right",
        fontsize=7,
    )
    ax.grid(axis="x", alpha=0.3)
    return ax


def plot_delivery_histogram(evaluations: Mapping[str, Evaluation], ax: Axes | None = None) -> Axes:
    """Histograms of customers' delivery times ``C_k``, one outline per method, shared bins.

    Parameters
    ----------
    evaluations
        Method name to its evaluation (``delivery_min`` holds the times).
    ax
        Axes to draw into; a new figure is made when None.

    Returns
    -------
    Axes
        One legend entry per method, labelled with its mean delivery time.
    """
    ax = _new_axes(ax, (8.0, 4.5))
    values = {
        name: np.fromiter(ev.delivery_min.values(), float) for name, ev in evaluations.items()
    }
    everything = np.concatenate([v for v in values.values() if len(v)] or [np.zeros(1)])
    bins = np.histogram_bin_edges(everything, bins=min(40, max(5, int(np.sqrt(len(everything))))))
    cmap = colormaps["tab10"]
    for i, (name, v) in enumerate(values.items()):
        mean = float(v.mean()) if len(v) else math.nan
        ax.hist(
            v,
            bins=bins.tolist(),
            histtype="step",
            lw=1.8,
            color=cmap(i % 10),
            label=f"{name} (mean {mean:.1f} min)",
        )
    ax.set_xlabel("delivery time (min)")
    ax.set_ylabel("customers")
    ax.set_title("Delivery times", fontsize=10)
    if values:
        ax.legend(fontsize=8)
    return ax


def save_axes_png(ax: Axes, path_png: str | os.PathLike[str], *, dpi: int = 120) -> None:
    """Write the figure holding ``ax`` as PNG atomically (for Gantt and histogram figures)."""
    _save_axes(ax, path_png, dpi)
