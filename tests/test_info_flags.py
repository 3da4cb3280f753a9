"""What the info says beyond the status: `clipped` (the actuator box changed the request while
the barrier was inactive), `schedule_status` next to the request's status in the scheduled
filter, and step_batch refusing a call it cannot make (C returns -1). On the default vehicle
file's builds (the look-ahead method) and the one-step filter's (vehicles/marty-bounded.toml)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import slipguard
from conftest import random_states
from slipguard import Status
from slipguard.bindings.filter import FilterCallError


def _requests(rng, n):
    """Steer-rate [rad/s] and torque-rate [N m/s] requests inside the accepted rate range."""
    return np.column_stack([rng.uniform(-8.0, 8.0, n), rng.uniform(-4.0e4, 4.0e4, n)])


def _box(f, X):
    """The QP's actuator box on (delta_dot, tau_dot) at each state (codegen/templates/
    qp_bounded.c.in), recomputed here from the filter's record."""
    b, dt = f.input_bounds, f.dt
    lo = np.column_stack([(-b["delta_max"] - X[:, 3]) / dt, (b["tau_lo"] - X[:, 4]) / dt])
    hi = np.column_stack([(b["delta_max"] - X[:, 3]) / dt, (b["tau_hi"] - X[:, 4]) / dt])
    return lo, hi


@pytest.fixture(scope="module", params=["default", "bounded"])
def boxed_filter(request, default_filter, bounded_filter):
    """The fixed filters with an actuator box: the default build (look-ahead method) and the
    one-step filter's (this module's tests hold for both)."""
    return default_filter if request.param == "default" else bounded_filter


@pytest.fixture(scope="module")
def batch(boxed_filter):
    rng = np.random.default_rng(31)
    X = random_states(rng, 20_000, boxed_filter)
    X[:, 4] = rng.uniform(-50.0, 1000.0, len(X))  # torque near and beyond both box edges
    U = _requests(rng, len(X))
    u, info = boxed_filter.step_batch(X, U)
    return X, U, u, info


def test_clipped_marks_every_inactive_change(boxed_filter, batch):
    X, U, u, info = batch
    assert np.all(info["status"] == Status.OK)  # the requests are in range: sanitised == U
    changed = np.any(u != U, axis=1)
    inactive = info["active"] == 0
    clipped = info["clipped"] == 1
    # the cases this test is about occur often enough to mean something; the barrier binding
    # (active: 1, or the look-ahead method's recovery, ACTIVE_RECOVERY) too
    assert (changed & inactive).sum() > 1000 and (~changed).sum() > 1000
    assert (~inactive).sum() > 1000
    # most (here: all) inactive outputs that differ from the request say clipped
    assert (clipped[changed & inactive]).mean() > 0.99
    assert np.all(clipped[changed & inactive])
    # clipped implies a change and an inactive barrier; no change implies not clipped
    assert np.all(changed[clipped]) and np.all(inactive[clipped])
    assert not np.any(clipped[~changed])
    assert not np.any(clipped[~inactive])
    # and what a clipped row holds is the request clipped to the box, nothing else
    lo, hi = _box(boxed_filter, X)
    np.testing.assert_allclose(u[clipped], np.clip(U, lo, hi)[clipped], rtol=1e-12, atol=0)


def test_clipped_in_step_matches_batch(boxed_filter, batch):
    X, U, u, info = batch
    for i in np.flatnonzero(info["clipped"] == 1)[:50]:
        out, one = boxed_filter.step(X[i], U[i])
        assert one.clipped is True and one.active is False and one.status == Status.OK
        np.testing.assert_array_equal(out, u[i])  # exact: same-machine
    for i in np.flatnonzero((info["clipped"] == 0) & (info["active"] == 0))[:50]:
        assert boxed_filter.step(X[i], U[i])[1].clipped is False


