"""Rendering a drone stop to an RGB array with matplotlib (Agg backend, no display)."""

from __future__ import annotations

import numpy as np

from rl.sim.drone_sim import FLYING, LOST, DroneSim


def render_rgb(sim: DroneSim, size_px: int = 480) -> np.ndarray:
    """An ``(H, W, 3)`` uint8 image: obstacles (grey), customers (open: orange, served: green),
    the truck (black square) and drones (blue; red when lost; filled when carrying)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    lay = sim.layout
    fig = Figure(figsize=(size_px / 100, size_px / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.03, 0.02, 0.94, 0.9))
    for poly in lay.obstacles:
        ax.add_patch(Polygon(poly, closed=True, color="0.6"))
    cu = lay.customers
    if len(cu):
        ax.scatter(cu[~sim.served, 0], cu[~sim.served, 1], c="tab:orange", s=30, marker="o")
        ax.scatter(cu[sim.served, 0], cu[sim.served, 1], c="tab:green", s=30, marker="o")
    ax.scatter([lay.truck[0]], [lay.truck[1]], c="black", s=80, marker="s")
    for i in range(sim.n):
        color = "tab:red" if sim.status[i] == LOST else "tab:blue"
        face = color if sim.carrying[i] else "white"
        size = 40 if sim.status[i] == FLYING else 15
        ax.scatter([sim.pos[i, 0]], [sim.pos[i, 1]], s=size, edgecolors=color, facecolors=face)
    pts = np.vstack([cu.reshape(-1, 2), lay.truck[None], sim.pos, *lay.obstacles])
    lo, hi = pts.min(axis=0) - 0.2, pts.max(axis=0) + 0.2
    span = float(max(hi - lo))
    mid = (lo + hi) / 2
    ax.set_xlim(mid[0] - span / 2, mid[0] + span / 2)
    ax.set_ylim(mid[1] - span / 2, mid[1] + span / 2)
    ax.set_aspect("equal")
    ax.set_title(f"t = {sim.time_min:.1f} min, delivered {int(sim.served.sum())}/{sim.c}")
    ax.set_xticks([])
    ax.set_yticks([])
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    return np.array(rgba[..., :3])
