"""End-to-end PPO training speed (agent-steps per second, rollouts and updates included).

Usage::

    .venv/bin/python benchmarks/bench_ppo.py [--timesteps 40960] [--actions continuous]
                                             [--scenario paper-s] [--actor pointer-turn]
                                             [--update-threads 1] [--repeats 1]
                                             [--json FILE]

Trains the shared policy from scratch (default: paper-s, continuous actions, the trainer's
default hyperparameters) with the central and the local critic: one torch thread, no
evaluation, no checkpoints, no progress bar, no TensorBoard. A short warm-up run first pays
the process's one-off costs (torch's lazy imports when the first optimiser is built, numba
loading its cached kernels), so the figures are the training loop's own; ``--no-warm-up``
leaves them in. Prints agent-steps/s of each critic; with ``--repeats N`` each critic trains
N times, alternating central and local, and the median and range are printed (back-to-back
runs on the 2-core machine differ by up to 30 %). ``--json FILE`` appends the run (command,
UTC times, every rate) to FILE, a JSON list.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import torch as th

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


def _commit() -> str:
    """The commit of the code that ran (``+`` when the tree had changes)."""
    root = Path(__file__).resolve().parents[1]
    git = ["git", "-C", str(root)]
    head = subprocess.run([*git, "rev-parse", "--short", "HEAD"], capture_output=True,
                          text=True, check=False).stdout.strip()  # fmt: skip
    dirty = subprocess.run([*git, "status", "--porcelain", "--untracked-files=no"],
                           capture_output=True, text=True, check=False).stdout.strip()  # fmt: skip
    return head + ("+" if dirty else "")


def _machine() -> str:
    """CPU model and core count, as /proc/cpuinfo names them."""
    model = platform.processor() or platform.machine()
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    return f"{model}, {os.cpu_count()} cores, torch {th.__version__}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--timesteps", type=int, default=40960)
    ap.add_argument("--scenario", default="paper-s")
    ap.add_argument("--actions", default="continuous", choices=ACTION_SETS)
    ap.add_argument("--actor", default="pointer-turn", help="continuous actor head")
    ap.add_argument("--update-threads", type=int, default=1, help="torch threads of the update")
    ap.add_argument("--repeats", type=int, default=1, help="trainings per critic")
    ap.add_argument("--json", type=Path, help="append the run to this JSON list")
    ap.add_argument("--no-warm-up", action="store_true")
    args = ap.parse_args()
    options = EnvOptions(actions=args.actions)
    start = time.strftime("%H:%M:%S", time.gmtime())
    if not args.no_warm_up:
        run(args.scenario, 1, "central", options, args.actor)
    rates: dict[str, list[float]] = {"central": [], "local": []}
    for _ in range(args.repeats):
        for critic in rates:
            steps, wall = run(args.scenario, args.timesteps, critic, options, args.actor,
                              args.update_threads)  # fmt: skip
            rates[critic].append(round(steps / wall, 1))
    for critic, got in rates.items():
        print(f"{args.scenario} {args.actions} {args.actor} threads={args.update_threads} "
              f"critic={critic}: median {statistics.median(got):.0f} agent-steps/s "
              f"(range {min(got):.0f}-{max(got):.0f}, {len(got)} runs of "
              f"{args.timesteps} agent-steps)")  # fmt: skip
    if args.json is not None:
        record = {"command": " ".join(["benchmarks/bench_ppo.py", *sys.argv[1:]]),
                  "commit": _commit(), "machine": _machine(),
                  "date": time.strftime("%Y-%m-%d", time.gmtime()),
                  "utc": f"{start}-{time.strftime('%H:%M:%S', time.gmtime())}",
                  "actor": args.actor, "update_threads": args.update_threads,
                  "scenario": args.scenario, "rates": rates}  # fmt: skip
        runs = json.loads(args.json.read_text()) if args.json.exists() else []
        tmp = args.json.with_suffix(".tmp")
        tmp.write_text(json.dumps([*runs, record], indent=1) + "\n")
        tmp.replace(args.json)  # atomic: an interrupted write leaves the old list


if __name__ == "__main__":
    main()
