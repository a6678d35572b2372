"""Making instances: generators (the paper's presets and random classes) and parking-point
placement.

May import: :mod:`planner.model`, :mod:`planner.io`, :mod:`planner.evaluation`.
"""
