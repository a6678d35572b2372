"""The exact CP-SAT model of the truck problem and its relaxation bound.

``solver`` (:func:`~.solver.solve_mip`, the anytime solve and its phases), ``model`` (the
CP-SAT formulation: stop assignment, schedule choice, routes, objective, balance),
``scaling`` (integer time scaling and its proven error bound), ``flow`` (the latency
flow), ``candidates`` (the exact stop-schedule candidates the model chooses from),
``cpsat`` (solver parameters, stopping on a stop request, progress reports) and ``bound``
(a closed-form relaxation bound used before and beside it).

May import: the layers below :mod:`planner.solvers`, and :mod:`planner.solvers.greedy`.
"""
