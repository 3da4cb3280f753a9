"""The filter's model without atan2 or tan (symbolic/model.py: the tire on the wheels'
velocities, the body's angles by the difference identities) against the reference form the
simulated car keeps (atan2 slip angles, the tire in tan alpha, each sine and cosine by its own
call), over random states that cover both tire branches on both axles, wheels rolling
backward, |beta| up to pi and steering far past its limit.

Tolerance: 1e-10 relative to the value plus 1e-10 of each output's unit (1 rad/s^2, 1 rad/s,
1 m/s^2): the two forms are the same function computed by different roundings (measured: within
5e-14 here). The derivatives (CasADi AD of each form) to 1e-8 away from the tire's branch
boundary (the tire is C^1 there, not C^2).
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from slipguard.symbolic.model import (body_dynamics, drift_dynamics, lateral_force,
                                      lateral_force_of_velocity, reference_angles, slip_angles,
                                      state_symbol, wheel_velocities)
from slipguard.vehicles.config import load_vehicle

RTOL = 1e-10


def reference_drift_dynamics(x, vehicle, mu):
    """f(x) of eq. (r) in the reference form (the simulated car's expressions at static loads,
    ideal actuators): what the model computed before the rewrite."""
    r, beta, V, delta, tau = (x[i] for i in range(5))
    alpha_f, alpha_r = slip_angles(r, beta, V, delta, vehicle.lf, vehicle.lr)
    Fx_r = ca.fmin(ca.fmax(tau / vehicle.rw, -mu * vehicle.Fz_r), mu * vehicle.Fz_r)
    Fy_max_r = ca.sqrt((mu * vehicle.Fz_r) ** 2 - vehicle.gamma * Fx_r**2)
    Fy_f = lateral_force(alpha_f, mu * vehicle.Fz_f, vehicle.Cf)
    Fy_r = lateral_force(alpha_r, Fy_max_r, vehicle.Cr)
    out = body_dynamics(r, V, reference_angles(beta, delta), Fx_r, Fy_f, Fy_r, vehicle.m,
                        vehicle.Iz, vehicle.lf, vehicle.lr)
    return ca.vertcat(*out, 0, 0), alpha_f, alpha_r


@pytest.fixture(scope="module")
def forms():
    vehicle = load_vehicle().vehicle
    x, mu = state_symbol(), ca.SX.sym("mu")
    ref, alpha_f, alpha_r = reference_drift_dynamics(x, vehicle, mu)
    new = drift_dynamics(x, vehicle, mu=mu)
    fun = ca.Function("forms", [x, mu], [new[:3], ref[:3], ca.jacobian(new[:3], x),
                                         ca.jacobian(ref[:3], x), alpha_f, alpha_r])
    return vehicle, fun


def states(n, seed, beta_max=np.pi, delta_max=1.2):
    """Random states, half of them wide (r in +-3 rad/s, beta in +-beta_max, delta in
    +-delta_max, tau +-1.5x the rear friction limit) and half near the grip region (r +-1,
    beta and delta +-0.3, tau +-1000 N m); V 0.5-25 m/s, mu 0.1-1.2."""
    rng = np.random.default_rng(seed)
    wide, near = n // 2, n - n // 2
    X = np.vstack([
        np.column_stack([rng.uniform(-3, 3, wide), rng.uniform(-beta_max, beta_max, wide),
                         rng.uniform(0.5, 25, wide), rng.uniform(-delta_max, delta_max, wide),
                         rng.uniform(-2500, 2500, wide)]),
        np.column_stack([rng.uniform(-1, 1, near), rng.uniform(-0.3, 0.3, near),
                         rng.uniform(0.5, 25, near), rng.uniform(-0.3, 0.3, near),
                         rng.uniform(-1000, 1000, near)])])
    return X, rng.uniform(0.1, 1.2, n)


def evaluate(fun, X, mus):
    out = [fun(x, mu) for x, mu in zip(X, mus)]
    return [np.array([np.array(o[i]).ravel() for o in out]) for i in range(6)]


@pytest.mark.slow
def test_the_rewrite_is_the_reference_wherever_the_slip_angle_is_within_pi(forms):
    vehicle, fun = forms
    X, mus = states(20000, 1)
    new, ref, _, _, alpha_f, alpha_r = evaluate(fun, X, mus)
    alpha_f, alpha_r = alpha_f.ravel(), alpha_r.ravel()
    inside = np.abs(alpha_f) <= np.pi
    tol = RTOL * (np.abs(ref) + 1.0)
    assert (np.abs(new - ref)[inside] <= tol[inside]).all()
    # the sample covers what the rewrite must get right: both branches on both axles, wheels
    # rolling backward (|alpha| > pi/2), and the front past +-pi where the two forms part
    grip_f = (3 * mus * vehicle.Fz_f / vehicle.Cf > np.abs(np.tan(alpha_f))) \
        & (np.abs(alpha_f) < np.pi / 2)
    grip_r = (3 * mus * vehicle.Fz_r * np.sqrt(1 - vehicle.gamma) / vehicle.Cr
              > np.abs(np.tan(alpha_r))) & (np.abs(alpha_r) < np.pi / 2)  # grip at any torque
    assert 0.02 < grip_f.mean() < 0.98 and 0.02 < grip_r.mean() < 0.98
    assert (np.abs(alpha_f) > np.pi / 2).mean() > 0.1 and (np.abs(alpha_r) > np.pi / 2).mean() > 0.1
    assert (~inside).sum() > 100


def test_past_pi_the_rewrite_keeps_the_force_against_the_lateral_velocity(forms):
    """Where atan2's angle minus delta passes +-pi, sgn(alpha) would push the front tire along
    its lateral velocity; the rewrite's force opposes it (the definition on that branch)."""
    vehicle, _ = forms
    v_fwd, v_lat, fy_max = ca.SX.sym("u"), ca.SX.sym("v"), ca.SX.sym("F")
    force = ca.Function("f", [v_fwd, v_lat, fy_max],
                        [lateral_force_of_velocity(v_fwd, v_lat, fy_max, vehicle.Cf)])
    rng = np.random.default_rng(2)
    for _ in range(2000):
        u, v, F = rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(500, 8000)
        fy = float(force(u, v, F))
        assert fy * v <= 0 and abs(fy) <= F * (1 + 1e-12)
        if u <= 0:  # a wheel rolling backward slides
            assert fy == -F * np.sign(v)  # exact: same-machine (the slide branch is -F sgn(v_lat))
    # the example, |alpha_f| > pi/2 at |beta| < pi/2: both forms slide, same force
    _, fun = forms
    x = np.array([0.0, 1.2, 10.0, -0.71, 0.0])
    new, ref, _, _, alpha_f, _ = evaluate(fun, [x], [0.9])
    assert abs(alpha_f.item()) > np.pi / 2
    np.testing.assert_allclose(new, ref, rtol=RTOL, atol=RTOL)


