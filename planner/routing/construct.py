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

from planner.plan import PlanData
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

    def rollout(
        self,
        rng: np.random.Generator,
        temperature: float,
        follow: Sequence[int] | None = None,
        deviate: float = 1.0,
    ) -> None:
        """Complete the plan with the softmax ratio policy.

        With ``follow`` (see :func:`successors`), each step keeps the guide plan's next stop
        (or its route end) with probability ``1 - deviate`` when that is still possible,
        so a rollout is the guide plan with a few random re-routings.
        """
        while self.n_left:
            if follow is not None and rng.random() >= deviate:
                v = self.truck()
                prev = self.pos[v]
                nxt = follow[prev if prev >= 0 else self.n + v]
                if nxt >= 0 and self.left[nxt]:
                    self.step(nxt)
                    continue
                if nxt == CLOSE and self.can_close():
                    self.step(CLOSE)
                    continue
            idx, ratio = self.ratios()
            if len(idx) == 1 or temperature <= 0:
                self.step(int(idx[int(np.argmax(ratio))]))
                continue
            logits = np.log(ratio) / temperature
            prob = np.exp(logits - logits.max())
            cum = np.cumsum(prob)
            i = int(np.searchsorted(cum, rng.random() * cum[-1], side="right"))
            self.step(int(idx[min(i, len(idx) - 1)]))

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


def successors(n_parking: int, routes: Sequence[Sequence[int]]) -> list[int]:
    """``succ[p]``: the stop after ``p`` (``CLOSE`` after a route's last stop);
    ``succ[n_parking + v]``: truck ``v``'s first stop (``CLOSE`` for an empty route)."""
    succ = [CLOSE] * (n_parking + len(routes))
    for v, route in enumerate(routes):
        keys = [n_parking + v, *route]
        for key, nxt in zip(keys, [*route, CLOSE], strict=True):
            succ[key] = int(nxt)
    return succ
