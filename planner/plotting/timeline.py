"""Gantt charts of plans: per truck a row of driving and parked time, per drone its sorties."""

from __future__ import annotations

import math
from typing import Any

from matplotlib.axes import Axes
from matplotlib.patches import Patch

from planner.evaluation.evaluator import Evaluation
from planner.model.instance import Instance
from planner.model.solution import Solution
from planner.plotting.canvas import new_axes, truck_colours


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
    rows = _row_names(instance)
    ax = new_axes(ax, (10.0, max(2.5, 0.35 * len(rows) + 1.0)))
    y_of = {name: len(rows) - 1 - i for i, name in enumerate(rows)}
    _draw_truck_rows(ax, instance, evaluation, y_of, colours)
    _draw_drone_rows(ax, solution, evaluation, y_of, colours)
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


def _row_names(instance: Instance) -> list[str]:
    """Top-down: each truck id, then ``"ID drone D"`` for each of its drones."""
    rows: list[str] = []
    for t in instance.trucks:
        rows.append(f"{t.id}")
        rows.extend(f"{t.id} drone {d}" for d in range(t.drones))
    return rows


def _draw_truck_rows(
    ax: Axes,
    instance: Instance,
    evaluation: Evaluation,
    y_of: dict[str, int],
    colours: dict[str, Any],
) -> None:
    """Per truck: driving legs as solid bars, parked time at each stop hatched."""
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


def _draw_drone_rows(
    ax: Axes,
    solution: Solution,
    evaluation: Evaluation,
    y_of: dict[str, int],
    colours: dict[str, Any],
) -> None:
    """Per drone: one bar per sortie, from launch to return."""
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
