"""The hybrid planner: an OR stage plans routes, the RL stage flies every sortie.

``solver`` runs both stages; ``flights`` checks each flown sortie against the model's
rules and falls back to the shortest path; ``protocol`` is the typed seam that
:mod:`rl.bridge` implements. This is the only part of :mod:`planner.solvers` that
imports :mod:`rl`, and only :mod:`rl.bridge`, on first use.
"""
