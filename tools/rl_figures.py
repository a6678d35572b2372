"""Table 2 and Figures 4-6 from ``benchmarks/results/table2.json`` (``benchmarks/bench_table2.py``).

Usage::

    .venv/bin/python tools/rl_figures.py [--results benchmarks/results/table2.json]
                                         [--img docs/img] [--suffix=-1m]

The results file holds every finished job of the benchmark: training records (budget, wall
time, peak memory, the training curve and the periodic evaluations) and evaluation rows (the
``planner rl-eval`` metrics and the per-episode rewards), so the figures need nothing else:

* ``fig4-penalty.png``: MAPPO with the default (adjusted) proximity/collision penalties against
  10x those penalties: delivered share and return of the training episodes, and both final
  policies scored under the default reward;
* ``fig5-boxplots.png``: per-episode reward of every method on each size (learned methods:
  the episodes of all training seeds pooled);
* ``fig6-curves.png``: reward against agent-steps of every learner, on paper-s, paper-m and paper-l
  (the periodic evaluations during training) and on the mixed training episodes (all sizes),
  mean over seeds with a band of +-1 std.

Means and stds are over training seeds (std with ``ddof=1``; one seed gives no std).
"""

from __future__ import annotations

import argparse
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

METHODS = ("mappo", "ippo", "matd3", "maddpg", "scripted", "random")
LEARNERS = ("mappo", "ippo", "matd3", "maddpg")
SIZES = ("paper-s", "paper-m", "paper-l")
#: Columns of the detailed tables: (row key, header, decimals).
METRICS = (
    ("average_reward", "average reward", 2),
    ("delivered_pct", "delivered %", 1),
    ("collisions_per_episode", "collisions / episode", 2),
    ("battery_losses", "battery losses / episode", 2),
    ("flight_ratio", "flight / shortest", 3),
)
COLORS = {"mappo": "C0", "ippo": "C1", "matd3": "C2", "maddpg": "C3", "scripted": "C7",
          "random": "C5"}  # fmt: skip


# -- the results file -------------------------------------------------------------------------
def load_results(path: Path) -> dict[str, Any]:
    """The results file, or an empty one (``{"meta": {}, "jobs": []}``)."""
    if not path.exists():
        return {"meta": {}, "jobs": []}
    data: dict[str, Any] = json.loads(path.read_text())
    return data


