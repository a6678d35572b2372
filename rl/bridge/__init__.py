"""The seam to the planner: a planner instance's stop as an RL scenario, flown by a
policy, for the hybrid solver.

``scenarios`` builds a :class:`~rl.sim.config.StopScenario` from one stop of a planner
instance; ``fly_stop`` flies it with a policy and reports each customer's sortie;
``flyer`` wraps a loaded policy as the
:class:`planner.solvers.hybrid.protocol.StopFlyer` that the hybrid solver uses
(structurally: nothing here imports :mod:`planner.solvers` at run time).

The only :mod:`rl` package that imports :mod:`planner` beyond :mod:`planner.model`.

May import: every :mod:`rl` package below it, and :mod:`planner`.
"""
