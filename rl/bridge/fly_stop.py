"""Flying a real stop of a planner instance with a trained policy (used by the hybrid planner).

:func:`fly_stop` builds a :class:`~rl.sim.config.StopScenario` from the instance
(:func:`rl.bridge.scenarios.stop_scenario`), lets the policy fly it in the simulator and
returns one :class:`FlownSortie` per customer: which drone served it, the flown polyline
(starting and ending at the parking point, through the customer, never inside an
obstacle), its flight minutes and whether it succeeded.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from planner.model.geometry import polyline_length
from planner.model.instance import Instance, Point
from rl.bridge.scenarios import stop_scenario
from rl.sim.config import EnvOptions, StopScenario
from rl.sim.drone_sim import DroneSim
from rl.sim.observations import local_obs
from rl.sim.world import from_stop


@runtime_checkable
class ActingPolicy(Protocol):
    """What :func:`fly_stop` needs from a policy (runtime-checkable, so that
    :func:`rl.bridge.flyer.load_flyer` can tell a policy object from a path)."""

    options: EnvOptions

    def act(self, obs_batch: np.ndarray, deterministic: bool = True) -> np.ndarray: ...


@dataclass(frozen=True)
class FlownSortie:
    """The flight that served (or failed to serve) one customer.

    Attributes
    ----------
    customer
        Customer id.
    drone
        Drone index on the truck (-1 when no drone delivered and none was assigned).
    path
        Flown polyline out and back; empty when the customer was not delivered.
    flight_min
        Round-trip flight minutes: the airborne time, and at least the path length at
        ``speed_kmh``.
    success
        Delivered, back at the truck, within endurance and outside every obstacle.
    start_min, delivered_min
        Launch and delivery time in minutes after the truck parked (nan when not flown).
    """

    customer: str
    drone: int
    path: tuple[Point, ...]
    flight_min: float
    success: bool
    start_min: float = math.nan
    delivered_min: float = math.nan


def _dedupe(path: Sequence[tuple[float, float]]) -> tuple[Point, ...]:
    out: list[Point] = []
    for p in path:
        q = (float(p[0]), float(p[1]))
        if not out or math.dist(out[-1], q) > 1e-12:
            out.append(q)
    return tuple(out)


def _fly_once(policy: ActingPolicy, scenario: StopScenario, deterministic: bool) -> DroneSim:
    sim = DroneSim(from_stop(scenario), policy.options, record=True)
    while True:
        act = policy.act(local_obs(sim), deterministic=deterministic)
        _, terminated, truncated = sim.step(act)
        if terminated or truncated:
            return sim


def _sorties(sim: DroneSim, instance: Instance, scenario: StopScenario) -> list[FlownSortie]:
    dt = sim.opt.dt_min
    spec = instance.drone
    by_customer: dict[int, Any] = {}
    for s in sim.stats.sorties + [c for c in sim.current if c is not None]:
        if s.customer >= 0:
            by_customer[s.customer] = s
    out = []
    for k, cid in enumerate(scenario.customer_ids):
        s = by_customer.get(k)  # type: ignore[assignment]
        assigned = scenario.assignment[k] if scenario.assignment is not None else -1
        if s is None:
            out.append(FlownSortie(cid, int(assigned), (), 0.0, False))
            continue
        path = _dedupe(s.path)
        end = s.end_step if s.end_step >= 0 else sim.t
        airborne = (end - s.start_step) * dt
        flight = max(airborne, polyline_length(path) / spec.speed_kmh * 60.0)
        ok = (
            s.returned
            and len(path) >= 2
            and instance.geometry.path_incursion(path) is None
            and flight <= spec.max_flight_min + 1e-6
        )
        out.append(
            FlownSortie(
                cid, int(s.drone), path, flight, bool(ok), s.start_step * dt, s.delivered_min
            )
        )
    return out


def fly_stop(
    policy: ActingPolicy | None,
    instance: Instance,
    parking_point_id: str,
    drones: int,
    customer_ids: Sequence[str],
    assignment: Mapping[str, int] | None = None,
    seed: int = 0,
    retries: int = 3,
) -> list[FlownSortie]:
    """Fly one stop of ``instance`` with ``policy`` and report each customer's sortie.

    Parameters
    ----------
    policy
        A trained policy (:func:`rl.load_policy`); None loads the default shipped one.
    instance
        The planner instance.
    parking_point_id
        The stop where the truck parks.
    drones
        Number of drones at this stop.
    customer_ids
        The customers served from this stop.
    assignment
        Optional ``customer -> drone index`` (an OR schedule) forcing who serves whom;
        None lets the policy choose.
    seed
        Seed of the stochastic retries.
    retries
        When the deterministic flight leaves customers unserved, up to this many sampled
        (seeded) flights are tried and the best is kept.

    Returns
    -------
    list[FlownSortie]
        One per customer, in the order of ``customer_ids``.

    Raises
    ------
    planner.model.errors.InputError
        Unknown parking point or customer, bad drone count or assignment.
    """
    if policy is None:
        from rl.agents.policy import load_policy

        policy = load_policy()
    scenario = stop_scenario(
        instance, parking_point_id, drones, customer_ids, assignment, dt_s=policy.options.dt_s
    )
    return _best_flight(policy, instance, scenario, seed, retries)


def _best_flight(
    policy: ActingPolicy, instance: Instance, scenario: StopScenario, seed: int, retries: int
) -> list[FlownSortie]:
    """The deterministic flight, then up to ``retries`` seeded sampled ones until every
    customer is served; the best by successes, then by shorter total flight."""

    def score(res: list[FlownSortie]) -> tuple[int, float]:
        return sum(r.success for r in res), -sum(r.flight_min for r in res if r.success)

    best: list[FlownSortie] | None = None
    for attempt in range(retries + 1):
        if attempt > 0 and hasattr(policy, "seed"):
            policy.seed(seed + attempt)
        sim = _fly_once(policy, scenario, deterministic=attempt == 0)
        res = _sorties(sim, instance, scenario)
        if best is None or score(res) > score(best):
            best = res
        if all(r.success for r in best):
            break
    assert best is not None
    return best
