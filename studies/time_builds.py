"""``python -m studies.time_builds OLD NEW``: the C step of two versions of the generated files,
timed in one program.

A change that saves time but not instructions (a division written as a multiplication is one
instruction either way) shows only in time, and time moves with the machine from run to run
more than with the code (docs/benchmark.md). So both versions are timed in the same process
tree, their rounds interleaved in a shuffled order, on the same bench states: each folder
(``generated/`` of a checkout, e.g. ``git worktree add /tmp/prev <commit>`` for the older one)
gets ``tests/c/bench_step.c`` built against it (``bench.CLoop``), for each build prefix asked
for. Prints per folder and build the median of the rounds' mean ns per call, the rounds'
25th-75th percentiles, and the median against the first folder's. About 30 s at the
defaults (201 rounds); run it alone on the machine.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from slipguard.bench import CLoop, bench_states
from slipguard.bindings.filter import SafetyFilter


def time_builds(folders: list[Path], prefixes: list[str], states: int, rounds: int,
                passes: int = 2, seed: int = 0) -> dict[tuple[Path, str], np.ndarray]:
    """ns per call of each (folder, prefix), one figure per round (the mean over ``passes``
    timed passes over the ``states`` bench states, after an untimed one)."""
    X, U = bench_states(SafetyFilter(), states)
    loops: dict[tuple[Path, str], CLoop] = {}
    rng = np.random.default_rng(seed)
    try:
        for folder in folders:
            for prefix in prefixes:
                loops[(folder, prefix)] = CLoop(X, U, prefix, folder)
        times = {key: [] for key in loops}
        order = list(loops)
        for _ in range(rounds):
            for i in rng.permutation(len(order)):
                times[order[i]].append(loops[order[i]].round(passes))
    finally:
        for loop in loops.values():
            loop.close()
    return {key: np.array(value) for key, value in times.items()}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="generated/ folders to time")
    parser.add_argument("--prefixes", default="slipguard_,slipguard_sched_",
                        help="builds to time, comma-separated")
    parser.add_argument("--states", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=201)
    args = parser.parse_args(argv)
    prefixes = args.prefixes.split(",")
    times = time_builds(args.folders, prefixes, args.states, args.rounds)
    print(f"C step, {args.states} bench states, {args.rounds} rounds interleaved: median of the "
          f"rounds' mean per call (p25-p75), against the first folder's")
    for prefix in prefixes:
        first = np.median(times[(args.folders[0], prefix)])
        for folder in args.folders:
            t = times[(folder, prefix)]
            p25, p75 = np.percentile(t, [25, 75])
            print(f"  {prefix:<20} {str(folder):<40} {np.median(t) / 1e3:7.2f} us "
                  f"({p25 / 1e3:.2f}-{p75 / 1e3:.2f})  {np.median(t) / first:5.3f}x")


if __name__ == "__main__":
    main()
