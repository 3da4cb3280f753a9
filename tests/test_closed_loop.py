"""Closed loop (docs/design.md): the default filter keeps the car recoverable and lets it drift."""
from __future__ import annotations

import numpy as np
import pytest

from slipguard.sim.experiment import FIGURE8_TRANSITIONS, run_experiment
from slipguard.sim.loop import SPIN_BETA
from slipguard.sim.metrics import H_TOLERANCE, summarize, transitions
from slipguard.sim.runs import reference_h, run_scenario
from slipguard.sim.scenarios import MIRROR, SCENARIO_NAMES

V_REF = 7.0


@pytest.fixture(scope="module")
def runs(default_filter):
    out = {}
    for name in SCENARIO_NAMES:
        for cw in (False, True):
            for filtered in (True, False):
                out[(name, cw, filtered)] = run_scenario(default_filter, name, cw, filtered)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIO_NAMES)
def test_filtered_scenarios_stay_safe(runs, name):
    log, s = runs[(name, False, True)]
    assert not s["spun_out"], s
    assert len(log.t) == 2000  # the full 10 s, no early stop
    if s["h0"] >= 0:  # starts inside the MPREl: stays inside, to the stated tolerance
        assert s["min_h"] >= -H_TOLERANCE, s
    else:  # the paper's transition starts outside (h0 < 0 on our car): h never falls below h0
        assert s["min_h"] >= s["h0"] - 1e-9, s
    assert s["max_abs_beta"] < SPIN_BETA


@pytest.mark.parametrize("clockwise", [False, True])
@pytest.mark.parametrize("name", SCENARIO_NAMES)
def test_filters_own_barrier_on_nominal_runs(runs, name, clockwise, default_filter):
    """On the nominal scenarios (the car is the filter's model, no noise) the filter's own
    barrier as info.h reports it holds (the default filter's: h_b, the soft-min of
    h = (d - d_margin) - (a beta^2 + b beta r + c r^2) along its recovery rollout):
    - a run that starts inside the filter's set (h0 >= 0) keeps h >= blend_end - 0.02 at every
      tick (the blend law commands the full policy only from [backup] blend_end = -0.1 down:
      measured -0.054 on the initiation);
    - a run that starts outside it (the transition, h0 = -1.2) never lets h fall more than 0.02
      below its start, and once h has reached -0.02 it stays above the same floor as a run
      that started inside (measured on the transition: h_b reaches -0.02 after 1.3 s, dips to
      -0.080 and ends the 10 s at about 0.3; the one-step filter's h only climbed to about
      -0.016 by then, which the last assert still allows)."""
    log, _ = runs[(name, clockwise, True)]
    h = log.h
    assert np.all(np.isfinite(h)) and len(h) == 2000
    floor = min(0.0, default_filter.backup["blend_end"]) - H_TOLERANCE
    if h[0] >= 0:
        assert h.min() >= floor, h.min()
    else:
        assert h.min() >= h[0] - H_TOLERANCE, (h[0], h.min())
        entered = np.flatnonzero(h >= -H_TOLERANCE)
        if len(entered):
            assert h[entered[0]:].min() >= floor
        if name == "transition":  # it climbs from -1.2 to within 0.05 of the set by 10 s
            assert h[-1] > -0.05, h[-1]


def test_transitions_metric():
    """A transition: beta changes sign with |beta| >= 0.3 on both sides."""
    assert transitions([]) == 0
    assert transitions([0.0, 0.5, 0.1, 0.6]) == 0  # one excursion, twice
    assert transitions([-0.5, 0.29, -0.4, 0.31]) == 1  # 0.29 does not reach the threshold
    assert transitions([0.0, -0.3, 0.0, 0.3, -0.3, -0.6, 0.2, 0.35]) == 3
    assert transitions(np.sin(np.linspace(0, 6 * np.pi, 600))) == 5  # six lobes


@pytest.mark.parametrize("name", SCENARIO_NAMES)
def test_unfiltered_scenarios_spin_or_leave(runs, name):
    _, s = runs[(name, False, False)]
    assert s["spun_out"] or s["left_set"], s


@pytest.mark.parametrize("name", ["initiation", "equilibrium"])
def test_filter_enables_the_drift(runs, name):
    """The paper's point: the car drifts (|beta| >= 0.3 rad held >= 2 s), below 1.5 v_ref."""
    _, s = runs[(name, False, True)]
    assert s["drift_held_s"] >= 2.0, s
    assert s["max_V"] < 1.5 * V_REF, s
    assert s["mean_abs_steer_diff_hw_rad"] > 0 and s["max_torque_reduction_Nm"] > 0


