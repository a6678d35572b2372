"""The hybrid planner: an OR stage plans routes, the RL stage flies every sortie.

``solver`` runs both stages; ``flights`` checks each flown sortie against the model's
rules and falls back to the shortest path; ``protocol`` is the typed seam
(:class:`~planner.solvers.hybrid.protocol.StopFlyer`,
:class:`~planner.solvers.hybrid.protocol.FlownSortie`) that :mod:`rl.bridge` implements.
This is the only part of :mod:`planner.solvers` that imports :mod:`rl`, and only
:mod:`rl.bridge.flyer`, on first use.
"""
