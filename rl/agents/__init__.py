"""Things that fly drones: the trained shared policy (loading, acting; its pointer heads in
torch, in numpy and as compiled kernels for training on the CPU; its first layers' two-thread
backward pass) and the scripted LPT + shortest-path controller.

May import: :mod:`rl.sim`, :mod:`rl.envs`.
"""
