"""Routes with prefix data, and O(pieces) pricing of any route change.

Every route move (relocate, swap, 2-opt, Or-opt, exchanges between trucks) turns each
changed route into a concatenation of *pieces* of the current routes: ``(r, i, j, rev)``
is stops ``i .. j-1`` of truck ``r``'s current route, reversed when ``rev``. A piece
that keeps its direction and its stop table (same drone count) is the old segment
shifted in time by one ``delta``: its value is ``sum f_p(a_p + delta)``, which equals
``old + delta * slope_sum`` while ``delta`` stays inside every stop's current linear
piece. :class:`RouteCache` keeps prefix sums of values and slopes and sparse tables of
each stop's linear range, so that check and value are O(1); only reversed pieces,
pieces that change drone count and the rare shifts across a breakpoint cost O(length).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from planner.planning.plan_data import PlanData
from planner.routing.stops import StopTable, stop_tables

#: ``(truck, i, j, reversed)``: stops ``i .. j-1`` of that truck's current route.
Piece = tuple[int, int, int, bool]
#: New piece lists of the trucks a move changes.
Changes = Sequence[tuple[int, Sequence[Piece]]]


def _sparse(values: list[float], op: Callable[[float, float], float]) -> list[list[float]]:
    levels = [values]
    k = 1
    n = len(values)
    while (1 << k) <= n:
        prev = levels[-1]
        half = 1 << (k - 1)
        levels.append([op(prev[i], prev[i + half]) for i in range(n - (1 << k) + 1)])
        k += 1
    return levels


class RouteCache:
    """One truck's route with arrivals, departures and prefix data."""

    __slots__ = ("arr", "dep", "hi", "lo", "ps", "pv", "stops", "time", "value")

    def __init__(self, state: RouteState, truck: int, stops: list[int]) -> None:
        table = state.tables[truck]
        self.stops = stops
        arr: list[float] = []
        dep: list[float] = []
        pv = [0.0]
        ps = [0.0]
        lo: list[float] = []
        hi: list[float] = []
        t = 0.0
        prev = -1
        for p in stops:
            a = state.from_start[truck][p] if prev < 0 else t + state.travel[prev][p]
            value, slope, low, high = table.piece(p, a)
            t = a + table.duration[p]
            arr.append(a)
            dep.append(t)
            pv.append(pv[-1] + value)
            ps.append(ps[-1] + slope)
            lo.append(low)
            hi.append(high)
            prev = p
        self.arr, self.dep, self.pv, self.ps = arr, dep, pv, ps
        self.lo = _sparse(lo, max)
        self.hi = _sparse(hi, min)
        self.value = pv[-1]
        self.time = state.start_end[truck] if prev < 0 else t + state.to_end[truck][prev]


