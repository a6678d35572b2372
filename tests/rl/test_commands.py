"""The ``train`` and ``rl-eval`` commands registered on a Typer app."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from typer.testing import CliRunner

from planner.model.errors import InputError
from rl.commands import register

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
    assert len(rows) == 4 and all(set(r) >= KEYS for r in rows)
    methods = [r["method"] for r in rows]
    assert methods[2:] == ["scripted", "random"]
    assert methods[0].startswith("shared-ppo") and methods[1].startswith("ippo")
    by = {r["method"]: r for r in rows}
    assert by["scripted"]["delivered_pct"] > by["random"]["delivered_pct"]
    table = out.read_text()
    assert "| drones | customers | obstacles | episodes | steps per episode |" in table
    assert table.count("\n") == 2 + 4


def test_bad_input_raises_input_error() -> None:
    res = CliRunner().invoke(_app(), ["rl-eval", "--scenario", "paper-xxl"])
    assert isinstance(res.exception, InputError) and res.exception.field == "scenario"
    res = CliRunner().invoke(_app(), ["train", "--scenario", "tiny", "--timesteps", "10"])
    assert isinstance(res.exception, InputError) and res.exception.field == "scenario"
    res = CliRunner().invoke(_app(), ["rl-eval", "--policy", "/no/such.zip"])
    assert isinstance(res.exception, InputError) and res.exception.field == "policy"
