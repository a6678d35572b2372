"""The ``train`` and ``rl-eval`` commands registered on a Typer app."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from typer.testing import CliRunner

from planner.model.errors import InputError
from rl.commands import EVAL_METHODS, register

KEYS = {
    "method",
    "average_reward",
    "delivered_pct",
    "collisions_per_episode",
    "battery_losses",
    "flight_ratio",
}


def _app() -> typer.Typer:
    app = typer.Typer()

    @app.command("noop")
    def noop() -> None:  # a second command keeps Typer in multi-command mode
        """Nothing."""

    register(app)
    return app


def test_rl_eval_json_and_markdown(tmp_path: Path) -> None:
    out = tmp_path / "table.md"
    args = ["rl-eval", "--scenario", "paper-s", "--episodes", "2", "--json", "--out", str(out)]
    res = CliRunner().invoke(_app(), args)
    assert res.exit_code == 0, res.output
    rows = json.loads(res.output)
    assert all(set(r) >= KEYS for r in rows)
    methods = [r["method"] for r in rows]
    # the shipped MAPPO and IPPO policies, MATD3/MADDPG when shipped, then the baselines
    assert methods[-2:] == ["scripted", "random"]
    assert methods[0].startswith("mappo") and methods[1].startswith("ippo")
    learned = [next(m for m in EVAL_METHODS if name.startswith(m)) for name in methods[:-2]]
    assert learned == [m for m in EVAL_METHODS[:4] if m in learned]  # in EVAL_METHODS order
    by = {r["method"]: r for r in rows}
    assert by["scripted"]["delivered_pct"] > by["random"]["delivered_pct"]
    table = out.read_text()
    assert "| drones | customers | obstacles | episodes | steps per episode |" in table
    assert table.count("\n") == 2 + len(rows)


def test_bad_input_raises_input_error() -> None:
    res = CliRunner().invoke(_app(), ["rl-eval", "--scenario", "paper-xxl"])
    assert isinstance(res.exception, InputError) and res.exception.field == "scenario"
    res = CliRunner().invoke(_app(), ["train", "--scenario", "tiny", "--timesteps", "10"])
    assert isinstance(res.exception, InputError) and res.exception.field == "scenario"
    res = CliRunner().invoke(_app(), ["rl-eval", "--policy", "/no/such.zip"])
    assert isinstance(res.exception, InputError) and res.exception.field == "policy"


def test_rl_eval_offpolicy_rows(tmp_path: Path) -> None:
    from rl.offpolicy.train import train_offpolicy
    from tests.rl.offpolicy.helpers import tiny_config

    runs = {a: train_offpolicy(tiny_config(tmp_path, a)).policy_path for a in ("matd3", "maddpg")}
    matd3, maddpg_dir = str(runs["matd3"]), str(runs["maddpg"].parent)  # a file, a run directory
    args = ["rl-eval", "--scenario", "paper-s", "--episodes", "1", "--json",
            "--matd3-policy", matd3, "--maddpg-policy", maddpg_dir]  # fmt: skip
    res = CliRunner().invoke(_app(), args)
    assert res.exit_code == 0, res.output
    methods = [r["method"] for r in json.loads(res.output)]
    # one row per method, in EVAL_METHODS order; each name contains its method
    assert len(methods) == len(EVAL_METHODS)
    assert all(m in name for m, name in zip(EVAL_METHODS, methods, strict=True))
    assert methods[2:4] == [
        "matd3 centralised critic [policy]",
        "maddpg centralised critic [maddpg]",
    ]


def test_train_rejects_bad_algo_device_and_critic() -> None:
    for args, name in ((["--algo", "sac"], "algo"), (["--device", "tpu"], "device"),
                       (["--algo", "matd3", "--critic", "local"], "critic")):  # fmt: skip
        res = CliRunner().invoke(_app(), ["train", "--timesteps", "10", *args])
        assert isinstance(res.exception, InputError) and res.exception.field == name


def test_train_rejects_bad_reward_weights_and_ppo_settings_for_offpolicy() -> None:
    cases = (
        (["--reward", "bogus=1"], "reward"),
        (["--reward", "step_cost"], "reward"),
        (["--reward", "step_cost=abc"], "reward.step_cost"),
        (["--algo", "matd3", "--imitation-steps", "10"], "algo"),
    )
    for args, name in cases:
        res = CliRunner().invoke(_app(), ["train", "--timesteps", "10", *args])
        assert isinstance(res.exception, InputError) and res.exception.field == name


def test_reward_overrides_reach_the_config_and_its_command() -> None:
    from rl.commands import reward_overrides
    from rl.sim.config import EnvOptions, RewardConfig
    from rl.training.train import TrainConfig

    weights = reward_overrides(["step_cost=0.05", "collision=2"])
    assert weights == {"step_cost": 0.05, "collision": 2.0}
    cfg = TrainConfig(options=EnvOptions(reward=RewardConfig(**weights)), imitation_steps=100)
    cmd = cfg.command()
    assert "--reward step_cost=0.05" in cmd and "--reward collision=2.0" in cmd
    assert "--imitation-steps 100" in cmd
    assert "--reward" not in TrainConfig().command()


def test_train_and_rl_eval_reject_bad_assignment_actor_and_rounds() -> None:
    cases = (
        (["train", "--timesteps", "10", "--assignment", "auction"], "assignment"),
        (["train", "--timesteps", "10", "--actor", "lstm"], "actor"),
        (["train", "--timesteps", "10", "--imitation-rounds", "0"], "imitation_rounds"),
        (["train", "--timesteps", "10", "--algo", "maddpg", "--imitation-rounds", "2"], "algo"),
        (["train", "--timesteps", "10", "--algo", "maddpg", "--clearance-km", "9"], "clearance_km"),
        (["rl-eval", "--assignment", "auction"], "assignment"),
    )
    for args, name in cases:
        res = CliRunner().invoke(_app(), args)
        assert isinstance(res.exception, InputError) and res.exception.field == name, args


def test_the_assignment_and_dagger_settings_reach_the_command() -> None:
    from rl.sim.config import EnvOptions
    from rl.training.train import TrainConfig

    cfg = TrainConfig(options=EnvOptions(assignment="lpt"), imitation_rounds=3, actor="mlp")
    cmd = cfg.command()
    assert "--assignment lpt" in cmd and "--imitation-rounds 3" in cmd and "--actor mlp" in cmd
    assert "--assignment" not in TrainConfig().command()


def test_rl_eval_flies_every_row_under_the_asked_assignment() -> None:
    from rl.commands import run_eval

    free = run_eval("paper-m", 2, methods=("scripted", "random"), assignment="free")
    lpt = run_eval("paper-m", 2, methods=("scripted", "random"), assignment="lpt")
    # random drones deliver others' customers by chance only when any drone may serve any
    assert free[1]["delivered_pct"] > lpt[1]["delivered_pct"]
    assert free[0]["delivered_pct"] == lpt[0]["delivered_pct"] == 100.0


def test_the_offpolicy_command_spells_the_task() -> None:
    from rl.offpolicy.config import OffPolicyConfig
    from rl.sim.config import EnvOptions

    opt = EnvOptions(actions="continuous", assignment="lpt", clearance_km=0.001)
    cmd = OffPolicyConfig(algo="matd3", options=opt).command()
    assert cmd.endswith("--assignment lpt --clearance-km 0.001")
    assert "--assignment" not in OffPolicyConfig(algo="matd3").command()


def test_planner_train_and_rl_eval_bad_input_is_one_line_and_exit_2(tmp_path: Path) -> None:
    """Through the console entry point in a fresh interpreter: no traceback, the field named,
    nothing written."""
    from tests.helpers import run_planner

    cases = (
        (["train", "--timesteps", "10", "--actor", "lstm"], "'actor'"),
        (["train", "--algo", "matd3", "--update-threads", "2", "--timesteps", "10"], "'algo'"),
        (["train", "--timesteps", "10", "--update-threads", "0"], "'update_threads'"),
        (["rl-eval", "--assignment", "auction"], "'assignment'"),
    )
    for args, field in cases:
        res = run_planner(*args, "--out", tmp_path / "run") if args[0] == "train" else \
            run_planner(*args)  # fmt: skip
        lines = res.stderr.strip().splitlines()
        assert res.returncode == 2 and len(lines) == 1 and field in lines[0], (args, res.stderr)
    assert not (tmp_path / "run").exists()
