"""The obstacle visibility graph and its shortest paths, compiled with numba."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rl.sim.kernels.cache import drop_stale_caches
from rl.sim.kernels.geometry import segments_from

drop_stale_caches()


@njit(cache=True)
def visibility_graph(nodes: np.ndarray, geom: tuple) -> np.ndarray:  # type: ignore[type-arg]
    """``(n, n)`` straight-line km between the nodes that see each other, ``inf`` where the
    segment enters an obstacle (:func:`~rl.sim.kernels.geometry.segments_from`, one origin
    and all nodes per row), 0 on the diagonal.

    One call per episode reset: built with numpy broadcasts, the table's dozen small array
    operations cost about as much as the segment tests themselves. The distances are
    ``hypot`` of the coordinate differences, as ``np.hypot`` computes them.
    """
    n = nodes.shape[0]
    graph = np.empty((n, n))
    blocked = np.empty(n, dtype=np.bool_)
    for i in range(n):
        ax, ay = nodes[i, 0], nodes[i, 1]
        segments_from(ax, ay, nodes, geom, blocked)
        for j in range(n):
            if i == j:
                graph[i, j] = 0.0
            elif blocked[j]:
                graph[i, j] = np.inf
            else:
                graph[i, j] = math.hypot(ax - nodes[j, 0], ay - nodes[j, 1])
    return graph


@njit(cache=True)
def shortest_paths(graph: np.ndarray) -> np.ndarray:
    """All-pairs shortest path lengths of a dense graph (``inf`` = no edge, weights >= 0).

    Dijkstra from every source with a linear scan for the next node, which beats a heap on
    these small dense visibility graphs. Every distance is ``d[u] + w(u, v)`` of the
    settled predecessor, as in any Dijkstra, so the values equal scipy's exactly. It is
    :func:`shortest_paths_from` over every source with no early stop.
    """
    n = graph.shape[0]
    return shortest_paths_from(graph, np.arange(n), np.full(n, -1, dtype=np.int64))


@njit(cache=True)
def shortest_paths_from(graph: np.ndarray, sources: np.ndarray, stop: np.ndarray) -> np.ndarray:
    """Rows ``sources`` of :func:`shortest_paths`, each Dijkstra ending early where asked.

    Row ``q`` holds the distances from node ``sources[q]``; with ``stop[q] >= 0`` the search
    ends once node ``stop[q]`` is settled, so only that entry (and those settled before it)
    is final, the others are upper bounds. The settled nodes, their order and their values
    are those of the full search (a settled distance never changes: weights are >= 0), so
    every final entry equals :func:`shortest_paths`' bit for bit.
    """
    n = graph.shape[0]
    out = np.full((sources.shape[0], n), np.inf)
    # The unsettled nodes in increasing order: the scan for the next node and the relaxing
    # skip the settled ones (a settled distance never improves: weights are >= 0), and the
    # order keeps the lowest index winning ties, as a scan over all nodes does.
    open_ = np.empty(n, dtype=np.int64)
    for q in range(sources.shape[0]):
        d = out[q]
        d[sources[q]] = 0.0
        for v in range(n):
            open_[v] = v
        m = n
        while m > 0:
            k, best = -1, np.inf
            for i in range(m):
                if d[open_[i]] < best:
                    k, best = i, d[open_[i]]
            if k < 0:
                break
            u = open_[k]
            m -= 1
            for i in range(k, m):
                open_[i] = open_[i + 1]
            if u == stop[q]:
                break
            for i in range(m):
                v = open_[i]
                x = best + graph[u, v]
                if x < d[v]:
                    d[v] = x
    return out
