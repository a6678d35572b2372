"""UCT over the perturbation choices of iterated local search (``-m mcts``'s default design).

An ILS round perturbs the current plan, runs the local search from the touched stops and
accepts or rejects the result. The heuristic draws every choice of the perturbation at
random. Here each round's choices are a path in a small tree, decided by UCT:

1. *kind*: ``near`` (each segment goes next to one of its stop's nearest parking points),
   ``far`` (next to a random stop) or ``bridge`` (near relocations, then a double bridge
   on the chosen truck's route);
2. *strength*: how many segments move, ``1 .. 1 + min(4, n // 8)`` as in the heuristic;
3. *truck*: whose route the moved segments come from;
4. *part*: which part of that route (the first, middle or last third by position): an
   early stop delays every later delivery, a late one may already be past the horizon.

The move set, the local search and the acceptance rule are the heuristic's; only the
draw of these four choices differs. The reward of a path is the round's gain over the
current plan per move its local search priced (0 when it got worse; moves, not seconds,
so that a run with an iteration budget stays deterministic), normalised by the largest
gain rate seen, so UCT learns which perturbations pay for the time they take. Each
node's mean discounts old rewards (``discount`` per visit) because the payoff of a
perturbation fades as the plan improves. The remaining randomness (which stop, segment
length, target) is drawn as in :func:`planner.routing.search.perturb`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from planner.model.tolerances import SEARCH_BALANCE_EPS_MIN
from planner.planning.plan_data import PlanData
from planner.routing.budget import TimeBudget, out_of_time
from planner.routing.moves import relocate
from planner.routing.search import accepts, changed_stops, is_new_best, local_search, locate
from planner.routing.state import RouteState

#: The perturbation kinds, the first level of the tree.
KINDS = ("near", "far", "bridge")
#: Parts of a route (by position) the segments may come from.
PARTS = 3
#: Shortest route a double bridge is applied to (as in the heuristic).
BRIDGE_MIN_STOPS = 8
#: Probability that a moved segment is reversed (as in the heuristic).
REVERSE_PROB = 0.3
#: Moves a round costs besides its local search's priced moves (the perturbation itself).
MOVE_COST_OFFSET = 100


@dataclass(frozen=True)
class Choice:
    """One round's perturbation: kind, number of segments, source truck and route part."""

    kind: str
    strength: int
    truck: int
    part: int


@dataclass
class ChoiceNode:
    """Visit count, discounted reward sum and weight, and children by option index."""

    visits: int = 0
    total: float = 0.0
    weight: float = 0.0
    children: dict[int, ChoiceNode] = field(default_factory=dict)

    def mean(self) -> float:
        return self.total / self.weight if self.weight > 0 else 0.0


