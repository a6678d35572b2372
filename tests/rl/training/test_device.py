"""``cpu | cuda | auto``: one rule for every learner (:mod:`rl.training.device`)."""

from __future__ import annotations

import pytest
import torch

from planner.model.errors import InputError
from rl.training.device import check_device, resolve_device


@pytest.mark.parametrize("gpu", [True, False])
def test_auto_takes_the_gpu_when_torch_sees_one(gpu: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(torch.cuda, "is_available", lambda: gpu)
    assert resolve_device("auto") == torch.device("cuda" if gpu else "cpu")
    assert resolve_device("cpu") == torch.device("cpu")


def test_cuda_by_name_needs_a_gpu(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    assert resolve_device("cuda") == torch.device("cuda")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(InputError) as err:
        resolve_device("cuda")
    assert err.value.field == "device" and err.value.id == "cuda"
    assert "--device auto" in str(err.value)


@pytest.mark.parametrize("name", ["not-a-device", "cuda:1", "mps", "CPU"])
def test_any_other_name_is_an_input_error(name: str) -> None:
    for check in (check_device, resolve_device):
        with pytest.raises(InputError) as err:
            check(name)
        assert err.value.field == "device" and err.value.id == name