def test_clipped_after_a_repaired_request(boxed_filter):
    """The comparison is with the sanitised request: a rate beyond the accepted range is
    clamped (status ERR_REQUEST_RANGE), and only the box's further change counts."""
    x = np.array([0.1, -0.05, 7.0, 0.7, 200.0])  # the steering stop: (0.71 - 0.7)/dt = 2 rad/s
    u, info = boxed_filter.step(x, [1e9, 1000.0])  # clamped to delta_rate_max, then by the box
    assert info.status == Status.ERR_REQUEST_RANGE and not info.active and info.clipped
    assert u[0] == pytest.approx((boxed_filter.input_bounds["delta_max"] - x[3])
                                 / boxed_filter.dt, rel=1e-12)
    assert u[1] == 1000.0  # exact: pass-through
    u, info = boxed_filter.step(x, [1e9, 1000.0 + 1e9])  # both clamped, box on steering only
    assert info.status == Status.ERR_REQUEST_RANGE and not info.active and info.clipped
    u, info = boxed_filter.step(x, [math.nan, 100.0])  # repaired to 0: inside the box
    assert info.status == Status.ERR_REQUEST_NONFINITE and not info.clipped
    np.testing.assert_array_equal(u, [0.0, 100.0])  # exact: pass-through


def test_clipped_zero_when_passed_through(boxed_filter):
    u, info = boxed_filter.step([0, 0, 0.5, 0.7, 900.0], [9.0, 4e4])  # V too low
    assert info.status == Status.ERR_SPEED_LOW and not info.clipped
    np.testing.assert_array_equal(u, [9.0, 4e4])  # exact: pass-through


def test_paper_variant_never_clips(paper_filter):
    rng = np.random.default_rng(32)
    X = random_states(rng, 5000, paper_filter)
    U = _requests(rng, len(X))
    u, info = paper_filter.step_batch(X, U)
    assert np.all(info["clipped"] == 0)
    inactive = info["active"] == 0
    np.testing.assert_array_equal(u[inactive], U[inactive])  # exact: pass-through


# ---- step_batch: the C function's return value ------------------------------------------

def test_step_batch_raises_when_c_refuses(boxed_filter):
    f = boxed_filter
    ffi = f._ffi
    out = np.zeros((1, 2))
    info = np.zeros(1, dtype=f._info_dtype)
    X, U = np.zeros((1, 5)), np.zeros((1, 2))
    with pytest.raises(FilterCallError, match="refused"):  # a NULL pointer: C returns -1
        f._run_batch(1, ffi.NULL, f._ptr(U), f._ptr(out), f._info_ptr(info))
    with pytest.raises(FilterCallError, match="n = -1"):  # a negative count
        f._run_batch(-1, f._ptr(X), f._ptr(U), f._ptr(out), f._info_ptr(info))
    # a call it accepts returns the count of rows that were not OK
    X = np.array([[0.1, -0.05, 7.0, 0.02, 200.0], [0, 0, 0.5, 0, 0], [math.nan] * 5])
    U = np.zeros((3, 2))
    out, info = np.zeros((3, 2)), np.zeros(3, dtype=f._info_dtype)
    assert f._run_batch(3, f._ptr(X), f._ptr(U), f._ptr(out), f._info_ptr(info)) == 2


def test_scheduled_step_batch_raises_when_c_refuses(sched):
    ffi = sched._ffi
    X, U, mu = np.zeros((2, 5)), np.zeros((2, 2)), np.zeros(2)
    out, info = np.zeros((2, 2)), np.zeros(2, dtype=sched._info_dtype)
    with pytest.raises(FilterCallError):  # a NULL mu array
        sched._run_batch(2, sched._ptr(X), sched._ptr(U), ffi.NULL, sched._ptr(out),
                         sched._info_ptr(info))


# ---- the scheduled filter: the request's status and the schedule's, side by side -------

@pytest.fixture(scope="module", params=["default", "bounded"])
def sched(request):
    """The default scheduled build (the look-ahead method's rollout at the host's mu) and the
    one-step filter's (its ellipse scheduled on speed and friction)."""
    if request.param == "default":
        return slipguard.ScheduledFilter()
    return slipguard.ScheduledFilter.bounded()


X_OK = np.array([0.2, -0.2, 7.0, 0.0, 300.0])
U_OK = np.array([0.5, 1000.0])


@pytest.mark.parametrize("u_des,request_status", [
    (U_OK, Status.OK),
    ([math.nan, 1000.0], Status.ERR_REQUEST_NONFINITE),
    ([0.5, -math.inf], Status.ERR_REQUEST_NONFINITE),
    ([50.0, 1000.0], Status.ERR_REQUEST_RANGE),
    ([0.5, 1e12], Status.ERR_REQUEST_RANGE),
])
@pytest.mark.parametrize("mu,mu_ok", [(0.3, True), (0.8, True), (math.nan, False),
                                       (math.inf, False), (-1.0, False), (0.1, False),
                                       (1.5, False)])
