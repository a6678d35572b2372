"""Drone-stop env speed vs mpe2 simple_spread_v3, scaling to 64 drones, and the design choice.

Usage::

    .venv/bin/python benchmarks/bench_rl_env.py            # speed (random actions)
    .venv/bin/python benchmarks/bench_rl_env.py --repeats 3  # three passes, median ratios
    .venv/bin/python benchmarks/bench_rl_env.py --interleave 0.1  # each row with its own mpe2
    .venv/bin/python benchmarks/bench_rl_env.py --design   # action set x dynamics
    .venv/bin/python benchmarks/bench_rl_env.py --resets   # us per episode reset

Speed is agent-steps per second with uniform random actions (drawn ahead in one block for
every env, mpe2 included; uniform in the box for continuous commands), one process, one
thread, for each action set of ``--actions`` (default: continuous and 8dir), each row with
its ratio to mpe2's simple_spread (v4, or v3 on mpe2 < 1.2; N=3) timed in the same run just
before and after the row's scenario; with ``--repeats N`` the whole pass runs N times and
a summary gives each row's median ratio (and its range) over the passes. With
``--interleave BLOCK`` each row is instead timed together with mpe2, in alternating blocks
of BLOCK seconds until the row has run ``--seconds``, and compared with that mpe2 rate: the
host's slow spells, which last about a second, then fall on both sides of the ratio. "core" is the
simulation plus every drone's local observation; "parallel" is the PettingZoo ParallelEnv
(dicts per agent); "vec" is the training VecEnv (:class:`rl.envs.vec_env.DroneVecEnv`,
``[local | global]`` slot observations, about 32 slots: ``32 // drones`` copies, at least
one). The numba kernels are compiled (or loaded from their cache) before timing.
``--design`` flies the scripted controller with each action set and dynamics and reports
delivered %, flight / shortest and collisions.
"""

from __future__ import annotations

import argparse
import itertools
import json
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from rl.agents.scripted import ScriptedController
from rl.envs.drone_stop import parallel_env
from rl.envs.vec_env import DroneVecEnv
from rl.evaluation.tables import evaluate_controller
from rl.sim.config import PAPER_SCENARIOS, EnvOptions, ScenarioConfig
from rl.sim.drone_sim import DroneSim
from rl.sim.observations import local_obs
from rl.sim.world import make_layout


class Actions:
    """Uniform random actions drawn ahead in one block (then cycled), so that every timed
    loop, mpe2's included, measures the environment rather than the random generator.

    ``n_actions`` discrete indices, or with ``n_actions == 0`` float32 commands uniform in
    ``[-1, 1]^2`` (the continuous action box).
    """

    def __init__(self, n_actions: int, width: int, rows: int = 4096) -> None:
        rng = np.random.default_rng(0)
        if n_actions:
            self.table = rng.integers(0, n_actions, (rows, width))
            self.lists: list[list[Any]] = self.table.tolist()
        else:
            self.table = rng.uniform(-1.0, 1.0, (rows, width, 2)).astype(np.float32)
            self.lists = [list(row) for row in self.table]
        self.i = -1

    def array(self) -> np.ndarray:
        self.i = (self.i + 1) % len(self.table)
        return self.table[self.i]

    def dict_for(self, agents: list[str]) -> dict[str, Any]:
        self.i = (self.i + 1) % len(self.table)
        return dict(zip(agents, self.lists[self.i], strict=False))


def _simple_spread() -> Any:
    """mpe2's simple_spread module under either name: mpe2 >= 1.2 renamed ``simple_spread_v3``
    to ``simple_spread_v4`` (same scenario and dynamics), older releases have only v3."""
    import importlib

    for name in ("simple_spread_v4", "simple_spread_v3"):
        try:
            return importlib.import_module(f"mpe2.{name}")
        except ImportError:
            continue
    return None


#: A stateful timing loop: ``run(seconds)`` steps its env (continuing where the last call
#: stopped) until ``seconds`` have passed and returns ``(agent-steps, elapsed seconds)``.
Runner = Callable[[float], tuple[int, float]]


def pettingzoo_runner(env: Any, actions: Actions) -> Runner:
    """The timing loop of a PettingZoo ParallelEnv, mpe2's and ours alike (one harness on
    both sides of a ratio): live agents' actions from ``actions``, a reset when none is left."""

    def run(seconds: float) -> tuple[int, float]:
        steps, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            if not env.agents:
                env.reset()
            acts = actions.dict_for(env.agents)
            env.step(acts)
            steps += len(acts)
        return steps, time.perf_counter() - t0

    return run


