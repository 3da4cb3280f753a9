"""The look-ahead method (symbolic/backup.py, templates/backup.c.in): the C loop's barrier and
gradient against CasADi's AD of the unrolled rollout and against finite differences, the
rollout's integration error against the filter's model, the blend law against the same law
computed from CasADi's barrier and policy, its continuity, bad input. The switch law's QP
against Clarabel: tests/test_switch_law.py."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from conftest import random_states
from slipguard import FrictionAwareFilter, SafetyFilter, ScheduledFilter, Status
from slipguard.codegen.status import ACTIVE_RECOVERY
from slipguard.sim.metrics import crossing_endpoints, path_jump
from slipguard.sim.policy import power_sign
from slipguard.bench import gentle_states
from slipguard.symbolic.backup import closed_loop, policy_function, rollout_error, unrolled_terms
from slipguard.symbolic.model import state_symbol
from slipguard.vehicles.backup import load_backup_settings
from slipguard.bindings.library import cache_dir, envelope_for
from slipguard.vehicles.config import DEFAULT_VEHICLE, VEHICLES_DIR, load_vehicle

BACKUP_VEHICLE = DEFAULT_VEHICLE  # the default vehicle file selects the look-ahead method
# drift equilibrium, drift initiation's settled state, the transition's start, random
NAMED = np.array([[0.44, -0.44, 6.5, -0.30, 415.0], [0.96, -0.61, 7.0, -0.30, 700.0],
                  [0.15, -0.98, 7.0, -0.50, 700.0]])


@pytest.fixture(scope="module")
def backup_filter():
    f = SafetyFilter()
    assert f.variant == "backup"
    return f


@pytest.fixture(scope="module")
def file_config():
    """The vehicle file's configuration: what the scheduled build is generated from."""
    return load_vehicle(BACKUP_VEHICLE)


@pytest.fixture(scope="module")
def config(file_config):
    """What the fixed build is generated from (its own d_margin_fixed)."""
    return file_config.fixed_build()


def _states(n, seed, f):
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.uniform(-1.2, 1.2, n), rng.uniform(-0.9, 0.9, n),
                         rng.uniform(3.0, 14.0, n), rng.uniform(-0.71, 0.71, n),
                         rng.uniform(0.0, 850.0, n)])
    return np.vstack([NAMED, X])


def test_loop_matches_casadi_ad_of_the_unrolled_rollout(backup_filter, config):
    """[h_b, L_f h_b, 0, L_g h_b] of the C loop (one JVP per stage) against ca.jacobian of the
    rollout unrolled symbolically: the same function, to rounding."""
    terms = unrolled_terms(config)
    for x in _states(40, 1, backup_filter):
        h, lfh, lf2h, lg = backup_filter.terms(x)
        got = np.array([h, lfh, *lg])
        ref = np.array(terms(x)).ravel()[[0, 1, 3, 4]]
        assert lf2h == 0.0  # exact: pass-through (the C writes a literal 0: relative degree one)
        np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12 * (1 + np.abs(ref).max()))


def test_gradient_matches_finite_differences(backup_filter):
    """L_g h_b = dh_b/d(delta, tau) and L_f h_b = dh_b/dx . f(x) against central differences
    of the C's own h_b."""
    hb = lambda x: backup_filter.terms(x)[0]  # noqa: E731
    worst = 0.0
    for x in _states(20, 2, backup_filter):
        _, lfh, _, lg = backup_filter.terms(x)
        f = backup_filter.dynamics(x)
        fd = []
        # small steps: the tire is C^1 only, a branch switch within the step costs O(step)
        for direction, step in ((f, 1e-7), (np.eye(5)[3], 1e-7), (np.eye(5)[4], 1e-4)):
            fd.append((hb(x + step * direction) - hb(x - step * direction)) / (2 * step))
        got = np.array([lfh, *lg])
        scale = np.abs(np.array(fd)) + np.array([1e-4, 1e-4, 1e-7])
        worst = max(worst, float(np.max(np.abs(got - fd) / scale)))
    print(f"finite differences: worst relative error {worst:.2g}")
    assert worst < 1e-3