class RouteState:
    """A plan under search: routes of every truck, their values and times.

    ``score`` is the spec's score with default stop schedules (equal to
    :func:`~planner.planning.plan_data.plan_objective`); ``violation`` is how far the longest
    route is
    above ``(1 + tol)`` times the shortest (0 when balanced or without the constraint).
    """

    def __init__(self, data: PlanData, routes: Sequence[Sequence[int]]) -> None:
        inst = data.instance
        self.data = data
        self.tables: list[StopTable] = stop_tables(data)
        self.travel: list[list[float]] = data.travel.tolist()
        self.from_start: list[list[float]] = data.from_start.tolist()
        self.to_end: list[list[float]] = data.to_end.tolist()
        self.start_end: list[float] = data.start_end.tolist()
        self.w_makespan = float(inst.objective.makespan)
        self.tol = inst.balance_tolerance
        flight = sum(float(s.flight_min.sum()) for s in data.stops)
        self.constant = -float(inst.objective.flight_time) * flight
        self.routes = [RouteCache(self, v, list(r)) for v, r in enumerate(routes)]

    # -- the plan --------------------------------------------------------------------------
    @property
    def n_trucks(self) -> int:
        return len(self.routes)

    def stops(self) -> list[list[int]]:
        """Copies of the current routes."""
        return [list(c.stops) for c in self.routes]

    def times(self) -> list[float]:
        return [c.time for c in self.routes]

    def score(self) -> float:
        return self._score(sum(c.value for c in self.routes), self.times())

    def violation(self) -> float:
        return self.violation_of(self.times())

    def _score(self, value: float, times: Sequence[float]) -> float:
        return value - self.w_makespan * max(times) + self.constant

    def violation_of(self, times: Sequence[float]) -> float:
        """Balance excess ``max T - (1 + tol) min T`` (0 when balanced)."""
        if self.tol is None or len(times) < 2:
            return 0.0
        return max(0.0, max(times) - (1.0 + self.tol) * min(times))

    # -- pricing ---------------------------------------------------------------------------
    def segment_value(self, r: int, i: int, j: int, delta: float) -> float:
        """``sum f_p(a_p + delta)`` over stops ``i .. j-1`` of route ``r`` (its own table)."""
        c = self.routes[r]
        base = c.pv[j] - c.pv[i]
        if delta == 0.0:
            return base
        k = (j - i).bit_length() - 1
        far = j - (1 << k)
        lo = c.lo[k]
        hi = c.hi[k]
        if max(lo[i], lo[far]) <= delta <= min(hi[i], hi[far]):
            return base + delta * (c.ps[j] - c.ps[i])
        # Some stop crosses a breakpoint: split in halves, price linear halves in O(1).
        table = self.tables[r]
        total = 0.0
        todo = [(i, j)]
        while todo:
            a, b = todo.pop()
            if b - a <= 2:
                total += sum(table.value(c.stops[x], c.arr[x] + delta) for x in range(a, b))
                continue
            k = (b - a).bit_length() - 1
            far = b - (1 << k)
            if max(c.lo[k][a], c.lo[k][far]) <= delta <= min(c.hi[k][a], c.hi[k][far]):
                total += c.pv[b] - c.pv[a] + delta * (c.ps[b] - c.ps[a])
                continue
            mid = (a + b) // 2
            todo.append((a, mid))
            todo.append((mid, b))
        return total

    def route_value(self, v: int, pieces: Sequence[Piece]) -> tuple[float, float]:
        """Value and route time of truck ``v`` driving the concatenation of ``pieces``."""
        table = self.tables[v]
        travel = self.travel
        t = 0.0
        prev = -1
        value = 0.0
        for r, i, j, rev in pieces:
            if i >= j:
                continue
            c = self.routes[r]
            if not rev and self.tables[r] is table:
                first = c.stops[i]
                a = self.from_start[v][first] if prev < 0 else t + travel[prev][first]
                delta = a - c.arr[i]
                value += self.segment_value(r, i, j, delta)
                t = c.dep[j - 1] + delta
                prev = c.stops[j - 1]
                continue
            seq = c.stops[i:j]
            for p in reversed(seq) if rev else seq:
                a = self.from_start[v][p] if prev < 0 else t + travel[prev][p]
                value += table.value(p, a)
                t = a + table.duration[p]
                prev = p
        time = self.start_end[v] if prev < 0 else t + self.to_end[v][prev]
        return value, time

    def price(self, changes: Changes) -> tuple[float, float]:
        """Score and balance violation of the plan after ``changes``."""
        times = [c.time for c in self.routes]
        value = sum(c.value for c in self.routes)
        for v, pieces in changes:
            val, time = self.route_value(v, pieces)
            value += val - self.routes[v].value
            times[v] = time
        return self._score(value, times), self.violation_of(times)

    # -- applying --------------------------------------------------------------------------
    def materialise(self, pieces: Sequence[Piece]) -> list[int]:
        """The stop list that ``pieces`` describe."""
        out: list[int] = []
        for r, i, j, rev in pieces:
            seg = self.routes[r].stops[i:j]
            out.extend(reversed(seg) if rev else seg)
        return out

    def apply(self, changes: Changes) -> None:
        """Make ``changes`` the current plan."""
        new = [(v, self.materialise(pieces)) for v, pieces in changes]
        for v, stops in new:
            self.routes[v] = RouteCache(self, v, stops)

    def set_routes(self, routes: Sequence[Sequence[int]]) -> None:
        """Replace the whole plan (routes equal to the current ones are kept)."""
        for v, r in enumerate(routes):
            if self.routes[v].stops != list(r):
                self.routes[v] = RouteCache(self, v, list(r))
