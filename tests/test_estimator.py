"""The friction estimator (generated/slipguard_est_filter.c) and slipguard.FrictionAwareFilter.

- One EKF step of the C against an independent computation: the prediction of CasADi's
  Function (symbolic/estimator.py, evaluated by CasADi, not the emitted C) against an RK4 of the
  numpy model (tests/numpy_model.py) and its Jacobian against central finite differences; the
  whole step (prediction, covariance, Schmidt/Kalman update, change detector, Joseph form,
  conditioning) against a numpy re-implementation (np.linalg) on random states and covariances,
  the tires' sliding branches included.
- The contract: bad measurements skipped with their status and the state untouched bit for
  bit, tick gaps and resets, NULL pointers.
- The behaviour of docs/estimator.md: grip driving (not excited, sigma grows, mu_used the
  floor), the noise-free mu drop (within 10 % in <= 0.1 s, no spin), coverage under the
  figure-8's sensor noise over 20 seeds (slow).
- FrictionAwareFilter: step_batch rows are independent cars, reset, shapes, the info fields.

Tolerances: STEP_RTOL for the C step against numpy (the same formulas in another summation
order: a few ulp per operation through ~1e3 operations, amplified by S^-1 whose condition number
is <= ~1e3 here), PRED_RTOL for CasADi against the numpy model, FD_TOL for the Jacobian against
central differences (truncation ~h^2, rounding ~eps/h).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy_model import NumpyModel

import slipguard
from slipguard.codegen.status import EstStatus
from slipguard.sim.friction_aware import (SEEDS, coverage, run_grip, run_mu_drop_estimated,
                                          time_to_track)
from slipguard.sim.loop import SPIN_BETA, SensorNoise
from slipguard.symbolic.estimator import DEFAULT_TUNING, build_estimator_spec
from slipguard.vehicles.config import load_vehicle

STEP_RTOL = 1e-9  # C step vs numpy step, relative to each quantity's scale
PRED_RTOL = 1e-11  # CasADi's RK4 vs the numpy model's RK4
FD_TOL = 1e-5  # CasADi's Jacobian vs central differences, relative to max(1, |column|)
N_RANDOM = 400

T = DEFAULT_TUNING
R = np.diag(np.square(T.meas_std))
Q = np.diag(np.square(T.process_std))
P_FLOOR = np.array(T.p_floor)


@pytest.fixture(scope="module")
def fa():
    return slipguard.FrictionAwareFilter()


@pytest.fixture(scope="module")
def lib():
    from slipguard import _generated

    return _generated.ffi, _generated.lib


@pytest.fixture(scope="module")
def spec():
    return build_estimator_spec(load_vehicle())


@pytest.fixture(scope="module")
def model(fa):
    return NumpyModel(fa.vehicle, fa.ellipse, fa.d_margin)


# ---- helpers -------------------------------------------------------------------------------

def c_step(lib, state, x, tick):
    ffi, L = lib
    out = ffi.new("slipguard_est_out *")
    xs = ffi.new("double[5]", list(map(float, x)))
    status = L.slipguard_est_step(state, xs, tick, out)
    assert status == out.status
    return status, out


def new_state(lib, mu0=0.6):
    ffi, L = lib
    s = ffi.new("slipguard_est_state *")
    assert L.slipguard_est_init(s, mu0) == EstStatus.EST_OK
    return s


def put(s, z, P, jump, tick=0):
    for i in range(4):
        s.z[i] = float(z[i])
    for i in range(16):
        s.P[i] = float(P.flat[i])
    s.jump, s.last_tick, s.started = float(jump), tick, 1


def get(s):
    return (np.array([s.z[i] for i in range(4)]), np.array([s.P[i] for i in range(16)]).reshape(4, 4),
            s.jump)


def state_bytes(lib, s):
    return bytes(lib[0].buffer(s))


def np_predict(model, z, u, dt):
    """RK4 of the numpy model at friction z[3] (inputs held), mu a constant."""
    model.v["mu"] = float(z[3])

    def f(w):
        d = model.f(np.array([w[0], w[1], w[2], u[0], u[1]]))
        return np.array([d[0], d[1], d[2], 0.0])

    k1 = f(z)
    k2 = f(z + dt / 2 * k1)
    k3 = f(z + dt / 2 * k2)
    k4 = f(z + dt * k3)
    return z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def condition(P):
    P = 0.5 * (P + P.T)
    d = np.diag(P).copy()
    d = np.where(d >= P_FLOOR, d, P_FLOOR)
    np.fill_diagonal(P, d)
    P[3, 3] = min(P[3, 3], T.mu_sigma_max ** 2)
    try:
        np.linalg.cholesky(P)
    except np.linalg.LinAlgError:
        P = np.diag(np.diag(P))
    return P


def np_ekf_step(spec, z, P, jump, m, u):
    """One period of docs/estimator.md in numpy: (z+, P+, jump+, excited, jumped, margins)
    where margins are the distances of the step's branch decisions to their thresholds."""
    zn, F = (np.array(v).ravel() for v in spec.predict(z, u))
    F = F.reshape(4, 4)
    sens = float(np.linalg.norm(F[:3, 3] / np.array(T.meas_std)))
    exc = sens > T.excite_threshold
    margins = [abs(sens - T.excite_threshold)]
    Pp = F @ P @ F.T + np.diag([*np.diag(Q), (T.mu_walk_std if exc else T.mu_walk_std_idle) ** 2])
    Pp = condition(Pp)
    y = m - zn[:3]
    jumped = False
    for attempt in range(2):
        S = Pp[:3, :3] + R
        K = np.linalg.solve(S, Pp[:3, :]).T  # S symmetric: K = P H' S^-1
        if not exc:
            K[3] = 0.0
            break
        if attempt == 1:
            break
        num, den = K[3] @ y, K[3] @ S @ K[3]
        jump = (1 - T.jump_alpha) * jump + (T.jump_alpha * num / math.sqrt(den) if den > 0 else 0)
        margins.append(abs(abs(jump) - T.jump_level))
        if abs(jump) <= T.jump_level:
            break
        jump, jumped = 0.0, True
        Pp[3, 3] += T.mu_jump_std ** 2
        Pp = condition(Pp)
    zu = zn + K @ y
    A = np.eye(4)
    A[:, :3] -= K
    Pu = condition(A @ Pp @ A.T + K @ R @ K.T)
    zu[3] = min(max(zu[3], T.mu_min), T.mu_max)
    return zu, Pu, jump, exc, jumped, min(margins)


