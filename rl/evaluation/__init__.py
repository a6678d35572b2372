"""Scoring controllers on scenarios: the ``planner rl-eval`` tables (the paper's Table 2)
and snapshot pictures.

May import: :mod:`rl.sim`, :mod:`rl.envs`, :mod:`rl.agents`.
"""
