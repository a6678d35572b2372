"""Loading, validation errors (one bad file per rule) and JSON round trips."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from planner.io.json_io import (
    instance_to_dict,
    load_instance,
    load_solution,
    parse_instance,
    save_solution,
    solution_to_dict,
)
from planner.model.errors import InputError
from tests.helpers import DATA, WORKED

#: file -> (field named in the message, id named in the message or None)
INVALID = {
    "unknown_field": ("tolerance", None),
    "unknown_nested_field": ("customers[0].demand", "c0"),
    "wrong_type": ("trucks[0].drones", "t0"),
    "nan_coordinate": ("customers[1].x", "c1"),
    "infinite_reward": ("customers[0].reward", "c0"),
    "negative_truck_speed": ("truck_speed_kmh", None),
    "zero_drone_speed": ("drone.speed_kmh", None),
    "duplicate_id": ("customers[1].id", "c0"),
    "unknown_reference": ("customers[0].parking_point", "c0"),
    "polygon_too_few_vertices": ("obstacles[0].polygon", "o0"),
    "polygon_self_intersecting": ("obstacles[0].polygon", "o0"),
    "point_inside_obstacle": ("customers[1]", "c1"),
    "unreachable_customer": ("customers[1]", "c1"),
    "fixed_parking_out_of_range": ("customers[0].parking_point", "c0"),
    "negative_reward": ("customers[0].reward", "c0"),
    "missing_name": ("name", None),
    "zero_drones": ("trucks[0].drones", "t0"),
    "road_factor_below_one": ("road_factor", None),
    "bad_point": ("trucks[0].start", "t0"),
    "negative_objective_weight": ("objective.makespan", None),
    "zero_horizon": ("reward_decay.horizon_min", None),
    "no_trucks": ("trucks", None),
}


def test_every_invalid_file_has_an_expectation():
    files = {p.stem for p in (DATA / "invalid").glob("*.json")}
    assert files == set(INVALID)


@pytest.mark.parametrize("name", sorted(INVALID))
def test_invalid_file_names_file_field_and_id(name):
    path = DATA / "invalid" / f"{name}.json"
    field, item_id = INVALID[name]
    with pytest.raises(InputError) as info:
        load_instance(path)
    err = info.value
    assert err.field == field
    assert err.id == item_id
    message = str(err)
    assert str(path) in message and f"'{field}'" in message
    if item_id is not None:
        assert repr(item_id) in message
    assert "\n" not in message


def test_base_file_is_valid_and_defaults_filled():
    inst = load_instance(DATA / "base.json")
    assert inst.truck_speed_kmh == 40.0
    assert inst.road_factor == 1.0
    assert (inst.drone.speed_kmh, inst.drone.max_flight_min, inst.drone.handling_min) == (
        60.0,
        30.0,
        1.0,
    )
    assert inst.reward_decay_horizon_min == 480.0
    assert inst.balance_tolerance == 0.3
    assert (inst.objective.reward, inst.objective.delivery_time) == (1.0, 0.0)
    assert inst.customers[1].parking_point is None


def test_partial_objective_keeps_other_defaults(spec_instance):
    assert spec_instance.objective.reward == 1.0
    assert spec_instance.objective.delivery_time == 0.02
    assert spec_instance.objective.makespan == 0.0


def test_null_balance_tolerance_disables_it():
    data = json.loads((DATA / "base.json").read_text())
    data["balance_tolerance"] = None
    assert parse_instance(data).balance_tolerance is None


def test_instance_round_trip(spec_instance):
    again = parse_instance(json.loads(json.dumps(instance_to_dict(spec_instance))))
    assert again == spec_instance


def test_solution_round_trip_is_lossless(tmp_path: Path):
    src = WORKED / "example.solution.json"
    sol = load_solution(src)
    data = solution_to_dict(sol)
    data["metrics"] = {"score": 1.5}
    data["sorties"][0]["note"] = "kept"
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    again = load_solution(path)
    out = tmp_path / "t.json"
    save_solution(again, out)
    assert json.loads(out.read_text()) == data
    assert again == sol.__class__(**{**sol.__dict__, "extra": again.extra})


def test_bad_solution_types_are_input_errors(tmp_path: Path):
    data = json.loads((WORKED / "example.solution.json").read_text())
    data["sorties"][2]["drone"] = "zero"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError) as info:
        load_solution(path)
    assert info.value.field == "sorties[2].drone" and info.value.id == "c2"


def test_invalid_json_names_line(tmp_path: Path):
    path = tmp_path / "broken.json"
    path.write_text('{"name": \n')
    with pytest.raises(InputError, match=r"broken.json: invalid JSON at line 2"):
        load_instance(path)
