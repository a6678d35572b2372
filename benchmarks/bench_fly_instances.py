"""The shipped drone policy flying every stop of the project's instances (run by hand).

Usage::

    .venv/bin/python benchmarks/bench_fly_instances.py [--policy PATH]

Every stop of each instance is flown with the first truck's drone count, customers assigned
to stops by :func:`planner.model.assignment.assign_customers`, no forced drone assignment
(the policy chooses), seed 0. Prints the table of docs/rl.md section 4: successful sorties and
flown / shortest (total flight minutes of the successful sorties over their shortest-path
round trips).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch

from planner.io.json_io import load_instance
from planner.model.assignment import assign_customers

ROOT = Path(__file__).resolve().parents[1]
INSTANCES = (
    "tests/data/worked_example/example.instance.json",
    "instances/tiny.json",
    "instances/paper-s.json",
    "instances/paper-m.json",
    "instances/paper-l.json",
)


def fly_instance(policy: object, path: str) -> str:
    """One table row for the instance at ``path``."""
    import rl

    inst = load_instance(ROOT / path)
    stops: dict[str, list[str]] = {}
    for customer, stop in assign_customers(inst).items():
        if stop is not None:
            stops.setdefault(stop, []).append(customer)
    drones = inst.trucks[0].drones
    started = time.perf_counter()
    ok, flown, shortest = 0, 0.0, 0.0
    for stop, customers in sorted(stops.items()):
        for s in rl.fly_stop(policy, inst, stop, drones, customers):
            if s.success:
                ok += 1
                flown += s.flight_min
                shortest += inst.shortest_flight_min(stop, s.customer)
    n = sum(len(c) for c in stops.values())
    wall = time.perf_counter() - started
    return (f"| {path} | {len(stops)} | {drones} | {n} | {ok} | "
            f"{flown / max(shortest, 1e-9):.3f} | {wall:.1f} |")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default=None, help="policy .zip (default: the shipped one)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    import rl

    policy = rl.load_policy(args.policy)
    print(
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, policy {args.policy or 'default'}"
    )
    print(
        "| instance | stops | drones | customers | successful sorties | flown / shortest | wall s |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for path in INSTANCES:
        print(fly_instance(policy, path), flush=True)


if __name__ == "__main__":
    main()
