"""Integer scaling of the MIP (:mod:`planner.solvers.mip.model`) and its error bound.

Times become integer ticks (``scale`` ticks per minute) and the objective is multiplied by
an integer ``k`` so that every coefficient is an integer: ``score ~= J / (k * scale)``.
:func:`error_bound` bounds ``|J / (k * scale) - score|`` over all plans (``docs/mip.md``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

from planner.planning.plan_data import PlanData
from planner.solvers.mip.candidates import Candidates

#: Largest objective magnitude aimed for (well inside doubles' exact integers).
OBJECTIVE_LIMIT = 2.0**52
#: Finest time scale used: ticks per minute.
MAX_SCALE = 1e6


@dataclass(frozen=True)
class Scaling:
    """Ticks per minute and the objective's integer multiplier."""

    scale: float
    k: int

    def ticks(self, minutes: float) -> int:
        return round(minutes * self.scale)

    def rounding_error(self, minutes: Sequence[float]) -> float:
        """The largest error of rounding ``minutes`` to ticks, in minutes."""
        return max((abs(self.ticks(x) / self.scale - x) for x in minutes), default=0.0)


@dataclass(frozen=True)
class ObjectiveWeights:
    """The objective's integer coefficients: per job reward slope, delivery, makespan."""

    reward: list[int]
    delivery: int
    makespan: int


def rational_scale(values: list[float], max_den: int = 10**7) -> int | None:
    """Least common denominator of ``values`` when all are (nearly exactly) rational."""
    k = 1
    for x in values:
        if x == 0:
            continue
        f = Fraction(x).limit_denominator(max_den)
        if abs(float(f) - x) > 1e-14 * abs(x):
            return None
        k = math.lcm(k, f.denominator)
        if k > 10**12:
            return None
    return k


def reward_slopes(data: PlanData) -> list[float]:
    """Per job (stops in order), ``reward weight * reward / horizon``: score per minute early."""
    inst = data.instance
    horizon = inst.reward_decay_horizon_min
    return [inst.objective.reward * float(r) / horizon for s in data.stops for r in s.reward]


def choose_scaling(
    data: PlanData, cands: Candidates, rew: list[float], scale: float | None
) -> Scaling:
    """The finest time scale and multiplier that keep the objective below the limit.

    ``scale`` fixes the ticks per minute; otherwise exactly rational weights get an exact
    multiplier and the finest scale that fits, and other weights a coarser scale.
    """
    w = data.instance.objective
    horizon = data.instance.reward_decay_horizon_min
    mag = sum(rew) * horizon + (len(rew) * w.delivery_time + w.makespan) * cands.route_hi
    mag = max(mag, 1e-9)
    k = rational_scale([*rew, w.delivery_time, w.makespan])
    s = scale if scale is not None else MAX_SCALE
    if k is not None and scale is None:
        s = min(MAX_SCALE, 10 ** math.floor(math.log10(OBJECTIVE_LIMIT / (k * mag))))
    if k is None or s < 1e3:
        s = min(s, 1e5) if scale is None else s
        k = max(1, math.floor(OBJECTIVE_LIMIT / (s * mag)))
    return Scaling(float(s), int(k))


def objective_weights(data: PlanData, rew: list[float], k: int) -> ObjectiveWeights:
    w = data.instance.objective
    return ObjectiveWeights(
        [round(r * k) for r in rew], round(w.delivery_time * k), round(w.makespan * k)
    )


def error_bound(
    data: PlanData,
    cands: Candidates,
    scaling: Scaling,
    rew: list[float],
    weights: ObjectiveWeights,
) -> tuple[float, float]:
    """``eps`` (score error of any plan) and the route-time error ``e_t`` of the ticks."""
    err = scaling.rounding_error
    inst = data.instance
    w = inst.objective
    horizon = inst.reward_decay_horizon_min
    n_p = data.n_parking
    k = scaling.k
    cr, cd, cm = weights.reward, weights.delivery, weights.makespan
    e_tr = err(data.travel.ravel().tolist())
    e_fs, e_te = err(data.from_start.ravel().tolist()), err(data.to_end.ravel().tolist())
    e_se = err(data.start_end.tolist())
    allc = [c for cs in cands.by_stop.values() for c in cs]
    e_dur = err([c.duration for c in allc])
    e_off = err([float(o) for c in allc for o in c.offsets])
    e_c = e_fs + max(n_p - 1, 0) * (e_dur + e_tr) + e_off
    e_t = max(e_se, e_fs + n_p * e_dur + max(n_p - 1, 0) * e_tr + e_te)
    e_h = abs(scaling.ticks(horizon) / scaling.scale - horizon)
    eps = sum(abs(c / k - r) * horizon + c / k * (e_c + e_h) for c, r in zip(cr, rew, strict=True))
    eps += len(rew) * (abs(cd / k - w.delivery_time) * cands.route_hi + cd / k * e_c)
    eps += abs(cm / k - w.makespan) * cands.route_hi + cm / k * e_t
    return float(eps) * (1 + 1e-9) + 1e-12, e_t
