"""The rollout's body frame (symbolic/backup.py ``stage_map``): its RK4 steps integrate the
model in the CG's body-frame velocity (vx, vy) = V (cos beta, sin beta) instead of (beta, V),
with delta's sines and cosines turned by a series inside each step.

- ``model.body_frame_dynamics`` is ``drift_dynamics`` in those coordinates (the chain rule
  vx_dot = V_dot cos beta - V beta_dot sin beta, vy_dot = V_dot sin beta + V beta_dot cos beta)
  over states covering both tire branches on both axles, wheels rolling backward, |beta| up to
  pi: the same function by other roundings, to 1e-10 relative plus 1e-10 of each unit.
- ``turned`` against libm's sine and cosine of the sum, over |step| up to MAX_TURN: within
  its truncation (below 1e-17 by ``turn_terms``) plus roundings (a few units in the last
  place), at the default's bound (a 0.05 s step), at 0.3 rad (a 0.1 s step) and at MAX_TURN.
- The rollout the C carries in z = (r, vx, vy, delta, tau) (``stage_functions``: entry, stage,
  point) is ``stage_map``'s, which converts back to (beta, V) after every stage, up to rounding;
  the entry's adjoint is the transposed Jacobian of (vx, vy) = V (cos beta, sin beta); the
  point's gradient function against differences of its values.
- The float build's stage (fewer terms of delta's series, TURN_TRUNCATION_SINGLE) against the
  double's, both in double: within 1e-11, invisible under float's roundings.
- The rollout against the (beta, V) one (``reference_stage_map``, the rollout before the body
  frame): both against the same 1 ms RK4 rollout (a discretisation in other coordinates, so
  the errors differ, but not by much), and h_b's change between the two, bounded at what was
  measured (docs/benchmark.md quotes both).
"""
from __future__ import annotations

import casadi as ca
import dataclasses
import numpy as np
import pytest

from slipguard.bench import bench_states
from slipguard.bindings.filter import SafetyFilter
from slipguard.sim.policy import power_sign as numpy_power_sign
from slipguard.symbolic.backup import (MAX_TURN, TURN_TRUNCATION_SINGLE, power_sign,
                                       reference_stage_map, rollout_barrier, rollout_error,
                                       smooth_sign, stage_functions, stage_map, turn_terms,
                                       turned)
from slipguard.symbolic.model import body_frame_dynamics, drift_dynamics, state_symbol
from slipguard.vehicles.config import load_vehicle
from test_slip_rewrite import states

RTOL = 1e-10


def test_body_frame_dynamics_is_the_model_in_other_coordinates():
    vehicle = load_vehicle().vehicle
    x, mu = state_symbol(), ca.SX.sym("mu")
    r, beta, V, delta, tau = (x[i] for i in range(5))
    z = ca.vertcat(r, V * ca.cos(beta), V * ca.sin(beta), delta, tau)
    f = drift_dynamics(x, vehicle, mu=mu)
    chain = ca.vertcat(f[0], f[2] * ca.cos(beta) - V * f[1] * ca.sin(beta),
                       f[2] * ca.sin(beta) + V * f[1] * ca.cos(beta))
    body = body_frame_dynamics(z, ca.sin(delta), ca.cos(delta), vehicle, mu)
    fun = ca.Function("forms", [x, mu], [body, chain])
    X, mus = states(20000, 5)
    worst = 0.0
    for xk, m in zip(X, mus):
        got, want = (np.array(v).ravel() for v in fun(xk, m))
        assert np.all(np.abs(got - want) <= RTOL * (np.abs(want) + 1.0))
        worst = max(worst, float(np.max(np.abs(got - want) / (np.abs(want) + 1.0))))
    print(f"body frame against the chain rule: worst {worst:.2g} relative")


@pytest.mark.parametrize("bound", [0.15, 0.3, MAX_TURN])
def test_turned_is_the_sine_and_cosine_of_the_sum(bound):
    rng = np.random.default_rng(6)
    a = rng.uniform(-4.0, 4.0, 200_000)
    step = rng.uniform(-bound, bound, a.size)
    s, c = turned(np.sin(a), np.cos(a), step, turn_terms(bound))
    err = max(np.abs(s - np.sin(a + step)).max(), np.abs(c - np.cos(a + step)).max())
    print(f"turned against libm, |step| <= {bound}: {turn_terms(bound)} terms, worst {err:.2g}")
    assert err < 1e-15  # the truncation is below 1e-17, the rest the sum formula's roundings
    assert turn_terms(0.15) == 6 and turn_terms(0.3) == 7  # the default's 0.05 s, 0.1 s steps


