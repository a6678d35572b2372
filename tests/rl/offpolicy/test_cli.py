"""``planner train --algo matd3|maddpg`` end to end, in a subprocess like a user's shell."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from planner.model.errors import InputError
from rl.commands import resolve_algo

ROOT = Path(__file__).resolve().parents[3]
LAUNCH = "import sys; from planner.cli.main import main; sys.argv[0] = 'planner'; main()"


def test_planner_train_algo(tmp_path: Path) -> None:
    algo = "matd3"  # maddpg runs the same command path; its training is tested in-process
    out = tmp_path / algo
    cmd = [sys.executable, "-c", LAUNCH, "train", "--algo", algo, "--scenario", "paper-s",
           "--timesteps", "300", "--seed", "3", "--out", str(out), "--no-progress"]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    # 4 x 8 paper-s copies of 4 drones: 128 agent-steps a vector step, 3 of them
    assert "agent-steps/s" in proc.stdout and "paper-s: reward" in proc.stdout
    side = json.loads((out / "policy.json").read_text())
    assert side["algo"] == algo and side["seed"] == 3 and side["timesteps"] == 384
    assert side["command"] == (
        f"planner train --algo {algo} --scenario paper-s --timesteps 300 --seed 3 "
        f"--out {out} --device cpu"
    )
    assert (out / "policy.pt").exists() and (out / "checkpoint" / "offpolicy.pt").exists()


def test_algo_and_the_older_critic_option() -> None:
    assert resolve_algo("mappo", None) == "mappo"
    assert resolve_algo("mappo", "local") == "ippo"  # `planner train --critic local`
    assert resolve_algo("ippo", "local") == "ippo"
    assert resolve_algo("matd3", "central") == "matd3"
    for algo, critic in (("ippo", "central"), ("maddpg", "local"), ("sac", None)):
        with pytest.raises(InputError):
            resolve_algo(algo, critic)
