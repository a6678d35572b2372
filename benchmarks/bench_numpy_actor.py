"""How long the torch-free actor takes per decision (run by hand).

Usage::

    .venv/bin/python benchmarks/bench_numpy_actor.py [--policy rl/policies/mixed.zip]
                                                     [--scenario paper-m] [--repeats 3]

Flies the exported actor of ``--policy`` (:mod:`rl.agents.numpy_actor`, what the hybrid
planner flies with) for 200 steps on ``--scenario``, records the observations, then times
``act`` on them five times over, ``--repeats`` times: microseconds per decision of all the
stop's drones at once.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import rl
from rl.agents.files import POLICY_DIR
from rl.agents.numpy_actor import load_actor


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--policy", default=str(POLICY_DIR / "mixed.zip"))
    ap.add_argument("--scenario", default="paper-m")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    actor = load_actor(args.policy)
    if actor is None:
        raise SystemExit(f"{args.policy}: no exported actor next to it")
    env = rl.DroneStopEnv(args.scenario, options=actor.options, seed=3)
    obs, _ = env.reset(seed=3)
    recorded: list[np.ndarray] = []
    for _ in range(200):
        recorded.append(obs.copy())
        obs, _, terminated, truncated, _ = env.step(actor.act(obs))
        if terminated or truncated:
            obs, _ = env.reset()
    batch = recorded * 5
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        for o in batch:
            actor.act(o)
        us = (time.perf_counter() - t0) / len(batch) * 1e6
        print(f"{args.scenario}: {us:.1f} us per decision of {len(recorded[0])} drones")


if __name__ == "__main__":
    main()
