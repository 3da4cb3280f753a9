#!/usr/bin/env python3
"""The 32-bit ARM checks of examples/ecu (make cross, make qemu). Python 3 standard library only.

  armcheck.py sizes --tools PREFIX DIR...      the size and stack table of make cross
  armcheck.py qemu --qemu Q --host D --arm D --drive F [--golden D]   make qemu
  armcheck.py same  KIND HOST ARM [--rtol R]   compare the same build on two machines
  armcheck.py float F32 DOUBLE                 compare the float build with the double build

KIND is ``vectors`` (the lines vectors.c prints) or ``ecu_loop`` (its commands.csv, a header
line first). ``same``: every integer output (active, clipped, status, schedule_status) must be
equal, and every real one equal bit for bit or, with --rtol R, within the golden vectors' rule
(tests/golden/golden_rule.py, imported from this checkout: ``|arm - host| <= R |host| + R SCALE``,
SCALE the column's natural unit); NaN matches NaN. ``float``: on the rows where both builds say OK, docs/verification.md's
float-vs-double rule: |u_f32 - u_double| / max(|u_double|, (1e-3 rad/s, 1 N m/s)) at most 2 %
worst case and 1e-4 at the 99.9th percentile, and both builds give the same status on every row.
``same`` and ``float`` print one line; every subcommand exits with 0 when its rules hold, 1 when
not, 2 on unusable input.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

# the golden vectors' rule and units, from this checkout's tests/golden (standard library only)
CHECKOUT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(CHECKOUT / "tests" / "golden"))
from golden_rule import (FILTER_REAL, RTOL, STEER_RATE, TORQUE, TORQUE_RATE,  # noqa: E402
                         UNIT, within)

# (name, scale) for a real column, (name, None) for an integer one; vectors.c prints a step's
# reals but the blend factor
COLUMNS = {
    "vectors": [c for c in FILTER_REAL if c[0] != "blend"]
               + [("active", None), ("clipped", None), ("status", None),
                  ("schedule_status", None)],
    "ecu_loop": [("t", UNIT), ("delta_dot", STEER_RATE), ("tau_dot", TORQUE_RATE),
                 ("delta_cmd", UNIT), ("tau_cmd", TORQUE), ("status", None), ("h", UNIT),
                 ("active", None)],
}
FLOAT_FLOOR = (1e-3, 1.0)  # rad/s, N m/s: tests/test_single_precision.py
FLOAT_WORST, FLOAT_P999 = 0.02, 1e-4
STATUS_COL = 10  # in a vectors line


def read(path: str, kind: str) -> list[list[float]]:
    with open(path) as fh:
        lines = fh.read().splitlines()
    if kind == "ecu_loop":
        lines = lines[1:]
    return [[float(v) for v in line.split(",")] for line in lines if line]


def bits(v: float) -> bytes:
    return struct.pack("<d", v)


def same(kind: str, host_path: str, arm_path: str, rtol: float,
         diverged_below: float | None = None) -> tuple[bool, str]:
    """The rule of ``armcheck.py same`` (module docstring). With ``diverged_below`` (vectors
    only): on a row whose host h is below it (the look-ahead method far outside its set, where the
    rollout diverges and its h_b and Lie derivatives, up to 1e20, move by orders of
    magnitude with a last-bit change) only the command (u_out) and the integers are held to
    the rule; such rows are counted in the text."""
    host, arm = read(host_path, kind), read(arm_path, kind)
    if len(host) != len(arm) or not host:
        return False, f"{len(host)} rows on the host, {len(arm)} on ARM"
    cols = COLUMNS[kind]
    n_real = identical = int_off = off = diverged = 0
    worst, worst_col = 0.0, ""
    for h_row, a_row in zip(host, arm):
        if len(h_row) != len(a_row):
            return False, "rows of different lengths"
        far = diverged_below is not None and h_row[2] < diverged_below
        diverged += far
        for (name, scale), h, a in zip(cols, h_row, a_row):
            if scale is None:
                int_off += h != a
                continue
            n_real += 1
            if bits(h) == bits(a) or (math.isnan(h) and math.isnan(a)):
                identical += 1
                continue
            if far and not name.startswith("u_out"):
                continue
            if math.isinf(h) or math.isinf(a) or math.isnan(h) or math.isnan(a):
                off += 1
                continue
            err = abs(a - h) / (abs(h) + scale)  # reported; the verdict is the rule's
            if err > worst:
                worst, worst_col = err, name
            off += not within(a, h, scale, rtol)
    ok = int_off == 0 and off == 0
    text = (f"{len(host)} rows, {identical} of {n_real} reals bit-identical"
            + (" (all)" if identical == n_real else
               f", worst |d|/(|host|+scale) {worst:.3g} ({worst_col}), {off} beyond rtol {rtol:g}")
            + f", {int_off} integer outputs differ"
            + (f"; {diverged} rows with h < {diverged_below:g} compared on u_out and the "
               "integers only" if diverged_below is not None else ""))
    return ok, text


def quantile(values: list[float], q: float) -> float:
    """numpy's default (linear) quantile."""
    s = sorted(values)
    pos = q * (len(s) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (pos - lo)


def float_vs_double(f32_path: str, double_path: str, p999_rule: bool = True) -> tuple[bool, str]:
    f32, dbl = read(f32_path, "vectors"), read(double_path, "vectors")
    if len(f32) != len(dbl) or not f32:
        return False, f"{len(f32)} float rows, {len(dbl)} double rows"
    status_off = sum(f[STATUS_COL] != d[STATUS_COL] for f, d in zip(f32, dbl))
    rel: list[float] = []
    absolute = [0.0, 0.0]
    for f, d in zip(f32, dbl):
        if f[STATUS_COL] == 0 and d[STATUS_COL] == 0:
            rel += [abs(f[k] - d[k]) / max(abs(d[k]), FLOAT_FLOOR[k]) for k in range(2)]
            absolute = [max(absolute[k], abs(f[k] - d[k])) for k in range(2)]
    if not rel:
        return False, "no row with status OK in both builds"
    worst, p999 = max(rel), quantile(rel, 0.999)
    ok = status_off == 0 and worst <= FLOAT_WORST and (p999 <= FLOAT_P999 or not p999_rule)
    return ok, (f"{len(f32)} rows ({len(rel) // 2} OK in both): worst relative |du| {worst:.3g} "
                f"(bound {FLOAT_WORST:g}), 99.9th percentile {p999:.3g} "
                + (f"(bound {FLOAT_P999:g})" if p999_rule else "(not a bound here)")
                + f", max |du| {absolute[0]:.2g} rad/s, {absolute[1]:.2g} N m/s, "
                f"{status_off} statuses differ")


# ---- make cross: sizes and stack ----------------------------------------------------------

def sections(tools: str, obj: Path) -> dict[str, int]:
    """Sizes as `<tools>size -A` prints them, summed per kind (.rodata.str1.4 is .rodata)."""
    out = subprocess.run([tools + "size", "-A", str(obj)], capture_output=True, text=True,
                         check=True).stdout
    sizes = {".text": 0, ".rodata": 0, ".data": 0, ".bss": 0}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0].startswith(".") and parts[1].isdigit():
            name, size = parts[0], int(parts[1])
            for kind in (".text", ".rodata", ".data", ".bss"):
                if name == kind or name.startswith(kind + "."):
                    sizes[kind] += size
            if name.startswith((".tdata", ".tbss")) or name == "COMMON":
                sizes[".data" if "data" in name else ".bss"] += size
    return sizes


