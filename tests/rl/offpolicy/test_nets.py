"""The joint-action critic and TorchRL's losses around it (MATD3: twin critics, min target)."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from tensordict import TensorDict

from rl.offpolicy.nets import JointCritic, make_learner
from tests.rl.offpolicy.helpers import tiny_config

B, N, L = 8, 4, 20


def _batch(seed: int = 0) -> TensorDict:
    g = torch.Generator().manual_seed(seed)
    mask = torch.ones(B, N, 1, dtype=torch.bool)
    nxt = {
        "observation": torch.randn(B, N, L, generator=g),
        "mask": mask.clone(),
        "reward": torch.randn(B, N, 1, generator=g),
        "done": torch.zeros(B, N, 1, dtype=torch.bool),
        "terminated": torch.zeros(B, N, 1, dtype=torch.bool),
    }
    agents = {
        "observation": torch.randn(B, N, L, generator=g),
        "mask": mask,
        "action": torch.rand(B, N, 2, generator=g) * 2 - 1,
    }
    return TensorDict({"agents": agents, "next": {"agents": nxt}}, batch_size=[B])


def test_critic_sees_every_active_drones_action() -> None:
    torch.manual_seed(0)
    critic = JointCritic(L, N, 32)
    obs, act = torch.randn(B, N, L), torch.rand(B, N, 2) * 2 - 1
    mask = torch.ones(B, N, 1, dtype=torch.bool)
    q = critic(obs, act, mask)
    assert q.shape == (B, N, 1)
    other = act.clone()
    other[:, 2] = -other[:, 2]  # only drone 2's action changes
    q2 = critic(obs, other, mask)
    # drone 0's value depends on drone 2's action: the critic sees the joint action
    assert (q2[:, 0] - q[:, 0]).abs().min() > 1e-6
    # a finished (masked) drone's action is zeroed: changing it changes nothing
    mask[:, 2] = False
    assert torch.equal(critic(obs, act, mask), critic(obs, other, mask))


@pytest.mark.parametrize("algo", ["matd3", "maddpg"])
def test_loss_critic_gets_the_joint_action(tmp_path: Path, algo: str) -> None:
    torch.manual_seed(0)
    lr = make_learner(tiny_config(tmp_path, algo), L, N, 10, torch.device("cpu"))
    td = _batch()
    value = lr.loss.value_loss if algo == "matd3" else lr.loss.loss_value  # type: ignore[operator]
    pred = value(td.clone())[1]["pred_value"]
    td2 = td.clone()
    td2["agents", "action"][:, 3] = -td2["agents", "action"][:, 3]
    pred2 = value(td2)[1]["pred_value"]
    # the library's critic call sees drone 3's action in drone 0's value
    assert (pred2[..., 0] - pred[..., 0]).abs().min() > 1e-6


def test_matd3_has_two_critics_and_takes_the_min_target(tmp_path: Path) -> None:
    torch.manual_seed(0)
    lr = make_learner(tiny_config(tmp_path, policy_noise=0.0), L, N, 10, torch.device("cpu"))
    loss = lr.loss
    params = loss.qvalue_network_params  # type: ignore[attr-defined]
    assert params.batch_size == torch.Size([2])
    assert any(not torch.equal(v[0], v[1]) for v in params.values(True, True))
    target = loss.target_qvalue_network_params  # type: ignore[attr-defined]
    # the output bias of the two target critics: (2, 1)
    key = next(k for k, v in target.items(True, True) if k[-1] == "bias" and v.shape == (2, 1))
    with torch.no_grad():
        for v in target.values(True, True):
            v[1].copy_(v[0])  # two equal target critics
        same = loss.value_loss(_batch())[1]["next_state_value"]  # type: ignore[operator]
        target[key][1] += 100.0
        higher = loss.value_loss(_batch())[1]["next_state_value"]  # type: ignore[operator]
        target[key][1] -= 200.0
        lower = loss.value_loss(_batch())[1]["next_state_value"]  # type: ignore[operator]
    torch.testing.assert_close(higher, same)  # min ignores the higher critic
    torch.testing.assert_close(lower, same - 100.0)  # and takes the lower one


def test_maddpg_has_one_critic(tmp_path: Path) -> None:
    lr = make_learner(tiny_config(tmp_path, "maddpg"), L, N, 10, torch.device("cpu"))
    params = lr.loss.value_network_params  # type: ignore[attr-defined]
    assert params.batch_size == torch.Size([])
