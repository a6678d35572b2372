"""Multi-drone RL stage: a drone-stop environment, parameter-shared PPO and baselines.

``import rl`` stays light (numpy, gymnasium): the environment classes and
:func:`fly_stop` (really :func:`rl.bridge.fly_stop.fly_stop`, signature and all) load on
first use (module ``__getattr__``), so that the ``planner`` CLI starts fast; torch and
stable-baselines3 are imported only by :mod:`rl.training` (``train``, ``checkpoints``),
:mod:`rl.agents.policy` and :func:`load_policy`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import gymnasium

from rl.sim.config import (
    PAPER_SCENARIOS,
    EnvOptions,
    RewardConfig,
    ScenarioConfig,
    StopScenario,
)

if TYPE_CHECKING:
    from rl.agents.policy import SharedPolicy
    from rl.bridge.fly_stop import fly_stop
    from rl.envs.drone_stop import DroneStopEnv, DroneStopParallelEnv, parallel_env

GYM_ID = "TruckDrone/DroneStop-v0"

if GYM_ID not in gymnasium.registry:
    gymnasium.register(id=GYM_ID, entry_point="rl.envs.drone_stop:DroneStopEnv")


_LAZY_ENV = ("DroneStopEnv", "DroneStopParallelEnv", "parallel_env")


def __getattr__(name: str) -> Any:
    """The environment classes and :func:`fly_stop`, imported on first access (PEP 562).

    ``fly_stop`` is the bridge's own function, not a wrapper, so its signature is the real
    one for ``inspect``, IDEs and (through the ``TYPE_CHECKING`` import) mypy.
    """
    if name in _LAZY_ENV:
        import rl.envs.drone_stop

        return getattr(rl.envs.drone_stop, name)
    if name == "fly_stop":
        from rl.bridge.fly_stop import fly_stop

        return fly_stop
    raise AttributeError(f"module 'rl' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY_ENV, "fly_stop"])


def warm_up(options: EnvOptions | None = None) -> None:
    """Build the environment's compiled kernels now, by stepping a small stop a few times.

    numba compiles them on first use: seconds on a fresh install, a fraction of a second
    once its cache is on disk. Callers with a time budget (the hybrid planner) call this
    while loading, so that the compile is not charged to their first real flight.
    """
    import numpy as np

    from rl.sim.drone_sim import DroneSim
    from rl.sim.observations import local_obs
    from rl.sim.world import make_layout

    opt = options or EnvOptions()
    layout = make_layout(PAPER_SCENARIOS["paper-s"], np.random.default_rng(0), opt)
    sim = DroneSim(layout, opt, record=True)
    # Discrete and continuous actions run the same compiled step (both arrays are passed).
    act = np.full((sim.n, 2), 0.5) if opt.continuous else np.ones(sim.n, dtype=int)
    for _ in range(3):
        local_obs(sim)
        sim.step(act)


def load_policy(path: str | None = None) -> SharedPolicy:
    """A trained shared policy; the default shipped one when ``path`` is None."""
    from rl.agents.policy import load_policy as _load

    return _load(path)


__all__ = [
    "GYM_ID",
    "PAPER_SCENARIOS",
    "DroneStopEnv",
    "DroneStopParallelEnv",
    "EnvOptions",
    "RewardConfig",
    "ScenarioConfig",
    "StopScenario",
    "fly_stop",
    "load_policy",
    "parallel_env",
    "warm_up",
]
