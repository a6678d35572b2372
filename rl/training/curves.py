"""Learning curves: the ``curve.json`` history a training run keeps, and its plot.

The history is ``{"curve": [...], "evaluations": [...]}``: one curve point per rollout
(mean team episode return and deliveries of the episodes SB3 has in its buffer) and the
periodic evaluation rows. It is rewritten at the end of every run and read back on resume,
so a resumed run continues the same curve.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

CURVE_FILE = "curve.json"

History = dict[str, list[Any]]


def new_history() -> History:
    """An empty history."""
    return {"curve": [], "evaluations": []}


def load_history(out: Path) -> History:
    """The history of the run in ``out``, empty when it has none yet."""
    f = out / CURVE_FILE
    return json.loads(f.read_text()) if f.exists() else new_history()


def save_history(out: Path, history: History) -> None:
    """Write ``history`` as the run's ``curve.json``."""
    (out / CURVE_FILE).write_text(json.dumps(history))


def curve_point(timesteps: int, episodes: Iterable[Mapping[str, Any]]) -> dict[str, float]:
    """One curve point from SB3's episode-info buffer (``r`` and the env's ``delivered``)."""
    eps = list(episodes)
    return {
        "timesteps": timesteps,
        "episode_reward": float(np.mean([e["r"] for e in eps])),
        "delivered": float(np.mean([e.get("delivered", np.nan) for e in eps])),
    }


def plot_curve(runs: list[str | Path], png: str | Path) -> None:
    """Reward curve PNG (team episode return vs agent-steps) of training runs.

    Each entry of ``runs`` is a run directory or a ``curve.json`` file (the shipped policies
    keep theirs as ``rl/policies/<name>.curve.json``).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 3.8), dpi=100)
    for d in runs:
        p = Path(d)
        f = p / CURVE_FILE if p.is_dir() else p
        hist = json.loads(f.read_text())
        xs = [c["timesteps"] for c in hist["curve"]]
        ys = [c["episode_reward"] for c in hist["curve"]]
        label = p.name if p.is_dir() else p.name.removesuffix(".curve.json")
        ax.plot(xs, ys, label=label)
    ax.set_xlabel("agent-steps")
    ax.set_ylabel("mean team episode return")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)
