"""Every numeric tolerance of the model and the searches, in one place.

The evaluator, the validation, the planners and the RL bridge all compare floating-point
times and distances; each comparison takes its slack from here, so that a plan one
layer calls feasible is feasible for the others too.
"""

from __future__ import annotations

#: Minutes by which a time comparison of the model may be off (route balance, endurance,
#: a stated ``flight_min`` against the shortest flight).
TIME_TOLERANCE_MIN = 1e-6

#: Round trips may exceed the endurance by this much (minutes), as in the evaluator.
ENDURANCE_TOLERANCE_MIN = TIME_TOLERANCE_MIN

#: How far (km) a flown path may reach into an obstacle before it counts as crossing it.
PATH_TOLERANCE_KM = 1e-6

#: How far (km) a flown path's end points may lie from the parking point and customer.
PATH_POINT_TOLERANCE_KM = 1e-3

#: A balance excess up to this (minutes) counts as balanced in the searches; below the
#: evaluator's :data:`TIME_TOLERANCE_MIN`, so that what a search accepts, the evaluator does.
SEARCH_BALANCE_EPS_MIN = 1e-7

#: Smallest score gain that a search counts as an improvement.
IMPROVE_EPS = 1e-9
