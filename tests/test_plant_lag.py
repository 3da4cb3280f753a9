"""The simulated car's actuator lags: exact for every lag, 0 and sub-millisecond included.

An explicit RK4 step on x' = (cmd - x)/T is unstable for T below about h/2.8 (0.36 ms at the
plant's 1 ms sub-step), and the campaign draws lags from 0: the torque then rang between its
stops (a commanded 0 N m became 1000 N m within a period). The plant puts the actuators on
their exact exponential path; these tests hold it there and check the body's RK4 against a
10x finer sub-step.
"""
import math

import numpy as np
import pytest

from slipguard.codegen.plant import PLANT_DT, PLANT_SUBSTEPS
from slipguard.sim.plant import Plant
from slipguard.symbolic.plant import PlantParams, plant_period_function
from slipguard.vehicles.config import load_vehicle

VEHICLE = load_vehicle().vehicle
X0 = np.array([-0.656, 0.343, 6.07, -0.157, 237.0])  # a drift, torque on


@pytest.mark.parametrize("lag", [1e-5, 3.25e-4, 1e-3, 0.01, 0.04])
def test_the_lag_follows_its_exponential(lag):
    plant = Plant(VEHICLE, PlantParams(mu=0.27, T_delta=lag, T_tau=lag, delta_max=0.71,
                                       tau_max=1000.0))
    x, cmd = X0.copy(), np.array([0.3, 0.0])
    for k in range(1, 41):
        x = plant.step(x, cmd)
        decay = math.exp(-k * PLANT_DT / lag)
        want = cmd + (X0[3:5] - cmd) * decay
        # the exact path, up to the rounding of 5 k sub-steps of exp (1e-12 of the swing)
        np.testing.assert_allclose(x[3:5], want, rtol=0,
                                   atol=1e-12 * float(np.max(np.abs(X0[3:5] - cmd))))
        assert 0.0 <= x[4] <= X0[4] and X0[3] <= x[3] <= cmd[0]  # never past the command


@pytest.mark.slow
@pytest.mark.parametrize("lag_d, lag_t", [(0.0, 0.0), (3e-4, 2e-4), (0.05, 0.03)])
def test_the_body_converges_with_the_sub_step(lag_d, lag_t):
    params = PlantParams(mu=0.27, h_cg=0.3, T_delta=lag_d, T_tau=lag_t, delta_max=0.71,
                         tau_max=1000.0)
    coarse = plant_period_function(PLANT_DT, PLANT_SUBSTEPS)
    fine = plant_period_function(PLANT_DT, 10 * PLANT_SUBSTEPS)
    p = np.array(params.vector(VEHICLE))
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(100):
        x = np.array([rng.uniform(-1, 1), rng.uniform(-0.8, 0.8), rng.uniform(3, 15),
                      rng.uniform(-0.7, 0.7), rng.uniform(0, 1000)])
        # what one period can ask: 10 rad/s and 5e4 N m/s (the filter's rate limits) x 5 ms
        cmd = np.clip(x[3:5] + [rng.uniform(-0.05, 0.05), rng.uniform(-250, 250)],
                      [-0.71, 0.0], [0.71, 1000.0])
        a = np.asarray(coarse(x, cmd, p)).ravel()
        b = np.asarray(fine(x, cmd, p)).ravel()
        worst = max(worst, float(np.max(np.abs(a[:3] - b[:3]))))
        np.testing.assert_allclose(a[3:], b[3:], rtol=1e-12, atol=1e-9)  # exact paths
    # r [rad/s], beta [rad], V [m/s] after one 5 ms period: the 1 kHz RK4 within 1e-4 of the
    # 10 kHz one (measured: 1.5e-5 ideal, 8e-7 at 50/30 ms, 6e-5 at sub-millisecond lags,
    # where the actuator steps within the first sub-step and the body sees a kink)
    assert worst < 1e-4, worst