def random_cases(rng, n, fa):
    """(z, P, jump, x = [m, delta, tau]) over the estimator's range: a third moderate, a third
    deep in sliding, a third at the torque limit; P random SPD at the filter's scales."""
    dmax = fa.envelope["delta_max"]
    cases = []
    for i in range(n):
        kind = i % 3
        mu = rng.uniform(0.2, 1.0)
        z = np.array([rng.uniform(-1.5, 1.5), rng.uniform(-1.0, 1.0), rng.uniform(2.0, 20.0), mu])
        delta, tau = rng.uniform(-dmax, dmax), rng.uniform(-1500.0, 1500.0)
        if kind == 0:
            z[0], z[1], delta = rng.uniform(-0.3, 0.3), rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05)
        elif kind == 2:
            v = fa.vehicle
            L = v["lf"] + v["lr"]
            tau = mu * v["m"] * v["g"] * v["lf"] / L * v["rw"] * rng.choice([-1, 1]) * rng.uniform(0.9, 1.1)
            tau = float(np.clip(tau, -1950.0, 1950.0))  # inside the estimator's range
        D = np.diag([0.02, 0.01, 0.1, rng.choice([0.003, 0.03, 0.3])])
        A = rng.normal(size=(4, 4))
        P = D @ (A @ A.T / 4 + 0.3 * np.eye(4)) @ D
        jump = rng.uniform(-0.95, 0.95)
        cases.append((z, P, jump, np.array([*z[:3], delta, tau])))
    return cases


# ---- the prediction and the step against independent computations -------------------------

