"""The drone-stop simulation, one compiled step over all drones (:mod:`rl.sim.kernels.step`).

One truck is parked; its drones fly one parcel per sortie. Drone states:

``LOADING``
    at the truck, handling a parcel for ``handling_min`` (also at the start, as in the spec's
    timeline where handling precedes every flight); then the battery is full again.
``READY``
    at the truck with a parcel; the first move launches it (no battery use while parked).
    The truck has one launch pad: at most one drone launches per step (the lowest index
    among those that try), which also breaks the symmetry between identical drones.
``FLYING``
    airborne; delivers when its move passes within ``delivery_km`` of an unserved customer
    it may serve (it then stops on the customer), docks when it passes within ``dock_km`` of
    the truck while empty (or with nothing left to serve).
``DONE`` / ``LOST``
    back at the truck with nothing left to do / battery ran out away from the truck.

Rewards follow :class:`~rl.sim.config.RewardConfig`; the episode terminates when every drone is
DONE or LOST and is truncated after ``max_steps`` steps.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from planner.model.lpt import lpt_assignment
from rl.sim.config import EnvOptions
from rl.sim.geometry import Geodesics, Obstacles
from rl.sim.kernels import step as ks
from rl.sim.kernels.dispatch import entry
from rl.sim.kernels.params import (
    DONE,
    FLYING,
    LOADING,
    LOST,
    READY,
    KernelParams,
    pack,
)
from rl.sim.world import Layout

__all__ = [
    "DIRECTIONS",
    "DONE",
    "FLYING",
    "LOADING",
    "LOST",
    "READY",
    "DroneSim",
    "FlightRecord",
    "Stats",
]
_S = np.sqrt(0.5)
#: Action directions: 0 hover, 1 N (forward), 2 S (backward), 3 W (left), 4 E (right),
#: then 5 NE, 6 NW, 7 SE, 8 SW.
DIRECTIONS = np.array(
    [[0, 0], [0, 1], [0, -1], [-1, 0], [1, 0], [_S, _S], [-_S, _S], [_S, -_S], [-_S, -_S]]
)


@dataclass
class FlightRecord:
    """The log of one flight in the simulation: launch to docking, or to the battery running out.

    Not a planned :class:`planner.model.solution.Sortie`: it is what a drone actually flew,
    with the steps it took and, when recording, its polyline; ``customer`` stays -1 when it
    delivered nothing, ``returned`` says whether it docked.
    """

    drone: int
    customer: int
    start_step: int
    end_step: int = -1
    delivered_min: float = float("nan")
    path: list[tuple[float, float]] = field(default_factory=list)
    returned: bool = False


@dataclass
class Stats:
    """Episode counters."""

    delivered: int = 0
    collisions: int = 0
    battery_losses: int = 0
    blocked: int = 0
    redundant: int = 0
    sorties: list[FlightRecord] = field(default_factory=list)


def lpt_allowed(round_trip_min: np.ndarray, n_drones: int) -> np.ndarray:
    """``(n_drones, C)``: which drone may serve which customer under LPT on the round trips
    (:func:`planner.model.lpt.lpt_assignment`, as the scripted controller and the planner's
    stop schedules deal them out)."""
    allowed = np.zeros((n_drones, len(round_trip_min)), dtype=bool)
    for i, queue in enumerate(lpt_assignment(round_trip_min, n_drones)):
        allowed[i, queue] = True
    return allowed


class DroneSim:
    """State and dynamics of one stop; the envs in :mod:`rl.envs.drone_stop` wrap it.

    Parameters
    ----------
    layout
        The episode's geometry.
    options
        Simulation options.
    record
        Keep each sortie's flown polyline (used by :func:`rl.bridge.fly_stop.fly_stop`).

    Notes
    -----
    The state arrays (``pos``, ``vel``, ``status``, ``G``, ``W`` ...) are updated in place
    by the compiled step: copy one to keep it across steps, and assign into it
    (``sim.pos[:] = ...``) rather than rebinding it (the kernels' argument tuples are built
    once and hold the arrays themselves).
    """

    def __init__(self, layout: Layout, options: EnvOptions, record: bool = False) -> None:
        self.layout = layout
        self.opt = options
        self.record = record
        n, c = layout.n_drones, len(layout.customers)
        self.n, self.c = n, c
        self.drone_index = np.arange(n)  #: 0 .. n-1, shared by the observation calls
        self.obstacles = Obstacles(layout.obstacles)  # type: ignore[arg-type]
        customers = np.ascontiguousarray(layout.customers, dtype=float).reshape(c, 2)
        truck = np.ascontiguousarray(layout.truck, dtype=float)
        targets = np.vstack([customers, truck[None]])
        self.geo = Geodesics(self.obstacles, targets, options.clearance_km)
        spec = layout.drone
        #: The kernels' parameters (:mod:`rl.sim.kernels.params`), the step conversions included.
        self.params: KernelParams = pack(layout, options)
        self.step_km = self.params.step_km
        self.battery_steps = self.params.battery_steps
        self.load_steps = self.params.load_steps
        #: The discrete action directions (only the hover row for continuous commands).
        self.dirs = np.ascontiguousarray(DIRECTIONS[: max(options.n_actions, 1)])
        self.shortest_min = 2.0 * self.geo.from_last[:c] / spec.speed_kmh * 60.0
        if options.assignment == "lpt" and layout.allowed.all():
            # EnvOptions.assignment: the stop's customers dealt out as the OR stage does
            allowed = lpt_allowed(self.shortest_min + spec.handling_min, n)
            self.layout = layout = replace(layout, allowed=allowed)
        self.t = 0
        self.pos = np.repeat(truck[None], n, axis=0)
        self.vel = np.zeros((n, 2))
        self.battery = np.full(n, self.battery_steps, dtype=np.int64)
        self.carrying = np.zeros(n, dtype=bool)
        self.status = np.full(n, LOADING, dtype=np.int64)
        self.load_left = np.full(n, self.load_steps, dtype=np.int64)
        self.served = np.zeros(c, dtype=bool)
        self.served_by = np.full(c, -1, dtype=np.int64)
        self.served_min = np.full(c, np.nan)
        self.in_contact = np.zeros((n, n), dtype=bool)
        self.G = np.empty((n, c + 1))
        self.W = np.empty((n, c + 1, 2))
        #: Which discrete moves stay clear of the obstacles; no column for continuous commands.
        self.move_ok = np.empty((n, options.n_actions), dtype=bool)
        # The step kernel's unused action argument (commands when discrete, indices when not).
        self._no_cmd, self._no_act = np.zeros((n, 2)), np.zeros(n, dtype=np.int64)
        self._gpos = np.full((n, 2), np.nan)  # where G, W, move_ok were last computed
        self.stats = Stats()
        self.current: list[FlightRecord | None] = [None] * n
        #: Constant inputs of the observation kernels (filled by :mod:`rl.sim.observations`).
        self.obs_cache: tuple[Any, ...] | None = None
        #: The observation kernels' entry points for this simulation's argument types.
        self.obs_entries: dict[str, Callable[..., Any]] = {}
        self._allowed = np.ascontiguousarray(layout.allowed, dtype=bool)
        self._rewards = np.ascontiguousarray(layout.rewards, dtype=float)
        self._world = (customers, truck, self._rewards, self._allowed, self.geo.targets,
                       self.geo.vertices, self.geo.tv)  # fmt: skip
        self._events = (np.empty(n, dtype=np.int64), np.empty((n, 2)), np.empty((n, 2)),
                        np.empty(n, dtype=bool), np.empty(n, dtype=bool),
                        np.empty(n, dtype=bool))  # fmt: skip
        ks.finish_loading(self.status, self.load_left, self.carrying, self.battery,
                          self._allowed, self.served, self.battery_steps)  # fmt: skip
        self.refresh()
        self.phi = ks.potential(self.G, self.served, self.carrying, self._allowed)
        #: The step kernel's state tuple, built once: building it per step costs more than
        #: some of the step's phases.
        self._state = (self.pos, self.vel, self.battery, self.carrying, self.status,
                       self.load_left, self.served, self.served_by, self.served_min,
                       self.in_contact, self.G, self.W, self.move_ok, self.phi,
                       self._gpos)  # fmt: skip
        self._continuous = options.continuous
        par, ipar = self.params
        self._step_args = (par, ipar, self.dirs, self._state, self._world, self.obstacles.geom,
                           self._events)  # fmt: skip
        self._step_fn: Callable[..., Any] | None = None

    # -- derived quantities ---------------------------------------------------------------
    @property
    def time_min(self) -> float:
        """Minutes since the truck parked."""
        return self.t * self.opt.dt_min

    def remaining(self) -> np.ndarray:
        """``(N,)`` whether each drone still has an unserved customer it may serve."""
        return np.asarray(ks.remaining(self._allowed, self.served))

    def values(self) -> np.ndarray:
        """Reward each customer would pay if delivered now."""
        return np.asarray(ks.values(self._rewards, self.t, self.params.par))

    def refresh(self) -> None:
        """Recompute geodesics from the drones and the obstacle action mask."""
        g = self.geo
        ks.refresh(self.pos, self._gpos, self.dirs, self.step_km, g.targets, g.vertices, g.tv,
                   self.obstacles.geom, self.G, self.W, self.move_ok,
                   self.opt.continuous)  # fmt: skip

    # -- the step ---------------------------------------------------------------------------
    def step(self, actions: np.ndarray) -> tuple[np.ndarray, bool, bool]:
        """Advance one step.

        Parameters
        ----------
        actions
            Discrete action sets: ``(N,)`` action index per drone. Continuous: ``(N, 2)``
            velocity commands (any float array; norms above 1 are scaled to 1, non-finite
            rows hover). Ignored for drones not at READY/FLYING.

        Returns
        -------
        rewards, terminated, truncated
        """
        if self._continuous:
            cmd = np.ascontiguousarray(actions, dtype=np.float64).reshape(self.n, 2)
            a = self._no_act
        else:
            a = np.ascontiguousarray(actions, dtype=np.int64).reshape(self.n)
            cmd = self._no_cmd
        self.t += 1
        args = (a, cmd, self.t, *self._step_args)
        if self._step_fn is None:  # resolved once: the arguments keep their types
            self._step_fn = entry(ks.step, args)
        r, terminated, truncated, launch, lx, ly, counts = self._step_fn(*args)
        st = self.stats
        st.blocked += counts[0]
        st.redundant += counts[1]
        st.delivered += counts[2]
        st.collisions += counts[3]
        st.battery_losses += counts[4]
        if launch >= 0:
            self.current[launch] = FlightRecord(launch, -1, self.t - 1, path=[(lx, ly)])
        if counts[2] or counts[4] or counts[5] or self.record:
            self._bookkeeping()
        return r, terminated, truncated

    def _bookkeeping(self) -> None:
        """Flight records of the drones with an event this step (few, so plain Python)."""
        cust, closest, new, docked, lost, air = self._events
        if self.record:
            for i in np.nonzero(air)[0]:
                cur = self.current[i]
                if cur is None:
                    continue
                if cust[i] >= 0:
                    cur.path.append((float(closest[i, 0]), float(closest[i, 1])))
                cur.path.append((float(new[i, 0]), float(new[i, 1])))
        for i in np.nonzero(cust >= 0)[0]:
            cur = self.current[i]
            if cur is not None:
                cur.customer = int(cust[i])
                cur.delivered_min = self.time_min
        for i in np.nonzero(docked)[0]:
            cur = self.current[i]
            if cur is not None:
                if self.record:
                    cur.path.append((float(self.layout.truck[0]), float(self.layout.truck[1])))
                cur.end_step = self.t
                cur.returned = True
                self.stats.sorties.append(cur)
                self.current[i] = None
        for i in np.nonzero(lost)[0]:
            cur = self.current[i]
            if cur is not None:
                cur.end_step = self.t
                self.stats.sorties.append(cur)
                self.current[i] = None
