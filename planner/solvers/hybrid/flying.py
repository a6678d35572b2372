"""Flying an OR plan stop by stop through a :class:`~planner.solvers.hybrid.protocol.StopFlyer`.

Each stop's queue of sorties (from the OR schedule) is handed to the flyer in one call,
so that the policy flies the stop's drones together as it was trained to; every flown
sortie is then checked on its own (:func:`~planner.solvers.hybrid.flights.check_flown`)
and replaced by the shortest path where it breaks a rule or was never flown.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

from planner.model.instance import Instance, Truck
from planner.model.solution import Solution, Sortie
from planner.solvers.budget import Budget, stop_requested
from planner.solvers.hybrid.flights import check_flown, count_fallbacks, fallback_sortie
from planner.solvers.hybrid.protocol import FlownSortie, StopFlyer
from planner.solvers.progress import report as report_progress


def fly_plan(
    instance: Instance,
    plan: Solution,
    flyer: StopFlyer | None,
    seed: int,
    use_or_assignment: bool,
    retries: int,
    budget: Budget,
) -> Solution:
    """The plan with each stop's sorties flown by ``flyer`` (fallbacks where it fails).

    Once the time limit has passed (or a stop was requested, e.g. by Ctrl-C), the
    remaining stops are not flown: their sorties take the shortest paths, counted as
    fallbacks with reason ``time_limit`` (``interrupted``), so that the solve ends on time.
    """
    sorties: list[Sortie] = []
    for stop_no, (truck, pid, queue) in enumerate(_stops(instance, plan)):
        late = budget.done()
        report_progress(phase="flying", iterations=stop_no)
        sorties += _fly_stop(
            instance,
            truck,
            pid,
            queue,
            None if late else flyer,
            seed=seed * 10_007 + stop_no,
            use_or_assignment=use_or_assignment,
            retries=retries,
            unflown=("interrupted" if stop_requested() else "time_limit") if late else None,
        )
    return Solution(plan.instance, "hybrid", plan.routes, tuple(sorties))


def _stops(instance: Instance, plan: Solution) -> Iterator[tuple[Truck, str, list[Sortie]]]:
    """Every stop of the plan that launches sorties: its truck, parking point and queue."""
    for route in plan.routes:
        truck = instance.trucks[instance.truck_index[route.truck]]
        for pid in route.stops:
            queue = [s for s in plan.sorties if s.truck == truck.id and s.parking_point == pid]
            if queue:
                yield truck, pid, queue


def _fly_stop(
    instance: Instance,
    truck: Truck,
    pid: str,
    queue: list[Sortie],
    flyer: StopFlyer | None,
    *,
    seed: int,
    use_or_assignment: bool,
    retries: int,
    unflown: str | None = None,
) -> list[Sortie]:
    """One stop's sorties: flown ones that pass the rules, fallbacks for the rest
    (``unflown``: the reason when the stop is deliberately not flown)."""
    customers = [s.customer for s in queue]
    assignment = {s.customer: s.drone for s in queue}
    flown: dict[str, FlownSortie] = {}
    order = customers
    failure = unflown or "rl_unavailable"
    if flyer is not None:
        try:
            results = flyer.fly_stop(
                instance,
                pid,
                truck.drones,
                customers,
                assignment=assignment if use_or_assignment else None,
                seed=seed,
                retries=retries,
            )
            flown = {f.customer: f for f in results}
            if not use_or_assignment:  # the policy's launch order
                order = [f.customer for f in sorted(results, key=_launch)]
                order += [c for c in customers if c not in flown]
        except Exception as err:
            failure = f"rl_error: {type(err).__name__}: {err}"
    out = []
    for cid in order:
        f = flown.get(cid)
        drone = assignment[cid]
        if f is not None and not use_or_assignment and f.drone >= 0:
            # the policy's choice; a customer nobody flew (-1) keeps the OR schedule's
            # drone, so that its fallback stays a valid sortie
            drone = f.drone
        out.append(flown_or_fallback(instance, truck.id, drone, pid, cid, f, failure))
    return out


def flown_or_fallback(
    instance: Instance,
    truck: str,
    drone: int,
    pid: str,
    cid: str,
    flown: FlownSortie | None,
    failure: str,
) -> Sortie:
    """The flown sortie when it passes the rules, else the shortest-path fallback
    (marked ``failure`` when nothing was flown)."""
    if flown is None:
        return fallback_sortie(instance, truck, drone, pid, cid, failure)
    check = check_flown(instance, truck, drone, pid, flown)
    if check.reason:
        return fallback_sortie(instance, truck, drone, pid, cid, check.reason)
    return Sortie(truck, drone, pid, cid, check.flight_min, check.path, {"rl": True})


def _launch(flown: FlownSortie) -> float:
    """When the policy launched a flight (flights it never launched sort last)."""
    return flown.start_min if not math.isnan(flown.start_min) else math.inf


def flight_stats(instance: Instance, solution: Solution) -> dict[str, Any]:
    """Counts of RL and fallback sorties and RL vs shortest-path flight minutes."""
    reasons = count_fallbacks(solution.sorties)
    rl_sorties = [s for s in solution.sorties if s.extra.get("rl")]
    rl_min = sum(s.flight_min or 0.0 for s in rl_sorties)
    short_min = sum(instance.shortest_flight_min(s.parking_point, s.customer) for s in rl_sorties)
    return {
        "rl_sorties": len(rl_sorties),
        "fallbacks": sum(reasons.values()),
        "fallback_reasons": reasons,
        "rl_flight_min": rl_min,
        "rl_shortest_flight_min": short_min,
        "rl_extra_flight_pct": 100.0 * (rl_min - short_min) / short_min if short_min else 0.0,
    }