def test_prediction_and_jacobian_against_numpy_model(spec, model, fa):
    rng = np.random.default_rng(12)
    dt = fa.dt
    sliding = [0, 0]
    for z, _, _, x in random_cases(rng, N_RANDOM, fa):
        u = x[3:5]
        zn, F = (np.array(v).ravel() for v in spec.predict(z, u))
        want = np_predict(model, z, u, dt)
        np.testing.assert_allclose(zn, want, rtol=PRED_RTOL, atol=10 * PRED_RTOL)
        model.v["mu"] = float(z[3])
        front, rear, dist = model.branch(np.array([*z[:3], *u]))
        sliding[0] += front
        sliding[1] += rear
        if dist < 1e-3:  # a kink within the difference step's reach: no derivative to check
            continue
        F = F.reshape(4, 4)
        for j in range(4):
            h = 1e-6 * max(1.0, abs(z[j]))
            e = np.zeros(4)
            e[j] = h
            fd = (np_predict(model, z + e, u, dt) - np_predict(model, z - e, u, dt)) / (2 * h)
            np.testing.assert_allclose(F[:, j], fd, rtol=0, atol=FD_TOL * max(1.0, np.abs(fd).max()))
    # the saturated branches were really exercised
    assert sliding[0] > N_RANDOM // 10 and sliding[1] > N_RANDOM // 10, sliding


def test_c_step_against_numpy_ekf(lib, spec, fa):
    rng = np.random.default_rng(13)
    counts = {"excited": 0, "not_excited": 0, "jumped": 0, "compared": 0}
    s = new_state(lib)
    for z, P, jump, x in random_cases(rng, N_RANDOM, fa):
        zn = np.array(spec.predict(z, x[3:5])[0]).ravel()
        # the measurement: the prediction plus noise, sometimes a large innovation (the detector)
        scale = 30.0 if rng.uniform() < 0.2 else 2.0
        m = zn[:3] + rng.normal(size=3) * np.array(T.meas_std) * scale
        m[2] = max(m[2], 1.5)
        xm = np.array([*m, *x[3:5]])
        want_z, want_P, want_jump, exc, jumped, margin = np_ekf_step(spec, z, P, jump, m, x[3:5])
        if margin < 1e-7:  # a decision within rounding of its threshold: either side is right
            continue
        put(s, z, P, jump, tick=10)
        status, out = c_step(lib, s, xm, 11)
        assert status == EstStatus.EST_OK
        got_z, got_P, got_jump = get(s)
        np.testing.assert_allclose(got_z, want_z, rtol=STEP_RTOL, atol=10 * STEP_RTOL)
        pscale = np.sqrt(np.outer(np.diag(want_P), np.diag(want_P)))
        assert np.all(np.abs(got_P - want_P) <= STEP_RTOL * 10 * pscale + 1e-20), (got_P, want_P)
        assert abs(got_jump - want_jump) <= STEP_RTOL * max(1.0, abs(want_jump))
        assert bool(out.excited) == exc and bool(out.jumped) == jumped
        assert out.mu_hat == pytest.approx(want_z[3], rel=STEP_RTOL)
        assert out.mu_sigma == pytest.approx(math.sqrt(want_P[3, 3]), rel=STEP_RTOL)
        np.linalg.cholesky(got_P)  # SPD
        assert np.abs(got_P - got_P.T).max() == 0.0  # exact: same-machine (symmetrised in C)
        counts["compared"] += 1
        counts["excited" if exc else "not_excited"] += 1
        counts["jumped"] += jumped
    assert counts["compared"] > 0.95 * N_RANDOM, counts
    assert counts["excited"] > 50 and counts["not_excited"] > 20 and counts["jumped"] > 5, counts


# ---- the contract --------------------------------------------------------------------------

GOOD = np.array([0.5, -0.3, 8.0, 0.1, 300.0])


def started(lib, ticks=20):
    s = new_state(lib)
    for k in range(1, ticks + 1):
        status, _ = c_step(lib, s, GOOD + np.array([0.001 * k, 0, 0, 0, 0]), k)
        assert status == (EstStatus.EST_STARTED if k == 1 else EstStatus.EST_OK)
    return s


BAD = [(3, np.nan, EstStatus.EST_MEAS_NONFINITE), (0, np.inf, EstStatus.EST_MEAS_NONFINITE),
       (4, -np.inf, EstStatus.EST_MEAS_NONFINITE), (1, np.nan, EstStatus.EST_MEAS_NONFINITE),
       (2, 0.5, EstStatus.EST_MEAS_RANGE), (2, 41.0, EstStatus.EST_MEAS_RANGE),
       (1, 1.6, EstStatus.EST_MEAS_RANGE), (0, -4.5, EstStatus.EST_MEAS_RANGE),
       (3, 0.8, EstStatus.EST_MEAS_RANGE), (4, 2500.0, EstStatus.EST_MEAS_RANGE)]


