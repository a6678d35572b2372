"""What every figure of :mod:`planner.plotting` shares: axes, truck colours, PNG output.

Everything draws on a :class:`matplotlib.figure.Figure` made without ``pyplot``, so it
works headless (Agg) and leaves no global figure state behind. Every plotting function
takes an optional ``ax`` to draw into and returns the axes it drew on.
"""

from __future__ import annotations

import io
import os
from typing import Any

from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure

from planner.io.files import write_text_atomic
from planner.model.instance import Instance


def truck_colours(instance: Instance) -> dict[str, Any]:
    """A distinct colour per truck id, in instance order (tab10, then tab20)."""
    cmap = colormaps["tab10" if len(instance.trucks) <= 10 else "tab20"]
    return {t.id: cmap(i % cmap.N) for i, t in enumerate(instance.trucks)}


def new_axes(ax: Axes | None, size: tuple[float, float]) -> Axes:
    """``ax``, or the axes of a new figure of ``size`` inches when None."""
    if ax is not None:
        return ax
    return Figure(figsize=size, layout="constrained").add_subplot()


def save_axes_png(ax: Axes, path_png: str | os.PathLike[str], *, dpi: int = 120) -> None:
    """Write the figure holding ``ax`` as PNG atomically."""
    buf = io.BytesIO()
    fig = ax.figure
    root = fig.figure if isinstance(fig, SubFigure) else fig  # matplotlib >= 3.8
    root.savefig(buf, format="png", dpi=dpi)
    write_text_atomic(path_png, buf.getvalue())
