"""Instructions per step on a Cortex-M7, counted under qemu-arm (``make bench``'s ARM lines).

The build's C is compiled with the bare-metal toolchain for the Cortex-M7 (Thumb-2, ARMv7E-M,
``-mcpu=cortex-m7`` with its double-precision FPU ``fpv5-d16``; the float builds with the
single-precision ``fpv5-sp-d16``) and linked with newlib's libm for that core and FPU, the libm
a bare-metal M7 build uses. Only the harness around it (``tests/c/count_step.c``, which reads
the states with stdio) comes from the ARM Linux toolchain, static, so that qemu-arm's user mode
can run the program: ``--no-warn-mismatch`` lets the M-profile objects link into the A-profile
program, and a one-line ``__errno`` gives newlib's libm glibc's errno.

qemu-arm runs it one instruction per translation block (``-singlestep``) with every block's
execution logged (``-d exec,nochain``): one log line per executed instruction, naming the
function it lies in. A step's count is the lines from the first instruction of the build's
step function to the next one back in the harness's ``main``, callees and libm included, as
callgrind counts on x86 (``slipguard.costs``). ``tests/test_cross.py`` checks the method on a
loop of known length (exact) and the statuses against the host's.

Why not qemu's own Cortex-M7 model: qemu-arm 7.2's user mode aborts at load with ``-cpu
cortex-m7`` (an address-range assertion), so the program runs on qemu's default ARM CPU, which
executes the same Thumb-2 and FPv5 instructions. These are instruction counts, not cycles: the
M7's dual issue, its FPU's latencies and its memories decide the time.
"""
from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from .bindings.build_ffi import COMPILE_ARGS
from .costs import COUNT_C, build_sources, harness_defines, precision, step_name, SCHED_MU
from .vehicles.config import GENERATED_DIR

XCC = "arm-none-eabi-gcc"  # the bare-metal compiler of the filter (Debian gcc-arm-none-eabi)
LCC = "arm-linux-gnueabihf-gcc"  # the harness's (Debian gcc-arm-linux-gnueabihf)
QEMU = "qemu-arm"  # (Debian qemu-user)
TOOLS = (XCC, LCC, QEMU)
NEWLIB = Path("/usr/lib/arm-none-eabi/newlib/thumb")  # (Debian libnewlib-arm-none-eabi)
# the build flags of the committed builds (bindings/build_ffi.py), for the M7 and its FPUs;
# -fno-short-enums: the Linux harness's enum size (the bare-metal default is the short one)
M7_FLAGS = ["-std=c99", *COMPILE_ARGS, "-mcpu=cortex-m7", "-mthumb", "-mfloat-abi=hard",
            "-fno-short-enums"]
# by the build's real type: its FPU and newlib's multilib folder for that FPU
FPU = {"double": ("fpv5-d16", "v7e-m+dp"), "float": ("fpv5-sp-d16", "v7e-m+fp")}
ERRNO_C = "#include <errno.h>\nint *__errno(void) { return &errno; }\n"


def newlib_libm(multilib: str) -> Path:
    """newlib's hard-float libm for one of FPU's multilib folders."""
    return NEWLIB / multilib / "hard" / "libm.a"


def missing_tools() -> list[str]:
    """The ARM tools (and newlib's M7 libm) that are not installed; [] when counting can run."""
    missing = [t for t in TOOLS if shutil.which(t) is None]
    return missing + [str(newlib_libm(d)) for _, d in FPU.values() if not newlib_libm(d).is_file()]


def m7_harness(prefix: str, exe: Path, folder: Path = GENERATED_DIR) -> Path:
    """``tests/c/count_step.c`` for ``prefix`` with the build compiled for the Cortex-M7 (its
    FPU by the build's precision) and newlib's M7 libm, as ``exe`` (static, ARM Linux)."""
    fpu, libdir = FPU[precision(prefix, folder)]
    work = exe.parent
    objects = []
    for source in build_sources(prefix, folder):
        obj = work / f"{source.stem}.m7.o"
        subprocess.run([XCC, *M7_FLAGS, f"-mfpu={fpu}", f"-I{folder}", "-c", str(source),
                        "-o", str(obj)], check=True)
        objects.append(str(obj))
    errno_c = work / "newlib_errno.c"
    errno_c.write_text(ERRNO_C)
    subprocess.run([LCC, "-std=c99", "-O2", "-static", "-mfloat-abi=hard", "-mfpu=vfpv3-d16",
                    "-Wl,--no-warn-mismatch", f"-I{folder}", *harness_defines(prefix, folder),
                    str(COUNT_C), str(errno_c), *objects,
                    str(newlib_libm(libdir)), "-lm", "-o", str(exe)],
                   check=True, capture_output=True)
    return exe


def traced_counts(exe: Path, args: list[str], function: str,
                  caller: str = "main") -> tuple[list[int], str]:
    """Run ``exe args`` under qemu-arm, one instruction per block, and count the instructions
    of each call of ``function`` made from ``caller``: from its first instruction to the next
    one in ``caller`` (every instruction between, whatever function it lies in). Returns the
    counts in call order and the program's standard output."""
    with tempfile.TemporaryFile() as out:  # the statuses; the pipe carries only the log
        proc = subprocess.Popen([QEMU, "-singlestep", "-d", "exec,nochain", str(exe), *args],
                                stdout=out, stderr=subprocess.PIPE)
        counts, inside, n = [], False, 0
        start, back = f" {function}\n".encode(), f" {caller}\n".encode()
        for line in proc.stderr:  # "Trace 0: <host> [<cs>/<pc>/<flags>/<cflags>] <function>"
            if not line.startswith(b"Trace"):
                continue
            if inside:
                if line.endswith(back):
                    counts.append(n)
                    inside = False
                else:
                    n += 1
            elif line.endswith(start):
                inside, n = True, 1
        if proc.wait() != 0:
            raise RuntimeError(f"{exe.name} under {QEMU} exited with {proc.returncode}")
        out.seek(0)
        stdout = out.read().decode()
    return counts, stdout


def m7_step_counts(prefix: str, X: np.ndarray, U: np.ndarray, mu: np.ndarray | float = SCHED_MU,
                   folder: Path = GENERATED_DIR) -> tuple[np.ndarray, np.ndarray] | None:
    """(instructions, status) of each step of ``prefix`` on the rows of (X, U) on the Cortex-M7
    (a scheduled build at friction mu; a stateful one initialised at the first row and ticked
    once per row, as ``slipguard.costs.step_counts``); None where the tools are missing."""
    if missing_tools():
        return None
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        exe = m7_harness(prefix, tmp / "count_step_m7", folder)
        data = tmp / "states.bin"
        np.column_stack([X, U, np.broadcast_to(mu, len(X))]).astype(np.float64).tofile(data)
        counts, stdout = traced_counts(exe, [str(data)], step_name(prefix, folder))
    status = [int(v) for v in stdout.split()]
    if len(counts) != len(X) or len(status) != len(X):
        raise RuntimeError(f"{len(counts)} counted calls ({len(status)} statuses) for "
                           f"{len(X)} states")
    return np.array(counts), np.array(status, dtype=int)
