"""The geometry a ``"pointer-turn"`` actor head scores its turns with (numpy; the torch head
in :mod:`rl.agents.heads` computes the same features).

For each turn of the drone's heading, the features say how close that step would bring the
drone to each observed airborne neighbour, both flying straight on for one step (the
neighbour at its observed velocity): the closest approach over the step, as the teacher
(:mod:`rl.training.teacher`) computes it before it turns. Three features per turn, each a
function of the smallest gap ``g``: ``max(0, 1 - g / (1.25 collision))``, a sharp sigmoid of
``1.25 collision - g`` and ``max(0, 1 - g / proximity)``. The head adds them, times three
learned weights, to its learned turn scores: a clone whose turn scores came from the actor's
MLP alone named the teacher's turn in 20-26 % of the steps the teacher turned.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from rl.sim.config import EnvOptions
from rl.sim.observations import DRONE_OFFSET_KM, PER_CUSTOMER, PER_DRONE, SELF, TRUCK, VELOCITY

#: Features per turn (see the module docstring).
TURN_FEATURES = 3
#: The gap (in offset units) that absent neighbour slots count as: far beyond any radius.
FAR_GAP = 1e3


@dataclass(frozen=True)
class TurnGeometry:
    """Lengths in the observation's offset units (:data:`DRONE_OFFSET_KM` km).

    ``m_drones`` neighbour slots; ``step``: a full-speed step of the drones the policy is
    trained on; ``collision`` and ``proximity``: the reward's radii.
    """

    m_drones: int
    step: float
    collision: float
    proximity: float

    def __post_init__(self) -> None:
        if self.m_drones < 1 or min(self.step, self.collision, self.proximity) <= 0.0:
            raise ValueError(f"a turn geometry needs neighbours and positive lengths: {self}")

    @classmethod
    def of(cls, options: EnvOptions, speed_kmh: float) -> TurnGeometry:
        """The geometry of drones at ``speed_kmh`` flown with ``options``."""
        rw = options.reward
        step_km = speed_kmh / 60.0 * options.dt_min
        unit = DRONE_OFFSET_KM
        return cls(options.m_drones, step_km / unit, rw.collision_km / unit,
                   rw.proximity_km / unit)  # fmt: skip

    def as_tuple(self) -> tuple[float, float, float, float]:
        """``(m_drones, step, collision, proximity)``, as saved with a policy."""
        return (float(self.m_drones), self.step, self.collision, self.proximity)

    @classmethod
    def from_tuple(cls, saved: Iterable[float]) -> TurnGeometry:
        """The geometry :meth:`as_tuple` saved."""
        m, step, collision, proximity = (float(v) for v in saved)
        return cls(int(m), step, collision, proximity)


@functools.lru_cache(maxsize=16)
def turn_cos_sin_np(
    turns_deg: tuple[float, ...], dtype: str = "float32"
) -> tuple[np.ndarray, np.ndarray]:
    """The turns' cosines and sines in ``dtype`` (its name), built once (read-only arrays);
    computed in float64 and rounded, so that they do not depend on the CPU's SIMD routines."""
    angles = np.deg2rad(np.asarray(turns_deg, dtype=np.float64))
    cos, sin = np.cos(angles).astype(dtype), np.sin(angles).astype(dtype)
    cos.setflags(write=False)
    sin.setflags(write=False)
    return cos, sin


def neighbour_block(k: int) -> int:
    """Index of the first neighbour slot in a local observation with ``k`` customer slots."""
    return SELF + TRUCK + PER_CUSTOMER * k


def turn_features_np(
    obs: np.ndarray, unit: np.ndarray, k: int, turns_deg: Sequence[float], geo: TurnGeometry
) -> np.ndarray:
    """``(B, T, 3)`` features (module docstring) of turning the unit heading ``unit (B, 2)``
    by each of ``turns_deg``, in the dtype of ``unit`` (float32, or float64 for the numpy
    actor); ``obs`` has the same dtype."""
    real = unit.dtype.type
    b, m, base = len(obs), geo.m_drones, neighbour_block(k)
    cos, sin = (x[None, :] for x in turn_cos_sin_np(tuple(turns_deg), unit.dtype.name))
    step = real(geo.step)
    ux = (cos * unit[:, :1] - sin * unit[:, 1:]) * step
    uy = (sin * unit[:, :1] + cos * unit[:, 1:]) * step
    blk = obs[:, base : base + PER_DRONE * m].reshape(b, m, PER_DRONE)
    vx = (blk[:, :, 4] + obs[:, VELOCITY : VELOCITY + 1]) * step
    vy = (blk[:, :, 5] + obs[:, VELOCITY + 1 : VELOCITY + 2]) * step
    d0x, d0y = -blk[:, None, :, 1], -blk[:, None, :, 2]
    dvx, dvy = ux[:, :, None] - vx[:, None, :], uy[:, :, None] - vy[:, None, :]
    den = np.maximum(dvx * dvx + dvy * dvy, real(1e-12))
    t = np.clip(-(d0x * dvx + d0y * dvy) / den, real(0.0), real(1.0))
    gx, gy = d0x + t * dvx, d0y + t * dvy
    gap = np.sqrt(gx * gx + gy * gy + real(1e-12))
    gap = np.where(blk[:, None, :, 0] > 0.5, gap, real(FAR_GAP)).min(axis=2)
    return _features_np(gap, geo)


def _features_np(gap: np.ndarray, geo: TurnGeometry) -> np.ndarray:
    real = gap.dtype.type
    near = real(1.25 * geo.collision)
    sharp = real(0.1 * geo.collision)
    edge = real(60.0)
    return np.stack(
        [
            np.maximum(real(0.0), real(1.0) - gap / near),
            real(1.0) / (real(1.0) + np.exp(np.clip((gap - near) / sharp, -edge, edge))),
            np.maximum(real(0.0), real(1.0) - gap / real(geo.proximity)),
        ],
        axis=-1,
    ).astype(real)
