"""The drone-stop simulator: scenarios, the world, physics, observations and rendering.

``config`` (scenarios, environment options, reward weights), ``world`` (a stop's layout),
``drone_sim`` (:class:`~.drone_sim.DroneSim`, the state and its step), ``geometry``
(obstacles and exact geodesics), ``observations`` (fixed-size local observations and the
global state), ``render`` (frames) and ``kernels/`` (the compiled numba kernels).

May import: :mod:`planner.model` only, of :mod:`planner`.
"""
