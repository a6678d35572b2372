"""The kernels' parameter vectors: every slot packed, each from the option it is named after."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rl.sim.config import PAPER_SCENARIOS, EnvOptions, RewardConfig
from rl.sim.drone_sim import DroneSim
from rl.sim.kernels import params as kp
from rl.sim.world import make_layout

#: Every reward weight distinct, so a weight packed into a neighbour's slot shows.
REWARD = RewardConfig(**{f.name: 0.5 + i for i, f in enumerate(dataclasses.fields(RewardConfig))})
OPTIONS = EnvOptions(
    dt_s=3.0, actions="continuous", dynamics="damped", delivery_km=0.07, dock_km=0.08,
    k_customers=3, m_drones=2, n_rays=4, ray_km=0.6, max_drones=9, max_customers=21,
    damping=0.3, reward=REWARD,
)  # fmt: skip


@pytest.mark.parametrize("options", [EnvOptions(), EnvOptions(actions="8dir"), OPTIONS])
def test_every_slot_is_packed(options: EnvOptions) -> None:
    layout = make_layout(PAPER_SCENARIOS["paper-m"], np.random.default_rng(0), options)
    p = kp.pack(layout, options)
    assert p.par.shape == (kp.N_PAR,) and p.par.dtype == np.float64
    assert p.ipar.shape == (kp.N_IPAR,) and p.ipar.dtype == np.int64
    assert np.isfinite(p.par).all()  # a slot no name writes would stay NaN
    assert (p.ipar >= 0).all()  # ... or -1


def test_each_slot_holds_its_option() -> None:
    layout = make_layout(PAPER_SCENARIOS["paper-m"], np.random.default_rng(0), OPTIONS)
    par, ipar = kp.pack(layout, OPTIONS)
    spec, w = layout.drone, REWARD
    want_par = {
        kp.STEP_KM: spec.speed_kmh / 60.0 * OPTIONS.dt_min, kp.DT_MIN: OPTIONS.dt_min,
        kp.DAMPING: 0.3, kp.DELIVERY_KM: 0.07, kp.DOCK_KM: 0.08,
        kp.START_MIN: layout.start_min, kp.HORIZON_MIN: layout.horizon_min,
        kp.AIRSPACE_KM: kp.TRUCK_AIRSPACE_KM, kp.W_OBSTACLE: w.obstacle,
        kp.W_REDUNDANT: w.redundant_visit, kp.W_DELIVERY: w.delivery_scale,
        kp.W_BATTERY: w.battery_loss, kp.W_STEP: w.step_cost, kp.PROX_KM: w.proximity_km,
        kp.W_PROX: w.proximity, kp.COLL_KM: w.collision_km, kp.W_COLL: w.collision,
        kp.W_APPROACH: w.approach_per_km, kp.W_UNRETURNED: w.unreturned,
        kp.MAX_FLIGHT_MIN: spec.max_flight_min, kp.RAY_KM: 0.6, kp.SCALE_KM: kp.GLOBAL_SCALE_KM,
    }  # fmt: skip
    assert sorted(want_par) == list(range(kp.N_PAR))
    for i, v in want_par.items():
        assert par[i] == v, i
    want_ipar = {
        kp.DAMPED: 1, kp.BATTERY_STEPS: round(spec.max_flight_min / OPTIONS.dt_min),
        kp.LOAD_STEPS: round(spec.handling_min / OPTIONS.dt_min), kp.MAX_STEPS: layout.max_steps,
        kp.K_CUST: 3, kp.M_DRONES: 2, kp.MAX_DRONES: 9, kp.MAX_CUST: 21, kp.CONTINUOUS: 1,
    }  # fmt: skip
    assert sorted(want_ipar) == list(range(kp.N_IPAR))
    for i, v in want_ipar.items():
        assert ipar[i] == v, i


def test_the_simulation_reads_its_conversions_from_the_packed_vectors() -> None:
    layout = make_layout(PAPER_SCENARIOS["paper-s"], np.random.default_rng(0), OPTIONS)
    sim = DroneSim(layout, OPTIONS)
    assert sim.step_km == sim.params.par[kp.STEP_KM]
    assert sim.battery_steps == sim.params.ipar[kp.BATTERY_STEPS] == sim.battery[0]
    assert sim.load_steps == sim.params.ipar[kp.LOAD_STEPS]
