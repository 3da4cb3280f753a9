"""The friction estimator, written once in CasADi on the filter's model (docs/estimator.md).

An extended Kalman filter on z = (r, beta, V, mu): r, beta, V follow the model of
``model.drift_dynamics`` (the same tire, loads and rear drive as the safety filter) driven by
the applied delta and tau, integrated over one control period dt by one RK4 step; mu is a
random walk. The measurement is (r, beta, V), so H = [I3 0]. CasADi writes the discrete
prediction z+ = Phi(z, u) and its Jacobian F = dPhi/dz; the covariance update (Joseph form,
symmetrised, diagonal floored, SPD checked by a Cholesky factorisation) is a small fixed-size
update in ``codegen/templates/estimator.c.in``.

Observability of mu: it enters the prediction only through the tire forces' saturation (the
cubic's C^2/(3 Fy_max) terms and the sliding branch), so in the tires' linear range the
prediction does not depend on mu. The column F[0:3, 3] (the one-period change of the
predicted measurement per unit mu) divided by the measurement noise is the excitation
measure s; below ``excite_threshold`` the estimate is not updated (the mu row of the Kalman gain
is zeroed, a Schmidt "consider" update; the Joseph form stays exact for that gain) and its
variance grows by ``mu_walk_std_idle`` per period.
"""
from __future__ import annotations

from dataclasses import astuple, dataclass, fields

import casadi as ca

from ..vehicles.config import VehicleConfig
from .model import drift_dynamics

NZ = 4  # r, beta, V, mu
NM = 3  # measured: r, beta, V
Z_NAMES = ("r", "beta", "V", "mu")


@dataclass(frozen=True)
class EstimatorTuning:
    """The estimator's numbers (docs/estimator.md says how each was measured). Per control
    period unless stated; standard deviations in the state's units."""

    meas_std: tuple[float, float, float] = (0.01, 0.005, 0.05)  # R: r rad/s, beta rad, V m/s
    process_std: tuple[float, float, float] = (5e-4, 1e-4, 2e-4)  # Q on r, beta, V
    mu_walk_std: float = 3e-4  # Q on mu while excited [-/period]
    mu_walk_std_idle: float = 0.01  # Q on mu while not excited: sigma grows [-/period]
    mu0_std: float = 0.25  # sigma of mu after init or a tick reset [-]
    mu_sigma_max: float = 1.0  # sigma of mu stops growing here [-]
    excite_threshold: float = 0.15  # s = |F[0:3,3] / meas_std| above this: excited [-]
    mu_min: float = 0.1  # the estimate is kept in [mu_min, mu_max] [-]
    mu_max: float = 1.2
    p_floor: tuple[float, float, float, float] = (1e-10, 1e-10, 1e-8, 1e-8)  # diag floor of P
    max_gap: int = 20  # a tick gap of 2..max_gap periods is predicted through; beyond: restart
    jump_alpha: float = 0.2  # change detector: EMA weight of the normalised mu innovation
    jump_level: float = 1.0  # |EMA| above this: the friction changed ...
    mu_jump_std: float = 0.15  # ... and the mu variance gets this (squared) added
    k_sigma: float = 2.0  # friction-aware filter: mu_used = mu_hat - k_sigma max(0, sigma -
    sigma_ok: float = 0.05  # sigma_ok), clipped to [mu_floor, the schedule's top] ...
    mu_floor: float = 0.2  # ... (mu_floor: the schedule's lowest fitted mu) [-]

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


DEFAULT_TUNING = EstimatorTuning()


@dataclass
class EstimatorSpec:
    """What codegen needs for one estimator: the config (vehicle, dt, limits), the tuning and
    the prediction Function (z[4], u[2] = (delta, tau)) -> (z_next[4], F[16] row-major)."""

    config: VehicleConfig
    tuning: EstimatorTuning
    predict: ca.Function

    @property
    def values(self) -> tuple:
        return astuple(self.tuning)


def continuous(z, u, config: VehicleConfig):
    """dz/dt: (r_dot, beta_dot, V_dot, 0) of the model at friction z[3]."""
    x = ca.vertcat(z[0], z[1], z[2], u[0], u[1])
    f = drift_dynamics(x, config.vehicle, mu=z[3])
    return ca.vertcat(f[0], f[1], f[2], 0)


def discrete(z, u, config: VehicleConfig):
    """One RK4 step of ``continuous`` over the control period (inputs held)."""
    dt = config.dt
    k1 = continuous(z, u, config)
    k2 = continuous(z + dt / 2 * k1, u, config)
    k3 = continuous(z + dt / 2 * k2, u, config)
    k4 = continuous(z + dt * k3, u, config)
    return z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def build_estimator_spec(config: VehicleConfig,
                         tuning: EstimatorTuning = DEFAULT_TUNING) -> EstimatorSpec:
    z = ca.SX.sym("z", NZ)
    u = ca.SX.sym("u", 2)
    zn = discrete(z, u, config)
    F = ca.jacobian(zn, z)
    predict = ca.Function("predict", [z, u], [ca.densify(zn), ca.densify(ca.vec(F.T))],
                          ["z", "u"], ["z_next", "F"], {"cse": True})
    return EstimatorSpec(config=config, tuning=tuning, predict=predict)
