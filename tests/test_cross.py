"""The generated C on 32-bit ARM: bare-metal objects for Cortex-M7 and Cortex-R5 (sizes, no
.data/.bss, static stack) and the ARM Linux build under qemu-arm against x86-64
(examples/ecu: make cross, make qemu; the rules are in examples/ecu/armcheck.py).

Skipped, saying so, when the toolchains are not installed: the top-level `make cross` installs
them (Debian gcc-arm-none-eabi libnewlib-arm-none-eabi gcc-arm-linux-gnueabihf qemu-user,
about 800 MB) and runs both targets."""
from __future__ import annotations

import importlib.util
import re
import shutil
import struct
import subprocess
from pathlib import Path

import pytest

ECU = Path(__file__).resolve().parents[1] / "examples" / "ecu"
TOOLS = ("arm-none-eabi-gcc", "arm-none-eabi-size", "arm-none-eabi-nm",
         "arm-linux-gnueabihf-gcc", "qemu-arm", "make")
MISSING = [t for t in TOOLS if shutil.which(t) is None]
needs_tools = pytest.mark.skipif(
    bool(MISSING), reason=f"{', '.join(MISSING)} not installed: the 32-bit ARM cross-build and "
    "qemu checks are skipped (`make cross` installs the Debian toolchains and runs them)")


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
    for t in ("cortex-m7-fpv5-d16", "cortex-r5-vfpv3-d16"):
        for f in ("slipguard_filter", "slipguard_paper_filter", "slipguard_sched_filter"):
            assert (t, f) in targets
    assert ("cortex-m7-fpv5-sp-d16", "slipguard_f32_filter") in targets
    assert ("cortex-r5-vfpv3-d16", "slipguard_f32_filter") in targets
    for t in ("cortex-m7-fpv5-d16", "cortex-r5-vfpv3-d16"):
        for f in ("slipguard_backup_filter", "slipguard_est_filter", "slipguard_fa_filter"):
            assert (t, f) in targets
    for target, name, text, rodata, data, bss, step, any_call, *calls in rows:
        assert int(text) > 0 and int(data) == 0 and int(bss) == 0, (target, name)
        # stack bytes: the fixed filters within 2 KB; the estimator, the backup rollout and
        # the friction-aware filter's step (which adds the estimator's and the scheduled
        # filter's steps it calls, hence above its own functions' "any") within 16 KB
        bound = 2048 if name in ("slipguard_filter", "slipguard_paper_filter",
                                 "slipguard_sched_filter", "slipguard_f32_filter") else 16384
        assert 0 < int(step) <= bound and 0 < int(any_call) <= bound, (target, name)
        if name != "slipguard_fa_filter":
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
    for b in ("filter", "f32   ", "paper ", "sched "):
        assert f"qemu: {b} -gen 20000, ARM vs x86-64: ok" in text
        assert re.search(rf"qemu: {b} -gen 20000, ARM vs x86-64 with glibc.cpu.hwcaps=-AVX2,-FMA: "
                         r"ok  20000 rows, (\d+) of \1 reals bit-identical \(all\)", text)
    assert re.search(r"f32    drive.csv, ARM vs x86-64: ok  4000 rows, (\d+) of \1 reals "
                     r"bit-identical \(all\)", text)
    assert "f32 vs double on ARM, -gen-valid 100000 (the README's class): ok" in text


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
