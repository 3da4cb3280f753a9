"""The generated C on 32-bit ARM: bare-metal objects for Cortex-M7 and Cortex-R5 (sizes, no
.data/.bss, static stack) and the ARM Linux build under qemu-arm against x86-64
(examples/ecu: make cross, make qemu; the rules are in examples/ecu/armcheck.py).

The toolchain checks are marked `cross`: the top-level `make cross` installs the toolchains
(Debian gcc-arm-none-eabi libnewlib-arm-none-eabi gcc-arm-linux-gnueabihf qemu-user, about
800 MB) and runs them; `make test` runs only the rules' own tests here. Without the toolchains
the checks are skipped, saying so."""
from __future__ import annotations

import importlib.util
import re
import shutil
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

ECU = Path(__file__).resolve().parents[1] / "examples" / "ecu"
TOOLS = ("arm-none-eabi-gcc", "arm-none-eabi-size", "arm-none-eabi-nm",
         "arm-linux-gnueabihf-gcc", "qemu-arm", "make")
MISSING = [t for t in TOOLS if shutil.which(t) is None]
_skip_without_tools = pytest.mark.skipif(
    bool(MISSING), reason=f"{', '.join(MISSING)} not installed: the 32-bit ARM cross-build and "
    "qemu checks are skipped (`make cross` installs the Debian toolchains and runs them)")


def needs_tools(test):
    """A check on the ARM toolchains: marked ``cross`` (the long tier, run by ``make cross``,
    not ``make test``) and skipped, saying so, where the toolchains are missing."""
    return pytest.mark.cross(_skip_without_tools(test))


