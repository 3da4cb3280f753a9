"""Deterministic costs of the generated C: instructions per step (callgrind) and stack per call.

Instruction counts come from valgrind's callgrind, which counts instructions rather than time,
so they repeat exactly for the same binary and inputs whatever else the machine is doing. Each
call of ``<prefix>filter_step`` is dumped on its own (``--dump-after``), libm included, with
symbols bound at load (``LD_BIND_NOW``) so that the first call does not pay for lazy binding.
``fuzz_corpus`` gives the inputs of the C fuzz harness (bad ones included) to count them over.
Stack use comes from gcc's ``-fstack-usage`` for every function of the generated file. Each
generated file is compiled once per process (``compiled``: the object serves the counts, the
stack and the timing harness alike).
The stateful builds (the estimator, ``kind`` "estimator", and the friction-aware filter,
"friction_aware", which links the builds its record's "links" names) are initialised once
(``<prefix>init`` at the first row's mu) and then stepped once per row with the tick increasing
by one; their step is ``<prefix>step``.
"""
from __future__ import annotations

import atexit
import hashlib
import json
import os
import re
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path

import numpy as np

from .bindings.build_ffi import COMPILE_ARGS
from .bindings.friction_aware import FrictionAwareFilter
from .vehicles.config import GENERATED_DIR, REPO_ROOT

FUZZ_DIR = REPO_ROOT / "tests" / "c"  # fuzz.c, whose generator fuzz_corpus draws with
COUNT_C = FUZZ_DIR / "count_step.c"
SCHED_MU = 0.3  # the friction a scheduled build is counted at unless the rows carry their own


def build_record(prefix: str, folder: Path = GENERATED_DIR) -> dict:
    """The generated build's JSON record (``<folder>/<prefix>filter.json``, generated/ by
    default)."""
    return json.loads((folder / f"{prefix}filter.json").read_text())


def precision(prefix: str, folder: Path = GENERATED_DIR) -> str:
    """"float" or "double": the build's real type (its record's "real")."""
    return "float" if build_record(prefix, folder).get("real") == "float" else "double"


def step_name(prefix: str, folder: Path = GENERATED_DIR) -> str:
    """The per-period function of a build: ``<prefix>step`` for the stateful builds."""
    stateful = build_record(prefix, folder).get("kind") in ("estimator", "friction_aware")
    return prefix + ("step" if stateful else "filter_step")


def harness_defines(prefix: str, folder: Path = GENERATED_DIR) -> list[str]:
    """The defines a harness (count_step.c, bench_step.c) needs for a build: its header and
    prefix, and its kind's call (-DSG_SCHEDULED, -DSG_FA, -DSG_EST)."""
    record = build_record(prefix, folder)
    kind = {"estimator": ["-DSG_EST"], "friction_aware": ["-DSG_FA"]}.get(
        record.get("kind"), ["-DSG_SCHEDULED"] if prefix.endswith("sched_") else [])
    return [f'-DSG_HEADER="{prefix}filter.h"', f"-DSG_PREFIX={prefix}", *kind]


def build_sources(prefix: str, folder: Path = GENERATED_DIR) -> list[Path]:
    """The build's C file and those of the builds it links (its record's "links")."""
    links = build_record(prefix, folder).get("links", [])
    return [folder / f"{p}filter.c" for p in (prefix, *links)]


def harness_args(prefix: str, folder: Path = GENERATED_DIR) -> list[str]:
    """The defines and C sources a harness needs for a build, for one gcc command."""
    return [*harness_defines(prefix, folder), *(str(s) for s in build_sources(prefix, folder))]


_OBJECTS: dict[tuple[str, str], Path] = {}
_OBJECT_LOCKS: dict[tuple[str, str], threading.Lock] = {}
_GUARD = threading.Lock()
_OBJECT_DIR: list[Path] = []  # this process's folder of objects, made at the first compile


