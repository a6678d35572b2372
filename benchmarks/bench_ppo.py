"""End-to-end PPO training speed (agent-steps per second, rollouts and updates included).

Usage::

    .venv/bin/python benchmarks/bench_ppo.py [--timesteps 40960] [--actions continuous]
                                             [--scenario paper-s] [--actor pointer-turn]
                                             [--update-threads 1]

Trains the shared policy from scratch (default: paper-s, continuous actions, the trainer's
default hyperparameters) with the central and the local critic: one torch thread, no
evaluation, no checkpoints, no progress bar, no TensorBoard. A short warm-up run first pays
the process's one-off costs (torch's lazy imports when the first optimiser is built, numba
loading its cached kernels), so the figures are the training loop's own; ``--no-warm-up``
leaves them in. Prints agent-steps/s of each critic.
"""

from __future__ import annotations

import argparse
import tempfile
import time

from rl.sim.config import ACTION_SETS, EnvOptions
from rl.training.train import TrainConfig, train


def run(
    scenario: str,
    timesteps: int,
    critic: str,
    options: EnvOptions,
    actor: str = "pointer-turn",
    update_threads: int = 1,
) -> tuple[int, float]:
    """Train once; ``(agent-steps, wall s of train())``."""
    with tempfile.TemporaryDirectory() as tmp:
        cfg = TrainConfig(scenario=scenario, timesteps=timesteps, out=tmp, critic=critic,
                          actor=actor, eval_every=0, checkpoint_every=0, final_eval_episodes=0,
                          progress_bar=False, tensorboard=False, options=options,
                          update_threads=update_threads)  # fmt: skip
        t0 = time.perf_counter()
        res = train(cfg)
        return res.timesteps, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--timesteps", type=int, default=40960)
    ap.add_argument("--scenario", default="paper-s")
    ap.add_argument("--actions", default="continuous", choices=ACTION_SETS)
    ap.add_argument("--actor", default="pointer-turn", help="continuous actor head")
    ap.add_argument("--update-threads", type=int, default=1, help="torch threads of the update")
    ap.add_argument("--no-warm-up", action="store_true")
    args = ap.parse_args()
    options = EnvOptions(actions=args.actions)
    if not args.no_warm_up:
        run(args.scenario, 1, "central", options, args.actor)
    for critic in ("central", "local"):
        steps, wall = run(args.scenario, args.timesteps, critic, options, args.actor,
                          args.update_threads)  # fmt: skip
        print(f"{args.scenario} {args.actions} {args.actor} threads={args.update_threads} "
              f"critic={critic}: {steps} "
              f"agent-steps in {wall:.1f} s = {steps / wall:.0f} agent-steps/s")  # fmt: skip


if __name__ == "__main__":
    main()