def test_request_and_schedule_status_both_reported(sched, u_des, request_status, mu, mu_ok):
    u, info = sched.step(X_OK, u_des, mu)
    schedule = Status.OK if mu_ok else Status.ERR_SCHEDULE_RANGE
    assert info.schedule_status == schedule
    if request_status != Status.OK:
        assert info.status == request_status  # not overwritten by the schedule's
    else:
        assert info.status == schedule
    assert np.all(np.isfinite(u))
    # the same answer as the repaired request at the mu the filter used
    lim = sched.limits
    fixed = [0.0 if not math.isfinite(v) else max(-m, min(m, v))
             for v, m in zip(u_des, (lim["delta_rate_max"], lim["tau_rate_max"]))]
    rng = sched.schedule_range
    mu_used = rng["mu_lo"] if not math.isfinite(mu) else min(max(mu, rng["mu_lo"]), rng["mu_hi"])
    u_ref, info_ref = sched.step(X_OK, fixed, mu_used)
    assert info_ref.status == Status.OK and info_ref.schedule_status == Status.OK
    np.testing.assert_array_equal(u, u_ref)  # exact: same-machine


def test_schedule_status_with_speed_out_of_range_and_bad_state(sched):
    x_fast = [0.2, -0.2, 20.0, 0.0, 300.0]  # V beyond the ellipse schedule's v_hi, in [limits]
    _, info = sched.step(x_fast, [math.nan, 0.0], 0.3)
    assert info.status == Status.ERR_REQUEST_NONFINITE
    if sched.variant == "backup":  # the rollout takes mu only: no speed range of its own
        assert sched.schedule_range["v_hi"] == sched.limits["v_max"]  # exact: codegen-text
        assert info.schedule_status == Status.OK
    else:
        assert sched.schedule_range["v_hi"] < x_fast[2]
        assert info.schedule_status == Status.ERR_SCHEDULE_RANGE
    _, info = sched.step([math.nan] * 5, U_OK, math.nan)  # a bad state owns status
    assert info.status == Status.ERR_STATE_NONFINITE
    assert info.schedule_status == Status.ERR_SCHEDULE_RANGE
    _, info = sched.step([0.2, -0.2, 0.5, 0.0, 300.0], U_OK, 0.3)  # too slow for both
    assert info.status == Status.ERR_SPEED_LOW
    assert info.schedule_status == Status.ERR_SCHEDULE_RANGE
    _, info = sched.step(X_OK, U_OK, 0.3)
    assert info.status == Status.OK and info.schedule_status == Status.OK


def test_scheduled_batch_carries_both_statuses(sched):
    X = np.tile(X_OK, (4, 1))
    U = np.array([U_OK, [math.nan, 0.0], [50.0, 0.0], U_OK])
    mus = [0.3, math.nan, 2.0, 0.1]
    u, info = sched.step_batch(X, U, mus)
    assert list(info["status"]) == [Status.OK, Status.ERR_REQUEST_NONFINITE,
                                    Status.ERR_REQUEST_RANGE, Status.ERR_SCHEDULE_RANGE]
    assert list(info["schedule_status"]) == [Status.OK] + [Status.ERR_SCHEDULE_RANGE] * 3
    for i in range(4):
        one_u, one = sched.step(X[i], U[i], mus[i])
        np.testing.assert_array_equal(one_u, u[i])  # exact: same-machine
        assert (one.status, one.schedule_status, one.clipped) == (
            info["status"][i], info["schedule_status"][i], info["clipped"][i] == 1)


def test_fixed_filter_has_no_schedule_status(boxed_filter):
    assert boxed_filter.step(X_OK, U_OK)[1].schedule_status is None
    assert "schedule_status" not in boxed_filter._info_dtype.names


def test_info_dtype_matches_the_c_struct(boxed_filter, sched):
    for f in (boxed_filter, sched):
        fields = dict(f._ffi.typeof(f._info_type).fields)
        assert list(f._info_dtype.names) == list(fields)
        for name, field in fields.items():
            assert f._info_dtype.fields[name][1] == field.offset  # exact: integer
        assert f._info_dtype.itemsize == f._ffi.sizeof(f._info_type)
