"""The subset DP's cut for the CP-SAT model (:mod:`planner.solvers.mip.subsets`).

When neither the DP nor the split search proved the optimum, CP-SAT works on, and the
DP's bound caps its objective: in the model's integers, widened by the model's rounding
error ``eps`` and the DP's slack, so that no plan is cut (every plan scores at most the
bound). The cap is CP-SAT's bound from the start.

Split no-goods (forbid every split whose bound is at most the incumbent) were tried as
well and dropped: on a 3-point instance with a clipped reward and a binding balance they
left CP-SAT at UNKNOWN after 20 s, where it proves the optimum in 0.2 s without them
(``docs/mip.md``).
"""

from __future__ import annotations

import math

from planner.solvers.mip.model import MipModel
from planner.solvers.mip.subsets import SubsetBound, slack


def add_cap(model: MipModel, sub: SubsetBound) -> None:
    """``objective <= the DP's bound`` in ``model``'s integers (a valid cut)."""
    scale = model.k * model.scale
    cap = (sub.bound + slack(sub.bound) + model.eps + model.flight_const) * scale
    model.model.add(model.objective <= math.ceil(cap) + 1)
