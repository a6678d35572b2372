"""Helpers of the hybrid planner: checking flown sorties, fallbacks and balance repair.

A sortie flown by the RL policy is kept only when it obeys the spec's rules for a
single sortie (section 6, rules 5 and 6, checked with the evaluator's own path
rule); otherwise it is replaced by the shortest path out and back. When the
longer RL flights break the time balance of a plan that was balanced, the RL
sorties of the longest route with the largest detours are replaced by shortest
paths, a chunk at a time, until the balance holds again.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

from planner.evaluation.evaluator import Evaluation, evaluate, path_problem
from planner.model.instance import Instance, Point
from planner.model.solution import Solution, Sortie
from planner.model.tolerances import TIME_TOLERANCE_MIN
from planner.solvers.hybrid.protocol import FlownSortie

#: How many balance-repair rounds are tried before giving up.
MAX_REPAIR_ROUNDS = 40


@dataclass(frozen=True)
class FlightCheck:
    """The verdict on one flown sortie: ``reason`` is '' when it may be used."""

    reason: str
    flight_min: float | None
    path: tuple[Point, ...] | None


def check_flown(
    instance: Instance, truck: str, drone: int, pid: str, flown: FlownSortie
) -> FlightCheck:
    """Whether a flown sortie obeys the spec's sortie rules.

    Parameters
    ----------
    instance
        The instance the sortie is flown in.
    truck, drone, pid
        Who flies it and from which parking point.
    flown
        What the RL stage reports (:class:`~planner.solvers.hybrid.protocol.FlownSortie`).

    Returns
    -------
    FlightCheck
        The reason it must fall back ('' when it is fine), and its flight and path.
    """
    if not flown.success:
        return FlightCheck(_failure(instance, flown), None, None)
    raw_path, flight = flown.path, flown.flight_min
    if raw_path is None or len(raw_path) < 2 or flight is None:
        return FlightCheck("no_path", None, None)
    flight = float(flight)
    path = tuple((float(x), float(y)) for x, y in raw_path)
    if not math.isfinite(flight):
        return FlightCheck("non_finite_flight", None, None)
    if flight > instance.drone.max_flight_min + TIME_TOLERANCE_MIN:
        return FlightCheck("endurance", flight, path)
    if flight < instance.shortest_flight_min(pid, flown.customer) - TIME_TOLERANCE_MIN:
        return FlightCheck("too_fast", flight, path)
    sortie = Sortie(truck, drone, pid, flown.customer, flight, path)
    problem = path_problem(instance, sortie, flight)
    if problem:
        return FlightCheck(f"bad_path: {problem}", flight, path)
    return FlightCheck("", flight, path)


def _failure(instance: Instance, flown: FlownSortie) -> str:
    """Why the policy's own verdict was failure: not delivered, battery, obstacle, not back."""
    path = flown.path or ()
    flight = flown.flight_min
    if len(path) < 2:
        return "not_reached"
    if flight is not None and float(flight) > instance.drone.max_flight_min + TIME_TOLERANCE_MIN:
        return "endurance"
    if instance.geometry.path_incursion(tuple((float(x), float(y)) for x, y in path)) is not None:
        return "obstacle"
    return "not_returned"


def shortest_sortie_path(instance: Instance, pid: str, cid: str) -> tuple[Point, ...]:
    """The shortest obstacle-avoiding polyline ``pid -> cid -> pid``."""
    p = instance.parking_points[instance.parking_index[pid]]
    c = instance.customers[instance.customer_index[cid]]
    _, out = instance.geometry.shortest_path(p.xy, c.xy)
    return tuple(out) + tuple(out[::-1][1:])


def fallback_sortie(
    instance: Instance, truck: str, drone: int, pid: str, cid: str, reason: str
) -> Sortie:
    """A sortie that flies the shortest path, marked with why the RL flight was dropped."""
    return Sortie(
        truck,
        drone,
        pid,
        cid,
        None,
        shortest_sortie_path(instance, pid, cid),
        extra={"rl": False, "fallback": reason},
    )


def balance_broken(evaluation: Evaluation) -> bool:
    """Whether the evaluator reports a time-balance violation."""
    return any(v.code == "balance" for v in evaluation.violations)


def repair_balance(
    instance: Instance, solution: Solution, evaluation: Evaluation
) -> tuple[Solution, Evaluation, int]:
    """Replace detouring RL sorties of the longest route until the balance holds.

    Returns
    -------
    tuple
        The repaired solution, its evaluation and how many sorties were replaced.
    """
    replaced = 0
    sorties = list(solution.sorties)
    for _ in range(MAX_REPAIR_ROUNDS):
        if not balance_broken(evaluation):
            break
        longest = max(evaluation.route_min, key=lambda k: evaluation.route_min[k])
        candidates = [
            (excess, i)
            for i, s in enumerate(sorties)
            if s.truck == longest
            and s.flight_min is not None
            and (excess := s.flight_min - instance.shortest_flight_min(s.parking_point, s.customer))
            > 0
        ]
        if not candidates:
            break
        candidates.sort(reverse=True)
        chunk = max(1, math.ceil(len(candidates) / 6))
        for _, i in candidates[:chunk]:
            s = sorties[i]
            sorties[i] = fallback_sortie(
                instance, s.truck, s.drone, s.parking_point, s.customer, "balance_repair"
            )
            replaced += 1
        solution = replace(solution, sorties=tuple(sorties))
        evaluation = evaluate(instance, solution)
    return solution, evaluation, replaced


def count_fallbacks(sorties: Sequence[Sortie]) -> dict[str, int]:
    """Fallback reasons and their counts (balance repairs included)."""
    out: dict[str, int] = {}
    for s in sorties:
        reason = s.extra.get("fallback")
        if reason:
            key = str(reason).split(":", 1)[0]
            out[key] = out.get(key, 0) + 1
    return out
