"""The typed seam between the hybrid planner and the RL stage (like SB3's ``PolicyPredictor``).

The hybrid solver needs two things from :mod:`rl`: something that flies one stop
(:class:`StopFlyer`) and, for every customer of that stop, the flight it flew
(:class:`FlownSortie`). Both are :class:`typing.Protocol` classes, so they are matched
by shape: :mod:`rl.bridge` satisfies them without importing :mod:`planner.solvers`, and
a test may hand the solver a plain stand-in object. Nothing here imports :mod:`rl`, so
the hybrid still plans (every sortie a counted fallback) where rl is not installed.

The flyer itself is obtained from :func:`rl.bridge.flyer.load_flyer` (a path, a policy
object or None for the shipped policy), or passed in ready-made as ``params['policy']``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Protocol, runtime_checkable

from planner.model.instance import Instance, Point


class FlownSortie(Protocol):
    """One customer's flight as the RL stage reports it; the hybrid checks it against the
    spec's sortie rules (:func:`planner.solvers.hybrid.flights.check_flown`) before use.

    Read-only properties, so a frozen dataclass with narrower field types (a ``tuple``
    path, a plain ``float``) satisfies it.
    """

    @property
    def customer(self) -> str:
        """The customer id."""

    @property
    def drone(self) -> int:
        """Drone index on the truck that flew it (-1: no drone flew it, none assigned)."""

    @property
    def success(self) -> bool:
        """The policy's own verdict: delivered, back at the truck, within endurance."""

    @property
    def path(self) -> Sequence[Point] | None:
        """The flown polyline out and back (empty or None when nothing was flown)."""

    @property
    def flight_min(self) -> float | None:
        """Round-trip flight minutes (None when nothing was flown)."""

    @property
    def start_min(self) -> float:
        """Launch time after the truck parked, in minutes; NaN when it never launched.

        Orders a stop's sorties when the policy chose the drones itself.
        """


@runtime_checkable
class StopFlyer(Protocol):
    """Flies the sorties of one truck stop with a trained policy.

    Runtime-checkable, so that ``params['policy']`` may be a ready flyer (an object with
    these two methods) as well as a path or a policy for :mod:`rl.bridge` to wrap.
    """

    def warm_up(self) -> None:
        """Do the one-off costs (compiling the simulator's kernels) now.

        The hybrid calls it while loading, so that the time counts as loading and not as
        the first stop's flight, before it sizes the OR stage's budget.
        """

    def fly_stop(
        self,
        instance: Instance,
        parking_point_id: str,
        drones: int,
        customer_ids: Sequence[str],
        *,
        assignment: Mapping[str, int] | None,
        seed: int,
        retries: int,
    ) -> Sequence[FlownSortie]:
        """Fly every customer of one stop; one :class:`FlownSortie` per customer.

        Parameters
        ----------
        instance
            The planner instance (obstacles, drone spec, positions).
        parking_point_id
            Where the truck parks.
        drones
            How many drones the truck launches.
        customer_ids
            The customers served from this stop, in the OR schedule's order.
        assignment
            ``customer -> drone index`` from the OR schedule, or None to let the policy
            choose the drones.
        seed
            Seeds the sampled re-flights.
        retries
            Sampled re-flights tried when the first flight leaves customers unserved (the
            hybrid passes 0 once its time limit has passed).
        """
