"""The CP-SAT model behind :mod:`planner.solvers.mip.solver`: candidates, variables, error bound.

Times are integer ticks and the objective is scaled to integers
(:mod:`planner.solvers.mip.scaling`): ``score ~= J / (k * scale)``, within ``eps``.
The model, built in this order: each parking point goes to one truck (``x``); each
(truck, stop) picks one candidate schedule (``z``); each truck's route is a circuit over
its stops with arrival times ``a`` and route time ``T``; the objective (decayed rewards,
delivery times, makespan) and a redundant latency flow; then the balance.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from ortools.sat.python import cp_model

from planner.planning.plan_data import PlanData
from planner.solvers.mip.candidates import Candidates, Plan
from planner.solvers.mip.flow import add_latency_flow
from planner.solvers.mip.scaling import (
    ObjectiveWeights,
    choose_scaling,
    error_bound,
    objective_weights,
    reward_slopes,
)


class HasValue(Protocol):
    """A solution's values: a solver, a solution callback or a child's
    :class:`~planner.solvers.mip.child.CpOutcome`."""

    def value(self, var: Any) -> int: ...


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
        rew = reward_slopes(data)
        scaling = choose_scaling(data, cands, rew, scale)
        self.scale, self.k = scaling.scale, scaling.k
        self.ticks = scaling.ticks
        self.model = cp_model.CpModel()
        self._hi = self.ticks(cands.route_hi) + 1
        self._add_stop_assignment()
        dur, off = self._add_schedule_choice()
        self._add_routes(dur)
        self._break_symmetry()
        weights = objective_weights(data, rew, self.k)
        self._add_objective(weights, off)
        cr, cd = weights.reward, weights.delivery
        if data.n_parking and rew:
            add_latency_flow(self, [c + cd for c in cr] if any(cr) or cd else [1] * len(rew))
        self.eps, e_t = error_bound(data, cands, scaling, rew, weights)
        w = data.instance.objective
        self.flight_const = w.flight_time * sum(float(np.sum(s.flight_min)) for s in data.stops)
        self.padding: list[cp_model.IntVar] = []
        self._add_balance(e_t, padding)
        self.window_capped = False

    # -- variables and constraints, in the order they are added ------------------------------
    def _add_stop_assignment(self) -> None:
        """``x[v][p]``: truck ``v`` visits parking point ``p``; each point has one truck."""
        m, n_v, n_p = self.model, self.data.n_trucks, self.data.n_parking
        self.x = [[m.new_bool_var(f"x{v}_{p}") for p in range(n_p)] for v in range(n_v)]
        for p in range(n_p):
            m.add_exactly_one(self.x[v][p] for v in range(n_v))

    def _add_schedule_choice(
        self,
    ) -> tuple[list[cp_model.LinearExpr], list[list[cp_model.LinearExpr]]]:
        """``z[(v, p)]``: one candidate schedule per visited stop.

        Returns each stop's duration and each job's delivery offset as linear expressions of
        the ``z`` (ticks).
        """
        m, data, cands, ticks = self.model, self.data, self.cands, self.ticks
        self.z: dict[tuple[int, int], list[cp_model.IntVar]] = {}
        dur: list[cp_model.LinearExpr] = []
        off: list[list[cp_model.LinearExpr]] = []
        for p in range(data.n_parking):
            terms_d = []
            terms_o: list[list[tuple[cp_model.IntVar, int]]] = [[] for _ in data.stops[p].customers]
            for v in range(data.n_trucks):
                zs = [m.new_bool_var(f"z{v}_{p}_{i}") for i in range(len(cands.of(v, p)))]
                m.add(sum(zs) == self.x[v][p])
                self.z[(v, p)] = zs
                for zi, c in zip(zs, cands.of(v, p), strict=True):
                    terms_d.append((zi, ticks(c.duration)))
                    for j, o in enumerate(c.offsets):
                        terms_o[j].append((zi, ticks(float(o))))
            dur.append(_weighted_sum(terms_d))
            off.append([_weighted_sum(t) for t in terms_o])
        return dur, off

    def _add_routes(self, dur: list[cp_model.LinearExpr]) -> None:
        """Arrival times ``a[p]``, route times ``T[v]``, and each truck's circuit of arcs."""
        m, data = self.model, self.data
        n_p = data.n_parking
        self.a = [m.new_int_var(0, self._hi, f"a{p}") for p in range(n_p)]
        self.t = [m.new_int_var(0, self._hi, f"T{v}") for v in range(data.n_trucks)]
        self.arcs: list[dict[tuple[int, int], cp_model.IntVar]] = []
        self.route_rows: list[list[tuple[cp_model.IntVar, int]]] = []
        self.costs: list[dict[tuple[int, int], int]] = []
        for v in range(data.n_trucks):
            if n_p == 0:
                m.add(self.t[v] == self.ticks(float(data.start_end[v])))
                self.arcs.append({})
                continue
            arcs = self._add_circuit(v, dur)
            # Redundant, but LP-strong: the route time as a sum over arcs and stops.
            costs = {key: self.ticks(c) for key, c in self._arc_minutes(v).items()}
            self.costs.append(costs)
            route = [(lit, costs[key]) for key, lit in arcs.items()]
            for p in range(n_p):
                route += [
                    (zi, self.ticks(c.duration))
                    for zi, c in zip(self.z[(v, p)], self.cands.of(v, p), strict=True)
                ]
            self.route_rows.append(route)
            self.arcs.append(arcs)
        for v, row in enumerate(self.route_rows):
            m.add(self.t[v] == _weighted_sum(row))

    def _add_circuit(
        self, v: int, dur: list[cp_model.LinearExpr]
    ) -> dict[tuple[int, int], cp_model.IntVar]:
        """Truck ``v``'s arcs (node 0 is its depot, node ``p + 1`` stop ``p``), timed."""
        m, data, ticks = self.model, self.data, self.ticks
        n_p = data.n_parking
        arcs: dict[tuple[int, int], cp_model.IntVar] = {}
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
                    m.add(self.a[q] == dep + ticks(float(data.travel[p, q]))).only_enforce_if(arc)
        lits: list[tuple[int, int, cp_model.LiteralT]] = [
            (i, j, lit) for (i, j), lit in arcs.items()
        ]
        lits += [(p + 1, p + 1, ~self.x[v][p]) for p in range(n_p)]
        m.add_circuit(lits)
        return arcs

    def _arc_minutes(self, v: int) -> dict[tuple[int, int], float]:
        """Truck minutes of every arc of truck ``v`` (the empty route included)."""
        data = self.data
        costs = {(0, 0): float(data.start_end[v])}
        for p in range(data.n_parking):
            costs[(0, p + 1)] = float(data.from_start[v, p])
            costs[(p + 1, 0)] = float(data.to_end[v, p])
            for q in range(data.n_parking):
                costs[(p + 1, q + 1)] = float(data.travel[p, q])
        return costs

    def _add_objective(
        self, weights: ObjectiveWeights, off: list[list[cp_model.LinearExpr]]
    ) -> None:
        """Maximise decayed rewards minus delivery times and makespan (integer weights).

        A job's reward is linear in its delivery time ``C`` unless ``C`` can pass the
        horizon; then ``y = max(0, horizon - C)`` takes an indicator.
        """
        m, data, cands = self.model, self.data, self.cands
        horizon = data.instance.reward_decay_horizon_min
        h_t = self.ticks(horizon)
        cr, cd, cm = weights.reward, weights.delivery, weights.makespan
        obj: list[cp_model.LinearExpr] = []
        i = 0
        self.delivery: list[cp_model.LinearExpr] = []
        for p, stop in enumerate(data.stops):
            for j in range(len(stop.customers)):
                c_k = self.a[p] + off[p][j]
                self.delivery.append(c_k)
                if cr[i]:
                    max_off = max(
                        float(c.offsets[j]) for v in range(data.n_trucks) for c in cands.of(v, p)
                    )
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
            t_max = m.new_int_var(0, self._hi, "Tmax")
            m.add_max_equality(t_max, self.t)
            obj.append(-cm * t_max)
        self.objective = sum(obj) if obj else cp_model.LinearExpr.constant(0)
        m.maximize(self.objective)

    def _add_balance(self, e_t: float, padding: bool) -> None:
        """``T[u] <= (1 + tol) T[v]`` for every pair, with slack for the ticks' rounding."""
        tol = self.data.instance.balance_tolerance
        n_v = self.data.n_trucks
        if tol is None or n_v < 2:
            return
        den = 10**6
        num = math.ceil((1.0 + tol) * den)
        slack = math.ceil(den * ((2.0 + tol) * e_t + 1e-6) * self.scale) + den
        t_bal: list[cp_model.LinearExprT] = list(self.t)
        if padding:
            t_bal = [self.t[v] + self._pad(v) for v in range(n_v)]
        for u in range(n_v):
            for v in range(n_v):
                if u != v:
                    self.model.add(den * self.t[u] <= num * t_bal[v] + slack)

    def _pad(self, v: int) -> cp_model.IntVar:
        """Relaxation: idle time a longer (non-Pareto) schedule could add to route ``v``.

        Any schedule lasts at most the stop's total busy time (one drone does all), so a
        plan with longer stops maps to a Pareto plan plus this much padding, counted in
        the balance only (its makespan and deliveries are no worse).
        """
        h, ticks = self.data.instance.drone.handling_min, self.ticks
        terms = []
        for p, stop in enumerate(self.data.stops):
            longest = ticks(float(np.sum(stop.flight_min + h)))
            for zi, c in zip(self.z[(v, p)], self.cands.of(v, p), strict=True):
                terms.append((zi, max(0, longest - ticks(c.duration))))
        hi = sum(b for _, b in terms)
        u = self.model.new_int_var(0, hi, f"pad{v}")
        self.model.add(u <= _weighted_sum(terms))
        self.padding.append(u)
        return u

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

    def extract(self, solver: HasValue) -> Plan:
        """The plan of a solution (``solver.value`` of each literal)."""
        value: Callable[[cp_model.IntVar], int] = solver.value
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


def _weighted_sum(terms: list[tuple[cp_model.IntVar, int]]) -> cp_model.LinearExpr:
    return cp_model.LinearExpr.weighted_sum([a for a, _ in terms], [b for _, b in terms])
