"""Index arrays for the solvers and the stop-scheduling primitives.

``plan_data`` builds :class:`~.plan_data.PlanData` (travel matrices, each stop's jobs)
once per instance and turns index routes back into a :class:`~planner.model.Solution`;
``scheduling`` orders a stop's sorties over its drones (LPT, Pareto schedules).

May import: :mod:`planner.model`, :mod:`planner.evaluation`.
"""
