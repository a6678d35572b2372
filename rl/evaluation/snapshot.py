"""A picture of a stop in flight: a shipped policy flies a scenario, the frame is saved."""

from __future__ import annotations

from rl.agents.policy import load_policy
from rl.envs.drone_stop import DroneStopEnv


def save_snapshot(
    png: str, scenario: str = "paper-m", steps: int = 40, seed: int = 0, policy: str | None = None
) -> None:
    """Fly ``steps`` steps of ``scenario`` with a shipped policy and save the rendered frame."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    pol = load_policy(policy)
    env = DroneStopEnv(scenario, options=pol.options, seed=seed, render_mode="rgb_array")
    obs, _ = env.reset(seed=seed)
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(pol.act(obs))
        if terminated or truncated:
            break
    img = env.render()
    assert img is not None
    plt.imsave(png, img)
