"""Things that fly drones: the trained shared policy (loading, acting) and the scripted
LPT + shortest-path controller.

May import: :mod:`rl.sim`, :mod:`rl.envs`.
"""