def stack(ci: Path) -> tuple[dict[str, int], bool]:
    """Worst stack of each exported function of a -fcallgraph-info=su file: its own frame
    plus the worst chain of callees in the same file (calls out of it, libm, count 0), and
    whether any frame is dynamic."""
    frames: dict[str, int] = {}
    calls: dict[str, set[str]] = {}
    dynamic = False
    for line in ci.read_text().splitlines():
        node = re.match(r'node: \{ title: "([^"]+)" label: "[^"]*?(\d+) bytes \(([^)]*)\)', line)
        if node:
            frames[node[1]] = int(node[2])
            dynamic |= node[3] != "static"
        edge = re.match(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', line)
        if edge:
            calls.setdefault(edge[1], set()).add(edge[2])

    def worst(fn: str, seen: tuple[str, ...]) -> int:
        if fn in seen:
            raise ValueError(f"{ci}: recursion through {fn}: no static stack bound")
        return frames.get(fn, 0) + max((worst(c, seen + (fn,)) for c in calls.get(fn, ())),
                                       default=0)

    return {fn: worst(fn, ()) for fn in frames if ":" not in fn}, dynamic


def undefined(tools: str, obj: Path) -> list[str]:
    out = subprocess.run([tools + "nm", "-u", str(obj)], capture_output=True, text=True,
                         check=True).stdout
    return sorted(line.split()[-1] for line in out.splitlines() if line.strip())


# The entry point of each build whose stack is reported as "step", and the builds whose step a
# build calls in other objects (the friction-aware filter calls the estimator and the
# scheduled filter): their worst chains are added to its own.
ENTRY = {"est_filter": "est_step", "fa_filter": "fa_step"}


def links(name: str) -> tuple[str, ...]:
    """The objects whose steps a build calls: <family>fa_filter calls <family>est_filter's and
    <family>sched_filter's."""
    if name.endswith("_fa_filter"):
        family = name[: -len("fa_filter")]
        return (family + "est_filter", family + "sched_filter")
    return ()


def _step_stack(name: str, prefix: str, stacks: dict[str, int]) -> int:
    entry = next((prefix[: -len(k) + len("filter")] + v for k, v in ENTRY.items()
                  if name.endswith(k)), prefix + "filter_step")
    return stacks[entry]


def sizes_table(tools: str, dirs: list[str]) -> int:
    rows, failures = [], []
    for d in dirs:
        target = Path(d).name
        step_of: dict[str, int] = {}
        for obj in sorted(Path(d).glob("*.o")):
            stacks, _ = stack(obj.with_suffix(".ci"))
            step_of[obj.stem] = _step_stack(obj.stem, obj.stem[: -len("filter")], stacks)
        for obj in sorted(Path(d).glob("*.o")):
            name = obj.stem
            prefix = name[: -len("filter")]
            sec = sections(tools, obj)
            stacks, dynamic = stack(obj.with_suffix(".ci"))
            calls = undefined(tools, obj)
            soft = [c for c in calls if c.startswith("__aeabi_") or c.startswith("__")]
            if sec[".data"] or sec[".bss"]:
                failures.append(f"{target} {name}: .data {sec['.data']}, .bss {sec['.bss']}")
            if dynamic:
                failures.append(f"{target} {name}: a dynamic stack frame")
            if "sp-" in target and [c for c in calls if c.startswith("__aeabi_d")]:
                failures.append(f"{target} {name}: software double on a single-precision FPU")
            rows.append((target, name, sec[".text"], sec[".rodata"], sec[".data"], sec[".bss"],
                         step_of[name] + max((step_of[k] for k in links(name)
                                              if k in step_of), default=0),
                         max(stacks.values()),
                         " ".join(c for c in calls if c not in soft) +
                         (" + " + " ".join(soft) if soft else "")))
    head = ("target (-mcpu/-mfpu)", "filter", ".text", ".rodata", ".data", ".bss",
            "stack step", "stack any", "calls out")
    widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    for r in [head] + rows:
        print("  ".join(str(v).ljust(w) if i in (0, 1, 8) else str(v).rjust(w)
                        for i, (v, w) in enumerate(zip(r, widths))).rstrip())
    print("bytes as size -A prints them; .rodata: every .rodata.* section (.rodata.str1.4 is "
          "the build id and the status names); most floating-point constants are literal "
          "pools in .text (vldr [pc]) or immediates. stack: the frames (-fstack-usage, "
          "-fcallgraph-info=su) along the worst call chain from <prefix>filter_step (step; "
          "est_step for the estimator, fa_step for the friction-aware filter, plus the worst "
          "of the estimator's and the scheduled filter's steps it calls) and from any exported "
          "function of the object (any), without libm's own. calls out: what the "
          "integrator's libm and libc must provide.")
    for f in failures:
        print("FAIL " + f)
    print(f"cross: {len(rows)} objects, " +
          ("all with .data = .bss = 0 and static stack" if not failures else
           f"{len(failures)} failures"))
    return 1 if failures else 0


# ---- make qemu: host against ARM ------------------------------------------------------------

RTOL_DOUBLE = RTOL["double"]  # the golden vectors' double rule; seen: <= 4e-14 (x86-64 glibc's FMA paths)
RTOL_FLOAT = RTOL["float"]    # the golden vectors' float rule; seen: bit-identical
# The look-ahead method's scheduled build (its rollout at the row's mu, mu beyond the
# fitted range held at its edge) carries the host libm's last-bit differences further: seen on
# -gen 20000, where h_b > -1 (in or near the set), 3.6e-12 (L_f h_b; relative, plus the
# column's unit); further out the rollout diverges (h_b down to -1e3, its derivatives up to
# 1e20) and those values move by up to 2e8 relative. There every status, flag and command is
# still equal, and without the FMA paths every value is bit-identical.
RTOL_BACKUP = 1e-10
H_DIVERGED = -1.0
# The estimator's and the friction-aware filter's golden files are one stateful sequence: the
# EKF carries each step's last-bit libm difference (x86-64 glibc's FMA paths) into the next, so
# across platforms the double ones are compared at this tolerance (seen: <= ~1e-10 relative,
# statuses equal; the float ones keep their files' 1e-5, seen: bit-identical)
RTOL_STATEFUL = 1e-8
# ... but the published cars' friction-aware builds at this: the cars' rollouts have
# ill-conditioned derivatives on a share of drift states (the Ford Escort's: a 1e-12 relative
# change of the state moves L_f h_b by more than 1e-6 relative on 23-44 of 300 random drift
# states at mu 0.3-1.0, with the body-frame stages as with the (beta, V) ones before them;
# MARTY's on none), and the EKF's last-bit difference lands on one now and then (seen: the
# Escort's row 96, V 7.7 m/s, h_b 0.38, L_f h_b 9.6e-8 relative, commands and integers equal)
RTOL_CAR_STATEFUL = 1e-6
# The published cars' fixed look-ahead builds: their golden rows from below V_SLOW (a rollout
# that slow is outside RK4's stability for its steering modes, docs/limitations.md, and its
# derivatives are ill-conditioned: seen, 2 of the Escort's 333 rows, at 2.2 and 2.4 m/s, with
# L_f h_b near -6e5, moved by up to 2e-6 relative, commands and integers equal) and those where
# the rollout diverged (h < H_DIVERGED) are compared on the commands and the integers only
V_SLOW = 4.3
# vectors.c's builds: the default vehicle file's (the look-ahead method, ~1.4 ms a step under
# qemu-arm: fewer generated inputs), the one-step filter's, the paper's; (tolerance against
# x86-64, the h below which only the command and the integers are compared, inputs generated)
N_GEN, N_GEN_BACKUP, N_VALID, N_VALID_BACKUP = 20000, 4000, 100000, 5000
CAR_FIXED_RULE = (RTOL_DOUBLE, H_DIVERGED, V_SLOW)
BUILDS = {"filter": (RTOL_DOUBLE, None, N_GEN_BACKUP),
          "f32": (RTOL_FLOAT, None, N_GEN_BACKUP),
          "sched": (RTOL_BACKUP, H_DIVERGED, N_GEN_BACKUP),
          "bounded": (RTOL_DOUBLE, None, N_GEN), "bounded_f32": (RTOL_FLOAT, None, N_GEN),
          "bounded_sched": (RTOL_DOUBLE, None, N_GEN), "paper": (RTOL_DOUBLE, None, N_GEN)}
GOLDEN = {b: "slipguard_filter" if b == "filter" else f"slipguard_{b}_filter" for b in BUILDS}
# float against double under docs/verification.md's rule, each pair on its own number of valid states
# (the backup's: seen on 20000, worst relative |du| 6.8e-4, 99.9th percentile 1.7e-5)
FLOAT_PAIRS = (("bounded_f32", "bounded", N_VALID, N_GEN), ("f32", "filter", N_VALID_BACKUP, None))
# x86-64 glibc picks FMA/AVX2 builds of sin, cos, tan, atan2, exp... at run time; off, the host
# runs the same generic libm code as ARM glibc
NO_FMA = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"}


def golden_rule_args(name: str) -> tuple:
    """The golden program's RTOL [H_BELOW [V_BELOW]] for build ``name`` on ARM against the
    files written on x86-64, from its record (generated/NAME.json; the simulated cars have
    none: the files' own rule): the double stateful builds (estimators, friction-aware filters)
    at RTOL_STATEFUL, the published cars' friction-aware look-ahead builds at
    RTOL_CAR_STATEFUL; the look-ahead scheduled builds by the default's -gen rule (RTOL_BACKUP,
    commands and integers only where h < H_DIVERGED); the published cars' fixed look-ahead
    builds (vehicles/cars/) by CAR_FIXED_RULE; every other build by its file's rule."""
    path = CHECKOUT / "generated" / f"{name}.json"
    if not path.exists():
        return ()
    rec = json.loads(path.read_text())
    if rec.get("kind") in ("estimator", "friction_aware"):
        if rec["real"] != "double":
            return ()
        car_look_ahead = (rec["kind"] == "friction_aware" and rec.get("variant") == "backup"
                          and rec["vehicle_file"].startswith("vehicles/cars/"))
        return (RTOL_CAR_STATEFUL if car_look_ahead else RTOL_STATEFUL,)
    if rec.get("variant") != "backup" or rec["real"] != "double":
        return ()
    if rec["scheduled"]:
        return BUILDS["sched"][:2]
    return CAR_FIXED_RULE if rec["vehicle_file"].startswith("vehicles/cars/") else ()


def qemu_checks(qemu: str, host: Path, arm: Path, drive: Path, golden: Path | None) -> int:
    """Every run is started first (one per core: the look-ahead builds cost ~1.4 ms a step under
    qemu-arm), then each comparison is made and printed in order."""
    tmp = Path(tempfile.mkdtemp(prefix="armcheck-"))
    results: list[bool] = []
    pool = ThreadPoolExecutor(max_workers=os.cpu_count() or 2)
    runs: dict = {}

    def run(where: str, prog: str, args: list[str], out: Path, env: dict | None = None) -> int:
        cmd = ([qemu, str(arm / prog)] if where == "arm" else [str(host / prog)]) + args
        with open(out, "w") as fh:
            r = subprocess.run(cmd, stdout=fh, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, **(env or {})})
        if r.returncode not in (0, 1):
            raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}: {r.stderr.strip()}")
        return r.returncode

    def started(where: str, prog: str, args: list[str], env: dict | None = None):
        """The run's (future return code, output file), started once per distinct run."""
        key = (where, prog, tuple(args), tuple(sorted((env or {}).items())))
        if key not in runs:
            out = tmp / f"{where}-{prog}-{len(runs)}.txt"
            runs[key] = (pool.submit(run, where, prog, args, out, env), out)
        return runs[key]

    def vectors(where: str, args: list[str], env: dict | None = None) -> str:
        future, out = started(where, "vectors", args, env)
        future.result()
        return str(out)

    def report(label: str, ok: bool, text: str, counts: bool = True) -> None:
        if counts:
            results.append(ok)
        verdict = ("ok  " if ok else "FAIL ") if counts else "info "
        print(f"qemu: {label}: {verdict}{text}", flush=True)

    # the plan: every comparison below as (label, arguments), so that all runs start at once
    def gen_sets(build: str) -> list[tuple[str, list[str]]]:
        n = BUILDS[build][2]
        sets = [(f"-gen {n}", [build, "-gen", str(n)])]
        vec = golden / f"{GOLDEN[build]}.csv" if golden else None
        if vec is not None and vec.exists():
            sets.append((f"golden {vec.name}", [build, str(vec)]))
        sets.append((drive.name, ["-skip", "1", build, str(drive)]))
        return sets

    def float_sets(f32: str, dbl: str, n_valid: int, n_gen: int | None):
        sets = [(f"-gen-valid {n_valid}", [], ["-gen-valid", str(n_valid)], True),
                (drive.name, ["-skip", "1"], [str(drive)], True)]
        if n_gen:
            sets.append((f"-gen {n_gen} (also beyond the range)", [], ["-gen", str(n_gen)],
                         False))
        return [(label, opts + [f32] + args, opts + ["-f32in", dbl] + args, counts)
                for label, opts, args, counts in sets]

    golden_files = (sorted(golden.glob("*.csv")) if golden is not None
                    and (arm / "golden").exists() else [])
    golden_rtol = {vec: [repr(v) for v in golden_rule_args(vec.stem)] for vec in golden_files}
    # start everything, the slowest (the look-ahead builds on ARM) first
    for f32, dbl, n_valid, n_gen in reversed(FLOAT_PAIRS):
        for _, a32, adbl, _ in float_sets(f32, dbl, n_valid, n_gen):
            started("arm", "vectors", a32)
            started("arm", "vectors", adbl)
    for build in BUILDS:
        for _, args in gen_sets(build):
            started("arm", "vectors", args)
            started("host", "vectors", args)
        started("host", "vectors", gen_sets(build)[0][1], NO_FMA)
    for vec in golden_files:
        started("arm", "golden", [str(vec), *golden_rtol[vec]])
    outs = {w: tmp / f"{w}-commands.csv" for w in ("host", "arm")}
    loops = {w: started(w, "ecu_loop", [str(drive), str(outs[w])]) for w in ("host", "arm")}

    # the loop program on the drive log
    said = {w: (loops[w][0].result(), loops[w][1].read_text().strip()) for w in loops}
    ok, text = same("ecu_loop", str(outs["host"]), str(outs["arm"]), RTOL_DOUBLE)
    ok &= said["host"] == said["arm"] == (0, said["host"][1])
    report(f"ecu_loop {drive.name}, ARM vs x86-64", ok,
           text + f"; both say \"{said['arm'][1]}\", exit {said['arm'][0]}"
           if said["host"] == said["arm"] else text + f"; host {said['host']}, ARM {said['arm']}")
    # every build on generated inputs, on the golden vectors' inputs, on the drive log
    for build, (rtol, below, _) in BUILDS.items():
        for label, args in gen_sets(build):
            ok, text = same("vectors", vectors("host", args), vectors("arm", args), rtol, below)
            report(f"{build:13s} {label}, ARM vs x86-64", ok, text)
    # the reason for the double builds' last bits: without glibc's FMA paths, bit for bit
    for build in BUILDS:
        args = gen_sets(build)[0][1]
        ok, text = same("vectors", vectors("host", args, NO_FMA), vectors("arm", args), 0.0)
        report(f"{build:13s} -gen {BUILDS[build][2]}, ARM vs x86-64 with "
               f"{NO_FMA['GLIBC_TUNABLES']}", ok, text)
    # the golden vectors' own rule, on the ARM
    for vec in golden_files:
        future, out = started("arm", "golden", [str(vec), *golden_rtol[vec]])
        rc = future.result()
        report(f"tests/c/golden.c on ARM, {vec.name}", rc == 0,
               out.read_text().strip().splitlines()[-1])
    # float against double on the ARM, on the same (float-rounded) inputs (the bounds are
    # stated over random valid states, -gen-valid; on the drive log, whose barrier is active
    # on most ticks, the worst-case bound only; -gen is shown)
    for f32, dbl, n_valid, n_gen in FLOAT_PAIRS:
        for label, a32, adbl, counts in float_sets(f32, dbl, n_valid, n_gen):
            valid = label.startswith("-gen-valid")
            ok, text = float_vs_double(vectors("arm", a32), vectors("arm", adbl),
                                       p999_rule=valid or not counts)
            report(f"{f32} vs {dbl} on ARM, {label}" + (" (docs/verification.md's class)" if valid else ""),
                   ok, text, counts)
    pool.shutdown()
    print(f"qemu: {sum(results)} of {len(results)} comparisons hold"
          + ("" if all(results) else ": FAIL"))
    if all(results):
        shutil.rmtree(tmp)
    else:
        print(f"qemu: the outputs are in {tmp}")
    return 0 if all(results) else 1


