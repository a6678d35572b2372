"""The torch-free actor picks the torch policy's actions, and the hybrid's flyer uses it."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import rl
from rl.agents.files import POLICY_DIR
from rl.agents.numpy_actor import actor_file, export_actor, load_actor
from rl.agents.policy import load_policy
from tests.helpers import ROOT


@pytest.mark.parametrize("name", ["mixed", "paper-s", "mixed-ippo", "paper-s-ippo"])
def test_every_shipped_policy_has_its_exported_actor(name: str) -> None:
    assert actor_file(POLICY_DIR / f"{name}.zip").exists()


@pytest.mark.parametrize("name", ["mixed", "paper-s-ippo"])
def test_numpy_actor_acts_like_the_torch_policy(name: str) -> None:
    torch_policy = load_policy(POLICY_DIR / f"{name}.zip")
    actor = load_actor(POLICY_DIR / f"{name}.zip")
    assert actor is not None and actor.options == torch_policy.options
    decisions = 0
    for scenario in ("paper-s", "paper-m"):
        env = rl.DroneStopEnv(scenario, options=torch_policy.options, seed=1)
        obs, _ = env.reset(seed=1)
        for _ in range(150):
            expected = torch_policy.act(obs)
            assert np.array_equal(actor.act(obs), expected)
            decisions += len(expected)
            obs, _, terminated, truncated, _ = env.step(expected)
            if terminated or truncated:
                break
    assert decisions > 500


def test_export_round_trip(tmp_path) -> None:  # type: ignore[no-untyped-def]
    policy = load_policy(POLICY_DIR / "paper-s.zip")
    target = tmp_path / "copy.zip"
    (tmp_path / "copy.json").write_text((POLICY_DIR / "paper-s.json").read_text())
    export_actor(policy, target)
    again, shipped = load_actor(target), load_actor(POLICY_DIR / "paper-s.zip")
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
