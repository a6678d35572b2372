"""Every scalar parameter of the compiled kernels, named once, and the one function that packs them.

The kernels take their scalars as two flat vectors, ``par`` (float64) and ``ipar`` (int64),
indexed by the constants below; :func:`pack` fills both from the episode's
:class:`~rl.sim.world.Layout` and :class:`~rl.sim.config.EnvOptions` (its
:class:`~rl.sim.config.RewardConfig` included). Both the packer and every kernel use these
constants, so a parameter's position is written down in exactly one place.

Why vectors and not a ``NamedTuple``: numba unboxes a NamedTuple field by field on every call,
about 1.2 us for ours, against 0.2 us for an array; the step and observation kernels run once
per environment step each, where that would cost some 10 % of the environment's speed.
Module-level integers are compile-time constants in numba, so ``par[STEP_KM]`` costs the same
as a literal index.

Changing a constant changes the compiled kernels: :mod:`rl.sim.kernels.cache` hashes every
module of this package, this one included, and drops numba's stale caches.

The drone status codes live here too: the step, event and observation kernels and
:mod:`rl.sim.drone_sim` all share them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:  # only read attributes: the kernels package imports numpy and numba only
    from rl.sim.config import EnvOptions
    from rl.sim.world import Layout

#: Drone status codes (see :mod:`rl.sim.drone_sim` for their meaning).
LOADING, READY, FLYING, DONE, LOST = 0, 1, 2, 3, 4

#: Airspace around the truck (km) where launching/landing drones are not checked for proximity.
TRUCK_AIRSPACE_KM = 0.1
#: Global-state coordinates are divided by this (km).
GLOBAL_SCALE_KM = 3.0

# ``par`` (float64): dynamics and clock.
STEP_KM = 0  #: km flown per step at full speed
DT_MIN = 1  #: minutes per step
DAMPING = 2  #: velocity blend of the damped dynamics
DELIVERY_KM = 3  #: a move passing this close to a customer delivers
DOCK_KM = 4  #: a move passing this close to the truck docks
START_MIN = 5  #: clock time when the truck parks (rewards decay from it)
HORIZON_MIN = 6  #: the rewards' decay horizon
AIRSPACE_KM = 7  #: :data:`TRUCK_AIRSPACE_KM`
# ``par``: reward weights (:class:`~rl.sim.config.RewardConfig`).
W_OBSTACLE = 8  #: blocked move
W_REDUNDANT = 9  #: visit of an already served customer
W_DELIVERY = 10  #: multiplies the decayed customer reward
W_BATTERY = 11  #: drone lost to an empty battery
W_STEP = 12  #: per airborne step
PROX_KM = 13  #: proximity distance
W_PROX = 14  #: per step within ``PROX_KM`` of another airborne drone
COLL_KM = 15  #: collision distance
W_COLL = 16  #: per new collision
W_APPROACH = 17  #: per km of geodesic progress towards the target
W_UNRETURNED = 18  #: per drone still away at truncation
# ``par``: observation scales.
MAX_FLIGHT_MIN = 19  #: battery endurance, scales the battery margins
RAY_KM = 20  #: range of the obstacle sensors
SCALE_KM = 21  #: :data:`GLOBAL_SCALE_KM`
N_PAR = 22

# ``ipar`` (int64).
DAMPED = 0  #: 1 for the damped dynamics, 0 for kinematic
BATTERY_STEPS = 1  #: steps of flight on a full battery
LOAD_STEPS = 2  #: handling steps per parcel
MAX_STEPS = 3  #: truncation step
K_CUST = 4  #: customers in the local observation
M_DRONES = 5  #: other drones in the local observation
MAX_DRONES = 6  #: drones in the padded global state
MAX_CUST = 7  #: customers in the padded global state
CONTINUOUS = 8  #: 1 for continuous velocity commands, 0 for a discrete action set
N_IPAR = 9


class KernelParams(NamedTuple):
    """The packed parameters of one simulation (the kernels get ``par`` and ``ipar`` apart)."""

    par: np.ndarray
    ipar: np.ndarray

    @property
    def step_km(self) -> float:
        """km flown per step at full speed."""
        return float(self.par[STEP_KM])

    @property
    def battery_steps(self) -> int:
        """Steps of flight on a full battery."""
        return int(self.ipar[BATTERY_STEPS])

    @property
    def load_steps(self) -> int:
        """Handling steps per parcel."""
        return int(self.ipar[LOAD_STEPS])


def pack(layout: Layout, options: EnvOptions) -> KernelParams:
    """The kernels' parameters for an episode of ``layout`` flown with ``options``.

    The step-count conversions (speed to km per step, endurance and handling to steps) are
    made here, once, so that the simulation and its observations agree on them.
    """
    spec, w = layout.drone, options.reward
    par = np.full(N_PAR, np.nan)
    par[STEP_KM] = spec.speed_kmh / 60.0 * options.dt_min
    par[DT_MIN] = options.dt_min
    par[DAMPING] = options.damping
    par[DELIVERY_KM] = options.delivery_km
    par[DOCK_KM] = options.dock_km
    par[START_MIN] = layout.start_min
    par[HORIZON_MIN] = layout.horizon_min
    par[AIRSPACE_KM] = TRUCK_AIRSPACE_KM
    par[W_OBSTACLE] = w.obstacle
    par[W_REDUNDANT] = w.redundant_visit
    par[W_DELIVERY] = w.delivery_scale
    par[W_BATTERY] = w.battery_loss
    par[W_STEP] = w.step_cost
    par[PROX_KM] = w.proximity_km
    par[W_PROX] = w.proximity
    par[COLL_KM] = w.collision_km
    par[W_COLL] = w.collision
    par[W_APPROACH] = w.approach_per_km
    par[W_UNRETURNED] = w.unreturned
    par[MAX_FLIGHT_MIN] = spec.max_flight_min
    par[RAY_KM] = options.ray_km
    par[SCALE_KM] = GLOBAL_SCALE_KM
    ipar = np.full(N_IPAR, -1, dtype=np.int64)
    ipar[DAMPED] = int(options.dynamics != "kinematic")
    ipar[BATTERY_STEPS] = max(1, round(spec.max_flight_min / options.dt_min))
    ipar[LOAD_STEPS] = round(spec.handling_min / options.dt_min)
    ipar[MAX_STEPS] = layout.max_steps
    ipar[K_CUST] = options.k_customers
    ipar[M_DRONES] = options.m_drones
    ipar[MAX_DRONES] = options.max_drones
    ipar[MAX_CUST] = options.max_customers
    ipar[CONTINUOUS] = int(options.actions == "continuous")
    return KernelParams(par, ipar)
