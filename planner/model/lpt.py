"""Longest-processing-time-first (LPT) assignment of jobs to identical machines.

The one LPT loop of the project: the planner's stop schedules
(:func:`planner.planning.scheduling.lpt_schedule`) and the RL scripted controller
(:class:`rl.agents.scripted.ScriptedController`, which may import only :mod:`planner.model`)
both assign with it, so a stop's drones get the same customers in either. It lives in the
model layer for that reason alone.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt


def lpt_assignment(
    durations: Sequence[float] | npt.NDArray[np.float64], machines: int
) -> list[list[int]]:
    """Each machine's job indices, in the order assigned (longest job first).

    Jobs are taken by decreasing duration, ties by index; each goes to the least loaded
    machine, ties by index. The order of both tie-breaks is part of the contract: schedules
    and recorded plans depend on it.
    """
    d = [float(x) for x in durations]
    loads = [0.0] * machines
    out: list[list[int]] = [[] for _ in range(machines)]
    for j in sorted(range(len(d)), key=lambda j: (-d[j], j)):
        m = min(range(machines), key=lambda i: (loads[i], i))
        out[m].append(j)
        loads[m] += d[j]
    return out
