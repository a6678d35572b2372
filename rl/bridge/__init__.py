"""The seam to the planner: a planner instance's stop as an RL scenario, flown by a
policy, for the hybrid solver.

The only :mod:`rl` package that imports :mod:`planner` beyond :mod:`planner.model`; it
implements the :mod:`planner.solvers.hybrid.protocol` seam.

May import: every :mod:`rl` package below it, and :mod:`planner`.
"""
