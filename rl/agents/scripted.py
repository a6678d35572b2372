"""Baseline controllers flown in the same environment: scripted (LPT + shortest paths) and random.

A controller sees the simulation (:class:`~rl.sim.drone_sim.DroneSim`) and returns one action per
drone. The learned policy is wrapped the same way by :class:`PolicyController`.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from planner.model.geometry import FlightGeometry
from planner.model.lpt import lpt_assignment
from rl.sim.drone_sim import FLYING, READY, DroneSim
from rl.sim.observations import action_mask, local_obs


class Controller(Protocol):
    """Anything that flies a :class:`~rl.sim.drone_sim.DroneSim`."""

    name: str

    def reset(self, sim: DroneSim, rng: np.random.Generator) -> None: ...

    def actions(self, sim: DroneSim) -> np.ndarray: ...


class RandomController:
    """Uniformly random actions (the paper's lower bound): a uniform index of the discrete
    action set, or a command drawn uniformly from the box ``[-1, 1]^2`` for continuous
    actions."""

    name = "random"

    def __init__(self) -> None:
        self._rng = np.random.default_rng(0)

    def reset(self, sim: DroneSim, rng: np.random.Generator) -> None:
        """Prepare for a new episode of ``sim``."""
        self._rng = rng

    def actions(self, sim: DroneSim) -> np.ndarray:
        """One action per drone for the current state of ``sim``."""
        if sim.opt.continuous:
            return self._rng.uniform(-1.0, 1.0, size=(sim.n, 2))
        return self._rng.integers(0, len(sim.dirs), size=sim.n)


class ScriptedController:
    """LPT assignment, obstacle-avoiding shortest paths and a simple separation rule.

    Customers are assigned to drones by LPT on their round-trip times (or by the scenario's
    forced assignment); each drone serves its queue shortest-first, flying the shortest
    path of :class:`planner.model.geometry.FlightGeometry` out and back.

    Discrete actions: every step it takes the allowed move that brings it closest to its
    next waypoint, plus a penalty for coming within ``separation_km`` of another airborne
    drone. Continuous actions: it flies the waypoint direction of the exact shortest path
    to its target (``sim.W``, what the observation shows) at full speed; with damped
    dynamics the command is the one that makes the next velocity that (clipped to the box).
    """

    name = "scripted"

    def __init__(self, separation_km: float = 0.08) -> None:
        self.separation_km = separation_km
        self.queues: list[list[int]] = []
        self.paths: dict[int, tuple[tuple[float, float], ...]] = {}
        self.leg: list[tuple[tuple[float, float], ...]] = []
        self.wp: list[int] = []
        self.geo = FlightGeometry([])
        self.back: list[bool] = []
        self.home: list[tuple[tuple[float, float], ...]] = []

    def reset(self, sim: DroneSim, rng: np.random.Generator) -> None:
        """Prepare for a new episode of ``sim``."""
        lay = sim.layout
        geo = FlightGeometry([tuple(map(tuple, p)) for p in lay.obstacles])
        self.geo = geo
        self.back = [False] * sim.n
        self.home = [() for _ in range(sim.n)]
        truck = (float(lay.truck[0]), float(lay.truck[1]))
        self.paths = {}
        for k, cxy in enumerate(lay.customers):
            _, path = geo.shortest_path(truck, (float(cxy[0]), float(cxy[1])))
            self.paths[k] = path
        dur = sim.shortest_min + lay.drone.handling_min
        if lay.allowed.all():
            queues = lpt_assignment(dur, sim.n)
        else:
            queues = [list(np.nonzero(lay.allowed[i])[0]) for i in range(sim.n)]
        self.queues = [sorted(q, key=lambda k: (dur[k], k)) for q in queues]
        self.leg = [() for _ in range(sim.n)]
        self.wp = [0] * sim.n

    def _target_leg(self, sim: DroneSim, i: int) -> tuple[tuple[float, float], ...]:
        if sim.carrying[i]:
            self.back[i] = False
            for k in self.queues[i]:
                if not sim.served[k]:
                    return self.paths[k]
            return ()
        if not self.back[i]:  # just delivered: the shortest way home, kept until docked
            self.back[i] = True
            here = (float(sim.pos[i, 0]), float(sim.pos[i, 1]))
            truck = (float(sim.layout.truck[0]), float(sim.layout.truck[1]))
            self.home[i] = self.geo.shortest_path(here, truck)[1]
        return self.home[i]

    def _commands(self, sim: DroneSim) -> np.ndarray:
        """Continuous commands: full speed along the target's geodesic waypoint direction."""
        cmd = np.zeros((sim.n, 2))
        c = sim.c
        for i in range(sim.n):
            if sim.status[i] not in (READY, FLYING):
                continue
            target = c
            if sim.carrying[i]:
                target = next((k for k in self.queues[i] if not sim.served[k]), c)
            cmd[i] = sim.W[i, target]
        if sim.opt.dynamics == "damped":  # aim the next velocity, not the acceleration
            k = sim.opt.damping
            speed = sim.step_km / sim.opt.dt_min
            cmd = (cmd - (1.0 - k) * sim.vel / speed) / k
            norm = np.maximum(np.hypot(cmd[:, 0], cmd[:, 1]), 1.0)
            cmd /= norm[:, None]
        return cmd

    def actions(self, sim: DroneSim) -> np.ndarray:
        """One action per drone for the current state of ``sim``."""
        if sim.opt.continuous:
            return self._commands(sim)
        n = sim.n
        act = np.zeros(n, dtype=int)
        mask = action_mask(sim)
        flying = sim.status == FLYING
        for i in range(n):
            if sim.status[i] not in (READY, FLYING):
                continue
            want_leg = self._target_leg(sim, i)
            if not want_leg:
                continue
            if want_leg != self.leg[i]:
                self.leg[i] = want_leg
                self.wp[i] = 1
            leg = self.leg[i]
            while (
                self.wp[i] < len(leg) - 1
                and np.hypot(*(np.array(leg[self.wp[i]]) - sim.pos[i])) < sim.step_km
            ):
                self.wp[i] += 1
            goal = np.array(leg[min(self.wp[i], len(leg) - 1)])
            cand = sim.pos[i] + sim.dirs * sim.step_km
            cost = np.hypot(*(cand - goal).T)
            others = np.nonzero(flying & (np.arange(n) != i))[0]
            if len(others):
                dd = np.hypot(*(cand[:, None] - sim.pos[others][None]).transpose(2, 0, 1))
                cost += 2.0 * np.maximum(0.0, self.separation_km - dd).sum(axis=1)
            if sim.status[i] == FLYING:
                cost[0] += 0.5 * sim.step_km  # hovering only to keep clear, not as a dead end
            cost[~mask[i]] = np.inf
            act[i] = int(np.argmin(cost))
        return act


class PolicyController:
    """A trained shared policy (anything with ``act(obs, deterministic)``) as a controller."""

    def __init__(self, policy: object, name: str = "ppo", deterministic: bool = True) -> None:
        self.policy = policy
        self.name = name
        self.deterministic = deterministic

    def reset(self, sim: DroneSim, rng: np.random.Generator) -> None:
        """Prepare for a new episode of ``sim``."""
        return None

    def actions(self, sim: DroneSim) -> np.ndarray:
        """One action per drone for the current state of ``sim``."""
        obs = local_obs(sim)
        return np.asarray(self.policy.act(obs, deterministic=self.deterministic))  # type: ignore[attr-defined]
