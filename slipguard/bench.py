"""``python -m slipguard.bench`` (``make bench``): time the filter against Clarabel, one run.

Every timed line runs on the same states (``bench_states``): the C step in a C loop (fixed and
scheduled builds), ``f.step`` from Python, ``f.step_batch`` per row, and Clarabel solving the
same QP (setup + solve per call) twice: at its default settings, the figure a user would see,
and at the reference's tightened tolerances. The lines are interleaved, in a shuffled order in
each round, so that load from elsewhere on the machine hits them alike; each round gives one
figure per line (its mean ns per call over all the states) and the table shows the median over
the rounds with the 25th-75th percentiles beside it. Timings on a shared machine are noisy:
compare figures from one run only.

Then the agreement of the default-settings Clarabel answer (and of the C closed form) with the
reference, and the deterministic costs of every build: callgrind instructions per step over the
same valid states and over the C fuzz harness's corpus (bad inputs included), and the stack;
where the ARM toolchains and qemu-arm are installed (``make cross`` installs them), the
default's builds' instructions per step on a Cortex-M7 beside x86's (``slipguard.costs_arm``).
"""
from __future__ import annotations

import argparse
import math
import statistics
import subprocess
import tempfile
import textwrap
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import clarabel
import numpy as np
from tqdm import tqdm

from . import costs
from . import costs_arm
from .bindings.filter import SafetyFilter
from .bindings.scheduled import ScheduledFilter
from .codegen.status import ACTIVE_RECOVERY
from .codegen.status import EstStatus
from .codegen.status import Status
from .reference import (TOLERANCE, clarabel_problem, default_settings, reference_settings,
                        solve_clarabel, solve_clarabel_default)
from .vehicles.config import GENERATED_DIR, REPO_ROOT

BENCH_C = REPO_ROOT / "tests" / "c" / "bench_step.c"
SCHED_MU = costs.SCHED_MU  # 0.3, the friction bench_step.c also calls the scheduled build at
CLARABEL_DEFAULT = "Clarabel, default settings"
FA_LINE = "friction-aware C step"
CLARABEL_TIGHT = f"Clarabel, tol {TOLERANCE:.0e} (reference)"
FIXED_LINE, SCHED_LINE = "C step (C loop)", f"scheduled C step (mu {SCHED_MU})"
F32_LINE = "float build C step"  # the fixed build in single precision (f32_), fed floats
# the one-step filter's builds (vehicles/marty-bounded.toml), beside the default's
BOUNDED_LINES = ("one-step C step", f"one-step scheduled (mu {SCHED_MU})",
                 "one-step friction-aware")
CLARABEL_BOUNDED = "Clarabel, default, one-step QP"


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



def gentle_states(n: int, seed: int) -> np.ndarray:
    """Straight-ahead and gentle cornering: |r| <= 0.2 rad/s, |beta| <= 0.1 rad, V 3-20 m/s,
    |delta| <= 0.3 rad, tau 0-450 N m (deep inside the set, inside the fixed build's torque box
    and the scheduled one's at mu 0.2: 471.7 and 486 N m)."""
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.2, 0.2, n), rng.uniform(-0.1, 0.1, n),
                            rng.uniform(3.0, 20.0, n), rng.uniform(-0.3, 0.3, n),
                            rng.uniform(0.0, 450.0, n)])

