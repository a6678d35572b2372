"""The paper's RL results reproduced: Table 2 over 3 training seeds, and the runs of Figures 4-6.

Usage::

    .venv/bin/python benchmarks/bench_table2.py --measure 30000      # learner speeds first
    .venv/bin/python benchmarks/bench_table2.py --budget 250000      # train + evaluate
    .venv/bin/python benchmarks/bench_table2.py --table              # print Table 2 only
    .venv/bin/python benchmarks/bench_table2.py --ship 0             # seed 0 -> rl/policies
    .venv/bin/python tools/rl_figures.py                              # Figures 4-6

For each learner (MAPPO, IPPO, MATD3, MADDPG) and training seed, one policy is trained on the
mixed scenarios (3 paper-s + 2 paper-m + 1 paper-l + 1 variant copies, the shipped policies'
setting) for the SAME number of agent-steps, each training in its own subprocess (so its peak
memory, ``ru_maxrss``, is its own), into ``runs/table2/<method>-s<seed>/``. Every policy then
flies 100 evaluation episodes on each of paper-s, paper-m and paper-l with the seeds and the
code of ``planner rl-eval`` (:func:`rl.evaluation.tables.evaluate_controller`, episode seeds
from ``EVAL_SEED``), as do the scripted and random controllers. Figure 4's extra run is MAPPO
with 10x the default proximity and collision penalties (``mappo-high-s<seed>``), evaluated under
the default reward so that both are scored alike.

Every finished job (a training with its curve and sidecar numbers, or one evaluation row with
its per-episode rewards) is appended to ``benchmarks/results/table2.json`` at once; a rerun
skips the finished ones, so an interrupted run continues where it stopped. One process works
at a time (the machine is shared). Aggregation and figures: ``tools/rl_figures.py``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
from rl_figures import load_results, save_results, table2_markdown, train_markdown  # noqa: E402

METHODS = ("mappo", "ippo", "matd3", "maddpg")
PPO_CRITIC = {"mappo": "central", "ippo": "local"}
BASELINES = ("scripted", "random")
SIZES = ("paper-s", "paper-m", "paper-l")
#: Figure 4's "high" penalty: this many times the default proximity and collision weights.
HIGH_FACTOR = 10.0
#: Sizes the high-penalty run (and its adjusted twin) is evaluated on for Figure 4.
FIG4_SIZES = ("paper-s", "paper-m")
#: The learners' hyperparameters, pinned to the defaults the seed-0 runs of 2026-12-15 17:00 UTC
#: trained with, so that every seed trains alike while the defaults may still move.
PPO_PINNED = {"n_steps": 128, "batch_size": 1024, "n_epochs": 5, "learning_rate": 5e-4,
              "ent_coef": 0.0, "gamma": 0.99, "gae_lambda": 0.95, "clip_range": 0.2,
              "vf_coef": 0.5, "max_grad_norm": 1.0, "imitation_steps": 0,
              "critic_warmup": 0, "actor": "mlp", "actor_hidden": 64,
              "imitation_rounds": 1}  # fmt: skip
OFF_PINNED = {"copies_factor": 4, "buffer_size": 50_000, "batch_size": 128,
              "updates_per_step": 1, "learning_starts": 5_000, "actor_lr": 3e-4,
              "critic_lr": 1e-3, "gamma": 0.99, "tau": 0.005, "hidden": 64,
              "critic_hidden": 128, "noise_init": 0.3, "noise_end": 0.05,
              "noise_decay_steps": 150_000, "policy_noise": 0.2, "noise_clip": 0.5,
              "policy_delay": 2, "max_grad_norm": 1.0, "reward_scale": 1.0}  # fmt: skip
RESULTS = ROOT / "benchmarks/results/table2.json"
RUNS = ROOT / "runs/table2"


def base_options() -> Any:
    """The EnvOptions every learner trains with: the PPO path's default (continuous)."""
    from rl.training.train import TrainConfig

    return TrainConfig().options


def run_options(variant: str) -> Any:
    """Options of a training variant: ``""`` (default reward) or ``"high"`` (Figure 4)."""
    opt = base_options()
    if variant == "high":
        rew = opt.reward
        rew = dataclasses.replace(rew, proximity=rew.proximity * HIGH_FACTOR,
                                  collision=rew.collision * HIGH_FACTOR)  # fmt: skip
        opt = dataclasses.replace(opt, reward=rew)
    return opt


def run_name(method: str, seed: int, variant: str = "") -> str:
    """``mappo-s0``, ``mappo-high-s0``."""
    return f"{method}-{variant}-s{seed}" if variant else f"{method}-s{seed}"


