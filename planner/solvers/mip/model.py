"""The CP-SAT model behind :mod:`planner.solvers.mip.solver`: candidates, variables, error bound.

Times are integer ticks (``scale`` ticks per minute) and the objective is scaled by an
integer ``k`` so that every coefficient is an integer: ``score ~= J / (k * scale)``.
``eps`` bounds ``|J / (k * scale) - score|`` over all plans (``docs/mip.md``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction

import numpy as np
from ortools.sat.python import cp_model

from planner.planning.plan_data import PlanData
from planner.solvers.mip.candidates import Candidates, Plan

#: Largest objective magnitude aimed for (well inside doubles' exact integers).
OBJECTIVE_LIMIT = 2.0**52
#: Finest time scale used: ticks per minute.
MAX_SCALE = 1e6


def _rational_scale(values: list[float], max_den: int = 10**7) -> int | None:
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


class MipModel:
    """The CP-SAT model of one instance; see the module docstring for the scaling."""

    def __init__(
        self,
        data: PlanData,
        cands: Candidates,
        *,
        scale: float | None = None,
        padding: bool = False,
    ) -> None:
        self.data, self.cands = data, cands
        inst = data.instance
        w = inst.objective
        horizon = inst.reward_decay_horizon_min
        n_v, n_p = data.n_trucks, data.n_parking
        rew = [w.reward * float(r) / horizon for s in data.stops for r in s.reward]
        n_jobs = len(rew)
        mag = sum(rew) * horizon + (n_jobs * w.delivery_time + w.makespan) * cands.route_hi
        mag = max(mag, 1e-9)
        k = _rational_scale([*rew, w.delivery_time, w.makespan])
        s = scale if scale is not None else MAX_SCALE
        if k is not None and scale is None:
            s = min(MAX_SCALE, 10 ** math.floor(math.log10(OBJECTIVE_LIMIT / (k * mag))))
        if k is None or s < 1e3:
            s = min(s, 1e5) if scale is None else s
            k = max(1, math.floor(OBJECTIVE_LIMIT / (s * mag)))
        self.scale, self.k = float(s), int(k)

        def ticks(x: float) -> int:
            return round(x * self.scale)

        def err(xs: list[float]) -> float:
            return max((abs(ticks(x) / self.scale - x) for x in xs), default=0.0)

        m = self.model = cp_model.CpModel()
        hi = ticks(cands.route_hi) + 1
        self.x = [[m.new_bool_var(f"x{v}_{p}") for p in range(n_p)] for v in range(n_v)]
        for p in range(n_p):
            m.add_exactly_one(self.x[v][p] for v in range(n_v))
        self.z: dict[tuple[int, int], list[cp_model.IntVar]] = {}
        dur: list[cp_model.LinearExpr] = []
        off: list[list[cp_model.LinearExpr]] = []
        for p in range(n_p):
            terms_d = []
            terms_o: list[list[tuple[cp_model.IntVar, int]]] = [[] for _ in data.stops[p].customers]
            for v in range(n_v):
                zs = [m.new_bool_var(f"z{v}_{p}_{i}") for i in range(len(cands.of(v, p)))]
                m.add(sum(zs) == self.x[v][p])
                self.z[(v, p)] = zs
                for zi, c in zip(zs, cands.of(v, p), strict=True):
                    terms_d.append((zi, ticks(c.duration)))
                    for j, o in enumerate(c.offsets):
                        terms_o[j].append((zi, ticks(float(o))))
            dur.append(
                cp_model.LinearExpr.weighted_sum([a for a, _ in terms_d], [b for _, b in terms_d])
            )
            off.append(
                [
                    cp_model.LinearExpr.weighted_sum([a for a, _ in t], [b for _, b in t])
                    for t in terms_o
                ]
            )
        self.a = [m.new_int_var(0, hi, f"a{p}") for p in range(n_p)]
        self.t = [m.new_int_var(0, hi, f"T{v}") for v in range(n_v)]
        self.arcs: list[dict[tuple[int, int], cp_model.IntVar]] = []
        self.route_rows: list[list[tuple[cp_model.IntVar, int]]] = []
        self.costs: list[dict[tuple[int, int], int]] = []
        for v in range(n_v):
            arcs: dict[tuple[int, int], cp_model.IntVar] = {}
            if n_p == 0:
                m.add(self.t[v] == ticks(float(data.start_end[v])))
                self.arcs.append(arcs)
                continue
            arcs[(0, 0)] = empty = m.new_bool_var(f"empty{v}")
            m.add(self.t[v] == ticks(float(data.start_end[v]))).only_enforce_if(empty)
            for p in range(n_p):
                dep = self.a[p] + dur[p]
                s_arc = arcs[(0, p + 1)] = m.new_bool_var(f"s{v}_{p}")
                m.add(self.a[p] == ticks(float(data.from_start[v, p]))).only_enforce_if(s_arc)
                e_arc = arcs[(p + 1, 0)] = m.new_bool_var(f"e{v}_{p}")
                m.add(self.t[v] == dep + ticks(float(data.to_end[v, p]))).only_enforce_if(e_arc)
                for q in range(n_p):
                    if q != p:
                        arc = arcs[(p + 1, q + 1)] = m.new_bool_var(f"y{v}_{p}_{q}")
                        m.add(self.a[q] == dep + ticks(float(data.travel[p, q]))).only_enforce_if(
                            arc
                        )
            lits: list[tuple[int, int, cp_model.LiteralT]] = [
                (i, j, lit) for (i, j), lit in arcs.items()
            ]
            lits += [(p + 1, p + 1, ~self.x[v][p]) for p in range(n_p)]
            m.add_circuit(lits)
            # Redundant, but LP-strong: the route time as a sum over arcs and stops.
            costs = {(0, 0): float(data.start_end[v])}
            for p in range(n_p):
                costs[(0, p + 1)] = float(data.from_start[v, p])
                costs[(p + 1, 0)] = float(data.to_end[v, p])
                for q in range(n_p):
                    costs[(p + 1, q + 1)] = float(data.travel[p, q])
            self.costs.append({key: ticks(c) for key, c in costs.items()})
            route = [(lit, ticks(costs[key])) for key, lit in arcs.items()]
            for p in range(n_p):
                route += [
                    (zi, ticks(c.duration))
                    for zi, c in zip(self.z[(v, p)], cands.of(v, p), strict=True)
                ]
            self.route_rows.append(route)
            self.arcs.append(arcs)
        for v, row in enumerate(self.route_rows):
            lits_r, coefs_r = [lit for lit, _ in row], [c for _, c in row]
            m.add(self.t[v] == cp_model.LinearExpr.weighted_sum(lits_r, coefs_r))
        self._break_symmetry()

        # objective pieces
        h_t = ticks(horizon)
        cr = [round(r * k) for r in rew]
        cd, cm = round(w.delivery_time * k), round(w.makespan * k)
        obj: list[cp_model.LinearExpr] = []
        i = 0
        self.delivery: list[cp_model.LinearExpr] = []
        for p, stop in enumerate(data.stops):
            for j in range(len(stop.customers)):
                c_k = self.a[p] + off[p][j]
                self.delivery.append(c_k)
                if cr[i]:
                    max_off = max(float(c.offsets[j]) for v in range(n_v) for c in cands.of(v, p))
                    if cands.arrive_hi + max_off > horizon:
                        y = m.new_int_var(0, h_t, f"y{i}")
                        b = m.new_bool_var(f"early{i}")  # delivered before the horizon
                        m.add(y == h_t - c_k).only_enforce_if(b)
                        m.add(c_k <= h_t).only_enforce_if(b)
                        m.add(y == 0).only_enforce_if(~b)
                        m.add(c_k >= h_t + 1).only_enforce_if(~b)
                        obj.append(cr[i] * y)
                    else:
                        obj.append(cr[i] * (h_t - c_k))
                if cd:
                    obj.append(-cd * c_k)
                i += 1
        if cm:
            t_max = m.new_int_var(0, hi, "Tmax")
            m.add_max_equality(t_max, self.t)
            obj.append(-cm * t_max)
        self.objective = sum(obj) if obj else cp_model.LinearExpr.constant(0)
        m.maximize(self.objective)
        if n_p and n_jobs:
            self._latency_flow([c + cd for c in cr] if any(cr) or cd else [1] * n_jobs, ticks)

        # error bound and balance
        e_tr = err(data.travel.ravel().tolist())
        e_fs, e_te = err(data.from_start.ravel().tolist()), err(data.to_end.ravel().tolist())
        e_se = err(data.start_end.tolist())
        allc = [c for cs in cands.by_stop.values() for c in cs]
        e_dur = err([c.duration for c in allc])
        e_off = err([float(o) for c in allc for o in c.offsets])
        e_c = e_fs + max(n_p - 1, 0) * (e_dur + e_tr) + e_off
        e_t = max(e_se, e_fs + n_p * e_dur + max(n_p - 1, 0) * e_tr + e_te)
        e_h = abs(h_t / self.scale - horizon)
        eps = sum(
            abs(c / k - r) * horizon + c / k * (e_c + e_h) for c, r in zip(cr, rew, strict=True)
        )
        eps += n_jobs * (abs(cd / k - w.delivery_time) * cands.route_hi + cd / k * e_c)
        eps += abs(cm / k - w.makespan) * cands.route_hi + cm / k * e_t
        self.eps = float(eps) * (1 + 1e-9) + 1e-12
        self.flight_const = w.flight_time * sum(float(np.sum(s.flight_min)) for s in data.stops)
        tol = inst.balance_tolerance
        self.padding: list[cp_model.IntVar] = []
        if tol is not None and n_v >= 2:
            den = 10**6
            num = math.ceil((1.0 + tol) * den)
            slack = math.ceil(den * ((2.0 + tol) * e_t + 1e-6) * self.scale) + den
            t_bal: list[cp_model.LinearExprT] = list(self.t)
            if padding:
                t_bal = [self.t[v] + self._pad(v, ticks) for v in range(n_v)]
            for u in range(n_v):
                for v in range(n_v):
                    if u != v:
                        m.add(den * self.t[u] <= num * t_bal[v] + slack)
        self.window_capped = False

    def _pad(self, v: int, ticks: Callable[[float], int]) -> cp_model.IntVar:
        """Relaxation: idle time a longer (non-Pareto) schedule could add to route ``v``.

        Any schedule lasts at most the stop's total busy time (one drone does all), so a
        plan with longer stops maps to a Pareto plan plus this much padding, counted in
        the balance only (its makespan and deliveries are no worse).
        """
        h = self.data.instance.drone.handling_min
        terms = []
        for p, stop in enumerate(self.data.stops):
            longest = ticks(float(np.sum(stop.flight_min + h)))
            for zi, c in zip(self.z[(v, p)], self.cands.of(v, p), strict=True):
                terms.append((zi, max(0, longest - ticks(c.duration))))
        hi = sum(b for _, b in terms)
        u = self.model.new_int_var(0, hi, f"pad{v}")
        self.model.add(
            u <= cp_model.LinearExpr.weighted_sum([a for a, _ in terms], [b for _, b in terms])
        )
        self.padding.append(u)
        return u

    def _latency_flow(self, wt: list[int], ticks: Callable[[float], int]) -> None:
        """Redundant, LP-strong identity for ``sum_k wt_k a_k`` (a single-commodity flow).

        ``g[v, i, j]`` is the weight of the customers served at ``j`` and after on truck
        ``v``'s route; then the weighted sum of the customers' stop arrival times is
        ``sum_arcs cost g + sum_stops dur * (weight after)``, with the weight after a
        stop split by its chosen schedule so that the product stays linear.
        """
        m, data, cands = self.model, self.data, self.cands
        n_p = data.n_parking
        first = np.cumsum([0] + [len(s.customers) for s in data.stops])
        w_p = [sum(wt[first[p] : first[p + 1]]) for p in range(n_p)]
        total = sum(w_p)
        if total <= 0:
            return
        rhs: list[cp_model.LinearExprT] = []
        for v, arcs in enumerate(self.arcs):
            g = {}
            mine = sum(w_p[p] * self.x[v][p] for p in range(n_p))  # this truck's weight
            for (i, j), lit in arcs.items():
                if j == 0:
                    continue
                g[(i, j)] = m.new_int_var(0, total, f"g{v}_{i}_{j}")
                m.add(g[(i, j)] <= (total - (w_p[i - 1] if i else 0)) * lit)
                m.add(g[(i, j)] >= w_p[j - 1] * lit)
                m.add(g[(i, j)] <= mine - (w_p[i - 1] * self.x[v][i - 1] if i else 0))
                rhs.append(self.costs[v][(i, j)] * g[(i, j)])
            for p in range(n_p):
                inflow = sum(g[(i, j)] for (i, j) in g if j == p + 1)
                outflow = sum(g[(i, j)] for (i, j) in g if i == p + 1)
                m.add(inflow - outflow == w_p[p] * self.x[v][p])
                hs: list[cp_model.IntVar] = []
                for zi, c in zip(self.z[(v, p)], cands.of(v, p), strict=True):
                    h = m.new_int_var(0, total, f"h{v}_{p}_{len(hs)}")
                    m.add(h <= total * zi)
                    hs.append(h)
                    rhs.append(ticks(c.duration) * h)
                m.add(outflow == sum(hs))
        m.add(sum(w_p[p] * self.a[p] for p in range(n_p)) == sum(rhs))

    def _break_symmetry(self) -> None:
        """Identical trucks (start, end, drones): the first one takes the lowest stop."""
        data, inst = self.data, self.data.instance
        for u in range(data.n_trucks - 1):
            a, b = inst.trucks[u], inst.trucks[u + 1]
            if (a.start, a.end, a.drones) == (b.start, b.end, b.drones):
                for p in range(data.n_parking):
                    self.model.add(sum(self.x[u][:p]) >= self.x[u + 1][p])

    def score_of(self, j: float) -> float:
        """Score of integer objective ``j`` (up to ``eps``)."""
        return j / (self.k * self.scale) - self.flight_const

    def hint(self, plan: Plan) -> None:
        for lit, val in self._assignment(plan):
            self.model.add_hint(lit, val)

    def _assignment(self, plan: Plan) -> list[tuple[cp_model.IntVar, bool]]:
        out = []
        for v, route in enumerate(plan.routes):
            on = set(route)
            out += [(self.x[v][p], p in on) for p in range(self.data.n_parking)]
            used = set(zip((0, *(p + 1 for p in route)), (*(p + 1 for p in route), 0), strict=True))
            if not route:
                used = {(0, 0)}
            out += [(lit, key in used) for key, lit in self.arcs[v].items()]
            for p in range(self.data.n_parking):
                pick = plan.choice.get((v, p), -1)
                out += [(z, i == pick) for i, z in enumerate(self.z[(v, p)])]
        return out

    def extract(self, solver: cp_model.CpSolver | cp_model.CpSolverSolutionCallback) -> Plan:
        value: Callable[[cp_model.IntVar], int] = solver.value  # type: ignore[assignment]
        routes = []
        choice = {}
        for v, arcs in enumerate(self.arcs):
            succ = {i: j for (i, j), lit in arcs.items() if value(lit)}
            route: list[int] = []
            node = succ.get(0, 0)
            while node != 0:
                route.append(node - 1)
                node = succ[node]
            routes.append(tuple(route))
            for p in route:
                choice[(v, p)] = next(i for i, z in enumerate(self.z[(v, p)]) if value(z))
        return Plan(tuple(routes), choice)

    def forbid(self, plans: list[Plan]) -> None:
        """Exclude plans (nogoods on their true literals)."""
        for plan in plans:
            lits = [lit for lit, val in self._assignment(plan) if val]
            self.model.add_bool_or([~lit for lit in lits])

    def enumerate_window(self, j_star: int, time_limit: float, cap: int) -> list[Plan]:
        """Every plan whose integer objective is within ``2 eps`` of ``j_star`` (up to cap)."""
        width = math.ceil(2 * self.eps * self.k * self.scale) + 1
        m2 = self.model.clone()
        m2.clear_objective()
        m2.clear_hints()
        m2.add(self.objective >= j_star - width)
        for u in self.padding:  # only plans that meet the balance as they are
            m2.add(u == 0)
        found: list[Plan] = []
        outer = self

        class Collect(cp_model.CpSolverSolutionCallback):
            def on_solution_callback(self) -> None:
                found.append(outer.extract(self))
                if len(found) >= cap:
                    outer.window_capped = True
                    self.stop_search()

        solver = cp_model.CpSolver()
        solver.parameters.enumerate_all_solutions = True
        solver.parameters.num_workers = 1
        solver.parameters.max_time_in_seconds = max(0.01, time_limit)
        status = solver.solve(m2, Collect())
        if status not in (cp_model.OPTIMAL, cp_model.INFEASIBLE):
            self.window_capped = True
        return found
