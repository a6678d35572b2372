"""The immutable problem instance (docs/model.md section 2).

An :class:`Instance` checks its structural invariants when it is constructed
(:func:`planner.model.invariants.check_invariants`: numbers in range, unique ids,
references, polygons, nothing inside an obstacle), so ``Instance(...)`` and
:func:`dataclasses.replace` raise :class:`~planner.model.errors.InputError` naming the
field and the id. Whether every customer is within drone range of a parking point is
checked apart, by :func:`planner.model.validation.check_reachable`: the loaders
(:func:`planner.io.json_io.load_instance`) and generators call it, and ``planner place``
reads instances that have no parking points yet without it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, TypeVar

from planner.model.invariants import check_invariants

if TYPE_CHECKING:
    from planner.model.geometry import FlightGeometry

Point = tuple[float, float]
_T = TypeVar("_T")

SCHEMA_VERSION = 1


@dataclass(frozen=True)
class Truck:
    """A truck with its start and end depot and how many drones it carries."""

    id: str
    start: Point
    end: Point
    drones: int


@dataclass(frozen=True)
class DroneSpec:
    """The one drone type of an instance."""

    speed_kmh: float = 60.0
    max_flight_min: float = 30.0
    handling_min: float = 1.0


@dataclass(frozen=True)
class ParkingPoint:
    """A place where a truck can park and launch its drones."""

    id: str
    x: float
    y: float

    @property
    def xy(self) -> Point:
        return (self.x, self.y)


@dataclass(frozen=True)
class Customer:
    """A customer; ``parking_point`` fixes the stop it must be served from."""

    id: str
    x: float
    y: float
    reward: float = 10.0
    parking_point: str | None = None

    @property
    def xy(self) -> Point:
        return (self.x, self.y)


@dataclass(frozen=True)
class Obstacle:
    """A simple polygon that drones may not enter (touching its boundary is allowed)."""

    id: str
    polygon: tuple[Point, ...]


@dataclass(frozen=True)
class Objective:
    """Weights of the score; planners maximise ``score`` (spec section 5)."""

    reward: float = 1.0
    delivery_time: float = 0.0
    makespan: float = 0.0
    flight_time: float = 0.0


@dataclass(frozen=True)
class Instance:
    """A truck–drone delivery instance; constructing one checks its invariants.

    Attributes follow the spec's JSON fields one to one; ``reward_decay_horizon_min``
    is the spec's ``reward_decay.horizon_min``.
    """

    name: str
    trucks: tuple[Truck, ...]
    parking_points: tuple[ParkingPoint, ...]
    customers: tuple[Customer, ...]
    obstacles: tuple[Obstacle, ...] = ()
    truck_speed_kmh: float = 40.0
    road_factor: float = 1.0
    drone: DroneSpec = field(default_factory=DroneSpec)
    reward_decay_horizon_min: float = 480.0
    balance_tolerance: float | None = 0.3
    objective: Objective = field(default_factory=Objective)
    schema_version: int = SCHEMA_VERSION

    def __post_init__(self) -> None:
        check_invariants(self)

    # -- lookups ---------------------------------------------------------------------------
    @cached_property
    def truck_index(self) -> dict[str, int]:
        return {t.id: i for i, t in enumerate(self.trucks)}

    @cached_property
    def parking_index(self) -> dict[str, int]:
        return {p.id: i for i, p in enumerate(self.parking_points)}

    @cached_property
    def customer_index(self) -> dict[str, int]:
        return {c.id: i for i, c in enumerate(self.customers)}

    @cached_property
    def geometry(self) -> FlightGeometry:
        """Obstacle-aware drone distances, built once per instance and cached."""
        from planner.model.geometry import FlightGeometry

        return FlightGeometry(tuple(o.polygon for o in self.obstacles))

    # -- the spec's elementary times --------------------------------------------------------
    def truck_minutes(self, a: Point, b: Point) -> float:
        """Truck travel time in minutes between two points (spec section 1)."""
        return self.truck_minutes_per_km * math.hypot(a[0] - b[0], a[1] - b[1])

    @property
    def truck_minutes_per_km(self) -> float:
        """Truck minutes per km of straight-line distance (road factor included)."""
        return self.road_factor / self.truck_speed_kmh * 60.0

    def flight_distance(self, a: Point, b: Point) -> float:
        """Shortest obstacle-avoiding drone distance in km."""
        return self.geometry.distance(a, b)

    def shortest_flight_min(self, parking_point: str, customer: str) -> float:
        """Round-trip flight minutes of the shortest sortie ``parking_point -> customer``."""
        p = self.parking_points[self.parking_index[parking_point]]
        c = self.customers[self.customer_index[customer]]
        return 2.0 * self.flight_distance(p.xy, c.xy) / self.drone.speed_kmh * 60.0

    @property
    def max_flight_km(self) -> float:
        """The longest one-way distance a drone can cover on a round trip."""
        return self.drone.max_flight_min / 60.0 * self.drone.speed_kmh / 2.0

    def derived(self, key: str, build: Callable[[Instance], _T]) -> _T:
        """A value that a higher layer computes from this instance, built once and kept.

        The planning layer's index arrays cost a second on large instances and every
        solver needs them; keeping them here avoids rebuilding while the model stays
        ignorant of what they are (it imports nothing above itself). ``replace`` makes a
        new instance with an empty store.
        """
        store: dict[str, Any] = self.__dict__.setdefault("_derived", {})
        if key not in store:
            store[key] = build(self)
        value: _T = store[key]
        return value