# -- training (in a child process) ------------------------------------------------------------
def _known(cls: Any, values: dict[str, Any]) -> dict[str, Any]:
    """The pinned ``values`` that ``cls`` (a config dataclass) still has fields for."""
    names = {f.name for f in dataclasses.fields(cls)}
    return {k: v for k, v in values.items() if k in names}


def train_child(spec: dict[str, Any]) -> dict[str, Any]:
    """Train one policy as ``spec`` says; returns its wall time, steps and peak memory."""
    import torch

    torch.set_num_threads(1)
    method, out, budget = spec["method"], spec["out"], int(spec["budget"])
    common = {"scenario": "mixed", "timesteps": budget, "seed": int(spec["seed"]), "out": out,
              "eval_every": int(spec["eval_every"]), "eval_episodes": int(spec["eval_episodes"]),
              "final_eval_episodes": 0, "checkpoint_every": 0, "progress_bar": False,
              "options": run_options(spec["variant"])}  # fmt: skip
    t0 = time.perf_counter()
    if method in PPO_CRITIC:
        from rl.training.train import TrainConfig, train

        hyper = _known(TrainConfig, PPO_PINNED)
        res: Any = train(TrainConfig(critic=PPO_CRITIC[method], tensorboard=False, **common,
                                     **hyper))  # fmt: skip
    else:
        from rl.offpolicy.config import OffPolicyConfig
        from rl.offpolicy.train import train_offpolicy

        res = train_offpolicy(OffPolicyConfig(algo=method, **common,
                                              **_known(OffPolicyConfig, OFF_PINNED)))  # fmt: skip
    side = json.loads((Path(out) / "policy.json").read_text())
    return {
        "timesteps": int(res.timesteps),
        "wall_s": float(side["wall_s"]),
        "process_s": round(time.perf_counter() - t0, 1),
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1),
        "interrupted": bool(res.interrupted),
        "command": side["command"],
    }


def spawn_train(spec: dict[str, Any]) -> dict[str, Any]:
    """Run :func:`train_child` in a fresh interpreter; its result plus the run's curve."""
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    cmd = [sys.executable, __file__, "--child", json.dumps(spec)]
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"training {spec['out']} failed:\n{proc.stderr[-4000:]}")
    result: dict[str, Any] = json.loads(proc.stdout.strip().splitlines()[-1])
    hist = json.loads((Path(spec["out"]) / "curve.json").read_text())
    result["curve"] = hist["curve"]
    result["evaluations"] = hist["evaluations"]
    return result


# -- evaluation (in this process) -------------------------------------------------------------
class EpisodeRecorder:
    """A controller wrapper that keeps every episode's team return (for the box plots).

    :func:`rl.evaluation.tables.evaluate_controller` reports only the mean; this wrapper
    shadows each episode's ``sim.step`` to add up the same rewards in the same order, so the
    mean of :attr:`returns` equals the row's ``average_reward`` (checked by the caller).
    """

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.name: str = inner.name
        self.returns: list[float] = []

    def reset(self, sim: Any, rng: np.random.Generator) -> None:
        """Start a new episode's sum and wrap this episode's simulation."""
        self.inner.reset(sim, rng)
        self.returns.append(0.0)
        step: Callable[[np.ndarray], tuple[np.ndarray, bool, bool]] = sim.step

        def counted(actions: np.ndarray) -> tuple[np.ndarray, bool, bool]:
            r, terminated, truncated = step(actions)
            self.returns[-1] += float(r.sum())
            return r, terminated, truncated

        setattr(sim, "step", counted)  # noqa: B010 - an instance attribute, this sim only

    def actions(self, sim: Any) -> np.ndarray:
        """The wrapped controller's actions."""
        return np.asarray(self.inner.actions(sim))


def controller(method: str, run: Path | None) -> tuple[Any, Any]:
    """``(controller, options)`` as ``planner rl-eval`` builds them (:mod:`rl.commands`)."""
    from rl.agents.scripted import PolicyController, RandomController, ScriptedController

    if method == "scripted":
        return ScriptedController(), base_options()
    if method == "random":
        return RandomController(), base_options()
    assert run is not None
    if method in PPO_CRITIC:
        from rl.agents.policy import load_policy

        pol: Any = load_policy(run / "policy.zip")
        label = f"{method} {PPO_CRITIC[method]} critic [{run.name}]"
    else:
        from rl.offpolicy.policy import load_offpolicy

        pol = load_offpolicy(run)
        label = f"{method} centralised critic [{run.name}]"
    return PolicyController(pol, label), pol.options


