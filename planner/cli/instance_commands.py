"""Commands that make or check instance files: ``validate``, ``schema``, ``generate``,
``import-tsplib`` and ``place``."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Annotated, Any

import typer

from planner.cli.app import _command
from planner.model.errors import InputError


@_command()
def validate(instance: Annotated[Path, typer.Argument(help="Instance JSON file.")]) -> int:
    """Check an instance against the spec; print a one-line verdict."""
    from planner.io.json_io import load_instance

    inst = load_instance(instance)
    print(
        f"{instance}: valid ({len(inst.trucks)} trucks, {len(inst.parking_points)} parking points, "
        f"{len(inst.customers)} customers, {len(inst.obstacles)} obstacles)"
    )
    return 0


@_command()
def schema(
    kind: Annotated[str, typer.Argument(help="Which file: instance or solution.")],
) -> int:
    """Print the JSON Schema (draft 2020-12) of an instance or a solution file."""
    from planner.io.schema import KINDS, schema_text

    if kind not in KINDS:
        raise InputError(f"unknown schema {kind!r} (choose {' or '.join(KINDS)})", field="kind")
    print(schema_text(kind), end="")  # type: ignore[arg-type]  # checked against KINDS
    return 0


@_command()
def generate(
    output: Annotated[Path, typer.Option("-o", "--output", help="Instance JSON to write.")],
    preset: Annotated[
        str, typer.Option("--preset", help="paper-s, paper-m, paper-l or tiny.")
    ] = "paper-m",
    seed: Annotated[int, typer.Option("--seed")] = 1,
    trucks: Annotated[int | None, typer.Option("--trucks")] = None,
    drones_per_truck: Annotated[int | None, typer.Option("--drones-per-truck")] = None,
    parking_points: Annotated[int | None, typer.Option("--parking-points")] = None,
    customers_per_stop: Annotated[
        tuple[int, int] | None, typer.Option("--customers-per-stop", help="MIN MAX")
    ] = None,
    obstacles: Annotated[int | None, typer.Option("--obstacles")] = None,
    area_km: Annotated[float | None, typer.Option("--area-km")] = None,
    horizon_min: Annotated[
        float | None, typer.Option("--horizon-min", help="Reward decay horizon (minutes).")
    ] = None,
) -> int:
    """Generate an instance in the paper's setting."""
    from planner.instances.generate import generate as run_generate
    from planner.instances.generate import preset_config
    from planner.io.json_io import save_instance

    config = preset_config(preset)
    knobs: dict[str, Any] = {
        "trucks": trucks,
        "drones_per_truck": drones_per_truck,
        "parking_points": parking_points,
        "customers_per_stop": customers_per_stop,
        "obstacles": obstacles,
        "area_km": area_km,
        "horizon_min": horizon_min,
    }
    for name, value in knobs.items():
        values = value if isinstance(value, tuple) else (value,)
        if value is not None and any(v < 0 for v in values):
            raise InputError(f"must be >= 0, got {value}", field=f"--{name.replace('_', '-')}")
    config = replace(config, **{k: v for k, v in knobs.items() if v is not None})
    inst = run_generate(config, seed)
    save_instance(inst, output)
    print(
        f"wrote {output}: {len(inst.parking_points)} parking points, "
        f"{len(inst.customers)} customers"
    )
    return 0


@_command("import-tsplib")
def import_tsplib(
    tsp: Annotated[Path, typer.Argument(help="TSPLIB .tsp file.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Instance JSON to write.")],
) -> int:
    """Convert a TSPLIB instance to the one-truck special case of the spec."""
    from planner.io.json_io import save_instance
    from planner.io.tsplib import import_tsplib as run_import

    inst = run_import(tsp)
    save_instance(inst, output)
    print(f"wrote {output}: {len(inst.parking_points)} cities")
    return 0


@_command()
def place(
    instance: Annotated[Path, typer.Argument(help="Instance JSON (parking points optional).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Instance JSON to write.")],
    candidates: Annotated[
        Path | None,
        typer.Option("--candidates", help="JSON list of [x, y] street points to snap to."),
    ] = None,
    max_points: Annotated[int | None, typer.Option("--max-points")] = None,
    seed: Annotated[int, typer.Option("--seed")] = 0,
) -> int:
    """Propose parking points for customers that have none (geometric-median SOCP)."""
    from planner.instances.placement import place_parking_points
    from planner.io.files import read_json
    from planner.io.json_io import load_instance, save_instance

    inst = load_instance(instance, require_reachable=False)
    points = None
    if candidates is not None:
        raw = read_json(candidates)
        if not isinstance(raw, list) or not all(
            isinstance(p, list) and len(p) == 2 and all(isinstance(c, (int, float)) for c in p)
            for p in raw
        ):
            raise InputError(
                "must be a JSON list of [x, y] points", field="candidates", file=str(candidates)
            )
        points = [(float(p[0]), float(p[1])) for p in raw]
    result = place_parking_points(inst, max_points=max_points, candidates=points, seed=seed)
    save_instance(result.instance, output)
    before = "—" if result.flight_km_before is None else f"{result.flight_km_before:.3f}"
    print(
        f"wrote {output}: {len(result.instance.parking_points)} parking points; "
        f"total one-way flight km before {before}, after {result.flight_km_after:.3f}"
    )
    return 0
