"""Deterministic costs of the generated C: instructions per step (callgrind) and stack per call.

Instruction counts come from valgrind's callgrind, which counts instructions rather than time,
so they repeat exactly for the same binary and inputs whatever else the machine is doing. Each
call of ``<prefix>filter_step`` is dumped on its own (``--dump-after``), libm included, with
symbols bound at load (``LD_BIND_NOW``) so that the first call does not pay for lazy binding.
Stack use comes from gcc's ``-fstack-usage`` for every function of the generated file.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from .bindings.build_ffi import COMPILE_ARGS
from .config import GENERATED_DIR, REPO_ROOT

COUNT_C = REPO_ROOT / "tests" / "c" / "count_step.c"


def instructions_per_step(prefix: str, X: np.ndarray, U: np.ndarray) -> np.ndarray | None:
    """Instructions of each ``<prefix>filter_step`` call on the rows of (X, U); None without
    valgrind."""
    if shutil.which("valgrind") is None:
        return None
    source = GENERATED_DIR / f"{prefix}filter.c"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        exe = tmp / "count_step"
        subprocess.run(["gcc", *COMPILE_ARGS, f"-I{GENERATED_DIR}",
                        f'-DSG_HEADER="{prefix}filter.h"', f"-DSG_PREFIX={prefix}",
                        *(["-DSG_SCHEDULED"] if prefix.endswith("sched_") else []),
                        str(COUNT_C), str(source), "-lm", "-o", str(exe)], check=True)
        data = tmp / "states.bin"
        np.column_stack([X, U]).astype(np.float64).tofile(data)
        out = tmp / "cg.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                        f"--toggle-collect={prefix}filter_step",
                        f"--dump-after={prefix}filter_step", str(exe), str(data)],
                       check=True, capture_output=True, env={**os.environ, "LD_BIND_NOW": "1"})
        counts = {}
        for dump in tmp.glob("cg.out.*"):
            match = re.search(r"^totals:\s+(\d+)", dump.read_text(), re.M)
            counts[int(dump.suffix[1:])] = int(match.group(1))
    if len(counts) != len(X):
        raise RuntimeError(f"callgrind dumped {len(counts)} calls for {len(X)} states")
    return np.array([counts[k] for k in sorted(counts)])


def stack_usage(prefix: str) -> dict[str, int]:
    """Bytes of stack per function of ``<prefix>filter.c`` at the build flags (gcc)."""
    source = GENERATED_DIR / f"{prefix}filter.c"
    with tempfile.TemporaryDirectory() as tmp:
        obj = Path(tmp) / "filter.o"
        subprocess.run(["gcc", *COMPILE_ARGS, "-fstack-usage", f"-I{GENERATED_DIR}", "-c",
                        str(source), "-o", str(obj)], check=True)
        lines = obj.with_suffix(".su").read_text().splitlines()
    usage = {}
    for line in lines:
        where, size, _kind = line.split("\t")
        usage[where.rsplit(":", 1)[-1]] = int(size)
    return usage


# Functions filter_step may call, in any nesting; those gcc inlined do not appear at all.
_STEP_CALLEES = ("check_state", "sanitize_request", "eval_terms", "solve_qp", "qp_phi", "clip",
                 "clear_info")


def step_stack_bound(prefix: str) -> tuple[int, dict[str, int]]:
    """An upper bound on the stack of one ``filter_step`` call: its frame plus the frames of
    every function it may call, as if all were live at once (libm excluded); and all frames."""
    usage = stack_usage(prefix)
    callees = sum(size for name, size in usage.items()
                  if any(name.split(".")[0] == prefix + c for c in _STEP_CALLEES))
    return usage[f"{prefix}filter_step"] + callees, usage
