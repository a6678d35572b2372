"""Drone-stop env speed vs mpe2 simple_spread_v3, scaling to 64 drones, and the design choice.

Usage::

    .venv/bin/python benchmarks/bench_rl_env.py            # speed (random actions)
    .venv/bin/python benchmarks/bench_rl_env.py --design   # action set x dynamics

Speed is agent-steps per second with uniform random actions (drawn ahead in one block for
every env, mpe2 included), one process, one thread, each row with its ratio to mpe2's
simple_spread_v3 (N=3) measured in the same run. "core" is the simulation plus every
drone's local observation; "parallel" is the PettingZoo ParallelEnv (dicts per agent);
"vec" is the training VecEnv (:class:`rl.envs.vec_env.DroneVecEnv`, ``[local | global]`` slot
observations, about 32 slots: ``32 // drones`` copies, at least one). The numba kernels are
compiled (or loaded from their cache) before timing. ``--design`` flies the scripted
controller with each action set and dynamics and reports delivered %, flight / shortest
and collisions.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import numpy as np

from rl.agents.scripted import ScriptedController
from rl.envs.drone_stop import parallel_env
from rl.envs.vec_env import DroneVecEnv
from rl.evaluation.tables import evaluate_controller
from rl.sim.config import PAPER_SCENARIOS, EnvOptions, ScenarioConfig
from rl.sim.drone_sim import DroneSim
from rl.sim.observations import local_obs
from rl.sim.world import make_layout


class Actions:
    """Uniform random actions drawn ahead in one block (then cycled), so that every timed
    loop, mpe2's included, measures the environment rather than the random generator."""

    def __init__(self, n_actions: int, width: int, rows: int = 4096) -> None:
        self.table = np.random.default_rng(0).integers(0, n_actions, (rows, width))
        self.lists = self.table.tolist()
        self.i = -1

    def array(self) -> np.ndarray:
        self.i = (self.i + 1) % len(self.table)
        return self.table[self.i]

    def dict_for(self, agents: list[str]) -> dict[str, int]:
        self.i = (self.i + 1) % len(self.table)
        return dict(zip(agents, self.lists[self.i], strict=False))


def _simple_spread() -> Any:
    """mpe2's simple_spread module under either name: mpe2 >= 1.2 renamed ``simple_spread_v3``
    to ``simple_spread_v4`` (same scenario and dynamics), older releases have only v3."""
    import importlib

    for name in ("simple_spread_v4", "simple_spread_v3"):
        try:
            return importlib.import_module(f"mpe2.{name}")
        except ImportError:
            continue
    return None


def bench_mpe2(seconds: float) -> float | None:
    spread = _simple_spread()
    if spread is None:
        return None
    env = spread.parallel_env(N=3, max_cycles=25)
    env.reset(seed=0)
    actions = Actions(5, 3)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        if not env.agents:
            env.reset()
        acts = actions.dict_for(env.agents)
        env.step(acts)
        steps += len(acts)
    return steps / (time.perf_counter() - t0)


def bench_core(cfg: ScenarioConfig, seconds: float) -> float:
    opt = EnvOptions()
    rng = np.random.default_rng(0)
    sim = DroneSim(make_layout(cfg, rng, opt), opt)
    actions = Actions(opt.n_actions, sim.n)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        _, te, tr = sim.step(actions.array())
        local_obs(sim)
        steps += sim.n
        if te or tr:
            sim = DroneSim(make_layout(cfg, rng, opt), opt)
    return steps / (time.perf_counter() - t0)


def bench_parallel(cfg: ScenarioConfig, seconds: float) -> float:
    env = parallel_env(cfg, seed=0)
    env.reset(seed=0)
    actions = Actions(env.options.n_actions, cfg.n_drones)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        if not env.agents:
            env.reset()
        acts = actions.dict_for(env.agents)
        env.step(acts)
        steps += len(acts)
    return steps / (time.perf_counter() - t0)


def bench_vec(cfg: ScenarioConfig, seconds: float) -> float:
    venv = DroneVecEnv([cfg] * max(1, 32 // cfg.n_drones), EnvOptions(), seed=0)
    venv.reset()
    actions = Actions(venv.options.n_actions, venv.num_envs)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        venv.step_async(actions.array())
        venv.step_wait()
        steps += venv.num_envs
    return steps / (time.perf_counter() - t0)


def scaling_scenario(n: int) -> ScenarioConfig:
    """``n`` drones, ``3 n`` customers, 6 obstacles, paper-l's area and episode length."""
    return ScenarioConfig(f"drones{n}", n, 3 * n, 6, 1000, customer_sigma_km=1.5,
                          customer_max_km=3.0)  # fmt: skip


def speed(seconds: float) -> dict[str, float | None]:
    configs = {**PAPER_SCENARIOS, **{f"drones{n}": scaling_scenario(n) for n in (4, 16, 32, 64)}}
    for cfg in configs.values():  # compile or load the kernels (every array layout) first
        bench_core(cfg, 0.01), bench_parallel(cfg, 0.01), bench_vec(cfg, 0.01)
    out: dict[str, float | None] = {"mpe2_simple_spread_N3": bench_mpe2(seconds)}
    for name, cfg in configs.items():
        label = f"{name}_c{cfg.n_customers}_o{cfg.n_obstacles}"
        out[f"{label}_core"] = bench_core(cfg, seconds)
        out[f"{label}_parallel"] = bench_parallel(cfg, seconds)
        out[f"{label}_vec"] = bench_vec(cfg, seconds)
    return out


def design(episodes: int) -> list[dict[str, object]]:
    rows = []
    for actions in ("8dir", "4dir"):
        for dynamics in ("kinematic", "damped"):
            opt = EnvOptions(actions=actions, dynamics=dynamics)  # type: ignore[arg-type]
            for sc in ("paper-s", "paper-m"):
                r = evaluate_controller(ScriptedController(), sc, episodes, options=opt)
                rows.append({"actions": actions, "dynamics": dynamics, "scenario": sc,
                             "delivered_pct": r.delivered_pct, "flight_ratio": r.flight_ratio,
                             "collisions": r.collisions_per_episode,
                             "average_reward": r.average_reward})  # fmt: skip
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--design", action="store_true")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--json", action="store_true", help="also print the results as JSON")
    args = ap.parse_args()
    if args.design:
        print(json.dumps(design(args.episodes), indent=1))
        return
    res = speed(args.seconds)
    base = res["mpe2_simple_spread_N3"]
    for k, v in res.items():
        ratio = f"  ({v / base:.2f}x mpe2)" if base and v else ""
        print(f"{k:40s} {v:12.0f} agent-steps/s{ratio}" if v else f"{k:40s} n/a")
    if args.json:
        print(json.dumps(res))


if __name__ == "__main__":
    main()
