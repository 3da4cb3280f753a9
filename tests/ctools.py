"""Compile and inspect C from the tests: gcc with the strict flags, symbol tables via nm."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

STRICT_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion",
                "-Wshadow", "-Wdouble-promotion", "-O2", "-ffp-contract=off"]
# What the generated filter may call: libm only (sincos is gcc's fusion of sin and cos).
LIBM = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "fabs", "fmin", "fmax",
        "copysign", "sincos", "exp", "log", "pow", "hypot", "floor", "ceil", "tanh",
        "sinf", "cosf", "tanf", "atanf", "atan2f", "sqrtf", "fabsf", "fminf", "fmaxf",
        "copysignf", "sincosf", "expf", "logf", "powf"}


def compiler(name: str = "gcc") -> str:
    path = shutil.which(name)
    if path is None:
        pytest.skip(f"{name} not installed")
    return path


def compile_c(sources: list[Path], out: Path, include: list[Path], extra: list[str] = (),
              cc: str = "gcc", link: bool = True) -> Path:
    """Compile with the strict flags; fail the test with the compiler's output on error."""
    cmd = [compiler(cc), *STRICT_FLAGS, *extra, *(f"-I{d}" for d in include),
           *(str(s) for s in sources), "-o", str(out)]
    cmd += ["-lm"] if link else ["-c"]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        pytest.fail(f"{' '.join(cmd)}\n{result.stdout}{result.stderr}")
    return out


def symbols(obj: Path) -> tuple[set[str], set[str], list[tuple[str, str]]]:
    """(undefined, defined external, all (type, name)) symbols of an object file."""
    out = subprocess.run(["nm", str(obj)], capture_output=True, text=True, check=True).stdout
    undefined, external, everything = set(), set(), []
    for line in out.splitlines():
        parts = line.split()
        kind, name = parts[-2], parts[-1]
        everything.append((kind, name))
        if kind == "U":
            undefined.add(name)
        elif kind.isupper():
            external.add(name)
    return undefined, external, everything
