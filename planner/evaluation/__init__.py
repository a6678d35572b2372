"""The one source of truth for scores: the evaluator and the feasibility rules.

``evaluator`` replays a plan's timeline and scores it; ``feasibility`` checks routes,
sorties and paths and names every violation; ``objective`` holds the score formula and
the balance check that every solver reuses.

May import: :mod:`planner.model`.
"""
