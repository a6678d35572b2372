"""Histograms of customers' delivery times, one outline per method on shared bins."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes

from planner.evaluation.evaluator import Evaluation
from planner.plotting.canvas import new_axes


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
    ax = new_axes(ax, (8.0, 4.5))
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
