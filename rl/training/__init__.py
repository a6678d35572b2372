"""Training the shared policy: the PPO loop, its checkpoints, resume and learning curves.

May import: :mod:`rl.sim`, :mod:`rl.envs`, :mod:`rl.agents`, :mod:`rl.evaluation`.
"""
