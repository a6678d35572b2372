"""The JSON Schemas (draft 2020-12) of the instance and solution files, shipped with the package.

They describe what :mod:`planner.io.json_io` accepts: fields, types, defaults, ranges and
which objects reject unknown fields. Cross-references (unique ids, ids that must exist),
geometry and reachability stay with ``planner validate`` and the evaluator. The model
behind the fields is described in ``docs/model.md``.
"""

from __future__ import annotations

import json
from importlib import resources
from typing import Any, Literal

SchemaKind = Literal["instance", "solution"]

#: The kinds of file that have a schema.
KINDS: tuple[SchemaKind, ...] = ("instance", "solution")


def schema_text(kind: SchemaKind) -> str:
    """The packaged schema file of ``kind``, as text."""
    if kind not in KINDS:
        raise ValueError(f"unknown schema {kind!r} (expected one of {', '.join(KINDS)})")
    return (
        resources.files("planner.io")
        .joinpath("schemas", f"{kind}.schema.json")
        .read_text(encoding="utf-8")
    )


def load_schema(kind: SchemaKind) -> dict[str, Any]:
    """The JSON Schema of an instance or a solution file, decoded.

    Parameters
    ----------
    kind
        ``"instance"`` or ``"solution"``.

    Raises
    ------
    ValueError
        For any other ``kind``.
    """
    schema: dict[str, Any] = json.loads(schema_text(kind))
    return schema
