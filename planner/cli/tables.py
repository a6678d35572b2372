"""Rich tables that summarise evaluations and solve results on the terminal."""

from __future__ import annotations

import math

from rich.markup import escape
from rich.table import Table

from planner.evaluation.evaluator import Evaluation
from planner.solvers.result import SolveResult


def _fmt(x: float | None, digits: int = 3) -> str:
    if x is None:
        return "—"
    if not math.isfinite(x):
        return "inf"
    return f"{x:,.{digits}f}"


def evaluation_table(evaluation: Evaluation, title: str = "Evaluation") -> Table:
    """Every metric of spec section 5, one per row."""
    table = Table(title=title, show_header=True, header_style="bold")
    table.add_column("metric")
    table.add_column("value", justify="right")
    ev = evaluation
    rows: list[tuple[str, str]] = [
        ("feasible", "[green]yes[/]" if ev.feasible else "[red]no[/]"),
        ("score", _fmt(ev.score, 4)),
        ("total_reward", _fmt(ev.total_reward)),
        ("served", str(ev.served)),
        ("mean_delivery_min", _fmt(ev.mean_delivery_min)),
        ("max_delivery_min", _fmt(ev.max_delivery_min)),
        ("makespan_min", _fmt(ev.makespan_min)),
        ("balance_ratio", _fmt(ev.balance_ratio, 4)),
        ("total_flight_min", _fmt(ev.total_flight_min)),
        ("truck_travel_min", _fmt(ev.truck_travel_min)),
        ("truck_wait_min", _fmt(ev.truck_wait_min)),
    ]
    rows += [(escape(f"route_min[{k}]"), _fmt(v)) for k, v in ev.route_min.items()]
    for name, value in rows:
        table.add_row(name, value)
    return table


def result_table(result: SolveResult) -> Table:
    """A solve's status, score, bound and timing, followed by its metrics."""
    table = evaluation_table(result.evaluation, title=f"planner solve -m {result.method}")
    status_style = "green" if result.status.value in ("OPTIMAL", "FEASIBLE") else "red"
    table.add_row("status", f"[{status_style}]{result.status.value}[/]")
    table.add_row("bound", _fmt(result.bound, 4))
    gap = result.gap
    table.add_row("gap", "—" if gap is None else f"{100 * gap:.3f} %")
    table.add_row("runtime_s", _fmt(result.runtime_s, 2))
    table.add_row("iterations", str(result.iterations))
    for key in ("fallbacks", "rl_sorties"):
        if key in result.info:
            table.add_row(key, str(result.info[key]))
    return table