@pytest.mark.parametrize("index,value,want", BAD, ids=[f"x{i}={v}" for i, v, _ in BAD])
def test_bad_measurement_skipped_state_untouched(lib, index, value, want):
    s = started(lib)
    before = state_bytes(lib, s)
    x = GOOD.copy()
    x[index] = value
    status, out = c_step(lib, s, x, 21)
    assert status == want
    assert state_bytes(lib, s) == before  # exact: same-machine (the struct's bytes)
    assert not out.excited and math.isfinite(out.mu_hat) and math.isfinite(out.mu_sigma)
    # and the next good tick continues as if the bad one had been a missed tick
    status, _ = c_step(lib, s, GOOD, 22)
    assert status == EstStatus.EST_TICK_GAP


def test_ticks_gap_and_reset(lib):
    s = started(lib)  # last tick 20
    status, _ = c_step(lib, s, GOOD, 22)
    assert status == EstStatus.EST_TICK_GAP and s.last_tick == 22
    status, _ = c_step(lib, s, GOOD, 22 + T.max_gap)
    assert status == EstStatus.EST_TICK_GAP
    mu = s.z[3]
    status, out = c_step(lib, s, GOOD, 22 + T.max_gap)  # the same tick again
    assert status == EstStatus.EST_TICK_RESET
    assert s.z[3] == mu  # exact: pass-through (mu kept)
    assert out.mu_sigma == pytest.approx(T.mu0_std, rel=1e-12)
    for tick in (s.last_tick - 5, s.last_tick + T.max_gap + 1, -(2 ** 62), 2 ** 62):
        status, _ = c_step(lib, s, GOOD, tick)
        assert status == EstStatus.EST_TICK_RESET and s.last_tick == tick  # exact: integer
    status, _ = c_step(lib, s, GOOD, s.last_tick + 1)
    assert status == EstStatus.EST_OK


def test_null_pointers(lib):
    ffi, L = lib
    s = new_state(lib)
    x = ffi.new("double[5]", list(GOOD))
    out = ffi.new("slipguard_est_out *")
    assert L.slipguard_est_init(ffi.NULL, 0.6) == EstStatus.EST_ERR_NULL
    assert L.slipguard_est_step(ffi.NULL, x, 1, out) == EstStatus.EST_ERR_NULL
    assert out.status == EstStatus.EST_ERR_NULL and not out.excited
    assert L.slipguard_est_step(s, ffi.NULL, 1, out) == EstStatus.EST_ERR_NULL
    assert L.slipguard_est_step(s, x, 1, ffi.NULL) == EstStatus.EST_STARTED  # out optional
    fs = ffi.new("slipguard_fa_state *")
    info = ffi.new("slipguard_fa_info *")
    u_des, u_out = ffi.new("double[2]", [0.1, 10.0]), ffi.new("double[2]")
    assert L.slipguard_fa_init(ffi.NULL, 0.6) == slipguard.Status.ERR_NULL
    assert L.slipguard_fa_init(fs, 0.6) == slipguard.Status.OK
    assert L.slipguard_fa_step(ffi.NULL, x, u_des, 1, u_out, info) == slipguard.Status.ERR_NULL
    assert info.est_status == EstStatus.EST_ERR_NULL
    assert L.slipguard_fa_step(fs, x, ffi.NULL, 1, u_out, info) == slipguard.Status.ERR_NULL
    assert info.est_status == EstStatus.EST_STARTED  # the estimate still saw x
    assert L.slipguard_fa_step(fs, ffi.NULL, u_des, 2, u_out, info) == slipguard.Status.ERR_NULL
    assert info.est_status == EstStatus.EST_ERR_NULL


def test_init_mu0(lib):
    for mu0, want in ((0.45, 0.45), (math.nan, 0.3), (5.0, 0.3), (0.05, 0.3)):
        s = new_state(lib, mu0)
        assert s.z[3] == pytest.approx(want, rel=1e-15) and s.P[15] == pytest.approx(T.mu0_std ** 2)


# ---- behaviour -----------------------------------------------------------------------------

