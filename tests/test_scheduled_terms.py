"""The scheduled one-step filter's Lie derivatives (vehicles/marty-bounded.toml: the ellipse
scheduled on speed and friction) through the Taylor model equal CasADi's direct
differentiation of h(x, mu), and the generated C (slipguard_bounded_sched_) equals both: over
random states, frictions, all four tire-branch combinations, the speed holds' edges and speeds
outside the range. (The default file's scheduled build is the look-ahead method's rollout at mu,
with no ellipse schedule: tests/test_backup.py.)"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from numpy_model import NumpyModel

import slipguard
from slipguard.symbolic.barrier import lie_terms
from slipguard.symbolic.model import drift_dynamics, input_matrix, state_symbol
from slipguard.symbolic.schedule_file import load_schedule
from slipguard.symbolic.schedule_form import v_lo_of
from slipguard.symbolic.spec import build_scheduled_spec, scheduled_barrier
from slipguard.vehicles.config import BOUNDED_VEHICLE, load_vehicle

TAYLOR_RTOL = 1e-9  # Taylor model against direct differentiation (both double, same math)
C_RTOL = 1e-9  # generated C against CasADi


@pytest.fixture(scope="module")
def functions():
    config = load_vehicle(BOUNDED_VEHICLE)
    schedule = load_schedule(config.schedule_path)
    x, mu = state_symbol(), ca.SX.sym("mu")
    f = drift_dynamics(x, config.vehicle, mu=mu)
    lie = lie_terms(scheduled_barrier(x, mu, config, schedule), x, f, input_matrix())
    direct = ca.Function("direct", [x, mu], [ca.densify(ca.vertcat(
        lie.h, lie.lfh, lie.lf2h, lie.lglfh.T))])
    return direct, build_scheduled_spec(config, schedule).terms, schedule


def _cases(rng, schedule, n):
    """(x, mu) rows: random over and beyond the range, and on the speed floor's edge."""
    rows = []
    for k in range(n):
        mu = rng.uniform(0.15, 1.1)
        if k % 4 == 0:  # within a few smoothing widths of the speed floor
            V = float(v_lo_of(np.clip(mu, 0.2, 1.0), schedule)) + rng.uniform(-0.2, 0.2)
            V = max(V, 4.0 + rng.uniform(-0.2, 0.2))
        elif k % 4 == 1:  # around the top of the range
            V = 14.0 + rng.uniform(-0.3, 0.3)
        else:
            V = rng.uniform(1.5, 25.0)
        rows.append((np.array([rng.uniform(-1.5, 1.5), rng.uniform(-1.2, 1.2), V,
                               rng.uniform(-0.7, 0.7), rng.uniform(-1500.0, 1500.0)]), mu))
    return rows


def test_taylor_model_equals_direct_differentiation(functions):
    direct, taylor, schedule = functions
    fixed = slipguard.SafetyFilter.bounded()
    rng = np.random.default_rng(31)
    branches = set()
    for x, mu in _cases(rng, schedule, 4000):
        want = np.array(direct(x, mu)).ravel()
        got = np.array(taylor(x, mu)).ravel()
        scale = np.maximum(np.abs(want), 1e-6 * max(1.0, np.abs(want).max()))
        assert np.all(np.abs(got - want) <= TAYLOR_RTOL * scale), (x, mu, got, want)
        if len(branches) < 4:
            model = NumpyModel(dict(fixed.vehicle, mu=mu), fixed.ellipse)
            branches.add(tuple(bool(b) for b in model.branch(x)[:2]))
    assert len(branches) == 4  # grip/slide on both axles were all exercised


def test_generated_c_equals_casadi(functions):
    direct, _, schedule = functions
    sched = slipguard.ScheduledFilter.bounded()
    rng = np.random.default_rng(32)
    for x, mu in _cases(rng, schedule, 2000):
        if not (1.0 <= x[2] <= 40.0):
            continue
        mu_used = min(max(mu, 0.2), 1.0)  # the C clips an out-of-range estimate (status 9)
        want = np.array(direct(x, mu_used)).ravel()
        got = np.concatenate([np.atleast_1d(v) for v in sched.terms(x, mu)])
        scale = np.maximum(np.abs(want), 1e-6 * max(1.0, np.abs(want).max()))
        assert np.all(np.abs(got - want) <= C_RTOL * scale), (x, mu, got, want)


def test_torque_keeps_its_authority_at_the_top_of_the_box():
    """At the friction limit the rear force is clamped and L_gL_f h has no torque entry (the
    filter could not take torque away there); the box of both filters ends just below it."""
    fixed, sched = slipguard.SafetyFilter.bounded(), slipguard.ScheduledFilter.bounded()
    v = fixed.vehicle
    x = np.array([0.341, -0.562, 5.76, -0.448, 0.0])  # deep in a drift, torque set below
    for mu in (0.3, 0.6):
        limit = mu * v["m"] * v["g"] * v["lf"] / (v["lf"] + v["lr"]) * v["rw"]
        top = sched.input_bounds["tau_per_mu"] * mu
        assert top < limit
        x[4] = top
        assert abs(sched.terms(x, mu)[3][1]) > 1e-4, mu
        x[4] = limit
        assert sched.terms(x, mu)[3][1] == 0.0, mu  # exact: structural-zero
    x[4] = fixed.input_bounds["tau_hi"]
    assert abs(fixed.terms(x)[3][1]) > 1e-4