def evaluate(method: str, run: Path | None, size: str, episodes: int,
             default_reward: bool = False) -> dict[str, Any]:  # fmt: skip
    """One evaluation row with its per-episode rewards."""
    from rl.evaluation.tables import EVAL_SEED, evaluate_controller
    from rl.sim.config import RewardConfig

    ctl, options = controller(method, run)
    if default_reward:
        options = dataclasses.replace(options, reward=RewardConfig())
    rec = EpisodeRecorder(ctl)
    t0 = time.perf_counter()
    row = evaluate_controller(rec, size, episodes, seed=EVAL_SEED, options=options).to_dict()
    if not np.isclose(np.mean(rec.returns), row["average_reward"], rtol=1e-9, atol=1e-9):
        raise RuntimeError(f"episode returns of {method} on {size} do not add up to the row")
    return {"row": row, "episode_rewards": [round(r, 4) for r in rec.returns],
            "eval_s": round(time.perf_counter() - t0, 1), "eval_seed": EVAL_SEED}  # fmt: skip


# -- the job list -----------------------------------------------------------------------------
def jobs(args: argparse.Namespace) -> list[dict[str, Any]]:
    """Every job in the order run: seed 0 of every learner first (the shipped policies)."""
    out: list[dict[str, Any]] = [
        {"id": f"eval/{b}/{size}", "kind": "eval", "method": b, "seed": None, "size": size}
        for b in BASELINES for size in SIZES
    ]  # fmt: skip
    for seed in args.seeds:
        variants = [("", m) for m in args.methods]
        if seed in args.fig4_seeds:
            variants.append(("high", "mappo"))
        for variant, m in variants:
            name = run_name(m, seed, variant)
            out.append({"id": f"train/{name}", "kind": "train", "method": m, "seed": seed,
                        "variant": variant, "run": name})  # fmt: skip
            sizes = FIG4_SIZES if variant else SIZES
            out += [{"id": f"eval/{name}/{s}", "kind": "eval", "method": m, "seed": seed,
                     "variant": variant, "run": name, "size": s} for s in sizes]  # fmt: skip
        if seed in args.fig4_seeds:  # the adjusted twin under the same default-reward scoring
            out += [{"id": f"eval/mappo-s{seed}-fig4/{s}", "kind": "eval", "method": "mappo",
                     "seed": seed, "variant": "adjusted", "run": f"mappo-s{seed}", "size": s}
                    for s in FIG4_SIZES]  # fmt: skip
    return out


