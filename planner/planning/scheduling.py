"""Sortie schedules at one stop: which drone flies which customer, in which order.

A stop's jobs are its customers; job ``k`` occupies a drone for
``handling_min + flight_min[k]`` and delivers ``handling_min + flight_min[k] / 2``
after it starts (spec section 4). A schedule is one queue of job indices per drone.

When the truck arrives at ``a``, job ``k`` with offset ``o_k`` adds
``value_k(a + o_k) = w_r r_k max(0, 1 - (a + o_k) / H) - w_d (a + o_k)`` to the score.
``value_k`` never increases with time, and without the clip it is linear, so the
schedules that matter are then the (duration, ``sum_k weight_k o_k``) Pareto set with
``weight_k = w_r r_k / H + w_d`` (:func:`pareto_schedules`). With the clip active the
value is only piecewise linear in ``a``: :func:`candidate_schedules` then compares whole
value functions over the possible arrival times, exactly (see ``docs/mip.md``).
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planner.model.lpt import lpt_assignment
from planner.planning.partition import canonical, min_makespan_partition, tradeoff_partitions

Queues = tuple[tuple[int, ...], ...]
#: Per-job numbers: a sequence or a 1-D array.
Floats = Sequence[float] | npt.NDArray[np.float64]

#: Set partitions enumerated per stop before falling back to heuristic schedules.
MAX_PARTITIONS = 30_000
#: Orders x grid points evaluated per block in the clipped case before falling back.
MAX_ORDER_WORK = 4_000_000
#: Schedules x jobs x grid points evaluated per stop before falling back.
MAX_VALUE_WORK = 8_000_000
#: Largest stop compared exactly with the reward clip (its kink grid has n 2^(n-1) points).
MAX_CLIPPED_JOBS = 10


@dataclass(frozen=True)
class StopSchedule:
    """One schedule of a stop: queues, its duration and each job's delivery offset."""

    queues: Queues
    duration: float
    offsets: np.ndarray
    weighted_offsets: float


def lpt_schedule(busy_min: Floats, drones: int, weights: Floats | None = None) -> Queues:
    """Longest-processing-time assignment, then weighted-shortest-first queue order.

    LPT keeps the stop short (makespan within 4/3 of optimal); ordering each queue by
    ``weight / busy`` (Smith's rule) then minimises that drone's weighted delivery
    offsets. ``weights`` default to 1 (plain SPT).
    """
    busy = np.asarray(busy_min, dtype=float)
    w = np.ones(len(busy)) if weights is None else np.asarray(weights, dtype=float)
    queues = lpt_assignment(busy, drones)
    return tuple(tuple(_smith(q, busy, w)) for q in queues)


def _smith(jobs: Sequence[int], busy: np.ndarray, w: np.ndarray) -> list[int]:
    return sorted(jobs, key=lambda j: (-w[j] / max(float(busy[j]), 1e-12), j))


def schedule_times(
    flight_min: Floats, handling_min: float, queues: Queues
) -> tuple[float, np.ndarray]:
    """Stop duration and each job's delivery offset from the truck's arrival."""
    flight = np.asarray(flight_min, dtype=float)
    offsets = np.zeros(len(flight))
    duration = 0.0
    for queue in queues:
        clock = 0.0
        for k in queue:
            offsets[k] = clock + handling_min + flight[k] / 2.0
            clock += handling_min + flight[k]
        duration = max(duration, clock)
    return duration, offsets


def make_schedule(
    flight_min: Floats, handling_min: float, queues: Queues, weights: Floats
) -> StopSchedule:
    """A :class:`StopSchedule` from queues (padded to no drones fewer than given)."""
    duration, offsets = schedule_times(flight_min, handling_min, queues)
    return StopSchedule(queues, duration, offsets, float(np.dot(weights, offsets)))


def set_partitions(n: int, blocks: int) -> Iterator[list[list[int]]]:
    """All partitions of ``range(n)`` into at most ``blocks`` unlabeled non-empty blocks."""
    if n == 0:
        yield []
        return
    parts: list[list[int]] = []

    def rec(i: int) -> Iterator[list[list[int]]]:
        if i == n:
            yield [list(b) for b in parts]
            return
        for b in parts:
            b.append(i)
            yield from rec(i + 1)
            b.pop()
        if len(parts) < blocks:
            parts.append([i])
            yield from rec(i + 1)
            parts.pop()

    yield from rec(0)


def count_partitions(n: int, blocks: int) -> int:
    """Number of partitions :func:`set_partitions` yields (sum of Stirling numbers)."""
    s = [[0] * (blocks + 1) for _ in range(n + 1)]
    s[0][0] = 1
    for i in range(1, n + 1):
        for j in range(1, blocks + 1):
            s[i][j] = j * s[i - 1][j] + s[i - 1][j - 1]
    return sum(s[n][1:]) if n else 1


