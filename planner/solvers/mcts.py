"""Monte Carlo tree search over route construction (``-m mcts``), with polished rollouts.

The budget is split. First a warm start: the heuristic's iterated local search (and, on
small instances, the MIP when it is available), time-limited. Then UCT over the
construction of :mod:`planner.routing.construct`: a node is a partial plan, an action
appends a parking point to the open truck with the earliest clock. The warm start's
action sequence seeds the tree and is the first rollout. A node's children are its
``k`` best candidates by reward-per-minute ratio, opened by progressive widening
(``1 + widen * sqrt(visits)`` children). Leaves are completed by the softmax ratio
policy; rollout values are normalised to ``[0, 1]`` by the running min and max of the
scores seen, and a node's value is the mean of its normalised mean and best. Every
rollout that beats the incumbent, or ranks in the top ``polish_fraction`` of the recent
rollouts, is polished by local search; a polished plan that comes within
``elite_gap`` of the incumbent gets a short iterated local search. Backed-up values
are the polished scores. The result is never worse than the warm start.

Deterministic for a seed when ``params['max_iterations']`` (MCTS iterations) is given:
the warm start then runs ``params['warm_iterations']`` ILS rounds instead of a time share.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from planner.instance import Instance
from planner.plan import PlanData, build_solution
from planner.result import SolveResult, make_result
from planner.routing.construct import Builder, actions_of
from planner.routing.search import FEASIBLE_EPS, changed_stops, local_search, neighbour_lists
from planner.routing.state import RouteState
from planner.solvers.greedy import solve_greedy
from planner.solvers.local_search import NEIGHBOURS, IlsStats, iterated_local_search, routes_of

DEFAULTS: dict[str, float] = {
    "warm_fraction": 0.3,
    "candidates": 6,
    "widen": 0.5,
    "exploration": 0.4,
    "temperature": 0.15,
    "deviations": 3.0,
    "guided_share": 0.5,
    "tree_fraction": 0.35,
    "rollout_k": 5,
    "warm_iterations": 50,
    "mip_max_parking": 8,
}


class Node:
    """A tree node: visit statistics and its children by action."""

    __slots__ = ("actions", "best", "children", "total", "visits")

    def __init__(self) -> None:
        self.children: dict[int, Node] = {}
        self.actions: list[int] | None = None
        self.visits = 0
        self.total = 0.0
        self.best = -math.inf


class _Search:
    def __init__(self, data: PlanData, rng: np.random.Generator, opts: dict[str, float]) -> None:
        self.data = data
        self.rng = rng
        self.opts = opts
        self.builder = Builder(data)
        self.near = neighbour_lists(data, NEIGHBOURS)
        self.state = RouteState(data, [[] for _ in range(data.n_trucks)])
        self.root = Node()
        self.recent: list[float] = []
        self.lo = 0.0
        self.hi = 0.0
        self.best_score = -math.inf
        self.best_routes: list[list[int]] = []
        self.cur_score = -math.inf
        self.cur_routes: list[list[int]] = []
        self.polished = 0
        self.priced = 0
        self.nodes = 1
        self.penalty = 10.0 * (
            float(self.builder.weight.sum(axis=1).max()) + self.builder.w_makespan + 1e-6
        )

    def value_of(self, score: float, viol: float) -> float:
        return score - self.penalty * viol if viol > FEASIBLE_EPS else score

    def _new_best(self, score: float, routes: list[list[int]]) -> None:
        self.best_score, self.best_routes = score, [list(r) for r in routes]
        self._new_current(score, routes)

    def _new_current(self, score: float, routes: list[list[int]]) -> None:
        self.cur_score, self.cur_routes = score, [list(r) for r in routes]
        self.builder.set_guide(self.cur_routes)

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
        acts = self.builder.candidates(int(self.opts["candidates"]))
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
        allowed = min(len(node.actions), 1 + int(self.opts["widen"] * math.sqrt(node.visits)))
        for action in node.actions[:allowed]:
            if action not in node.children:
                node.children[action] = Node()
                self.nodes += 1
                self.builder.step(action)
                return node.children[action]
        log_n = math.log(max(node.visits, 1))
        c = self.opts["exploration"]
        best_action = max(
            node.actions[:allowed],
            key=lambda a: (
                self._q(node.children[a]) + c * math.sqrt(log_n / max(node.children[a].visits, 1))
            ),
        )
        self.builder.step(best_action)
        return node.children[best_action]

    def iterate(self, deadline: float) -> bool:
        """One selection–expansion–rollout–polish–backup pass; True on a new best."""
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
        if self.rng.random() < self.opts["guided_share"]:
            deviate = min(1.0, self.opts["deviations"] / n * float(self.rng.uniform(0.3, 2.0)))
        else:
            deviate = 1.0
        temp = self.opts["temperature"] * float(self.rng.uniform(0.5, 1.5))
        self.builder.rollout(self.rng, temp, deviate, int(self.opts["rollout_k"]))
        score, viol, routes = self._polish([list(r) for r in self.builder.routes], deadline)
        improved = viol <= FEASIBLE_EPS and score > self.best_score + 1e-9
        if improved:
            self._new_best(score, routes)
        self._backup(path, self.value_of(score, viol))
        return improved

    def _polish(
        self, routes: list[list[int]], deadline: float
    ) -> tuple[float, float, list[list[int]]]:
        """Local search from the rollout, starting at the stops it re-linked."""
        self.polished += 1
        active: set[int] = set()
        for v, route in enumerate(routes):
            active |= changed_stops(self.cur_routes[v], route)
        self.state.set_routes(routes)
        self.priced += local_search(
            self.state, self.near, self.rng, deadline=deadline, active=active
        )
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


def solve_mcts(
    instance: Instance,
    *,
    time_limit: float = 10.0,
    seed: int = 0,
    params: Mapping[str, Any] | None = None,
) -> SolveResult:
    """Warm start, then UCT with polished rollouts (see the module docstring)."""
    started = time.perf_counter()
    params = dict(params or {})
    opts = {k: float(params.get(k, v)) for k, v in DEFAULTS.items()}
    data = instance.planning
    deadline = started + 0.97 * time_limit
    max_iter = params.get("max_iterations")
    rng = np.random.default_rng(seed)
    history: list[tuple[float, float]] = []
    warm_s, warm_routes, warm_info = _warm_start(
        instance, data, rng, started, deadline, opts, max_iter, history
    )
    search = _Search(data, rng, opts)
    search.seed(warm_routes, warm_s)
    iterations = 0
    tree_deadline = deadline
    if max_iter is None:
        tree_deadline = time.perf_counter() + opts["tree_fraction"] / max(
            1e-9, 1.0 - opts["warm_fraction"]
        ) * (deadline - time.perf_counter())
    while data.n_parking > 1:
        if max_iter is not None and iterations >= int(max_iter):
            break
        if time.perf_counter() > tree_deadline:
            break
        iterations += 1
        if search.iterate(tree_deadline):
            history.append((time.perf_counter() - started, search.best_score))
    # Intensify: iterated local search from the best plan of the tree phase.
    stats = IlsStats()
    final_s, ok, final = iterated_local_search(
        data,
        search.best_routes,
        rng,
        deadline=deadline,
        max_iterations=None if max_iter is None else int(opts["warm_iterations"]),
        started=started,
        stats=stats,
        neighbours=search.near,
    )
    if ok and final_s > search.best_score + 1e-9:
        search.best_score, search.best_routes = final_s, final
        best_so_far = max((h[1] for h in history), default=-math.inf)
        history.extend(h for h in stats.history if h[1] > best_so_far + 1e-9)
    score, routes = search.best_score, search.best_routes
    if score < warm_s:
        score, routes = warm_s, warm_routes
    solution = build_solution(data, routes, method="mcts")
    info = {
        **warm_info,
        "polished": search.polished,
        "tree_nodes": search.nodes,
        "moves_priced": search.priced,
    }
    return make_result(
        instance,
        solution,
        method="mcts",
        seed=seed,
        started=started,
        claimed_score=score,
        iterations=iterations,
        history=tuple(history),
        info=info,
    )


def _warm_start(
    instance: Instance,
    data: PlanData,
    rng: np.random.Generator,
    started: float,
    deadline: float,
    opts: dict[str, float],
    max_iter: Any,
    history: list[tuple[float, float]],
) -> tuple[float, list[list[int]], dict[str, Any]]:
    """The incumbent: ILS from greedy, or the MIP on small instances when it is better."""
    budget = deadline - started
    greedy = solve_greedy(
        instance, time_limit=max(0.05, 0.05 * budget), seed=int(rng.integers(2**31))
    )
    routes = routes_of(data, greedy.solution)
    info: dict[str, Any] = {"greedy_score": greedy.evaluation.score}
    if max_iter is None:
        warm_deadline = started + opts["warm_fraction"] * budget
        rounds = None
    else:
        warm_deadline = deadline
        rounds = int(opts["warm_iterations"])
    stats = IlsStats()
    score, ok, best = iterated_local_search(
        data,
        routes,
        rng,
        deadline=warm_deadline,
        max_iterations=rounds,
        started=started,
        stats=stats,
        descent_deadline=deadline,
    )
    history.extend(stats.history)
    if not ok:
        state = RouteState(data, routes)
        score, best = state.score(), routes
    info["warm"] = "heuristic"
    info["warm_score"] = score
    mip = _try_mip(instance, data, opts, max_iter, budget)
    if mip is not None and mip[0] > score + 1e-9:
        score, best = mip
        info["warm"] = "mip"
        info["warm_score"] = score
        history.append((time.perf_counter() - started, score))
    return score, best, info


def _try_mip(
    instance: Instance, data: PlanData, opts: dict[str, float], max_iter: Any, budget: float
) -> tuple[float, list[list[int]]] | None:
    """The MIP's plan on small instances, when ``planner.solvers.mip`` exists (else None)."""
    if max_iter is not None or data.n_parking > opts["mip_max_parking"]:
        return None
    try:
        from planner.solvers.mip import solve_mip
    except ImportError:
        return None
    result = solve_mip(instance, time_limit=max(0.5, 0.2 * budget), seed=0, params={})
    if not result.evaluation.feasible:
        return None
    routes = routes_of(data, result.solution)
    state = RouteState(data, routes)
    if state.violation() > FEASIBLE_EPS:
        return None
    # the MIP may schedule stops differently; keep the default-schedule score we can rebuild
    return state.score(), routes