def test_a_step_that_turns_delta_past_the_series_range_is_refused():
    config = load_vehicle()
    s = dataclasses.replace(config.backup, horizon=1.5, stages=4)  # 0.375 s: up to 1.1 rad a step
    with pytest.raises(ValueError, match="turns delta"):
        stage_map(state_symbol(), config, s)


@pytest.fixture(scope="module")
def config():
    return load_vehicle()


def test_the_body_frame_rollout_is_as_accurate_as_the_sideslip_one(config):
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(-1.2, 1.2, 24), rng.uniform(-0.9, 0.9, 24),
                         rng.uniform(3.0, 14.0, 24), rng.uniform(-0.71, 0.71, 24),
                         rng.uniform(0.0, 850.0, 24)])
    body = rollout_error(config, X)
    side = rollout_error(config, X, stage=reference_stage_map)
    print(f"rollout error (r, beta) vs 1 ms RK4: body frame {body:.4g}, (beta, V) {side:.4g}")
    assert body < 0.05 and abs(body - side) <= 0.1 * side


def test_the_barrier_moves_little_between_the_two_rollouts(config):
    """h_b of the body-frame rollout against the (beta, V) one at the bench states (both
    unrolled in CasADi, the file's friction): the change a discretisation in other coordinates
    makes, bounded at about twice what was measured."""
    x = state_symbol()
    s = config.backup
    hb = ca.Function("hb", [x], [rollout_barrier(x, config, s)[0],
                                 rollout_barrier(x, config, s, stage=reference_stage_map)[0]])
    X, _ = bench_states(SafetyFilter(), 400)
    diff = np.array([np.subtract(*[float(v) for v in hb(xk)]) for xk in X])
    print(f"h_b body frame - (beta, V): median |.| {np.median(np.abs(diff)):.2g}, worst "
          f"{np.abs(diff).max():.2g}")
    assert np.abs(diff).max() < 2e-4 and np.median(np.abs(diff)) < 1e-6  # 9.3e-5, 5.8e-8


def test_the_carried_rollout_is_the_converted_one_up_to_rounding(config):
    """The C's rollout, carried in z from stage to stage (the entry, stage and point Functions
    it is emitted from), against ``rollout_barrier`` (``stage_map``: back to (beta, V) after
    each stage): the same values up to rounding, the soft-min and its points alike; and the
    entry's adjoint against dz_0/dx written out."""
    s = config.backup
    entry, entry_adjoint, stage, _, point, point_gradient = stage_functions(config, s)
    x = state_symbol()
    hb = ca.Function("hb", [x], [rollout_barrier(x, config, s)[0]])
    X, _ = bench_states(SafetyFilter(), 100)
    rng = np.random.default_rng(11)
    worst = 0.0
    for xk in X:
        zk, values = np.array(entry(xk)).ravel(), []
        for _ in range(s.stages):
            values.append(float(point(zk, np.arctan2(zk[2], zk[1]))[0]))
            zk = np.array(stage(zk)).ravel()
        values.append(float(point(zk, np.arctan2(zk[2], zk[1]))[1]))
        v = np.array(values)
        carried = v.min() - np.log(np.exp(-s.kappa * (v - v.min())).sum()) / s.kappa
        worst = max(worst, abs(carried - float(hb(xk))))
        beta, speed = xk[1], xk[2]
        lam = rng.normal(size=5)
        jac = np.array([[1, 0, 0, 0, 0],
                        [0, -speed * np.sin(beta), np.cos(beta), 0, 0],
                        [0, speed * np.cos(beta), np.sin(beta), 0, 0],
                        [0, 0, 0, 1, 0], [0, 0, 0, 0, 1]], dtype=float)
        np.testing.assert_allclose(np.array(entry_adjoint(xk, lam)).ravel(), jac.T @ lam,
                                   rtol=1e-14, atol=1e-14 * (1 + speed))
        # the point's gradient (the backward sweep's, at the kept beta) against central
        # differences of both of its values, beta taken again at each shifted point (h and
        # h_T differ by a constant, so they share it)
        def values(z):
            return np.array(point(z, np.arctan2(z[2], z[1]))).ravel()
        grad = np.array(point_gradient(zk, np.arctan2(zk[2], zk[1]))).ravel()
        for i in range(5):
            dz = np.zeros(5)
            dz[i] = 1e-6 * (1 + abs(zk[i]))
            fd = (values(zk + dz) - values(zk - dz)) / (2 * dz[i])
            np.testing.assert_allclose(fd, [grad[i], grad[i]], rtol=1e-6, atol=1e-7)
    print(f"h_b carried in z against converted each stage: worst {worst:.2g}")
    assert worst < 1e-12


