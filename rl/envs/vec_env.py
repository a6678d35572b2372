"""A stable-baselines3 VecEnv in which every drone of every env copy is one slot.

SuperSuit's adapters break SB3 seeding, merge truncation into termination and count episodes
per agent, so this small adapter does it directly:

* slot observations are ``[local observation | global state]`` (the policy splits them);
* drones that have finished (back at the truck with nothing left, or lost) stay as no-op
  slots with zero reward until their env copy's episode ends;
* when a copy's episode ends, all its slots report ``done``, with ``terminal_observation``
  and ``TimeLimit.truncated`` (True only for a time-limit end), and the copy resets;
* the ``episode`` info (team return ``r``, length ``l``) is written once per copy, in its
  first slot, so SB3 counts episodes per environment, not per agent;
* ``seed(s)`` seeds copy ``i`` with ``s + i`` at the next reset;
* a slot's action is an index in ``Discrete(n_actions)``, or with
  ``EnvOptions(actions="continuous")`` a velocity command in ``Box(-1, 1, (2,), float32)``
  (``step_async`` then takes ``(num_envs, 2)``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from rl.envs.drone_stop import drone_action_space
from rl.sim.config import EnvOptions, Scenario
from rl.sim.drone_sim import DroneSim
from rl.sim.observations import global_size, local_size, slot_obs
from rl.sim.world import make_layout

OBS_BOUND = 5.0


class DroneVecEnv(VecEnv):
    """Parameter-sharing VecEnv over copies of drone-stop scenarios.

    Parameters
    ----------
    scenarios
        One scenario per env copy (copies may differ, e.g. S and M for a mixed policy).
    options
        Simulation options (same for all copies).
    seed
        Base seed; copy ``i`` uses ``seed + i`` for its first reset.
    """

    def __init__(self, scenarios: Sequence[Scenario], options: EnvOptions, seed: int = 0) -> None:
        self.scenarios = list(scenarios)
        self.options = options
        self.sizes = [s.n_drones for s in self.scenarios]
        self.offsets = [int(x) for x in np.cumsum([0, *self.sizes])]
        self.local_dim = local_size(options)
        dim = self.local_dim + global_size(options)
        self.render_mode = None
        obs_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (dim,), dtype=np.float32)
        super().__init__(int(self.offsets[-1]), obs_space, drone_action_space(options))
        self._rngs = [np.random.default_rng(seed + i) for i in range(len(self.scenarios))]
        self._pending: list[int | None] = [None] * len(self.scenarios)
        self.sims: list[DroneSim] = []
        self._returns = np.zeros(len(self.scenarios))
        self._continuous = options.continuous
        self._act_shape: tuple[int, ...] = (
            (self.num_envs, 2) if self._continuous else (self.num_envs,)
        )
        self._actions = np.zeros(self._act_shape, dtype=float if self._continuous else np.int64)
        # Every copy writes its slots' observations in place (one kernel call each).
        self._buf = np.zeros((self.num_envs, dim), dtype=np.float32)

    # -- VecEnv API ------------------------------------------------------------------------
    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Seed copy ``i`` with ``seed + i`` at the next reset."""
        if seed is None:
            return [None] * len(self.scenarios)
        self._pending = [seed + i for i in range(len(self.scenarios))]
        return list(self._pending)

    def _reset_copy(self, i: int) -> DroneSim:
        if self._pending[i] is not None:
            self._rngs[i] = np.random.default_rng(self._pending[i])
            self._pending[i] = None
        layout = make_layout(self.scenarios[i], self._rngs[i], self.options)
        sim = DroneSim(layout, self.options)
        self._returns[i] = 0.0
        return sim

    def _write_obs(self, i: int, sim: DroneSim) -> None:
        """Slot observations of copy ``i``: ``[local | global]`` rows of the shared buffer."""
        slot_obs(sim, self._buf[self.offsets[i] : self.offsets[i + 1]])

    def reset(self) -> np.ndarray:
        """Reset every copy; returns the slot observations."""
        self.sims = [self._reset_copy(i) for i in range(len(self.scenarios))]
        for i, sim in enumerate(self.sims):
            self._write_obs(i, sim)
        return self._buf.copy()

    def step_async(self, actions: np.ndarray) -> None:
        """Store one action per slot (``(num_envs,)`` indices or ``(num_envs, 2)`` commands)."""
        dtype = np.float64 if self._continuous else np.int64
        self._actions = np.asarray(actions).astype(dtype).reshape(self._act_shape)

    def step_wait(self) -> Any:
        """Step every copy; see the module docstring for dones and infos."""
        rews = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i, sim in enumerate(self.sims):
            lo, hi = int(self.offsets[i]), int(self.offsets[i + 1])
            # Finished (DONE / LOST) drones get exactly 0 from the step: no-op slots.
            r, terminated, truncated = sim.step(self._actions[lo:hi])
            self._returns[i] += float(r.sum())
            self._write_obs(i, sim)
            rews[lo:hi] = r
            if terminated or truncated:
                dones[lo:hi] = True
                time_limit = bool(truncated and not terminated)
                for j in range(lo, hi):
                    infos[j]["terminal_observation"] = self._buf[j].copy()
                    infos[j]["TimeLimit.truncated"] = time_limit
                st = sim.stats
                infos[lo]["episode"] = {
                    "r": float(self._returns[i]),
                    "l": int(sim.t),
                    "delivered": st.delivered / max(sim.c, 1),
                    "collisions": st.collisions,
                    "battery_losses": st.battery_losses,
                }
                self.sims[i] = self._reset_copy(i)
                self._write_obs(i, self.sims[i])
        return self._buf.copy(), rews, dones, infos

    def close(self) -> None:
        """Drop the simulations."""
        self.sims = []

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Attribute of the adapter (the copies share it)."""
        return [getattr(self, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of the adapter."""
        setattr(self, attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """Call a method of the adapter once per index."""
        fn = getattr(self, method_name)
        return [fn(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """No slot is wrapped."""
        return [False for _ in self._get_indices(indices)]

    def _get_indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)
