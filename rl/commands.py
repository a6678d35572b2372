"""The RL commands of the ``planner`` CLI: ``train`` and ``rl-eval``.

The main CLI calls :func:`register` on its Typer app. Bad input raises
:class:`planner.model.errors.InputError`, which the main CLI turns into exit status 2.
``planner train --algo mappo|ippo`` runs the PPO path (:mod:`rl.training.train`, central or
local critic), ``--algo matd3|maddpg`` the off-policy learners (:mod:`rl.offpolicy.train`).
Everything heavy (torch, SB3, TorchRL, numba) is imported inside the commands, so that
importing the CLI stays light.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Annotated, Any

import typer

from planner.model.errors import InputError
from rl.sim.config import PAPER_SCENARIOS
from rl.training.device import check_device

EVAL_METHODS = ("mappo", "ippo", "matd3", "maddpg", "scripted", "random")
ALGOS = ("mappo", "ippo", "matd3", "maddpg")
#: The PPO path's critic for each PPO algorithm (``--critic`` is the older spelling).
PPO_CRITIC = {"mappo": "central", "ippo": "local"}


def default_policy_path(scenario: str, critic: str = "central") -> Path | None:
    """The shipped PPO policy used for ``scenario``.

    Central critic: ``paper-s`` for paper-s, ``mixed`` otherwise. Local critic (IPPO):
    ``<that>-ippo`` when shipped, else ``paper-s-ippo``.
    """
    from rl.agents.files import POLICY_DIR

    base = "paper-s" if scenario == "paper-s" else "mixed"
    if critic == "central":
        names = [base, "paper-s", "mixed"]
    else:
        names = [f"{base}-ippo", "paper-s-ippo", "mixed-ippo"]
    for name in names:
        p = POLICY_DIR / f"{name}.zip"
        if p.exists():
            return p
    return None


def default_offpolicy_path(scenario: str, algo: str) -> Path | None:
    """The shipped MATD3 / MADDPG actor for ``scenario`` (``<base>-<algo>.pt``), if any."""
    from rl.agents.files import POLICY_DIR

    base = "paper-s" if scenario == "paper-s" else "mixed"
    for name in (f"{base}-{algo}", f"mixed-{algo}", f"paper-s-{algo}"):
        p = POLICY_DIR / f"{name}.pt"
        if p.exists():
            return p
    return None


def _controller(method: str, scenario: str, given: str | None) -> tuple[Any, Any] | None:
    """``(controller, options)`` for a learned ``method``; None when it has no policy."""
    from rl.agents.scripted import PolicyController

    if method in PPO_CRITIC:
        from rl.agents.policy import load_policy

        path = Path(given) if given else default_policy_path(scenario, PPO_CRITIC[method])
        if path is None:
            return None
        pol: Any = load_policy(path)
        label = "mappo central critic" if method == "mappo" else "ippo local critic"
    else:
        from rl.offpolicy.policy import load_offpolicy

        path = Path(given) if given else default_offpolicy_path(scenario, method)
        if path is None:
            return None
        pol = load_offpolicy(path)
        label = f"{method} centralised critic"
    return PolicyController(pol, f"{label} [{path.stem}]"), pol.options


def run_eval(
    scenario: str,
    episodes: int,
    policy: str | None = None,
    ippo_policy: str | None = None,
    seed: int | None = None,
    methods: tuple[str, ...] = EVAL_METHODS,
    matd3_policy: str | None = None,
    maddpg_policy: str | None = None,
    assignment: str = "lpt",
) -> list[dict[str, object]]:
    """Evaluate the methods on ``scenario``: JSON-ready rows (:mod:`rl.evaluation.tables`).

    A learned method (``mappo``, ``ippo``, ``matd3``, ``maddpg``) gets a row when its policy
    is given or shipped; ``scripted`` and ``random`` always do. Every row flies the same
    task: ``assignment`` (:attr:`rl.sim.config.EnvOptions.assignment`; ``"lpt"``, the
    planner's setting, by default, ``"free"`` for the paper's Table 2), the other options
    being the policy's own.
    """
    from rl.agents.scripted import Controller, RandomController, ScriptedController
    from rl.evaluation.tables import EVAL_SEED, evaluate_controller
    from rl.sim.config import EnvOptions

    task = EnvOptions(assignment=assignment)  # type: ignore[arg-type]  # validates it

    if scenario not in PAPER_SCENARIOS:
        raise InputError(
            f"unknown scenario (choose {', '.join(PAPER_SCENARIOS)})", field="scenario", id=scenario
        )
    if episodes < 1:
        raise InputError("must be >= 1", field="episodes", id=str(episodes))
    given = {"mappo": policy, "ippo": ippo_policy, "matd3": matd3_policy,
             "maddpg": maddpg_policy}  # fmt: skip
    rows = []
    for method in methods:
        ctl: Controller
        options = task
        if method in given:
            found = _controller(method, scenario, given[method])
            if found is None:
                continue
            ctl, own = found
            options = dataclasses.replace(own, assignment=task.assignment)
        elif method == "scripted":
            ctl = ScriptedController()
        else:
            ctl = RandomController()
        row = evaluate_controller(
            ctl, scenario, episodes, seed=EVAL_SEED if seed is None else seed, options=options
        )
        rows.append(row)
    return [r.to_dict() for r in rows]


def resolve_algo(algo: str, critic: str | None) -> str:
    """The algorithm of ``--algo`` and the older ``--critic`` (``--critic local`` = ippo).

    Raises
    ------
    planner.model.errors.InputError
        Unknown algorithm or critic, or a critic that contradicts the algorithm.
    """
    if algo not in ALGOS:
        raise InputError(f"unknown algorithm (choose {', '.join(ALGOS)})", field="algo", id=algo)
    if critic is None:
        return algo
    if critic not in ("central", "local"):
        raise InputError("must be 'central' or 'local'", field="critic", id=critic)
    if algo == "mappo" and critic == "local":
        return "ippo"
    # ippo's critic is local; mappo's, matd3's and maddpg's are central
    if critic != PPO_CRITIC.get(algo, "central"):
        raise InputError(f"--algo {algo} does not take --critic {critic}", field="critic",
                         id=critic)  # fmt: skip
    return algo


def reward_overrides(items: list[str]) -> dict[str, float]:
    """``--reward KEY=VALUE`` items as RewardConfig overrides.

    Raises
    ------
    InputError
        For an item without ``=``, an unknown weight or a value that is not a number.
    """
    from rl.sim.config import RewardConfig

    names = {f.name for f in dataclasses.fields(RewardConfig)}
    found: dict[str, float] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in names:
            raise InputError(f"expected KEY=VALUE with KEY one of {', '.join(sorted(names))}",
                             field="reward", id=item)  # fmt: skip
        try:
            found[key] = float(value)
        except ValueError:
            raise InputError("not a number", field=f"reward.{key}", id=value) from None
    return found


def _train_ppo(algo: str, scenario: str, timesteps: int, seed: int, out: str, resume: bool,
               progress: bool, device: str, tuning: dict[str, Any] | None = None,
               reward: dict[str, float] | None = None, assignment: str = "free",
               clearance_km: float = 0.0) -> None:  # fmt: skip
    """``planner train --algo mappo|ippo``: the PPO path (``tuning``: learning rate,
    imitation warm start and critic warm-up; ``reward``: RewardConfig overrides)."""
    from rl.sim.config import EnvOptions, RewardConfig
    from rl.training.train import TRAIN_SCENARIOS, TrainConfig, train

    if scenario not in TRAIN_SCENARIOS:
        raise InputError(
            f"unknown scenario (choose {', '.join(TRAIN_SCENARIOS)})", field="scenario", id=scenario
        )
    extra: dict[str, Any] = {}
    if "device" in {f.name for f in dataclasses.fields(TrainConfig)}:
        extra["device"] = device
    elif device != "cpu":
        raise InputError("this PPO path trains on the CPU only", field="device", id=device)
    extra.update({k: v for k, v in (tuning or {}).items() if v is not None})
    if reward or assignment != "free" or clearance_km:
        extra["options"] = EnvOptions(reward=RewardConfig(**(reward or {})),
                                      assignment=assignment,  # type: ignore[arg-type]
                                      clearance_km=clearance_km)  # fmt: skip
    cfg = TrainConfig(scenario=scenario, timesteps=timesteps, seed=seed, out=out,
                      critic=PPO_CRITIC[algo], resume=resume, progress_bar=progress,
                      **extra)  # fmt: skip
    res = train(cfg)
    state = "interrupted, checkpoint saved" if res.interrupted else "done"
    typer.echo(f"{state}: {res.timesteps} agent-steps in {res.wall_s:.0f} s -> {res.policy_path}")
    for row in res.final:
        typer.echo(f"  {row['scenario']}: reward {row['average_reward']:.2f}, "
                   f"delivered {row['delivered_pct']:.1f}%")  # fmt: skip


def _train_offpolicy(algo: str, scenario: str, timesteps: int, seed: int, out: str,
                     resume: bool, progress: bool, device: str, assignment: str = "free",
                     clearance_km: float = 0.0) -> None:  # fmt: skip
    """``planner train --algo matd3|maddpg``: the TorchRL path."""
    from rl.offpolicy.config import OffPolicyConfig
    from rl.offpolicy.train import train_offpolicy
    from rl.sim.config import EnvOptions

    options = EnvOptions(actions="continuous", assignment=assignment,  # type: ignore[arg-type]
                         clearance_km=clearance_km)  # fmt: skip
    cfg = OffPolicyConfig(algo=algo, scenario=scenario, timesteps=timesteps, seed=seed,  # type: ignore[arg-type]
                          out=out, resume=resume, progress_bar=progress,
                          device=device, options=options)  # type: ignore[arg-type]  # fmt: skip
    res = train_offpolicy(cfg)
    state = "interrupted, checkpoint saved" if res.interrupted else "done"
    typer.echo(f"{state}: {res.timesteps} agent-steps in {res.wall_s:.0f} s "
               f"({res.agent_steps_per_s:,.0f} agent-steps/s, peak {res.peak_rss_mb:.0f} MiB) "
               f"-> {res.policy_path}")  # fmt: skip
    for row in res.final:
        typer.echo(f"  {row['scenario']}: reward {row['average_reward']:.2f}, "
                   f"delivered {row['delivered_pct']:.1f}%")  # fmt: skip


def register(app: typer.Typer) -> None:
    """Add the ``train`` and ``rl-eval`` commands to ``app``."""

    @app.command("train")
    def train_cmd(
        scenario: Annotated[
            str, typer.Option(help="paper-s | paper-m | paper-l | mixed")
        ] = "paper-s",
        timesteps: Annotated[int, typer.Option(help="agent-steps to train")] = 200_000,
        seed: Annotated[int, typer.Option()] = 0,
        out: Annotated[
            str | None,
            typer.Option(help="run directory (default runs/ppo; runs/matd3, runs/maddpg)"),
        ] = None,
        algo: Annotated[str, typer.Option(help="mappo | ippo | matd3 | maddpg")] = "mappo",
        critic: Annotated[
            str | None, typer.Option(help="older spelling: central (mappo) | local (ippo)")
        ] = None,
        device: Annotated[str, typer.Option(help="cpu | cuda | auto (cuda if seen)")] = "cpu",
        resume: Annotated[bool, typer.Option(help="continue from OUT/checkpoint")] = False,
        progress: Annotated[bool, typer.Option(help="rich progress bar")] = True,
        learning_rate: Annotated[
            float | None, typer.Option(help="PPO learning rate (mappo, ippo)")
        ] = None,
        imitation_steps: Annotated[
            int | None, typer.Option(help="drone-steps of imitation warm start (mappo, ippo)")
        ] = None,
        critic_warmup: Annotated[
            int | None, typer.Option(help="agent-steps training the critic alone (mappo, ippo)")
        ] = None,
        actor: Annotated[
            str | None,
            typer.Option(
                help="continuous actor head: pointer-turn (default) | pointer | mlp (mappo, ippo)"
            ),
        ] = None,
        turn_scores: Annotated[
            str | None,
            typer.Option(help="pointer-turn head: closeness (default) | mlp (mappo, ippo)"),
        ] = None,
        reward: Annotated[
            list[str] | None,
            typer.Option(
                metavar="KEY=VALUE", help="a RewardConfig weight (repeatable; mappo, ippo)"
            ),
        ] = None,
        imitation_rounds: Annotated[
            int | None, typer.Option(help="imitation rounds, DAgger after the first (mappo, ippo)")
        ] = None,
        update_threads: Annotated[
            int | None,
            typer.Option(
                help="torch threads of each PPO update product (mappo, ippo; "
                "1: actor and critic side by side)"
            ),
        ] = None,
        assignment: Annotated[
            str, typer.Option(help="free (paper) | lpt: drones serve their LPT customers")
        ] = "free",
        clearance_km: Annotated[
            float, typer.Option(help="clearance of the waypoint paths from the walls (km)")
        ] = 0.0,
    ) -> None:
        """Train a shared drone policy: MAPPO / IPPO (SB3 PPO) or MATD3 / MADDPG (TorchRL)."""
        name = resolve_algo(algo, critic)
        check_device(device)
        run_dir = out if out is not None else ("runs/ppo" if name in PPO_CRITIC else f"runs/{name}")
        weights = reward_overrides(reward or [])
        tuning = {"learning_rate": learning_rate, "imitation_steps": imitation_steps,
                  "critic_warmup": critic_warmup, "actor": actor, "turn_scores": turn_scores,
                  "imitation_rounds": imitation_rounds,
                  "update_threads": update_threads}  # fmt: skip
        if name in PPO_CRITIC:
            _train_ppo(name, scenario, timesteps, seed, run_dir, resume, progress, device,
                       tuning, weights, assignment, clearance_km)  # fmt: skip
            return
        if weights or any(v is not None for v in tuning.values()):
            raise InputError("PPO settings only (mappo, ippo)", field="algo", id=name)
        _train_offpolicy(name, scenario, timesteps, seed, run_dir, resume, progress, device,
                         assignment, clearance_km)  # fmt: skip

    @app.command("rl-eval")
    def rl_eval_cmd(
        scenario: Annotated[str, typer.Option(help="paper-s | paper-m | paper-l")] = "paper-s",
        episodes: Annotated[int, typer.Option()] = 100,
        as_json: Annotated[bool, typer.Option("--json", help="print JSON rows")] = False,
        policy: Annotated[str | None, typer.Option(help="MAPPO policy .zip")] = None,
        ippo_policy: Annotated[str | None, typer.Option(help="IPPO policy .zip")] = None,
        matd3_policy: Annotated[str | None, typer.Option(help="MATD3 policy .pt / run dir")] = None,
        maddpg_policy: Annotated[
            str | None, typer.Option(help="MADDPG policy .pt / run dir")
        ] = None,
        out: Annotated[str | None, typer.Option(help="write a Markdown table here")] = None,
        seed: Annotated[int | None, typer.Option(help="first episode seed")] = None,
        assignment: Annotated[
            str, typer.Option(help="lpt (drones fly their LPT customers) | free (paper)")
        ] = "lpt",
    ) -> None:
        """Table 2 style evaluation: MAPPO, IPPO, MATD3, MADDPG, scripted and random."""
        from rl.evaluation.tables import EvalRow, markdown_table

        rows = run_eval(scenario, episodes, policy, ippo_policy, seed,
                        matd3_policy=matd3_policy, maddpg_policy=maddpg_policy,
                        assignment=assignment)  # fmt: skip
        table = markdown_table([EvalRow(**{k: (float("nan") if v is None else v)
                                           for k, v in r.items()}) for r in rows])  # type: ignore[arg-type]  # fmt: skip
        if out:
            Path(out).write_text(table)
        if as_json:
            typer.echo(json.dumps(rows, indent=2))
        else:
            typer.echo(table)
