"""Incremental route evaluation and route moves for the search solvers.

:class:`RouteState` holds a plan with per-route prefix data; a move is a list of
*pieces* per changed truck (:mod:`planner.routing.moves`), priced exactly (to rounding)
against :func:`planner.planning.plan_data.plan_objective` in O(pieces) time in the common case.
"""

from planner.routing.moves import exchange, relocate, two_opt, two_opt_star
from planner.routing.state import Changes, Piece, RouteCache, RouteState
from planner.routing.stops import StopTable, stop_tables

__all__ = [
    "Changes",
    "Piece",
    "RouteCache",
    "RouteState",
    "StopTable",
    "exchange",
    "relocate",
    "stop_tables",
    "two_opt",
    "two_opt_star",
]