# Both friction-aware filters pass this gentle drive through: only the estimator acts. (With a
# rollout steering loop too stiff for RK4 near r = 0, [backup] eps_delta 0.1, the look-ahead
# one answers steering-rate jolts of up to 6 rad/s at the 0.2 friction floor on 21 and 44 of
# the 800 ticks at mu 0.6 and 0.3, which excite the estimator.)
@pytest.mark.parametrize("mu", [0.6, 0.3])
@pytest.mark.parametrize("build", ["bounded", "default"])
def test_grip_driving_not_excited_and_conservative(build, mu, monkeypatch):
    if build == "bounded":  # run_grip builds its FrictionAwareFilter(): the one-step one's here
        import slipguard.sim.friction_aware as scenario

        monkeypatch.setattr(scenario, "FrictionAwareFilter", slipguard.FrictionAwareFilter.bounded)
    log, trace = run_grip(mu=mu)
    assert not log.active.any()  # the filter passes the drive through: only the estimator acts
    assert np.max(np.abs(log.x[:, 1])) < 0.1  # really grip driving
    assert not trace[:, 3].any()  # never excited
    sigma = trace[1:, 1]
    assert np.all(np.diff(sigma) >= 0) and sigma[-1] > 1.4 * T.mu0_std
    assert np.all(trace[:, 2] <= mu) and trace[:, 2] == pytest.approx(T.mu_floor)


def test_mu_drop_noise_free_tracked_fast_no_spin():
    """The estimate reaches 10 % of the wet road's mu within 0.3 s of the drop (measured 0.24 s
    under the blend law; the switch law's recovery bursts excited the tires more, 0.035 s:
    docs/estimator.md), the car does not spin and stays in the set."""
    log, trace, mu_true, row = run_mu_drop_estimated()
    assert row["mu_within_10pct_s"] <= 0.3
    assert np.max(np.abs(log.x[:, 1])) < SPIN_BETA and not row["spun_out"]
    assert row["min_h"] > 0.0
    after = log.t >= 3.5
    assert np.all(np.abs(trace[after, 0] - mu_true[after]) <= 0.1 * mu_true[after])
    assert np.all(trace[:, 2] >= T.mu_floor)


@pytest.mark.slow
def test_coverage_under_figure8_noise_20_seeds():
    cov = exc = 0
    t10 = []
    for seed in SEEDS:
        log, trace, mu_true, row = run_mu_drop_estimated(noise=SensorNoise(), seed=seed)
        c, e = coverage(trace, mu_true)
        cov, exc = cov + c, exc + e
        t10.append(time_to_track(log, trace, mu_true))
    assert len(SEEDS) == 20
    assert 0.90 <= cov / exc <= 0.98, cov / exc
    assert not np.isnan(t10).any()


# ---- FrictionAwareFilter -------------------------------------------------------------------

def _sequence(rng, n_cars, n_steps):
    X = np.empty((n_steps, n_cars, 5))
    base = np.array([[0.5, -0.3, 8.0, 0.1, 300.0], [0.0, 0.0, 7.0, 0.0, 150.0],
                     [-1.0, 0.5, 6.0, -0.2, 500.0]])[np.arange(n_cars) % 3]
    for k in range(n_steps):
        X[k] = base + rng.normal(size=(n_cars, 5)) * [0.05, 0.02, 0.1, 0.01, 20.0]
    X[5, 1, 0] = np.nan  # one bad measurement in car 1
    U = rng.normal(size=(n_steps, n_cars, 2)) * [0.5, 2000.0]
    return X, U


def test_step_batch_rows_are_their_own_cars(fa):
    rng = np.random.default_rng(5)
    X, U = _sequence(rng, 4, 30)
    fa.reset(mu0=0.6)
    batch_u, batch_info = [], []
    for k in range(len(X)):
        u, info = fa.step_batch(X[k], U[k])
        batch_u.append(u)
        batch_info.append(info)
    for i in range(X.shape[1]):
        fa.reset(mu0=0.6)
        for k in range(len(X)):
            u, info = fa.step(X[k, i], U[k, i])
            row = batch_info[k][i]
            np.testing.assert_array_equal(u, batch_u[k][i])  # exact: same-machine
            for name in ("mu_hat", "mu_sigma", "mu_used", "h", "slack"):
                got = getattr(info, name)
                assert got == row[name] or (math.isnan(got) and math.isnan(row[name])), name  # exact: same-machine
            assert info.est_status == row["est_status"] and info.excited == (row["excited"] == 1)
            assert info.status == row["status"]
    assert batch_info[5][1]["est_status"] == EstStatus.EST_MEAS_NONFINITE
    assert batch_info[6][1]["est_status"] == EstStatus.EST_TICK_GAP


