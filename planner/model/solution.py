"""The immutable solution (docs/model.md section 3)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from planner.model.instance import SCHEMA_VERSION, Point


@dataclass(frozen=True)
class Route:
    """The stops of one truck in visiting order."""

    truck: str
    stops: tuple[str, ...]


@dataclass(frozen=True)
class Sortie:
    """One delivery: a drone of ``truck`` flies from ``parking_point`` to ``customer``.

    ``flight_min`` is the round-trip flight time; ``None`` means the shortest
    possible. ``path`` is the flown polyline, out and back, when the planner states it.
    """

    truck: str
    drone: int
    parking_point: str
    customer: str
    flight_min: float | None = None
    path: tuple[Point, ...] | None = None
    extra: Mapping[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class Solution:
    """A plan: one route per truck and one sortie per delivery.

    A drone performs its sorties at one parking point in the order they appear in
    ``sorties`` (spec section 3). ``extra`` keeps fields outside the spec (metrics,
    solver status, timings) so that a solution round-trips through JSON unchanged.
    """

    instance: str
    method: str
    routes: tuple[Route, ...]
    sorties: tuple[Sortie, ...]
    extra: Mapping[str, Any] = field(default_factory=dict, compare=False)
    schema_version: int = SCHEMA_VERSION
