"""The exact planner: the subset DP, the split search and the CP-SAT model of the truck problem.

``solver`` (:func:`~.solver.solve_mip`, the anytime solve and its phases), ``params``
(:class:`~.params.MipParams`), ``subsets`` (the
exact subset DP run first for one or two trucks), ``splits`` (the exact split search when
the balance binds), ``cuts`` (the DP's bound as a cap on CP-SAT's objective), ``model`` (the
CP-SAT formulation: stop assignment, schedule choice, routes, objective, balance),
``scaling`` (integer time scaling and its proven error bound), ``flow`` (the latency
flow), ``candidates`` (the exact stop-schedule candidates the model chooses from),
``cpsat`` (solver parameters, stopping on a stop request, progress reports), ``child``
(CP-SAT in a child process killed at its deadline) and ``bound``
(a closed-form relaxation bound used before and beside it).

May import: the layers below :mod:`planner.solvers`, and :mod:`planner.solvers.greedy`.
"""
