"""Typed solver parameters: parsing, type checks, ranges, and the registry's use of them."""

from __future__ import annotations

import dataclasses
import importlib
import math
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from planner.io.json_io import load_instance
from planner.model.errors import InputError
from planner.solvers import BUILTIN, SOLVERS, params_class, solve, solver_available
from planner.solvers.greedy import GreedyParams
from planner.solvers.heuristic import HeuristicParams
from planner.solvers.mcts import MctsParams
from planner.solvers.mip.solver import MipParams
from planner.solvers.params import (
    ParamError,
    describe,
    params_dict,
    parse_cli_value,
    parse_params,
)
from tests.helpers import ROOT

TINY = ROOT / "instances" / "tiny.json"
TYPED = {
    "greedy": GreedyParams,
    "heuristic": HeuristicParams,
    "mcts": MctsParams,
    "mip": MipParams,
}


def _field_error(raw: Any, cls: type = HeuristicParams, method: str = "heuristic") -> InputError:
    with pytest.raises(InputError) as err:
        parse_params(cls, raw, method)
    return err.value


def test_a_valid_mapping_becomes_the_params_object() -> None:
    got = parse_params(HeuristicParams, {"max_iterations": 30, "tsp": False}, "heuristic")
    assert got == HeuristicParams(max_iterations=30, tsp=False)
    assert parse_params(HeuristicParams, None, "heuristic") == HeuristicParams()
    assert parse_params(HeuristicParams, {}, "heuristic") == HeuristicParams()


def test_a_params_object_passes_through_unchanged() -> None:
    params = MctsParams(max_iterations=4, widen=1.0)
    assert parse_params(MctsParams, params, "mcts") is params


def test_a_params_object_of_another_method_is_rejected() -> None:
    err = _field_error(GreedyParams())
    assert err.field == "params" and err.id == "heuristic"


def test_an_unknown_key_is_named() -> None:
    err = _field_error({"max_iterations": 3, "bogus": 1})
    assert err.field == "params.bogus" and err.id == "heuristic"
    assert "max_iterations" in err.reason  # the known keys are listed


def test_a_value_of_the_wrong_type_is_named() -> None:
    err = _field_error({"max_iterations": "many"})
    assert err.field == "params.max_iterations"
    assert "str" in err.reason
    assert _field_error({"tsp": 1}).field == "params.tsp"  # an int is not a bool


def test_an_int_is_accepted_for_a_float() -> None:
    got = parse_params(MctsParams, {"widen": 2, "mip_share": 0}, "mcts")
    assert got.widen == 2.0 and isinstance(got.widen, float)
    assert got.mip_share == 0.0 and isinstance(got.mip_share, float)


def test_a_bool_is_not_accepted_for_an_int_or_a_float() -> None:
    assert _field_error({"sweep_starts": True}, GreedyParams, "greedy").field == (
        "params.sweep_starts"
    )
    assert _field_error({"widen": False}, MctsParams, "mcts").field == "params.widen"


def test_none_only_where_the_field_allows_it() -> None:
    assert parse_params(MipParams, {"scale": None}, "mip").scale is None
    assert _field_error({"workers": None}, MipParams, "mip").field == "params.workers"


@pytest.mark.parametrize(
    ("method", "key", "value"),
    [
        ("greedy", "sweep_starts", 0),
        ("heuristic", "max_iterations", -1),
        ("heuristic", "neighbours", 0),
        ("mcts", "guided_share", 1.5),
        ("mcts", "candidates", 0),
        ("mcts", "exploration", math.nan),
        ("mip", "workers", 0),
        ("mip", "scale", 0.0),
    ],
)
def test_out_of_range_values_become_input_errors_naming_the_key(
    method: str, key: str, value: Any
) -> None:
    cls = TYPED[method]
    with pytest.raises(ValueError, match=key):  # the class itself, as PyVRP's
        cls(**{key: value})
    err = _field_error({key: value}, cls, method)
    assert err.field == f"params.{key}" and err.id == method
    assert "must" in err.reason


