"""What interleaving does to each side of ``bench_rl_env.py --interleave``'s ratio.

Usage::

    .venv/bin/python benchmarks/bench_interleave_ab.py [--rounds 6] [--seconds 2] [--json]

mpe2's simple_spread and the 4-drone, 12-customer ``8dir`` PettingZoo row (the tightest row
of the env benchmark) are each timed alone, interleaved with the other (the benchmark's
protocol) and interleaved with a second copy of themselves, in blocks of 0.1 s and 1 s,
``--seconds`` of each side per timing; the rounds run in turn, so a slow spell of the host
falls on every kind of timing alike. Prints each kind's median agent-steps/s and range, and
the ratio of our row's median to mpe2's, alone and interleaved.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from bench_rl_env import mpe2_runner, paired, parallel_runner, rate, scaling_scenario

from rl.sim.config import EnvOptions

BLOCKS = (0.1, 1.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--json", action="store_true", help="also print the timings as JSON")
    args = ap.parse_args()
    opt = EnvOptions(actions="8dir")
    mpe2, mpe2_copy = mpe2_runner(), mpe2_runner()
    if mpe2 is None or mpe2_copy is None:
        raise SystemExit("mpe2 is not installed (the bench extra)")
    ours, ours_copy = (parallel_runner(scaling_scenario(4), opt) for _ in range(2))
    for runner in (mpe2, mpe2_copy, ours, ours_copy):
        runner(0.5)  # warm-up, discarded
    start = time.strftime("%H:%M:%S", time.gmtime())
    got: dict[str, list[float]] = {}
    for _ in range(args.rounds):
        got.setdefault("mpe2 alone", []).append(rate(mpe2, args.seconds))
        got.setdefault("ours alone", []).append(rate(ours, args.seconds))
        for b in BLOCKS:
            row, ref = paired(ours, mpe2, args.seconds, b)
            got.setdefault(f"ours with mpe2, {b} s", []).append(row)
            got.setdefault(f"mpe2 with ours, {b} s", []).append(ref)
            got.setdefault(f"mpe2 with mpe2, {b} s", []).append(
                paired(mpe2_copy, mpe2, args.seconds, b)[1]
            )
            got.setdefault(f"ours with ours, {b} s", []).append(
                paired(ours_copy, ours, args.seconds, b)[1]
            )
    med = {k: statistics.median(v) for k, v in got.items()}
    for k, v in got.items():
        print(f"{k:22s} median {med[k]:8.0f}  range {min(v):.0f}-{max(v):.0f}")
    print(f"ratio of the medians, alone: {med['ours alone'] / med['mpe2 alone']:.2f}x")
    for b in BLOCKS:
        ratio = med[f"ours with mpe2, {b} s"] / med[f"mpe2 with ours, {b} s"]
        print(f"ratio of the medians, interleaved {b} s: {ratio:.2f}x")
    if args.json:
        end = time.strftime("%H:%M:%S", time.gmtime())
        print(json.dumps({"utc": f"{start}-{end}", "rounds": args.rounds, "timings": got}))


if __name__ == "__main__":
    main()
