"""Every bad-input class from Python: a status, finite outputs, the documented fallback."""
from __future__ import annotations

import math

import numpy as np
import pytest

from slipguard import Status

GOOD_X = np.array([0.1, -0.05, 7.0, 0.02, 200.0])
GOOD_U = np.array([0.5, 1000.0])

BAD_STATES = [
    ("nan r", [math.nan, 0, 7, 0, 0], Status.ERR_STATE_NONFINITE),
    ("inf beta", [0, math.inf, 7, 0, 0], Status.ERR_STATE_NONFINITE),
    ("-inf V", [0, 0, -math.inf, 0, 0], Status.ERR_STATE_NONFINITE),
    ("nan delta", [0, 0, 7, math.nan, 0], Status.ERR_STATE_NONFINITE),
    ("inf tau", [0, 0, 7, 0, math.inf], Status.ERR_STATE_NONFINITE),
    ("V zero", [0, 0, 0, 0, 0], Status.ERR_SPEED_LOW),
    ("V below minimum", [0, 0, 0.99, 0, 0], Status.ERR_SPEED_LOW),
    ("V negative", [0, 0, -3, 0, 0], Status.ERR_SPEED_LOW),
    ("beta at pi/2", [0, math.pi / 2, 7, 0, 0], Status.ERR_SIDESLIP_RANGE),
    ("beta beyond -pi/2", [0, -1.6, 7, 0, 0], Status.ERR_SIDESLIP_RANGE),
    ("V above maximum", [0, 0, 41, 0, 0], Status.ERR_STATE_RANGE),
    ("r above bound", [-4.5, 0, 7, 0, 0], Status.ERR_STATE_RANGE),
    ("delta beyond range", [0, 0, 7, -0.8, 0], Status.ERR_STATE_RANGE),
    ("tau above range", [0, 0, 7, 0, 2500], Status.ERR_STATE_RANGE),
    ("tau below range", [0, 0, 7, 0, -2500], Status.ERR_STATE_RANGE),
]


def _finite(u, info):
    values = [*u, info.h, info.lfh, info.lf2h, *info.lglfh, info.slack]
    return all(math.isfinite(v) for v in values)


@pytest.mark.parametrize("what,x,status", BAD_STATES, ids=[c[0] for c in BAD_STATES])
def test_bad_state_passes_request_with_status(any_filter, what, x, status):
    u, info = any_filter.step(x, GOOD_U)
    assert info.status == status and not info.ok
    assert _finite(u, info)
    np.testing.assert_array_equal(u, GOOD_U)  # exact: pass-through (the fallback: the request)
    with pytest.raises(ValueError, match=status.name):
        any_filter.terms(x)
    with pytest.raises(ValueError, match=status.name):
        any_filter.dynamics(x)


def test_bad_state_with_bad_request_gives_repaired_request(default_filter):
    u, info = default_filter.step([math.nan] * 5, [math.nan, 1e300])
    assert info.status == Status.ERR_STATE_NONFINITE
    assert np.all(np.isfinite(u))
    assert u[0] == 0.0 and u[1] == default_filter.limits["tau_rate_max"]  # exact: pass-through


@pytest.mark.parametrize("u_des,status,repaired", [
    ([math.nan, 10.0], Status.ERR_REQUEST_NONFINITE, [0.0, 10.0]),
    ([0.1, -math.inf], Status.ERR_REQUEST_NONFINITE, [0.1, 0.0]),
    ([1e300, 0.0], Status.ERR_REQUEST_RANGE, ["delta_rate_max", 0.0]),
    ([0.0, -1e12], Status.ERR_REQUEST_RANGE, [0.0, "-tau_rate_max"]),
])
def test_bad_request_is_repaired_then_filtered(any_filter, u_des, status, repaired):
    lim = any_filter.limits
    fixed = [lim[v.lstrip("-")] * (-1 if v.startswith("-") else 1) if isinstance(v, str) else v
             for v in repaired]
    u, info = any_filter.step(GOOD_X, u_des)
    u_ref, info_ref = any_filter.step(GOOD_X, fixed)
    assert info.status == status and info_ref.status == Status.OK
    assert _finite(u, info)
    np.testing.assert_array_equal(u, u_ref)  # exact: same-machine


@pytest.mark.parametrize("x,u", [
    ([0, 0, 7, 0], GOOD_U), ([[0, 0, 7, 0, 0]], GOOD_U), (GOOD_X, [1.0]),
    (GOOD_X, [[1.0, 2.0]]), ("abcde", GOOD_U), (GOOD_X, [None, 1.0]),
])
def test_wrong_shapes_raise_value_error(default_filter, x, u):
    with pytest.raises(ValueError):
        default_filter.step(x, u)


def test_batch_shapes_and_statuses(default_filter):
    with pytest.raises(ValueError):
        default_filter.step_batch(np.zeros((3, 5)), np.zeros((2, 2)))
    with pytest.raises(ValueError):
        default_filter.step_batch(np.zeros((3, 4)), np.zeros((3, 2)))
    with pytest.raises(ValueError):
        default_filter.step_batch(np.zeros(5), np.zeros(2))
    X = np.array([GOOD_X, [0, 0, 0.1, 0, 0], [math.nan] * 5])
    U = np.array([GOOD_U, GOOD_U, [math.inf, 0]])
    u, info = default_filter.step_batch(X, U)
    assert list(info["status"]) == [Status.OK, Status.ERR_SPEED_LOW, Status.ERR_STATE_NONFINITE]
    assert np.all(np.isfinite(u))
    u0, _ = default_filter.step(GOOD_X, GOOD_U)
    np.testing.assert_array_equal(u[0], u0)  # exact: same-machine
    empty_u, empty_info = default_filter.step_batch(np.zeros((0, 5)), np.zeros((0, 2)))
    assert empty_u.shape == (0, 2) and empty_info.shape == (0,)


def test_status_constants_match_c(default_filter):
    for status in Status:
        assert getattr(default_filter._c.lib, f"SLIPGUARD_{status.name}") == status.value  # exact: integer
