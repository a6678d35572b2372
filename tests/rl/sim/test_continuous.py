"""Continuous velocity commands: the clip, exact motion, obstacle blocking, docking, delivery."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.model.errors import InputError
from rl.sim.config import PAPER_SCENARIOS, EnvOptions
from rl.sim.drone_sim import FLYING, LOADING, READY, DroneSim
from rl.sim.observations import local_obs, local_size
from rl.sim.world import make_layout
from tests.rl.sim.stops import BUILDING, airborne, hand_sim

KINEMATIC = EnvOptions(actions="continuous", dynamics="kinematic")
DAMPED = EnvOptions(actions="continuous", dynamics="damped")
STEP_KM = 0.1
#: Commands inside, on and far outside the box, and non-finite ones.
COMPONENT = st.one_of(
    st.floats(-1.0, 1.0),
    st.floats(-1e6, 1e6, allow_nan=False),
    st.sampled_from([0.0, math.nan, math.inf, -math.inf]),
)
COMMANDS = st.lists(st.tuples(COMPONENT, COMPONENT), min_size=1, max_size=30)


def _clipped(a: tuple[float, float]) -> np.ndarray:
    u = np.array(a, dtype=float)
    if not np.isfinite(u).all():
        return np.zeros(2)
    n = math.hypot(*u)
    return u / n if n > 1.0 else u


def _inside_building(x: float, y: float) -> bool:
    return 0.1 + 1e-9 < x < 0.5 - 1e-9 and -0.2 + 1e-9 < y < 0.2 - 1e-9


def test_options_validate_the_action_set_and_dynamics() -> None:
    with pytest.raises(InputError, match="actions"):
        EnvOptions(actions="6dir")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="dynamics"):
        EnvOptions(dynamics="rocket")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="damping"):
        EnvOptions(damping=0.0)
    assert KINEMATIC.continuous and KINEMATIC.n_actions == 0 and KINEMATIC.action_dim == 2
    assert not EnvOptions(actions="8dir").continuous and EnvOptions(actions="8dir").n_actions == 9


def test_continuous_observation_has_no_mask_block() -> None:
    assert local_size(KINEMATIC) == local_size(EnvOptions(actions="8dir")) - 9
    sim = DroneSim(make_layout(PAPER_SCENARIOS["paper-s"], np.random.default_rng(0), KINEMATIC),
                   KINEMATIC)  # fmt: skip
    assert local_obs(sim).shape == (4, local_size(KINEMATIC))
    assert sim.move_ok.shape == (4, 0)


@settings(max_examples=60, deadline=None)
@given(COMMANDS, st.booleans())
def test_displacement_never_exceeds_speed_and_follows_the_command(
    commands: list[tuple[float, float]], damped: bool
) -> None:
    # Far from everything: no obstacle, delivery or docking interferes.
    sim = hand_sim([(5.0, 5.0)], DAMPED if damped else KINEMATIC)
    airborne(sim, 0, -3.0, -3.0, carrying=True)
    for a in commands:
        before = sim.pos[0].copy()
        sim.step(np.array([a]))
        move = sim.pos[0] - before
        assert math.hypot(*move) <= STEP_KM * (1 + 1e-12)
        assert math.hypot(*sim.vel[0]) * sim.opt.dt_min <= STEP_KM * (1 + 1e-12)
        if not damped:
            assert np.allclose(move, _clipped(a) * STEP_KM, rtol=0, atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(COMMANDS, st.booleans(), st.floats(-0.5, 0.5), st.floats(-0.4, 0.4))
def test_no_position_is_ever_inside_an_obstacle(
    commands: list[tuple[float, float]], damped: bool, x0: float, y0: float
) -> None:
    if _inside_building(x0, y0):
        x0 = 0.05
    sim = hand_sim([(0.9, 0.9)], DAMPED if damped else KINEMATIC, obstacles=(BUILDING,))
    airborne(sim, 0, x0, y0, carrying=True)
    for a in commands:
        # Steer into the building half of the time, so that many moves try to enter it.
        sim.step(np.array([a]))
        assert not _inside_building(*sim.pos[0])
        aim = np.array([0.3, 0.0]) - sim.pos[0]
        sim.step(np.array([aim / max(np.hypot(*aim), 1e-9)]))
        assert not _inside_building(*sim.pos[0])


def test_a_move_into_an_obstacle_stops_at_its_face_and_is_counted() -> None:
    sim = hand_sim([(0.9, 0.9)], KINEMATIC, obstacles=(BUILDING,))
    airborne(sim, 0, 0.05, 0.0, carrying=True)
    sim.step(np.array([[1.0, 0.0]]))  # the face is 0.05 km ahead: half the move is flown
    assert sim.pos[0] == pytest.approx([0.1, 0.0], abs=STEP_KM / 4096) and sim.stats.blocked == 1
    assert sim.vel[0] * sim.opt.dt_min == pytest.approx(sim.pos[0] - [0.05, 0.0])
    sim.step(np.array([[0.0, 1.0]]))  # along the face: free
    assert sim.pos[0, 1] == pytest.approx(0.1) and sim.stats.blocked == 1


def test_a_drone_hugging_a_wall_slides_along_it() -> None:
    # On the face x = 0.1, commanded a hair into the wall: every part of the move ends
    # inside, so the drone slides along the face instead of staying put.
    sim = hand_sim([(0.9, 0.9)], KINEMATIC, obstacles=(BUILDING,))
    airborne(sim, 0, 0.1, -0.1, carrying=True)
    u = np.array([1e-3, 1.0]) / math.hypot(1e-3, 1.0)
    sim.step(u[None])
    assert sim.pos[0, 0] == pytest.approx(0.1, abs=1e-12) and sim.stats.blocked == 1
    assert sim.pos[0, 1] == pytest.approx(-0.1 + u[1] * STEP_KM)
    assert not _inside_building(*sim.pos[0])


@settings(max_examples=80, deadline=None)
@given(st.floats(0.0, 2 * math.pi), st.floats(-0.95, 0.95), st.floats(0.0, 1.0))
def test_a_drone_passing_within_dock_km_of_the_truck_docks(
    theta: float, offset: float, where: float
) -> None:
    sim = hand_sim([(1.5, 1.5)], KINEMATIC, handling_min=1.0)
    d = np.array([math.cos(theta), math.sin(theta)])
    perp = np.array([-d[1], d[0]])
    # The move's closest point to the truck lies `offset * dock_km` away, `where` along it.
    start = -where * STEP_KM * d + offset * sim.opt.dock_km * perp
    airborne(sim, 0, float(start[0]), float(start[1]), carrying=False)
    sim.step(np.array([d]))
    assert sim.status[0] == LOADING
    assert sim.pos[0].tolist() == [0.0, 0.0]


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 2 * math.pi), st.floats(0.0, 0.95), st.floats(0.0, 1.0))
def test_a_move_passing_a_customer_delivers_it(theta: float, offset: float, where: float) -> None:
    c = np.array([0.7, -0.4])
    sim = hand_sim([(0.7, -0.4)], KINEMATIC)
    d = np.array([math.cos(theta), math.sin(theta)])
    perp = np.array([-d[1], d[0]])
    start = c - where * STEP_KM * d + offset * sim.opt.delivery_km * perp
    airborne(sim, 0, float(start[0]), float(start[1]), carrying=True)
    sim.step(np.array([d]))
    assert sim.served[0] and sim.stats.delivered == 1 and not sim.carrying[0]
    assert sim.pos[0].tolist() == pytest.approx(c.tolist())


def test_a_move_missing_the_customer_by_a_little_does_not_deliver() -> None:
    sim = hand_sim([(0.7, 0.0)], KINEMATIC)
    airborne(sim, 0, 0.65, 0.061, carrying=True)
    sim.step(np.array([[1.0, 0.0]]))
    assert not sim.served[0] and sim.carrying[0]


def test_one_launch_pad_and_zero_command_hovers() -> None:
    sim = hand_sim([(0.5, 0.5), (-0.5, 0.5)], KINEMATIC, drones=2)
    assert sim.status.tolist() == [READY, READY]
    sim.step(np.zeros((2, 2)))
    assert sim.status.tolist() == [READY, READY]  # hover: nobody leaves
    sim.step(np.array([[0.0, 1.0], [0.0, 1.0]]))
    assert sim.status.tolist() == [FLYING, READY]
    assert sim.pos[1].tolist() == [0.0, 0.0]


def test_damped_velocity_follows_the_mpe_update_and_is_clipped() -> None:
    sim = hand_sim([(5.0, 5.0)], DAMPED)
    airborne(sim, 0, -3.0, -3.0, carrying=True)
    speed = STEP_KM / sim.opt.dt_min
    v = np.zeros(2)
    for a in ([1.0, 0.0], [1.0, 0.0], [0.0, 3.0], [-1.0, -1.0]):
        u = _clipped((a[0], a[1]))
        v = 0.75 * v + 0.25 * speed * u
        v = v / max(1.0, np.hypot(*v) / speed)
        before = sim.pos[0].copy()
        sim.step(np.array([a]))
        assert sim.vel[0] == pytest.approx(v)
        assert sim.pos[0] - before == pytest.approx(v * sim.opt.dt_min)


def test_same_seed_same_trajectory() -> None:
    def run(seed: int) -> list[np.ndarray]:
        layout = make_layout(PAPER_SCENARIOS["paper-m"], np.random.default_rng(seed), KINEMATIC)
        sim = DroneSim(layout, KINEMATIC)
        rng = np.random.default_rng(seed)
        out = []
        for _ in range(80):
            r, *_ = sim.step(rng.uniform(-1, 1, (sim.n, 2)))
            out.append(np.concatenate([sim.pos.ravel(), r, local_obs(sim).ravel()]))
        return out

    a, b, c = run(3), run(3), run(4)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))
