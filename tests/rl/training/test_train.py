"""A short training run: the loop runs, saves, loads, resumes and survives Ctrl-C."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch as th

from planner.model.errors import InputError
from rl.agents.policy import load_policy
from rl.sim.config import EnvOptions
from rl.sim.observations import local_size
from rl.training.curves import plot_curve
from rl.training.ppo import SharedPPO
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


@pytest.mark.parametrize("actions", ["continuous", "8dir"])
def test_train_save_load_resume(tmp_path: Path, actions: str) -> None:
    out = tmp_path / "run"
    opt = EnvOptions(actions=actions)  # type: ignore[arg-type]
    res = train(_cfg(out, 2048, options=opt))
    assert res.timesteps == 2048 and not res.interrupted
    assert (out / "policy.zip").exists() and (out / "vecnormalize.pkl").exists()
    assert (out / "checkpoint" / "model.zip").exists()
    assert any((out / "tb").rglob("events.out.tfevents*"))
    meta = json.loads((out / "policy.json").read_text())
    assert meta["command"].startswith("planner train --scenario paper-s --timesteps 2048")
    assert meta["seed"] == 0 and meta["timesteps"] == 2048 and meta["wall_s"] > 0
    assert meta["evaluation"][0]["episodes"] == 2
    assert len(res.evaluations) == 1  # one periodic evaluation at 2048 steps
    assert meta["options"]["actions"] == actions
    pol = load_policy(out / "policy.zip")
    assert pol.options == opt and pol.policy.continuous == (actions == "continuous")
    obs = np.zeros((6, local_size(opt)), dtype=np.float32)
    obs[:, local_size(opt) - opt.n_actions :] = 1.0
    assert pol.act(obs).shape == ((6, 2) if opt.continuous else (6,))
    res2 = train(_cfg(out, 6144, resume=True, options=opt))  # two more rollouts
    assert res2.timesteps == 6144
    curve = json.loads((out / "curve.json").read_text())["curve"]
    assert curve and curve[-1]["timesteps"] == 6144
    plot_curve([out], tmp_path / "curve.png")
    assert (tmp_path / "curve.png").stat().st_size > 1000


def test_ctrl_c_saves_checkpoint(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    real_learn = SharedPPO.learn

    def interrupted(self: object, *args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(SharedPPO, "learn", interrupted)
    out = tmp_path / "run"
    res = train(_cfg(out, 2048, final_eval_episodes=0))
    assert res.interrupted
    assert (out / "checkpoint" / "model.zip").exists()
    meta = json.loads((out / "policy.json").read_text())
    assert meta["interrupted"] is True and meta["options"]["actions"] == "continuous"
    monkeypatch.setattr(SharedPPO, "learn", real_learn)
    again = train(_cfg(out, 1024, resume=True, final_eval_episodes=0))  # resumes the Box run
    assert again.timesteps == 2048 and not again.interrupted  # one rollout of 32 x 64


def _first_update(out: Path, seed: int) -> list[np.ndarray]:
    """The policy's parameters after one rollout and one update of a continuous run."""
    cfg = _cfg(out, 512, seed=seed, n_steps=16, batch_size=256, eval_every=0,
               checkpoint_every=0, final_eval_episodes=0, tensorboard=False)  # fmt: skip
    res = train(cfg)
    assert res.timesteps == 512  # 8 paper-s copies x 4 drones x 16 steps: one update
    pol = load_policy(res.policy_path)
    return [p.detach().numpy().copy() for p in pol.policy.parameters()]


def test_continuous_training_is_seeded(tmp_path: Path) -> None:
    """A few hundred continuous agent-steps on paper-s: the same seed gives the same
    parameters after the first update, another seed others; the policy flies Box commands."""
    a = _first_update(tmp_path / "a", 3)
    b = _first_update(tmp_path / "b", 3)
    c = _first_update(tmp_path / "c", 4)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))
    meta = json.loads((tmp_path / "a" / "policy.json").read_text())
    assert meta["hyperparameters"]["ent_coef"] == 0.0 and meta["options"]["actions"] == "continuous"
    pol = load_policy(tmp_path / "a" / "policy.zip")
    obs = np.random.default_rng(0).normal(size=(9, pol.local_dim)).astype(np.float32)
    act = pol.act(obs, deterministic=False)
    assert act.shape == (9, 2) and (np.abs(act) <= 1.0).all()


def test_device_reaches_ppo(tmp_path: Path) -> None:
    """``device`` goes to SB3 and into the sidecar's command; the sidecar records the
    device the run was on ("auto": the GPU when torch sees one, else the CPU)."""
    cfg = _cfg(tmp_path / "auto", 512, device="auto", n_steps=16, batch_size=256,
               eval_every=0, checkpoint_every=0, final_eval_episodes=0)  # fmt: skip
    assert "--device auto" in cfg.command() and "--device" not in _cfg(tmp_path, 1).command()
    assert train(cfg).timesteps == 512
    meta = json.loads((tmp_path / "auto" / "policy.json").read_text())
    assert meta["device"].startswith("cuda") if th.cuda.is_available() else meta["device"] == "cpu"
    with pytest.raises(InputError) as err:
        train(_cfg(tmp_path / "bad", 10, device="not-a-device"))
    assert err.value.field == "device"