def _armcheck():
    spec = importlib.util.spec_from_file_location("armcheck", ECU / "armcheck.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def build(tmp_path_factory):
    return tmp_path_factory.mktemp("cross") / "build"


@needs_tools
@pytest.mark.slow
def test_cross_objects_have_no_data_bss_and_a_static_stack(build):
    r = subprocess.run(["make", "-s", "-C", str(ECU), "cross", f"BUILD={build}"],
                       capture_output=True, text=True)
    print(r.stdout)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = [line.split() for line in r.stdout.splitlines() if line.startswith("cortex-")]
    targets = {(row[0], row[1]) for row in rows}
    # every committed build: the default vehicle file's (the look-ahead method), the one-step
    # filter's (slipguard_bounded_*), the paper's
    doubles = [f"slipguard_{f}filter" for f in ("", "sched_", "est_", "fa_", "bounded_",
                                                 "bounded_sched_", "bounded_est_",
                                                 "bounded_fa_", "paper_")]
    floats = [f"slipguard_{f}filter" for f in ("f32_", "f32_est_", "bounded_f32_",
                                                "bounded_f32_est_")]
    for t in ("cortex-m7-fpv5-d16", "cortex-r5-vfpv3-d16", "cortex-r52-fp-armv8"):
        for f in doubles:
            assert (t, f) in targets
    for t in ("cortex-m7-fpv5-sp-d16", "cortex-r5-vfpv3-d16", "cortex-r52-fp-armv8"):
        for f in floats:
            assert (t, f) in targets
    # stack bytes: the one-step filters within 2 KB; the estimators, the look-ahead method's
    # rollout (double, float, scheduled) and the friction-aware filters' step (which adds the
    # estimator's and the scheduled filter's steps it calls, hence above its own functions'
    # "any") within 16 KB
    small = ("slipguard_bounded_filter", "slipguard_bounded_sched_filter",
             "slipguard_bounded_f32_filter", "slipguard_paper_filter")
    for target, name, text, rodata, data, bss, step, any_call, *calls in rows:
        assert int(text) > 0 and int(data) == 0 and int(bss) == 0, (target, name)
        bound = 2048 if name in small else 16384
        assert 0 < int(step) <= bound and 0 < int(any_call) <= bound, (target, name)
        if not name.endswith("_fa_filter"):
            assert int(step) <= int(any_call), (target, name)
        assert not any(c.startswith(("malloc", "free", "printf", "__aeabi_d")) for c in calls
                       if "_f32_" in name), (target, name, calls)
    assert f"cross: {len(rows)} objects, all with .data = .bss = 0" in r.stdout
    # the float builds on a single-precision FPU: float libm only (and memcpy/memset, which
    # the compiler emits for struct copies), no software double
    for sp in (row for row in rows if row[0] == "cortex-m7-fpv5-sp-d16"):
        assert all(c.endswith("f") or c in ("memcpy", "memset") for c in sp[8:]), sp


@needs_tools
@pytest.mark.slow
def test_qemu_arm_matches_x86_64(build):
    r = subprocess.run(["make", "-s", "-C", str(ECU), "qemu", f"BUILD={build}"],
                       capture_output=True, text=True)
    print(r.stdout)
    assert r.returncode == 0, r.stdout + r.stderr
    lines = [line for line in r.stdout.splitlines() if line.startswith("qemu: ")]
    verdicts = [re.match(r"qemu: [^:]+: (ok|FAIL|info) ", line) for line in lines[:-1]]
    assert all(verdicts) and not any(v[1] == "FAIL" for v in verdicts)
    n = sum(v[1] == "ok" for v in verdicts)
    assert lines[-1] == f"qemu: {n} of {n} comparisons hold" and n >= 20
    # what must be there: the loop program, every build, the libm explanation, float vs double
    text = "\n".join(lines)
    assert "ecu_loop drive.csv, ARM vs x86-64: ok" in text
    ac = _armcheck()
    for b, (_, _, n) in ac.BUILDS.items():
        assert f"qemu: {b:13s} -gen {n}, ARM vs x86-64: ok" in text
        assert re.search(rf"qemu: {b} +-gen {n}, ARM vs x86-64 with glibc.cpu.hwcaps=-AVX2,-FMA: "
                         rf"ok  {n} rows, (\d+) of \1 reals bit-identical \(all\)", text)
        assert f"tests/c/golden.c on ARM, {ac.GOLDEN[b]}.csv: ok" in text
    for b in ("f32", "bounded_f32"):  # the float builds: the same bits on ARM
        assert re.search(rf"{b} +drive.csv, ARM vs x86-64: ok  4000 rows, (\d+) of \1 reals "
                         r"bit-identical \(all\)", text)
    assert "bounded_f32 vs bounded on ARM, -gen-valid 100000 (docs/verification.md's class): ok" in text
    assert f"f32 vs filter on ARM, -gen-valid {ac.N_VALID_BACKUP} (docs/verification.md's class): ok" in text


PROBE_C = r"""
__attribute__((noinline)) void probe(int n) {
  __asm__ volatile("1: subs %0, %0, #1\n\t nop\n\t bne 1b" : "+r"(n) :: "cc");
}
int main(void) { probe(10); probe(1000); return 0; }
"""


@needs_tools
def test_m7_counting_counts_a_loop_of_known_length_exactly(tmp_path):
    """The Cortex-M7 counting method (``slipguard.costs_arm``) on a loop of 3 instructions run
    n times and the return: 3 n + 1 instructions, to the instruction."""
    from slipguard import costs_arm
    if costs_arm.missing_tools():
        pytest.skip(f"{costs_arm.missing_tools()} missing")
    src, obj, exe = tmp_path / "probe.c", tmp_path / "probe.o", tmp_path / "probe"
    src.write_text(PROBE_C)
    subprocess.run([costs_arm.XCC, *costs_arm.M7_FLAGS, "-mfpu=fpv5-d16", "-c", str(src),
                    "-o", str(obj)], check=True)
    subprocess.run([costs_arm.LCC, "-static", "-Wl,--no-warn-mismatch", str(obj), "-o",
                    str(exe)], check=True, capture_output=True)
    counts, _ = costs_arm.traced_counts(exe, [], "probe")
    assert counts == [3 * 10 + 1, 3 * 1000 + 1]


@needs_tools
def test_m7_step_counts_give_the_hosts_statuses():
    """The default's and the one-step filter's builds compiled for the Cortex-M7 with newlib's
    libm return the statuses the Python extension returns, and their counts lie in the range
    the builds cost on x86 (the look-ahead 50 000-250 000 instructions, the one-step < 3000)."""
    from slipguard import SafetyFilter, costs_arm
    from slipguard.bench import bench_states
    if costs_arm.missing_tools():
        pytest.skip(f"{costs_arm.missing_tools()} missing")
    for prefix, f, bounds in (("slipguard_", SafetyFilter(), (50_000, 250_000)),
                              ("slipguard_bounded_", SafetyFilter.bounded(), (200, 3000))):
        X, U = bench_states(f, 6)
        counts, status = costs_arm.m7_step_counts(prefix, X, U)
        _, info = f.step_batch(X, U)
        assert np.array_equal(status, np.asarray(info["status"], dtype=int)), prefix
        assert np.all((counts > bounds[0]) & (counts < bounds[1])), (prefix, counts)


# ---- the comparison rules themselves (no toolchain needed) --------------------------------

def _line(u0: float, status: int = 0) -> str:
    return ",".join(f"{v!r}" for v in (u0, 1000.0, 0.1, 0.2, 0.3, 0.4, 1e-4, 0.0)) + \
        f",1,0,{status}\n"


def test_same_rule_counts_last_bits_and_integer_flips(tmp_path):
    ac = _armcheck()
    bits = struct.unpack("<q", struct.pack("<d", 0.5))[0]
    up = struct.unpack("<d", struct.pack("<q", bits + 1))[0]  # 0.5 and its last bit
    host, arm, flip = tmp_path / "h", tmp_path / "a", tmp_path / "f"
    host.write_text(_line(0.5) + _line(float("nan")))
    arm.write_text(_line(up) + _line(float("nan")))
    flip.write_text(_line(0.5, status=7) + _line(float("nan")))
    assert not ac.same("vectors", str(host), str(arm), 0.0)[0]  # one bit, rtol 0
    ok, text = ac.same("vectors", str(host), str(arm), 1e-12)
    assert ok and "15 of 16 reals bit-identical" in text
    assert ac.same("vectors", str(host), str(host), 0.0)[0]  # NaN matches NaN
    assert not ac.same("vectors", str(host), str(flip), 1.0)[0]  # statuses must be equal


def test_float_rule_is_the_readmes(tmp_path):
    ac = _armcheck()
    d, f = tmp_path / "d", tmp_path / "f"
    d.write_text("".join(_line(1.0) for _ in range(2000)))
    f.write_text(_line(1.03) + "".join(_line(1.0) for _ in range(1999)))  # one 3 % off
    assert not ac.float_vs_double(str(f), str(d))[0]
    f.write_text(_line(1.01) + "".join(_line(1.0) for _ in range(1999)))  # 1 %: 1 in 4000
    ok, text = ac.float_vs_double(str(f), str(d))
    assert ok and "worst relative |du| 0.01 " in text
    f.write_text("".join(_line(1.001) for _ in range(5)) +
                 "".join(_line(1.0) for _ in range(1995)))
    assert not ac.float_vs_double(str(f), str(d))[0]  # 99.9th percentile 1e-3 > 1e-4
    assert ac.float_vs_double(str(f), str(d), p999_rule=False)[0]


def test_diverged_rows_still_compare_the_command(tmp_path):
    """Below h = -1 (the backup's rollout diverged) h and its derivatives are not compared,
    the command and the integers still are; above it every real is."""
    ac = _armcheck()

    def line(u0, h, lfh, active=2):
        return ",".join(f"{v!r}" for v in (u0, 1000.0, h, lfh, 0.0, 0.4, 1e-4, 0.0)) + \
            f",{active},0,0\n"
    host, arm = tmp_path / "h", tmp_path / "a"
    host.write_text(line(0.5, -300.0, 1e40) + line(0.5, 0.3, 2.0, 1))
    arm.write_text(line(0.5, -90.0, -1e38) + line(0.5, 0.3, 2.0, 1))
    ok, text = ac.same("vectors", str(host), str(arm), 1e-10, diverged_below=-1.0)
    assert ok and "1 rows with h < -1 compared on u_out and the integers only" in text
    assert not ac.same("vectors", str(host), str(arm), 1e-10)[0]
    arm.write_text(line(0.5 + 1e-3, -90.0, -1e38) + line(0.5, 0.3, 2.0, 1))  # the command moved
    assert not ac.same("vectors", str(host), str(arm), 1e-10, diverged_below=-1.0)[0]
    arm.write_text(line(0.5, -90.0, -1e38, 1) + line(0.5, 0.3, 2.0, 1))  # a decision flipped
    assert not ac.same("vectors", str(host), str(arm), 1e-10, diverged_below=-1.0)[0]
    arm.write_text(line(0.5, -90.0, -1e38) + line(0.5, 0.3, 2.0 + 1e-8, 1))  # inside: lfh moved
    assert not ac.same("vectors", str(host), str(arm), 1e-10, diverged_below=-1.0)[0]
