"""The mu-drop scenario (``scheduled.run_mu_drop``: a drift at 8 m/s on mu 0.6, the road to 0.3
at t = 3 s) with the friction estimator in the loop instead of a scripted estimate delay:
``slipguard.FrictionAwareFilter`` measures the car and picks the friction it filters at
(docs/estimator.md). Also the grip-driving check (the tires in their linear range)."""
from __future__ import annotations

import math

import numpy as np

from ..bindings.friction_aware import FrictionAwareFilter
from ..vehicles.config import load_vehicle
from .loop import Log, SensorNoise, simulate
from .scheduled import DRIVER, MU_DRY, MU_WET, T_DROP, _plant, _summary, equilibrium_at, \
    scheduled_reference

WARMUP_TICKS = 200  # 1 s of the steady dry drift shown to the estimator before t = 0


class Recorder:
    """A friction-aware filter that keeps each step's estimator fields (for the log)."""

    def __init__(self, fa: FrictionAwareFilter):
        self.fa, self.rows = fa, []

    def __getattr__(self, name):
        return getattr(self.fa, name)

    def step(self, x, u_des):
        u, info = self.fa.step(x, u_des)
        self.rows.append((info.mu_hat, info.mu_sigma, info.mu_used, info.excited,
                          int(info.est_status)))
        return u, info


def run_mu_drop_estimated(noise: SensorNoise | None = None, seed: int = 0,
                          duration: float = 10.0, fa: FrictionAwareFilter | None = None):
    """(log, estimator trace (n, 5): mu_hat, sigma, mu_used, excited, est_status; true mu (n,);
    summary row). The estimator is reset to mu0 = 0.6 and shown WARMUP_TICKS of the steady dry
    drift first (the host has been driving on the dry road)."""
    vehicle = load_vehicle().vehicle
    r, delta, tau = equilibrium_at(vehicle, -0.44, 8.0, MU_DRY)
    x0 = np.array([r, -0.44, 8.0, delta, tau])
    hw = delta * vehicle.steering_ratio
    fa = fa or FrictionAwareFilter()
    fa.reset(mu0=MU_DRY)
    for _ in range(WARMUP_TICKS):
        fa.step(x0, np.zeros(2))
    rec = Recorder(fa)
    dmax = fa.envelope["delta_max"]
    dry, wet = _plant(vehicle, MU_DRY, dmax), _plant(vehicle, MU_WET, dmax)
    log = simulate(x0, lambda t, x: (hw, tau), DRIVER, lambda t: dry if t < T_DROP else wet,
                   rec, duration, noise=noise, seed=seed)
    trace = np.array(rec.rows)
    mu_true = np.where(log.t < T_DROP, MU_DRY, MU_WET)

    def road(t):
        return MU_DRY if t < T_DROP else MU_WET

    row = _summary(log, scheduled_reference(fa.scheduled, road), "mu-drop-0.6-to-0.3",
                   "friction-aware")
    row["mu_within_10pct_s"] = time_to_track(log, trace, mu_true)
    return log, trace, mu_true, row


def time_to_track(log: Log, trace: np.ndarray, mu_true: np.ndarray, tol: float = 0.1) -> float:
    """Seconds after the drop until |mu_hat - mu| <= tol mu (first time; nan if never)."""
    after = log.t >= T_DROP
    inside = after & (np.abs(trace[:, 0] - mu_true) <= tol * mu_true)
    idx = np.flatnonzero(inside)
    return float(log.t[idx[0]] - T_DROP) if len(idx) else math.nan


def coverage(trace: np.ndarray, mu_true: np.ndarray, k: float = 2.0) -> tuple[int, int]:
    """(steps with |mu_hat - mu| <= k sigma, steps) over the excited steps."""
    exc = trace[:, 3] == 1
    return int(np.sum(np.abs(trace[exc, 0] - mu_true[exc]) <= k * trace[exc, 1])), int(exc.sum())


def run_grip(mu: float = 0.6, duration: float = 4.0, noise: SensorNoise | None = None,
             seed: int = 0):
    """Grip driving: 7 m/s, a gentle constant steer (0.5 rad of handwheel) and 150 N m, on
    friction mu; the tires stay in their linear range. Returns (log, trace)."""
    vehicle = load_vehicle().vehicle
    fa = FrictionAwareFilter()
    fa.reset(mu0=mu)
    rec = Recorder(fa)
    plant = _plant(vehicle, mu, fa.envelope["delta_max"])
    x0 = np.array([0.0, 0.0, 7.0, 0.0, 150.0])
    log = simulate(x0, lambda t, x: (0.5, 150.0), DRIVER, plant, rec, duration, noise=noise,
                   seed=seed)
    return log, np.array(rec.rows)