class CLoop:
    """``tests/c/bench_step.c`` built for ``prefix`` and kept running on the states: each
    ``round(passes)`` returns the mean ns per call over ``passes`` timed passes (after one
    untimed pass), so C rounds interleave with the Python ones; ``checksum`` is then the sum
    of |steering rate| that untimed pass commanded, in rad/s. A float build is called with the
    states as floats, converted once before any timing. ``folder``: the generated files to
    build it from (another checkout's, to time two versions in one program:
    ``studies.time_builds``)."""

    def __init__(self, X: np.ndarray, U: np.ndarray, prefix: str = "slipguard_",
                 folder: Path = costs.GENERATED_DIR):
        self._tmp = tempfile.TemporaryDirectory()
        exe, data = Path(self._tmp.name) / "bench_step", Path(self._tmp.name) / "states.bin"
        costs.harness(BENCH_C, prefix, exe, folder)
        np.column_stack([X, U]).astype(np.float64).tofile(data)
        self._proc = subprocess.Popen([str(exe), str(data)], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, text=True, bufsize=1)
        self.checksum = math.nan

    def round(self, passes: int) -> float:
        self._proc.stdin.write(f"{passes}\n")
        self._proc.stdin.flush()
        ns, checksum = self._proc.stdout.readline().split()
        self.checksum = float(checksum)
        return float(ns)

    def close(self) -> None:
        self._proc.stdin.close()
        if self._proc.wait(timeout=60) != 0:
            raise RuntimeError(f"bench_step exited with {self._proc.returncode}")
        self._tmp.cleanup()


def python_step_round(f: SafetyFilter, rows) -> float:
    """ns per ``f.step`` call over all rows (after a short untimed warm-up)."""
    for x, u in rows[:50]:
        f.step(x, u)
    t0 = time.perf_counter_ns()
    for x, u in rows:
        f.step(x, u)
    return (time.perf_counter_ns() - t0) / len(rows)


def batch_round(f: SafetyFilter, X, U, passes: int) -> float:
    """ns per row of ``f.step_batch`` over ``passes`` calls on all rows (after one untimed)."""
    f.step_batch(X, U)
    t0 = time.perf_counter_ns()
    for _ in range(passes):
        f.step_batch(X, U)
    return (time.perf_counter_ns() - t0) / (passes * len(X))


def clarabel_round(problems) -> float:
    """ns per Clarabel call over all problems: setup (``DefaultSolver``, which factors the KKT
    system) and ``solve``; the matrices are built beforehand, untimed."""
    for problem in problems[:20]:
        clarabel.DefaultSolver(*problem).solve()
    t0 = time.perf_counter_ns()
    for problem in problems:
        clarabel.DefaultSolver(*problem).solve()
    return (time.perf_counter_ns() - t0) / len(problems)


def _say(text: str) -> None:
    print(textwrap.fill(text, 100, subsequent_indent="  "))


def _shown(ns: float) -> str:
    return f"{ns:.0f} ns" if ns < 1e4 else f"{ns / 1e3:.1f} us"


def _status_summary(status, codes=Status) -> str:
    values, counts = np.unique(np.asarray(status, dtype=int), return_counts=True)
    return ", ".join(f"{codes(int(v)).name} {c}" for v, c in zip(values, counts))


def time_all(f, X, U, rounds: int, c_passes: int, seed: int = 0,
             bounded: SafetyFilter | None = None, progress: bool = False) -> dict[str, list]:
    """Every timed line, ``rounds`` rounds, interleaved in a shuffled order each round; with
    ``bounded`` (the one-step filter) also its three C steps and Clarabel on its QP."""
    problems_default = [clarabel_problem(f, x, u, settings=default_settings())[0]
                        for x, u in zip(X, U)]
    problems_tight = [clarabel_problem(f, x, u, settings=reference_settings())[0]
                      for x, u in zip(X, U)]
    rows = list(zip(X, U))
    p = f.prefix
    loops = {"fixed": CLoop(X, U, p), "sched": CLoop(X, U, p + "sched_"),
             "fa": CLoop(X, U, p + "fa_"), "f32": CLoop(X, U, p + "f32_")}
    lines = {
        FIXED_LINE: lambda: loops["fixed"].round(c_passes),
        F32_LINE: lambda: loops["f32"].round(c_passes),
        SCHED_LINE: lambda: loops["sched"].round(c_passes),
        FA_LINE: lambda: loops["fa"].round(c_passes),
        "f.step (Python)": lambda: python_step_round(f, rows),
        "f.step_batch per row": lambda: batch_round(f, X, U, c_passes),
        CLARABEL_DEFAULT: lambda: clarabel_round(problems_default),
        CLARABEL_TIGHT: lambda: clarabel_round(problems_tight),
    }
    if bounded is not None:
        b = bounded.prefix
        problems_bounded = [clarabel_problem(bounded, x, u, settings=default_settings())[0]
                            for x, u in zip(X, U)]
        for line, build in zip(BOUNDED_LINES, (b, b + "sched_", b + "fa_")):
            loops[line] = CLoop(X, U, build)
            lines[line] = (lambda loop: lambda: loop.round(c_passes))(loops[line])
        lines[CLARABEL_BOUNDED] = lambda: clarabel_round(problems_bounded)
    names = list(lines)
    samples = {name: [] for name in names}
    order_rng = np.random.default_rng(seed)
    try:
        for _ in tqdm(range(rounds), desc="bench rounds", disable=not progress, leave=False):
            for k in order_rng.permutation(len(names)):
                samples[names[k]].append(lines[names[k]]())
    finally:
        for loop in loops.values():
            loop.close()
    return samples


