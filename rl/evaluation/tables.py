"""Evaluation of controllers in the environment and the Table 2 style report.

Metrics per method (means over episodes): ``average_reward`` (episode return summed over
drones), ``delivered_pct``, ``collisions_per_episode``, ``battery_losses`` (per episode),
``mean_flight_min`` per completed sortie and ``flight_ratio`` = total flown minutes of the
completed sorties / their shortest-path round-trip minutes.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from rl.agents.scripted import Controller
from rl.sim.config import EnvOptions, ScenarioConfig, StopScenario, resolve_scenario
from rl.sim.drone_sim import DroneSim
from rl.sim.world import make_layout

#: Evaluation episodes use seeds ``EVAL_SEED + i``, disjoint from training seeds.
EVAL_SEED = 1_000_000


@dataclass(frozen=True)
class EvalRow:
    """One method's results on one scenario."""

    method: str
    scenario: str
    drones: int
    customers: int
    obstacles: int
    episodes: int
    steps_per_episode: int
    average_reward: float
    delivered_pct: float
    collisions_per_episode: float
    battery_losses: float
    mean_flight_min: float
    flight_ratio: float
    mean_steps: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready row; non-finite numbers become None."""
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in asdict(self).items()}  # fmt: skip


def run_episode(
    controller: Controller, sim: DroneSim, rng: np.random.Generator
) -> tuple[float, DroneSim]:
    """Fly one episode to its end; returns the summed return and the final simulation."""
    controller.reset(sim, rng)
    total = 0.0
    while True:
        r, terminated, truncated = sim.step(controller.actions(sim))
        total += float(r.sum())
        if terminated or truncated:
            return total, sim


def evaluate_controller(
    controller: Controller,
    scenario: str | ScenarioConfig | StopScenario,
    episodes: int = 100,
    seed: int = EVAL_SEED,
    options: EnvOptions | None = None,
) -> EvalRow:
    """Mean metrics of ``controller`` over ``episodes`` seeded episodes of ``scenario``."""
    sc = resolve_scenario(scenario)
    opt = options or EnvOptions()
    returns, delivered, customers, collisions, losses, steps = [], 0, 0, 0, 0, []
    flown, shortest = [], []
    n_obs = 0
    for e in range(episodes):
        rng = np.random.default_rng(seed + e)
        layout = make_layout(sc, rng, opt)
        sim = DroneSim(layout, opt)
        ret, sim = run_episode(controller, sim, rng)
        returns.append(ret)
        delivered += sim.stats.delivered
        customers += sim.c
        collisions += sim.stats.collisions
        losses += sim.stats.battery_losses
        steps.append(sim.t)
        n_obs = len(layout.obstacles)
        for s in sim.stats.sorties:
            if s.returned and s.customer >= 0:
                flown.append((s.end_step - s.start_step) * opt.dt_min)
                shortest.append(sim.shortest_min[s.customer])
    name = sc.name
    return EvalRow(
        method=controller.name,
        scenario=name,
        drones=sc.n_drones,
        customers=sc.n_customers if isinstance(sc, ScenarioConfig) else len(sc.customers),
        obstacles=sc.n_obstacles if isinstance(sc, ScenarioConfig) else n_obs,
        episodes=episodes,
        steps_per_episode=sc.max_steps,
        average_reward=float(np.mean(returns)),
        delivered_pct=100.0 * delivered / max(customers, 1),
        collisions_per_episode=collisions / episodes,
        battery_losses=losses / episodes,
        mean_flight_min=float(np.mean(flown)) if flown else math.nan,
        flight_ratio=float(np.sum(flown) / np.sum(shortest)) if flown else math.nan,
        mean_steps=float(np.mean(steps)),
    )


def markdown_table(rows: list[EvalRow]) -> str:
    """The rows in the paper's Table 2 format plus this project's extra columns."""
    head = (
        "| method | drones | customers | obstacles | episodes | steps per episode | "
        "average reward | delivered % | collisions / episode | battery losses / episode | "
        "mean flight min / sortie | flight / shortest |\n"
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n"
    )
    lines = []
    for r in rows:
        ratio = f"{r.flight_ratio:.3f}" if math.isfinite(r.flight_ratio) else "-"
        fm = f"{r.mean_flight_min:.2f}" if math.isfinite(r.mean_flight_min) else "-"
        lines.append(
            f"| {r.method} | {r.drones} | {r.customers} | {r.obstacles} | {r.episodes} | "
            f"{r.steps_per_episode} | {r.average_reward:.2f} | {r.delivered_pct:.1f} | "
            f"{r.collisions_per_episode:.2f} | {r.battery_losses:.2f} | {fm} | {ratio} |"
        )
    return head + "\n".join(lines) + "\n"
