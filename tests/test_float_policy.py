"""Numbers across machines: a float recomputed at run time is compared with a committed number
(or with a computation done elsewhere) within a stated tolerance, never by ``==``.

Two guards keep it so:

- the committed derived files, copied with every float moved by +-2 ulp (what another CPU's
  libm or another writer may produce), still pass their readers and the comparisons the suite
  makes against them;
- a scan of the test suite finds every exact comparison (``==``/``!=`` in an assert,
  ``assert_array_equal`` and friends) that could involve floats, and accepts it only where the
  line names one of the categories of ``EXACT_ALLOWED`` with a ``# exact: <category>`` comment.
"""
from __future__ import annotations

import ast
import math
import re
from pathlib import Path

import numpy as np
import pytest
from schedule_checks import check_grid_points

from slipguard.symbolic.envelope_file import read_settings
from slipguard.symbolic.envelope_fit import compute_envelope, load_config
from slipguard.symbolic.schedule_file import load_schedule
from slipguard.symbolic.schedule_form import CERTIFIED
from slipguard.vehicles.config import (BOUNDED_VEHICLE, DEFAULT_VEHICLE, GENERATED_DIR,
                                       VEHICLES_DIR, load_vehicle)

TESTS = Path(__file__).parent
PAPER = VEHICLES_DIR / "marty-paper.toml"
ULPS = 2
RECOMPUTE_RTOL = 1e-6  # a refit from the perturbed settings against the perturbed ellipse

# Where bit-equality is meaningful, and so allowed (on the line: `# exact: <category>`).
EXACT_ALLOWED = {
    "same-machine": "both sides computed in this run on this machine (C against C, a build "
                    "against the same build, a value against its own repr round trip)",
    "ecu-replay": "the ECU example against `slipguard replay`: the same C, the same flags",
    "codegen-text": "generated text or records, which only print numbers they read",
    "parsed": "a number read from a file or literal against the literal it was written as "
              "(decimal parsing is exact and the same everywhere; no arithmetic)",
    "pass-through": "the filter hands a value through untouched (or writes a documented "
                    "constant): its bits are the input's",
    "integer": "integer-valued data (counts, flags, statuses, a fraction k/n that is 1) held "
               "in floats or arrays",
    "structural-zero": "an entry that is zero by structure (it does not depend on the "
                       "variable), not by cancelling arithmetic",
}

# ---------------------------------------------------------------------------------------------
# The committed derived files moved by a few ulp

_FLOAT = re.compile(r"(?<![\w.])(-?\d+\.\d+(?:[eE][+-]?\d+)?|-?\d+[eE][+-]?\d+)(?![\w.])")


def _moved(text: str) -> tuple[str, int]:
    """``text`` with every float literal moved by ULPS ulp, alternately up and down."""
    count = 0

    def move(match: re.Match) -> str:
        nonlocal count
        value = float(match.group(0))
        target = math.inf if count % 2 == 0 else -math.inf
        for _ in range(ULPS):
            value = math.nextafter(value, target)
        count += 1
        return repr(value)

    lines = []
    for line in text.splitlines(keepends=True):  # comments keep their text
        lines.append(line if line.lstrip().startswith("#") else _FLOAT.sub(move, line))
    return "".join(lines), count