def test_the_float_builds_stage_differs_from_the_doubles_by_its_series_alone(config):
    """The float build's stage takes fewer terms of delta's series (TURN_TRUNCATION_SINGLE, a
    tenth of float's unit roundoff): evaluated in double, it stays within 1e-11 of the
    double build's stage on the bench's states rolled out (1.3e-13 measured), far under
    float's 6e-8 roundings."""
    s = config.backup
    assert turn_terms(s.step * s.delta_rate, TURN_TRUNCATION_SINGLE) == 4
    entry, _, double, *_ = stage_functions(config, s)
    single = stage_functions(config, s, single=True)[2]
    assert single.n_instructions() < double.n_instructions()
    X, _ = bench_states(SafetyFilter(), 100)
    worst = 0.0
    for xk in X:
        zk = np.array(entry(xk)).ravel()
        for _ in range(s.stages):
            a, b = np.array(double(zk)).ravel(), np.array(single(zk)).ravel()
            worst = max(worst, float(np.max(np.abs(a - b) / (1 + np.abs(a)))))
            zk = a
    print(f"float build's stage against the double's, in double: worst {worst:.2g}")
    assert worst < 1e-11


@pytest.mark.parametrize("power", [2, 4, 8, 16])
def test_the_countersteer_signs_power_against_numpy(power):
    """``power_sign`` (CasADi: squarings and square roots) against the numpy policy's
    z / (1 + |z|^p)^(1/p), which the intervention metrics use; p = 2 is ``smooth_sign``
    itself, the same expression (the default's generated C does not change with the key)."""
    z = ca.SX.sym("z")
    fun = ca.Function("s", [z], [power_sign(z, power)])
    grid = np.sort(np.concatenate([np.linspace(-6.0, 6.0, 2001), [-50.0, 1e-9, 50.0]]))
    got = np.array([float(fun(v)) for v in grid])
    np.testing.assert_allclose(got, numpy_power_sign(grid, power), rtol=1e-14, atol=1e-15)
    assert np.all(np.abs(got) <= 1) and np.all(np.diff(got) >= 0)  # a sign: odd, monotonic
    assert np.all(np.diff(got[np.abs(grid) < 1]) > 0)
    if power == 2:
        assert ca.is_equal(ca.simplify(power_sign(z, 2)), ca.simplify(smooth_sign(z)), 10)


# Butcher tableaux (a, b) of the rollout's integrators, written out here from the literature
# (classical RK4; Ralston 1962's third-order method), not from symbolic/backup.py
TABLEAUX = {"rk4": ([[], [0.5], [0.0, 0.5], [0.0, 0.0, 1.0]], [1 / 6, 1 / 3, 1 / 3, 1 / 6]),
            "rk3": ([[], [0.5], [0.0, 0.75]], [2 / 9, 1 / 3, 4 / 9])}


@pytest.mark.parametrize("method", sorted(TABLEAUX))
def test_each_integrators_stage_is_its_tableau(config, method):
    """``body_stage`` under ``[backup] integrator = method`` is that method's explicit
    Runge-Kutta step: against the tableau applied here to the body-frame closed loop, with
    libm's sine and cosine of delta at every inner point where the stage turns them by a series
    (so within the series' truncation, below 1e-17, plus roundings), on the bench's states
    rolled out; and rk3 takes three evaluations of the closed loop where rk4 takes four."""
    from slipguard.symbolic.backup import _body_closed_loop, body_stage
    s = dataclasses.replace(config.backup, integrator=method)
    z = ca.SX.sym("z", 5)
    stage = ca.Function("stage", [z], [body_stage(z, config, s)])
    loop = ca.Function("loop", [z], [_body_closed_loop(z, ca.sin(z[3]), ca.cos(z[3]), config,
                                                       s, None)])
    a, b = TABLEAUX[method]
    entry = stage_functions(config, config.backup)[0]
    X, _ = bench_states(SafetyFilter(), 40)
    worst = 0.0
    for xk in X:
        zk = np.array(entry(xk)).ravel()
        for _ in range(s.stages):
            ks = []
            for row in a:
                ks.append(np.array(loop(zk + s.step * sum(
                    (aij * kj for aij, kj in zip(row, ks)), np.zeros(5)))).ravel())
            expected = zk + s.step * sum(bi * ki for bi, ki in zip(b, ks))
            got = np.array(stage(zk)).ravel()
            worst = max(worst, float(np.max(np.abs(got - expected) / (1 + np.abs(expected)))))
            zk = got
    print(f"{method} stage against its tableau: worst {worst:.2g}")
    assert worst < 1e-12
    if method == "rk3":
        four = ca.Function("s4", [z], [body_stage(z, config, dataclasses.replace(
            s, integrator="rk4"))])
        assert stage.n_instructions() < 0.8 * four.n_instructions()
