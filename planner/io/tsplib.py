"""TSPLIB import: a ``.tsp`` file as the one-truck special case of the spec.

A TSPLIB tour is a truck route with no drone work: every city is a parking point (ids
are the city numbers), there are no customers, the truck starts and ends at the first
city, and the score is minus the makespan (``objective = {reward: 0, makespan: 1}``). At
60 km/h a route's minutes equal its length in coordinate units, so a plan's makespan is
its tour length with the Euclidean metric. TSPLIB's published optima use the rounded
metric ``nint(dist)`` (EUC_2D); :func:`tsplib_tour_length` computes that for gap checks.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from planner.model.errors import InputError
from planner.model.instance import Instance, Objective, ParkingPoint, Truck

#: Truck speed of an imported tour: one coordinate unit per minute.
TSPLIB_SPEED_KMH = 60.0


def read_tsplib_coords(path: str | os.PathLike[str]) -> tuple[str, np.ndarray]:
    """The name and ``(n, 2)`` node coordinates of a TSPLIB ``.tsp`` file.

    Raises
    ------
    InputError
        When the file cannot be read or has no usable ``NODE_COORD_SECTION``.
    """
    import vrplib

    file = str(path)
    try:
        data = vrplib.read_instance(file)
    except (OSError, ValueError, KeyError, IndexError) as err:
        raise InputError(f"cannot read TSPLIB file: {err}", file=file) from None
    coords = data.get("node_coord")
    if coords is None:
        raise InputError(
            "no NODE_COORD_SECTION (only coordinate instances are supported)", file=file
        )
    arr = np.asarray(coords, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) < 1:
        raise InputError(f"node coordinates must be n x 2, got shape {arr.shape}", file=file)
    if not np.all(np.isfinite(arr)):
        raise InputError("node coordinates must be finite", file=file)
    name = str(data.get("name") or Path(file).stem)
    return name, arr


def import_tsplib(path: str | os.PathLike[str]) -> Instance:
    """The one-truck instance of a TSPLIB ``.tsp`` file (see the module docstring).

    Raises
    ------
    InputError
        Naming the file, when it cannot be read or converted.
    """
    name, coords = read_tsplib_coords(path)
    start = (float(coords[0, 0]), float(coords[0, 1]))
    points = tuple(ParkingPoint(str(i + 1), float(x), float(y)) for i, (x, y) in enumerate(coords))
    try:  # no customers, so nothing to reach: the constructor's checks are all there is
        return Instance(
            name=name,
            trucks=(Truck("truck-1", start, start, 1),),
            parking_points=points,
            customers=(),
            truck_speed_kmh=TSPLIB_SPEED_KMH,
            balance_tolerance=None,
            objective=Objective(reward=0.0, delivery_time=0.0, makespan=1.0, flight_time=0.0),
        )
    except InputError as err:
        raise err.with_file(str(path)) from None


def tsplib_tour_length(coords: np.ndarray, tour: Sequence[int]) -> int:
    """Closed-tour length under TSPLIB's EUC_2D metric (``nint`` of each edge).

    ``tour`` lists 0-based row indices of ``coords``; the tour returns to its first city.
    """
    idx = np.asarray(tour, dtype=int)
    if len(idx) < 2:
        return 0
    pts = np.asarray(coords, dtype=float)[idx]
    diff = pts - np.roll(pts, -1, axis=0)
    return int(np.sum(np.floor(np.hypot(diff[:, 0], diff[:, 1]) + 0.5)))


def tsplib_matrix(coords: np.ndarray) -> np.ndarray:
    """The ``(n, n)`` EUC_2D distance matrix (``nint`` of the Euclidean distance)."""
    pts = np.asarray(coords, dtype=float)
    d = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1])
    return np.floor(d + 0.5)
