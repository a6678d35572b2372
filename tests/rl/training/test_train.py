"""A short training run: the loop runs, saves, loads, resumes and survives Ctrl-C."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import rl.training.train
from planner.model.errors import InputError
from rl.agents.policy import load_policy
from rl.sim.config import EnvOptions
from rl.sim.observations import local_size
from rl.training.curves import plot_curve
from rl.training.train import TrainConfig, train


def _cfg(out: Path, timesteps: int, **kw: object) -> TrainConfig:
    base = {
        "scenario": "paper-s",
        "timesteps": timesteps,
        "out": str(out),
        "n_steps": 64,
        "batch_size": 512,
        "n_epochs": 2,
        "eval_every": 2048,
        "eval_episodes": 1,
        "final_eval_episodes": 2,
        "checkpoint_every": 2048,
        "progress_bar": False,
    }
    base.update(kw)
    return TrainConfig(**base)  # type: ignore[arg-type]


def test_train_save_load_resume(tmp_path: Path) -> None:
    out = tmp_path / "run"
    res = train(_cfg(out, 2048))
    assert res.timesteps == 2048 and not res.interrupted
    assert (out / "policy.zip").exists() and (out / "vecnormalize.pkl").exists()
    assert (out / "checkpoint" / "model.zip").exists()
    assert any((out / "tb").rglob("events.out.tfevents*"))
    meta = json.loads((out / "policy.json").read_text())
    assert meta["command"].startswith("planner train --scenario paper-s --timesteps 2048")
    assert meta["seed"] == 0 and meta["timesteps"] == 2048 and meta["wall_s"] > 0
    assert meta["evaluation"][0]["episodes"] == 2
    assert len(res.evaluations) == 1  # one periodic evaluation at 2048 steps
    pol = load_policy(out / "policy.zip")
    obs = np.zeros((6, local_size(EnvOptions())), dtype=np.float32)
    obs[:, -9:] = 1.0
    assert pol.act(obs).shape == (6,)
    res2 = train(_cfg(out, 6144, resume=True))  # two more rollouts: episodes complete
    assert res2.timesteps == 6144
    curve = json.loads((out / "curve.json").read_text())["curve"]
    assert curve and curve[-1]["timesteps"] == 6144
    plot_curve([out], tmp_path / "curve.png")
    assert (tmp_path / "curve.png").stat().st_size > 1000


def test_ctrl_c_saves_checkpoint(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def interrupted(self: object, *args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(rl.training.train.PPO, "learn", interrupted)
    out = tmp_path / "run"
    res = train(_cfg(out, 2048, final_eval_episodes=0))
    assert res.interrupted
    assert (out / "checkpoint" / "model.zip").exists()
    assert json.loads((out / "policy.json").read_text())["interrupted"] is True


def test_bad_config_raises_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError) as err:
        train(_cfg(tmp_path, 10, scenario="paper-xl"))
    assert err.value.field == "scenario"
    with pytest.raises(InputError):
        train(_cfg(tmp_path, 10, critic="global"))
    with pytest.raises(InputError):
        train(_cfg(tmp_path / "none", 10, resume=True))
