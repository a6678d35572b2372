"""Why the default actor head is ``pointer-turn``: the teacher's clone with each head.

Usage::

    .venv/bin/python benchmarks/bench_turn_head.py [--episodes 100] [--out DIR]

Each variant imitates the teacher (:mod:`rl.training.teacher`) with the shipped MAPPO
recipe's imitation (3 DAgger rounds of 200,000 drone-steps, LPT assignment, 1 m clearance,
seed 1) and no PPO: ``planner train``'s own path with one rollout during which only the
critic trains (``critic_warmup`` beyond the budget), so the saved actor is the clone. Then:

* how often the clone names the teacher's turn where the teacher turned, on 100,000
  teacher-flown drone-steps of paper-m and of paper-l (demonstration seed 12345; the pointer
  head has no turns to name);
* average reward and collisions per episode over ``--episodes`` evaluation episodes per size
  (``planner rl-eval``'s seeds), and the scripted controller's on the same episodes.

Variants: ``pointer`` (no turns), ``pointer-turn`` with turn scores from the MLP alone,
the same with the turned steps weighted 8x in the cross-entropy, and ``pointer-turn`` with
the closeness features (the default).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import torch as th

import rl.training.imitation as imitation
from rl.agents.heads import pointer_parts
from rl.agents.numpy_actor import load_actor
from rl.agents.policy import load_policy
from rl.agents.scripted import PolicyController, ScriptedController
from rl.evaluation.tables import evaluate_controller
from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.training.imitation import teacher_demos
from rl.training.train import TrainConfig, train

OPTIONS = EnvOptions(assignment="lpt", clearance_km=0.001)
#: name -> (actor head, closeness features, cross-entropy weight of a turn)
VARIANTS: dict[str, tuple[str, bool, float]] = {
    "pointer": ("pointer", False, 1.0),
    "pointer-turn, MLP scores": ("pointer-turn", False, 1.0),
    "pointer-turn, MLP scores, turns 8x": ("pointer-turn", False, 8.0),
    "pointer-turn with closeness features": ("pointer-turn", True, 1.0),
}
SIZES = ("paper-s", "paper-m", "paper-l")


def clone(name: str, out: Path) -> Path:
    """Train the variant's clone into ``out``; its ``policy.zip``."""
    head, features, weight = VARIANTS[name]
    imitation.TURN_WEIGHT = weight  # the ablation's weight, for this clone only
    cfg = TrainConfig(scenario="mixed", timesteps=6272, seed=1, out=str(out), critic="central",
                      imitation_steps=200_000, imitation_rounds=3, critic_warmup=10**9,
                      actor=head, turn_scores="closeness" if features else "mlp",
                      options=OPTIONS, eval_every=0, final_eval_episodes=0,
                      checkpoint_every=0, progress_bar=False, tensorboard=False)  # fmt: skip
    try:
        train(cfg)
    finally:
        imitation.TURN_WEIGHT = 1.0
    return out / "policy.zip"


def turn_accuracy(zip_path: Path, size: str) -> float | None:
    """Share of the teacher's turned steps whose turn the clone's scores name."""
    policy = load_policy(zip_path).policy
    if not policy.turns_deg:
        return None
    demos = teacher_demos([PAPER_SCENARIOS[size]], OPTIONS, 100_000, seed=12345)
    x = th.as_tensor(demos.obs)
    with th.no_grad():
        head = policy.action_net(policy.mlp_extractor.forward_actor(x))
        turns = pointer_parts(head, x, policy.k_customers, policy.turns_deg,
                              policy.turn_geometry, policy.gap_weights)[2]  # fmt: skip
    assert turns is not None
    turned = demos.turns > 0
    return float((turns.numpy().argmax(axis=1)[turned] == demos.turns[turned]).mean())


def flown(controller: Any, episodes: int) -> dict[str, dict[str, float]]:
    """Reward and collisions per size."""
    rows = {}
    for size in SIZES:
        r = evaluate_controller(controller, size, episodes, options=OPTIONS).to_dict()
        rows[size] = {k: r[k] for k in ("average_reward", "collisions_per_episode")}
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--out", type=Path, default=Path("runs/turn-head"))
    args = ap.parse_args()
    th.set_num_threads(1)
    results: dict[str, Any] = {"scripted": flown(ScriptedController(), args.episodes)}
    for name in VARIANTS:
        t0 = time.perf_counter()
        zip_path = clone(name, args.out / name.replace(" ", "_").replace(",", ""))
        actor = load_actor(zip_path)
        assert actor is not None
        results[name] = {
            "turn_accuracy": {s: turn_accuracy(zip_path, s) for s in ("paper-m", "paper-l")},
            **flown(PolicyController(actor, name), args.episodes),
            "wall_s": round(time.perf_counter() - t0, 1),
        }
        print(name, json.dumps(results[name]), flush=True)
    print("| head | turn named (paper-m / paper-l) | reward S / M / L | collisions S / M / L |")
    print("| --- | ---: | ---: | ---: |")
    for name, r in results.items():
        acc = r.get("turn_accuracy", {})
        named = " / ".join("-" if acc.get(s) is None else f"{100 * acc[s]:.1f} %"
                           for s in ("paper-m", "paper-l")) if acc else ""  # fmt: skip
        rew = " / ".join(f"{r[s]['average_reward']:.2f}" for s in SIZES)
        col = " / ".join(f"{r[s]['collisions_per_episode']:.2f}" for s in SIZES)
        print(f"| {name} | {named} | {rew} | {col} |")
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    Path("benchmarks/results/turn_head.json").write_text(
        json.dumps({"utc": stamp, "episodes": args.episodes, "results": results}, indent=1) + "\n"
    )


if __name__ == "__main__":
    main()