@pytest.fixture(scope="module")
def moved(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("moved")
    out = {}
    for path in sorted(GENERATED_DIR.glob("*.toml")):
        text, n = _moved(path.read_text())
        assert n > 10 and text != path.read_text()
        out[path.name] = folder / path.name
        out[path.name].write_text(text)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("vehicle", [DEFAULT_VEHICLE, PAPER], ids=lambda p: p.stem)
def test_envelope_readers_accept_a_moved_copy(moved, vehicle):
    committed = load_vehicle(vehicle)
    copy = moved[committed.envelope_path.name]
    config = load_vehicle(vehicle, envelope_path=copy)  # inputs still match within 1e-12
    e, c = config.ellipse, committed.ellipse
    assert (e.a, e.b, e.c, e.d) == pytest.approx((c.a, c.b, c.c, c.d), rel=1e-14)
    assert (e.a, e.b, e.c) != (c.a, c.b, c.c)  # exact: same-machine (the copy really moved)
    # the suite's comparison of a refit with the file, on the copy: the refit from the
    # copy's settings lands on the copy's ellipse within the suite's tolerance
    curves, fit = read_settings(copy)
    res = compute_envelope(load_config(vehicle), curves, fit)
    np.testing.assert_allclose([res.ellipse.a, res.ellipse.b, res.ellipse.c],
                               [e.a, e.b, e.c], rtol=RECOMPUTE_RTOL)


@pytest.mark.slow
def test_schedule_readers_and_checks_accept_a_moved_copy(moved):
    config = load_config(BOUNDED_VEHICLE)  # the scheduled ellipse is the one-step filter's
    data = load_schedule(moved["marty-bounded.schedule.toml"], config)  # inputs still match
    points = data["point"]
    # the suite's recomputation against the file, on a sample of the moved copy: two
    # certified and one degenerate grid point
    certified = [p for p in points if p["status"] == CERTIFIED]
    sample = certified[:: max(1, len(certified) // 2)][:2] + \
        [p for p in points if p["status"] != CERTIFIED][:1]
    check_grid_points(data, sample, workers=1)


# ---------------------------------------------------------------------------------------------
# The scan of the suite

_EXACT_CALLS = {"assert_array_equal", "assert_equal", "array_equal", "assert_array_almost_equal_nulp"}
_NOT_FLOAT_CALLS = {"len", "int", "str", "type", "bool", "isinstance", "repr", "hash", "id",
                    "sorted_names", "read_text", "read_bytes", "set", "frozenset", "dict", "list",
                    "tuple", "main", "describe", "keys", "items"}
_NOT_FLOAT_WORDS = ("status", "shape", "dtype", "name", "prefix", "returncode", "count",
                    "variant", "kind", "code", "ndim", "size", "keys", "stdout", "stderr",
                    "text", "path", "branch", "real", "casadi", "version", "file", "flag",
                    "episodes", "exits", "steps", "n_", "nnz", "active", "clipped", "excited",
                    "spun", "ok", "rows", "columns", "header", "label", "title", "words",
                    "lines", "symbols", "sections", "seed", "key", "split", "join", "strip", "decode",
                    "build_id")


def _leaf_name(node: ast.AST) -> str:
    while isinstance(node, (ast.Subscript, ast.Call)):
        if isinstance(node, ast.Subscript):
            if isinstance(node.slice, ast.Constant) and isinstance(node.slice.value, str):
                return node.slice.value
            node = node.value
        else:
            node = node.func
    if isinstance(node, ast.Attribute):
        return node.attr
    if isinstance(node, ast.Name):
        return node.id
    return ""


def _obviously_not_float(node: ast.AST) -> bool:
    if isinstance(node, ast.Constant):
        return not isinstance(node.value, float)
    if isinstance(node, ast.JoinedStr):
        return True
    if isinstance(node, (ast.Set, ast.List, ast.Tuple, ast.Dict)):
        elts = node.keys if isinstance(node, ast.Dict) else node.elts
        return not elts or (not isinstance(node, ast.Dict)
                            and all(_obviously_not_float(e) for e in elts))
    if isinstance(node, ast.Call) and _leaf_name(node.func) in _NOT_FLOAT_CALLS:
        return True
    if isinstance(node, ast.Compare) or isinstance(node, ast.BoolOp):
        return True
    name = _leaf_name(node)
    return any(word in name.lower() for word in _NOT_FLOAT_WORDS) or \
        (name.isupper() and len(name) > 1)  # a module constant: a path, a name, a set


def exact_comparisons(source: str) -> list[tuple[int, str]]:
    """(line, text) of every exact comparison in ``source`` that may involve floats."""
    tree = ast.parse(source)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and _leaf_name(node.func) in _EXACT_CALLS:
            if not (node.args and _obviously_not_float(node.args[0])):
                found.append(node.lineno)
        elif isinstance(node, ast.Assert):
            for sub in ast.walk(node.test):
                if not isinstance(sub, ast.Compare):
                    continue
                operands = [sub.left, *sub.comparators]
                for op, left, right in zip(sub.ops, operands, operands[1:]):
                    if isinstance(op, (ast.Eq, ast.NotEq)) and not (
                            _obviously_not_float(left) or _obviously_not_float(right)):
                        if not any(isinstance(o, ast.Call) and _leaf_name(o.func) == "approx"
                                   for o in (left, right)):
                            found.append(sub.lineno)
    lines = source.splitlines()
    return [(n, lines[n - 1].strip()) for n in sorted(set(found))]


def _tag(source_lines: list[str], lineno: int) -> str | None:
    """The ``# exact: <category>`` on the line or on the next two (a call spanning lines)."""
    for line in source_lines[lineno - 1:lineno + 2]:
        match = re.search(r"#\s*exact:\s*([\w-]+)", line)
        if match:
            return match.group(1)
    return None


def test_no_unlisted_exact_float_comparison():
    bad = []
    for path in sorted(TESTS.glob("*.py")):
        source = path.read_text()
        lines = source.splitlines()
        for lineno, text in exact_comparisons(source):
            tag = _tag(lines, lineno)
            if tag not in EXACT_ALLOWED:
                bad.append(f"{path.name}:{lineno}: {text}" + (f"  (unknown category {tag!r})"
                                                                if tag else ""))
    assert not bad, ("exact comparisons that may involve floats, without an allowed "
                     "`# exact: <category>` (" + ", ".join(EXACT_ALLOWED) + "); compare "
                     "within a stated tolerance instead:\n" + "\n".join(bad))


def test_the_scan_finds_what_it_must():
    """The scanner itself can fail: it sees these and passes these."""
    flagged = exact_comparisons("assert a == b\nassert x.h == 0.5\n"
                                "np.testing.assert_array_equal(u, v)\nassert (a, b) == (c, d)\n")
    assert [n for n, _ in flagged] == [1, 2, 3, 4]
    clean = exact_comparisons("assert len(x) == 3\nassert info.status == Status.OK\n"
                              "assert s == 'text'\nassert x == pytest.approx(y)\n"
                              "assert n == 0\n")
    assert clean == []