def main(argv: list[str]) -> int:
    try:
        if argv[:1] == ["sizes"]:
            p = argparse.ArgumentParser(prog="armcheck.py sizes")
            p.add_argument("--tools", default="arm-none-eabi-")
            p.add_argument("dirs", nargs="+")
            a = p.parse_args(argv[1:])
            return sizes_table(a.tools, a.dirs)
        if argv[:1] == ["qemu"]:
            p = argparse.ArgumentParser(prog="armcheck.py qemu")
            p.add_argument("--qemu", default="qemu-arm")
            p.add_argument("--host", type=Path, required=True)
            p.add_argument("--arm", type=Path, required=True)
            p.add_argument("--drive", type=Path, required=True)
            p.add_argument("--golden", type=Path)
            a = p.parse_args(argv[1:])
            return qemu_checks(a.qemu, a.host, a.arm, a.drive, a.golden)
        if argv[:1] == ["same"] and len(argv) in (4, 6):
            rtol = float(argv[5]) if len(argv) == 6 and argv[4] == "--rtol" else 0.0
            ok, text = same(argv[1], argv[2], argv[3], rtol)
        elif argv[:1] == ["float"] and len(argv) == 3:
            ok, text = float_vs_double(argv[1], argv[2])
        else:
            print(__doc__.split("\n\n")[1], file=sys.stderr)
            return 2
    except (OSError, ValueError, KeyError, RuntimeError, subprocess.CalledProcessError) as exc:
        print(f"armcheck.py: {exc}", file=sys.stderr)
        return 2
    print(("ok  " if ok else "FAIL ") + text)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
