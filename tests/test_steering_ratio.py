"""The vehicle file's steering_ratio is what turns handwheel into road-wheel angle in the
simulator (driver model, summaries), not a constant 15."""
from __future__ import annotations

import numpy as np
import pytest

from slipguard.sim.driver import TrackingDriver
from slipguard.sim.runs import run_scenario


class _OtherRatio:
    """The default filter, its vehicle record saying another steering ratio."""

    def __init__(self, f, ratio):
        self._f, self._ratio = f, ratio

    @property
    def vehicle(self):
        return {**self._f.vehicle, "steering_ratio": self._ratio}

    def __getattr__(self, name):
        return getattr(self._f, name)


def test_driver_takes_the_vehicles_ratio():
    x = np.array([0.0, 0.0, 7.0, 0.02, 100.0])
    driver = TrackingDriver(T_steer=0.1, T_torque=0.1)
    with pytest.raises(ValueError, match="steering ratio"):
        driver.rates(3.0, 200.0, x)  # no silent default
    for ratio in (12.0, 15.0, 18.5):
        bound = driver.for_vehicle({"steering_ratio": ratio})
        assert bound.steering_ratio == ratio  # exact: pass-through
        np.testing.assert_allclose(bound.rates(3.0, 200.0, x),
                                   [(3.0 / ratio - 0.02) / 0.1, (200.0 - 100.0) / 0.1])
    explicit = TrackingDriver(steering_ratio=10.0)
    assert explicit.for_vehicle({"steering_ratio": 12.0}).steering_ratio == 10.0  # exact: pass-through


@pytest.mark.parametrize("ratio", [12.0, 15.0])
def test_scenario_driver_uses_the_filters_vehicle_ratio(default_filter, ratio):
    f = _OtherRatio(default_filter, ratio)
    log, s = run_scenario(f, "initiation", filtered=False)
    assert log.meta["steering_ratio"] == ratio  # exact: pass-through
    # initiation: 1.5 rad of handwheel asked from delta = 0, tracked with T = 0.1 s
    assert log.u_des[0, 0] == pytest.approx(1.5 / ratio / 0.1, rel=1e-12)
    # the driver's own command, in handwheel rad, reaches the ask with the same ratio
    assert log.driver_cmd[-1, 0] * ratio == pytest.approx(1.5, rel=1e-6)
    assert s["mean_abs_steer_diff_hw_rad"] == 0.0  # unfiltered: nothing to report
