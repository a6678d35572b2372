"""All-pairs shortest paths of the obstacle visibility graph, compiled with numba."""

from __future__ import annotations

import numpy as np
from numba import njit

from rl.sim.kernels.cache import drop_stale_caches

drop_stale_caches()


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
    done = np.empty(n, dtype=np.bool_)
    for q in range(sources.shape[0]):
        d = out[q]
        d[sources[q]] = 0.0
        done[:] = False
        for _ in range(n):
            u, best = -1, np.inf
            for v in range(n):
                if not done[v] and d[v] < best:
                    u, best = v, d[v]
            if u < 0:
                break
            done[u] = True
            if u == stop[q]:
                break
            for v in range(n):
                x = best + graph[u, v]
                if x < d[v]:
                    d[v] = x
    return out
