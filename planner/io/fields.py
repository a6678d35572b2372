"""Typed access to decoded JSON fields, raising :class:`InputError` with the field's path.

The readers of :mod:`planner.io.json_io` are built on these: every error names the field (a
dotted path such as ``customers[3].reward``) and, where there is one, the item's id.
"""

from __future__ import annotations

import math
from typing import Any

from planner.model.errors import InputError
from planner.model.instance import Point


class FieldReader:
    """Typed field access that raises :class:`InputError` with the field's path."""

    def __init__(self, obj: Any, where: str, id: str | None = None) -> None:
        if not isinstance(obj, dict):
            raise InputError(f"must be an object, got {kind(obj)}", field=where, id=id)
        self.obj = obj
        self.where = where
        self.id = id

    def _field(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def only(self, allowed: set[str]) -> None:
        for key in self.obj:
            if key not in allowed:
                raise InputError(
                    f"unknown field (allowed: {', '.join(sorted(allowed))})",
                    field=self._field(key),
                    id=self.id,
                )

    def has(self, key: str) -> bool:
        return key in self.obj

    def raw(self, key: str) -> Any:
        if key not in self.obj:
            raise InputError("required field is missing", field=self._field(key), id=self.id)
        return self.obj[key]

    def string(self, key: str) -> str:
        value = self.raw(key)
        if not isinstance(value, str) or not value:
            raise InputError(
                f"must be a non-empty string, got {kind(value)}",
                field=self._field(key),
                id=self.id,
            )
        return value

    def number(
        self, key: str, default: float | None = None, *, minimum: float | None = None
    ) -> float:
        if key not in self.obj and default is not None:
            return default
        return number(self.raw(key), self._field(key), self.id, minimum=minimum)

    def integer(self, key: str) -> int:
        value = self.raw(key)
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise InputError(
                    f"must be an integer, got {kind(value)}", field=self._field(key), id=self.id
                )
        return int(value)

    def point(self, key: str) -> Point:
        return point(self.raw(key), self._field(key), self.id)

    def items(self, key: str, default_empty: bool = False) -> list[Any]:
        if key not in self.obj and default_empty:
            return []
        value = self.raw(key)
        if not isinstance(value, list):
            raise InputError(
                f"must be a list, got {kind(value)}", field=self._field(key), id=self.id
            )
        return value


def kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"string {value!r}"
    if isinstance(value, (int, float)):
        return f"number {value!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    return type(value).__name__.replace("dict", "object")


def number(value: Any, field: str, id: str | None, *, minimum: float | None = None) -> float:
    """A finite JSON number as a float (and ``>= minimum`` when one is given).

    Ranges of instance fields are the instance's own rules (:mod:`planner.model.invariants`).
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"must be a number, got {kind(value)}", field=field, id=id)
    value = float(value)
    if not math.isfinite(value):
        raise InputError(f"must be finite, got {value}", field=field, id=id)
    if minimum is not None and value < minimum:
        raise InputError(f"must be >= {minimum}, got {value}", field=field, id=id)
    return value


def point(value: Any, field: str, id: str | None) -> Point:
    if not isinstance(value, list) or len(value) != 2:
        raise InputError(f"must be a point [x, y], got {kind(value)}", field=field, id=id)
    return (number(value[0], f"{field}[0]", id), number(value[1], f"{field}[1]", id))


def item_id(item: Any, where: str) -> str:
    reader = FieldReader(item, where)
    return reader.string("id")
