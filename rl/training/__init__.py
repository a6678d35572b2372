"""Training the shared policy: the PPO loop, its checkpoints, resume and learning curves.

``train`` (the loop, :func:`~.train.train`), ``checkpoints`` (save and resume) and
``curves`` (``curve.json`` and :func:`~.curves.plot_curve`).

May import: :mod:`rl.sim`, :mod:`rl.envs`, :mod:`rl.agents`, :mod:`rl.evaluation`.
"""