def mpe2_runner() -> Runner | None:
    """mpe2's simple_spread (N=3, 25 cycles), or None without mpe2."""
    spread = _simple_spread()
    if spread is None:
        return None
    env = spread.parallel_env(N=3, max_cycles=25)
    env.reset(seed=0)
    return pettingzoo_runner(env, Actions(5, 3))


def core_runner(cfg: ScenarioConfig, opt: EnvOptions) -> Runner:
    """The simulation plus every drone's local observation (a new layout per episode)."""
    rng = np.random.default_rng(0)
    sim = DroneSim(make_layout(cfg, rng, opt), opt)
    actions = Actions(opt.n_actions, sim.n)

    def run(seconds: float) -> tuple[int, float]:
        nonlocal sim
        steps, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            _, te, tr = sim.step(actions.array())
            local_obs(sim)
            steps += sim.n
            if te or tr:
                sim = DroneSim(make_layout(cfg, rng, opt), opt)
        return steps, time.perf_counter() - t0

    return run


def parallel_runner(cfg: ScenarioConfig, opt: EnvOptions) -> Runner:
    """The PettingZoo ParallelEnv (only live agents counted)."""
    env = parallel_env(cfg, seed=0, options=opt)
    env.reset(seed=0)
    return pettingzoo_runner(env, Actions(opt.n_actions, cfg.n_drones))