def agreement(f, X, U, u_c, slack_c, active) -> tuple[list[tuple], np.ndarray]:
    """Per input (delta_dot, tau_dot, slack): max over the states of |answer - reference| /
    (|reference| + s_i), s_i = sqrt(w_delta / w_i) (1 rad/s, and each other input's scale in
    the units the QP is rescaled to; the tests' 1e-6 criterion), max |answer - reference|, the
    states over 1e-6, for Clarabel at its defaults (taken as it comes) and for the C step;
    and the scales s."""
    w = np.array([f.gains["w_delta"], f.gains["w_tau"], f.gains["w_eps"]])
    scale = np.sqrt(w[0] / w)
    ref, default, status, iters, iters_tight = [], [], [], [], []
    # a look-ahead step that recovers commands its policy, not the QP's answer (it still
    # reports the QP's slack): the C step's agreement is over the other states
    qp_rows = np.asarray(active) != ACTIVE_RECOVERY
    for x, u in zip(X, U):
        ref.append(np.append(*solve_clarabel(f, x, u)))
        u_d, slack_d, status_d, iters_d = solve_clarabel_default(f, x, u)
        default.append(np.append(u_d, slack_d))
        status.append(status_d)
        iters.append(iters_d)
        problem, _ = clarabel_problem(f, x, u)
        iters_tight.append(clarabel.DefaultSolver(*problem).solve().iterations)
    ref = np.array(ref)
    out = []
    blend = f.backup is not None and f.backup.get("law") == "blend"
    rows = [(CLARABEL_DEFAULT, np.array(default),
             f"statuses: {', '.join(f'{s} {status.count(s)}' for s in sorted(set(status)))}; "
             f"iterations median {statistics.median(iters):.0f}, max {max(iters)} (reference: "
             f"median {statistics.median(iters_tight):.0f}, max {max(iters_tight)})")]
    if not blend:  # the blend law solves no QP: tests/test_backup.py checks it against CasADi
        rows.append(("C step", np.column_stack([u_c, slack_c]),
                     f"over the {int(qp_rows.sum())} states it answers by the QP (the other "
                     f"{int((~qp_rows).sum())} command the recovery policy)"
                     if not qp_rows.all() else ""))
    for name, got, note in rows:
        err = np.abs(got - ref)
        if name == "C step":
            err[~qp_rows, :2] = 0.0
        rel = err / (np.abs(ref) + scale)
        out.append((name, rel.max(axis=0), err.max(axis=0), int((rel > 1e-6).any(axis=1).sum()),
                    note))
    return out, scale


