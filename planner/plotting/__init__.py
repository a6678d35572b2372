"""Pictures of plans: route maps with flown paths and the stop timeline.

May import: :mod:`planner.model`, :mod:`planner.io`, :mod:`planner.evaluation`.
"""
