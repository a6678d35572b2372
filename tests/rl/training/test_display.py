"""The training display shows steps, agent-steps/s and the latest mean return."""

from __future__ import annotations

import io

from rich.console import Console

from rl.training.display import TrainDisplay


def test_display_shows_steps_rate_and_return() -> None:
    out = io.StringIO()
    display = TrainDisplay(10_000, console=Console(file=out, force_terminal=True, width=160))
    display.latest_return = -3.25
    display.update(5_000)
    display.close(10_000)
    text = out.getvalue()
    assert "10000/10000" in text.replace(",", "")
    assert "agent-steps/s" in text
    assert "return -3.25" in text


def test_resumed_run_starts_from_its_steps() -> None:
    out = io.StringIO()
    display = TrainDisplay(8_000, done=6_000, console=Console(file=out, force_terminal=True))
    display.close(6_000)
    assert "6000/8000" in out.getvalue().replace(",", "")
