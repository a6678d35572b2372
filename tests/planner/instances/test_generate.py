"""The instance generator: determinism, the paper's scales, obstacles and reachability."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import pytest

from planner.instances.generate import generate
from planner.instances.presets import PRESETS, GeneratorConfig, preset_config
from planner.io.json_io import instance_to_dict, load_instance, parse_instance
from planner.model.errors import InputError
from planner.model.instance import Instance
from planner.model.validation import validate_instance

INSTANCES = Path(__file__).resolve().parents[3] / "instances"
PAPER = ("paper-s", "paper-m", "paper-l")


@pytest.fixture(scope="module")
def presets() -> dict[str, Instance]:
    return {name: generate(preset_config(name), 1) for name in PRESETS}


def test_same_seed_same_instance() -> None:
    for name in ("tiny", "paper-m"):
        a = instance_to_dict(generate(preset_config(name), 7))
        b = instance_to_dict(generate(preset_config(name), 7))
        assert a == b


def test_different_seed_different_instance() -> None:
    a = instance_to_dict(generate(preset_config("paper-s"), 1))
    b = instance_to_dict(generate(preset_config("paper-s"), 2))
    assert a["name"] == "paper-s-s1" and b["name"] == "paper-s-s2"
    assert a["customers"] != b["customers"]
    assert a["parking_points"] != b["parking_points"]


def test_paper_scales(presets: dict[str, Instance]) -> None:
    drones = {name: sum(t.drones for t in presets[name].trucks) for name in PAPER}
    assert drones == {"paper-s": 4, "paper-m": 8, "paper-l": 16}
    for name in PAPER:
        inst = presets[name]
        assert len(inst.trucks) == 2
        per_truck = inst.trucks[0].drones
        counts = {p.id: 0 for p in inst.parking_points}
        for c in inst.customers:
            assert c.parking_point is not None
            counts[c.parking_point] += 1
        assert all(per_truck <= n <= 3 * per_truck for n in counts.values()), (name, counts)
    assert len(presets["paper-s"].parking_points) == 6
    assert len(presets["paper-s"].customers) <= 24
    assert 10 <= len(presets["paper-m"].parking_points) <= 12
    assert len(presets["paper-l"].parking_points) >= 30
    tiny = presets["tiny"]
    assert len(tiny.parking_points) == 3 and len(tiny.obstacles) == 1
    assert 1 <= len(tiny.trucks) <= 2


def test_depot_and_area(presets: dict[str, Instance]) -> None:
    inst = presets["paper-m"]
    side = preset_config("paper-m").area_km
    assert 12.87 <= side <= 12.88
    for t in inst.trucks:
        assert t.start == t.end == (round(side / 2, 3), round(side / 2, 3))
    for item in (*inst.parking_points, *inst.customers):
        assert 0 <= item.x <= side and 0 <= item.y <= side


def test_nothing_inside_obstacles(presets: dict[str, Instance]) -> None:
    for inst in presets.values():
        geo = inst.geometry
        for item in (*inst.parking_points, *inst.customers):
            assert geo.containing_obstacle(item.xy) is None, (inst.name, item.id)
        for t in inst.trucks:
            assert geo.containing_obstacle(t.start) is None


def test_customers_reachable_and_some_detours(presets: dict[str, Instance]) -> None:
    for inst in presets.values():
        detours = 0
        for c in inst.customers:
            assert c.parking_point is not None
            assert inst.shortest_flight_min(c.parking_point, c.id) <= inst.drone.max_flight_min
            p = inst.parking_points[inst.parking_index[c.parking_point]]
            detours += not inst.geometry.segment_clear(p.xy, c.xy)
        assert detours >= 1, inst.name  # buildings sit across some sortie lines


def test_parking_points_spread_out(presets: dict[str, Instance]) -> None:
    inst = presets["paper-l"]
    pts = [p.xy for p in inst.parking_points]
    closest = min(
        ((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) ** 0.5
        for i, a in enumerate(pts)
        for b in pts[i + 1 :]
    )
    assert closest >= 0.5 * 0.9 * (12.875 - 1.0) / 30**0.5


def test_validation_and_json_round_trip(presets: dict[str, Instance]) -> None:
    for inst in presets.values():
        validate_instance(inst)
        again = parse_instance(instance_to_dict(inst))
        assert instance_to_dict(again) == instance_to_dict(inst)


def test_committed_instances_are_reproducible() -> None:
    for name in ("tiny", *PAPER):
        committed = load_instance(INSTANCES / f"{name}.json")
        assert instance_to_dict(committed) == instance_to_dict(generate(preset_config(name), 1))


def test_knobs() -> None:
    cfg = dataclasses.replace(
        preset_config("paper-s"),
        trucks=3,
        drones_per_truck=1,
        parking_points=4,
        customers_per_stop=(1, 1),
        obstacles=0,
        area_km=5.0,
        fixed_parking=False,
    )
    inst = generate(cfg, 3)
    assert len(inst.trucks) == 3 and len(inst.parking_points) == 4
    assert len(inst.customers) == 4 and not inst.obstacles
    assert all(c.parking_point is None for c in inst.customers)
    assert inst.objective.delivery_time == 0.02 and inst.objective.reward == 1.0


def test_bad_knobs() -> None:
    with pytest.raises(InputError, match="preset"):
        preset_config("paper-xl")
    with pytest.raises(InputError, match="customers_per_stop"):
        generate(GeneratorConfig(customers_per_stop=(3, 2)), 1)
    with pytest.raises(InputError, match="trucks"):
        generate(GeneratorConfig(trucks=0), 1)
    with pytest.raises(InputError, match="seed"):
        generate(GeneratorConfig(), -1)


def test_large_instance_is_fast() -> None:
    cfg = GeneratorConfig(parking_points=500, customers_per_stop=(10, 10), obstacles=20)
    start = time.perf_counter()
    inst = generate(cfg, 1)
    elapsed = time.perf_counter() - start
    assert len(inst.customers) == 5000 and len(inst.obstacles) == 20
    assert elapsed < 20.0  # about 1.5 s on one core; generous for shared CI machines
