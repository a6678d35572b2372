"""The torch-free actor picks the torch policy's actions, and the hybrid's flyer uses it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import asdict

import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO

import rl
from rl.agents.files import POLICY_DIR
from rl.agents.numpy_actor import (
    POINTER_TURNS_DEG,
    NumpyActor,
    actor_file,
    export_actor,
    load_actor,
)
from rl.agents.policy import MappoPolicy, SharedPolicy, load_policy
from rl.envs.vec_env import DroneVecEnv
from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.sim.observations import local_size
from tests.helpers import ROOT

SHIPPED = sorted(p.stem for p in POLICY_DIR.glob("*.zip"))


def test_the_default_policy_is_shipped() -> None:
    assert "mixed" in SHIPPED


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_policy_has_its_exported_actor(name: str) -> None:
    assert actor_file(POLICY_DIR / f"{name}.zip").exists()


def _same_actions(
    torch_policy: object, actor: NumpyActor, scenarios: tuple[str, ...], atol: float = 1e-5
) -> int:
    """Fly ``torch_policy`` on ``scenarios``, checking the actor's action at every step:
    equal for discrete actions, within ``atol`` for continuous ones. Returns the decisions."""
    decisions = 0
    for scenario in scenarios:
        env = rl.DroneStopEnv(scenario, options=actor.options, seed=1)
        obs, _ = env.reset(seed=1)
        for _ in range(150):
            expected = torch_policy.act(obs)  # type: ignore[attr-defined]
            got = actor.act(obs)
            if actor.continuous:
                assert got.shape == expected.shape == (len(obs), 2)
                np.testing.assert_allclose(got, expected, rtol=0, atol=atol)
            else:
                assert np.array_equal(got, expected)
            decisions += len(expected)
            obs, _, terminated, truncated, _ = env.step(expected)
            if terminated or truncated:
                break
    return decisions


@pytest.mark.parametrize("name", SHIPPED)
def test_numpy_actor_acts_like_the_torch_policy(name: str) -> None:
    torch_policy = load_policy(POLICY_DIR / f"{name}.zip")
    actor = load_actor(POLICY_DIR / f"{name}.zip")
    assert actor is not None and actor.options == torch_policy.options
    assert actor.continuous == torch_policy.policy.continuous
    assert _same_actions(torch_policy, actor, ("paper-s", "paper-m")) > 500


@pytest.mark.parametrize("head", ["mlp", "pointer", "pointer-turn"])
def test_continuous_actor_export_matches_torch(tmp_path, head: str) -> None:  # type: ignore[no-untyped-def]
    """A continuous policy (random weights, pushed off zero) exports its Gaussian mean and
    log-std; the numpy actor's means and clipped actions follow torch's to 1e-5, for both
    heads."""
    opt = EnvOptions(actions="continuous")
    venv = DroneVecEnv([PAPER_SCENARIOS["paper-s"]], opt, seed=0)
    kwargs = {"local_dim": local_size(opt), "n_actions": 0, "actor_head": head,
              "k_customers": opt.k_customers}  # fmt: skip
    model = PPO(MappoPolicy, venv, n_steps=16, batch_size=16, policy_kwargs=kwargs, seed=0)
    pol = model.policy
    assert isinstance(pol, MappoPolicy)
    with th.no_grad():  # SB3 starts the mean head near zero; make the actions non-trivial
        pol.action_net.weight.normal_(0.0, 1.0)
        pol.log_std.fill_(-1.2)
    shared = SharedPolicy(pol, opt)
    target = tmp_path / "cont.zip"
    (tmp_path / "cont.json").write_text(json.dumps({"options": asdict(opt)}))
    export_actor(shared, target)
    actor = load_actor(target)
    assert actor is not None and actor.continuous and actor.options == opt
    assert np.allclose(actor._std, np.exp(-1.2))
    assert actor.pointer_k == (0 if head == "mlp" else opt.k_customers)
    assert actor.turns_deg == (POINTER_TURNS_DEG if head == "pointer-turn" else ())
    obs = np.random.default_rng(0).normal(size=(64, actor.local_dim)).astype(np.float32)
    obs[:, 13::9][:, : opt.k_customers] = obs[:, 13::9][:, : opt.k_customers] > 0  # presence
    with th.no_grad():
        means = pol.actor_logits(th.as_tensor(obs)).numpy()
    np.testing.assert_allclose(actor.logits(obs), means, rtol=0, atol=1e-5)
    if head == "mlp":
        assert (np.abs(means) > 1).any()  # the clip is exercised
    else:  # the pointer head flies at most full speed by construction
        assert np.hypot(means[:, 0], means[:, 1]).max() <= 1.0 + 1e-6
    # The pointer head normalises its heading: where random weights make the options'
    # directions nearly cancel, float32 rounding (torch's and numpy's) is magnified up to
    # 1 / HEADING_SOFTNESS = 50 times, so its commands agree to 1e-4 rather than 1e-5.
    atol = 1e-5 if head == "mlp" else 1e-4
    assert _same_actions(shared, actor, ("paper-s",), atol) > 200


def test_export_round_trip(tmp_path) -> None:  # type: ignore[no-untyped-def]
    policy = load_policy(POLICY_DIR / "mixed.zip")
    target = tmp_path / "copy.zip"
    (tmp_path / "copy.json").write_text((POLICY_DIR / "mixed.json").read_text())
    export_actor(policy, target)
    again, shipped = load_actor(target), load_actor(POLICY_DIR / "mixed.zip")
    assert again is not None and shipped is not None
    obs = np.random.default_rng(0).random((32, again.local_dim)).astype(np.float32)
    assert np.array_equal(again.logits(obs), shipped.logits(obs))


def test_the_hybrid_flyer_does_not_import_torch() -> None:
    code = (
        "import sys; from rl.bridge.flyer import load_flyer; f = load_flyer(None); "
        "print(type(f.policy).__name__, 'torch' in sys.modules)"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["NumpyActor", "False"]


_ACTIONS_DIGEST = """
import hashlib, numpy as np, rl
from rl.agents.files import POLICY_DIR
from rl.agents.numpy_actor import load_actor
actor = load_actor(POLICY_DIR / "mixed.zip")
digest = hashlib.sha256()
for scenario in ("paper-s", "paper-m"):
    env = rl.DroneStopEnv(scenario, options=actor.options, seed=3)
    obs, _ = env.reset(seed=3)
    for _ in range(300):
        act = actor.act(obs)
        digest.update(act.tobytes())
        obs, _, terminated, truncated, _ = env.step(act)
        if terminated or truncated:
            obs, _ = env.reset()
print(digest.hexdigest())
"""


def test_the_actor_flies_the_same_bits_with_every_blas_kernel_and_simd_level() -> None:
    """The shipped actor's actions over 600 flown steps are bit-identical whichever kernels
    OpenBLAS and numpy's SIMD dispatch pick (forced to older ones here, as on other CPUs):
    float32 products alone differed in their last bits and so did the hybrid's plans."""
    forced = (
        {},
        {"OPENBLAS_CORETYPE": "Prescott"},
        {"OPENBLAS_CORETYPE": "Sandybridge",
         "NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"},
    )  # fmt: skip
    digests = set()
    for extra in forced:
        env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE",
               "NPY_DISABLE_CPU_FEATURES")} | extra  # fmt: skip
        res = subprocess.run([sys.executable, "-c", _ACTIONS_DIGEST], capture_output=True,
                             text=True, cwd=ROOT, env=env, timeout=120, check=True)  # fmt: skip
        digests.add(res.stdout.strip())
    assert len(digests) == 1, digests