def test_param_error_is_a_value_error() -> None:
    err = ParamError("k", "must be > 0")
    assert isinstance(err, ValueError) and err.key == "k"


def test_params_objects_are_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        HeuristicParams().tsp = False  # type: ignore[misc]


@pytest.mark.parametrize(
    ("text", "value"),
    [("3", 3), ("0.5", 0.5), ("true", True), ("null", None), ('{"k": 1}', {"k": 1}), ("a", "a")],
)
def test_cli_values_are_json_else_strings(text: str, value: Any) -> None:
    assert parse_cli_value(text) == value
    assert type(parse_cli_value(text)) is type(value)


@given(st.integers(0, 10**6), st.integers(1, 100), st.booleans())
def test_every_valid_heuristic_mapping_round_trips(iters: int, near: int, tsp: bool) -> None:
    raw = {"max_iterations": iters, "neighbours": near, "tsp": tsp}
    params = parse_params(HeuristicParams, raw, "heuristic")
    assert params_dict(params) == raw | {"schedules": True}
    assert parse_params(HeuristicParams, params_dict(params), "heuristic") == params


@given(st.text(min_size=1, max_size=12))
def test_every_unknown_key_is_rejected(key: str) -> None:
    if key in {f.name for f in dataclasses.fields(MctsParams)}:
        return
    with pytest.raises(InputError) as err:
        parse_params(MctsParams, {key: 1}, "mcts")
    assert err.value.field == f"params.{key}"


def test_describe_lists_each_key_with_its_default() -> None:
    text = describe(HeuristicParams)
    assert text == "max_iterations=null, tsp=true, neighbours=12, schedules=true"


def test_the_registry_knows_each_methods_params_class() -> None:
    for method, cls in TYPED.items():
        assert params_class(method) is cls
    with pytest.raises(InputError) as err:
        params_class("nope")
    assert err.value.field == "method"


def test_a_method_added_to_the_registry_takes_a_mapping(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[Any] = []

    def custom(instance: Any, *, time_limit: float, seed: int, params: Any) -> Any:
        seen.append(params)
        return solve(instance, "greedy", time_limit=time_limit, seed=seed)

    monkeypatch.setitem(SOLVERS, "custom", custom)
    assert params_class("custom") is None
    assert solver_available("custom")
    solve(load_instance(TINY), "custom", params={"anything": 1})
    assert seen == [{"anything": 1}]
    with pytest.raises(InputError):
        solve(load_instance(TINY), "custom", params=GreedyParams())


def test_builtin_modules_are_available_without_being_run() -> None:
    for method in BUILTIN:
        assert solver_available(method), method
    assert not solver_available("nope")


@pytest.mark.parametrize("method", sorted(set(BUILTIN) - {"hybrid"}))
def test_solve_rejects_an_unknown_key_for_every_method(method: str) -> None:
    with pytest.raises(InputError) as err:
        solve(load_instance(TINY), method, time_limit=5, params={"bogus": 1})
    assert err.value.field == "params.bogus" and err.value.id == method


def test_solve_accepts_a_params_object() -> None:
    inst = load_instance(TINY)
    a = solve(inst, "heuristic", time_limit=60, seed=1, params=HeuristicParams(max_iterations=5))
    b = solve(inst, "heuristic", time_limit=60, seed=1, params={"max_iterations": 5})
    assert a.iterations == b.iterations == 5
    assert a.solution.routes == b.solution.routes


@pytest.mark.parametrize("method", sorted(TYPED))
def test_each_solver_function_checks_its_own_params(method: str) -> None:
    """Called directly (not through the registry), a solver still names a bad key."""
    entry = BUILTIN[method]
    fn = getattr(importlib.import_module(entry.module), entry.function)
    with pytest.raises(InputError) as err:
        fn(load_instance(TINY), time_limit=5, seed=0, params={"max_iterations": "x", "y": 1})
    assert err.value.field in ("params.max_iterations", "params.y")
    assert err.value.id == method
