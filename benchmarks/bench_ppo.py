"""End-to-end PPO training speed (agent-steps per second, updates included).

Usage::

    .venv/bin/python benchmarks/bench_ppo.py [--timesteps 40960]

Trains the shared policy on paper-s from scratch with the central and the local critic
(one thread, no evaluation, no progress bar) and prints agent-steps/s of each.
"""

from __future__ import annotations

import argparse
import tempfile
import time

from rl.training.train import TrainConfig, train


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--timesteps", type=int, default=40960)
    ap.add_argument("--scenario", default="paper-s")
    args = ap.parse_args()
    for critic in ("central", "local"):
        with tempfile.TemporaryDirectory() as tmp:
            cfg = TrainConfig(scenario=args.scenario, timesteps=args.timesteps, out=tmp,
                              critic=critic, eval_every=0, checkpoint_every=0,
                              final_eval_episodes=0, progress_bar=False,
                              tensorboard=False)  # fmt: skip
            t0 = time.perf_counter()
            res = train(cfg)
            wall = time.perf_counter() - t0
        print(f"{args.scenario} critic={critic}: {res.timesteps} agent-steps in {wall:.1f} s "
              f"= {res.timesteps / wall:.0f} agent-steps/s")  # fmt: skip


if __name__ == "__main__":
    main()
