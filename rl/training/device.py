"""The torch device a training runs on, from the user's ``cpu | cuda | auto``.

One rule for PPO (:mod:`rl.training.train`) and the off-policy learners
(:mod:`rl.offpolicy.train`): ``auto`` takes the GPU when torch sees one and the CPU
otherwise; ``cuda`` asked for by name and not there is an error, not a silent fall back to
the CPU (SB3 alone would fall back, and the run would take many times as long).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from planner.model.errors import InputError

if TYPE_CHECKING:
    import torch

#: The device names the CLI offers.
DEVICES = ("cpu", "cuda", "auto")


def resolve_device(name: str) -> torch.device:
    """The device ``name`` stands for (``auto``: cuda when torch sees a GPU, else cpu).

    Raises
    ------
    planner.model.errors.InputError
        ``name`` is no torch device, or a cuda device when torch sees no GPU.
    """
    import torch  # here, not at the top: the CLI imports DEVICES and stays light

    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(name)
    except RuntimeError as err:
        raise InputError(f"not a torch device ({err})", field="device", id=name) from None
    if device.type == "cuda" and not torch.cuda.is_available():
        raise InputError("torch sees no GPU here (--device auto falls back to the CPU)",
                         field="device", id=name)  # fmt: skip
    return device
