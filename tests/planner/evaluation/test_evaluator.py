"""The evaluator against the spec's worked example and hand-computed cases."""

from __future__ import annotations

import json
from dataclasses import replace

from numpy.testing import assert_allclose

from planner.evaluation.evaluator import evaluate
from planner.io.json_io import load_solution
from planner.model.instance import Customer, Objective, Truck
from planner.model.solution import Route, Solution, Sortie
from tests.helpers import WALL, WORKED, line_instance, plan

S = Sortie


def test_spec_example_matches_published_evaluation(spec_instance, spec_solution):
    expected = json.loads((WORKED / "example.evaluation.json").read_text())
    got = evaluate(spec_instance, spec_solution).to_dict()
    for key, value in expected.items():
        if isinstance(value, float):
            assert_allclose(got[key], value, rtol=1e-12, err_msg=key)
        elif isinstance(value, dict):
            assert_allclose([got[key][k] for k in value], list(value.values()), rtol=1e-12)
        else:
            assert got[key] == value, key


def test_spec_bad_path_is_reported(spec_instance):
    sol = load_solution(WORKED / "example.bad-path.solution.json")
    ev = evaluate(spec_instance, sol)
    assert not ev.feasible
    assert [v.to_json() for v in ev.violations] == [["bad_path", "c0"]]


def test_timeline_arithmetic_by_hand(line):
    # p0 at 3 min; c1 (4 min round trip) then c0 (2 min) on the one drone:
    # c1 delivered 3 + 1 + 2 = 6, drone back 8; c0 delivered 8 + 1 + 1 = 10, back 11.
    # Drive 3 min to p1 (arrive 14): c2 delivered 14 + 1 + 0.5 = 15.5, back 16; home 6 -> 22.
    ev = evaluate(
        line, plan(S("t0", 0, "p0", "c1"), S("t0", 0, "p0", "c0"), S("t0", 0, "p1", "c2"))
    )
    assert ev.feasible
    assert_allclose([ev.delivery_min[c] for c in ("c0", "c1", "c2")], [10.0, 6.0, 15.5])
    assert_allclose(ev.route_min["t0"], 22.0)
    assert_allclose(ev.truck_travel_min, 12.0)
    assert_allclose(ev.truck_wait_min, 10.0)
    assert_allclose(ev.total_flight_min, 7.0)
    reward = 10 * (1 - 10 / 100) + 20 * (1 - 6 / 100) + 30 * (1 - 15.5 / 100)
    assert_allclose(ev.total_reward, reward)
    assert_allclose(ev.score, reward)
    assert_allclose(ev.mean_delivery_min, 31.5 / 3)
    assert_allclose(ev.max_delivery_min, 15.5)


def test_sortie_order_per_drone_matters(line):
    first = evaluate(
        line, plan(S("t0", 0, "p0", "c0"), S("t0", 0, "p0", "c1"), S("t0", 0, "p1", "c2"))
    )
    second = evaluate(
        line, plan(S("t0", 0, "p0", "c1"), S("t0", 0, "p0", "c0"), S("t0", 0, "p1", "c2"))
    )
    assert_allclose(first.delivery_min["c0"], 3 + 1 + 1)
    assert_allclose(second.delivery_min["c0"], 3 + 5 + 1 + 1)
    assert_allclose(first.route_min["t0"], second.route_min["t0"])


def test_parallel_drones_and_departure_waits_for_last():
    inst = line_instance(trucks=(Truck("t0", (0.0, 0.0), (0.0, 0.0), 2),))
    ev = evaluate(
        inst, plan(S("t0", 0, "p0", "c0"), S("t0", 1, "p0", "c1"), S("t0", 0, "p1", "c2"))
    )
    # both start at 3; c1's drone is back at 3 + 1 + 4 = 8 -> leave p0 at 8, p1 at 11 + 2.
    assert_allclose(ev.delivery_min["c0"], 5.0)
    assert_allclose(ev.delivery_min["c1"], 6.0)
    assert_allclose(ev.route_min["t0"], 8 + 3 + 2 + 6)


def test_decay_clips_at_zero():
    inst = line_instance(reward_decay_horizon_min=10.0)
    ev = evaluate(
        inst, plan(S("t0", 0, "p0", "c1"), S("t0", 0, "p0", "c0"), S("t0", 0, "p1", "c2"))
    )
    # c0 at 10 -> 0, c1 at 6 -> 20 * 0.4, c2 at 15.5 -> clipped to 0 (not negative).
    assert_allclose(ev.total_reward, 8.0)


def test_road_factor_scales_truck_time_only():
    inst = line_instance(road_factor=1.5)
    ev = evaluate(
        inst, plan(S("t0", 0, "p0", "c0"), S("t0", 0, "p0", "c1"), S("t0", 0, "p1", "c2"))
    )
    assert_allclose(ev.truck_travel_min, 18.0)
    assert_allclose(ev.total_flight_min, 7.0)
    assert_allclose(ev.delivery_min["c0"], 4.5 + 1 + 1)


