"""The golden vectors (tests/golden/*.csv) reproduced by the Python API.

Tolerance: tests/golden/golden_rule.py (the same rule as tests/c/golden.c and
examples/ecu/armcheck.py); integer outputs (active, clipped, status, schedule_status, ...)
exactly.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "golden"))
import vectors  # noqa: E402  (tests/golden/vectors.py)


@pytest.fixture(scope="module", params=vectors.NAMES)
def golden(request):
    name = request.param
    data = vectors.read(name)
    kind, precision, ins, reals, ints, _cases, runner = vectors.spec(name)
    # the file is the one this code describes: same build, columns, tolerance and precision
    assert data["kind"] == kind and data["rtol"] == vectors.RTOL[precision]
    assert data["real_names"] == [n for n, _ in reals] and data["int_names"] == list(ints)
    np.testing.assert_array_equal(data["scale"], [s for _, s in reals])  # exact: parsed
    run = runner()
    got_real, got_int = zip(*(run(row) for row in data["inputs"]))
    return name, data, np.array(got_real), np.array(got_int, dtype=int).reshape(data["int"].shape)


def test_python_api_reproduces_golden_vectors(golden):
    name, data, got_real, got_int = golden
    bad = vectors.mismatches(got_real, data["real"], data["scale"], data["rtol"])
    rows, cols = np.nonzero(bad)
    assert not bad.any(), (
        f"{name}: {len(rows)} values outside the tolerance; first: " + "; ".join(
            f"row {r + 4} {data['real_names'][c]} = {got_real[r, c]!r}, want {data['real'][r, c]!r}"
            for r, c in list(zip(rows, cols))[:5]))
    np.testing.assert_array_equal(got_int, data["int"])  # exact: integer


def test_golden_files_cover_the_cases(golden):
    """The files hold what they promise: a few hundred rows, every status class a filter
    reports on its inputs, both flags both ways (and the look-ahead method's recovery), and
    NaN/Inf/huge inputs."""
    name, data, _, _ = golden
    inputs = np.array(data["inputs"])
    assert 200 <= len(inputs) <= 1000
    kind, variant = vectors.kind_of(name), vectors.variant(name)
    assert np.isnan(inputs).any() and np.isinf(inputs).any()
    if kind == "two_track":  # states past the model's range; nothing finite is huge there
        assert np.isnan(data["real"]).any() and np.isfinite(data["real"]).mean() > 0.9
        assert (np.abs(inputs[:, 1]) > 1.2).any()
        return
    assert (np.abs(inputs) >= 1e30).any()
    if kind == "plant":
        assert np.isnan(data["real"]).any() and np.isfinite(data["real"]).mean() > 0.9
        return
    ints = dict(zip(data["int_names"], data["int"].T))
    # active: 0, 1, and the look-ahead method's ACTIVE_RECOVERY (2)
    actives = {0, 1, 2} if variant == "backup" else {0, 1}
    if name in vectors.STATEFUL:  # one sequence: every estimator status but NULL and NUMERIC
        assert inputs[0, 0] == 1  # exact: parsed (it starts with an init)
        est = ints["status" if kind == "estimator" else "est_status"]
        assert set(est) == {0, 2, 3, 4, 5, 6}
        assert set(ints["excited"]) == {0, 1} and set(ints["jumped"]) == {0, 1}
        assert np.isfinite(data["real"]).all()
        if kind == "friction_aware":
            assert set(ints["active"]) == actives and {0, 6, 7} <= set(ints["status"])
        return
    assert set(ints["status"]) >= {0, 2, 3, 4, 5, 6, 7}
    assert set(ints["active"]) == actives
    assert set(ints["clipped"]) == ({0} if variant == "paper" else {0, 1})
    assert np.isfinite(data["real"]).all()  # a filter's outputs are finite whatever the input
    V = inputs[:, 2]
    assert (V < 1.0).any() and (np.abs(inputs[:, 1]) >= math.pi / 2).any()
    if kind == "scheduled":
        assert set(ints["schedule_status"]) == {0, 9}
        assert 9 in ints["status"] and np.isnan(inputs[:, 7]).any()
        # a bad request and a bad schedule in one row: both reported
        both = (ints["schedule_status"] == 9) & np.isin(ints["status"], [6, 7])
        assert both.sum() >= 10
    if variant == "backup":  # relative degree one: lf2h is 0, h_b crosses 0
        lf2h = data["real"][:, data["real_names"].index("lf2h")]
        assert not lf2h.any()  # exact: structural-zero
        h = data["real"][:, data["real_names"].index("h")]
        assert (h < 0).any() and (h > 0).any()
        # the blend law: where the filter judged the state (status OK or a repaired request),
        # the recovery policy below blend_end, the request above blend_start, a blend between
        law = vectors.record(name)["backup"]
        start, end = law["blend_start"], law["blend_end"]
        blend = data["real"][:, data["real_names"].index("blend")]
        judged = np.isin(ints["status"], [0, 6, 7, 9])
        below, above = judged & (h < end), judged & (h > start)
        inside = judged & (h > end) & (h < start)
        assert (ints["active"][below] == 2).all() and (blend[below] == 1.0).all()  # exact: pass-through (documented constants)
        assert (ints["active"][above] == 0).all() and (blend[above] == 0.0).all()  # exact: pass-through (documented constants)
        assert (ints["active"][inside] == 1).all()
        assert ((blend[inside] > 0) & (blend[inside] < 1)).all()
        assert below.sum() >= 10 and above.sum() >= 10 and inside.sum() >= 5


def test_every_committed_build_has_golden_vectors():
    """NAMES is generated/'s set of builds and the car, and each has its file."""
    built = {p.stem for p in vectors.GENERATED.glob("*.c")}
    assert set(vectors.NAMES) == built and len(vectors.NAMES) == len(built)
    files = {p.stem for p in vectors.HERE.glob("*.csv")}
    assert not files ^ built, files ^ built  # a missing file, or a stale one
    assert len(set(vectors.SEEDS.values())) == len(vectors.SEEDS) and set(vectors.SEEDS) == built


def test_comparison_rule_catches_a_moved_value():
    """The stated tolerance is a real check: a relative change far above rtol fails, a NaN
    for a number fails, a last-bit change passes."""
    want = np.array([[1.0, 1e4, math.nan, math.inf]])
    scale = np.array([1.0, 1e4, 1.0, 1.0])
    assert not vectors.mismatches(want.copy(), want, scale, 1e-12).any()
    nudged = want.copy()
    nudged[0, 0] = math.nextafter(1.0, 2.0)
    assert not vectors.mismatches(nudged, want, scale, 1e-12).any()
    moved = want.copy()
    moved[0, 1] *= 1 + 1e-9
    moved[0, 3] = -math.inf
    assert list(vectors.mismatches(moved, want, scale, 1e-12)[0]) == [False, True, False, True]
    nan_for_number = want.copy()
    nan_for_number[0, 0] = math.nan
    assert vectors.mismatches(nan_for_number, want, scale, 1e-12)[0, 0]
