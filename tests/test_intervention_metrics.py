"""The intervention metrics (slipguard.sim.metrics) on runs whose answer is known by hand, the
numpy recovery policy (slipguard.sim.policy) against CasADi's, and the metrics of a real run."""
from __future__ import annotations

import numpy as np
import pytest

from slipguard.sim.loop import Log
from slipguard.sim.metrics import (intervention, intervention_figures, intervention_sums,
                                   live_steps, takeover_mask)
from slipguard.sim.policy import RecoveryPolicy
from slipguard.symbolic.backup import policy_function
from slipguard.vehicles.backup import load_backup_settings
from slipguard.vehicles.config import load_vehicle

DT = 0.005
W = (1.0, 5e-7)


def _log(u_des, u, blend=None, clipped=None, beta=None, cmd_angle=None) -> Log:
    n = len(u)
    x = np.zeros((n, 5))
    x[:, 2] = 7.0
    if beta is not None:
        x[:, 1] = beta
    cmd = np.zeros((n, 2))
    if cmd_angle is not None:
        cmd[:, 0] = cmd_angle
    z = np.zeros(n)
    return Log(t=np.arange(n) * DT, x=x, x_meas=x.copy(), ask=np.zeros((n, 2)),
               driver_cmd=np.zeros((n, 2)), u_des=np.asarray(u_des, float),
               u=np.asarray(u, float), cmd_des=cmd.copy(), cmd=cmd, h=z.copy(),
               active=z.astype(bool), recovery=z.astype(bool),
               clipped=np.zeros(n, bool) if clipped is None else np.asarray(clipped),
               blend=z.copy() if blend is None else np.asarray(blend, float), x_filter=x.copy(),
               slack=z.copy(), status=z.astype(int), step_ns=z.copy(),
               meta={"dt": DT, "steering_ratio": 15.0})


def _policy_at(u_b):
    """A stand-in policy: the same u_b at every state."""
    return lambda x: np.tile(np.asarray(u_b, float), (len(x), 1))


def test_takeover_by_blend_and_by_share():
    u_des = np.array([[1.0, 0.0]] * 4)
    u_b = np.array([[-3.0, 0.0]] * 4)  # reach 4 rad/s
    u = np.array([[1.0, 0.0], [-0.9, 0.0], [-1.1, 0.0], [0.0, 0.0]])  # share 0, .475, .525, .25
    blend = np.array([0.95, 0.0, 0.0, 0.0])
    got = takeover_mask(u, u_des, u_b, blend, np.zeros(4, bool), W)
    assert got.tolist() == [True, False, True, False]
    # a box clip alone (barrier inactive) is not a takeover, and passing through never is
    got = takeover_mask(u, u_des, u_des, np.zeros(4), np.array([False, False, True, False]), W)
    assert got.tolist() == [False, True, False, True]


def test_switches_roughness_jitter_and_correction():
    n = 200
    u_des = np.column_stack([np.linspace(0.0, 1.0, n), np.zeros(n)])  # sum |du_des| = 1
    u = u_des.copy()
    u[50:100, 0] = -2.9  # a 50-step takeover against u_b = -3 (share ~0.98)
    angle = np.zeros(n)
    angle[10] = 0.01  # one spike: second differences 0.01, -0.02, 0.01
    s = intervention_sums(_log(u_des, u, cmd_angle=angle), _policy_at([-3.0, 0.0]), W)
    assert s["live_steps"] == n and s["takeover_steps"] == 50 and s["switches"] == 2
    fig = intervention_figures([s])
    assert fig["takeover"] == pytest.approx(0.25)
    assert fig["switches_per_s"] == pytest.approx(2 / (n * DT))
    # the request's own changes outside the takeover, and the two jumps into and out of it
    moved = ((u_des[49, 0] - u_des[0, 0]) + abs(-2.9 - u_des[49, 0]) + abs(u_des[100, 0] + 2.9)
             + (u_des[-1, 0] - u_des[100, 0]))
    assert fig["steer_roughness"] == pytest.approx(moved / 1.0, rel=1e-9)
    assert fig["angle_jitter_rad"] == pytest.approx(np.sqrt((0.01**2 * 2 + 0.02**2) / (n - 2)))
    corr = np.abs(u[:, 0] - u_des[:, 0]).sum() / n
    assert fig["mean_correction"] == pytest.approx(corr)


def test_live_steps_end_at_the_spin_and_spun_runs_leave_the_roughness_pool():
    n = 100
    beta = np.zeros(n)
    beta[60:] = 1.3
    assert live_steps(_log(np.zeros((n, 2)), np.zeros((n, 2)), beta=beta).x) == 60
    calm = _log(np.column_stack([np.linspace(0, 1, n), np.zeros(n)]),
                np.column_stack([np.linspace(0, 1, n), np.zeros(n)]))
    rough = _log(np.column_stack([np.linspace(0, 1, n), np.zeros(n)]),
                 np.column_stack([np.tile([0.0, 5.0], n // 2), np.zeros(n)]), beta=beta)
    policy = _policy_at([-3.0, 0.0])
    both = [intervention_sums(calm, policy, W), intervention_sums(rough, policy, W)]
    assert intervention_figures(both, [False, True])["steer_roughness"] == pytest.approx(1.0)
    assert intervention_figures(both, [False, False])["steer_roughness"] > 10
    assert np.isnan(intervention(rough, policy, W)["steer_roughness"])  # it spun


def test_numpy_policy_is_casadis(default_filter):
    """sim.policy's u_b against CasADi's policy (symbolic/backup.py) in the box."""
    f = default_filter
    config = load_vehicle(f.vehicle_file)
    ref = policy_function(config, load_backup_settings(config))
    pol = RecoveryPolicy.of(f)
    rng = np.random.default_rng(5)
    X = np.column_stack([rng.uniform(-1.5, 1.5, 300), rng.uniform(-0.9, 0.9, 300),
                         rng.uniform(2.0, 20.0, 300), rng.uniform(-0.71, 0.71, 300),
                         rng.uniform(0.0, 850.0, 300)])
    got = pol(X)
    for x, g in zip(X, got):
        lo = np.array([(-0.71 - x[3]) / f.dt, (0.0 - x[4]) / f.dt])
        hi = np.array([(0.71 - x[3]) / f.dt, (f.input_bounds["tau_hi"] - x[4]) / f.dt])
        np.testing.assert_allclose(g, np.clip(np.array(ref(x)).ravel(), lo, hi), rtol=1e-12,
                                   atol=1e-9)
    with pytest.raises(ValueError, match="no recovery policy"):
        RecoveryPolicy.of(type("F", (), {"backup": None, "input_bounds": None})())


def test_a_real_run_reports_the_blend(default_filter):
    """The loop logs the default filter's blend and the state it handed the filter; a run that
    drives into the limit blends, and a recovery step has blend 1."""
    from slipguard.campaign import episode_log

    log = episode_log("fixed", 20_000, 0)
    assert np.all((log.blend >= 0) & (log.blend <= 1))
    assert (log.blend[log.recovery] == 1.0).all()  # exact: pass-through (documented constant)
    assert ((log.blend > 0) & (log.blend < 1)).sum() > 100
    assert np.isfinite(log.x_filter).all()