def test_rollout_error_against_the_filters_model(config):
    """The 20-stage RK4 rollout (0.05 s steps, 1.0 s) against the filter's model under the same policy
    integrated with RK4 at 1 ms: the stated error bound on (r, beta) along the horizon."""
    worst = rollout_error(config, _states(12, 3, None))
    print(f"rollout error (r, beta) vs 1 ms RK4: {worst:.3g}")
    assert worst < 0.05  # measured 0.0075 rad (0.016 over the 1.5 s rollout before; docs/filter.md)


LOOK_AHEAD_FILES = [BACKUP_VEHICLE, *sorted((VEHICLES_DIR / "cars").glob("*.toml"))]


@pytest.mark.parametrize("path", LOOK_AHEAD_FILES, ids=lambda p: p.stem)
def test_the_rollouts_integrator_keeps_the_straight_running_modes_from_growing(path):
    """Linearised at straight running (r = beta = delta = 0, no torque), the rollout's closed
    loop has a lightly damped steering pair (near 55 rad/s on MARTY, 77 and 93 on the BMW and
    the Escort). Each committed file's integrator at its step keeps every mode from growing,
    from 4.5 m/s to 40 (below about 4.3 m/s MARTY's RK4 gain on the pair passes 1:
    docs/limitations.md), and the committed C's steering sensitivity there is nearly 0 (a
    growing pair shows in it: the cars' 0.05 s steps before 2026-12-21 gave up to 1e9, and RK3
    at MARTY's step 797 at 10 m/s: docs/benchmark.md, "A cheaper integrator", where
    ``python -m studies.cheaper_rollout --modes`` and ``--vehicle`` print both). On MARTY,
    RK3 at the same step would let the pair grow: why the default integrates by RK4."""
    import dataclasses
    import warnings
    from slipguard.campaign import car_filter
    from slipguard.symbolic.backup import (RolloutStepWarning, build_backup_spec,
                                           stability_gain, straight_running_gain,
                                           straight_running_modes)
    config = load_vehicle(path)
    s = config.backup
    assert straight_running_gain(config) < 1.0  # measured 0.97 (MARTY, at 4.5 m/s), 0.87 (the cars)
    f = SafetyFilter() if path == BACKUP_VEHICLE else car_filter("fixed", str(path))
    speeds = (4.5, 7.0, 10.0, 20.0, 40.0)
    for speed, modes in zip(speeds, straight_running_modes(config, speeds=speeds)):
        gains = [stability_gain(s.integrator, s.step * lam) for lam in modes]
        assert max(gains) <= 1.0 + 1e-9, (speed, gains)  # the zero mode (V's own) has gain 1
        pair = modes[np.argmax(np.abs(modes.imag))]
        assert abs(pair.imag) > 50.0
        if path == BACKUP_VEHICLE:
            assert stability_gain("rk3", s.step * pair) > 1.8
        steer = f.terms([0.0, 0.0, speed, 1e-9, 200.0])[3][0]
        assert abs(steer) < 1e-6, (speed, steer)
    # generating a file whose step lets the modes grow says so (and still generates: the
    # studies weigh such steps): twice the step here, which no file passes
    with warnings.catch_warnings():
        warnings.simplefilter("error", RolloutStepWarning)
        build_backup_spec(config)  # the file's own: no warning
    longer = dataclasses.replace(config, backup=dataclasses.replace(s, horizon=2 * s.horizon))
    with pytest.warns(RolloutStepWarning, match="grow"):
        build_backup_spec(longer)


def _box(f, x, mu=None):
    """The actuator box on (delta_dot, tau_dot) at x (qp_bounded.c.in's), from the record; for
    a scheduled build at friction mu its top is mu tau_per_mu."""
    dt, bounds = f.dt, f.input_bounds
    tau_hi = bounds["tau_hi"] if mu is None else bounds["tau_per_mu"] * mu
    lo = np.array([(-bounds["delta_max"] - x[3]) / dt, (bounds["tau_lo"] - x[4]) / dt])
    hi = np.array([(bounds["delta_max"] - x[3]) / dt, (tau_hi - x[4]) / dt])
    return lo, hi


