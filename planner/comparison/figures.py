"""The comparison's figures, drawn from the saved plans and re-scored by the evaluator.

For each instance and method the run with the best score (feasible first) stands for
the method. Per instance: route maps side by side, Gantt charts (each truck's driving
and parked time, each drone's sorties), delivery-time distributions and, for the
hybrid planner, each sortie's RL flight time against its shortest-path time.
"""

from __future__ import annotations

import io
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from planner.evaluation.evaluator import Evaluation, evaluate
from planner.io.json_io import load_instance, load_solution
from planner.model.instance import Instance
from planner.model.solution import Solution

#: Resolution of the PNGs (the HTML report embeds them).
DPI = 100


@dataclass(frozen=True)
class Run:
    """A method's representative plan on an instance."""

    method: str
    seed: int
    instance: Instance
    solution: Solution
    evaluation: Evaluation


@dataclass(frozen=True)
class FigureFile:
    """One rendered figure: where it belongs, its file name and its PNG bytes."""

    instance: str
    kind: str
    title: str
    filename: str
    png: bytes


def representative_runs(
    rows: Sequence[Mapping[str, Any]], out_dir: str | Path
) -> dict[str, dict[str, Run]]:
    """Per instance and method, the best saved run (feasible first, then score)."""
    best: dict[tuple[str, str], Mapping[str, Any]] = {}
    for r in rows:
        if r.get("error") or not r.get("solution") or r.get("score") is None:
            continue
        key = (str(r["instance"]), str(r["method"]))
        rank = (bool(r["feasible"]), float(r["score"]), -int(r["seed"]))
        old = best.get(key)
        if old is None or rank > (bool(old["feasible"]), float(old["score"]), -int(old["seed"])):
            best[key] = r
    instances: dict[str, Instance] = {}
    out: dict[str, dict[str, Run]] = {}
    for (name, method), r in best.items():
        path = Path(out_dir) / str(r["solution"])
        if not path.exists():
            continue
        if name not in instances:
            instances[name] = load_instance(str(r["instance_file"]))
        inst = instances[name]
        sol = load_solution(path)
        out.setdefault(name, {})[method] = Run(
            method, int(r["seed"]), inst, sol, evaluate(inst, sol)
        )
    return out


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    return buf.getvalue()


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text)


def route_maps(name: str, runs: Mapping[str, Run]) -> FigureFile:
    """One route map per method, side by side (three to a row)."""
    from matplotlib.figure import Figure

    from planner.plotting.routes import plot_routes

    n = len(runs)
    cols = min(n, 3)
    nrows = math.ceil(n / cols)
    fig = Figure(figsize=(4.8 * cols, 4.8 * nrows), layout="constrained")
    axes = fig.subplots(nrows, cols, squeeze=False).ravel()
    for ax, (method, run) in zip(axes, runs.items(), strict=False):
        title = f"{method} (seed {run.seed}): score {run.evaluation.score:.1f}"
        plot_routes(run.instance, run.solution, run.evaluation, ax=ax, title=title)
    for ax in axes[n:]:
        ax.set_visible(False)
    return FigureFile(name, "routes", "Route maps", f"routes_{_slug(name)}.png", _png(fig))


def gantt_charts(name: str, runs: Mapping[str, Run]) -> FigureFile:
    """One Gantt chart per method, stacked, on a shared time axis."""
    from matplotlib.figure import Figure

    from planner.plotting.timeline import plot_gantt

    first = next(iter(runs.values())).instance
    lanes = len(first.trucks) + sum(t.drones for t in first.trucks)
    height = 1.0 + 0.28 * lanes
    fig = Figure(figsize=(11, height * len(runs)), layout="constrained")
    axes = fig.subplots(len(runs), 1, squeeze=False, sharex=True).ravel()
    for ax, (method, run) in zip(axes, runs.items(), strict=True):
        plot_gantt(run.instance, run.solution, run.evaluation, ax=ax)
        ax.set_title(
            f"{method} (seed {run.seed}): makespan {run.evaluation.makespan_min:.1f} min",
            fontsize=9,
        )
    return FigureFile(name, "gantt", "Gantt charts", f"gantt_{_slug(name)}.png", _png(fig))


def delivery_histogram(name: str, runs: Mapping[str, Run]) -> FigureFile:
    """Delivery-time distributions of all methods on shared bins."""
    from matplotlib.figure import Figure

    from planner.plotting.histogram import plot_delivery_histogram

    fig = Figure(figsize=(8, 4.2), layout="constrained")
    plot_delivery_histogram({m: r.evaluation for m, r in runs.items()}, ax=fig.add_subplot())
    return FigureFile(name, "delivery", "Delivery times", f"delivery_{_slug(name)}.png", _png(fig))


def rl_flight_points(run: Run) -> tuple[list[float], list[float], list[bool]]:
    """Per sortie: shortest-path minutes, flown minutes and whether RL flew it."""
    short, flown, by_rl = [], [], []
    for s in run.solution.sorties:
        base = run.instance.shortest_flight_min(s.parking_point, s.customer)
        short.append(base)
        flown.append(base if s.flight_min is None else s.flight_min)
        by_rl.append(bool(s.extra.get("rl")))
    return short, flown, by_rl


def rl_scatter(name: str, run: Run) -> FigureFile:
    """Scatter of each hybrid sortie's flown time against its shortest-path time."""
    from matplotlib.figure import Figure

    short, flown, by_rl = rl_flight_points(run)
    fig = Figure(figsize=(5.5, 5.0), layout="constrained")
    ax = fig.add_subplot()
    rl_x = [x for x, r in zip(short, by_rl, strict=True) if r]
    rl_y = [y for y, r in zip(flown, by_rl, strict=True) if r]
    fb_x = [x for x, r in zip(short, by_rl, strict=True) if not r]
    fb_y = [y for y, r in zip(flown, by_rl, strict=True) if not r]
    ax.scatter(rl_x, rl_y, s=14, alpha=0.7, label=f"flown by RL ({len(rl_x)})")
    ax.scatter(
        fb_x, fb_y, s=18, marker="x", color="tab:red", label=f"fallback, shortest ({len(fb_x)})"
    )
    top = max([*flown, *short, 1.0])
    ax.plot([0, top], [0, top], color="grey", lw=1, ls="--", label="flown = shortest")
    limit = run.instance.drone.max_flight_min
    ax.axhline(limit, color="tab:orange", lw=1, ls=":", label=f"endurance {limit:g} min")
    extra = sum(rl_y) - sum(rl_x)
    pct = 100.0 * extra / sum(rl_x) if rl_x else 0.0
    ax.set_title(f"{name}: RL flights +{pct:.1f}% over shortest", fontsize=10)
    ax.set_xlabel("shortest-path round trip (min)")
    ax.set_ylabel("flown round trip (min)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return FigureFile(
        name, "rl", "RL flight vs shortest path", f"rl_vs_shortest_{_slug(name)}.png", _png(fig)
    )


def make_figures(rows: Sequence[Mapping[str, Any]], out_dir: str | Path) -> list[FigureFile]:
    """Every figure of the report, in instance order."""
    out: list[FigureFile] = []
    for name, runs in representative_runs(rows, out_dir).items():
        out += [route_maps(name, runs), gantt_charts(name, runs), delivery_histogram(name, runs)]
        if "hybrid" in runs:
            out.append(rl_scatter(name, runs["hybrid"]))
    return out
