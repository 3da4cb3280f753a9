"""Property-based: any input of any class gives the documented status and finite outputs."""
from __future__ import annotations

import pytest

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import slipguard
from slipguard import Status

SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, -5e-324, 1e300, -1e300,
           math.pi / 2, -math.pi / 2, 1.0, 0.99999999]


def _value(lo, hi):
    return st.one_of(st.floats(lo, hi), st.sampled_from(SPECIAL),
                     st.floats(allow_nan=True, allow_infinity=True))


STATE = st.tuples(_value(-5, 5), _value(-1.7, 1.7), _value(0, 45), _value(-0.8, 0.8),
                  _value(-2500, 2500))
REQUEST = st.tuples(_value(-12, 12), _value(-6e4, 6e4))


def expected_status(f, x, u):
    """docs/filter.md's status rules, written independently of the C code."""
    lim = f.limits
    if not all(math.isfinite(v) for v in x):
        return Status.ERR_STATE_NONFINITE
    r, beta, V, delta, tau = x
    if V < lim["v_min"]:
        return Status.ERR_SPEED_LOW
    if abs(beta) >= math.pi / 2:
        return Status.ERR_SIDESLIP_RANGE
    if (V > lim["v_max"] or abs(r) > lim["r_max"] or abs(delta) > lim["delta_abs_max"]
            or not lim["tau_min"] <= tau <= lim["tau_max"]):
        return Status.ERR_STATE_RANGE
    if not all(math.isfinite(v) for v in u):
        return Status.ERR_REQUEST_NONFINITE
    if abs(u[0]) > lim["delta_rate_max"] or abs(u[1]) > lim["tau_rate_max"]:
        return Status.ERR_REQUEST_RANGE
    return Status.OK


@pytest.fixture(scope="module", params=["default", "bounded"])
def box_filter(request, default_filter):
    """The filters with the actuator box in the QP: the default (look-ahead method) and the
    one-step ECBF filter (vehicles/marty-bounded.toml)."""
    return default_filter if request.param == "default" else slipguard.SafetyFilter.bounded()


@settings(max_examples=3000, deadline=None)
@given(STATE, REQUEST)
@pytest.mark.slow
def test_any_input_has_documented_status_and_finite_output(box_filter, x, u):
    f = box_filter
    out, info = f.step(np.array(x), np.array(u))
    assert info.status == expected_status(f, x, u)
    assert np.all(np.isfinite(out))
    assert all(math.isfinite(v) for v in (info.h, info.lfh, info.lf2h, info.slack,
                                          *info.lglfh))
    assert info.active or not info.recovery  # the recovery policy is reported as active too
    if f.variant == "backup":
        assert info.lf2h == 0.0  # exact: pass-through (h_b: relative degree one, documented 0)
    else:
        assert not info.recovery  # no recovery policy
    bounds = f.input_bounds
    if info.status in (Status.OK, Status.ERR_REQUEST_NONFINITE, Status.ERR_REQUEST_RANGE):
        # both keep the command after one period inside the actuator ranges (the backup
        # variant's recovery policy too: the C clips it to the box)
        dt = f.dt
        if abs(x[3]) <= bounds["delta_max"]:
            assert abs(x[3] + out[0] * dt) <= bounds["delta_max"] * (1 + 1e-12) + 1e-15
        if bounds["tau_lo"] <= x[4] <= bounds["tau_hi"]:
            tau_next = x[4] + out[1] * dt
            assert bounds["tau_lo"] - 1e-9 <= tau_next <= bounds["tau_hi"] + 1e-9
    else:
        # a bad state: the (repaired) request passes through
        lim = f.limits
        repaired = [0.0 if not math.isfinite(v) else max(-m, min(m, v))
                    for v, m in zip(u, (lim["delta_rate_max"], lim["tau_rate_max"]))]
        np.testing.assert_array_equal(out, repaired)  # exact: pass-through