def _blend_reference(f, x, u_des, hb, policy, mu=None):
    """The blend law computed here, from h_b and u_b given (CasADi's), not from the C: (u, lambda)
    with lambda = clip((start - h_b) / (start - end), 0, 1) and u on the segment from the
    request to the policy, each kept in the box."""
    b = f.backup
    lam = float(np.clip((b["blend_start"] - hb) / (b["blend_start"] - b["blend_end"]), 0, 1))
    lo, hi = _box(f, x, mu)
    req, pol = np.clip(u_des, lo, hi), np.clip(policy, lo, hi)
    return req + lam * (pol - req), lam


def _requests(rng, n, f, X):
    """Random requests, half of them pushing against the barrier at full range (each rate
    opposite its L_g h_b entry), so that the blend's whole range is reached."""
    U = np.column_stack([rng.uniform(-8.0, 8.0, n), rng.uniform(-4.0e4, 4.0e4, n)])
    _, info = f.step_batch(X, U) if not hasattr(f, "schedule_range") else (None, None)
    if info is not None:
        push = -np.sign(np.column_stack([info["lglfh"][:, 0], info["lglfh"][:, 1]]))
        U[1::2] = (push * [8.0, 4.0e4])[1::2]
    return U


def test_blend_law_against_casadi(backup_filter, config):
    """Every output of the default's law against the law computed from CasADi's unrolled h_b and
    CasADi's policy (symbolic/backup.py), not the C's: the command, blend = lambda, active (0
    at lambda = 0, ACTIVE_RECOVERY exactly where lambda = 1, else 1), recovery's command is the
    policy in the box bit for bit, and slack = the shortfall of the rate condition."""
    f = backup_filter
    s = load_backup_settings(config)
    assert s.law == "blend" and s.blend_end < 0.0 < s.blend_start
    terms, policy = unrolled_terms(config), policy_function(config, s)
    rng = np.random.default_rng(12)
    X = np.vstack([NAMED, random_states(rng, 600, f)])
    U = _requests(rng, len(X), f, X)
    u_c, info = f.step_batch(X, U)
    counts = {0: 0, 1: 0, ACTIVE_RECOVERY: 0}
    for x, ud, u, row in zip(X, U, u_c, info):
        if row["status"] != Status.OK:
            continue
        hb, lfh, _, *lg = np.array(terms(x)).ravel()
        pol = np.array(policy(x)).ravel()
        want, lam = _blend_reference(f, x, ud, hb, pol)
        # h_b is CasADi's to ~1e-9 relative (test_loop_matches_casadi_ad_...): lambda to that
        # over the width, the command to that times the segment's length
        tol = 1e-8 * (1 + abs(hb)) / (s.blend_start - s.blend_end)
        assert abs(row["blend"] - lam) <= tol, (x, row["blend"], lam)
        assert np.all(np.abs(u - want) <= tol * (1 + np.abs(ud - pol)) + 1e-9), (x, u, want)
        if abs(hb - s.blend_start) > 1e-6 and abs(hb - s.blend_end) > 1e-6:
            code = 0 if hb > s.blend_start else ACTIVE_RECOVERY if hb < s.blend_end else 1
            assert row["active"] == code, (x, hb, row["active"])
            counts[code] += 1
        if row["active"] == ACTIVE_RECOVERY:
            lo, hi = _box(f, x)
            np.testing.assert_allclose(u, np.clip(pol, lo, hi), rtol=1e-12, atol=1e-9)
        rate = lfh + s.alpha * hb + float(np.dot(lg, u))
        short = max(0.0, -rate) if row["active"] else 0.0
        assert row["slack"] == pytest.approx(short, rel=1e-6, abs=1e-9)
        assert row["clipped"] == 0 or row["active"] == 0
    assert min(counts.values()) > 40, counts