def test_the_derivatives_match_away_from_the_branch_boundary(forms):
    vehicle, fun = forms
    X, mus = states(5000, 3, beta_max=1.2, delta_max=0.6)
    _, _, jac_new, jac_ref, alpha_f, alpha_r = evaluate(fun, X, mus)
    # keep points off the sliding angle and the rear's friction limit by a margin
    lim_f = 3 * mus * vehicle.Fz_f / vehicle.Cf
    clear = (np.abs(np.abs(np.tan(alpha_f.ravel())) - lim_f) > 0.02 * lim_f) \
        & (np.abs(alpha_f.ravel()) < np.pi / 2 - 0.05) & (np.abs(alpha_r.ravel()) < np.pi / 2 - 0.05)
    assert clear.mean() > 0.5
    np.testing.assert_allclose(jac_new[clear], jac_ref[clear], rtol=1e-8, atol=1e-8)


def test_wheel_velocities_give_the_slip_angles_tangent():
    rng = np.random.default_rng(4)
    r, beta, V, delta = rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(1, 20), \
        rng.uniform(-0.6, 0.6)
    lf, lr = 1.2, 1.4
    (uf, vf), (ur, vr) = wheel_velocities(r, V, np.sin(beta), np.cos(beta), np.sin(delta),
                                          np.cos(delta), lf, lr)
    alpha_f, alpha_r = slip_angles(r, beta, V, delta, lf, lr)
    np.testing.assert_allclose([vf / uf, vr / ur], [np.tan(float(alpha_f)), np.tan(float(alpha_r))],
                               rtol=1e-12)
    np.testing.assert_allclose([np.hypot(uf, vf), np.hypot(ur, vr)],
                               [np.hypot(V * np.cos(beta), V * np.sin(beta) + lf * r),
                                np.hypot(V * np.cos(beta), V * np.sin(beta) - lr * r)], rtol=1e-12)
