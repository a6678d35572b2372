"""Making instances: the generator's knobs and the paper's presets (``presets``), random
instances from them (``generate``) and parking-point placement (``placement``).

May import: :mod:`planner.model`, :mod:`planner.io`, :mod:`planner.evaluation`.
"""