@pytest.mark.slow
def test_blend_law_is_continuous_along_paths(backup_filter):
    """The output is a continuous function of the state: along 12 straight paths from a state
    with h_b above the blend's start (+0.1) to one below its end (-0.1), the largest change of
    the command between neighbouring points falls 10x (within 20 %) when the path is sampled
    10x finer (a jump would not fall), and each path blends on hundreds of its points. The
    switch law's figure is measured beside it by ``python -m studies.intervention_law``."""
    f = backup_filter
    rng = np.random.default_rng(41)
    w = (f.gains["w_delta"], f.gains["w_tau"])
    for _ in range(12):
        a, b = crossing_endpoints(f, rng, f.backup["blend_start"] + 0.1,
                                   f.backup["blend_end"] - 0.1)
        (coarse, _), (fine, blending) = (path_jump(f, a, b, n, [2.0, 5000.0], w)
                                         for n in (400, 4000))
        assert blending >= 200 and coarse > 0.0
        assert fine <= 0.12 * coarse, (a, b, coarse, fine)


def test_bad_input_rules(backup_filter):
    f = backup_filter
    x = NAMED[0]
    cases = [(np.array([np.nan, *x[1:]]), [0.1, 100.0], Status.ERR_STATE_NONFINITE),
             (np.array([x[0], x[1], 0.5, x[3], x[4]]), [0.1, 100.0], Status.ERR_SPEED_LOW),
             (np.array([x[0], 1.6, *x[2:]]), [0.1, 100.0], Status.ERR_SIDESLIP_RANGE),
             (np.array([*x[:4], 5000.0]), [0.1, 100.0], Status.ERR_STATE_RANGE),
             (x, [np.inf, 100.0], Status.ERR_REQUEST_NONFINITE),
             (x, [50.0, 100.0], Status.ERR_REQUEST_RANGE)]
    for xs, u, status in cases:
        out, info = f.step(xs, np.array(u))
        assert info.status == status
        assert np.all(np.isfinite(out))


VEHICLE_FILES = (DEFAULT_VEHICLE, *sorted((VEHICLES_DIR / "cars").glob("*.toml")))


@pytest.mark.slow
@pytest.mark.parametrize("path", VEHICLE_FILES, ids=lambda p: p.stem)
def test_terminal_set_keeps_the_policy_inside_the_filters_ellipse(path):
    """The terminal condition: from {q <= terminal_level} (delta at the policy's target, tau =
    0, V 3..12 m/s) the policy keeps q below d - d_margin for 5 s (or until V < v_min), d_margin
    the fixed build's (the widest), for MARTY and each car (each its own fitted ellipse)."""
    config = load_vehicle(path, envelope_for(path, cache_dir())).fixed_build()
    s = load_backup_settings(config)
    e = config.ellipse
    x = state_symbol()
    h = 2e-3
    F = ca.Function("F", [x], [closed_loop(x, config, s)])
    k1 = F(x); k2 = F(x + h / 2 * k1); k3 = F(x + h / 2 * k2); k4 = F(x + h * k3)  # noqa: E702
    roll = ca.Function("st", [x], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)]).mapaccum(2500)
    worst = 0.0
    for V in (3.0, 7.0, 12.0):
        for th in np.linspace(0.0, 2 * np.pi, 24, endpoint=False):
            d = np.array([np.cos(th), np.sin(th)])
            beta, r = np.sqrt(s.terminal_level / (d @ e.matrix @ d)) * d
            target = -config.envelope.delta_max * power_sign(r / s.eps_r, s.sign_power)
            tr = np.array(roll([r, beta, V, target, 0.0]))
            moving = tr[2] > config.limits.v_min
            q = e.a * tr[1] ** 2 + e.b * tr[1] * tr[0] + e.c * tr[0] ** 2
            worst = max(worst, float(q[moving].max()))
    print(f"{path.stem}: terminal set {s.terminal_level}: largest q reached {worst:.4f}, "
          f"d - d_margin = {e.d - config.d_margin:.4f}")
    assert worst < e.d - config.d_margin


# ---- the scheduled build: the rollout at the host's friction (slipguard_sched_) -------------

