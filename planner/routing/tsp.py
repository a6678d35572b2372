"""Near-optimal single-truck tours with OR-Tools' routing solver (guided local search).

This is the route improver of the one-truck special case (one truck, no customers: the
TSPLIB import of :mod:`planner.io.tsplib`). The heuristic solver calls :func:`solve_tsp_path`
for it. OR-Tools' guided local search was measured against our own 2-opt/Or-opt
iterated local search and is far stronger on 50–200 cities (see ``docs/heuristics.md``).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

#: Distances are scaled by this and rounded before OR-Tools sees them (it needs integers).
COST_SCALE = 1000.0


def solve_tsp_path(
    travel: np.ndarray,
    from_start: np.ndarray,
    to_end: np.ndarray,
    *,
    time_limit: float,
    seed: int = 0,
    initial: Sequence[int] | None = None,
    integer: bool = False,
) -> list[int]:
    """Order of the ``P`` points of a path ``start -> all points -> end`` of least length.

    Parameters
    ----------
    travel
        ``(P, P)`` costs between points.
    from_start, to_end
        ``(P,)`` costs from the start and to the end.
    time_limit
        Seconds for guided local search (it stops at this limit).
    seed
        Unused by OR-Tools' deterministic search; kept for the solver signature.
    initial
        An optional starting order, e.g. the greedy route.
    integer
        Costs are already integers (e.g. TSPLIB's rounded metric): do not scale them.
    """
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    del seed
    n = len(from_start)
    if n <= 2:
        best = list(range(n))
        if n == 2 and _length(travel, from_start, to_end, [1, 0]) < _length(
            travel, from_start, to_end, best
        ):
            best = [1, 0]
        return best
    scale = 1.0 if integer else COST_SCALE
    big = np.zeros((n + 2, n + 2))
    big[:n, :n] = travel
    big[n, :n] = from_start
    big[:n, n + 1] = to_end
    big[n, n + 1] = 0.0
    cost = np.rint(big * scale).astype(np.int64)
    manager = pywrapcp.RoutingIndexManager(n + 2, 1, [n], [n + 1])
    routing = pywrapcp.RoutingModel(manager)
    # A matrix callback is evaluated in C++; a Python callback would slow GLS ~10x.
    callback = routing.RegisterTransitMatrix(cost.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(callback)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    )
    params.time_limit.FromMilliseconds(max(1, int(time_limit * 1000)))
    if initial is not None and len(initial) == n:
        routing.CloseModelWithParameters(params)
        start = routing.ReadAssignmentFromRoutes([list(map(int, initial))], True)
        solution = routing.SolveFromAssignmentWithParameters(start, params)
    else:
        solution = routing.SolveWithParameters(params)
    if solution is None:
        return list(initial) if initial is not None else list(range(n))
    order: list[int] = []
    index = routing.Start(0)
    while not routing.IsEnd(index):
        node = manager.IndexToNode(index)
        if node < n:
            order.append(int(node))
        index = solution.Value(routing.NextVar(index))
    return order


def _length(
    travel: np.ndarray, from_start: np.ndarray, to_end: np.ndarray, order: Sequence[int]
) -> float:
    if not order:
        return 0.0
    inner = sum(float(travel[a, b]) for a, b in itertools.pairwise(order))
    return float(from_start[order[0]]) + inner + float(to_end[order[-1]])


def solve_tsp_tour(matrix: np.ndarray, *, time_limit: float, integer: bool = False) -> list[int]:
    """A closed tour through all ``n`` nodes of ``matrix``, starting at node 0."""
    n = len(matrix)
    if n <= 3:
        return list(range(n))
    rest = solve_tsp_path(
        matrix[1:, 1:], matrix[0, 1:], matrix[1:, 0], time_limit=time_limit, integer=integer
    )
    return [0, *(r + 1 for r in rest)]
