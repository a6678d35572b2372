"""Env copies grouped for a joint-action critic: drones padded to slots, with a presence mask.

The PPO path's :class:`rl.envs.vec_env.DroneVecEnv` flattens every drone of every copy into
one SB3 slot, which loses what a centralised Q-critic needs: which drones act together, and
which of them still act at all. :class:`JointEnv` steps the same :class:`~rl.sim.drone_sim.
DroneSim` copies (the same scenarios, seeds ``seed + i`` and resets) and keeps them as arrays
``(copies, slots, ...)``:

* ``slots`` = the largest drone count among the copies (paper-s 4, mixed 15); a copy with
  fewer drones has padding slots whose mask is False, observation 0 and action ignored;
* ``mask[c, i]`` is True while drone ``i`` of copy ``c`` exists and is neither DONE nor LOST
  (finished drones are no-ops with zero reward until their copy ends, as in the VecEnv);
* a drone's own trajectory terminates when it finishes (DONE or LOST): ``terminated`` is set
  for it, so its target is its last reward; at the copy's time limit the active drones are
  ``done`` but not ``terminated`` (bootstrapped from the last observation).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rl.sim.config import EnvOptions, Scenario
from rl.sim.drone_sim import DONE, LOST, DroneSim
from rl.sim.observations import local_obs, local_size
from rl.sim.world import make_layout


@dataclass
class Transition:
    """What one vector step returned (arrays ``(copies, slots, ...)``)."""

    next_obs: np.ndarray
    next_mask: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    done: np.ndarray
    #: One dict per finished episode: team return ``r``, length ``l``, ``delivered`` share.
    episodes: list[dict[str, Any]]


class JointEnv:
    """Copies of drone-stop scenarios, stepped together with one joint action array.

    Parameters
    ----------
    scenarios
        One scenario per env copy (copies may differ in size).
    options
        Simulation options (continuous actions).
    seed
        Copy ``i`` draws its layouts from ``np.random.default_rng(seed + i)``.
    """

    def __init__(self, scenarios: Sequence[Scenario], options: EnvOptions, seed: int = 0) -> None:
        self.scenarios = list(scenarios)
        self.options = options
        self.sizes = [s.n_drones for s in self.scenarios]
        self.n_copies = len(self.scenarios)
        self.n_slots = max(self.sizes)
        self.obs_dim = local_size(options)
        #: Agent-steps one vector step advances (every drone of every copy, finished or not).
        self.agent_steps = sum(self.sizes)
        self.rngs = [np.random.default_rng(seed + i) for i in range(self.n_copies)]
        self.obs = np.zeros((self.n_copies, self.n_slots, self.obs_dim), dtype=np.float32)
        self.mask = np.zeros((self.n_copies, self.n_slots), dtype=bool)
        self._returns = np.zeros(self.n_copies)
        self.sims = [self._reset(i) for i in range(self.n_copies)]

    def _reset(self, i: int) -> DroneSim:
        layout = make_layout(self.scenarios[i], self.rngs[i], self.options)
        sim = DroneSim(layout, self.options)
        self._returns[i] = 0.0
        self._observe(i, sim)
        return sim

    def _observe(self, i: int, sim: DroneSim) -> None:
        n = sim.n
        local_obs(sim, out=self.obs[i, :n])
        self.mask[i, :n] = (sim.status != DONE) & (sim.status != LOST)

    def step(self, actions: np.ndarray) -> Transition:
        """Advance every copy one step with ``actions`` ``(copies, slots, 2)``.

        ``self.obs`` and ``self.mask`` then hold the observations to act on next (a copy
        whose episode ended is reset: its row is the new episode's first observation,
        while the transition carries the last one).
        """
        acts = np.asarray(actions, dtype=np.float64)
        shape = (self.n_copies, self.n_slots)
        reward = np.zeros(shape, dtype=np.float32)
        terminated = np.zeros(shape, dtype=bool)
        done = np.zeros(shape, dtype=bool)
        next_obs = np.empty_like(self.obs)
        next_mask = np.empty_like(self.mask)
        episodes: list[dict[str, Any]] = []
        for i, sim in enumerate(self.sims):
            n = sim.n
            r, term, trunc = sim.step(np.ascontiguousarray(acts[i, :n]))
            self._returns[i] += float(r.sum())
            reward[i, :n] = r
            self._observe(i, sim)
            next_obs[i] = self.obs[i]
            next_mask[i] = self.mask[i]
            finished = ~self.mask[i]
            terminated[i] = finished | bool(term)
            done[i] = terminated[i] | bool(trunc)
            if term or trunc:
                st = sim.stats
                episodes.append({"r": float(self._returns[i]), "l": int(sim.t),
                                 "delivered": st.delivered / max(sim.c, 1),
                                 "collisions": st.collisions,
                                 "battery_losses": st.battery_losses})  # fmt: skip
                self.sims[i] = self._reset(i)
        return Transition(next_obs, next_mask, reward, terminated, done, episodes)

    def random_actions(self, rng: np.random.Generator) -> np.ndarray:
        """Uniform actions in the Box for every slot (the warm-up before learning starts)."""
        return rng.uniform(-1.0, 1.0, (self.n_copies, self.n_slots, 2)).astype(np.float32)

    def rng_states(self) -> list[dict[str, Any]]:
        """The copies' generator states (saved in checkpoints)."""
        return [dict(r.bit_generator.state) for r in self.rngs]

    def restart(self, states: list[dict[str, Any]]) -> None:
        """Restore the copies' layout generators and start a fresh episode in every copy."""
        for r, s in zip(self.rngs, states, strict=True):
            r.bit_generator.state = s
        self.mask[:] = False
        self.obs[:] = 0.0
        self.sims = [self._reset(i) for i in range(self.n_copies)]