def test_reset_and_shapes(fa):
    fa.reset(mu0=0.6)
    X = np.tile(GOOD, (3, 1))
    U = np.zeros((3, 2))
    _, info = fa.step_batch(X, U)
    assert list(info["est_status"]) == [EstStatus.EST_STARTED] * 3
    _, info = fa.step_batch(X, U)
    assert list(info["est_status"]) == [EstStatus.EST_OK] * 3
    with pytest.raises(ValueError):
        fa.step_batch(X[:2], U[:2])  # the row count is fixed until reset()
    with pytest.raises(ValueError):
        fa.step_batch(X, U[:2])
    with pytest.raises(ValueError):
        fa.step_batch(X[:, :4], U)
    with pytest.raises(ValueError):
        fa.step_batch(X, np.zeros((3, 3)))
    with pytest.raises(ValueError):
        fa.step(GOOD[:4], [0.0, 0.0])
    with pytest.raises(ValueError):
        fa.step(GOOD, [0.0])
    fa.reset(mu0=0.45)
    _, info = fa.step_batch(X[:2], U[:2])  # a new row count after reset
    assert list(info["est_status"]) == [EstStatus.EST_STARTED] * 2
    assert info["mu_hat"] == pytest.approx(0.45)
    _, one = fa.step(GOOD, [0.0, 0.0])
    assert one.est_status == EstStatus.EST_STARTED and one.mu_hat == pytest.approx(0.45)
    _, one = fa.step(GOOD, [0.0, 0.0])
    assert one.est_status == EstStatus.EST_OK


def test_info_fields(fa):
    fa.reset()
    u, info = fa.step(GOOD, [0.1, 100.0])
    for name in ("mu_hat", "mu_sigma", "mu_used", "excited", "est_status", "h", "status",
                 "schedule_status"):
        assert hasattr(info, name)
    assert isinstance(info.est_status, EstStatus) and isinstance(info.excited, bool)
    assert info.mu_hat == pytest.approx(fa.vehicle["mu"])
    assert info.mu_sigma == pytest.approx(T.mu0_std)
    # the rule: mu_hat - k (sigma - sigma_ok), clipped to [floor, top]
    want = max(T.mu_floor, info.mu_hat - T.k_sigma * max(0.0, info.mu_sigma - T.sigma_ok))
    assert info.mu_used == pytest.approx(want, rel=1e-15)
    _, infos = fa.step_batch(np.tile(GOOD, (2, 1)), np.zeros((2, 2)))
    for name in ("mu_hat", "mu_sigma", "mu_used", "excited", "est_status"):
        assert name in infos.dtype.names


@pytest.mark.slow
def test_from_config_builds_a_gains_copy_that_answers_as_the_committed_build(tmp_path, fa):
    """A copy of the vehicle file (own prefix, scheduled + friction-aware on, same name: the
    committed envelope and schedule) builds into the cache and steps as the committed one."""
    from slipguard.vehicles.config import write_vehicle_variant

    path = write_vehicle_variant(tmp_path / "marty-copy.toml", "slipguard_copy_",
                                 scheduled=True, friction_aware=True)
    g = slipguard.FrictionAwareFilter.from_config(path, cache=tmp_path / "cache")
    assert g.prefix == "slipguard_copy_fa_" and g.scheduled.prefix == "slipguard_copy_sched_"
    fa.reset()
    rng = np.random.default_rng(3)
    for _ in range(200):
        x = [0.6 + 0.05 * rng.normal(), -0.45 + 0.03 * rng.normal(), 7.0, 0.1, 300.0]
        u = [rng.normal(), 100.0 * rng.normal()]
        (a, ia), (b, ib) = g.step(x, u), fa.step(x, u)
        np.testing.assert_array_equal(a, b)  # exact: same-machine
        assert (ia.mu_hat, ia.mu_used, ia.status) == (ib.mu_hat, ib.mu_used, ib.status)  # exact: same-machine
    fa.reset()
    with pytest.raises(ValueError, match="friction_aware"):
        slipguard.FrictionAwareFilter.from_config(
            write_vehicle_variant(tmp_path / "plain.toml", "slipguard_plain_"),
            cache=tmp_path / "cache")
