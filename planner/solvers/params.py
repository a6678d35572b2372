"""Typed solver parameters: frozen dataclasses, checked when they are made.

Every solver declares its knobs as a frozen dataclass (like PyVRP's ``*Params``) whose
``__post_init__`` checks ranges. :func:`parse_params` builds one from a plain mapping (the
library's ``params=`` argument, or ``planner solve --param KEY=VALUE``): an unknown key
or a value of the wrong type is an :class:`~planner.model.errors.InputError` that names
it, never silently ignored. A params object passes through unchanged.
"""

from __future__ import annotations

import dataclasses
import json
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

from planner.model.errors import InputError

P = TypeVar("P")


def parse_params(cls: type[P], raw: Mapping[str, Any] | P | None, method: str) -> P:
    """``cls`` built from ``raw``, each value checked against the field's type.

    Raises
    ------
    InputError
        For a key ``cls`` does not have, a value of the wrong type, or a value its
        ``__post_init__`` rejects (``field`` is ``params.KEY``, ``id`` the method).
    """
    if isinstance(raw, cls):
        return raw
    if raw is not None and not isinstance(raw, Mapping):
        raise InputError(f"expected a mapping or {cls.__name__}", field="params", id=method)
    assert dataclasses.is_dataclass(cls)
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    values: dict[str, Any] = {}
    for key, value in (raw or {}).items():
        if key not in names:
            known = ", ".join(sorted(names)) or "none"
            raise InputError(
                f"unknown parameter (known: {known})", field=f"params.{key}", id=method
            )
        values[key] = _coerce(value, hints[key], key, method)
    try:
        return cls(**values)
    except (ValueError, TypeError) as err:
        raise InputError(str(err), field="params", id=method) from None


def parse_cli_value(text: str) -> Any:
    """A ``--param`` value: JSON when it parses (``3``, ``0.5``, ``true``, ``null``,
    ``{"k": 1}``), else the string itself."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def _coerce(value: Any, hint: Any, key: str, method: str) -> Any:
    """``value`` checked against ``hint`` (an int is accepted for a float)."""
    allowed = typing.get_args(hint) if _is_union(hint) else (hint,)
    for t in allowed:
        if t is type(None) and value is None:
            return None
        if t is Any or t is object:
            return value
        origin = typing.get_origin(t) or t
        if origin is float and isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
        if origin is int and isinstance(value, int) and not isinstance(value, bool):
            return value
        if origin in (bool, str) and isinstance(value, origin):
            return value
        if origin in (dict, Mapping) and isinstance(value, Mapping):
            return dict(value)
        if origin in (tuple, list) and isinstance(value, list | tuple):
            return tuple(value)
        if (
            isinstance(origin, type)
            and origin not in (float, int, bool, str)
            and isinstance(value, origin)
        ):
            return value
    names = " or ".join(getattr(t, "__name__", str(t)) for t in allowed)
    raise InputError(
        f"expected {names}, got {type(value).__name__} {value!r}", field=f"params.{key}", id=method
    )


def _is_union(hint: Any) -> bool:
    return typing.get_origin(hint) in (typing.Union, types.UnionType)