class PerturbTree:
    """UCT over :class:`Choice` paths (see the module docstring).

    Parameters
    ----------
    n_trucks, n_parking
        The plan's size: the options of the ``truck`` and ``strength`` levels.
    exploration
        UCT's constant on rewards in ``[0, 1]``.
    discount
        Factor applied to a node's reward sum and weight before each new reward.
    """

    def __init__(
        self, n_trucks: int, n_parking: int, *, exploration: float, discount: float
    ) -> None:
        self.levels: list[list[int]] = [
            list(range(len(KINDS))),
            list(range(1, 2 + min(4, n_parking // 8))),
            list(range(n_trucks)),
            list(range(PARTS)),
        ]
        self.exploration = exploration
        self.discount = discount
        self.root = ChoiceNode()
        self.scale = 0.0
        self.nodes = 1

    def choose(self, rng: np.random.Generator) -> tuple[Choice, list[ChoiceNode]]:
        """A choice path by UCT: untried options first (in random order), then the best
        upper bound; returns the choice and the nodes to back its reward up to."""
        node = self.root
        path = [node]
        picks: list[int] = []
        for options in self.levels:
            untried = [i for i in range(len(options)) if i not in node.children]
            if untried:
                i = untried[int(rng.integers(len(untried)))]
                node.children[i] = ChoiceNode()
                self.nodes += 1
            else:
                log_n = math.log(max(node.visits, 1))
                c = self.exploration
                i = max(
                    node.children,
                    key=lambda k: (
                        node.children[k].mean()
                        + c * math.sqrt(log_n / max(node.children[k].visits, 1))
                    ),
                )
            node = node.children[i]
            path.append(node)
            picks.append(options[i])
        kind, strength, truck, part = picks
        return Choice(KINDS[kind], strength, truck, part), path

    def backup(self, path: Sequence[ChoiceNode], gain_rate: float) -> float:
        """Back up a round's gain per priced move; returns the normalised reward."""
        rate = max(0.0, gain_rate)
        self.scale = max(self.scale, rate)
        reward = rate / self.scale if self.scale > 0 else 0.0
        for node in path:
            node.visits += 1
            node.total = self.discount * node.total + reward
            node.weight = self.discount * node.weight + 1.0
        return reward


def perturb_choice(
    state: RouteState, neighbours: list[list[int]], rng: np.random.Generator, choice: Choice
) -> set[int]:
    """Apply ``choice`` to ``state``; returns the stops whose neighbours changed.

    The moves are the heuristic's (segment relocations of 1–3 stops, a double bridge);
    a stop is drawn from the chosen part of the chosen truck's route, or from all stops
    when that route is empty.
    """
    before = state.stops()
    n_stops = sum(len(r) for r in before)
    if n_stops < 2:
        return set()
    where = locate(state)
    for _ in range(choice.strength):
        u = _source_stop(state, rng, choice, n_stops)
        ru, i = where[u]
        n = len(state.routes[ru].stops)
        length = int(rng.integers(1, min(3, n - i) + 1))
        near = neighbours[u]
        if choice.kind != "far" and near:
            w = near[int(rng.integers(len(near)))]
        else:
            w = int(rng.integers(n_stops))
        rw, j = where[w]
        k = j + int(rng.integers(2))
        if ru == rw and i <= k <= i + length:
            continue
        m = len(state.routes[rw].stops)
        state.apply(relocate(ru, i, length, n, rw, k, m, bool(rng.random() < REVERSE_PROB)))
        where = locate(state)
    if choice.kind == "bridge":
        _double_bridge(state, rng, choice.truck)
    touched: set[int] = set()
    for v, old in enumerate(before):
        touched |= changed_stops(old, state.routes[v].stops)
    return touched


def _source_stop(state: RouteState, rng: np.random.Generator, choice: Choice, n_stops: int) -> int:
    """A stop from the chosen part of the chosen truck's route (any stop if it is empty)."""
    route = state.routes[choice.truck].stops
    if not route:
        return int(rng.integers(n_stops))
    lo = choice.part * len(route) // PARTS
    hi = max(lo + 1, (choice.part + 1) * len(route) // PARTS)
    return route[int(rng.integers(lo, hi))]


def _double_bridge(state: RouteState, rng: np.random.Generator, truck: int) -> None:
    """The heuristic's double bridge on ``truck``'s route, or on a random long route."""
    v = truck
    if len(state.routes[v].stops) < BRIDGE_MIN_STOPS:
        long_routes = [t for t, c in enumerate(state.routes) if len(c.stops) >= BRIDGE_MIN_STOPS]
        if not long_routes:
            return
        v = long_routes[int(rng.integers(len(long_routes)))]
    n = len(state.routes[v].stops)
    a, b, c = sorted(int(x) for x in rng.choice(np.arange(1, n), size=3, replace=False))
    state.apply(((v, ((v, 0, a, False), (v, b, c, False), (v, a, b, False), (v, c, n, False))),))


@dataclass
class WalkStats:
    """What :func:`tree_guided_ils` did: rounds, priced moves, tree size, the curve."""

    rounds: int = 0
    priced: int = 0
    nodes: int = 0
    history: list[tuple[float, float]] = field(default_factory=list)
    kinds: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class WalkClock:
    """The loop's view of time: stop test, elapsed seconds, share of the budget used."""

    budget: TimeBudget | None
    elapsed: Callable[[], float]
    progress: Callable[[], float]


def tree_guided_ils(
    data: PlanData,
    routes: Sequence[Sequence[int]],
    rng: np.random.Generator,
    tree: PerturbTree,
    neighbours: list[list[int]],
    *,
    clock: WalkClock,
    accept_fraction: float,
    max_iterations: int | None = None,
    stats: WalkStats | None = None,
    on_best: Callable[[float, list[list[int]]], None] | None = None,
    on_round: Callable[[int], None] | None = None,
) -> tuple[float, bool, list[list[int]]]:
    """The heuristic's ILS loop with each perturbation chosen by ``tree``.

    Best ``(score, balanced, routes)``. The acceptance rule is the heuristic's: a
    balanced result within ``accept_fraction * |best| * (1 - progress)`` of the current
    plan replaces it (progress: rounds / ``max_iterations`` when given, else the clock's).
    """
    stats = stats if stats is not None else WalkStats()
    budget = clock.budget
    state = RouteState(data, routes)
    stats.priced += local_search(state, neighbours, rng, budget=budget)
    cur_s, cur_v, cur = state.score(), state.violation(), state.stops()
    best_s, best_v, best = cur_s, cur_v, [list(r) for r in cur]
    stats.history.append((clock.elapsed(), best_s))
    rounds = 0
    while data.n_parking >= 2 and not out_of_time(budget):
        if max_iterations is not None and rounds >= max_iterations:
            break
        rounds += 1
        if on_round is not None:
            on_round(stats.rounds + rounds)
        progress = rounds / max_iterations if max_iterations else clock.progress()
        choice, path = tree.choose(rng)
        stats.kinds[choice.kind] = stats.kinds.get(choice.kind, 0) + 1
        touched = perturb_choice(state, neighbours, rng, choice)
        priced = local_search(state, neighbours, rng, budget=budget, active=touched)
        stats.priced += priced
        s, v = state.score(), state.violation()
        balanced = v <= SEARCH_BALANCE_EPS_MIN
        gain = s - cur_s if balanced else 0.0
        tree.backup(path, gain / (priced + MOVE_COST_OFFSET))
        if is_new_best(s, v, best_s, best_v):
            best_s, best_v, best = s, v, state.stops()
            stats.history.append((clock.elapsed(), best_s))
            if on_best is not None:
                on_best(best_s, best)
        threshold = accept_fraction * abs(best_s) * max(0.0, 1.0 - progress)
        if accepts(s, v, cur_s, cur_v, threshold):
            cur_s, cur_v, cur = s, v, state.stops()
        else:
            state.set_routes(cur)
    stats.rounds += rounds
    stats.nodes = tree.nodes
    return best_s, best_v <= SEARCH_BALANCE_EPS_MIN, best
