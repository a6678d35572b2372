"""The generator's knobs (:class:`GeneratorConfig`) and the paper's presets.

The presets follow the source paper's scales (section 4, Table 2). A config is checked by
:func:`check_config` before :func:`planner.instances.generate.generate` draws from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from planner.model.errors import InputError
from planner.model.instance import Objective, Point

#: Side of the paper's 8 x 8 square-mile area in km.
AREA_KM = round(8 * 1.609344, 3)


@dataclass(frozen=True)
class GeneratorConfig:
    """Every knob of :func:`generate`; change one with :func:`dataclasses.replace`.

    Attributes
    ----------
    name
        Prefix of the instance name; the seed is appended (``paper-m-s1``).
    trucks, drones_per_truck
        Fleet size; every truck starts and ends at the depot.
    parking_points
        Number of parking points.
    customers_per_stop
        ``(min, max)``: each parking point gets a uniform integer count in this range.
    obstacles
        Number of rectangular buildings.
    area_km
        Side of the square area ``[0, area_km]^2``.
    sigma_km
        Standard deviation (per axis) of a customer's offset from its parking point.
    depot
        Start and end of every truck; None means the area centre.
    min_separation_km
        Least distance between parking points; None means ``0.5 * side / sqrt(n)``.
    obstacle_size_km
        ``(min, max)`` of a building's width and height (uniform, independently).
    near_obstacle_fraction
        Share of buildings placed across a parking point's sortie line.
    fixed_parking
        Give customers their ``parking_point``; otherwise they are assigned by distance.
    """

    name: str = "custom"
    trucks: int = 2
    drones_per_truck: int = 2
    parking_points: int = 6
    customers_per_stop: tuple[int, int] = (2, 4)
    obstacles: int = 3
    area_km: float = AREA_KM
    sigma_km: float = 0.8
    depot: Point | None = None
    truck_speed_kmh: float = 40.0
    drone_speed_kmh: float = 60.0
    max_flight_min: float = 10.0
    handling_min: float = 1.0
    horizon_min: float = 480.0
    balance_tolerance: float | None = 0.3
    objective: Objective = field(
        default_factory=lambda: Objective(
            reward=1.0, delivery_time=0.02, makespan=0.0, flight_time=0.0
        )
    )
    fixed_parking: bool = True
    reward_base: float = 10.0
    reward_cv: float = 0.3
    min_separation_km: float | None = None
    obstacle_size_km: tuple[float, float] = (0.15, 0.5)
    near_obstacle_fraction: float = 1.0

    @property
    def max_flight_km(self) -> float:
        """One-way drone range in km."""
        return self.max_flight_min / 60.0 * self.drone_speed_kmh / 2.0


#: The paper's scales (section 4, Table 2): 2 trucks with 2, 4 or 8 drones each, customers
#: per stop between 1x and 3x a truck's drones (paper-s: 2..4 so that it stays <= 24 customers
#: for the exact MIP), and 3, 4 and 6 buildings as in Table 2.
PRESETS: dict[str, GeneratorConfig] = {
    "tiny": GeneratorConfig(
        name="tiny",
        drones_per_truck=1,
        parking_points=3,
        customers_per_stop=(2, 2),
        obstacles=1,
        area_km=5.0,
        sigma_km=0.6,
    ),
    "paper-s": GeneratorConfig(
        name="paper-s", parking_points=6, customers_per_stop=(2, 4), obstacles=3
    ),
    "paper-m": GeneratorConfig(
        name="paper-m",
        drones_per_truck=4,
        parking_points=11,
        customers_per_stop=(4, 12),
        obstacles=4,
    ),
    "paper-l": GeneratorConfig(
        name="paper-l",
        drones_per_truck=8,
        parking_points=30,
        customers_per_stop=(8, 24),
        obstacles=6,
    ),
}


def preset_config(name: str) -> GeneratorConfig:
    """The preset called ``name``; raises :class:`InputError` for an unknown one."""
    try:
        return PRESETS[name]
    except KeyError:
        known = ", ".join(sorted(PRESETS))
        raise InputError(f"unknown preset {name!r} (known: {known})", field="preset") from None


def check_config(c: GeneratorConfig) -> None:
    """Raise :class:`InputError` naming the first knob out of range."""

    def bad(knob: str, reason: str) -> InputError:
        return InputError(reason, field=knob)

    for knob in ("trucks", "drones_per_truck", "parking_points"):
        if getattr(c, knob) < 1:
            raise bad(knob, f"must be >= 1, got {getattr(c, knob)}")
    if c.obstacles < 0:
        raise bad("obstacles", f"must be >= 0, got {c.obstacles}")
    lo, hi = c.customers_per_stop
    if not 0 <= lo <= hi:
        raise bad("customers_per_stop", f"needs 0 <= min <= max, got ({lo}, {hi})")
    smin, smax = c.obstacle_size_km
    if not 0 < smin <= smax:
        raise bad("obstacle_size_km", f"needs 0 < min <= max, got ({smin}, {smax})")
    for knob in ("area_km", "sigma_km", "truck_speed_kmh", "drone_speed_kmh", "max_flight_min"):
        value = getattr(c, knob)
        if not (math.isfinite(value) and value > 0):
            raise bad(knob, f"must be > 0, got {value}")
    if not 0.0 <= c.near_obstacle_fraction <= 1.0:
        raise bad("near_obstacle_fraction", f"must be in [0, 1], got {c.near_obstacle_fraction}")