def vec_runner(cfg: ScenarioConfig, opt: EnvOptions) -> Runner:
    """The training VecEnv, ``32 // drones`` copies (at least one)."""
    venv = DroneVecEnv([cfg] * max(1, 32 // cfg.n_drones), opt, seed=0)
    venv.reset()
    actions = Actions(opt.n_actions, venv.num_envs)

    def run(seconds: float) -> tuple[int, float]:
        steps, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            venv.step_async(actions.array())
            venv.step_wait()
            steps += venv.num_envs
        return steps, time.perf_counter() - t0

    return run


def rate(runner: Runner, seconds: float) -> float:
    """Agent-steps/s of ``runner`` over one block of ``seconds``."""
    steps, elapsed = runner(seconds)
    return steps / elapsed


def paired(row: Runner, ref: Runner, seconds: float, block: float) -> tuple[float, float]:
    """Agent-steps/s of ``row`` and of ``ref`` (mpe2) timed in alternating blocks of
    ``block`` seconds until ``row`` has run ``seconds``, each over all of its blocks.

    The blocks alternate in the order ref, row, row, ref, ... so that neither side always
    runs first; a slow spell of the host (they last about a second on the 2-core machine of
    the docs) then falls on both sides alike instead of on one row.
    """
    steps = {"row": 0, "ref": 0}
    elapsed = {"row": 0.0, "ref": 0.0}
    runners = {"row": row, "ref": ref}
    k = 0
    while elapsed["row"] < seconds:
        for side in ("ref", "row") if k % 2 == 0 else ("row", "ref"):
            s, e = runners[side](block)
            steps[side] += s
            elapsed[side] += e
        k += 1
    return steps["row"] / elapsed["row"], steps["ref"] / elapsed["ref"]


#: The timed paths of every scenario, in the order of a pass.
ROWS: dict[str, Callable[[ScenarioConfig, EnvOptions], Runner]] = {
    "core": core_runner,
    "parallel": parallel_runner,
    "vec": vec_runner,
}


def bench_mpe2(seconds: float) -> float | None:
    runner = mpe2_runner()
    return None if runner is None else rate(runner, seconds)


def bench_reset(cfg: ScenarioConfig, opt: EnvOptions, resets: int = 200) -> float:
    """Microseconds per PettingZoo ``reset()`` (a new layout, its obstacle tables, geodesics
    and first observations), the best of five blocks of ``resets``: a reset's work is the
    same each block, so the fastest block is the one the machine disturbed least."""
    env = parallel_env(cfg, seed=0, options=opt)
    env.reset(seed=0)
    best = float("inf")
    for _ in range(5):
        env.reset(seed=1)  # every block draws the same layouts
        t0 = time.perf_counter()
        for _ in range(resets):
            env.reset()
        best = min(best, (time.perf_counter() - t0) / resets)
    return best * 1e6


def _scenarios(drones: tuple[int, ...], only: list[str] | None) -> dict[str, ScenarioConfig]:
    """The paper scenarios and the scaling ones with ``drones`` drones, those in ``only``."""
    configs = {**PAPER_SCENARIOS, **{f"drones{n}": scaling_scenario(n) for n in drones}}
    return {k: v for k, v in configs.items() if not only or k in only}


def scaling_scenario(n: int) -> ScenarioConfig:
    """``n`` drones, ``3 n`` customers, 6 obstacles, paper-l's area and episode length."""
    return ScenarioConfig(f"drones{n}", n, 3 * n, 6, 1000, customer_sigma_km=1.5,
                          customer_max_km=3.0)  # fmt: skip


def speed(
    seconds: float,
    action_sets: list[str],
    only: list[str] | None = None,
    interleave: float | None = None,
) -> dict[str, float | None]:
    """Agent-steps/s of every row for each action set, with mpe2 timed in the same run.

    Without ``interleave``, mpe2 is timed again before every scenario and once after the
    last; each row is then compared with the mean of the two mpe2 timings around its
    scenario (``mpe2_before_<scenario>``), so that a change of the machine's load during the
    run moves both sides of a ratio alike. With ``interleave`` (seconds), every row is timed
    with mpe2 in alternating blocks of that length (:func:`paired`) and stored after its own
    mpe2 rate, ``mpe2_with_<row>``.
    """
    configs = _scenarios((4, 16, 32, 64), only)
    options = {a: EnvOptions(actions=a) for a in action_sets}  # type: ignore[arg-type]
    for opt in options.values():  # compile or load the kernels (every array layout) first
        for cfg in configs.values():
            for make in ROWS.values():
                rate(make(cfg, opt), 0.01)
    mpe2 = mpe2_runner() if interleave else None
    if mpe2 is not None:
        mpe2(0.5)  # a discarded block: its first steps pay for the env's own warm-up
    out: dict[str, float | None] = {}
    for name, cfg in configs.items():
        if not interleave:
            out[f"mpe2_before_{name}"] = bench_mpe2(seconds)
        for a, opt in options.items():
            label = f"{name}_c{cfg.n_customers}_o{cfg.n_obstacles}_{a}"
            for path, make in ROWS.items():
                key = f"{label}_{path}"
                if not interleave:
                    out[key] = rate(make(cfg, opt), seconds)
                elif mpe2 is None:
                    out[f"mpe2_with_{key}"], out[key] = None, rate(make(cfg, opt), seconds)
                else:
                    row_rate, ref = paired(make(cfg, opt), mpe2, seconds, interleave)
                    out[f"mpe2_with_{key}"], out[key] = ref, row_rate
    if not interleave:
        out["mpe2_after_all"] = bench_mpe2(seconds)
    return out


def summarise(
    runs: list[dict[str, float | None]],
) -> dict[str, tuple[float, float, float]]:
    """Each row's ``(median, lowest, highest)`` ratio to mpe2 over the repeated runs.

    Every run times each row once against mpe2 (around it, or interleaved with it:
    :func:`ratios`), so the median is taken over ratios that each compare timings made
    minutes apart from the others': a slow spell of the machine moves one run's ratios,
    not the median.
    """
    per_run = [ratios(r) for r in runs]
    out: dict[str, tuple[float, float, float]] = {}
    for k in per_run[0]:
        xs = [x for x in (r.get(k) for r in per_run) if x is not None]
        if xs:
            out[k] = (float(np.median(xs)), min(xs), max(xs))
    return out


def ratios(res: dict[str, float | None]) -> dict[str, float | None]:
    """Each row's agent-steps/s over its mpe2 rate: the one timed with it
    (``mpe2_with_<row>``, interleaved runs), or else the mean of the two timed around its
    scenario (``mpe2_before_<scenario>`` and the next mark)."""
    out: dict[str, float | None] = {}
    keys = list(res)
    for k in keys:
        if f"mpe2_with_{k}" in res:
            v, ref = res[k], res[f"mpe2_with_{k}"]
            out[k] = v / ref if v and ref else None
    marks = [k for k in keys if k.startswith(("mpe2_before_", "mpe2_after_"))]
    for a, b in itertools.pairwise(marks):
        ra, rb = res[a], res[b]
        mean = (ra + rb) / 2 if ra is not None and rb is not None else None
        for k in keys[keys.index(a) + 1 : keys.index(b)]:
            v = res[k]
            out[k] = v / mean if v and mean else None
    return out


def design(episodes: int) -> list[dict[str, object]]:
    rows: list[dict[str, object]] = []
    for actions in ("continuous", "8dir", "4dir"):
        for dynamics in ("kinematic", "damped"):
            opt = EnvOptions(actions=actions, dynamics=dynamics)  # type: ignore[arg-type]
            for sc in ("paper-s", "paper-m"):
                r = evaluate_controller(ScriptedController(), sc, episodes, options=opt)
                rows.append({"actions": actions, "dynamics": dynamics, "scenario": sc,
                             "delivered_pct": r.delivered_pct, "flight_ratio": r.flight_ratio,
                             "collisions": r.collisions_per_episode,
                             "average_reward": r.average_reward})  # fmt: skip
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--design", action="store_true")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--json", action="store_true", help="also print the results as JSON")
    ap.add_argument("--actions", nargs="+", default=["continuous", "8dir"],
                    choices=["continuous", "8dir", "4dir"], help="action sets to time")  # fmt: skip
    ap.add_argument("--only", nargs="+", help="time only these rows (paper-s, drones64, ...)")
    ap.add_argument("--resets", action="store_true",
                    help="time episode resets instead (us each, best of 5 blocks)")  # fmt: skip
    ap.add_argument("--repeats", type=int, default=1,
                    help="run every row (and mpe2 around it) this many times, one full pass "
                    "after another; the summary gives each row's median ratio")  # fmt: skip
    ap.add_argument("--interleave", type=float, metavar="BLOCK",
                    help="time every row with its own mpe2 timing, in alternating blocks "
                    "of BLOCK seconds (e.g. 0.1)")  # fmt: skip
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error("--repeats must be at least 1")
    if args.interleave is not None and not 0 < args.interleave <= args.seconds:
        ap.error("--interleave must be positive and at most --seconds")
    if args.design:
        print(json.dumps(design(args.episodes), indent=1))
        return
    if args.resets:
        _print_resets(args.actions, args.only)
        return
    runs = []
    for rep in range(args.repeats):
        if args.repeats > 1:
            print(f"-- run {rep + 1} of {args.repeats}")
        runs.append(speed(args.seconds, args.actions, args.only, args.interleave))
        _print_run(runs[-1])
    record: dict[str, Any] = {"rates": runs[0], "ratios": ratios(runs[0])}
    if args.repeats > 1:
        summary = summarise(runs)
        _print_summary(summary)
        record = {"runs": [{"rates": r, "ratios": ratios(r)} for r in runs],
                  "median_ratios": {k: v[0] for k, v in summary.items()}}  # fmt: skip
    if args.json:
        print(json.dumps({"interleave_s": args.interleave, **record}))


def _print_resets(action_sets: list[str], only: list[str] | None) -> None:
    for name, cfg in _scenarios((4, 64), only).items():
        for a in action_sets:
            us = bench_reset(cfg, EnvOptions(actions=a))  # type: ignore[arg-type]
            print(f"reset {name:10s} {a:10s} {us:9.0f} us", flush=True)


def _print_run(res: dict[str, float | None]) -> None:
    ratio = ratios(res)
    for k, v in res.items():
        x = ratio.get(k)
        shown = f"{v:12.0f} agent-steps/s" if v else "         n/a"
        print(f"{k:44s} {shown}" + (f"  ({x:.2f}x mpe2)" if x else ""), flush=True)
    low = {k: round(x, 2) for k, x in ratio.items() if x is not None and x < 10.0}
    print(f"rows below 10x mpe2: {len(low)}" + (f" {low}" if low else ""))


def _print_summary(summary: dict[str, tuple[float, float, float]]) -> None:
    print("-- median ratio to mpe2 (lowest - highest)")
    for k, (med, lo, hi) in summary.items():
        print(f"{k:44s} {med:6.2f}x  ({lo:.2f} - {hi:.2f})")
    low = {k: round(m, 2) for k, (m, _, _) in summary.items() if m < 10.0}
    print(f"rows with a median below 10x mpe2: {len(low)}" + (f" {low}" if low else ""))


if __name__ == "__main__":
    main()