def run(n: int = 2000, rounds: int = 61, c_passes: int = 10, fuzz: int = 50_000,
        seed: int = 7, progress: bool = False, m7: int = 100) -> dict[str, float]:
    """Time everything once and print it (``progress``: a bar over the rounds and the builds'
    counts); returns the medians in ns."""
    f, sched, bounded = SafetyFilter(), ScheduledFilter(), SafetyFilter.bounded()
    X, U = bench_states(f, n, seed)
    u_c, info = f.step_batch(X, U)
    _, info_s = sched.step_batch(X, U, SCHED_MU)
    t_start = time.perf_counter()
    samples = time_all(f, X, U, rounds, c_passes, bounded=bounded, progress=progress)
    t_timed = time.perf_counter() - t_start
    medians = {name: statistics.median(v) for name, v in samples.items()}
    ref_ns = medians[CLARABEL_DEFAULT]
    n_active, n_active_s = int((info["active"] != 0).sum()), int((info_s["active"] != 0).sum())
    n_recovery = int((info["active"] == ACTIVE_RECOVERY).sum())
    print(f"slipguard bench: filter {f.name!r} (variant {f.variant}). Every line on the same {n} "
          f"states (bench_states, seed {seed}):")
    print(f"  fixed filter (C step, f.step, step_batch, both Clarabel lines: the same QP): "
          f"{n_active} of {n} with the barrier active ({100 * n_active / n:.0f} %; of them "
          f"{n_recovery} commanding the recovery policy); statuses: "
          f"{_status_summary(info['status'])}")
    print(f"  one-step filter {bounded.name!r} (variant {bounded.variant}), its lines and "
          f"'{CLARABEL_BOUNDED}': the same states, its own QP")
    print(f"  scheduled filter at mu = {SCHED_MU}: {n_active_s} of {n} active "
          f"({100 * n_active_s / n:.0f} %); statuses: {_status_summary(info_s['status'])}")
    _say(f"{rounds} rounds, the lines interleaved in a shuffled order each round ({t_timed:.0f} s);"
         f" a round's figure is the mean per call over all {n} states (C loop and step_batch: "
         f"{c_passes} passes after an untimed one; f.step and Clarabel: one pass after a short "
         f"warm-up). Clarabel's figure is setup (DefaultSolver, which factors the KKT system) + "
         f"solve, its matrices built beforehand; the reference's polish is not included. "
         f"Median over the rounds, and the 25th-75th percentiles of the rounds:")
    print(f"{'what':<32}{'median':>10}{'p25 - p75':>22}{'Clarabel default / it':>24}")
    for name, values in samples.items():
        p25, p75 = np.percentile(values, [25, 75])
        spread = f"{_shown(p25)} - {_shown(p75)}"
        times = ref_ns / medians[name]
        ratio = "" if name == CLARABEL_DEFAULT else f"{times:.{0 if times >= 10 else 2}f}x"
        print(f"{name:<32}{_shown(medians[name]):>10}{spread:>22}{ratio:>24}")
    for label, (fixed_line, sched_line, fa_line) in (
            (f.variant, (FIXED_LINE, SCHED_LINE, FA_LINE)), ("one-step", BOUNDED_LINES)):
        print(f"{label}: scheduled / fixed C step {medians[sched_line] / medians[fixed_line]:.2f}"
              f" (target <= 1.5); friction-aware / scheduled C step "
              f"{medians[fa_line] / medians[sched_line]:.2f} (target <= 2)")
    print(f"{f.variant}: float / double C step {medians[F32_LINE] / medians[FIXED_LINE]:.3f} "
          f"(target <= 0.85; the instructions' ratio is below)")
    print(f"(friction-aware: estimator + scheduled filter, stateful, initialised once at mu0 = "
          f"{SCHED_MU}, one tick per call; the paper reports 38.7-40 us mean per solve; the "
          f"card's bound: 50 us)")

    rows, scale = agreement(f, X, U, u_c, info["slack"], info["active"])
    print()
    _say(f"agreement with the reference (Clarabel at tol {TOLERANCE:.0e}, polished on its active "
         f"set) on the same {n} states, per input: max |answer - reference| / (|reference| + s),"
         f" s = {scale[0]:g} rad/s, {scale[1]:.0f} N m/s, {scale[2]:g} (the tests' criterion, "
         f"1e-6); and max |answer - reference|:")
    print(f"{'answer':<28}{'delta_dot':>11}{'tau_dot':>11}{'slack':>11}{'states > 1e-6':>15}"
          f"{'max abs: delta_dot rad/s':>27}{'tau_dot N m/s':>15}{'slack':>11}")
    for name, rel, err, over, note in rows:
        print(f"{name:<28}{rel[0]:>11.1e}{rel[1]:>11.1e}{rel[2]:>11.1e}{over:>15}"
              f"{err[0]:>27.1e}{err[1]:>15.1e}{err[2]:>11.1e}")
        if note:
            print(f"  {name}: {note}")

    counted = print_costs(X, U, fuzz, progress=progress)
    if m7:
        print_m7_counts(X[:m7], U[:m7], counted)
    print(f"(bench: {time.perf_counter() - t_start:.0f} s after setup)")
    return medians