def pareto_schedules(
    flight_min: Floats,
    handling_min: float,
    drones: int,
    weights: Floats,
    *,
    max_partitions: int = MAX_PARTITIONS,
) -> list[StopSchedule]:
    """The (duration, weighted offsets) Pareto set of a stop, by increasing duration.

    Exact (every split into at most ``drones`` queues, each in Smith order, which is
    optimal for a fixed split) when the number of splits is at most ``max_partitions``;
    otherwise LPT and its one-job moves, a shortest split and makespan / delivery
    trade-offs (:mod:`planner.planning.partition`), filtered the same way.
    """
    schedules, _ = candidate_schedules(
        flight_min, handling_min, drones, weights=weights, max_partitions=max_partitions
    )
    return schedules


def candidate_schedules(
    flight_min: Floats,
    handling_min: float,
    drones: int,
    *,
    weights: Floats | None = None,
    reward: Floats | None = None,
    reward_weight: float = 0.0,
    delay_weight: float = 0.0,
    horizon: float = np.inf,
    arrive: tuple[float, float] = (0.0, 0.0),
    same_duration: bool = False,
    max_partitions: int = MAX_PARTITIONS,
) -> tuple[list[StopSchedule], bool]:
    """The schedules of a stop that an exact planner must consider, and whether exact.

    Either ``weights`` (the linear case: value ``-sum_k weight_k o_k``) or the clipped
    value ``reward``, ``reward_weight``, ``delay_weight``, ``horizon`` with the truck's
    possible arrival times ``arrive = (lo, hi)``. A schedule is dropped when another
    one is at most as long (exactly as long with ``same_duration``, for plans whose
    time balance may need a longer stop) and at least as good for every arrival time
    in ``arrive``. Value functions are piecewise linear with kinks where a delivery
    reaches the horizon, so they are compared at all such kinks and at both ends.

    Returns
    -------
    schedules, exact
        By increasing duration; ``exact`` is False when the stop was too large to
        enumerate and heuristic schedules were returned instead.
    """
    flight = np.asarray(flight_min, dtype=float)
    n = len(flight)
    busy = flight + handling_min
    if weights is not None:
        w_lin = np.asarray(weights, dtype=float)
        value = _Value(w_lin, np.zeros(n), 0.0, np.inf, np.array([0.0]))
    else:
        r = np.zeros(n) if reward is None else np.asarray(reward, dtype=float)
        w_lin = reward_weight * r / horizon + delay_weight
        lo, hi = arrive
        clipped = reward_weight > 0 and bool(np.any(r > 0)) and hi + busy.sum() > horizon
        grid = np.array([lo])
        if clipped:
            grid = _kink_grid(flight, handling_min, horizon, lo, hi)
        value = _Value(w_lin, reward_weight * r, delay_weight, horizon if clipped else np.inf, grid)
    if n == 0:
        return [make_schedule(flight, handling_min, (), w_lin)], True
    drones = max(1, drones)
    exact = count_partitions(n, drones) <= max_partitions
    if np.isfinite(value.horizon) and (n > MAX_CLIPPED_JOBS or not exact):
        exact = False  # too large for exact clipped comparison: linear Smith orders only
        value = dataclasses.replace(value, horizon=np.inf, grid=np.array([0.0]))
    parts: Iterator[list[list[int]]] | list[list[list[int]]]
    parts = set_partitions(n, drones) if exact else _heuristic_partitions(busy, drones, w_lin)
    cache: dict[tuple[int, ...], tuple[list[tuple[int, ...]], bool]] = {}
    items: list[Queues] = []
    for part in parts:
        choices = []
        for block in part:
            key = tuple(block)
            if key not in cache:
                cache[key] = _block_orders(key, busy, handling_min, value)
            orders, ok = cache[key]
            exact = exact and ok
            choices.append(orders)
        for combo in itertools.product(*choices):
            items.append(tuple(combo) + ((),) * (drones - len(combo)))
        if len(items) * n * len(value.grid) > MAX_VALUE_WORK:
            exact = False  # keep what we have: heuristic from here on
            break
    out = [make_schedule(flight, handling_min, q, w_lin) for q in items]
    vals = value.total(np.array([s.offsets for s in out]))
    keep = _nondominated([s.duration for s in out], vals, same_duration)
    return sorted((out[i] for i in keep), key=lambda s: (s.duration, s.weighted_offsets)), exact


