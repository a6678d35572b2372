"""What the comparison report says: its tables and sections, as blocks.

:func:`build_report` turns a comparison's rows into a :class:`~.blocks.Report`;
:mod:`.markdown` and :mod:`.html` render the same blocks, so both reports agree.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from planner.comparison.figures import (
    FigureFile,
    make_figures,
    representative_runs,
    rl_flight_points,
)
from planner.comparison.outcome import Comparison
from planner.comparison.provenance import provenance
from planner.comparison.report.blocks import Cell, Report, Table
from planner.comparison.statistics import (
    METRICS,
    InstanceSummary,
    fmt,
    fmt_stat,
    overall,
    summarize,
)


def instance_table(s: InstanceSummary) -> Table:
    """Mean (± sd over seeds) of every metric per method; best values in bold."""
    header = [
        "method",
        *(label for _, label, _ in METRICS),
        "feasible",
        "gap to best %",
        "gap to bound %",
        "fallbacks",
    ]
    rows = []
    for m in s.methods:
        cells = [Cell(m.method, m.method == s.best_method)]
        for key, _, _ in METRICS:
            st = m.metrics[key]
            digits = 3 if key in ("balance_ratio", "runtime_s") else 2
            best = (
                key in s.best
                and math.isfinite(st.mean)
                and math.isclose(st.mean, s.best[key], rel_tol=1e-9, abs_tol=1e-9)
            )
            cells.append(Cell(fmt_stat(st, digits), best))
        cells.append(
            Cell(
                f"{m.feasible}/{m.runs}" + (f" ({m.errors} errors)" if m.errors else ""),
                m.feasible == m.runs,
            )
        )
        cells.append(Cell(fmt(m.gap_best_pct), m.method == s.best_method))
        cells.append(Cell(fmt(m.gap_bound_pct)))
        cells.append(
            Cell(
                "—"
                if m.fallbacks is None
                else f"{m.fallbacks} of {m.fallbacks + (m.rl_sorties or 0)}"
            )
        )
        rows.append(cells)
    bound = (
        f"tightest proven bound on the score: {fmt(s.bound)}"
        if s.bound is not None
        else "no proven bound"
    )
    return Table(header, rows, f"Best mean in bold; {bound}.")


def summary_table(summaries: Sequence[InstanceSummary], rows: Sequence[Mapping[str, Any]]) -> Table:
    """Across instances: score mean ± sd per instance, gaps, feasibility, wins, time."""
    lines = overall(summaries, rows)
    names = [s.instance for s in summaries]
    header = [
        "method",
        *(f"score {n}" for n in names),
        "mean gap to best %",
        "max gap %",
        "feasible",
        "wins",
        "mean s",
    ]
    most = max((ln["wins"] for ln in lines), default=0)
    out = []
    for ln in lines:
        cells = [Cell(ln["method"])]
        for s in summaries:
            st = ln["scores"].get(s.instance)
            cells.append(Cell(fmt_stat(st) if st else "—", s.best_method == ln["method"]))
        cells += [
            Cell(fmt(ln["mean_gap_best_pct"])),
            Cell(fmt(ln["max_gap_best_pct"])),
            Cell(f"{ln['feasible']}/{ln['runs']}"),
            Cell(str(ln["wins"]), ln["wins"] == most and most > 0),
            Cell(fmt(ln["mean_seconds"], 3)),
        ]
        out.append(cells)
    return Table(
        header,
        out,
        "Wins: (instance, seed) pairs where the method's feasible score is the highest "
        "(ties all win).",
    )


def headline_table(summaries: Sequence[InstanceSummary]) -> Table | None:
    """Relative score gain of every method over greedy and heuristic (mean over seeds)."""
    refs = [
        r
        for r in ("greedy", "heuristic")
        if any(m.method == r for s in summaries for m in s.methods)
    ]
    if not refs:
        return None
    rows = []
    for s in summaries:
        mean = {m.method: m.metrics["score"].mean for m in s.methods}
        for m in s.methods:
            if m.method in refs:
                continue
            cells = [Cell(s.instance), Cell(m.method)]
            for r in refs:
                base = mean[r]
                gain = 100.0 * (mean[m.method] - base) / max(abs(base), 1e-9)
                cells.append(Cell(("+" if gain >= 0 else "") + fmt(gain), gain >= 0.005))
            rows.append(cells)
    if not rows:
        return None
    return Table(["instance", "method", *(f"gain over {r} %" for r in refs)], rows)


def rl_table(rows: Sequence[Mapping[str, Any]], out_dir: Path) -> Table | None:
    """Hybrid runs: RL-flown sorties, fallbacks and RL minutes vs shortest-path minutes."""
    runs = representative_runs([r for r in rows if r["method"] == "hybrid"], out_dir)
    lines = []
    for name, by_method in runs.items():
        run = by_method["hybrid"]
        short, flown, by_rl = rl_flight_points(run)
        rl_s = sum(x for x, r in zip(short, by_rl, strict=True) if r)
        rl_f = sum(y for y, r in zip(flown, by_rl, strict=True) if r)
        n_rl = sum(by_rl)
        lines.append(
            [
                Cell(name),
                Cell(str(run.seed)),
                Cell(str(n_rl)),
                Cell(str(len(by_rl) - n_rl)),
                Cell(fmt(rl_f)),
                Cell(fmt(rl_s)),
                Cell(fmt(100.0 * (rl_f - rl_s) / rl_s if rl_s else math.nan)),
                Cell(
                    str(run.solution.extra.get("hybrid", {}).get("balance_broken_by_flying", "—"))
                ),
            ]
        )
    if not lines:
        return None
    header = [
        "instance",
        "seed",
        "RL sorties",
        "fallbacks",
        "RL flight min",
        "shortest min (same sorties)",
        "RL extra %",
        "flying broke balance",
    ]
    return Table(header, lines, "The best hybrid run per instance.")


def build_report(
    comparison: Comparison, meta: Mapping[str, Any]
) -> tuple[Report, list[FigureFile]]:
    """The report's blocks and its figures."""
    rows = comparison.rows
    summaries = summarize(rows, comparison.bounds)
    figures = make_figures(rows, comparison.out_dir)
    rep = Report("Planner comparison")
    rep.add(
        "p",
        f"{len(meta.get('instances', []))} instances x {len(meta.get('methods', []))} methods x "
        f"{meta.get('seeds')} seeds, {meta.get('time_limit')} s per run; every plan scored by the "
        f"evaluator. Jobs computed now: {comparison.computed}, reused: {comparison.reused}.",
    )
    limit = float(meta.get("time_limit") or 0.0)
    over = [
        r for r in rows if r.get("runtime_s") is not None and r["runtime_s"] > 1.2 * limit + 0.5
    ]
    if over:
        worst = max(over, key=lambda r: r["runtime_s"])
        rep.add(
            "p",
            f"Over budget: {len(over)} of {len(rows)} runs took more than 1.2 x the "
            f"{limit:g} s limit (+0.5 s); the longest, {worst['method']} on "
            f"{worst['instance']}, took {worst['runtime_s']:.1f} s.",
        )
    errors = [r for r in rows if r.get("error")]
    if errors:
        rep.add(
            "p",
            f"Errors: {len(errors)} runs raised, e.g. {errors[0]['method']} on "
            f"{errors[0]['instance']}: {errors[0]['error']}",
        )
    rep.add("h2", "Summary across instances")
    rep.add("table", table=summary_table(summaries, rows))
    head = headline_table(summaries)
    if head is not None:
        rep.add("h3", "Gain over the baselines")
        rep.add("table", table=head)
    rl = rl_table(rows, comparison.out_dir)
    if rl is not None:
        rep.add("h3", "RL flying vs shortest-path flying (hybrid)")
        rep.add("table", table=rl)
    for s in summaries:
        rep.add("h2", f"Instance {s.instance}")
        rep.add("table", table=instance_table(s))
        for f in figures:
            if f.instance == s.instance:
                rep.add("figure", f.title, figure=f)
    rep.add("h2", "Provenance")
    rep.add("pre", json.dumps(provenance(meta, rows), indent=1))
    return rep, figures
