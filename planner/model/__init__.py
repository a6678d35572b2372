"""The problem itself: instances, solutions and the rules every layer shares.

``instance`` (the frozen :class:`~.instance.Instance` and its parts), ``invariants``
(the structural rules an instance checks when it is constructed), ``solution`` (routes
and sorties), ``errors`` (:class:`~.errors.InputError`, the one error type for bad
input), ``validation`` (reachability: every customer within drone range, checked apart
because ``planner place`` reads instances without parking points), ``geometry``
(obstacle-aware flight distances and paths), ``assignment`` (which parking point serves
each customer: a model rule, because validation needs it to reject unreachable
customers), ``lpt`` (the longest-processing-time assignment of jobs to drones, shared
with the RL stage's scripted controller) and ``tolerances`` (every numeric tolerance of
the model, in one place).

May import: nothing else of :mod:`planner`, and nothing of :mod:`rl`.
"""