@dataclass(frozen=True)
class _Value:
    """Per-job value functions sampled at arrival times ``grid``."""

    w_lin: np.ndarray
    reward: np.ndarray
    delay: float
    horizon: float
    grid: np.ndarray

    def total(self, offsets: np.ndarray) -> np.ndarray:
        """Stop value at each grid arrival time; rows of ``offsets`` give several."""
        if not np.isfinite(self.horizon):
            lin = -(np.asarray(offsets) @ self.w_lin)
            return np.multiply.outer(lin, np.ones(len(self.grid)))
        c = np.asarray(offsets)[..., None] + self.grid  # (..., n, G)
        gain = self.reward[:, None] * np.maximum(0.0, 1.0 - c / self.horizon)
        return np.asarray((gain - self.delay * c).sum(axis=-2))


def _kink_grid(flight: np.ndarray, h: float, horizon: float, lo: float, hi: float) -> np.ndarray:
    """Arrival times where some delivery of some schedule reaches the horizon."""
    busy = flight + h
    n = len(flight)
    points = [lo, hi]
    if n <= MAX_CLIPPED_JOBS:
        sums = np.zeros(1)
        for b in busy:
            sums = np.concatenate([sums, sums + b])
        sums = np.unique(np.round(sums, 12))
        for k in range(n):
            kinks = horizon - (sums + h + flight[k] / 2.0)
            points.extend(kinks[(kinks > lo) & (kinks < hi)].tolist())
    return np.unique(np.array(points))


def _block_orders(
    block: tuple[int, ...], busy: np.ndarray, h: float, value: _Value
) -> tuple[list[tuple[int, ...]], bool]:
    """Orders of one drone's queue that are not dominated (Smith order when linear)."""
    smith = tuple(_smith(block, busy, value.w_lin))
    if not np.isfinite(value.horizon) or len(block) <= 1:
        return [smith], True
    m = len(block)
    n_orders = int(np.prod(np.arange(1, m + 1)))
    if n_orders * m * len(value.grid) > MAX_ORDER_WORK:
        return [smith, tuple(reversed(smith))], False
    perms = list(itertools.permutations(block))
    idx = np.array(perms)
    b = busy[idx]
    starts = np.cumsum(b, axis=1) - b
    off = starts + h + (b - h) / 2.0
    c = off[:, :, None] + value.grid  # (orders, m, G)
    r = value.reward[idx][:, :, None]
    vals = (r * np.maximum(0.0, 1.0 - c / value.horizon) - value.delay * c).sum(axis=1)
    keep = _nondominated([0.0] * len(perms), vals, True)
    return [perms[i] for i in keep], True


def _nondominated(durations: Floats, vals: np.ndarray, same_duration: bool) -> list[int]:
    """Indices of rows not dominated: shorter-or-equal (or equal) duration, >= values."""
    dur = np.round(np.asarray(durations, dtype=float), 9)
    vals = np.asarray(vals, dtype=float).reshape(len(dur), -1)
    total = vals.sum(axis=1)
    order = sorted(range(len(dur)), key=lambda i: (float(dur[i]), -float(total[i]), i))
    kept: list[int] = []
    if vals.shape[1] == 1:  # one value per schedule: a sweep
        best = -np.inf
        last = None
        for i in order:
            v = float(vals[i, 0])
            tol = 1e-11 * max(1.0, abs(v))
            if same_duration:
                if dur[i] != last:
                    kept.append(i)
                    last = dur[i]
            elif v > best + tol:
                kept.append(i)
                best = v
        return kept
    for i in order:
        tol = 1e-11 * max(1.0, float(np.abs(vals[i]).max()))
        rows = [j for j in kept if not same_duration or dur[j] == dur[i]]
        if rows and bool(np.any(np.all(vals[rows] >= vals[i] - tol, axis=1))):
            continue
        kept.append(i)
    return kept


def _heuristic_partitions(busy: np.ndarray, drones: int, w: np.ndarray) -> list[list[list[int]]]:
    """LPT's split, one-job moves of it, the shortest split found and trade-offs from it.

    LPT and its moves keep the default schedule among the candidates; the shortest split
    (:func:`~planner.planning.partition.min_makespan_partition`) and the trade-off splits
    are what a stop early in a route (short) or late in it (early deliveries) wants.
    Duplicates are dropped, first occurrence kept, so the list is deterministic.
    """
    base = [list(q) for q in lpt_schedule(busy, drones, w)]
    out = [[q for q in base if q]]
    for src in range(drones):
        for k in base[src]:
            for dst in range(drones):
                if dst != src:
                    moved = [list(q) for q in base]
                    moved[src].remove(k)
                    moved[dst].append(k)
                    out.append([q for q in moved if q])
    b, wl = busy.tolist(), w.tolist()
    short = min_makespan_partition(b, drones)
    out += [short, *tradeoff_partitions(b, drones, wl, short)]
    seen: set[tuple[tuple[int, ...], ...]] = set()
    unique = []
    for part in out:
        key = tuple(map(tuple, canonical(part)))
        if key not in seen:
            seen.add(key)
            unique.append(part)
    return unique
