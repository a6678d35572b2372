"""Refactoring guard: solver plans and RL episodes stay byte-identical to recorded digests.

Each case runs a solver with an iteration budget (or to proven optimality) and a fixed
seed, or steps the RL environments with seeded random actions, and compares the SHA-256
of its canonical JSON output with ``tests/data/reference/digests.json``. Wall-clock
fields (keys ending in ``_s``) are left out of the digest. A behaviour change that is
meant must rewrite the digests on purpose::

    REFERENCE_WRITE=1 .venv/bin/python -m pytest tests/test_reference_outputs.py -p no:xdist
"""

from __future__ import annotations

import hashlib
import json
import os
from typing import Any

import numpy as np
import pytest

from planner.io.json_io import load_instance, solution_to_dict
from planner.solvers import solve
from tests.helpers import ROOT

DIGESTS = ROOT / "tests" / "data" / "reference" / "digests.json"

SOLVES: dict[str, tuple[str, str, dict[str, Any], float]] = {
    # case: (instance, method, params, time limit); each stops on its iteration budget.
    f"{inst}.{method}": (inst, method, params, 600.0)
    for inst in ("tiny", "paper-s", "paper-m", "paper-l")
    for method, params in (
        ("greedy", {}),
        ("heuristic", {"max_iterations": 30}),
        ("mcts", {"max_iterations": 40, "warm_iterations": 10}),
    )
} | {
    "tiny.mip": ("tiny", "mip", {"workers": 1}, 60.0),
    "paper-s.mip": ("paper-s", "mip", {"workers": 1}, 60.0),
    "paper-s.hybrid": (
        "paper-s",
        "hybrid",
        {"or_method": "heuristic", "or_params": {"max_iterations": 20}},
        600.0,
    ),
    "paper-m.hybrid": (
        "paper-m",
        "hybrid",
        {"or_method": "heuristic", "or_params": {"max_iterations": 20}},
        600.0,
    ),
}

EPISODES = {
    f"{scenario}.{name}": (scenario, options)
    for scenario in ("paper-s", "paper-m", "paper-l")
    for name, options in (
        ("default", {}),
        ("8dir", {"actions": "8dir"}),
        ("4dir", {"actions": "4dir"}),
        ("damped", {"actions": "8dir", "dynamics": "damped"}),
        ("nomask", {"actions": "8dir", "action_mask": False}),
        ("continuous-damped", {"actions": "continuous", "dynamics": "damped"}),
    )
}


def _without_clock(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _without_clock(v) for k, v in value.items() if not k.endswith("_s")}
    if isinstance(value, list):
        return [_without_clock(v) for v in value]
    return value


def _solve_digest(case: str) -> str:
    inst, method, params, limit = SOLVES[case]
    instance = load_instance(ROOT / "instances" / f"{inst}.json")
    result = solve(instance, method, time_limit=limit, seed=1 if method != "mip" else 0,
                   params=params)  # fmt: skip
    text = json.dumps(_without_clock(solution_to_dict(result.solution)), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _episode_digest(case: str) -> str:
    import rl

    scenario, options = EPISODES[case]
    env = rl.parallel_env(scenario=scenario, options=rl.EnvOptions(**options))
    digest = hashlib.sha256()
    for episode in range(2):
        env.reset(seed=episode)
        rng = np.random.default_rng(episode)
        while env.agents:
            actions: dict[str, Any]
            if env.options.continuous:  # commands in the box, clipped by the sim to speed
                actions = {a: rng.uniform(-1.0, 1.0, 2).astype(np.float32) for a in env.agents}
            else:
                actions = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
            obs, rewards, terms, truncs, _ = env.step(actions)
            for a in sorted(obs):
                digest.update(np.ascontiguousarray(obs[a]).tobytes())
                digest.update(np.float64(rewards[a]).tobytes())
                digest.update(bytes([terms[a], truncs[a]]))
            digest.update(np.ascontiguousarray(env.state()).tobytes())
    return digest.hexdigest()


def _check(case: str, got: str) -> None:
    recorded = json.loads(DIGESTS.read_text()) if DIGESTS.exists() else {}
    if os.environ.get("REFERENCE_WRITE"):
        recorded[case] = got
        DIGESTS.parent.mkdir(parents=True, exist_ok=True)
        DIGESTS.write_text(json.dumps(dict(sorted(recorded.items())), indent=1) + "\n")
        return
    assert case in recorded, f"no recorded digest for {case}"
    assert got == recorded[case], f"{case}: output changed"


@pytest.mark.parametrize("case", sorted(SOLVES))
def test_solver_plans_unchanged(case: str) -> None:
    _check(f"solve:{case}", _solve_digest(case))


@pytest.mark.parametrize("case", sorted(EPISODES))
def test_rl_episodes_unchanged(case: str) -> None:
    _check(f"episode:{case}", _episode_digest(case))
