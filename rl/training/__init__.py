"""Training the shared policy: the PPO loop, its checkpoints, resume and learning curves.

``train`` (the loop, :func:`~.train.train`), ``ppo`` (:class:`~.ppo.SharedPPO`, SB3's PPO
with the critic once per rollout and the update's two passes side by side), ``checkpoints``
(save and resume), ``curves`` (``curve.json`` and :func:`~.curves.plot_curve`) and
``device`` (the one rule for ``cpu | cuda | auto``, also the off-policy learners').

May import: :mod:`rl.sim`, :mod:`rl.envs`, :mod:`rl.agents`, :mod:`rl.evaluation`.
"""
