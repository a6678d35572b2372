"""Shared fixtures: the worked example of docs/model.md and small hand-built instances."""

from __future__ import annotations

import pytest
import torch

from planner.io.json_io import load_instance, load_solution
from planner.model.instance import Instance
from planner.model.solution import Solution
from rl.sim.config import RewardConfig
from tests.helpers import QUIET, WORKED, line_instance

torch.set_num_threads(1)


@pytest.fixture
def spec_instance() -> Instance:
    return load_instance(WORKED / "example.instance.json")


@pytest.fixture
def spec_solution() -> Solution:
    return load_solution(WORKED / "example.solution.json")


@pytest.fixture
def line() -> Instance:
    return line_instance()


@pytest.fixture()
def quiet() -> RewardConfig:
    return QUIET
