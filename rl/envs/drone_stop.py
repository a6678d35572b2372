"""PettingZoo and Gymnasium interfaces to the drone-stop simulation.

* :class:`DroneStopParallelEnv` (``rl.parallel_env``): one agent ``drone_i`` per drone,
  ``Discrete(n_actions)`` actions (or ``Box(-1, 1, (2,), float32)`` velocity commands with
  ``EnvOptions(actions="continuous")``), local observations, ``state()`` is the padded global
  state, and, for discrete actions, ``infos[agent]["action_mask"]`` the allowed actions
  (continuous actions have no mask: their infos are empty dicts). A drone that is back at
  the truck with nothing left to do, or lost, terminates and leaves ``agents``.
* :class:`DroneStopEnv` (``gymnasium.make("TruckDrone/DroneStop-v0")``): the single-agent,
  shared-controller view -- all drones at once through ``MultiDiscrete`` (or
  ``Box(-1, 1, (n_drones, 2), float32)``), observation ``(n_drones, local_size)``, reward the
  sum over drones.

Both draw a new layout from their seeded ``np_random`` at every reset (paper scenarios) and
render to an RGB array with matplotlib (Agg).
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from rl.sim.config import EnvOptions, Scenario, ScenarioConfig, StopScenario, resolve_scenario
from rl.sim.drone_sim import DONE, DroneSim
from rl.sim.observations import global_size, global_state, local_obs, local_rows, local_size
from rl.sim.world import make_layout

#: Bound of the observation boxes (observations lie well inside).
OBS_BOUND = 5.0


def drone_action_space(options: EnvOptions) -> spaces.Space[Any]:
    """One drone's action space: ``Discrete(n_actions)``, or ``Box(-1, 1, (2,), float32)``
    for continuous velocity commands (also the training VecEnv's slot action space)."""
    if options.continuous:
        return spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    return spaces.Discrete(options.n_actions)


class _SimHolder:
    """Shared scenario handling, seeding and rendering of both interfaces."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def _setup(
        self,
        scenario: str | ScenarioConfig | StopScenario,
        options: EnvOptions | None,
        seed: int | None,
        render_mode: str | None,
        record: bool,
    ) -> None:
        self.scenario: Scenario = resolve_scenario(scenario)
        self.options = options or EnvOptions()
        self.n_drones = self.scenario.n_drones
        self.render_mode = render_mode
        self.record = record
        self._np_random, _ = seeding.np_random(seed)
        self.sim: DroneSim | None = None

    def _new_sim(self, seed: int | None) -> DroneSim:
        if seed is not None:
            self._np_random, _ = seeding.np_random(seed)
        layout = make_layout(self.scenario, self._np_random, self.options)
        self.sim = DroneSim(layout, self.options, record=self.record)
        return self.sim

    def _info(self, sim: DroneSim) -> dict[str, Any]:
        st = sim.stats
        return {
            "delivered": st.delivered,
            "customers": sim.c,
            "collisions": st.collisions,
            "battery_losses": st.battery_losses,
            "blocked": st.blocked,
            "redundant": st.redundant,
            "time_min": sim.time_min,
        }

    def render(self) -> np.ndarray | None:
        """An RGB image of the current state (``render_mode="rgb_array"``)."""
        if self.sim is None:
            return None
        from rl.sim.render import render_rgb

        return render_rgb(self.sim)


class DroneStopParallelEnv(_SimHolder, ParallelEnv):  # type: ignore[misc]
    """The drone stop as a PettingZoo :class:`~pettingzoo.ParallelEnv`.

    Parameters
    ----------
    scenario
        ``"paper-s" | "paper-m" | "paper-l"``, a :class:`~rl.sim.config.ScenarioConfig` or a
        :class:`~rl.sim.config.StopScenario`.
    options
        Simulation options (step length, action set, dynamics, reward weights).
    seed
        Seed of ``np_random`` (``reset(seed=...)`` reseeds).
    render_mode
        ``"rgb_array"`` or None.
    record
        Record flown polylines of every sortie.
    """

    metadata: ClassVar[dict[str, Any]] = {**_SimHolder.metadata, "name": "truckdrone_dronestop_v0"}

    def __init__(
        self,
        scenario: str | ScenarioConfig | StopScenario = "paper-s",
        options: EnvOptions | None = None,
        seed: int | None = None,
        render_mode: str | None = None,
        record: bool = False,
    ) -> None:
        self._setup(scenario, options, seed, render_mode, record)
        self.possible_agents = [f"drone_{i}" for i in range(self.n_drones)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        self._obs_space = spaces.Box(
            -OBS_BOUND, OBS_BOUND, (local_size(self.options),), dtype=np.float32
        )
        self._act_space = drone_action_space(self.options)
        self._continuous = self.options.continuous
        self._live = np.arange(self.n_drones, dtype=np.int64)
        self._live_list: list[int] = self._live.tolist()
        self.state_space = spaces.Box(
            -OBS_BOUND, OBS_BOUND, (global_size(self.options),), dtype=np.float32
        )

    def observation_space(self, agent: str) -> spaces.Space[Any]:
        """The local observation box of ``agent`` (same for all drones)."""
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space[Any]:
        """``Discrete(n_actions)`` (or the continuous command box) for every drone."""
        return self._act_space

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Draw a new layout (reseeding when ``seed`` is given); all drones start loading."""
        sim = self._new_sim(seed)
        self.agents = list(self.possible_agents)
        # drone index of each live agent, in order (an int64 array for the kernels, a list)
        self._live = np.arange(self.n_drones, dtype=np.int64)
        self._live_list = self._live.tolist()
        obs, mask = self._obs(sim)
        return obs, self._infos(mask)

    def _obs(self, sim: DroneSim) -> tuple[dict[str, np.ndarray], np.ndarray | None]:
        """Observation rows of the live agents (views of one array) and their int8 masks
        (None for continuous actions)."""
        obs = local_rows(sim, self._live)
        if self._continuous:
            return dict(zip(self.agents, obs, strict=True)), None
        # The observation ends with the action mask (1.0 / 0.0): no second computation.
        mask = obs[:, obs.shape[1] - self.options.n_actions :].astype(np.int8)
        return dict(zip(self.agents, obs, strict=True)), mask

    def _infos(self, mask: np.ndarray | None) -> dict[str, dict[str, Any]]:
        if mask is None:
            return {a: {} for a in self.agents}
        return {a: {"action_mask": m} for a, m in zip(self.agents, mask, strict=True)}

    def state(self) -> np.ndarray:
        """The padded global state (what the centralised critic sees)."""
        assert self.sim is not None, "call reset() first"
        return global_state(self.sim)

    def _actions(self, actions: dict[str, Any]) -> np.ndarray:
        """The simulation's action array: the given agents' actions at their drone's row,
        hover (0 / the zero command) for the others. A plain loop: for a few agents it is
        several times faster than building the rows in one numpy assignment."""
        idx = self._index
        act: np.ndarray
        if self._continuous:
            act = np.zeros((self.n_drones, 2))
            for agent, a in actions.items():
                act[idx[agent]] = a
        else:
            act = np.zeros(self.n_drones, dtype=np.int64)
            for agent, a in actions.items():
                act[idx[agent]] = int(a)
        return act

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[
        dict[str, np.ndarray],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """Advance every drone one step (see :meth:`rl.sim.drone_sim.DroneSim.step`)."""
        assert self.sim is not None, "call reset() first"
        sim = self.sim
        r, terminated, truncated = sim.step(self._actions(actions))
        agents, live = self.agents, self._live_list
        # Python lists, indexed in Python: cheaper than numpy gathers for these few agents.
        r_all = r.tolist()
        rewards = dict(zip(agents, [r_all[i] for i in live], strict=True))
        if terminated:
            ended = [True] * len(agents)
        else:  # DONE and LOST are the two last states
            status = sim.status.tolist()
            ended = [status[i] >= DONE for i in live]
        terms = dict(zip(agents, ended, strict=True))
        truncs = dict.fromkeys(agents, truncated)
        obs, mask = self._obs(sim)
        infos = self._infos(mask)
        if truncated:
            self.agents, self._live_list = [], []
            self._live = self._live[:0]
        elif any(ended):
            keep = [k for k, e in enumerate(ended) if not e]
            self.agents, self._live_list = [agents[k] for k in keep], [live[k] for k in keep]
            self._live = np.array(self._live_list, dtype=np.int64)
        return obs, rewards, terms, truncs, infos


class DroneStopEnv(_SimHolder, gymnasium.Env[np.ndarray, np.ndarray]):  # type: ignore[misc]
    """The drone stop as one Gymnasium env controlling all drones.

    The action is ``MultiDiscrete([n_actions] * n_drones)``, or for continuous actions one
    velocity command per drone, ``Box(-1, 1, (n_drones, 2), float32)``. The observation
    stacks every drone's local observation, ``(n_drones, local_size)``; the reward is the
    sum of the drones' rewards. ``info["action_mask"]`` is ``(n, A)`` (discrete actions only)
    and ``info["state"]`` the global state.
    """

    def __init__(
        self,
        scenario: str | ScenarioConfig | StopScenario = "paper-s",
        options: EnvOptions | None = None,
        seed: int | None = None,
        render_mode: str | None = None,
        record: bool = False,
    ) -> None:
        self._setup(scenario, options, seed, render_mode, record)
        self.observation_space = spaces.Box(
            -OBS_BOUND, OBS_BOUND, (self.n_drones, local_size(self.options)), dtype=np.float32
        )
        self.action_space: spaces.Space[Any] = (
            spaces.Box(-1.0, 1.0, (self.n_drones, 2), dtype=np.float32)
            if self.options.continuous
            else spaces.MultiDiscrete([self.options.n_actions] * self.n_drones)
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Draw a new layout (reseeding when ``seed`` is given); all drones start loading."""
        super().reset(seed=seed)
        sim = self._new_sim(seed)
        obs = local_obs(sim)
        return obs, self._full_info(sim, obs)

    def _full_info(self, sim: DroneSim, obs: np.ndarray) -> dict[str, Any]:
        info = self._info(sim)
        if not self.options.continuous:
            # The observation ends with the action mask (1.0 / 0.0): no second computation.
            na = self.options.n_actions
            info["action_mask"] = obs[:, obs.shape[1] - na :].astype(np.int8)
        info["state"] = global_state(sim)
        return info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Advance every drone one step (see :meth:`rl.sim.drone_sim.DroneSim.step`)."""
        assert self.sim is not None, "call reset() first"
        r, terminated, truncated = self.sim.step(np.asarray(action))
        obs = local_obs(self.sim)
        return obs, float(r.sum()), terminated, truncated, self._full_info(self.sim, obs)


def parallel_env(
    scenario: str | ScenarioConfig | StopScenario = "paper-s",
    seed: int | None = None,
    options: EnvOptions | None = None,
    render_mode: str | None = None,
    record: bool = False,
) -> DroneStopParallelEnv:
    """The drone stop as a PettingZoo ParallelEnv (see :class:`DroneStopParallelEnv`)."""
    return DroneStopParallelEnv(scenario, options, seed, render_mode, record)
