"""``cpu | cuda | auto``: one rule for every learner (:mod:`rl.training.device`)."""

from __future__ import annotations

import pytest
import torch

from planner.model.errors import InputError
from rl.training.device import resolve_device


@pytest.mark.parametrize("gpu", [True, False])
def test_auto_takes_the_gpu_when_torch_sees_one(gpu: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(torch.cuda, "is_available", lambda: gpu)
    assert resolve_device("auto") == torch.device("cuda" if gpu else "cpu")
    assert resolve_device("cpu") == torch.device("cpu")


def test_cuda_by_name_needs_a_gpu(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    assert resolve_device("cuda") == torch.device("cuda")
    assert resolve_device("cuda:1") == torch.device("cuda", 1)
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    for name in ("cuda", "cuda:0"):
        with pytest.raises(InputError) as err:
            resolve_device(name)
        assert err.value.field == "device" and err.value.id == name
        assert "--device auto" in str(err.value)


def test_a_name_torch_does_not_know_is_an_input_error() -> None:
    with pytest.raises(InputError) as err:
        resolve_device("not-a-device")
    assert err.value.field == "device" and err.value.id == "not-a-device"
