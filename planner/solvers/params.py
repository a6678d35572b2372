"""Typed solver parameters: frozen dataclasses, checked when they are made.

Every solver declares its knobs as a frozen dataclass (like PyVRP's ``*Params``) whose
``__post_init__`` checks ranges with :func:`at_least`, :func:`above` or :func:`between`;
they raise a :class:`ParamError`, a ``ValueError`` that names the key. :func:`parse_params`
builds one from a plain mapping (the library's ``params=`` argument, or ``planner solve
--param KEY=VALUE``): an unknown key, a value of the wrong type or out of range is an
:class:`~planner.model.errors.InputError` that names it, never silently ignored. A params
object passes through unchanged.
"""

from __future__ import annotations

import dataclasses
import json
import types
import typing
from collections.abc import Mapping
from typing import Any, ClassVar, Protocol, TypeVar

from planner.model.errors import InputError

P = TypeVar("P")


class ParamsObject(Protocol):
    """Any dataclass instance: what a solver's params class makes."""

    __dataclass_fields__: ClassVar[dict[str, dataclasses.Field[Any]]]


class ParamError(ValueError):
    """A parameter value its params class rejects; ``key`` names the parameter."""

    def __init__(self, key: str, reason: str) -> None:
        self.key = key
        self.reason = reason
        super().__init__(f"{key} {reason}")


def at_least(key: str, value: float | None, low: float) -> None:
    """Raise :class:`ParamError` unless ``value`` is None or ``>= low`` (NaN fails)."""
    if value is not None and not value >= low:
        raise ParamError(key, f"must be >= {low}, got {value}")


def above(key: str, value: float | None, low: float) -> None:
    """Raise :class:`ParamError` unless ``value`` is None or ``> low`` (NaN fails)."""
    if value is not None and not value > low:
        raise ParamError(key, f"must be > {low}, got {value}")


def between(key: str, value: float, low: float, high: float) -> None:
    """Raise :class:`ParamError` unless ``low <= value <= high`` (NaN fails)."""
    if not low <= value <= high:
        raise ParamError(key, f"must lie in [{low}, {high}], got {value}")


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
    except ParamError as err:
        raise InputError(err.reason, field=f"params.{err.key}", id=method) from None
    except (ValueError, TypeError) as err:
        raise InputError(str(err), field="params", id=method) from None


def params_dict(params: ParamsObject) -> dict[str, Any]:
    """The fields of a params object by name (shallow: values are not copied)."""
    return {f.name: getattr(params, f.name) for f in dataclasses.fields(params) if f.init}


def describe(cls: type) -> str:
    """``key=default`` for every field of a params class, for help texts."""
    assert dataclasses.is_dataclass(cls)
    parts = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            parts.append(f"{f.name} (required)")
            continue
        shown = default if isinstance(default, str) else _json_or_repr(default)
        parts.append(f"{f.name}={shown}")
    return ", ".join(parts)


def parse_cli_value(text: str) -> Any:
    """A ``--param`` value: JSON when it parses (``3``, ``0.5``, ``true``, ``null``,
    ``{"k": 1}``), else the string itself."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def _json_or_repr(value: Any) -> str:
    try:
        return json.dumps(value)
    except (TypeError, ValueError):
        return repr(value)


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
    names = " or ".join(
        "None" if t is type(None) else getattr(t, "__name__", str(t)) for t in allowed
    )
    raise InputError(
        f"expected {names}, got {type(value).__name__} {value!r}", field=f"params.{key}", id=method
    )


def _is_union(hint: Any) -> bool:
    return typing.get_origin(hint) in (typing.Union, types.UnionType)
