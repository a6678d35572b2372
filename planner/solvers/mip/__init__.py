"""The exact CP-SAT model of the truck problem and its relaxation bound.

``solver`` (:func:`~.solver.solve_mip`, the anytime solve and its phases), ``model``
(the CP-SAT formulation), ``candidates`` (the exact stop-schedule candidates the model
chooses from) and ``bound`` (a closed-form relaxation bound used before and beside it).

May import: the layers below :mod:`planner.solvers`, and :mod:`planner.solvers.greedy`.
"""
