"""The OR-Tools routing model of a plan: nodes, per-truck times and the linearised score.

Nodes ``0 .. P-1`` are the parking points, ``P + v`` truck ``v``'s start and ``P + V + v``
its end (each truck has its own depots, so starts and ends may differ). Every parking point
is a mandatory node (rule 6.2 wants each visited, customers or not). One time dimension
holds each node's arrival: truck ``v``'s transit ``i -> j`` is the stop time of ``i`` on
``v``'s drones (its default schedule, :meth:`PlanData.default_schedule`) plus the drive, so
a cumul is the spec's arrival ``a_p`` (no slack: trucks never wait).

The cost is the score lost, in integer units (``cost_scale`` per score unit, cumuls in
``time_scale`` per minute). A customer ``k`` of stop ``p`` delivered at ``C_k = a_p + o_k``
loses ``g_k(C_k) = w.reward·r_k·min(1, C_k/H) + w.delivery_time·C_k``. Each ``g_k`` is
replaced by a line ``s_k·C_k + c_k`` (:class:`Linearisation`), so that a stop loses
``(Σ_k s_k)·a_p + Σ_k s_k·o_k + Σ_k c_k``:

- ``(Σ_k s_k)·a_p`` is the node's cumul cost, ``SetCumulVarSoftUpperBound(p, 0, Σ s_k)``;
- ``Σ_k s_k·o_k`` depends on the truck (its drone count sets the offsets), not on the
  arrival: a cost on every arc leaving ``p`` for that truck;
- ``Σ_k c_k`` is a constant, left out of OR-Tools' cost;
- the makespan weight is the dimension's global span cost (starts are fixed at 0): exact;
- flight time is the same for every plan (fixed assignment, shortest flights): left out.

**What is approximated: the clip at the horizon.** ``g_k`` is concave (a slope of
``w.reward·r_k/H + w.delivery_time`` up to ``H``, then ``w.delivery_time``), and OR-Tools'
cumul costs are convex (soft bounds with non-negative slopes), so each ``g_k`` gets one
line for a whole search, a tangent of ``g_k`` (so on or above it):

- by default the *steep* line (``c_k = 0``) for every customer: the decay without its
  clip, exact while the customer is delivered before ``H``; a delivery after ``H`` is
  charged ``w.reward·r_k·C_k/H`` instead of ``w.reward·r_k``, so late stops look dearer
  than they are;
- with :func:`linearise` given a plan (the solver's ``tangents``), the steep line for a
  customer delivered before ``H`` in that plan and the *flat* one (``s_k =
  w.delivery_time``, ``c_k = w.reward·r_k``) for one delivered after: exact at that plan,
  an upper bound elsewhere (a majorise-minimise step), but blind to the gain of bringing
  a late customer back before ``H``.

Integer rounding (``1/time_scale`` min, slopes to ``1/cost_scale``) is the other, small,
error. The evaluator re-scores the returned plan exactly.

**Balance** (``max T <= (1+tol)·min T``) is not linear in OR-Tools' terms; it is aimed at
with a window ``[low, (1+tol)·low]`` on every truck's route time: soft bounds on the end
cumuls whose slope (``balance_weight`` times the sum of all stops' slopes) outweighs any
gain from breaking them. A plan inside the window is balanced; one outside it may still
be, and the evaluator's arithmetic decides (the solver then repairs the plan or, in a
later round, re-centres the window: :mod:`planner.solvers.ortools.solver`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from ortools.constraint_solver import pywrapcp

from planner.planning.plan_data import PlanData

#: Cumul capacity: far above any route time in cumul units.
HORIZON_UNITS = 2**40


@dataclass(frozen=True)
class Scales:
    """Integer units: ``time`` cumul units per minute, ``cost`` units per score unit."""

    time: float
    cost: float


@dataclass
class RoutingModel:
    """A built model: OR-Tools' manager, model and time dimension, and the node layout."""

    manager: pywrapcp.RoutingIndexManager
    routing: pywrapcp.RoutingModel
    time: pywrapcp.RoutingDimension
    n_parking: int
    scales: Scales


@dataclass(frozen=True)
class Linearisation:
    """Per-customer lines ``s_k·C_k + c_k`` over each stop's customers (see the module
    docstring): ``slopes[p]`` is ``(n_p,)``; ``constant`` is ``Σ c_k``, in score units."""

    slopes: tuple[np.ndarray, ...]
    constant: float

    @property
    def node_slopes(self) -> np.ndarray:
        """``(P,)`` score lost per minute of later arrival at each stop."""
        return np.array([float(np.sum(s)) for s in self.slopes])


def linearise(data: PlanData, routes: Sequence[Sequence[int]] | None = None) -> Linearisation:
    """The tangents of every customer's loss at its delivery time in ``routes`` (default
    schedules); without ``routes`` the steep ones (every customer before the horizon)."""
    inst = data.instance
    w, horizon = inst.objective, inst.reward_decay_horizon_min
    late: dict[int, np.ndarray] = {}
    for v, route in enumerate(routes or ()):
        t = 0.0
        for i, p in enumerate(route):
            t += float(data.from_start[v, p] if i == 0 else data.travel[route[i - 1], p])
            _, duration, offsets = data.default_schedule(v, p)
            late[p] = t + offsets >= horizon
            t += duration
    slopes, constant = [], 0.0
    for p, stop in enumerate(data.stops):
        flat = late.get(p, np.zeros(len(stop.customers), dtype=bool))
        slopes.append(np.where(flat, w.delivery_time, data.job_weights(p)))
        constant += w.reward * float(np.sum(stop.reward[flat]))
    return Linearisation(tuple(slopes), constant)