def run_job(job: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """Do one job; the record appended to the results."""
    if job["kind"] == "train":
        spec = {"method": job["method"], "seed": job["seed"], "variant": job["variant"],
                "budget": args.budget, "out": str(args.runs / job["run"]),
                "eval_every": max(1, args.budget // args.curve_points),
                "eval_episodes": args.curve_episodes}  # fmt: skip
        return {**job, "budget": args.budget, **spawn_train(spec)}
    run = args.runs / job["run"] if "run" in job else None
    fig4 = job.get("variant") in ("high", "adjusted")
    return {**job, **evaluate(job["method"], run, job["size"], args.episodes, fig4)}


def run_with_retries(job: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """:func:`run_job`, tried up to 3 times a minute apart: the checkout is shared with other
    developers, whose half-saved edits can break an import for a moment."""
    for attempt in range(3):
        try:
            return run_job(job, args)
        except Exception as exc:  # reported, then retried or raised
            print(f"{job['id']} failed (attempt {attempt + 1}): {exc}", flush=True)
            if attempt == 2:
                raise
            time.sleep(60)
    raise AssertionError("unreachable")


def git_state() -> str:
    """``HEAD`` and whether the checkout had uncommitted changes (the code a job ran)."""

    def git(*a: str) -> str:
        return subprocess.run(["git", *a], cwd=ROOT, capture_output=True, text=True).stdout

    dirty = bool(git("status", "--porcelain", "--untracked-files=no", "--", "rl").strip())
    return git("rev-parse", "--short", "HEAD").strip() + ("+dirty rl/" if dirty else "")


def check_budget(data: dict[str, Any], budget: int) -> None:
    """A results file holds one budget: refuse to mix another one into it."""
    old = data["meta"].get("budget")
    if old is not None and old != budget:
        raise SystemExit(f"{RESULTS} holds budget {old}; pass --results for budget {budget}")


def run_all(args: argparse.Namespace) -> None:
    """Run every job not yet in the results file, one at a time, saving after each."""
    import torch

    torch.set_num_threads(1)
    data = load_results(args.results)
    check_budget(data, args.budget)
    command = " ".join([".venv/bin/python benchmarks/bench_table2.py", *sys.argv[1:]])
    data["meta"].update({"budget": args.budget, "episodes": args.episodes,
                         "curve_points": args.curve_points,
                         "curve_episodes": args.curve_episodes,
                         "high_factor": HIGH_FACTOR, "command": command})  # fmt: skip
    done = {j["id"] for j in data["jobs"]}
    for job in jobs(args):
        if job["id"] in done:
            continue
        t0 = time.strftime("%H:%M:%S", time.gmtime())
        record = run_with_retries(job, args)
        record["finished_utc"] = time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime())
        record["git"] = git_state()
        data["jobs"].append(record)
        save_results(args.results, data)
        print(f"[{t0} -> {record['finished_utc'][11:]}] {job['id']}", flush=True)
    print(table2_markdown(data))
    print(train_markdown(data))


def measure(args: argparse.Namespace) -> None:
    """Agent-steps/s of every learner on the mixed scenarios (no evaluation), to pick a budget."""
    rows = []
    for m in args.methods:
        spec = {"method": m, "seed": 0, "variant": "", "budget": args.measure,
                "out": str(args.runs.parent / "table2-measure" / m), "eval_every": 0,
                "eval_episodes": 1}  # fmt: skip
        res = spawn_train(spec)
        rate = res["timesteps"] / res["wall_s"]
        rows.append({"method": m, **{k: res[k] for k in ("timesteps", "wall_s", "peak_rss_mb")},
                     "agent_steps_per_s": round(rate, 1),
                     "utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime())})  # fmt: skip
        print(
            f"{m}: {res['timesteps']} agent-steps in {res['wall_s']:.1f} s = {rate:,.0f}/s, "
            f"peak {res['peak_rss_mb']:.0f} MiB",
            flush=True,
        )
    out = args.results.with_name("table2-measure.json")
    save_results(out, {"meta": {"command": " ".join(sys.argv)}, "jobs": rows})


def ship(args: argparse.Namespace) -> None:
    """Copy seed ``args.ship``'s MATD3 and MADDPG policies to ``rl/policies/mixed-<algo>.*``.

    The sidecar keeps the training's own (command, seed, agent-steps, wall time, peak memory,
    options, hyperparameters) and gains this benchmark's command and its 100-episode
    evaluation rows on paper-s, paper-m and paper-l (the same as ``planner rl-eval``'s).
    """
    import shutil

    data = load_results(args.results)
    dest = ROOT / "rl/policies"
    for algo in ("matd3", "maddpg"):
        name = run_name(algo, args.ship)
        run = args.runs / name
        side = json.loads((run / "policy.json").read_text())
        rows = [j["row"] for j in data["jobs"] if j["id"] in {f"eval/{name}/{s}" for s in SIZES}]
        trained = next(j for j in data["jobs"] if j["id"] == f"train/{name}")
        side.update({"evaluation": rows, "benchmark": data["meta"]["command"],
                     "benchmark_run": name, "trained_utc": trained["finished_utc"],
                     "code": trained["git"]})  # fmt: skip
        shutil.copyfile(run / "policy.pt", dest / f"mixed-{algo}.pt")
        (dest / f"mixed-{algo}.json").write_text(json.dumps(side, indent=2) + "\n")
        shutil.copyfile(run / "curve.json", dest / f"mixed-{algo}.curve.json")
        print(f"{run} -> {dest / f'mixed-{algo}.pt'} ({len(rows)} evaluation rows)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--budget", type=int, default=250_000, help="agent-steps per training")
    ap.add_argument("--seeds", type=lambda s: [int(x) for x in s.split(",")], default=[0, 1, 2])
    ap.add_argument("--methods", type=lambda s: s.split(","), default=list(METHODS))
    ap.add_argument("--fig4-seeds", type=lambda s: [int(x) for x in s.split(",") if x],
                    default=[0])  # fmt: skip
    ap.add_argument("--episodes", type=int, default=100, help="evaluation episodes per row")
    ap.add_argument("--curve-points", type=int, default=8, help="evaluations during training")
    ap.add_argument("--curve-episodes", type=int, default=10, help="episodes per such evaluation")
    ap.add_argument("--results", type=Path, default=RESULTS)
    ap.add_argument("--runs", type=Path, default=RUNS)
    ap.add_argument("--measure", type=int, default=0, help="only time each learner this long")
    ap.add_argument("--table", action="store_true", help="only print the tables of --results")
    ap.add_argument("--ship", type=int, help="copy this seed's MATD3/MADDPG to rl/policies")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(train_child(json.loads(args.child))))
    elif args.table:
        data = load_results(args.results)
        print(table2_markdown(data))
        print(train_markdown(data))
    elif args.ship is not None:
        ship(args)
    elif args.measure:
        measure(args)
    else:
        run_all(args)


if __name__ == "__main__":
    main()
