"""Sortie schedules at one stop: which drone flies which customer, in which order.

A stop's jobs are its customers; job ``k`` occupies a drone for
``handling_min + flight_min[k]`` and delivers ``handling_min + flight_min[k] / 2``
after it starts (spec section 4). A schedule is one queue of job indices per drone.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

Queues = tuple[tuple[int, ...], ...]


def lpt_schedule(
    busy_min: Sequence[float], drones: int, weights: Sequence[float] | None = None
) -> Queues:
    """Longest-processing-time assignment, then weighted-shortest-first queue order.

    LPT keeps the stop short (makespan within 4/3 of optimal); ordering each queue by
    ``weight / busy`` (Smith's rule) then minimises that drone's weighted delivery
    offsets. ``weights`` default to 1 (plain SPT).
    """
    busy = np.asarray(busy_min, dtype=float)
    w = np.ones(len(busy)) if weights is None else np.asarray(weights, dtype=float)
    loads = [0.0] * drones
    queues: list[list[int]] = [[] for _ in range(drones)]
    for k in sorted(range(len(busy)), key=lambda j: (-busy[j], j)):
        d = min(range(drones), key=lambda i: (loads[i], i))
        queues[d].append(k)
        loads[d] += float(busy[k])
    return tuple(tuple(sorted(q, key=lambda j: (-w[j] / max(busy[j], 1e-12), j))) for q in queues)


def schedule_times(
    flight_min: Sequence[float], handling_min: float, queues: Queues
) -> tuple[float, np.ndarray]:
    """Stop duration and each job's delivery offset from the truck's arrival."""
    flight = np.asarray(flight_min, dtype=float)
    offsets = np.zeros(len(flight))
    duration = 0.0
    for queue in queues:
        clock = 0.0
        for k in queue:
            offsets[k] = clock + handling_min + flight[k] / 2.0
            clock += handling_min + flight[k]
        duration = max(duration, clock)
    return duration, offsets