@pytest.mark.skipif(th.cuda.is_available(), reason="asks for a GPU that is not there")
def test_cuda_without_a_gpu_is_refused_before_training(tmp_path: Path) -> None:
    with pytest.raises(InputError) as err:
        train(_cfg(tmp_path / "cuda", 512, device="cuda"))
    assert err.value.field == "device" and err.value.id == "cuda"
    assert not (tmp_path / "cuda").exists()  # refused before anything was written


def test_bad_config_raises_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError) as err:
        train(_cfg(tmp_path, 10, scenario="paper-xl"))
    assert err.value.field == "scenario"
    with pytest.raises(InputError):
        train(_cfg(tmp_path, 10, critic="global"))
    with pytest.raises(InputError):
        train(_cfg(tmp_path / "none", 10, resume=True))


def test_imitation_then_ppo_counts_the_imitation_in_the_wall_time(tmp_path: Path) -> None:
    """The shipped recipe in small: DAgger rounds, a pointer head, LPT assignment and a
    clearance, then PPO; the sidecar records the options and the command spells them."""
    from rl.sim.config import EnvOptions

    opt = EnvOptions(assignment="lpt", clearance_km=0.001)
    cfg = _cfg(tmp_path / "im", 256, n_steps=16, batch_size=256, eval_every=0,
               checkpoint_every=0, final_eval_episodes=0, imitation_steps=300,
               imitation_rounds=2, options=opt)  # fmt: skip
    res = train(cfg)
    meta = json.loads((tmp_path / "im" / "policy.json").read_text())
    curve = json.loads((tmp_path / "im" / "curve.json").read_text())
    (imitation,) = curve["imitation"]
    assert imitation["rounds"] == 2 and imitation["wall_s"] > 0
    assert res.wall_s >= imitation["wall_s"] and meta["wall_s"] >= imitation["wall_s"]
    assert meta["options"]["assignment"] == "lpt" and meta["options"]["clearance_km"] == 0.001
    assert "--imitation-rounds 2 --assignment lpt --clearance-km 0.001" in meta["command"]
    assert load_policy(tmp_path / "im" / "policy.zip").policy.pointer


def test_default_head_is_pointer_turn_with_the_training_drones_geometry(tmp_path: Path) -> None:
    """The default actor scores its turns with the closeness features, whose geometry (the
    paper-s drones' step and the reward's radii) is saved with the policy and its numpy
    actor; ``turn_scores="mlp"`` is the ablation, spelled in the command."""
    from rl.agents.numpy_actor import load_actor
    from rl.agents.turns import TurnGeometry

    opt = EnvOptions()
    small = {"n_steps": 16, "batch_size": 256, "eval_every": 0, "checkpoint_every": 0,
             "final_eval_episodes": 0}  # fmt: skip
    train(_cfg(tmp_path / "turn", 64, **small))
    pol = load_policy(tmp_path / "turn" / "policy.zip").policy
    assert pol.actor_head == "pointer-turn" and len(pol.turns_deg) == 7
    assert pol.turn_geometry == TurnGeometry.of(opt, 60.0) and pol.gap_weights is not None
    actor = load_actor(tmp_path / "turn" / "policy.zip")
    assert actor is not None and actor.geometry == pol.turn_geometry
    ablation = _cfg(tmp_path / "mlp", 64, turn_scores="mlp", **small)
    assert "--turn-scores mlp" in ablation.command()
    train(ablation)
    plain = load_policy(tmp_path / "mlp" / "policy.zip").policy
    assert plain.turns_deg and plain.turn_geometry is None and plain.gap_weights is None
    with pytest.raises(InputError):
        train(_cfg(tmp_path / "bad", 64, turn_scores="angles", **small))


def test_update_threads_run_the_update_on_them_and_stay_seeded(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``update_threads=2``: PPO's update sees two torch threads, the rollouts one; two runs
    give the same parameters; the command spells the flag; 0 threads is an input error."""
    import torch as th

    seen: list[int] = []
    real_update = SharedPPO._update

    def recording_update(self: SharedPPO, pool: object) -> None:
        seen.append(th.get_num_threads())
        real_update(self, pool)  # type: ignore[arg-type]

    monkeypatch.setattr(SharedPPO, "_update", recording_update)

    def once(out: Path) -> list[np.ndarray]:
        cfg = _cfg(out, 512, seed=3, n_steps=16, batch_size=256, eval_every=0,
                   checkpoint_every=0, final_eval_episodes=0, tensorboard=False,
                   update_threads=2)  # fmt: skip
        assert "--update-threads 2" in cfg.command()
        train(cfg)
        assert th.get_num_threads() == 1  # back to one for the rollouts and what follows
        pol = load_policy(out / "policy.zip")
        return [p.detach().numpy().copy() for p in pol.policy.parameters()]

    a, b = once(tmp_path / "a"), once(tmp_path / "b")
    assert seen == [2, 2]
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert "--update-threads" not in _cfg(tmp_path, 1).command()
    with pytest.raises(InputError) as err:
        train(_cfg(tmp_path / "zero", 10, update_threads=0))
    assert err.value.field == "update_threads"
