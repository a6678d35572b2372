"""Granular first-improvement local search and perturbations on a :class:`RouteState`.

For every stop ``u`` and each of its ``k`` nearest parking points ``w`` the search tries:
moving the segment of 1–3 stops that starts at ``u`` before or after ``w`` (either
orientation; Or-opt and relocate, within or between trucks), swapping ``u`` and ``w``,
2-opt within a route and 2-opt* (tail exchange) between routes that make ``u`` and ``w``
neighbours, and moving ``u`` to the start of every route (this also fills empty ones).
The first move that improves the lexicographic key (balance excess, then score) is
applied. Stops whose neighbours changed are queued again (don't-look bits), so a
search after a small perturbation only revisits the affected part of the plan.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import numpy as np

from planner.model.tolerances import IMPROVE_EPS, SEARCH_BALANCE_EPS_MIN
from planner.planning.plan_data import PlanData
from planner.routing.budget import TimeBudget, out_of_time
from planner.routing.moves import exchange, relocate, two_opt, two_opt_star
from planner.routing.state import Changes, RouteState


def neighbour_lists(data: PlanData, k: int) -> list[list[int]]:
    """The ``k`` nearest other parking points of each (symmetrised truck minutes)."""
    n = data.n_parking
    if n <= 1:
        return [[] for _ in range(n)]
    d = data.travel + data.travel.T
    np.fill_diagonal(d, np.inf)
    k = min(k, n - 1)
    order = np.argsort(d, axis=1, kind="stable")[:, :k]
    return [[int(x) for x in row] for row in order]


def improves(s_new: float, v_new: float, s_cur: float, v_cur: float) -> bool:
    """Lexicographic improvement: less balance excess, then a higher score."""
    pn = v_new if v_new > SEARCH_BALANCE_EPS_MIN else 0.0
    pc = v_cur if v_cur > SEARCH_BALANCE_EPS_MIN else 0.0
    if pn < pc - 1e-9:
        return True
    if pn > pc + 1e-9:
        return False
    return s_new > s_cur + IMPROVE_EPS


def is_new_best(s: float, v: float, best_s: float, best_v: float) -> bool:
    """The ILS's record rule (heuristic and MCTS): a balanced plan beats an unbalanced
    best, and a balanced best only by scoring more."""
    balanced = v <= SEARCH_BALANCE_EPS_MIN
    return balanced and (best_v > SEARCH_BALANCE_EPS_MIN or s > best_s + 1e-9)


def accepts(s: float, v: float, cur_s: float, cur_v: float, threshold: float) -> bool:
    """The ILS's acceptance rule (heuristic and MCTS): a balanced plan within ``threshold``
    of the current one, or while the current one is unbalanced, a less unbalanced plan."""
    balanced = v <= SEARCH_BALANCE_EPS_MIN
    return (balanced and s >= cur_s - threshold) or (cur_v > SEARCH_BALANCE_EPS_MIN and v < cur_v)


def locate(state: RouteState) -> dict[int, tuple[int, int]]:
    """``stop -> (truck, position)`` of the current plan."""
    return {p: (v, i) for v, c in enumerate(state.routes) for i, p in enumerate(c.stops)}


def candidate_moves(
    state: RouteState, where: dict[int, tuple[int, int]], u: int, near: Iterable[int]
) -> Iterator[Changes]:
    """Every granular move of stop ``u`` (see the module docstring)."""
    ru, i = where[u]
    n = len(state.routes[ru].stops)
    for w in near:
        rw, j = where[w]
        m = len(state.routes[rw].stops)
        for length in (1, 2, 3):
            if i + length > n:
                break
            if ru == rw and i <= j < i + length:
                continue
            for k in (j, j + 1):
                if ru == rw and i <= k <= i + length:
                    continue
                yield relocate(ru, i, length, n, rw, k, m)
                if length > 1:
                    yield relocate(ru, i, length, n, rw, k, m, True)
        if ru == rw:
            a, b = (i, j) if i < j else (j, i)
            yield exchange(ru, a, 1, n, ru, b, 1, n)
            yield two_opt(ru, a + 1, b + 1, n)
            if b - a > 1:
                yield two_opt(ru, a, b, n)
        else:
            yield exchange(ru, i, 1, n, rw, j, 1, m)
            yield two_opt_star(ru, i + 1, n, rw, j + 1, m)
            yield two_opt_star(ru, i + 1, n, rw, j, m)
    for rv, c in enumerate(state.routes):
        if rv != ru or i > 0:
            yield relocate(ru, i, 1, n, rv, 0, len(c.stops))


def changed_stops(old: list[int], new: list[int]) -> set[int]:
    """Stops of ``new`` whose predecessor or successor differs from ``old``."""

    def links(route: list[int]) -> dict[int, tuple[int, int]]:
        ext = [-1, *route, -1]
        return {p: (ext[i], ext[i + 2]) for i, p in enumerate(route)}

    before = links(old)
    return {p for p, nb in links(new).items() if before.get(p) != nb}


def local_search(
    state: RouteState,
    neighbours: list[list[int]],
    rng: np.random.Generator,
    *,
    budget: TimeBudget | None = None,
    active: Iterable[int] | None = None,
) -> int:
    """Improve ``state`` in place until no granular move helps or ``budget`` runs out
    (checked before each stop, so one stop's moves are always priced through); returns
    the number of moves priced."""
    where = locate(state)
    pending = list(range(len(where))) if active is None else sorted(set(active))
    rng.shuffle(pending)
    queued = set(pending)
    score, viol = state.score(), state.violation()
    priced = 0
    while pending:
        if out_of_time(budget):
            break
        u = pending.pop()
        queued.discard(u)
        for changes in candidate_moves(state, where, u, neighbours[u]):
            s, v = state.price(changes)
            priced += 1
            if not improves(s, v, score, viol):
                continue
            old = {t: list(state.routes[t].stops) for t, _ in changes}
            state.apply(changes)
            score, viol = s, v
            for t, _ in changes:
                new = state.routes[t].stops
                for pos, p in enumerate(new):
                    where[p] = (t, pos)
                for p in changed_stops(old[t], new) | {u}:
                    if p not in queued:
                        queued.add(p)
                        pending.insert(int(rng.integers(len(pending) + 1)), p)
            break
    return priced


def perturb(
    state: RouteState, neighbours: list[list[int]], rng: np.random.Generator, strength: int
) -> set[int]:
    """Random segment relocations near random stops (and sometimes a double bridge).

    Returns the stops whose neighbours changed (to seed the next local search).
    """
    touched: set[int] = set()
    before = state.stops()
    n_stops = sum(len(r) for r in before)
    if n_stops < 2:
        return touched
    where = locate(state)
    for _ in range(strength):
        u = int(rng.integers(n_stops))
        ru, i = where[u]
        n = len(state.routes[ru].stops)
        length = int(rng.integers(1, min(3, n - i) + 1))
        near = neighbours[u]
        w = (
            near[int(rng.integers(len(near)))]
            if near and rng.random() < 0.8
            else int(rng.integers(n_stops))
        )
        rw, j = where[w]
        k = j + int(rng.integers(2))
        if ru == rw and i <= k <= i + length:
            continue
        state.apply(
            relocate(ru, i, length, n, rw, k, len(state.routes[rw].stops), bool(rng.random() < 0.3))
        )
        where = locate(state)
    if rng.random() < 0.3:
        long_routes = [v for v, c in enumerate(state.routes) if len(c.stops) >= 8]
        if long_routes:
            v = long_routes[int(rng.integers(len(long_routes)))]
            n = len(state.routes[v].stops)
            a, b, c = sorted(int(x) for x in rng.choice(np.arange(1, n), size=3, replace=False))
            state.apply(
                ((v, ((v, 0, a, False), (v, b, c, False), (v, a, b, False), (v, c, n, False))),)
            )
    for v, old in enumerate(before):
        touched |= changed_stops(old, state.routes[v].stops)
    return touched
