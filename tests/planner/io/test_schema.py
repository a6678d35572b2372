"""The packaged JSON Schemas agree with the loader on every shape rule they can express."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
from jsonschema import Draft202012Validator
from jsonschema.exceptions import ValidationError

from planner.io.json_io import load_instance, parse_instance, parse_solution, solution_to_dict
from planner.io.schema import KINDS, load_schema
from planner.model.errors import InputError
from planner.model.instance import Customer
from tests.helpers import DATA, ROOT, WORKED

INSTANCE = Draft202012Validator(load_schema("instance"))
SOLUTION = Draft202012Validator(load_schema("solution"))

INSTANCE_FILES = sorted(
    [*(ROOT / "instances").glob("*.json"), *DATA.glob("*.json"), WORKED / "example.instance.json"]
)
SOLUTION_FILES = sorted(WORKED.glob("*.solution.json"))

#: Invalid files whose fault is a shape rule (type, required, unknown field, range):
#: file -> (where the one schema error is, as the loader names fields; the keyword).
SCHEMA_FAULTS = {
    "bad_point": ("trucks[0].start", "maxItems"),
    "missing_name": ("", "required"),
    "negative_objective_weight": ("objective.makespan", "minimum"),
    "negative_reward": ("customers[0].reward", "minimum"),
    "negative_truck_speed": ("truck_speed_kmh", "exclusiveMinimum"),
    "no_trucks": ("trucks", "minItems"),
    "polygon_too_few_vertices": ("obstacles[0].polygon", "minItems"),
    "road_factor_below_one": ("road_factor", "minimum"),
    "unknown_field": ("", "additionalProperties"),
    "unknown_nested_field": ("customers[0]", "additionalProperties"),
    "wrong_type": ("trucks[0].drones", "type"),
    "zero_drone_speed": ("drone.speed_kmh", "exclusiveMinimum"),
    "zero_drones": ("trucks[0].drones", "minimum"),
    "zero_horizon": ("reward_decay.horizon_min", "exclusiveMinimum"),
}

#: Invalid files whose fault the schema cannot see; `planner validate` (the loader) rejects
#: them. The schema accepts each of them, and the test below checks that it does.
NOT_SCHEMA_FAULTS = {
    # Cross-references and uniqueness: ids are compared across items.
    "duplicate_id",  # two customers share an id
    "unknown_reference",  # a customer's parking_point names no parking point
    # Geometry: needs the coordinates of several items.
    "polygon_self_intersecting",  # a bow-tie obstacle
    "point_inside_obstacle",  # a customer strictly inside an obstacle
    "unreachable_customer",  # no parking point within the drone's round trip
    "fixed_parking_out_of_range",  # the fixed parking point is out of the drone's range
    # Non-finite numbers: NaN and Infinity are not JSON (RFC 8259), so they lie outside the
    # JSON data model that a schema describes; Python's json module reads them as floats,
    # which pass every numeric keyword, and the loader rejects them.
    "nan_coordinate",
    "infinite_reward",
}


def _where(error: ValidationError) -> str:
    """The error's location in the loader's notation: ``customers[0].reward``."""
    out = ""
    for part in error.absolute_path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _read(path: Path) -> Any:
    return json.loads(path.read_text(encoding="utf-8"))


@pytest.mark.parametrize("kind", KINDS)
def test_schema_is_a_valid_draft_2020_12_schema(kind):
    schema = load_schema(kind)
    Draft202012Validator.check_schema(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"


def test_unknown_schema_kind_is_an_error():
    with pytest.raises(ValueError, match="unknown schema"):
        load_schema("plan")  # type: ignore[arg-type]


@pytest.mark.parametrize("path", INSTANCE_FILES, ids=lambda p: p.name)
def test_bundled_instances_validate(path):
    INSTANCE.validate(_read(path))
    load_instance(path)


@pytest.mark.parametrize("path", SOLUTION_FILES, ids=lambda p: p.name)
def test_worked_example_solutions_validate(path):
    SOLUTION.validate(_read(path))


def test_solver_output_validates():
    import planner

    result = planner.solve(load_instance(ROOT / "instances" / "paper-s.json"), "greedy")
    data = json.loads(json.dumps(solution_to_dict(result.solution)))
    SOLUTION.validate(data)


def test_every_invalid_file_is_classified():
    files = {p.stem for p in (DATA / "invalid").glob("*.json")}
    assert files == set(SCHEMA_FAULTS) | NOT_SCHEMA_FAULTS
    assert not set(SCHEMA_FAULTS) & NOT_SCHEMA_FAULTS


@pytest.mark.parametrize("name", sorted(SCHEMA_FAULTS))
def test_schema_rejects_shape_faults(name):
    path = DATA / "invalid" / f"{name}.json"
    errors = list(INSTANCE.iter_errors(_read(path)))
    assert [(_where(e), e.validator) for e in errors] == [SCHEMA_FAULTS[name]]
    with pytest.raises(InputError):
        load_instance(path)


@pytest.mark.parametrize("name", sorted(NOT_SCHEMA_FAULTS))
def test_schema_accepts_what_only_validation_rejects(name):
    path = DATA / "invalid" / f"{name}.json"
    data = _read(path)
    assert INSTANCE.is_valid(data)
    with pytest.raises(InputError):
        parse_instance(data)


# -- the schema and the loader agree on shape variants -------------------------------------------
def _set(data: dict[str, Any], dotted: str, value: Any) -> dict[str, Any]:
    """A copy of ``data`` with the field at ``dotted`` (``a.0.b``) set; ``...`` deletes it."""
    out = copy.deepcopy(data)
    *parents, last = dotted.split(".")
    node: Any = out
    for key in parents:
        node = node[int(key)] if isinstance(node, list) else node[key]
    key_: Any = int(last) if isinstance(node, list) else last
    if value is ...:
        del node[key_]
    else:
        node[key_] = value
    return out


#: (field, value, accepted): instance variants of tests/data/base.json.
INSTANCE_VARIANTS = [
    ("schema_version", 1.0, True),
    ("schema_version", 2, False),
    ("schema_version", "1", False),
    ("schema_version", ..., False),
    ("name", "", False),
    ("name", 3, False),
    ("trucks.0.drones", 2.0, True),
    ("trucks.0.drones", 1.5, False),
    ("trucks.0.drones", True, False),
    ("trucks.0.start", [0, True], False),
    ("trucks.0.start", [0], False),
    ("trucks.0.end", ..., False),
    ("trucks.0.id", "", False),
    ("trucks", {}, False),
    ("truck_speed_kmh", 0, False),
    ("truck_speed_kmh", 1e-9, True),
    ("road_factor", 1, True),
    ("drone", {}, True),
    ("drone", [], False),
    ("drone", {"handling_min": 0}, True),
    ("drone", {"handling_min": -0.1}, False),
    ("drone", {"max_flight_min": 0}, False),
    ("drone", {"speed": 60}, False),
    ("parking_points", ..., False),
    ("parking_points.0.x", "1", False),
    ("parking_points.0.z", 0, False),
    ("customers", ..., True),  # no customers is a valid instance
    ("customers.0.reward", 0, True),
    ("customers.0.reward", ..., True),
    ("customers.0.parking_point", None, True),
    ("customers.0.parking_point", "", False),
    ("customers.0.parking_point", 0, False),
    ("customers.1.y", ..., False),
    ("obstacles", [], True),
    ("obstacles", ..., True),
    ("obstacles.0.polygon", "square", False),
    ("obstacles.0.name", "x", False),
    ("reward_decay", {}, True),
    ("reward_decay", {"horizon_min": 1}, True),
    ("reward_decay", {"horizon": 1}, False),
    ("balance_tolerance", None, True),
    ("balance_tolerance", 0, True),
    ("balance_tolerance", -0.1, False),
    ("balance_tolerance", "0.3", False),
    ("objective", {}, True),
    ("objective", {"delivery_time": 0.02}, True),
    ("objective", {"reward": False}, False),
    ("objective", {"score": 1}, False),
]


@pytest.mark.parametrize(("field", "value", "accepted"), INSTANCE_VARIANTS)
def test_instance_schema_and_loader_agree(field, value, accepted):
    data = _set(_read(DATA / "base.json"), field, value)
    assert INSTANCE.is_valid(data) is accepted
    try:
        parse_instance(data)
        loaded = True
    except InputError:
        loaded = False
    assert loaded is accepted


#: (field, value, accepted): solution variants of the worked example's plan.
SOLUTION_VARIANTS = [
    ("schema_version", ..., True),
    ("schema_version", 2, False),
    ("method", ..., True),
    ("method", "", False),
    ("instance", ..., False),
    ("instance", "", False),
    ("metrics", {"score": 1.0}, True),  # extra top-level fields are kept
    ("status", "FEASIBLE", True),
    ("routes", ..., False),
    ("routes", {}, False),
    ("routes.0.truck", ..., False),
    ("routes.0.stops", ..., False),
    ("routes.0.stops", [], True),
    ("routes.0.stops", ["p0", 1], False),
    ("routes.0.note", "x", True),  # extra route fields are accepted (and dropped)
    ("sorties", [], True),
    ("sorties", ..., False),
    ("sorties.0.drone", "0", False),
    ("sorties.0.drone", 0.0, True),
    ("sorties.0.drone", -1, True),  # the evaluator reports bad_drone
    ("sorties.0.drone", ..., False),
    ("sorties.0.customer", "", False),
    ("sorties.0.truck", 0, False),
    ("sorties.0.parking_point", ..., False),
    ("sorties.0.flight_min", None, True),
    ("sorties.0.flight_min", 0, True),
    ("sorties.0.flight_min", -1, False),
    ("sorties.0.flight_min", "5", False),
    ("sorties.0.path", None, True),
    ("sorties.0.path", [], True),  # the evaluator reports bad_path
    ("sorties.0.path", [[0, 0, 0]], False),
    ("sorties.0.path", [[0, "0"]], False),
    ("sorties.0.rl_steps", 12, True),  # extra sortie fields are kept
]


@pytest.mark.parametrize(("field", "value", "accepted"), SOLUTION_VARIANTS)
def test_solution_schema_and_loader_agree(field, value, accepted):
    data = _set(_read(WORKED / "example.solution.json"), field, value)
    assert SOLUTION.is_valid(data) is accepted
    try:
        parse_solution(data)
        loaded = True
    except InputError:
        loaded = False
    assert loaded is accepted


def test_schema_defaults_are_the_loaders():
    """The ``default`` annotations of the instance schema are what the loader fills in."""
    inst = parse_instance(_read(DATA / "base.json"))
    props = load_schema("instance")["properties"]
    defs = load_schema("instance")["$defs"]
    assert props["truck_speed_kmh"]["default"] == inst.truck_speed_kmh
    assert props["road_factor"]["default"] == inst.road_factor
    assert props["balance_tolerance"]["default"] == inst.balance_tolerance
    assert props["reward_decay"]["properties"]["horizon_min"]["default"] == (
        inst.reward_decay_horizon_min
    )
    drone = props["drone"]["properties"]
    assert {k: v["default"] for k, v in drone.items()} == {
        "speed_kmh": inst.drone.speed_kmh,
        "max_flight_min": inst.drone.max_flight_min,
        "handling_min": inst.drone.handling_min,
    }
    objective = props["objective"]["properties"]
    assert {k: v["default"] for k, v in objective.items()} == {
        "reward": inst.objective.reward,
        "delivery_time": inst.objective.delivery_time,
        "makespan": inst.objective.makespan,
        "flight_time": inst.objective.flight_time,
    }
    assert defs["customer"]["properties"]["reward"]["default"] == Customer("c", 0.0, 0.0).reward
