"""MATD3 / MADDPG training speed and peak memory (agent-steps/s, collection and updates included).

Usage::

    .venv/bin/python benchmarks/bench_offpolicy.py [--timesteps 40960] [--scenario paper-s]
        [--copies-factor N] [--batch-size N] [--updates-per-step N] [--buffer-size N]
        [--with-ppo]

Each learner trains from scratch in its own subprocess (so ``ru_maxrss`` is that learner's
peak memory), with one torch thread, no evaluation, no checkpoints and no progress bar,
and :class:`rl.offpolicy.config.OffPolicyConfig`'s defaults unless an option overrides one.
``learning_starts`` is one batch of copy-transitions, so nearly every step is a training
step. ``--with-ppo`` adds the PPO path (MAPPO, central critic) on the same scenario and
budget in the same run, for the paper's claim that MADDPG is slower and needs more memory.
Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile

#: OffPolicyConfig fields the command line may override (the config's defaults otherwise).
TUNABLE = ("copies_factor", "batch_size", "updates_per_step", "buffer_size")

CHILD = r"""
import json, resource, sys, time
import torch
args = json.loads(sys.argv[1])
torch.set_num_threads(1)
t0 = time.perf_counter()
if args["algo"] == "mappo":
    from rl.sim.config import EnvOptions
    from rl.training.train import TrainConfig, train
    cfg = TrainConfig(scenario=args["scenario"], timesteps=args["timesteps"], out=args["out"],
                      eval_every=0, checkpoint_every=0, final_eval_episodes=0,
                      progress_bar=False, tensorboard=False,
                      options=EnvOptions(actions="continuous"))
    steps = train(cfg).timesteps
else:
    from rl.offpolicy.config import OffPolicyConfig
    from rl.offpolicy.train import train_offpolicy
    cfg = OffPolicyConfig(algo=args["algo"], scenario=args["scenario"],
                          timesteps=args["timesteps"], out=args["out"], learning_starts=0,
                          checkpoint_every=0, final_eval_episodes=0, progress_bar=False,
                          **args["overrides"])
    steps = train_offpolicy(cfg).timesteps
wall = time.perf_counter() - t0
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"steps": steps, "wall": wall, "rss": rss}))
"""


def run(args: argparse.Namespace, algo: str) -> dict[str, float]:
    """Train ``algo`` once in a subprocess; agent-steps, wall seconds and peak RSS (MiB)."""
    with tempfile.TemporaryDirectory() as tmp:
        given = {k: getattr(args, k) for k in TUNABLE if getattr(args, k) is not None}
        spec = {"algo": algo, "scenario": args.scenario, "timesteps": args.timesteps,
                "out": tmp, "overrides": given}  # fmt: skip
        proc = subprocess.run([sys.executable, "-c", CHILD, json.dumps(spec)],
                              capture_output=True, text=True, check=True)  # fmt: skip
        out: dict[str, float] = json.loads(proc.stdout.strip().splitlines()[-1])
        return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--timesteps", type=int, default=40960)
    ap.add_argument("--scenario", default="paper-s")
    for name in TUNABLE:  # default: OffPolicyConfig's own
        ap.add_argument("--" + name.replace("_", "-"), type=int, default=None)
    ap.add_argument("--with-ppo", action="store_true")
    args = ap.parse_args()
    algos = ["matd3", "maddpg", *(["mappo"] if args.with_ppo else [])]
    print("| learner | scenario | agent-steps | wall s (incl. start-up) | agent-steps/s | "
          "peak RSS MiB |\n| --- | --- | ---: | ---: | ---: | ---: |")  # fmt: skip
    for algo in algos:
        r = run(args, algo)
        print(f"| {algo} | {args.scenario} | {r['steps']:.0f} | {r['wall']:.1f} | "
              f"{r['steps'] / r['wall']:,.0f} | {r['rss']:.0f} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
