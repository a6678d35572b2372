"""train_offpolicy: a loadable policy, seeded determinism, checkpoint / resume and Ctrl-C."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from planner.model.errors import InputError
from rl.offpolicy.checkpoint import checkpoint_path
from rl.offpolicy.config import OffPolicyConfig
from rl.offpolicy.policy import load_offpolicy
from rl.offpolicy.train import train_offpolicy
from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.sim.drone_sim import DroneSim
from rl.sim.observations import local_obs
from rl.sim.world import make_layout
from tests.rl.offpolicy.helpers import tiny_config


def _weights(path: Path) -> dict[str, torch.Tensor]:
    return torch.load(path, weights_only=True)["state_dict"]  # type: ignore[no-any-return]


@pytest.mark.parametrize("algo", ["matd3", "maddpg"])
def test_trains_and_flies_in_the_box(tmp_path: Path, algo: str) -> None:
    res = train_offpolicy(tiny_config(tmp_path, algo, final_eval_episodes=1))
    assert not res.interrupted and res.timesteps == 320
    side = json.loads((res.out / "policy.json").read_text())
    assert side["algo"] == algo and side["updates"] > 0 and side["peak_rss_mb"] > 0
    assert side["command"].startswith(f"planner train --algo {algo} --scenario paper-s")
    assert side["options"]["actions"] == "continuous" and side["slots"] == 4
    assert res.final and res.final[0]["scenario"] == "paper-s"
    curve = json.loads((res.out / "curve.json").read_text())
    assert set(curve) == {"curve", "evaluations"}
    pol = load_offpolicy(res.policy_path)
    assert pol.options.actions == "continuous"
    # flies paper-m's 8 drones although it was trained on 4
    sim = DroneSim(make_layout(PAPER_SCENARIOS["paper-m"], np.random.default_rng(5), pol.options),
                   pol.options)  # fmt: skip
    act = pol.act(local_obs(sim))
    assert act.shape == (8, 2) and act.dtype == np.float32
    assert np.all(np.abs(act) <= 1.0)
    r, _, _ = sim.step(act)
    assert r.shape == (8,)


def test_same_seed_same_policy(tmp_path: Path) -> None:
    a = train_offpolicy(tiny_config(tmp_path / "a"))
    b = train_offpolicy(tiny_config(tmp_path / "b"))
    c = train_offpolicy(tiny_config(tmp_path / "c", seed=1))
    wa, wb, wc = (_weights(r.policy_path) for r in (a, b, c))
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    assert any(not torch.equal(wa[k], wc[k]) for k in wa)


def _buffer(out: Path) -> TensorDict:
    rows: TensorDict = torch.load(checkpoint_path(out), weights_only=False)["buffer"]
    return rows


def test_checkpoint_and_resume(tmp_path: Path) -> None:
    # 3,200 agent-steps = 100 steps of each copy: every copy ends one paper-s episode
    cfg = tiny_config(tmp_path, timesteps=3_200, curve_every=320, checkpoint_every=1_600)
    first = train_offpolicy(cfg)
    ck = torch.load(checkpoint_path(first.out), weights_only=False)
    assert ck["steps"] == 3_200 and ck["updates"] > 0 and ck["written"] == 800
    assert ck["buffer"].batch_size == torch.Size([800])  # the filled rows only
    curve = json.loads((first.out / "curve.json").read_text())["curve"]
    assert [p["timesteps"] for p in curve] == [3_200]
    # resuming a finished run trains nothing: its policy and buffer are the checkpoint's
    again = train_offpolicy(replace(cfg, resume=True))
    wa, wb = _weights(first.policy_path), _weights(again.policy_path)
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    assert (_buffer(again.out) == ck["buffer"]).all()
    more = train_offpolicy(replace(cfg, resume=True, timesteps=6_400))
    assert more.timesteps == 6_400 and more.wall_s >= first.wall_s
    side = json.loads((more.out / "policy.json").read_text())
    assert len(side["commands"]) == 3 and side["commands"][-1].endswith("--resume")
    assert side["updates"] > ck["updates"]
    curve = json.loads((more.out / "curve.json").read_text())["curve"]
    assert curve[0]["timesteps"] == 3_200 and curve[-1]["timesteps"] == 6_400
    # 1,600 rows written into 1,000: the ring evicted the first 600, oldest first
    wrapped = _buffer(more.out)
    assert wrapped.batch_size == torch.Size([1_000])
    assert (wrapped[:200] == ck["buffer"][600:]).all()
    train_offpolicy(replace(cfg, resume=True, timesteps=6_400))
    assert (_buffer(more.out) == wrapped).all()


def test_ctrl_c_saves_checkpoint_and_policy(tmp_path: Path) -> None:
    def stop(steps: int) -> None:
        if steps >= 160:
            raise KeyboardInterrupt

    res = train_offpolicy(tiny_config(tmp_path, final_eval_episodes=5), hook=stop)
    assert res.interrupted and res.timesteps == 160 and res.final == []
    assert res.policy_path.exists()
    assert torch.load(checkpoint_path(res.out), weights_only=False)["steps"] == 160
    assert json.loads((res.out / "policy.json").read_text())["interrupted"] is True
    more = train_offpolicy(tiny_config(tmp_path, resume=True))
    assert more.timesteps == 320 and not more.interrupted


def test_bad_config_and_resume_raise_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError) as e:
        OffPolicyConfig(algo="ppo")  # type: ignore[arg-type]
    assert e.value.field == "algo"
    with pytest.raises(InputError) as e:
        OffPolicyConfig(options=EnvOptions(actions="8dir"))
    assert e.value.field == "options.actions"
    with pytest.raises(InputError) as e:
        OffPolicyConfig(gamma=1.5)
    assert e.value.field == "gamma"
    with pytest.raises(InputError) as e:
        train_offpolicy(tiny_config(tmp_path, resume=True))
    assert e.value.field == "resume"
    (tmp_path / "junk.pt").write_bytes(b"not a policy")
    torch.save({"weights": 1}, tmp_path / "other.pt")
    for bad in ("none.pt", "junk.pt", "other.pt"):  # missing, not torch, not an actor
        with pytest.raises(InputError) as e:
            load_offpolicy(tmp_path / bad)
        assert e.value.field == "policy"


@pytest.mark.skipif(torch.cuda.is_available(), reason="asks for a GPU that is not there")
def test_cuda_without_a_gpu_is_refused_before_training(tmp_path: Path) -> None:
    with pytest.raises(InputError) as e:
        train_offpolicy(tiny_config(tmp_path, device="cuda"))
    assert e.value.field == "device" and e.value.id == "cuda"


def test_a_checkpoint_on_the_gpu_keeps_the_gpu_generator(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """On a GPU the replay sampling, exploration noise and target smoothing draw from the
    GPU's generator: its state goes into the checkpoint and comes back on resume (checked
    here with stand-ins for torch.cuda's get/set, on a trainer told it is on the GPU)."""
    from rl.offpolicy.train import _Trainer
    from rl.training.curves import new_history

    saved = torch.tensor([7, 1, 3], dtype=torch.uint8)
    restored: list[tuple[torch.Tensor, torch.device]] = []
    monkeypatch.setattr(torch.cuda, "get_rng_state", lambda device: saved.clone())
    monkeypatch.setattr(torch.cuda, "set_rng_state", lambda s, device: restored.append((s, device)))
    tr = _Trainer(tiny_config(tmp_path), torch.device("cpu"))
    first = tr.state(0.0)  # before the first step: an empty buffer saves as None
    assert first["cuda_rng"] is None and first["buffer"] is None  # on the CPU: no GPU state
    tr.device = torch.device("cuda")
    state = tr.state(0.0)
    assert torch.equal(state["cuda_rng"], saved)
    tr.restore(state, new_history())
    assert len(restored) == 1 and torch.equal(restored[0][0], saved)
    assert restored[0][1] == torch.device("cuda")
    tr.device = torch.device("cpu")  # resumed on the CPU: the GPU's stream is not touched
    tr.restore(state, new_history())
    assert len(restored) == 1
