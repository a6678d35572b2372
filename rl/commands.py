"""The RL commands of the ``planner`` CLI: ``train`` and ``rl-eval``.

The main CLI calls :func:`register` on its Typer app. Bad input raises
:class:`planner.model.errors.InputError`, which the main CLI turns into exit status 2.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from planner.model.errors import InputError
from rl.sim.config import PAPER_SCENARIOS

EVAL_METHODS = ("ppo", "ippo", "scripted", "random")


def default_policy_path(scenario: str, critic: str = "central") -> Path | None:
    """The shipped policy used for ``scenario``.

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


def run_eval(
    scenario: str,
    episodes: int,
    policy: str | None = None,
    ippo_policy: str | None = None,
    seed: int | None = None,
    methods: tuple[str, ...] = EVAL_METHODS,
) -> list[dict[str, object]]:
    """Evaluate the methods on ``scenario``: JSON-ready rows (:mod:`rl.evaluation.tables`)."""
    from rl.agents.policy import load_policy
    from rl.agents.scripted import (
        Controller,
        PolicyController,
        RandomController,
        ScriptedController,
    )
    from rl.evaluation.tables import EVAL_SEED, evaluate_controller

    if scenario not in PAPER_SCENARIOS:
        raise InputError(
            f"unknown scenario (choose {', '.join(PAPER_SCENARIOS)})", field="scenario", id=scenario
        )
    if episodes < 1:
        raise InputError("must be >= 1", field="episodes", id=str(episodes))
    rows = []
    for method in methods:
        ctl: Controller
        options = None
        if method in ("ppo", "ippo"):
            given = policy if method == "ppo" else ippo_policy
            path = (
                Path(given)
                if given
                else default_policy_path(scenario, "central" if method == "ppo" else "local")
            )
            if path is None:
                continue
            pol = load_policy(path)
            options = pol.options
            label = "shared-ppo central critic" if method == "ppo" else "ippo local critic"
            ctl = PolicyController(pol, f"{label} [{path.stem}]")
        elif method == "scripted":
            ctl = ScriptedController()
        else:
            ctl = RandomController()
        row = evaluate_controller(
            ctl, scenario, episodes, seed=EVAL_SEED if seed is None else seed, options=options
        )
        rows.append(row)
    return [r.to_dict() for r in rows]


def register(app: typer.Typer) -> None:
    """Add the ``train`` and ``rl-eval`` commands to ``app``."""

    @app.command("train")
    def train_cmd(
        scenario: Annotated[
            str, typer.Option(help="paper-s | paper-m | paper-l | mixed")
        ] = "paper-s",
        timesteps: Annotated[int, typer.Option(help="agent-steps to train")] = 200_000,
        seed: Annotated[int, typer.Option()] = 0,
        out: Annotated[str, typer.Option(help="run directory")] = "runs/ppo",
        critic: Annotated[str, typer.Option(help="central (MAPPO) | local (IPPO)")] = "central",
        resume: Annotated[bool, typer.Option(help="continue from OUT/checkpoint")] = False,
        progress: Annotated[bool, typer.Option(help="rich progress bar")] = True,
    ) -> None:
        """Train a parameter-shared PPO policy for the drone-stop environment."""
        from rl.training.train import TRAIN_SCENARIOS, TrainConfig, train

        if scenario not in TRAIN_SCENARIOS:
            raise InputError(
                f"unknown scenario (choose {', '.join(TRAIN_SCENARIOS)})",
                field="scenario",
                id=scenario,
            )
        cfg = TrainConfig(
            scenario=scenario,
            timesteps=timesteps,
            seed=seed,
            out=out,
            critic=critic,
            resume=resume,
            progress_bar=progress,
        )
        res = train(cfg)
        state = "interrupted, checkpoint saved" if res.interrupted else "done"
        typer.echo(
            f"{state}: {res.timesteps} agent-steps in {res.wall_s:.0f} s -> {res.policy_path}"
        )
        for row in res.final:
            typer.echo(
                f"  {row['scenario']}: reward {row['average_reward']:.2f}, "
                f"delivered {row['delivered_pct']:.1f}%"
            )

    @app.command("rl-eval")
    def rl_eval_cmd(
        scenario: Annotated[str, typer.Option(help="paper-s | paper-m | paper-l")] = "paper-s",
        episodes: Annotated[int, typer.Option()] = 100,
        as_json: Annotated[bool, typer.Option("--json", help="print JSON rows")] = False,
        policy: Annotated[str | None, typer.Option(help="shared-PPO policy .zip")] = None,
        ippo_policy: Annotated[str | None, typer.Option(help="IPPO policy .zip")] = None,
        out: Annotated[str | None, typer.Option(help="write a Markdown table here")] = None,
        seed: Annotated[int | None, typer.Option(help="first episode seed")] = None,
    ) -> None:
        """Table 2 style evaluation: shared PPO, IPPO, scripted and random controllers."""
        from rl.evaluation.tables import EvalRow, markdown_table

        rows = run_eval(scenario, episodes, policy, ippo_policy, seed)
        table = markdown_table([EvalRow(**{k: (float("nan") if v is None else v)
                                           for k, v in r.items()}) for r in rows])  # type: ignore[arg-type]  # fmt: skip
        if out:
            Path(out).write_text(table)
        if as_json:
            typer.echo(json.dumps(rows, indent=2))
        else:
            typer.echo(table)
