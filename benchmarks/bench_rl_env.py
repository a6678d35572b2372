"""Drone-stop env speed vs mpe2 simple_spread_v3, scaling to 64 drones, and the design choice.

Usage::

    .venv/bin/python benchmarks/bench_rl_env.py            # speed (random actions)
    .venv/bin/python benchmarks/bench_rl_env.py --design   # action set x dynamics

Speed is agent-steps per second with random actions, one process, one thread. "core" is
the simulation plus every drone's local observation (what the training VecEnv computes);
"parallel" adds the PettingZoo dict wrapping. ``--design`` flies the scripted controller
with each action set and dynamics and reports delivered %, flight / shortest and collisions.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from rl.config import PAPER_SCENARIOS, EnvOptions, ScenarioConfig
from rl.core import DroneSim
from rl.env import parallel_env
from rl.evaluate import evaluate_controller
from rl.obs import local_obs
from rl.scripted import ScriptedController
from rl.world import make_layout


def bench_mpe2(seconds: float) -> float | None:
    try:
        from mpe2 import simple_spread_v3
    except ImportError:
        return None
    env = simple_spread_v3.parallel_env(N=3, max_cycles=25)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        if not env.agents:
            env.reset()
        acts = {a: int(rng.integers(0, 5)) for a in env.agents}
        env.step(acts)
        steps += 3
    return steps / (time.perf_counter() - t0)


def bench_core(cfg: ScenarioConfig, seconds: float) -> float:
    opt = EnvOptions()
    rng = np.random.default_rng(0)
    sim = DroneSim(make_layout(cfg, rng, opt), opt)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        _, te, tr = sim.step(rng.integers(0, 9, sim.n))
        local_obs(sim)
        steps += sim.n
        if te or tr:
            sim = DroneSim(make_layout(cfg, rng, opt), opt)
    return steps / (time.perf_counter() - t0)


def bench_parallel(cfg: ScenarioConfig, seconds: float) -> float:
    env = parallel_env(cfg, seed=0)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        if not env.agents:
            env.reset()
        acts = {a: int(rng.integers(0, 9)) for a in env.agents}
        env.step(acts)
        steps += len(acts)
    return steps / (time.perf_counter() - t0)


def speed(seconds: float) -> dict[str, object]:
    out: dict[str, object] = {"mpe2_simple_spread_N3": bench_mpe2(seconds)}
    for name, cfg in PAPER_SCENARIOS.items():
        out[f"{name}_core"] = bench_core(cfg, seconds)
        out[f"{name}_parallel"] = bench_parallel(cfg, seconds)
    for n in (4, 16, 32, 64):
        cfg = ScenarioConfig(f"n{n}", n, 3 * n, 6, 1000, customer_sigma_km=1.5,
                             customer_max_km=3.0)  # fmt: skip
        out[f"drones{n}_customers{3 * n}_core"] = bench_core(cfg, seconds)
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
    args = ap.parse_args()
    if args.design:
        print(json.dumps(design(args.episodes), indent=1))
        return
    res = speed(args.seconds)
    base = res["mpe2_simple_spread_N3"]
    for k, v in res.items():
        ratio = f"  ({v / base:.2f}x mpe2)" if base and v else ""
        print(f"{k:40s} {v:12.0f} agent-steps/s{ratio}" if v else f"{k:40s} n/a")


if __name__ == "__main__":
    main()