def compiled(source: Path) -> Path:
    """``source`` compiled (-c) at the build flags with gcc's -fstack-usage, once per process:
    the object, its ``.su`` beside it. Keyed by the file's path and the bytes of it and of every
    header beside it (those it may include), so a regenerated file is compiled again; safe from
    several threads (the bench counts on two)."""
    digest = hashlib.sha256(source.read_bytes())
    for header in sorted(source.parent.glob("*.h")):
        digest.update(header.name.encode() + header.read_bytes())
    key = (str(source.resolve()), digest.hexdigest())
    with _GUARD:
        lock = _OBJECT_LOCKS.setdefault(key, threading.Lock())
        if not _OBJECT_DIR:
            _OBJECT_DIR.append(Path(tempfile.mkdtemp(prefix="slipguard-objects-")))
            atexit.register(shutil.rmtree, _OBJECT_DIR[0], True)
    with lock:
        if key not in _OBJECTS:
            obj = _OBJECT_DIR[0] / f"{key[1][:16]}-{source.stem}.o"
            subprocess.run(["gcc", *COMPILE_ARGS, "-fstack-usage", f"-I{source.parent}", "-c",
                            str(source), "-o", str(obj)], check=True)
            _OBJECTS[key] = obj
        return _OBJECTS[key]


def harness(harness_c: Path, prefix: str, exe: Path, folder: Path = GENERATED_DIR) -> Path:
    """The harness ``harness_c`` (count_step.c, bench_step.c) built for ``prefix`` as ``exe``,
    linked with the build's objects (``compiled``)."""
    objects = [str(compiled(s)) for s in build_sources(prefix, folder)]
    subprocess.run(["gcc", *COMPILE_ARGS, f"-I{folder}", *harness_defines(prefix, folder),
                    str(harness_c), *objects, "-lm", "-o", str(exe)], check=True)
    return exe


def fuzz_corpus(n: int, seed: int = 1) -> np.ndarray:
    """The first n inputs (rows of x[5], u_des[2]) that ``tests/c/fuzz.c`` checks when run as
    ``fuzz N SEED`` (make ctest runs it with seed 1), drawn by fuzz.c's own generator: NaN,
    +-Inf, signed zeros, subnormals, huge magnitudes, states and requests beyond every limit,
    mixed with plausible values. (fuzz.c's friction draws for the scheduled build come from a
    stream of their own and are not part of it.)"""
    with tempfile.TemporaryDirectory() as tmp:
        exe, data = Path(tmp) / "fuzz_corpus", Path(tmp) / "corpus.bin"
        # fuzz.c's builds (the one-step filter's double and float ones), which it links
        fuzzed = [str(GENERATED_DIR / f"slipguard_bounded_{b}filter.c") for b in ("", "f32_")]
        subprocess.run(["gcc", *COMPILE_ARGS, "-DSG_FUZZ_CORPUS", f"-I{GENERATED_DIR}",
                        f"-I{FUZZ_DIR}", str(COUNT_C), *fuzzed, "-lm", "-o", str(exe)],
                       check=True)
        subprocess.run([str(exe), str(n), str(seed), str(data)], check=True)
        return np.fromfile(data, dtype=np.float64).reshape(n, 7)


def instructions_per_step(prefix: str, X: np.ndarray, U: np.ndarray,
                          mu: np.ndarray | float = SCHED_MU) -> np.ndarray | None:
    """Instructions of each ``<prefix>filter_step`` call on the rows of (X, U) (a scheduled
    build at friction mu); None without valgrind."""
    counted = step_counts(prefix, X, U, mu)
    return None if counted is None else counted[0]


