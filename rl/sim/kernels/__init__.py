"""The compiled (numba) kernels of the simulator: one step of every drone, observations,
segment and ray geometry, all-pairs shortest paths, and the on-disk cache guard.

``step`` (the simulation step), ``events`` (deliveries, docking, proximity),
``observations``, ``geometry``, ``graph`` (Dijkstra) and ``cache``.

May import: numpy and numba only.
"""
