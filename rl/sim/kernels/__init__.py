"""The compiled (numba) kernels of the simulator: one step of every drone, observations,
segment and ray geometry, all-pairs shortest paths, and the on-disk cache guard.

``params`` (every scalar parameter, named once, and :func:`~.params.pack` that fills them),
``step`` (the simulation step, one function per phase), ``events`` (deliveries, docking,
batteries, proximity), ``observations``, ``geometry``, ``graph`` (Dijkstra) and ``cache``.

May import: numpy and numba only.
"""