def transit_matrix(data: PlanData, v: int, scale: float) -> np.ndarray:
    """Truck ``v``'s ``i -> j`` minutes (stop time of ``i`` plus the drive), scaled and
    rounded; entries with another truck's depot are 0 (``v`` never uses them)."""
    n, nv = data.n_parking, data.n_trucks
    size = n + 2 * nv
    t = np.zeros((size, size))
    service = np.array([data.default_schedule(v, p)[1] for p in range(n)])
    t[:n, :n] = data.travel + service[:, None]
    t[n + v, :n] = data.from_start[v]
    t[:n, n + nv + v] = data.to_end[v] + service
    t[n + v, n + nv + v] = data.start_end[v]
    np.fill_diagonal(t[:n, :n], 0.0)
    return np.rint(t * scale).astype(np.int64)


def arc_cost_matrix(
    data: PlanData, lines: Linearisation, v: int, scales: Scales, travel_weight: float
) -> np.ndarray:
    """Truck ``v``'s arc costs: the offsets' cost ``Σ_k s_k·o_k`` of the stop left plus
    ``travel_weight`` score units per minute driven (a guide for the search, 0 by default)."""
    n, nv = data.n_parking, data.n_trucks
    size = n + 2 * nv
    const = np.zeros(size)
    for p in range(n):
        offsets = data.default_schedule(v, p)[2]
        const[p] = float(np.dot(lines.slopes[p], offsets))
    drive = np.zeros((size, size))
    drive[:n, :n] = data.travel
    drive[n + v, :n] = data.from_start[v]
    drive[:n, n + nv + v] = data.to_end[v]
    drive[n + v, n + nv + v] = data.start_end[v]
    cost = const[:, None] + travel_weight * drive
    np.fill_diagonal(cost, 0.0)
    return np.rint(cost * scales.cost).astype(np.int64)


def build_model(
    data: PlanData,
    scales: Scales,
    lines: Linearisation,
    *,
    travel_weight: float,
    window: tuple[float, float] | None,
    balance_weight: float,
) -> RoutingModel:
    """The routing model of ``data`` (see the module docstring); ``window`` (minutes) is
    the soft range of every truck's route time, ``None`` for none."""
    n, nv = data.n_parking, data.n_trucks
    starts = [n + v for v in range(nv)]
    ends = [n + nv + v for v in range(nv)]
    manager = pywrapcp.RoutingIndexManager(n + 2 * nv, nv, starts, ends)
    routing = pywrapcp.RoutingModel(manager)
    # Matrices are evaluated in C++; a Python callback would slow the search ~10x.
    transits = [
        routing.RegisterTransitMatrix(transit_matrix(data, v, scales.time).tolist())
        for v in range(nv)
    ]
    routing.AddDimensionWithVehicleTransits(transits, 0, HORIZON_UNITS, True, "time")
    time = routing.GetDimensionOrDie("time")
    for v in range(nv):
        arcs = arc_cost_matrix(data, lines, v, scales, travel_weight)
        routing.SetArcCostEvaluatorOfVehicle(routing.RegisterTransitMatrix(arcs.tolist()), v)
        routing.SetVehicleUsedWhenEmpty(True, v)
    per_unit = scales.cost / scales.time
    slopes = lines.node_slopes
    for p in range(n):
        coef = _units(slopes[p] * per_unit)
        if coef > 0:
            time.SetCumulVarSoftUpperBound(manager.NodeToIndex(p), 0, coef)
    makespan = _units(data.instance.objective.makespan * per_unit)
    if makespan > 0:
        time.SetGlobalSpanCostCoefficient(makespan)
    if window is not None:
        total = float(slopes.sum()) + data.instance.objective.makespan
        coef = max(1, _units(balance_weight * max(total, 1.0) * per_unit))
        low, high = (_units(x * scales.time) for x in window)
        for v in range(nv):
            time.SetCumulVarSoftLowerBound(routing.End(v), low, coef)
            time.SetCumulVarSoftUpperBound(routing.End(v), high, coef)
    return RoutingModel(manager, routing, time, n, scales)


def _units(value: float) -> int:
    """``value`` rounded to the nearest integer unit."""
    return int(np.rint(value))


def read_routes(model: RoutingModel, assignment: pywrapcp.Assignment) -> list[list[int]]:
    """The parking points of each truck's route, in visiting order."""
    routing, manager = model.routing, model.manager
    routes = []
    for v in range(routing.vehicles()):
        route = []
        index = assignment.Value(routing.NextVar(routing.Start(v)))
        while not routing.IsEnd(index):
            route.append(int(manager.IndexToNode(index)))
            index = assignment.Value(routing.NextVar(index))
        routes.append(route)
    return routes


def to_index_routes(model: RoutingModel, routes: Sequence[Sequence[int]]) -> list[list[int]]:
    """``routes`` (parking points) as OR-Tools' variable indices, for an initial solution."""
    return [[int(model.manager.NodeToIndex(p)) for p in r] for r in routes]
