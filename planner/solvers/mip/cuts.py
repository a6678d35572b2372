"""Cuts from the subset DP (:mod:`planner.solvers.mip.subsets`) for the CP-SAT model.

When the DP's best plan misses the time balance, CP-SAT still has to prove the optimum,
but it need not search where the DP already knows the answer:

- a **cap**: the objective is at most the DP's bound (the optimum without balance), in the
  model's integers, widened by the model's rounding error ``eps`` and the DP's slack;
- **split no-goods** (two trucks): every split ``S`` of the parking points between the
  trucks whose partition bound is at most the incumbent's score (plus the slack) holds
  no better plan, so its assignment ``x`` is forbidden (one clause of ``P`` literals).

Both only remove plans that score no more than the bound or the incumbent, so an
INFEASIBLE or OPTIMAL answer of the cut model still proves the incumbent (or the
model's optimum) optimal within the slack.
"""

from __future__ import annotations

import math

from planner.solvers.mip.model import MipModel
from planner.solvers.mip.subsets import SubsetBound, slack


class SubsetCuts:
    """The DP's cuts on one model: the cap at once, the no-goods as the incumbent grows."""

    def __init__(self, model: MipModel, sub: SubsetBound) -> None:
        self.model, self.sub = model, sub
        scale = model.k * model.scale
        cap = (sub.bound + slack(sub.bound) + model.eps + model.flight_const) * scale
        model.model.add(model.objective <= math.ceil(cap) + 1)
        self.forbidden: set[int] = set()

    def forbid_below(self, incumbent: float | None) -> int:
        """Forbid every split not yet forbidden whose bound is at most ``incumbent``.

        Returns how many splits the model forbids in all.
        """
        if incumbent is None:
            return len(self.forbidden)
        x0 = self.model.x[0]
        for mask, bound in self.sub.partition_bounds.items():
            if mask not in self.forbidden and bound <= incumbent + slack(incumbent):
                self.model.model.add_bool_or(
                    [~x0[p] if mask >> p & 1 else x0[p] for p in range(len(x0))]
                )
                self.forbidden.add(mask)
        return len(self.forbidden)
