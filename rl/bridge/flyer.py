"""The RL stage as the hybrid planner sees it: a loaded policy that flies whole stops.

:class:`PolicyFlyer` implements :class:`planner.solvers.hybrid.protocol.StopFlyer`
structurally (nothing here imports :mod:`planner.solvers` at run time); the hybrid gets
one from :func:`load_flyer`. Keeping the policy inside the flyer means the hybrid never
handles rl's policy type, only the two methods of the protocol.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from planner.model.errors import InputError
from planner.model.instance import Instance
from rl import warm_up as _warm_up
from rl.agents.files import policy_path
from rl.agents.numpy_actor import load_actor
from rl.bridge.fly_stop import ActingPolicy, FlownSortie, fly_stop

if TYPE_CHECKING:
    from planner.solvers.hybrid.protocol import StopFlyer


@dataclass(frozen=True)
class PolicyFlyer:
    """A trained policy that flies the stops of planner instances.

    Attributes
    ----------
    policy
        The policy (:func:`rl.load_policy`, or any object with ``options`` and ``act``).
    """

    policy: ActingPolicy

    def warm_up(self) -> None:
        """Compile the simulator's kernels for this policy's options now (:func:`rl.warm_up`)."""
        _warm_up(self.policy.options)

    def fly_stop(
        self,
        instance: Instance,
        parking_point_id: str,
        drones: int,
        customer_ids: Sequence[str],
        *,
        assignment: Mapping[str, int] | None = None,
        seed: int = 0,
        retries: int = 3,
    ) -> list[FlownSortie]:
        """Fly one stop; see :func:`rl.bridge.fly_stop.fly_stop`."""
        return fly_stop(
            self.policy,
            instance,
            parking_point_id,
            drones,
            customer_ids,
            assignment=assignment,
            seed=seed,
            retries=retries,
        )


def load_flyer(policy: object = None) -> PolicyFlyer:
    """A flyer for ``policy``: None for the shipped policy, a path, or a policy object.

    ``policy`` is typed ``object`` because it comes from the planner's untyped
    ``params['policy']``; this is where it is checked.

    Raises
    ------
    InputError
        For anything else (``field`` is ``policy``), or a path that holds no policy.
    """
    if isinstance(policy, ActingPolicy):
        return PolicyFlyer(policy)
    if policy is None or isinstance(policy, str | os.PathLike):
        path = policy_path(None if policy is None else str(policy))
        # The exported numpy actor flies the same actions (tested) without the two
        # seconds that importing torch and stable-baselines3 takes.
        actor = load_actor(path)
        if actor is not None:
            return PolicyFlyer(actor)
        from rl.agents.policy import load_policy

        return PolicyFlyer(load_policy(path))
    raise InputError(
        f"expected a policy path or a policy object, got {type(policy).__name__}", field="policy"
    )


if TYPE_CHECKING:

    def _is_a_stop_flyer(flyer: PolicyFlyer) -> StopFlyer:
        """mypy checks here that :class:`PolicyFlyer` satisfies the hybrid's protocol."""
        return flyer