def step_counts(prefix: str, X: np.ndarray, U: np.ndarray, mu: np.ndarray | float = SCHED_MU,
                chunk: int = 20_000, folder: Path = GENERATED_DIR
                ) -> tuple[np.ndarray, np.ndarray] | None:
    """(instructions, status) of each ``<prefix>filter_step`` call on the rows of (X, U) (a
    scheduled build at friction mu: a scalar or one per row), the status as the C returned it
    (a ``slipguard.Status`` value; the estimator's, an ``EstStatus``); None without valgrind.
    Rows go through callgrind ``chunk`` at a time (each call leaves a dump file of a few kB; a
    stateful build is initialised at the start of each chunk). ``folder``: where the build's
    generated files are (generated/ by default; another for a build generated elsewhere)."""
    if shutil.which("valgrind") is None:
        return None
    step = step_name(prefix, folder)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        exe = harness(COUNT_C, prefix, tmp / "count_step", folder)
        rows = np.column_stack([X, U, np.broadcast_to(mu, len(X))]).astype(np.float64)
        counts, status = [], []
        for start in range(0, len(rows), chunk):  # one callgrind run (and its dumps) at a time
            data, out = tmp / "states.bin", tmp / "cg.out"
            rows[start:start + chunk].tofile(data)
            run = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                                  "--dump-line=no", f"--toggle-collect={step}",
                                  f"--dump-after={step}", str(exe), str(data)],
                                 check=True, capture_output=True, text=True,
                                 env={**os.environ, "LD_BIND_NOW": "1"})
            status += [int(v) for v in run.stdout.split()]
            dumps = {}
            for dump in tmp.glob("cg.out.*"):
                match = re.search(r"^totals:\s+(\d+)", dump.read_text(), re.M)
                dumps[int(dump.suffix[1:])] = int(match.group(1))
                dump.unlink()
            counts += [dumps[k] for k in sorted(dumps)]
    if len(counts) != len(X) or len(status) != len(X):
        raise RuntimeError(f"callgrind dumped {len(counts)} calls ({len(status)} statuses) for "
                           f"{len(X)} states")
    return np.array(counts), np.array(status, dtype=int)


def stack_usage(prefix: str) -> dict[str, int]:
    """Bytes of stack per function of ``<prefix>filter.c`` at the build flags (gcc)."""
    su = compiled(GENERATED_DIR / f"{prefix}filter.c").with_suffix(".su")
    lines = su.read_text().splitlines()
    usage = {}
    for line in lines:
        where, size, _kind = line.split("\t")
        usage[where.rsplit(":", 1)[-1]] = int(size)
    return usage


# Functions filter_step may call, in any nesting; those gcc inlined do not appear at all.
_STEP_CALLEES = ("step_impl", "check_state", "sanitize_request", "eval_terms", "solve_qp",
                 "qp_phi", "clip", "clear_info")


def step_stack_bound(prefix: str) -> tuple[int, dict[str, int]]:
    """An upper bound on the stack of one ``filter_step`` call: its frame plus the frames of
    every function it may call, as if all were live at once (libm excluded); and all frames.
    A stateful build: every frame of its file, plus the bound of each build it links."""
    usage = stack_usage(prefix)
    record = build_record(prefix)
    if record.get("kind") in ("estimator", "friction_aware"):
        return (sum(usage.values()) + sum(step_stack_bound(p)[0] for p in record.get("links", [])),
                usage)
    callees = sum(size for name, size in usage.items()
                  if any(name.split(".")[0] == prefix + c for c in _STEP_CALLEES))
    return usage[f"{prefix}filter_step"] + callees, usage


def friction_aware_overhead(family: str, X: np.ndarray, U: np.ndarray) -> np.ndarray | None:
    """Per row of (X, U), the instructions of the friction-aware step of ``family``'s build
    (``<family>fa_``) beyond the two steps it runs: its estimator's and its scheduled filter's
    at the friction it chose on that row (from the Python twin of the same sequence: init at
    SCHED_MU, one tick a row, as count_step.c steps it). None without valgrind."""
    fa = step_counts(family + "fa_", X, U)
    if fa is None:
        return None
    twin = FrictionAwareFilter(prefix=family + "fa_")
    twin.reset(mu0=SCHED_MU)
    mu_used = np.array([twin.step(x, u)[1].mu_used for x, u in zip(X, U)])
    sched = step_counts(family + "sched_", X, U, mu=mu_used)[0]
    est = step_counts(family + "est_", X, U)[0]
    return fa[0] - sched - est