def print_costs(X, U, fuzz: int, fuzz_seed: int = 1, progress: bool = False) -> dict:
    """Instructions per step (callgrind) over the states and over the fuzz corpus, and stack per
    call, of each generated build; returns the counts by build (``costs.step_counts``'s, on the
    states and on the corpus)."""
    prefixes = sorted(p.name.removesuffix("filter.c") for p in GENERATED_DIR.glob("*filter.c"))
    corpus = costs.fuzz_corpus(fuzz, fuzz_seed) if fuzz else None

    def count(prefix):
        valid = costs.step_counts(prefix, X, U)
        bad = costs.step_counts(prefix, corpus[:, :5], corpus[:, 5:]) if fuzz else None
        return valid, bad

    with ThreadPoolExecutor(max_workers=2) as pool:  # callgrind counts, whatever the load
        counted = dict(zip(prefixes, tqdm(pool.map(count, prefixes), total=len(prefixes),
                                          desc="callgrind counts", disable=not progress,
                                          leave=False)))
    print()
    _say(f"deterministic cost per step, valgrind callgrind (instructions, libm included), on the "
         f"same {len(X)} states and on the first {fuzz} inputs of the C fuzz harness "
         f"(tests/c/fuzz.c as make ctest runs it, seed {fuzz_seed}: NaN, Inf, huge magnitudes, "
         f"subnormals, out-of-range states and requests; the scheduled build at mu = {SCHED_MU} "
         f"throughout: fuzz.c's own draws of mu are not in the corpus); "
         f"stack from gcc -fstack-usage:")
    print(f"{'build':<18}{'states: median':>15}{'worst':>7}{'worst/med':>10}"
          f"{'fuzz: worst':>12}{'/ states med':>13}{'status of the worst':>22}{'stack bytes':>13}")
    for prefix in prefixes:
        stack, _ = costs.step_stack_bound(prefix)
        # the estimator alone returns its own codes; the friction-aware filter the filter's
        codes = EstStatus if costs.build_record(prefix).get("kind") == "estimator" else Status
        valid, bad = counted[prefix]
        if valid is None:
            print(f"{prefix:<18}{'(no valgrind)':>15}{stack:>79}")
            continue
        counts, status = valid
        med = float(np.median(counts))
        line = f"{prefix:<18}{med:>15.0f}{counts.max():>7}{counts.max() / med:>10.2f}"
        if bad is not None:
            fz, fz_status = bad
            worst = int(np.argmax(fz))
            line += (f"{fz.max():>12}{fz.max() / med:>13.2f}"
                     f"{codes(int(fz_status[worst])).name:>22}")
        print(f"{line}{stack:>13}" if bad is not None else f"{line}{stack:>47}")
        if np.any(status != Status.OK):
            _say(f"  {prefix} on the states: {_status_summary(status, codes)}")
        if bad is not None:
            _say(f"  {prefix} fuzz statuses: {_status_summary(bad[1], codes)}")
    for family in ("slipguard_", "slipguard_bounded_"):
        fixed, sched = counted.get(family), counted.get(family + "sched_")
        fa, single = counted.get(family + "fa_"), counted.get(family + "f32_")
        if fixed and single and None not in (fixed[0], single[0]):
            goal = " (target <= 0.85)" if family == "slipguard_" else ""  # the look-ahead's
            print(f"{family}: float / double instructions (medians over the states) "
                  f"{np.median(single[0][0]) / np.median(fixed[0][0]):.3f}{goal}")
        if not (fixed and sched and fa) or None in (fixed[0], sched[0], fa[0]):
            continue
        print(f"{family}: scheduled / fixed instructions (medians over the states) "
              f"{np.median(sched[0][0]) / np.median(fixed[0][0]):.2f} (target <= 1.5); "
              f"friction-aware / scheduled {np.median(fa[0][0]) / np.median(sched[0][0]):.2f} "
              f"(target <= 2)")
        extra = costs.friction_aware_overhead(family, X[:200], U[:200])
        print(f"{family}: friction-aware step beyond its estimator's and its scheduled "
              f"filter's at the friction it used, per state (first {len(extra)}): median "
              f"{np.median(extra):.0f}, max {extra.max()} instructions (target <= 0)")
    print("(goals: the one-step filters <= 3000 instructions per step, the look-ahead "
          "<= 250 000; worst within 1.5x of the median over valid states; the friction-aware "
          "step <= 2x the scheduled one)")
    return counted


