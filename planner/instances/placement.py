"""Proposed parking points: cluster the customers within drone range, place each point
at its customers' geometric median (an SOCP, cvxpy + Clarabel), kept out of obstacles.

1. The customers to place are those without a ``parking_point`` (all of them when the
   instance has no parking points). Parking points that serve fixed customers stay.
2. k-medians: seeded k-means++ start, then alternate nearest-centre assignment and
   Weiszfeld centre updates. ``k`` starts at 1 and grows by the number of clusters
   that leave a customer out of range, until every customer is in range. When the
   instance had parking points, ``k`` starts at the number that served these customers,
   so the before/after flight distances compare the same number of points.
3. Each centre is then placed exactly by the SOCP ``min sum_i ||x - c_i||_2``; a centre
   strictly inside an obstacle moves to the nearest boundary point, pushed 1e-4 km out;
   with ``candidates``, it snaps to the cheapest candidate that keeps all its customers
   in range. Ranges are re-checked with the obstacle-aware flight distance.

Flight distances reported are one-way shortest (obstacle-avoiding) distances from each
placed customer's parking point, summed (the quantity the SOCP minimises; a sortie flies
twice that).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import shapely

from planner.io.files import read_json
from planner.model.assignment import assign_customers
from planner.model.errors import InputError
from planner.model.instance import Instance, ParkingPoint, Point
from planner.model.validation import check_reachable

#: A centre moved out of an obstacle ends this far (km) outside its boundary.
OUTSIDE_KM = 1e-4
#: k-medians restarts and iterations per k.
RESTARTS, ITERATIONS = 4, 30


@dataclass(frozen=True)
class PlacementResult:
    """The new instance and the total one-way flight km before and after."""

    instance: Instance
    flight_km_before: float | None
    flight_km_after: float
    placed: tuple[str, ...] = ()


def weiszfeld(points: np.ndarray, iters: int = 2000, tol: float = 1e-12) -> np.ndarray:
    """Geometric median by Weiszfeld's iteration (with the Vardi-Zhang fix at points)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    # The median is a data point p_j exactly when the unit vectors from the others to p_j
    # sum to length <= 1; the iteration only creeps towards such a point, so test first.
    for j, p in enumerate(pts):
        diff = p - np.delete(pts, j, axis=0)
        norm = np.hypot(*diff.T)
        if np.all(norm > 0) and np.hypot(*(diff / norm[:, None]).sum(axis=0)) <= 1.0:
            return p.copy()
    x = pts.mean(axis=0)
    for _ in range(iters):
        d = np.hypot(*(pts - x).T)
        at = d < 1e-12
        w = 1.0 / np.where(at, 1.0, d)
        w[at] = 0.0
        if w.sum() == 0:
            return x
        t = (pts * w[:, None]).sum(axis=0) / w.sum()
        if at.any():
            r = np.hypot(*((pts[~at] - x) * w[~at, None]).sum(axis=0))
            eta = float(at.sum())
            t = x if r == 0 else max(0.0, 1 - eta / r) * t + min(1.0, eta / r) * x
        if np.hypot(*(t - x)) < tol:
            return t
        x = t
    return x


