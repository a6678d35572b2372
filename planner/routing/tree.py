"""The UCT tree of :mod:`planner.solvers.mcts`: construction, rollouts, polishing.

A node is a partial plan built by :class:`~planner.routing.construct.Builder` (the next
parking point goes to the open truck with the earliest clock). A node's actions are the
guide plan's next stop for that truck followed by the ``candidates`` best stops by
reward-per-minute ratio; progressive widening opens ``1 + widen * sqrt(visits)`` of
them. Selection is UCT on values normalised to ``[0, 1]`` by the min and max of the
recent backed-up scores (a node's value: the mean of its normalised mean and best).
A rollout completes the plan either *guided* (follow the incumbent, deviating to a
sampled stop with a small probability per step: a few random relocations) or *free*
(the softmax ratio policy throughout); every rollout is polished by local search
(from the stops it re-linked) and the polished score is backed up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.model.tolerances import SEARCH_BALANCE_EPS_MIN
from planner.planning.plan_data import PlanData
from planner.routing.budget import TimeBudget
from planner.routing.construct import Builder, actions_of
from planner.routing.search import changed_stops, local_search, neighbour_lists
from planner.routing.state import RouteState

#: Nearest parking points per stop in the polishing local search.
NEIGHBOURS = 12


@dataclass(frozen=True)
class TreeOptions:
    """The tree's knobs (see the module docstring); their defaults are MCTS's.

    :class:`planner.solvers.mcts.MctsParams` extends this class and checks the ranges:
    this one only carries the values.

    Attributes
    ----------
    candidates
        Stops ranked by reward-per-minute ratio among a node's actions.
    widen
        Progressive widening: a node opens ``1 + widen * sqrt(visits)`` actions.
    exploration
        UCT's exploration constant on values normalised to ``[0, 1]``.
    temperature
        Softmax temperature of the rollout policy (scaled by a random 0.5-1.5).
    deviations
        Expected deviations from the incumbent per guided rollout.
    guided_share
        Probability that a rollout follows the incumbent rather than the free policy.
    rollout_k
        Best-ratio stops the rollout policy samples among.
    """

    candidates: int = 6
    widen: float = 0.5
    exploration: float = 0.4
    temperature: float = 0.15
    deviations: float = 3.0
    guided_share: float = 0.5
    rollout_k: int = 5


class Node:
    """A tree node: visit statistics and its children by action."""

    __slots__ = ("actions", "best", "children", "total", "visits")

    def __init__(self) -> None:
        self.children: dict[int, Node] = {}
        self.actions: list[int] | None = None
        self.visits = 0
        self.total = 0.0
        self.best = -math.inf


class TreeSearch:
    """UCT over plan construction with polished rollouts (see the module docstring)."""

    def __init__(self, data: PlanData, rng: np.random.Generator, options: TreeOptions) -> None:
        self.data = data
        self.rng = rng
        self.options = options
        self.builder = Builder(data)
        self.near = neighbour_lists(data, NEIGHBOURS)
        self.state = RouteState(data, [[] for _ in range(data.n_trucks)])
        self.root = Node()
        self.recent: list[float] = []
        self.lo = 0.0
        self.hi = 0.0
        self.best_score = -math.inf
        self.best_routes: list[list[int]] = []
        self.polished = 0
        self.priced = 0
        self.nodes = 1
        self.penalty = 10.0 * (
            float(self.builder.weight.sum(axis=1).max()) + self.builder.w_makespan + 1e-6
        )

    def value_of(self, score: float, viol: float) -> float:
        return score - self.penalty * viol if viol > SEARCH_BALANCE_EPS_MIN else score

    def adopt(self, score: float, routes: list[list[int]]) -> None:
        """Make ``routes`` (found outside the tree) the incumbent and the rollout guide."""
        self._new_best(score, routes)

    def _new_best(self, score: float, routes: list[list[int]]) -> None:
        self.best_score, self.best_routes = score, [list(r) for r in routes]
        self.builder.set_guide(self.best_routes)

    def seed(self, routes: list[list[int]], score: float) -> None:
        """Insert the incumbent's action path and back its score up."""
        self._new_best(score, routes)
        path = [self.root]
        node = self.root
        for action in actions_of(self.builder, routes):
            self._expand_actions(node)
            assert node.actions is not None
            if action not in node.actions:
                node.actions.insert(0, action)
            node = node.children.setdefault(action, Node())
            self.builder.step(action)
            path.append(node)
        self.nodes += len(path) - 1
        self._backup(path, score)

    def _expand_actions(self, node: Node) -> None:
        if node.actions is not None:
            return
        acts = self.builder.candidates(self.options.candidates)
        nxt = self.builder.guided()
        if nxt != -2:
            acts = [nxt, *(a for a in acts if a != nxt)]
        node.actions = acts

    def _q(self, node: Node) -> float:
        span = self.hi - self.lo
        if node.visits == 0 or span <= 0:
            return 0.5
        mean = min(max((node.total / node.visits - self.lo) / span, 0.0), 1.0)
        best = min(max((node.best - self.lo) / span, 0.0), 1.0)
        return 0.5 * (mean + best)

    def _select(self, node: Node) -> Node:
        assert node.actions is not None
        allowed = min(len(node.actions), 1 + int(self.options.widen * math.sqrt(node.visits)))
        for action in node.actions[:allowed]:
            if action not in node.children:
                node.children[action] = Node()
                self.nodes += 1
                self.builder.step(action)
                return node.children[action]
        log_n = math.log(max(node.visits, 1))
        c = self.options.exploration
        best_action = max(
            node.actions[:allowed],
            key=lambda a: (
                self._q(node.children[a]) + c * math.sqrt(log_n / max(node.children[a].visits, 1))
            ),
        )
        self.builder.step(best_action)
        return node.children[best_action]

    def iterate(self, budget: TimeBudget | None = None) -> bool:
        """One selection–expansion–rollout–polish–backup pass; True on a new best.

        The polishing local search stops early when ``budget`` runs out."""
        self.builder.reset()
        node = self.root
        path = [node]
        while not self.builder.done:
            self._expand_actions(node)
            node = self._select(node)
            path.append(node)
            if node.visits == 0:
                break
        n = max(self.data.n_parking, 1)
        opts = self.options
        if self.rng.random() < opts.guided_share:
            deviate = min(1.0, opts.deviations / n * float(self.rng.uniform(0.3, 2.0)))
        else:
            deviate = 1.0
        temp = opts.temperature * float(self.rng.uniform(0.5, 1.5))
        self.builder.rollout(self.rng, temp, deviate, opts.rollout_k)
        score, viol, routes = self._polish([list(r) for r in self.builder.routes], budget)
        improved = viol <= SEARCH_BALANCE_EPS_MIN and score > self.best_score + 1e-9
        if improved:
            self._new_best(score, routes)
        self._backup(path, self.value_of(score, viol))
        return improved

    def _polish(
        self, routes: list[list[int]], budget: TimeBudget | None
    ) -> tuple[float, float, list[list[int]]]:
        """Local search from the rollout, starting at the stops it re-linked."""
        self.polished += 1
        active: set[int] = set()
        for v, route in enumerate(routes):
            active |= changed_stops(self.best_routes[v], route)
        self.state.set_routes(routes)
        self.priced += local_search(self.state, self.near, self.rng, budget=budget, active=active)
        return self.state.score(), self.state.violation(), self.state.stops()

    def _backup(self, path: list[Node], value: float) -> None:
        self.recent.append(value)
        if len(self.recent) > 256:
            del self.recent[:128]
        self.lo = min(self.recent)
        self.hi = max(max(self.recent), self.best_score)
        for node in path:
            node.visits += 1
            node.total += value
            node.best = max(node.best, value)