M7_BUILDS = ("slipguard_", "slipguard_f32_", "slipguard_sched_", "slipguard_fa_",
             "slipguard_bounded_")


def print_m7_counts(X, U, counted: dict, builds=M7_BUILDS) -> None:
    """The builds' instructions per step on a Cortex-M7 (``costs_arm``, under qemu-arm) on the
    rows of (X, U), beside x86's on the same rows (``counted``, from ``print_costs``, whose
    states begin with these rows)."""
    print()
    missing = costs_arm.missing_tools()
    if missing:
        _say(f"Cortex-M7 instructions per step: not counted, {', '.join(missing)} missing "
             f"(make cross installs the Debian toolchains and qemu-user)")
        return
    _say(f"instructions per step on a Cortex-M7 (Thumb-2, FPv5: -mcpu=cortex-m7, the double "
         f"builds with fpv5-d16 and the float one with fpv5-sp-d16, newlib's libm), counted "
         f"under qemu-arm one instruction at a time, on the first {len(X)} of the states, beside "
         f"x86's (callgrind, glibc's libm) on the same states; the statuses agree with x86's:")
    with ThreadPoolExecutor(max_workers=2) as pool:
        arm = dict(zip(builds, pool.map(lambda p: costs_arm.m7_step_counts(p, X, U), builds)))
    print(f"{'build':<18}{'M7: median':>12}{'worst':>9}{'x86: median':>13}{'M7 / x86':>10}")
    for prefix in builds:
        (m7_counts, m7_status), host = arm[prefix], counted[prefix][0]
        if host is None:
            continue
        x86, x86_status = host[0][:len(X)], host[1][:len(X)]
        if not np.array_equal(m7_status, x86_status):
            raise RuntimeError(f"{prefix}: the M7 build's statuses differ from x86's on "
                               f"{int(np.sum(m7_status != x86_status))} of {len(X)} states")
        med, med_x86 = float(np.median(m7_counts)), float(np.median(x86))
        print(f"{prefix:<18}{med:>12.0f}{m7_counts.max():>9}{med_x86:>13.0f}"
              f"{med / med_x86:>10.2f}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m slipguard.bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--states", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=61)
    parser.add_argument("--c-passes", type=int, default=10,
                        help="passes over the states per round of the C loop and step_batch")
    parser.add_argument("--fuzz", type=int, default=50_000,
                        help="fuzz-corpus inputs to count instructions over (0: none; make "
                             "ctest fuzzes 100000, about 1.5 min more here)")
    parser.add_argument("--m7-states", type=int, default=100,
                        help="states to count the Cortex-M7 instructions on under qemu-arm "
                             "(0: none; about 1 s a state for the look-ahead builds)")
    args = parser.parse_args(argv)
    run(args.states, args.rounds, args.c_passes, args.fuzz, progress=True, m7=args.m7_states)


if __name__ == "__main__":
    main()