def geometric_median(points: np.ndarray) -> np.ndarray:
    """``argmin_x sum_i ||x - p_i||`` as a second-order cone program (Clarabel)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) == 1:
        return pts[0].copy()
    x = cp.Variable(2)
    t = cp.Variable(len(pts))
    cons: list[cp.Constraint] = [cp.SOC(t[i], x - pts[i]) for i in range(len(pts))]
    prob = cp.Problem(cp.Minimize(cp.sum(t)), cons)
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
    if x.value is None:  # pragma: no cover - Clarabel failure
        return weiszfeld(pts)
    return np.asarray(x.value, dtype=float)


def place_parking_points(
    instance: Instance,
    *,
    max_points: int | None = None,
    candidates: Sequence[Point] | None = None,
    seed: int = 0,
) -> PlacementResult:
    """Propose parking points for the customers that have none (see module docstring).

    Parameters
    ----------
    instance
        Loaded with ``require_reachable=False`` when it has no parking points.
    max_points
        Most new parking points; None means as many as customers.
    candidates
        Street points to snap to (each used at most once).
    seed
        Seeds the k-means++ starts.

    Raises
    ------
    InputError
        When ``max_points`` points (or the candidates) cannot keep everyone in range.
    """
    free = [
        i
        for i, c in enumerate(instance.customers)
        if c.parking_point is None or not instance.parking_points
    ]
    before = _flight_before(instance, free) if instance.parking_points else None
    xy = np.array([instance.customers[i].xy for i in free], dtype=float).reshape(-1, 2)
    cand = None if candidates is None else np.asarray(candidates, dtype=float).reshape(-1, 2)
    cap = len(free) if max_points is None else max_points
    k = min(cap, max(1, _points_before(instance, free))) if len(free) else 0
    centres, labels = _clusters_in_range(instance, xy, k, cap, cand, np.random.default_rng(seed))
    out, new_points = _with_new_points(instance, free, centres, labels)
    check_reachable(out)
    geo = instance.geometry
    after = sum(
        geo.distance(new_points[labels[j]].xy, instance.customers[i].xy) for j, i in enumerate(free)
    )
    return PlacementResult(out, before, float(after), tuple(p.id for p in new_points))


def _clusters_in_range(
    instance: Instance,
    xy: np.ndarray,
    k: int,
    cap: int,
    cand: np.ndarray | None,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Centres and labels of the fewest clusters (from ``k``) that keep everyone in range.

    Each round adds as many clusters as left a customer out of range.
    """
    limit = instance.max_flight_km * (1 - 1e-9)
    centres = np.zeros((0, 2))
    labels = np.zeros(len(xy), dtype=int)
    while len(xy):
        if k > cap:
            raise InputError(
                f"{cap} parking points cannot keep every customer within drone range",
                field="max_points",
            )
        centres, labels = _k_medians(xy, k, rng)
        centres, bad = _finalise(instance, xy, centres, labels, limit, cand)
        if not bad:
            break
        k += len(bad)
    return centres, labels


def _with_new_points(
    instance: Instance, free: list[int], centres: np.ndarray, labels: np.ndarray
) -> tuple[Instance, list[ParkingPoint]]:
    """The instance with a parking point per centre serving its cluster, and those points.

    Parking points that still serve a fixed customer stay; the others are dropped.
    """
    used = {p.id for p in instance.parking_points}
    keep = (
        [
            p
            for p in instance.parking_points
            if any(c.parking_point == p.id for c in instance.customers)
        ]
        if instance.parking_points
        else []
    )
    new_ids = _fresh_ids(len(centres), used)
    new_points = [
        ParkingPoint(pid, float(x), float(y)) for pid, (x, y) in zip(new_ids, centres, strict=True)
    ]
    customers = list(instance.customers)
    for j, i in enumerate(free):
        customers[i] = dataclasses.replace(customers[i], parking_point=new_ids[labels[j]])
    out = dataclasses.replace(
        instance, parking_points=tuple(keep + new_points), customers=tuple(customers)
    )
    return out, new_points


def _points_before(instance: Instance, free: list[int]) -> int:
    """How many parking points served the free customers before (0 without any)."""
    if not instance.parking_points:
        return 0
    stop_of = assign_customers(instance)
    return len({stop_of.get(instance.customers[i].id) for i in free} - {None})


def _flight_before(instance: Instance, free: list[int]) -> float | None:
    stop_of = assign_customers(instance)
    total = 0.0
    for i in free:
        c = instance.customers[i]
        pid = stop_of.get(c.id)
        if pid is None:
            return None
        p = instance.parking_points[instance.parking_index[pid]]
        total += instance.flight_distance(p.xy, c.xy)
    return total


