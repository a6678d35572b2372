"""A stop's score as a function of the truck's arrival time, piecewise linear.

With the default schedule of stop ``p`` on a truck with ``m`` drones (offsets ``o_k`` of
its deliveries from the truck's arrival ``a``), the stop contributes

``f_p(a) = sum_k w_r r_k max(0, 1 - (a + o_k) / H) - w_d (n_p a + sum_k o_k)``

to the score (spec section 5). With breakpoints ``t_k = H - o_k`` sorted ascending, the
jobs still earning reward at ``a`` are those with ``t_k > a``, and

``f_p(a) = (w_r / H) (sum_alive r_k t_k - a sum_alive r_k) - w_d (n_p a + sum_k o_k)``.

So ``f_p`` is linear between consecutive breakpoints; :class:`StopTable` stores the
sorted breakpoints and suffix sums of each stop for one drone count, so a value costs a
bisection and the linear piece around an arrival is known (see
:mod:`planner.routing.state`, which uses it to price whole segments in O(1)).
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass

import numpy as np

from planner.planning.plan_data import PlanData

INF = float("inf")


@dataclass(frozen=True)
class StopTable:
    """Durations and value functions of every stop for trucks with one drone count.

    Attributes
    ----------
    duration
        ``duration[p]``: minutes the truck stays at ``p`` (default schedule).
    breaks
        ``breaks[p]``: sorted breakpoints ``H - o_k``.
    suffix_r, suffix_rt
        ``suffix_r[p][j] = sum_{i >= j} r_i`` and ``sum r_i t_i`` over sorted jobs.
    count, offset_sum
        ``n_p`` and ``sum_k o_k``.
    c_reward, w_delivery
        ``w_r / H`` and ``w_d``.
    """

    duration: list[float]
    breaks: list[list[float]]
    suffix_r: list[list[float]]
    suffix_rt: list[list[float]]
    count: list[int]
    offset_sum: list[float]
    c_reward: float
    w_delivery: float

    @staticmethod
    def build(data: PlanData, truck: int) -> StopTable:
        """The table of ``truck``'s drone count (default schedules of :class:`PlanData`)."""
        inst = data.instance
        horizon = inst.reward_decay_horizon_min
        c_reward = inst.objective.reward / horizon
        duration, breaks, suffix_r, suffix_rt, count, offset_sum = [], [], [], [], [], []
        for p in range(data.n_parking):
            _, dur, offsets = data.default_schedule(truck, p)
            rewards = np.asarray(data.stops[p].reward, dtype=float)
            t = horizon - np.asarray(offsets, dtype=float)
            order = np.argsort(t, kind="stable")
            ts, rs = t[order], rewards[order]
            sr = np.concatenate([np.cumsum(rs[::-1])[::-1], [0.0]])
            srt = np.concatenate([np.cumsum((rs * ts)[::-1])[::-1], [0.0]])
            duration.append(float(dur))
            breaks.append([float(x) for x in ts])
            suffix_r.append([float(x) for x in sr])
            suffix_rt.append([float(x) for x in srt])
            count.append(len(ts))
            offset_sum.append(float(np.sum(offsets)))
        return StopTable(
            duration,
            breaks,
            suffix_r,
            suffix_rt,
            count,
            offset_sum,
            c_reward,
            float(inst.objective.delivery_time),
        )

    def value(self, p: int, a: float) -> float:
        """``f_p(a)``: the score of stop ``p`` when the truck arrives at ``a``."""
        j = bisect_right(self.breaks[p], a)
        return self.c_reward * (
            self.suffix_rt[p][j] - a * self.suffix_r[p][j]
        ) - self.w_delivery * (self.count[p] * a + self.offset_sum[p])

    def piece(self, p: int, a: float) -> tuple[float, float, float, float]:
        """Value, slope and the linear range ``[lo, hi]`` (as shifts of ``a``) at ``a``."""
        br = self.breaks[p]
        j = bisect_right(br, a)
        sr = self.suffix_r[p][j]
        value = self.c_reward * (self.suffix_rt[p][j] - a * sr) - self.w_delivery * (
            self.count[p] * a + self.offset_sum[p]
        )
        slope = -self.c_reward * sr - self.w_delivery * self.count[p]
        lo = br[j - 1] - a if j > 0 else -INF
        hi = br[j] - a if j < len(br) else INF
        return value, slope, lo, hi


def stop_tables(data: PlanData) -> list[StopTable]:
    """One table per truck (trucks with the same drone count share one)."""
    cache: dict[int, StopTable] = {}
    out = []
    for v in range(data.n_trucks):
        m = int(data.drones[v])
        if m not in cache:
            cache[m] = StopTable.build(data, v)
        out.append(cache[m])
    return out
