"""Feasibility rules (spec sections 3 and 6): one case per violation code, path rules."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from planner.evaluation.evaluator import evaluate
from planner.evaluation.feasibility import ViolationLog, sortie_flight
from planner.model.instance import Truck
from planner.model.solution import Route, Solution, Sortie
from tests.helpers import WALL, line_instance, plan

S = Sortie


def test_violation_log_keeps_one_entry_per_code_and_ids():
    log = ViolationLog()
    log.add("not_served", ("c1",), "first")
    log.add("not_served", ("c1",), "second")
    log.add("not_served", ("c2",), "other")
    assert [(v.ids, v.message) for v in log.items.values()] == [
        (("c1",), "first"),
        (("c2",), "other"),
    ]


def test_sortie_flight_defaults_to_the_shortest(line):
    stated = sortie_flight(line, S("t0", 0, "p0", "c0", flight_min=7.5))
    shortest = sortie_flight(line, S("t0", 0, "p0", "c0"))
    assert stated == 7.5
    assert shortest == line.shortest_flight_min("p0", "c0")
    assert math.isnan(sortie_flight(line, S("t0", 0, "p0", "nobody")))


@pytest.mark.parametrize(
    ("sorties", "stops", "code", "ids"),
    [
        ((S("t0", 0, "p0", "c0"), S("t0", 0, "p1", "c2")), ("p0", "p1"), "not_served", ("c1",)),
        (
            (
                S("t0", 0, "p0", "c0"),
                S("t0", 0, "p0", "c1"),
                S("t0", 0, "p0", "c1"),
                S("t0", 0, "p1", "c2"),
            ),
            ("p0", "p1"),
            "served_twice",
            ("c1",),
        ),
        (
            (S("t0", 0, "p0", "c0"), S("t0", 0, "p0", "c1"), S("t0", 0, "p1", "c2")),
            ("p0",),
            "parking_point_not_visited",
            ("p1",),
        ),
        (
            (S("t0", 0, "p0", "c0"), S("t0", 0, "p0", "c1"), S("t0", 0, "p1", "c2")),
            ("p0", "p1", "p0"),
            "parking_point_visited_twice",
            ("p0",),
        ),
        (
            (S("t0", 0, "p0", "c0"), S("t0", 0, "p0", "c1"), S("t0", 3, "p1", "c2")),
            ("p0", "p1"),
            "bad_drone",
            ("c2", "t0"),
        ),
        (
            (S("t0", 0, "p0", "c0"), S("t0", 0, "p0", "c1"), S("t0", 0, "p0", "c2")),
            ("p0", "p1"),
            "wrong_parking_point",
            ("c2", "p0"),
        ),
        (
            (
                S("t0", 0, "p0", "c0", flight_min=1.0),
                S("t0", 0, "p0", "c1"),
                S("t0", 0, "p1", "c2"),
            ),
            ("p0", "p1"),
            "too_fast",
            ("c0",),
        ),
        (
            (
                S("t0", 0, "p0", "c0", flight_min=31.0),
                S("t0", 0, "p0", "c1"),
                S("t0", 0, "p1", "c2"),
            ),
            ("p0", "p1"),
            "endurance",
            ("c0",),
        ),
        (
            (
                S("t0", 0, "p0", "c0"),
                S("t0", 0, "p0", "c1"),
                S("t0", 0, "p1", "c2"),
                S("t0", 0, "p0", "c9"),
            ),
            ("p0", "p1"),
            "unknown_customer",
            ("c9",),
        ),
        (
            (S("t0", 0, "p0", "c0"), S("t0", 0, "p0", "c1"), S("t0", 0, "p1", "c2")),
            ("p0", "p1", "p7"),
            "unknown_parking_point",
            ("p7",),
        ),
        (
            (S("t0", 0, "p0", "c0"), S("t0", 0, "p0", "c1"), S("t9", 0, "p1", "c2")),
            ("p0", "p1"),
            "unknown_truck",
            ("t9",),
        ),
    ],
)
def test_each_violation_code(line, sorties, stops, code, ids):
    ev = evaluate(line, plan(*sorties, stops=stops))
    assert not ev.feasible
    assert (code, ids) in [(v.code, v.ids) for v in ev.violations]


def test_sortie_off_route_and_missing_route():
    trucks = (Truck("t0", (0.0, 0.0), (0.0, 0.0), 1), Truck("t1", (0.0, 0.0), (0.0, 0.0), 1))
    inst = line_instance(trucks=trucks)
    sol = Solution(
        "line",
        "t",
        (Route("t0", ("p0", "p1")),),
        (S("t0", 0, "p0", "c0"), S("t0", 0, "p0", "c1"), S("t1", 0, "p1", "c2")),
    )
    codes = {(v.code, v.ids) for v in evaluate(inst, sol).violations}
    assert ("missing_route", ("t1",)) in codes
    assert ("sortie_off_route", ("c2", "t1", "p1")) in codes
    dup = replace(sol, routes=(Route("t0", ("p0", "p1")), Route("t1", ()), Route("t1", ())))
    assert ("duplicate_route", ("t1",)) in {(v.code, v.ids) for v in evaluate(inst, dup).violations}


def test_path_rules(line):
    good = ((3.0, 0.0), (3.0, 1.0), (3.0, 0.0))
    ok = evaluate(
        line,
        plan(S("t0", 0, "p0", "c0", path=good), S("t0", 0, "p0", "c1"), S("t0", 0, "p1", "c2")),
    )
    assert ok.feasible
    cases = {
        "misses customer": ((3.0, 0.0), (3.0, 0.9), (3.0, 0.0)),
        "wrong start": ((3.1, 0.0), (3.0, 1.0), (3.0, 0.0)),
        "too long for time": ((3.0, 0.0), (3.5, 0.5), (3.0, 1.0), (3.0, 0.0)),
    }
    for name, path in cases.items():
        ev = evaluate(
            line,
            plan(S("t0", 0, "p0", "c0", path=path), S("t0", 0, "p0", "c1"), S("t0", 0, "p1", "c2")),
        )
        assert [v.code for v in ev.violations] == ["bad_path"], name
    longer = S("t0", 0, "p0", "c0", path=cases["too long for time"], flight_min=2.5)
    assert evaluate(line, plan(longer, S("t0", 0, "p0", "c1"), S("t0", 0, "p1", "c2"))).feasible


def test_path_through_obstacle_is_rejected():
    wall = replace(WALL, polygon=((2.5, 0.4), (3.5, 0.4), (3.5, 0.6), (2.5, 0.6)))
    inst = line_instance(obstacles=(wall,))
    straight = ((3.0, 0.0), (3.0, 1.0), (3.0, 0.0))
    ev = evaluate(
        inst,
        plan(
            S("t0", 0, "p0", "c0", path=straight, flight_min=5.0),
            S("t0", 0, "p0", "c1"),
            S("t0", 0, "p1", "c2"),
        ),
    )
    assert ("bad_path", ("c0",)) in [(v.code, v.ids) for v in ev.violations]
