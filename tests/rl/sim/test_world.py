"""Random layouts: :func:`rl.sim.world.generate` draws what one draw per candidate would."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rl.sim.config import PAPER_SCENARIOS, EnvOptions, ScenarioConfig
from rl.sim.world import (
    CUSTOMER_CLEARANCE_KM,
    OBSTACLE_GAP_KM,
    TRUCK_CLEARANCE_KM,
    generate,
)


def _one_draw_per_candidate(cfg: ScenarioConfig, rng: np.random.Generator) -> tuple:  # type: ignore[type-arg]
    """The layout rule written as plainly as it reads: a normal pair per customer
    candidate, then per obstacle candidate a radius, an angle and a size, each its own call."""
    n_c = cfg.n_customers
    if cfg.customers_max is not None:
        n_c = int(rng.integers(cfg.n_customers, cfg.customers_max + 1))
    pts = []
    while len(pts) < n_c:
        p = rng.normal(0.0, cfg.customer_sigma_km, size=2)
        if 0.15 <= float(np.hypot(*p)) <= cfg.customer_max_km:
            pts.append(p)
    rewards = cfg.customer_reward * np.clip(rng.normal(1.0, 0.2, size=n_c), 0.5, 1.5)
    rects: list[tuple[float, float, float, float]] = []
    tc, cc, g = TRUCK_CLEARANCE_KM, CUSTOMER_CLEARANCE_KM, OBSTACLE_GAP_KM
    tries = 0
    while len(rects) < cfg.n_obstacles and tries < 500:
        tries += 1
        rad = cfg.customer_max_km * 0.8 * np.sqrt(rng.uniform())
        ang = rng.uniform(0, 2 * np.pi)
        w, h = (float(x) for x in rng.uniform(*cfg.obstacle_km, size=2))
        cx, cy = float(rad * np.cos(ang)), float(rad * np.sin(ang))
        x0, y0, x1, y1 = cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2
        if x0 - tc < 0.0 < x1 + tc and y0 - tc < 0.0 < y1 + tc:
            continue
        if any(x0 - cc < x < x1 + cc and y0 - cc < y < y1 + cc for x, y in pts):
            continue
        if any(x0 - g < b[2] and y0 - g < b[3] and x1 + g > b[0] and y1 + g > b[1] for b in rects):
            continue
        rects.append((x0, y0, x1, y1))
    return np.array(pts), rewards, rects


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(["paper-s", "paper-m", "paper-l"]),
    st.integers(0, 2**32 - 1),
    st.integers(0, 40),
    st.booleans(),
)
def test_generate_draws_the_layouts_of_one_draw_per_candidate(
    name: str, seed: int, n_obstacles: int, varying: bool
) -> None:
    base = PAPER_SCENARIOS[name]
    cfg = replace(base, n_obstacles=n_obstacles,
                  customers_max=base.n_customers + 5 if varying else None)  # fmt: skip
    rng_a, rng_b = np.random.default_rng(seed), np.random.default_rng(seed)
    for _ in range(3):  # and the streams stay in step from one layout to the next
        layout = generate(cfg, rng_a, EnvOptions())
        customers, rewards, rects = _one_draw_per_candidate(cfg, rng_b)
        assert layout.customers.tobytes() == customers.tobytes()
        assert layout.rewards.tobytes() == rewards.tobytes()
        boxes = [(p[0, 0], p[0, 1], p[2, 0], p[2, 1]) for p in layout.obstacles]
        assert np.array(boxes).tobytes() == np.array(rects).tobytes()
        assert rng_a.bit_generator.state == rng_b.bit_generator.state
