"""Building a plan stop by stop: the state and randomised greedy policy of MCTS.

A partial plan keeps, for every truck, the paper's state ``S_V = (P_i, r, t)``: its
current parking point, the score collected so far and its clock (departure time from
its last stop). The next stop always goes to the *open* truck whose clock is earliest
(ties by index), so an action is just a parking point; :data:`CLOSE` ends that truck's
route instead (allowed while another truck is open). The policy scores a candidate
``p`` by its reward-per-minute ratio ``W_p / (travel + D_p)``, with ``W_p`` the score a
minute of delay costs at ``p`` (its slope before any reward has decayed to 0) and
``D_p`` its stop time, and samples with probability proportional to
``ratio ** (1 / temperature)``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planner.planning.plan_data import PlanData
from planner.routing.stops import StopTable, stop_tables

#: The action that ends the current truck's route.
CLOSE = -1


class Builder:
    """A partial plan under construction (reset, then :meth:`step`)."""

    def __init__(self, data: PlanData, tables: list[StopTable] | None = None) -> None:
        inst = data.instance
        self.data = data
        self.tables = tables if tables is not None else stop_tables(data)
        self.n_trucks = data.n_trucks
        self.n = data.n_parking
        self.travel = data.travel
        self.travel_l: list[list[float]] = data.travel.tolist()
        self.from_start_l: list[list[float]] = data.from_start.tolist()
        self.to_end_l: list[list[float]] = data.to_end.tolist()
        self.start_end_l: list[float] = data.start_end.tolist()
        self.duration = np.array([t.duration for t in self.tables])
        self.weight = np.array(
            [
                [t.c_reward * t.suffix_r[p][0] + t.w_delivery * t.count[p] for p in range(self.n)]
                for t in self.tables
            ]
        ).reshape(self.n_trucks, self.n)
        self.guide: list[list[int]] = [[] for _ in range(self.n_trucks)]
        self.guide_pos: dict[int, tuple[int, int]] = {}
        self.w_makespan = float(inst.objective.makespan)
        self.tol = inst.balance_tolerance
        flight = sum(float(s.flight_min.sum()) for s in data.stops)
        self.constant = -float(inst.objective.flight_time) * flight
        self.reset()

    def reset(self) -> None:
        """Back to the empty plan."""
        self.pos = [-1] * self.n_trucks
        self.clock = [0.0] * self.n_trucks
        self.open = [True] * self.n_trucks
        self.value = 0.0
        self.left = np.ones(self.n, dtype=bool)
        self.n_left = self.n
        self.routes: list[list[int]] = [[] for _ in range(self.n_trucks)]
        self.ptr = [0] * self.n_trucks

    @property
    def done(self) -> bool:
        return self.n_left == 0

    def truck(self) -> int:
        """The open truck with the earliest clock."""
        best = -1
        for v in range(self.n_trucks):
            if self.open[v] and (best < 0 or self.clock[v] < self.clock[best]):
                best = v
        return best

    def can_close(self) -> bool:
        return sum(self.open) > 1

    def step(self, action: int) -> None:
        """Append parking point ``action`` to the current truck (or :data:`CLOSE` it)."""
        v = self.truck()
        if action == CLOSE:
            self.open[v] = False
            return
        prev = self.pos[v]
        a = (
            self.from_start_l[v][action]
            if prev < 0
            else self.clock[v] + self.travel_l[prev][action]
        )
        table = self.tables[v]
        self.value += table.value(action, a)
        self.clock[v] = a + table.duration[action]
        self.pos[v] = action
        self.routes[v].append(action)
        at = self.guide_pos.get(action)
        if at is not None and at[0] == v:
            self.ptr[v] = at[1] + 1
        self.left[action] = False
        self.n_left -= 1

    def ratios(self) -> tuple[np.ndarray, np.ndarray]:
        """Unvisited parking points and their reward-per-minute ratios for the current truck."""
        v = self.truck()
        idx = np.flatnonzero(self.left)
        prev = self.pos[v]
        drive = self.data.from_start[v, idx] if prev < 0 else self.travel[prev, idx]
        ratio = (self.weight[v, idx] + 1e-9) / (drive + self.duration[v, idx] + 1e-6)
        return idx, ratio

    def candidates(self, k: int) -> list[int]:
        """The ``k`` unvisited parking points with the best ratio, best first."""
        idx, ratio = self.ratios()
        order = np.lexsort((idx, -ratio))[:k]
        return [int(idx[i]) for i in order]

    def set_guide(self, routes: Sequence[Sequence[int]]) -> None:
        """A plan for :meth:`guided` to follow (e.g. the incumbent)."""
        self.guide = [list(r) for r in routes]
        self.guide_pos = {p: (v, j) for v, r in enumerate(self.guide) for j, p in enumerate(r)}

    def guided(self) -> int:
        """The current truck's next unvisited stop in the guide plan, or :data:`CLOSE`.

        ``-2`` when that truck's guide route is used up but it cannot close.
        """
        v = self.truck()
        route = self.guide[v]
        j = self.ptr[v]
        while j < len(route) and not self.left[route[j]]:
            j += 1
        self.ptr[v] = j
        if j < len(route):
            return route[j]
        return CLOSE if self.can_close() else -2

    def sample(self, rng: np.random.Generator, temperature: float, k: int) -> int:
        """A stop drawn from the ``k`` best ratios with softmax ``ratio ** (1 / temperature)``."""
        idx, ratio = self.ratios()
        if len(idx) > k:
            top = np.argpartition(-ratio, k - 1)[:k]
            idx, ratio = idx[top], ratio[top]
        if len(idx) == 1 or temperature <= 0:
            return int(idx[int(np.argmax(ratio))])
        logits = np.log(ratio) / temperature
        prob = np.exp(logits - logits.max())
        cum = np.cumsum(prob)
        i = int(np.searchsorted(cum, rng.random() * cum[-1], side="right"))
        return int(idx[min(i, len(idx) - 1)])

    def rollout(
        self,
        rng: np.random.Generator,
        temperature: float,
        deviate: float = 1.0,
        k: int = 5,
    ) -> None:
        """Complete the plan: follow the guide, or with probability ``deviate`` per step
        (always without a guide) take a stop sampled by :meth:`sample`.

        A deviation takes a stop out of its place in the guide and inserts it here, so a
        guided rollout is the guide with a few random relocations.
        """
        guided = bool(self.guide_pos)
        while self.n_left:
            if guided and rng.random() >= deviate:
                nxt = self.guided()
                if nxt != -2:
                    self.step(nxt)
                    continue
            self.step(self.sample(rng, temperature, k))

    def times(self) -> list[float]:
        """Route times, with every truck driving to its end now."""
        return [
            self.start_end_l[v]
            if self.pos[v] < 0
            else self.clock[v] + self.to_end_l[v][self.pos[v]]
            for v in range(self.n_trucks)
        ]

    def result(self) -> tuple[float, float]:
        """Score and balance excess of the (complete) plan."""
        times = self.times()
        score = self.value - self.w_makespan * max(times) + self.constant
        if self.tol is None or len(times) < 2:
            return score, 0.0
        return score, max(0.0, max(times) - (1.0 + self.tol) * min(times))


def actions_of(builder: Builder, routes: Sequence[Sequence[int]]) -> list[int]:
    """The action sequence that makes ``builder`` (from empty) build ``routes``.

    Raises
    ------
    ValueError
        When ``routes`` do not visit every parking point exactly once.
    """
    if sorted(p for r in routes for p in r) != list(range(builder.n)):
        raise ValueError("routes must visit every parking point exactly once")
    builder.reset()
    nxt = [0] * len(routes)
    actions: list[int] = []
    while not builder.done:
        v = builder.truck()
        if nxt[v] < len(routes[v]):
            action = int(routes[v][nxt[v]])
            nxt[v] += 1
        else:
            action = CLOSE
        actions.append(action)
        builder.step(action)
    builder.reset()
    return actions
