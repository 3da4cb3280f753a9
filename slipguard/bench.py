"""``python -m slipguard.bench`` (``make bench``): time the filter against Clarabel, one run.

Prints medians of repeated timings on the same states: the C step in a C loop, ``f.step`` from
Python, ``f.step_batch`` per row, and Clarabel (setup + solve per call) on the same QP, with the
ratios to Clarabel. Timings on a shared machine are noisy: compare figures from one run only.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import clarabel
import numpy as np

from . import costs
from .bindings.build_ffi import COMPILE_ARGS
from .bindings.filter import SafetyFilter
from .config import GENERATED_DIR, REPO_ROOT
from .reference import clarabel_problem

BENCH_C = REPO_ROOT / "tests" / "c" / "bench_step.c"


def bench_states(f: SafetyFilter, n: int, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """States across the drift region (both tire branches, constraint active and not)."""
    rng = np.random.default_rng(seed)
    dmax = f.envelope["delta_max"]
    tau_hi = f.vehicle["mu"] * f.vehicle["m"] * f.vehicle["g"] * f.vehicle["lf"] / (
        f.vehicle["lf"] + f.vehicle["lr"]) * f.vehicle["rw"]
    X = np.column_stack([rng.uniform(-1.0, 1.0, n), rng.uniform(-0.9, 0.9, n),
                         rng.uniform(4.0, 12.0, n), rng.uniform(-dmax, dmax, n),
                         rng.uniform(0.0, tau_hi, n)])
    U = np.column_stack([rng.uniform(-5.0, 5.0, n), rng.uniform(-2e4, 2e4, n)])
    return X, U


def time_c_loop(X: np.ndarray, U: np.ndarray, rounds: int,
                prefix: str = "slipguard_") -> list[float]:
    """ns per call of the C step of ``prefix``, one figure per round over all states."""
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "bench_step"
        subprocess.run(["gcc", *COMPILE_ARGS, f"-I{GENERATED_DIR}",
                        f'-DSG_HEADER="{prefix}filter.h"', f"-DSG_PREFIX={prefix}",
                        *(["-DSG_SCHEDULED"] if prefix.endswith("sched_") else []),
                        str(BENCH_C), str(GENERATED_DIR / f"{prefix}filter.c"), "-lm", "-o",
                        str(exe)], check=True)
        data = Path(tmp) / "states.bin"
        np.column_stack([X, U]).astype(np.float64).tofile(data)
        out = subprocess.run([str(exe), str(data), str(rounds)], check=True,
                             capture_output=True, text=True).stdout
    return [float(v) for v in out.split()]


def time_python_step(f: SafetyFilter, X, U, rounds: int) -> list[float]:
    """ns per ``f.step`` call, one figure per round."""
    out = []
    for _ in range(rounds):
        t0 = time.perf_counter_ns()
        for x, u in zip(X, U):
            f.step(x, u)
        out.append((time.perf_counter_ns() - t0) / len(X))
    return out


def time_batch(f: SafetyFilter, X, U, rounds: int) -> list[float]:
    """ns per row of ``f.step_batch``, one figure per round."""
    out = []
    for _ in range(rounds):
        t0 = time.perf_counter_ns()
        f.step_batch(X, U)
        out.append((time.perf_counter_ns() - t0) / len(X))
    return out


def time_clarabel(f: SafetyFilter, X, U) -> list[float]:
    """ns per Clarabel call, one figure per state: the solver's setup (``DefaultSolver``, which
    factors the KKT system) and ``solve``; the matrices are built beforehand, untimed."""
    out = []
    for x, u in zip(X, U):
        problem, _ = clarabel_problem(f, x, u)
        t0 = time.perf_counter_ns()
        clarabel.DefaultSolver(*problem).solve()
        out.append(time.perf_counter_ns() - t0)
    return out


def run(n: int = 2000, n_clarabel: int = 400, rounds: int = 31,
        cost_states: int = 400) -> dict[str, float]:
    """Time everything once; returns the medians in ns."""
    f = SafetyFilter()
    X, U = bench_states(f, n)
    _, info = f.step_batch(X, U)
    medians = {
        "C step (C loop)": statistics.median(time_c_loop(X, U, rounds)),
        "scheduled C step": statistics.median(time_c_loop(X, U, rounds, "slipguard_sched_")),
        "f.step (Python)": statistics.median(time_python_step(f, X, U, max(3, rounds // 6))),
        "f.step_batch per row": statistics.median(time_batch(f, X, U, rounds)),
        "Clarabel setup+solve": statistics.median(time_clarabel(f, X[:n_clarabel],
                                                                U[:n_clarabel])),
    }
    clarabel = medians["Clarabel setup+solve"]
    print(f"slipguard bench: filter {f.name!r} (variant {f.variant}), {n} states "
          f"({100 * info['active'].mean():.0f} % with the barrier active), "
          f"Clarabel on the first {n_clarabel}")
    print(f"{'what':<24}{'median':>12}{'Clarabel / it':>16}")
    for name, ns in medians.items():
        shown = f"{ns:.0f} ns" if ns < 1e4 else f"{ns / 1e3:.1f} us"
        ratio = "" if name.startswith("Clarabel") else f"{clarabel / ns:.0f}x"
        print(f"{name:<24}{shown:>12}{ratio:>16}")
    print(f"scheduled / fixed C step: "
          f"{medians['scheduled C step'] / medians['C step (C loop)']:.2f} (target <= 1.5)")
    print(f"(the paper reports 38.7-40 us mean per solve; target C <= 300 ns, f.step <= 3 us, "
          f"step_batch <= 400 ns per row)")
    print_costs(f, X[:cost_states], U[:cost_states])
    return medians


def print_costs(f: SafetyFilter, X, U) -> None:
    """Instructions per step (callgrind) and stack per call of each generated build."""
    prefixes = sorted(p.name.removesuffix("filter.c") for p in GENERATED_DIR.glob("*filter.c"))
    _, info = f.step_batch(X, U)
    print(f"\ndeterministic cost per step on {len(X)} of those states "
          f"({100 * info['active'].mean():.0f} % active), valgrind callgrind, libm included; "
          f"stack from gcc -fstack-usage:")
    print(f"{'build':<20}{'median instr':>14}{'worst':>8}{'worst/median':>14}{'stack bytes':>13}")
    for prefix in prefixes:
        counts = costs.instructions_per_step(prefix, X, U)
        stack, _ = costs.step_stack_bound(prefix)
        if counts is None:
            print(f"{prefix:<20}{'(no valgrind)':>14}{'':>8}{'':>14}{stack:>13}")
            continue
        med = float(np.median(counts))
        print(f"{prefix:<20}{med:>14.0f}{counts.max():>8}{counts.max() / med:>14.2f}{stack:>13}")
    print("(goal: <= 3000 instructions per step, worst within 1.5x of the median)")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m slipguard.bench", description=__doc__)
    parser.add_argument("--states", type=int, default=2000)
    parser.add_argument("--clarabel", type=int, default=400)
    parser.add_argument("--rounds", type=int, default=31)
    args = parser.parse_args(argv)
    run(args.states, args.clarabel, args.rounds)


if __name__ == "__main__":
    main()