def _k_medians(xy: np.ndarray, k: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Best of a few seeded k-medians runs (sum of Euclidean distances)."""
    best: tuple[float, np.ndarray, np.ndarray] | None = None
    for _ in range(RESTARTS if k > 1 else 1):
        centres = _kpp(xy, k, rng)
        labels = np.zeros(len(xy), dtype=int)
        for it in range(ITERATIONS):
            d = np.hypot(xy[:, None, 0] - centres[None, :, 0], xy[:, None, 1] - centres[None, :, 1])
            new = np.argmin(d, axis=1)
            if it and np.array_equal(new, labels):
                break
            labels = new
            for j in range(k):
                if np.any(labels == j):
                    centres[j] = weiszfeld(xy[labels == j], iters=200, tol=1e-9)
        cost = float(np.hypot(*(xy - centres[labels]).T).sum())
        if best is None or cost < best[0] - 1e-12:
            best = (cost, centres.copy(), labels.copy())
    assert best is not None
    _, centres, labels = best
    occupied = [j for j in range(k) if np.any(labels == j)]
    remap = {j: i for i, j in enumerate(occupied)}
    return centres[occupied], np.array([remap[j] for j in labels], dtype=int)


def _kpp(xy: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    centres = [xy[int(rng.integers(len(xy)))]]
    for _ in range(1, k):
        d = np.min([np.hypot(*(xy - c).T) for c in centres], axis=0)
        p = d**2 / d.dot(d) if d.dot(d) > 0 else np.full(len(xy), 1.0 / len(xy))
        centres.append(xy[int(rng.choice(len(xy), p=p))])
    return np.array(centres, dtype=float)


def _finalise(
    instance: Instance,
    xy: np.ndarray,
    centres: np.ndarray,
    labels: np.ndarray,
    limit: float,
    cand: np.ndarray | None,
) -> tuple[np.ndarray, list[int]]:
    """Exact SOCP placement, obstacle escape, optional snapping; clusters out of range."""
    geo = instance.geometry
    out = centres.copy()
    bad = []
    taken: set[int] = set()
    for j in range(len(centres)):
        members = xy[labels == j]
        x = _outside(instance, geometric_median(members))
        if cand is not None:
            snapped = _snap(instance, members, cand, taken, limit)
            if snapped is None:
                bad.append(j)
                continue
            x = snapped
        out[j] = np.round(x, 6)
        pt = (float(out[j, 0]), float(out[j, 1]))
        if any(geo.distance(pt, (float(a), float(b))) > limit for a, b in members):
            bad.append(j)
    return out, bad


def _outside(instance: Instance, x: np.ndarray) -> np.ndarray:
    """``x``, or the nearest point just outside the obstacle that strictly contains it."""
    geo = instance.geometry
    for _ in range(len(geo.polygons) + 1):
        hit = geo.containing_obstacle((float(x[0]), float(x[1])))
        if hit is None:
            return x
        ring = geo.polygons[hit].exterior
        p = shapely.Point(float(x[0]), float(x[1]))
        b = ring.interpolate(ring.project(p))
        bx = np.array([b.x, b.y])
        direction = bx - x
        norm = math.hypot(*direction)
        x = bx + (direction / norm if norm > 0 else np.array([1.0, 0.0])) * OUTSIDE_KM
    return x


def _snap(
    instance: Instance, members: np.ndarray, cand: np.ndarray, taken: set[int], limit: float
) -> np.ndarray | None:
    """The unused candidate with least total flight that keeps all ``members`` in range."""
    geo = instance.geometry
    cost = np.hypot(cand[:, None, 0] - members[None, :, 0], cand[:, None, 1] - members[None, :, 1])
    order = np.argsort(cost.sum(axis=1), kind="stable")
    for i in order[:50]:
        if int(i) in taken or cost[i].max() > limit:
            continue
        pt = (float(cand[i, 0]), float(cand[i, 1]))
        if geo.containing_obstacle(pt) is not None:
            continue
        if all(geo.distance(pt, (float(a), float(b))) <= limit for a, b in members):
            taken.add(int(i))
            return cand[i].copy()
    return None


def _fresh_ids(n: int, used: set[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while len(out) < n:
        pid = f"pp{i}"
        if pid not in used:
            out.append(pid)
        i += 1
    return out


def load_candidates(path: str | os.PathLike[str]) -> list[Point]:
    """Candidate street points from JSON: ``[[x, y], ...]`` or ``[{"x": .., "y": ..}, ...]``."""
    data = read_json(path)
    if not isinstance(data, list):
        raise InputError("must be a list of points", field="candidates")
    out: list[Point] = []
    for i, item in enumerate(data):
        try:
            x, y = (item["x"], item["y"]) if isinstance(item, dict) else item
            out.append((float(x), float(y)))
        except (TypeError, ValueError, KeyError):
            raise InputError("not a point [x, y]", field="candidates", id=str(i)) from None
    return out