def test_obstacle_detour_length():
    # Customer c2 at (6, 3) behind a wall from x=4.5..7.5 at y in [1, 2]: the shortest
    # path from p1 (6, 0) goes around a corner: (6,0)->(4.5,1)->(4.5,2)->(6,3).
    wall = replace(WALL, polygon=((4.5, 1.0), (7.5, 1.0), (7.5, 2.0), (4.5, 2.0)))
    inst = line_instance(
        obstacles=(wall,),
        customers=(Customer("c2", 6.0, 3.0, 30.0, "p1"),),
        parking_points=line_instance().parking_points[1:],
    )
    one_way = 2 * (1.5**2 + 1) ** 0.5 + 1.0
    assert_allclose(inst.flight_distance((6.0, 0.0), (6.0, 3.0)), one_way)
    sol = Solution("line", "t", (Route("t0", ("p1",)),), (S("t0", 0, "p1", "c2"),))
    ev = evaluate(inst, sol)
    assert_allclose(ev.total_flight_min, 2 * one_way)
    assert ev.feasible


def test_balance_uses_route_times():
    trucks = (Truck("t0", (0.0, 0.0), (0.0, 0.0), 1), Truck("t1", (0.0, 0.0), (0.0, 0.0), 1))
    inst = line_instance(trucks=trucks, balance_tolerance=0.3)
    sol = Solution(
        "line",
        "t",
        (Route("t0", ("p0",)), Route("t1", ("p1",))),
        (S("t0", 0, "p0", "c0"), S("t0", 0, "p0", "c1"), S("t1", 0, "p1", "c2")),
    )
    ev = evaluate(inst, sol)
    # t0: 3 + (1 + 2) + (1 + 4) + 3 = 14; t1: 6 + (1 + 1) + 6 = 14.
    assert_allclose(ev.route_min["t0"], 14.0)
    assert_allclose(ev.route_min["t1"], 14.0)
    assert_allclose(ev.balance_ratio, 1.0)
    assert ev.feasible
    far = replace(
        inst,
        parking_points=(inst.parking_points[0], replace(inst.parking_points[1], x=9.0)),
        customers=(*inst.customers[:2], replace(inst.customers[2], x=9.0)),
    )
    tight = evaluate(far, sol)
    assert_allclose(tight.route_min["t1"], 9 + 2 + 9)
    assert_allclose(tight.balance_ratio, 20 / 14)
    assert [v.code for v in tight.violations] == ["balance"]


def test_objective_weights():
    inst = line_instance(
        objective=Objective(reward=2.0, delivery_time=0.5, makespan=3.0, flight_time=0.25)
    )
    ev = evaluate(
        inst, plan(S("t0", 0, "p0", "c1"), S("t0", 0, "p0", "c0"), S("t0", 0, "p1", "c2"))
    )
    assert_allclose(ev.score, 2 * ev.total_reward - 0.5 * 31.5 - 3 * 22.0 - 0.25 * 7.0)


def test_permuting_drone_queues_keeps_metrics():
    inst = line_instance(trucks=(Truck("t0", (0.0, 0.0), (0.0, 0.0), 2),))
    a = evaluate(inst, plan(S("t0", 0, "p0", "c0"), S("t0", 1, "p0", "c1"), S("t0", 0, "p1", "c2")))
    b = evaluate(inst, plan(S("t0", 0, "p1", "c2"), S("t0", 1, "p0", "c1"), S("t0", 0, "p0", "c0")))
    assert a.to_dict() == b.to_dict()


def test_infeasible_plan_is_still_scored(line):
    ev = evaluate(line, plan(S("t0", 0, "p0", "c0"), stops=("p0", "p1")))
    assert not ev.feasible
    assert ev.served == 1
    assert_allclose(ev.total_reward, 10 * (1 - 5 / 100))


def test_unknown_customer_without_flight_keeps_the_score_finite() -> None:
    """The sortie is a violation; it is timed as handling only, so nothing becomes NaN."""
    import math

    inst = line_instance()
    sol = plan(S("t0", 0, "p0", "ghost"), S("t0", 0, "p0", "c0"), S("t0", 0, "p1", "c2"))
    ev = evaluate(inst, sol)
    assert not ev.feasible and "unknown_customer" in [v.code for v in ev.violations]
    assert math.isfinite(ev.score) and math.isfinite(ev.mean_delivery_min)
    # c0 waits for the ghost's handling minute: delivered at 3 (drive) + 1 + 1 (handling x2)
    # + 1 (half its 2-minute round trip)
    assert abs(ev.delivery_min["c0"] - 6.0) < 1e-12
