"""The ``planner bound`` command; :func:`register` adds it to the ``planner`` app.

Prints a proven upper bound on the best score of any feasible plan
(:func:`planner.bounds.upper_bound`, ``docs/bounds.md``). Bad input: one stderr line,
exit status 2 (the rule of :mod:`planner.cli.app`).
"""

from __future__ import annotations

import json
import math
import numbers
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from planner.model.errors import InputError


def _jsonable(value: Any) -> Any:
    """Numbers as plain floats (numpy scalars too), non-finite ones as ``null``."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (bool, str)) or value is None:
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    try:
        x = float(value)
    except (TypeError, ValueError):
        return str(value)
    return x if math.isfinite(x) else None


def register(app: typer.Typer) -> None:
    """Add ``bound`` to ``app`` (once: a second call changes nothing)."""
    if any(c.name == "bound" for c in app.registered_commands):
        return

    @app.command("bound")
    def bound_command(
        instance: Annotated[Path, typer.Argument(help="Instance JSON file.")],
        time_limit: Annotated[
            float, typer.Option("--time-limit", help="Seconds (wall clock).")
        ] = 10.0,
        as_json: Annotated[bool, typer.Option("--json", help="Print the bound as JSON.")] = False,
    ) -> None:
        """Print a proven upper bound on the best score of any feasible plan."""
        from planner.bounds import upper_bound
        from planner.io.json_io import load_instance

        try:
            if not time_limit > 0 or not math.isfinite(time_limit):
                raise InputError(f"must be > 0 and finite, got {time_limit}", field="time_limit")
            inst = load_instance(instance)
        except InputError as err:
            print(f"error: {err}", file=sys.stderr)
            raise typer.Exit(2) from None
        result = upper_bound(inst, time_limit=time_limit)
        if as_json:
            out = {"instance": inst.name, "bound": result.bound, "method": result.method}
            print(json.dumps(_jsonable(out | {"details": result.details}), indent=1))
        else:
            secs = float(result.details.get("seconds", 0.0))
            print(f"{inst.name}: upper bound {result.bound:.6f} ({result.method}, {secs:.1f} s)")
