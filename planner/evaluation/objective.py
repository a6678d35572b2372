"""The objective's two rules, written once: the weighted score and the route-time balance.

The evaluator, the planning arrays, the greedy repair and the MIP's candidate scoring
all call these, so that a plan every solver calls balanced is balanced for the
evaluator, and every solver's claimed score is the evaluator's formula.
"""

from __future__ import annotations

from planner.model.instance import Objective
from planner.model.tolerances import TIME_TOLERANCE_MIN


def weighted_score(
    objective: Objective, reward: float, delivery_min: float, makespan_min: float, flight_min: float
) -> float:
    """``reward·R − delivery_time·ΣC − makespan·M − flight_time·F`` (the model's score).

    The terms are subtracted left to right, so every caller rounds the same way.
    """
    return (
        objective.reward * reward
        - objective.delivery_time * delivery_min
        - objective.makespan * makespan_min
        - objective.flight_time * flight_min
    )


def is_balanced(longest_min: float, shortest_min: float, tolerance: float | None) -> bool:
    """Whether the longest route is within ``(1 + tolerance)`` of the shortest.

    ``None`` switches the rule off; the comparison allows :data:`TIME_TOLERANCE_MIN`.
    """
    return tolerance is None or longest_min <= (1.0 + tolerance) * shortest_min + TIME_TOLERANCE_MIN
