"""Aggregates of a comparison's rows: per instance and method, and across instances.

Per instance each method gets the mean and spread (sample standard deviation) of
every metric over its seeds. The best method of an instance is the one with the
highest mean score among those whose runs were all feasible (all methods when none
was). Gaps are relative to that best mean and to the tightest proven upper bound
(the MIP's, where a row has one). A method *wins* an ``(instance, seed)`` pair when
its feasible score there is the highest (ties all win).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

#: Table columns: (row key, label, higher is better).
METRICS: tuple[tuple[str, str, bool], ...] = (
    ("score", "score", True),
    ("total_reward", "reward", True),
    ("mean_delivery_min", "mean delivery (min)", False),
    ("max_delivery_min", "max delivery (min)", False),
    ("makespan_min", "makespan (min)", False),
    ("balance_ratio", "balance ratio", False),
    ("total_flight_min", "flight (min)", False),
    ("runtime_s", "seconds", False),
)


@dataclass(frozen=True)
class Stat:
    """Mean and sample standard deviation over seeds (sd 0 for one value)."""

    mean: float
    sd: float
    n: int

    @staticmethod
    def of(values: Sequence[Any]) -> Stat:
        vals = [float(v) for v in values if v is not None and math.isfinite(float(v))]
        if not vals:
            return Stat(math.nan, math.nan, 0)
        return Stat(
            statistics.fmean(vals), statistics.stdev(vals) if len(vals) > 1 else 0.0, len(vals)
        )


@dataclass
class MethodStats:
    """One method on one instance, over its seeds."""

    method: str
    runs: int
    feasible: int
    errors: int
    metrics: dict[str, Stat]
    fallbacks: int | None
    rl_sorties: int | None
    gap_best_pct: float = math.nan
    gap_bound_pct: float = math.nan


@dataclass
class InstanceSummary:
    """All methods on one instance, the best of each column and the bound."""

    instance: str
    methods: list[MethodStats]
    best_method: str | None
    bound: float | None
    best: dict[str, float] = field(default_factory=dict)


def _sum_optional(values: Sequence[Any]) -> int | None:
    present = [int(v) for v in values if v is not None]
    return sum(present) if present else None


def summarize(
    rows: Sequence[Mapping[str, Any]], bounds: Mapping[str, float] | None = None
) -> list[InstanceSummary]:
    """Per-instance summaries, instances and methods in first-seen order.

    ``bounds`` adds proven upper bounds by instance name (the comparison's own bound
    computation) to those the rows carry; the tightest one is the instance's bound.
    """
    groups: dict[str, dict[str, list[Mapping[str, Any]]]] = {}
    for r in rows:
        groups.setdefault(str(r["instance"]), {}).setdefault(str(r["method"]), []).append(r)
    out = []
    for name, by_method in groups.items():
        stats = []
        for method, rs in by_method.items():
            ok = [r for r in rs if not r.get("error")]
            stats.append(
                MethodStats(
                    method=method,
                    runs=len(rs),
                    feasible=sum(bool(r.get("feasible")) for r in rs),
                    errors=len(rs) - len(ok),
                    metrics={k: Stat.of([r.get(k) for r in ok]) for k, _, _ in METRICS},
                    fallbacks=_sum_optional([r.get("fallbacks") for r in ok]),
                    rl_sorties=_sum_optional([r.get("rl_sorties") for r in ok]),
                )
            )
        known = [
            float(r["bound"]) for rs in by_method.values() for r in rs if r.get("bound") is not None
        ]
        if bounds and name in bounds:
            known.append(float(bounds[name]))
        bound = min(known) if known else None
        pool = [m for m in stats if m.feasible == m.runs and m.runs] or stats
        pool = [m for m in pool if math.isfinite(m.metrics["score"].mean)]
        best = max(pool, key=lambda m: m.metrics["score"].mean) if pool else None
        for m in stats:
            mean = m.metrics["score"].mean
            if best is not None:
                ref = best.metrics["score"].mean
                m.gap_best_pct = 100.0 * (ref - mean) / max(abs(ref), 1e-9)
            if bound is not None:
                m.gap_bound_pct = 100.0 * (bound - mean) / max(abs(bound), 1e-9)
        summary = InstanceSummary(name, stats, best.method if best else None, bound)
        for key, _, higher in METRICS:
            vals = [m.metrics[key].mean for m in stats if math.isfinite(m.metrics[key].mean)]
            if vals:
                summary.best[key] = max(vals) if higher else min(vals)
        out.append(summary)
    return out


def wins(rows: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    """How many ``(instance, seed)`` pairs each method wins on feasible score."""
    count: dict[str, int] = {str(r["method"]): 0 for r in rows}
    pairs: dict[tuple[str, int], list[Mapping[str, Any]]] = {}
    for r in rows:
        if r.get("feasible") and r.get("score") is not None:
            pairs.setdefault((str(r["instance"]), int(r["seed"])), []).append(r)
    for rs in pairs.values():
        top = max(float(r["score"]) for r in rs)
        for r in rs:
            if float(r["score"]) >= top - 1e-9 * max(1.0, abs(top)):
                count[str(r["method"])] += 1
    return count


def overall(
    summaries: Sequence[InstanceSummary], rows: Sequence[Mapping[str, Any]]
) -> list[dict[str, Any]]:
    """One line per method across instances: mean gap to the best, feasibility, wins, time."""
    won = wins(rows)
    methods: dict[str, list[MethodStats]] = {}
    for s in summaries:
        for m in s.methods:
            methods.setdefault(m.method, []).append(m)
    out = []
    for method, ms in methods.items():
        gaps = [m.gap_best_pct for m in ms if math.isfinite(m.gap_best_pct)]
        out.append(
            {
                "method": method,
                "instances": len(ms),
                "runs": sum(m.runs for m in ms),
                "feasible": sum(m.feasible for m in ms),
                "mean_gap_best_pct": statistics.fmean(gaps) if gaps else math.nan,
                "max_gap_best_pct": max(gaps) if gaps else math.nan,
                "wins": won.get(method, 0),
                "mean_seconds": statistics.fmean([m.metrics["runtime_s"].mean for m in ms]),
                "scores": {
                    s.instance: m.metrics["score"]
                    for s in summaries
                    for m in s.methods
                    if m.method == method
                },
            }
        )
    return out


def fmt(x: float | None, digits: int = 2) -> str:
    """A number for a table ('—' when missing)."""
    if x is None or not math.isfinite(x):
        return "—"
    return f"{x:,.{digits}f}"


def fmt_stat(s: Stat, digits: int = 2) -> str:
    """``mean ± sd`` (just the mean for one seed)."""
    if s.n == 0:
        return "—"
    return fmt(s.mean, digits) if s.n == 1 else f"{fmt(s.mean, digits)} ± {fmt(s.sd, digits)}"
