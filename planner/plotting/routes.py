"""Route maps of plans: buildings, drone spokes, truck routes, places and the title.

:func:`plot_routes` draws the layers bottom to top, one helper each; the Gantt chart is in
:mod:`planner.plotting.timeline`, the delivery-time histogram in
:mod:`planner.plotting.histogram`.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.patches import Polygon as PolygonPatch

from planner.evaluation.evaluator import Evaluation
from planner.model.instance import Instance, Point
from planner.model.solution import Solution
from planner.plotting.canvas import new_axes, save_axes_png, truck_colours

#: Stop labels are drawn only up to this many parking points (beyond, they clutter).
MAX_LABELLED_STOPS = 40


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
    ax = new_axes(ax, (8.0, 8.0))
    colours = truck_colours(instance)
    _draw_buildings(ax, instance)
    _draw_spokes(ax, instance, solution, colours)
    _draw_truck_routes(ax, instance, solution, colours)
    _draw_customers(ax, instance, evaluation)
    _draw_parking_points(ax, instance)
    _draw_depots(ax, instance)
    ax.set_title(_title(instance, solution, evaluation) if title is None else title, fontsize=10)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.85)
    return ax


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
    save_axes_png(plot_routes(instance, solution, evaluation, title=title), path_png, dpi=dpi)


# -- the layers, bottom to top ---------------------------------------------------------------
def _draw_buildings(ax: Axes, instance: Instance) -> None:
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


def _draw_spokes(ax: Axes, instance: Instance, solution: Solution, colours: dict[str, Any]) -> None:
    """Each sortie's flown path (stated, else the shortest), one collection per truck."""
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


def _sortie_path(
    instance: Instance, pp: Point, cust: Point, path: Sequence[Point] | None
) -> list[Point]:
    if path is not None:
        return list(path)
    length, shortest = instance.geometry.shortest_path(pp, cust)
    return list(shortest) if math.isfinite(length) else [pp, cust]


def _draw_truck_routes(
    ax: Axes, instance: Instance, solution: Solution, colours: dict[str, Any]
) -> None:
    """Depot, stops, depot as one line per truck, with an arrow halfway along each leg."""
    pp_xy = {p.id: p.xy for p in instance.parking_points}
    trucks = {t.id: t for t in instance.trucks}
    for route in solution.routes:
        if route.truck not in trucks:
            continue
        truck = trucks[route.truck]
        pts = np.array([truck.start, *(pp_xy[p] for p in route.stops if p in pp_xy), truck.end])
        colour = colours[truck.id]
        ax.plot(
            pts[:, 0], pts[:, 1], "-", color=colour, lw=2.0, zorder=3, label=f"truck {truck.id}"
        )
        for a, b in itertools.pairwise(pts):
            if np.hypot(*(b - a)) > 1e-9:
                mid = a + 0.55 * (b - a)
                ax.annotate(
                    "",
                    xy=tuple(mid),
                    xytext=tuple(a + 0.45 * (b - a)),
                    arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 2.0},
                    zorder=3,
                )


def _draw_customers(ax: Axes, instance: Instance, evaluation: Evaluation | None) -> None:
    """Customers as dots; with an evaluation, the ones not served as red crosses."""
    if instance.customers:
        cxy = np.array([c.xy for c in instance.customers])
        ax.scatter(cxy[:, 0], cxy[:, 1], s=10, c="0.15", zorder=4, label="customer")
    if evaluation is not None:
        missed = np.array([c.xy for c in instance.customers if c.id not in evaluation.delivery_min])
        if len(missed):
            ax.scatter(
                missed[:, 0], missed[:, 1], s=40, marker="x", c="red", zorder=5, label="not served"
            )


def _draw_parking_points(ax: Axes, instance: Instance) -> None:
    """Parking points as triangles, labelled when there are few enough."""
    if not instance.parking_points:
        return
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
            ax.annotate(p.id, p.xy, xytext=(4, 4), textcoords="offset points", fontsize=7, zorder=6)


def _draw_depots(ax: Axes, instance: Instance) -> None:
    depots = np.unique(np.array([xy for t in instance.trucks for xy in (t.start, t.end)]), axis=0)
    ax.scatter(depots[:, 0], depots[:, 1], s=90, marker="s", c="black", zorder=6, label="depot")


def _title(instance: Instance, solution: Solution, evaluation: Evaluation | None) -> str:
    """``NAME — METHOD``, with the score, makespan and violations when evaluated."""
    title = f"{instance.name} — {solution.method}"
    if evaluation is not None:
        title += f"\nscore {evaluation.score:.2f}, makespan {evaluation.makespan_min:.1f} min"
        title += "" if evaluation.feasible else f" (infeasible: {len(evaluation.violations)})"
    return title