@pytest.fixture(scope="module")
def backup_sched():
    g = ScheduledFilter()
    assert g.variant == "backup" and g.prefix == "slipguard_sched_"
    return g


def test_scheduled_build_at_the_files_mu_beside_the_fixed_build(backup_filter, backup_sched,
                                                              file_config, config):
    """At the vehicle file's mu the scheduled build rolls out the fixed build's model; only the
    margins differ ([filter] d_margin against the fixed build's d_margin_fixed). Every rollout
    point's h is lower by their difference c in the fixed build, the terminal term is the same,
    and the soft-min is monotone and shift-equivariant, so 0 <= h_b(sched) - h_b(fixed) <= c,
    both ends reached: c where the rollout points decide, 0 where the terminal term does."""
    c = config.d_margin - file_config.d_margin
    assert c > 0.0  # the file sets a wider margin for the fixed build
    mu = backup_filter.vehicle["mu"]
    rng = np.random.default_rng(21)
    X = np.vstack([NAMED, random_states(rng, 200, backup_filter)])
    X[:, 4] = np.minimum(X[:, 4], 300.0)
    U = np.zeros((len(X), 2))
    _, info_f = backup_filter.step_batch(X, U)
    _, info_s = backup_sched.step_batch(X, U, mu)
    assert np.array_equal(info_s["status"], info_f["status"])  # exact: integer
    ok = info_f["status"] == Status.OK  # exact: integer
    gap = info_s["h"][ok] - info_f["h"][ok]
    assert gap.min() >= -1e-12 and gap.max() <= c + 1e-12, (gap.min(), gap.max())
    assert gap.max() > 0.9 * c and gap.min() < 0.1 * c, (gap.min(), gap.max())


@pytest.mark.parametrize("mu", [0.2, 0.24, 0.3, 0.45, 0.8])
def test_scheduled_loop_matches_casadi_ad_at_other_frictions(backup_sched, file_config, mu):
    """The C loop at mu against CasADi's AD of the rollout unrolled at mu."""
    terms = unrolled_terms(file_config, scheduled=True)
    for x in _states(15, 4, None):
        h, lfh, _, lg = backup_sched.terms(x, mu)
        ref = np.array(terms(x, mu)).ravel()[[0, 1, 3, 4]]
        np.testing.assert_allclose([h, lfh, *lg], ref, rtol=1e-9,
                                   atol=1e-12 * (1 + np.abs(ref).max()))


def test_scheduled_blend_law_at_other_frictions(backup_sched, file_config):
    """Random (state, request, mu): the scheduled build's command and blend against the law
    computed from CasADi's h_b unrolled at mu and CasADi's policy (which does not depend on mu),
    in the box at mu."""
    s = load_backup_settings(file_config)
    terms, policy = (unrolled_terms(file_config, scheduled=True),
                     policy_function(file_config, s))
    rng = np.random.default_rng(22)
    X = np.vstack([NAMED, random_states(rng, 400, backup_sched)])
    U = np.column_stack([rng.uniform(-8.0, 8.0, len(X)), rng.uniform(-4.0e4, 4.0e4, len(X))])
    mus = rng.uniform(0.2, 1.0, len(X))
    u_c, info = backup_sched.step_batch(X, U, mus)
    seen = set()
    for x, u, row, mu, ud in zip(X, u_c, info, mus, U):
        if row["status"] != Status.OK:
            continue
        hb = float(np.array(terms(x, mu)).ravel()[0])
        want, lam = _blend_reference(backup_sched, x, ud, hb, np.array(policy(x)).ravel(), mu)
        tol = 1e-8 * (1 + abs(hb)) / (s.blend_start - s.blend_end)
        assert abs(row["blend"] - lam) <= tol, (x, mu, row["blend"], lam)
        assert np.all(np.abs(u - want) <= tol * (1 + np.abs(ud) + [3.0, 1e4]) + 1e-9), (x, u, want)
        seen.add(int(row["active"]))
    assert seen == {0, 1, ACTIVE_RECOVERY}, seen