@pytest.mark.parametrize("name", SCENARIO_NAMES)
@pytest.mark.parametrize("filtered", [True, False])
def test_clockwise_mirrors_counterclockwise(runs, name, filtered):
    ccw, _ = runs[(name, False, filtered)]
    cw, _ = runs[(name, True, filtered)]
    assert len(ccw.t) == len(cw.t)
    np.testing.assert_allclose(cw.x, ccw.x * MIRROR, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(cw.u, ccw.u * [-1.0, 1.0], rtol=1e-9, atol=1e-7)


def _independent_terms(f, X):
    """[h, L_f h, L_f^2 h, L_gL_f h (2)] per row of X from CasADi (slipguard.symbolic's spec of
    the filter's own vehicle file, evaluated in Python), not from the compiled C."""
    from slipguard.symbolic.spec import build_spec
    from slipguard.vehicles.config import load_vehicle

    config = load_vehicle(f.vehicle_file)
    # the spec is the filter's: same ellipse and margin as the compiled record
    assert (config.ellipse.a, config.ellipse.b, config.ellipse.c, config.ellipse.d) == tuple(
        f.ellipse[k] for k in "abcd")
    assert config.d_margin == f.d_margin  # exact: codegen-text
    spec = build_spec(config)
    return np.asarray(spec.terms.map(len(X))(X.T)).T


def test_deep_inside_the_request_passes_exactly(ecbf_filter):
    """Where an independent evaluation (CasADi terms, gains from f.gains) finds the ECBF
    constraint satisfied with room, A z_des + b >= 0.1 |b| (A = [L_gL_f h, 1], z_des = [u_des, 0],
    b = L_f^2 h + p0 h + p1 L_f h), and the request inside the actuator box (bounded variant),
    the filter passes the request through unchanged: bit for bit, without consulting its own
    ``active`` flag. On the one-step ECBF filters (bounded, paper); the look-ahead filter's
    constraint (L_f h_b + L_g h_b u + alpha h_b) is tests/test_backup.py's."""
    f = ecbf_filter
    rng = np.random.default_rng(8)
    n = 4000
    X = np.column_stack([rng.uniform(-1.2, 1.2, n), rng.uniform(-0.8, 0.8, n),
                         rng.uniform(4.0, 12.0, n), rng.uniform(-0.6, 0.6, n),
                         rng.uniform(0.0, 850.0, n)])
    U = np.column_stack([rng.uniform(-3.0, 3.0, n), rng.uniform(-2e4, 2e4, n)])
    T = _independent_terms(f, X)
    h, lfh, lf2h, lglfh = T[:, 0], T[:, 1], T[:, 2], T[:, 3:5]
    g = f.gains
    p0, p1 = g["alpha0"] * g["alpha1"], g["alpha0"] + g["alpha1"]
    b = lf2h + p0 * h + p1 * lfh
    margin_ok = np.sum(lglfh * U, axis=1) + b >= 0.1 * np.abs(b)
    box_ok = np.ones(n, bool)
    if f.input_bounds is not None:  # qp_bounded.c.in's box
        bd, dt = f.input_bounds, f.dt
        box_ok = ((-bd["delta_max"] - X[:, 3]) / dt <= U[:, 0]) & (
            U[:, 0] <= (bd["delta_max"] - X[:, 3]) / dt) & (
            (bd["tau_lo"] - X[:, 4]) / dt <= U[:, 1]) & (U[:, 1] <= (bd["tau_hi"] - X[:, 4]) / dt)
    chosen = np.flatnonzero(margin_ok & box_ok)
    assert len(chosen) >= 1000, len(chosen)
    assert np.mean(margin_ok) < 0.9  # the draw also reaches where the constraint binds
    for k in chosen:
        u, info = f.step(X[k], U[k])
        assert info.ok, (X[k], info)
        np.testing.assert_array_equal(u, U[k])  # exact: pass-through
    u_batch, info_batch = f.step_batch(X[chosen], U[chosen])
    np.testing.assert_array_equal(u_batch, U[chosen])  # exact: pass-through
    assert np.all(info_batch["status"] == 0)


@pytest.mark.slow
def test_deep_inside_the_backup_request_passes_exactly(default_filter):
    """The same for the default filter (the look-ahead filter's blend law): where CasADi's AD
    of the rollout unrolled (symbolic/backup.py, not the C's loop) finds h_b above the blend's
    start ([backup] blend_start) and the request is inside the actuator box, the request
    passes through bit for bit, with blend 0."""
    from slipguard.symbolic.backup import unrolled_terms
    from slipguard.vehicles.config import load_vehicle

    f = default_filter
    assert f.variant == "backup" and f.backup["law"] == "blend"
    rng = np.random.default_rng(8)
    n = 6000  # about a fifth lands above blend_start inside the fixed build's 0.44 margin
    X = np.column_stack([rng.uniform(-1.2, 1.2, n), rng.uniform(-0.8, 0.8, n),
                         rng.uniform(4.0, 12.0, n), rng.uniform(-0.6, 0.6, n),
                         rng.uniform(0.0, 470.0, n)])  # inside the fixed build's 471.7 N m
    U = np.column_stack([rng.uniform(-3.0, 3.0, n), rng.uniform(-2e4, 2e4, n)])
    # the fixed build's barrier: from its own configuration (d_margin_fixed)
    fixed = load_vehicle(f.vehicle_file).fixed_build()
    h = np.asarray(unrolled_terms(fixed).map(n)(X.T)).T[:, 0]
    above = h > f.backup["blend_start"] + 1e-6
    bd, dt = f.input_bounds, f.dt
    box_ok = ((-bd["delta_max"] - X[:, 3]) / dt <= U[:, 0]) & (
        U[:, 0] <= (bd["delta_max"] - X[:, 3]) / dt) & (
        (bd["tau_lo"] - X[:, 4]) / dt <= U[:, 1]) & (U[:, 1] <= (bd["tau_hi"] - X[:, 4]) / dt)
    chosen = np.flatnonzero(above & box_ok)
    assert len(chosen) >= 1000, len(chosen)
    assert np.mean(above) < 0.9  # the draw also reaches where the filter blends
    for k in chosen:
        u, info = f.step(X[k], U[k])
        assert info.ok and not info.active and info.blend == 0.0, (X[k], info)  # exact: pass-through (a documented constant)
        np.testing.assert_array_equal(u, U[k])  # exact: pass-through
    u_batch, info_batch = f.step_batch(X[chosen], U[chosen])
    np.testing.assert_array_equal(u_batch, U[chosen])  # exact: pass-through
    assert np.all(info_batch["status"] == 0)


def test_measured_steer_beyond_the_stop_is_answered(default_filter):
    """Where the measured angle is past the 0.71 rad stop (the angle and rate bounds cross),
    the answer is defined: the box asks for a rate that brings the command back to the stop."""
    dmax, dt = default_filter.input_bounds["delta_max"], default_filter.dt
    for delta in (0.72, 0.74, -0.74):
        x = np.array([0.1, -0.1, 7.0, delta, 300.0])
        for request in (5.0, 0.0, -5.0):
            u, info = default_filter.step(x, [request * np.sign(delta), 0.0])
            assert info.ok
            assert abs(delta + u[0] * dt) <= dmax + 1e-12
    u, info = default_filter.step([0.1, -0.1, 7.0, 0.8, 300.0], [1.0, 0.0])
    assert info.status.name == "ERR_STATE_RANGE"  # beyond [limits] delta_abs_max: not judged


# The figure-8's sensor noise makes each run one draw of a chaotic closed loop, so its outcomes
# are asserted as rates over noise seeds, not one seed's result. These are the tuning seeds, a
# small sample: 0 spins of 3 bounds the spin rate by 56 % (95 % Wilson), a regression check;
# the evidence is docs/results.md's held-out 10000-10019 (python -m slipguard.sim.compare
# --switch --seeds 10000-10019): 0 of 20 spun (0-16 %), all five transitions on 19 of 20.
FIGURE8_SEEDS = (1, 2, 3)
FIGURE8_PASSES = 2  # at least 2 of the 3 make all five transitions (2 do today; seed 1 six)


@pytest.fixture(scope="module")
def figure8(default_filter):
    """Per seed: (filtered run, unfiltered replay, their summaries)."""
    h_of = reference_h(default_filter)
    out = {}
    for seed in FIGURE8_SEEDS:
        filtered, unfiltered = run_experiment(default_filter, seed=seed)
        out[seed] = filtered, unfiltered, summarize(filtered, h_of), summarize(unfiltered, h_of)
    return out


@pytest.mark.slow
def test_figure8_filtered_never_spins(figure8):
    """0 spins over the seeds (a spin on any seed fails)."""
    for seed, (filtered, _, s, _) in figure8.items():
        assert len(filtered.t) >= 60 / 0.005 and not filtered.stopped, seed
        assert not s["spun_out"], (seed, s)


@pytest.mark.slow
def test_figure8_makes_all_five_transitions(figure8):
    """docs/results.md's "five transitions", counted by the metric on the filtered run's true
    beta, on at least FIGURE8_PASSES of the seeds; the replayed driver alone spins before the
    first on every seed."""
    assert FIGURE8_TRANSITIONS == 5
    made = {seed: s["transitions"] for seed, (_, _, s, _) in figure8.items()}
    assert sum(n == 5 for n in made.values()) >= FIGURE8_PASSES, made
    assert all(s_unfiltered["transitions"] == 0 for *_, s_unfiltered in figure8.values())


@pytest.mark.slow
def test_figure8_stays_in_the_fitted_ellipse(default_filter, figure8):
    """On the mismatched car the d = 1 ellipse (the MPREl itself) holds to the tolerance on
    every seed; the filter's own barrier (d - d_margin) is reported, not asserted: the car is
    not its model."""
    assert default_filter.ellipse["d"] == 1.0  # exact: codegen-text
    for seed, (_, _, s, _) in figure8.items():
        assert s["min_h"] >= -H_TOLERANCE, (seed, s["min_h"])
        own_true = s["min_h"] - default_filter.d_margin
        print(f"\nfigure-8 seed {seed}: min h (d = 1) {s['min_h']:.3f}; own barrier (d - "
              f"{default_filter.d_margin}) on the true state {own_true:.3f}, as the filter saw "
              f"it (info.h, measured state) {s['min_filter_h']:.3f}")


@pytest.mark.slow
def test_figure8_replayed_inputs_spin(figure8):
    """The driver's asks alone spin the car on every seed."""
    for seed, (_, _, _, s) in figure8.items():
        assert s["spun_out"], (seed, s)
