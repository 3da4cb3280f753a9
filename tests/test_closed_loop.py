"""Closed loop (docs/design.md): the default filter keeps the car recoverable and lets it drift."""
from __future__ import annotations

import numpy as np
import pytest

from slipguard.sim.experiment import run_experiment
from slipguard.sim.loop import SPIN_BETA
from slipguard.sim.metrics import H_TOLERANCE, summarize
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


def test_deep_inside_the_request_passes_exactly(default_filter):
    rng = np.random.default_rng(8)
    bounds = default_filter.input_bounds
    dt = default_filter.dt
    checked = 0
    for _ in range(2000):
        x = np.array([rng.uniform(-0.15, 0.15), rng.uniform(-0.08, 0.08), rng.uniform(5, 9),
                      rng.uniform(-0.1, 0.1), rng.uniform(50, 600)])
        u_des = np.array([rng.uniform(-2, 2), rng.uniform(-2e4, 2e4)])
        inside_box = (abs(x[3] + u_des[0] * dt) <= bounds["delta_max"]
                      and bounds["tau_lo"] <= x[4] + u_des[1] * dt <= bounds["tau_hi"])
        u, info = default_filter.step(x, u_des)
        if info.h > 0.5 and inside_box and not info.active:
            np.testing.assert_array_equal(u, u_des)
            checked += 1
    assert checked > 1000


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


@pytest.fixture(scope="module")
def figure8(default_filter):
    filtered, unfiltered = run_experiment(default_filter)
    h_of = reference_h(default_filter)
    return filtered, unfiltered, summarize(filtered, h_of), summarize(unfiltered, h_of)


def test_figure8_filtered_never_spins(figure8):
    filtered, _, s, _ = figure8
    assert len(filtered.t) >= 60 / 0.005 and not filtered.stopped
    assert not s["spun_out"], s


def test_figure8_replayed_inputs_spin(figure8):
    _, unfiltered, _, s = figure8
    assert s["spun_out"], s