def test_scheduled_mu_outside_the_range_is_held_and_reported(backup_sched):
    x, u = NAMED[0], np.array([0.1, 100.0])
    rng = backup_sched.schedule_range
    for mu, edge in ((0.05, rng["mu_lo"]), (3.0, rng["mu_hi"]), (np.nan, rng["mu_lo"])):
        out, info = backup_sched.step(x, u, mu)
        want, _ = backup_sched.step(x, u, edge)
        assert info.schedule_status == Status.ERR_SCHEDULE_RANGE
        np.testing.assert_allclose(out, want, rtol=1e-15)
        assert np.all(np.isfinite(out))


def test_friction_aware_filter_on_the_backup_build_runs_the_rollout_at_mu_used(backup_sched):
    """FrictionAwareFilter(), on the default (backup) vehicle: each step's output and barrier are
    the scheduled look-ahead build's at the mu_used and the blend the step reports (a drifting
    sequence, so the estimate moves off its start)."""
    fa = FrictionAwareFilter()
    assert fa.scheduled.prefix == "slipguard_sched_" and fa.scheduled.variant == "backup"
    fa.reset()
    rng = np.random.default_rng(23)
    x = np.array([0.5, -0.35, 7.0, -0.2, 450.0])
    used = set()
    for k in range(300):
        u_des = np.array([rng.uniform(-2.0, 2.0), rng.uniform(-5e3, 5e3)])
        u, info = fa.step(x, u_des)
        # its blend is held (tests/test_blend_hold.py): never below the stateless law's, and
        # the output is the scheduled build's at that blend
        _, raw = backup_sched.step(x, u_des, info.mu_used)
        want, ref = backup_sched.step_floor(x, u_des, info.mu_used, info.blend)
        assert info.blend >= raw.blend
        np.testing.assert_allclose(u, want, rtol=1e-15, atol=0)
        assert info.h == pytest.approx(ref.h, rel=1e-15, abs=1e-15)
        assert info.recovery == ref.recovery and info.status == ref.status  # exact: integer
        used.add(round(info.mu_used, 3))
        # a crude walk of the state, enough to excite the tires now and then
        x = x + np.array([rng.normal(0, 0.02), rng.normal(0, 0.01), 0.0, u[0] * fa.dt,
                          u[1] * fa.dt])
        x[3] = np.clip(x[3], -0.71, 0.71)
        x[4] = np.clip(x[4], 0.0, 850.0)
    assert len(used) > 5


@pytest.mark.parametrize("mu", [0.2, 0.3, 0.45, 1.0])
def test_barrier_is_well_conditioned_and_passes_gentle_driving(backup_sched, mu):
    """Near r = 0 the smoothed policy's steering loop is stiff; with a fast steering servo in
    the rollout ([backup] eps_delta 0.1) RK4 at 0.05 s is unstable there and L_f h_b jumps
    by orders of magnitude between states 1e-7 apart (the filter then bends requests deep
    inside the set: on a wider sample, V 1.5-20 m/s and tau to 600 N m, it answers the zero
    request changed on 12 % of the states at mu 0.2 and 1.0; studies/cheaper_rollout.py shows
    the same with fewer stages). With eps_delta = 0.3 the barrier's terms are continuous on gentle states and a
    gentle request passes: on 600 states per friction, L_f h_b moves by < 1 % (of 1 + |L_f h_b|)
    under a 1e-7 relative change of the state and the zero request is answered unchanged
    (measured: on all 600 at every mu here; asserted on >= 99 %)."""
    X = gentle_states(600, 31)
    smooth = passes = 0
    for x in X:
        _, lfh, _, _ = backup_sched.terms(x, mu)
        _, lfh2, _, _ = backup_sched.terms(x * (1 + 1e-7), mu)
        smooth += abs(lfh - lfh2) <= 1e-2 * (1 + abs(lfh))
        u, info = backup_sched.step(x, np.zeros(2), mu)
        passes += (not info.active) and np.all(u == 0.0)  # exact: pass-through
    assert smooth >= 0.99 * len(X) and passes >= 0.99 * len(X), (smooth, passes)
