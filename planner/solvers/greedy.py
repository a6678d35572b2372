"""The pure-heuristic baseline: sweep split, nearest-neighbour routes, LPT stops, repair.

1. Parking points are sorted by angle around the trucks' mean start and cut into
   one contiguous sector per truck, sized so that each sector's work (stop time
   plus a round trip from the depot) is about equal. Several sweep start angles are
   tried (the seed rotates the set); the best plan by score is kept.
2. Each truck visits its sector in nearest-neighbour order from its start.
3. Each stop's sorties are scheduled by LPT with weighted-shortest-first queues.
4. While the time-balance constraint is broken, the stop whose move from the
   longest route to the shortest (cheapest insertion) most reduces the imbalance
   is moved.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.evaluation.objective import is_balanced
from planner.model.instance import Instance
from planner.planning.plan_data import PlanData, build_solution, plan_data, plan_objective
from planner.solvers.budget import Budget
from planner.solvers.params import at_least, parse_params
from planner.solvers.result import SolveResult, make_result

#: How many sweep start angles are tried.
SWEEP_STARTS = 12


@dataclass(frozen=True)
class GreedyParams:
    """Parameters of :func:`solve_greedy`.

    Attributes
    ----------
    sweep_starts
        Sweep start angles tried (at most one per parking point); at least 1.
    """

    sweep_starts: int = SWEEP_STARTS

    def __post_init__(self) -> None:
        at_least("sweep_starts", self.sweep_starts, 1)


def solve_greedy(
    instance: Instance,
    *,
    time_limit: float = 10.0,
    seed: int = 0,
    params: Mapping[str, Any] | GreedyParams | None = None,
) -> SolveResult:
    """Greedy plan; deterministic for a seed (see :class:`GreedyParams`).

    The first sweep start is always completed, so the time limit never leaves it without
    a plan; later starts are tried while time is left.
    """
    opts = parse_params(GreedyParams, params, "greedy")
    budget = Budget(time_limit)
    data = plan_data(instance)
    best: tuple[tuple[bool, float], list[list[int]]] | None = None
    for routes in _candidates(data, opts.sweep_starts, seed):
        if best is not None and budget.done():
            break
        repaired = repair_balance(data, routes)
        score, balanced = plan_objective(data, repaired)
        key = (balanced, score)
        if best is None or key > best[0]:
            best = (key, repaired)
    assert best is not None
    (_, score), routes = best
    solution = build_solution(data, routes, method="greedy")
    return make_result(
        instance, solution, method="greedy", seed=seed, started=budget, claimed_score=score
    )


def _candidates(data: PlanData, starts: int, seed: int) -> list[list[list[int]]]:
    n = data.n_parking
    if n == 0 or data.n_trucks == 1:
        return [
            [
                nearest_neighbour(data, v, list(range(n))) if v == 0 else []
                for v in range(data.n_trucks)
            ]
        ]
    pp = np.array([p.xy for p in data.instance.parking_points])
    centre = np.mean([t.start for t in data.instance.trucks], axis=0)
    angle = np.arctan2(pp[:, 1] - centre[1], pp[:, 0] - centre[0])
    order = [int(i) for i in np.lexsort((np.arange(n), angle))]
    work = np.array([_stop_work(data, p) for p in range(n)]) + 2 * data.from_start.mean(axis=0)
    k = min(starts, n)
    offset = int(np.random.default_rng(seed).integers(n)) if seed else 0
    shifts = sorted({(offset + round(i * n / k)) % n for i in range(k)})
    out = []
    for shift in shifts:
        seq = order[shift:] + order[:shift]
        sectors = _split(seq, work, data.n_trucks)
        out.append([nearest_neighbour(data, v, sec) for v, sec in enumerate(sectors)])
    return out


def _stop_work(data: PlanData, p: int) -> float:
    return float(data.default_schedule(0, p)[1])


def _split(seq: list[int], work: np.ndarray, parts: int) -> list[list[int]]:
    """Cut ``seq`` into ``parts`` contiguous pieces of about equal total work."""
    total = float(work[seq].sum())
    out: list[list[int]] = [[] for _ in range(parts)]
    acc = 0.0
    for p in seq:
        part = min(int(acc / total * parts), parts - 1) if total > 0 else 0
        out[part].append(p)
        acc += float(work[p])
    return out


def nearest_neighbour(data: PlanData, truck: int, stops: list[int]) -> list[int]:
    """Order ``stops`` by repeatedly driving to the nearest unvisited one."""
    left = list(stops)
    route: list[int] = []
    dist = data.from_start[truck]
    while left:
        j = min(range(len(left)), key=lambda i: (float(dist[left[i]]), left[i]))
        p = left.pop(j)
        route.append(p)
        dist = data.travel[p]
    return route


def repair_balance(
    data: PlanData, routes: list[list[int]], max_moves: int | None = None
) -> list[list[int]]:
    """Move stops from the longest to the shortest route while that narrows the gap."""
    tol = data.instance.balance_tolerance
    routes = [list(r) for r in routes]
    if tol is None or data.n_trucks < 2:
        return routes
    times = [data.route_time(v, r) for v, r in enumerate(routes)]
    for _ in range(max_moves or 4 * data.n_parking + 4):
        long, short = int(np.argmax(times)), int(np.argmin(times))
        if is_balanced(times[long], times[short], tol):
            break
        move = _best_move(data, routes, times, long, short)
        if move is None:
            break
        i, pos, t_long, t_short = move
        p = routes[long].pop(i)
        routes[short].insert(pos, p)
        times[long], times[short] = t_long, t_short
    return routes


def _best_move(
    data: PlanData, routes: list[list[int]], times: list[float], long: int, short: int
) -> tuple[int, int, float, float] | None:
    """The stop move long -> short (cheapest insertion) minimising the larger of the two."""
    current = max(times[long], times[short])
    best: tuple[float, int, int, float, float] | None = None
    src, dst = routes[long], routes[short]
    for i, p in enumerate(src):
        rest = src[:i] + src[i + 1 :]
        t_long = data.route_time(long, rest)
        if t_long >= current:
            continue
        dur = data.default_schedule(short, p)[1]
        prev = np.array([-1, *dst])
        nxt = np.array([*dst, -1])
        before = np.where(prev < 0, data.from_start[short, p], data.travel[np.maximum(prev, 0), p])
        after = np.where(nxt < 0, data.to_end[short, p], data.travel[p, np.maximum(nxt, 0)])
        old = np.where(
            prev < 0,
            np.where(nxt < 0, data.start_end[short], data.from_start[short, np.maximum(nxt, 0)]),
            np.where(
                nxt < 0,
                data.to_end[short, np.maximum(prev, 0)],
                data.travel[np.maximum(prev, 0), np.maximum(nxt, 0)],
            ),
        )
        added = before + dur + after - old
        pos = int(np.argmin(added))
        t_short = times[short] + float(added[pos])
        worst = max(t_long, t_short)
        if worst < current - 1e-9 and (best is None or worst < best[0]):
            best = (worst, i, pos, t_long, t_short)
    return None if best is None else best[1:]
