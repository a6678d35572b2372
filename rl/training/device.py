"""The torch device a training runs on, from the user's ``cpu | cuda | auto``.

One rule for PPO (:mod:`rl.training.train`), the off-policy learners
(:mod:`rl.offpolicy.train`) and the CLI: ``auto`` takes the GPU when torch sees one and
the CPU otherwise; ``cuda`` asked for by name and not there is an error, not a silent fall
back to the CPU (SB3 alone would fall back, and the run would take many times as long).
Other names (``cuda:1`` ...) are refused: ``CUDA_VISIBLE_DEVICES`` picks a GPU.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from planner.model.errors import InputError

if TYPE_CHECKING:
    import torch

Device = Literal["cpu", "cuda", "auto"]
#: The device names a training accepts.
DEVICES: tuple[str, ...] = ("cpu", "cuda", "auto")


def check_device(name: str) -> None:
    """Refuse a name that is not one of :data:`DEVICES` (an ``InputError``, exit 2)."""
    if name not in DEVICES:
        raise InputError(f"must be one of {', '.join(DEVICES)}", field="device", id=name)


def resolve_device(name: str) -> torch.device:
    """The device ``name`` stands for (``auto``: cuda when torch sees a GPU, else cpu).

    Raises
    ------
    planner.model.errors.InputError
        ``name`` is not one of :data:`DEVICES`, or ``cuda`` when torch sees no GPU.
    """
    import torch  # here, not at the top: the CLI imports this module and stays light

    check_device(name)
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise InputError("torch sees no GPU here (--device auto falls back to the CPU)",
                         field="device", id=name)  # fmt: skip
    return torch.device(name)