def save_results(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` atomically (a temp file, then rename), so a kill never truncates it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1))
    os.replace(tmp, path)


def table_evals(data: dict[str, Any]) -> list[dict[str, Any]]:
    """The Table 2 evaluation records (not Figure 4's variants)."""
    return [j for j in data["jobs"] if j["kind"] == "eval" and not j.get("variant")]


def trainings(data: dict[str, Any], variant: str = "") -> list[dict[str, Any]]:
    """Training records of one variant (``""``: the Table 2 runs)."""
    return [j for j in data["jobs"] if j["kind"] == "train" and j.get("variant", "") == variant]


# -- aggregation ------------------------------------------------------------------------------
def mean_std(values: Sequence[float | None]) -> tuple[float, float, int]:
    """Mean, sample std (ddof=1; nan for one value) and count of the finite ``values``."""
    xs = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    if not xs:
        return math.nan, math.nan, 0
    std = float(np.std(xs, ddof=1)) if len(xs) > 1 else math.nan
    return float(np.mean(xs)), std, len(xs)


def fmt(mean: float, std: float, decimals: int) -> str:
    """``12.34 ± 0.56``, ``12.34`` without a std, ``-`` without a mean."""
    if not math.isfinite(mean):
        return "-"
    if not math.isfinite(std):
        return f"{mean:,.{decimals}f}"
    return f"{mean:,.{decimals}f} ± {std:,.{decimals}f}"


def aggregate(data: dict[str, Any]) -> dict[tuple[str, str], dict[str, tuple[float, float, int]]]:
    """``(method, size) -> metric -> (mean, std, seeds)`` over the training seeds."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for j in table_evals(data):
        groups.setdefault((j["method"], j["size"]), []).append(j["row"])
    return {key: {m: mean_std([r.get(m) for r in rows]) for m, _, _ in METRICS}
            for key, rows in groups.items()}  # fmt: skip


def _present(agg: dict[tuple[str, str], Any]) -> list[str]:
    return [m for m in METHODS if any((m, s) in agg for s in SIZES)]


def table2_markdown(data: dict[str, Any]) -> str:
    """Table 2 (average reward per method and size) and one detailed table per size."""
    agg = aggregate(data)
    methods = _present(agg)
    lines = ["| method | seeds | S (4/6/3/100) | M (8/12/4/200) | L (15/45/6/1000) |",
             "| --- | ---: | ---: | ---: | ---: |"]  # fmt: skip
    for m in methods:
        cells = [agg.get((m, s), {}).get("average_reward", (math.nan, math.nan, 0)) for s in SIZES]
        seeds = max(c[2] for c in cells)
        lines.append(f"| {m} | {seeds} | " + " | ".join(fmt(c[0], c[1], 2) for c in cells) + " |")
    out = ["\n".join(lines)]
    for s in SIZES:
        rows = [m for m in methods if (m, s) in agg]
        if not rows:
            continue
        head = "| method | seeds | " + " | ".join(h for _, h, _ in METRICS) + " |"
        sep = "| --- | ---: |" + " ---: |" * len(METRICS)
        body = [f"| {m} | {agg[(m, s)]['average_reward'][2]} | "
                + " | ".join(fmt(*agg[(m, s)][k][:2], d) for k, _, d in METRICS) + " |"
                for m in rows]  # fmt: skip
        out.append(f"**{s}**\n\n" + "\n".join([head, sep, *body]))
    return "\n\n".join(out) + "\n"


def train_markdown(data: dict[str, Any]) -> str:
    """Wall time, agent-steps/s and peak memory of training per learner (mean ± std)."""
    lines = ["| method | seeds | agent-steps | wall s | agent-steps/s | peak memory MiB |",
             "| --- | ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip
    for m in LEARNERS:
        runs = [j for j in trainings(data) if j["method"] == m]
        if not runs:
            continue
        steps = mean_std([j["timesteps"] for j in runs])
        wall = mean_std([j["wall_s"] for j in runs])
        rate = mean_std([j["timesteps"] / j["wall_s"] for j in runs])
        mem = mean_std([j["peak_rss_mb"] for j in runs])
        lines.append(f"| {m} | {len(runs)} | {steps[0]:,.0f} | {fmt(*wall[:2], 0)} | "
                     f"{fmt(*rate[:2], 0)} | {fmt(*mem[:2], 0)} |")  # fmt: skip
    return "\n".join(lines) + "\n"


# -- figures ----------------------------------------------------------------------------------
def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _band(ax: Any, series: list[tuple[list[float], list[float]]], label: str, color: str) -> None:
    """Mean over seeds (aligned by index, cut to the shortest) with a +-1 std band."""
    n = min(len(xs) for xs, _ in series)
    if n == 0:
        return
    x = np.asarray(series[0][0][:n])
    ys = np.asarray([y[:n] for _, y in series], dtype=float)
    mean = ys.mean(axis=0)
    ax.plot(x, mean, color=color, label=f"{label} ({len(series)} seed{'s' * (len(series) > 1)})")
    if len(series) > 1:
        std = ys.std(axis=0, ddof=1)
        ax.fill_between(x, mean - std, mean + std, color=color, alpha=0.2, linewidth=0)


def _curve(job: dict[str, Any], key: str) -> tuple[list[float], list[float]]:
    pts = job["curve"]
    return [p["timesteps"] for p in pts], [p[key] for p in pts]


def _eval_curve(job: dict[str, Any], size: str) -> tuple[list[float], list[float]]:
    pts = [e for e in job["evaluations"] if e["scenario"] == size]
    return [e["timesteps"] for e in pts], [e["average_reward"] for e in pts]


def figure4(data: dict[str, Any], png: Path) -> bool:
    """Adjusted vs high proximity/collision penalty (MAPPO); False when there is no run."""
    high = trainings(data, "high")
    if not high:
        return False
    seeds = {j["seed"] for j in high}
    adjusted = [j for j in trainings(data) if j["method"] == "mappo" and j["seed"] in seeds]
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2), dpi=100)
    factor = data["meta"].get("high_factor", 10)
    for runs, label, color in ((adjusted, "adjusted (default)", "C0"),
                               (high, f"high ({factor:g}x)", "C3")):  # fmt: skip
        if runs:
            _band(axes[0], [_curve(j, "delivered") for j in runs], label, color)
            _band(axes[1], [_curve(j, "episode_reward") for j in runs], label, color)
    axes[0].set(title="Training episodes: share of customers delivered", xlabel="agent-steps",
                ylabel="delivered share")  # fmt: skip
    axes[1].set(title="Training episodes: team return (own reward weights)",
                xlabel="agent-steps", ylabel="mean team episode return")  # fmt: skip
    _figure4_bars(axes[2], data)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Figure 4: MAPPO, proximity/collision penalty adjusted vs high")
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)
    return True


def _figure4_bars(ax: Any, data: dict[str, Any]) -> None:
    """Final policies flown 100 episodes, both scored with the default reward."""
    evals = [j for j in data["jobs"] if j["kind"] == "eval" and j.get("variant") in
             ("high", "adjusted")]  # fmt: skip
    sizes = sorted({j["size"] for j in evals}, key=SIZES.index)
    ticks = [f"{s}\ndelivered %, collisions/ep.:" for s in sizes]
    for k, (variant, color) in enumerate((("adjusted", "C0"), ("high", "C3"))):
        means, stds = [], []
        for i, s in enumerate(sizes):
            rows = [j["row"] for j in evals if j["variant"] == variant and j["size"] == s]
            m, sd, _ = mean_std([r["average_reward"] for r in rows])
            means.append(m)
            stds.append(0.0 if not math.isfinite(sd) else sd)
            dl = mean_std([r["delivered_pct"] for r in rows])[0]
            co = mean_std([r["collisions_per_episode"] for r in rows])[0]
            ticks[i] += f"\n{variant} {dl:.1f}, {co:.2f}"
        x = np.arange(len(sizes)) + (k - 0.5) * 0.38
        ax.bar(x, means, width=0.38, yerr=stds, color=color, label=variant)
    ax.axhline(0.0, color="black", lw=0.8)
    ax.set_xticks(np.arange(len(sizes)), ticks, fontsize=8)
    ax.set(title="Final policies, default reward, 100 episodes", ylabel="average reward")


def figure5(data: dict[str, Any], png: Path) -> bool:
    """Box plots of per-episode reward per method and size; False without evaluations."""
    evals = table_evals(data)
    if not evals:
        return False
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5), dpi=100)
    for ax, size in zip(axes, SIZES, strict=True):
        names, values = [], []
        for m in METHODS:
            eps = [r for j in evals if j["method"] == m and j["size"] == size
                   for r in j["episode_rewards"]]  # fmt: skip
            if eps:
                names.append(m)
                values.append(eps)
        if values:
            box = ax.boxplot(values, patch_artist=True, showfliers=True)
            ax.set_xticks(range(1, len(names) + 1), names)
            for patch, m in zip(box["boxes"], names, strict=True):
                patch.set_facecolor(COLORS[m])
                patch.set_alpha(0.5)
        ax.set(title=size, xlabel="method", ylabel="episode reward (team return)")
        ax.grid(alpha=0.3, axis="y")
    fig.suptitle("Figure 5: per-episode reward, 100 evaluation episodes per policy "
                 "(learned methods: all training seeds pooled)")  # fmt: skip
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)
    return True


def figure6(data: dict[str, Any], png: Path) -> bool:
    """Reward curves of the learners on each size; False without training runs."""
    runs = trainings(data)
    if not runs:
        return False
    plt = _plt()
    fig, grid = plt.subplots(2, 2, figsize=(12, 8.4), dpi=100)
    axes = list(grid.flat)
    # Runs from before paper-l joined the mixed evaluation have no paper-l curve.
    sizes = [s for s in SIZES if any(_eval_curve(j, s)[0] for j in runs)]
    for m in LEARNERS:
        mine = [j for j in runs if j["method"] == m]
        if not mine:
            continue
        for ax, size in zip(axes, sizes, strict=False):
            _band(ax, [_eval_curve(j, size) for j in mine], m, COLORS[m])
        _band(axes[3], [_curve(j, "episode_reward") for j in mine], m, COLORS[m])
    _baselines(axes[: len(sizes)], data, sizes)
    episodes = data["meta"].get("curve_episodes", "?")
    for ax, size in zip(axes, sizes, strict=False):
        ax.set(title=f"{size}: evaluation during training ({episodes} episodes)",
               xlabel="agent-steps", ylabel="average reward")  # fmt: skip
    axes[3].set(title="Training episodes (mixed: S, M, L and variant)", xlabel="agent-steps",
                ylabel="mean team episode return")  # fmt: skip
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Figure 6: learning curves of the learners, same agent-step budget")
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)
    return True


def _baselines(axes: Any, data: dict[str, Any], sizes: Sequence[str]) -> None:
    """Dashed lines at the scripted and random controllers' average reward (same seeds)."""
    for ax, size in zip(axes, sizes, strict=True):
        for j in table_evals(data):
            if j["method"] in ("scripted", "random") and j["size"] == size:
                ax.axhline(j["row"]["average_reward"], color=COLORS[j["method"]], ls="--",
                           lw=1, label=j["method"])  # fmt: skip


def make_figures(data: dict[str, Any], img: Path, suffix: str = "") -> list[Path]:
    """Write every figure the results allow (``fig4-penalty<suffix>.png`` ...); the files."""
    img.mkdir(parents=True, exist_ok=True)
    made = []
    for fn, name in ((figure4, "fig4-penalty"), (figure5, "fig5-boxplots"),
                     (figure6, "fig6-curves")):  # fmt: skip
        png = img / f"{name}{suffix}.png"
        if fn(data, png):
            made.append(png)
    return made


def main() -> None:
    root = Path(__file__).resolve().parents[1]
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--results", type=Path, default=root / "benchmarks/results/table2.json")
    ap.add_argument("--img", type=Path, default=root / "docs/img")
    ap.add_argument("--suffix", default="", help="appended to the file names, e.g. --suffix=-1m")
    args = ap.parse_args()
    data = load_results(args.results)
    for p in make_figures(data, args.img, args.suffix):
        print(p)


if __name__ == "__main__":
    main()
