"""A driver who can accelerate a drift: gain-scheduled LQR on the model's accelerating drifts.

Holding a drift while the speed grows needs the countersteer and the torque to change with
speed (at beta = -0.44 on mu = 0.3 the yaw rate falls from 0.56 rad/s at 5 m/s to 0.24 at
12 m/s, the countersteer grows from -3.4 to -5.5 rad of handwheel). A scripted ask cannot do
that: the drift is open-loop unstable. This driver does what a skilled one does, on the
model of the filter (so it is the best case of a driver, not a second filter):

- the *plan* at speed V is the model's accelerating drift: (r, delta, tau) with r_dot = 0,
  beta_dot = 0, V_dot = accel at sideslip beta_ref (solved once on a grid of speeds);
- the steering holds the drift: delta = delta_plan(V) - K_delta . (r - r_plan(V), beta - beta_ref),
  K from the continuous LQR of the (r, beta) model linearised at the plan, at the measured V;
- the torque either follows the same LQR (``greed`` None, a skilled driver) or is the plan's
  torque times ``greed`` with no feedback (a driver who asks for more than the tires give).

Units: rad, rad/s, m/s, N m; the ask is (handwheel angle rad, torque N m).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.linalg import solve_continuous_are

from ..symbolic.drift import solve_drift
from ..symbolic.model import drift_dynamics, state_symbol
from ..vehicles.config import Vehicle

# LQR weights on (r [rad/s], beta [rad]) and on (delta [rad], tau [N m]): sideslip held
# tightly, torque cheap in its own units (1e-6 per (N m)^2 ~ 1 per (1000 N m)^2).
Q_DRIFT = np.diag([1.0, 10.0])
R_DRIFT = np.diag([1.0, 1e-6])


def accelerating_drift(vehicle: Vehicle, mu: float, beta: float, V: float, accel: float,
                       guess) -> np.ndarray:
    """(r, delta, tau) of the model's drift at sideslip beta, speed V on friction mu that
    accelerates at ``accel`` [m/s^2] with r and beta steady."""
    z, left, msg = solve_drift(vehicle, beta, guess, V=V, mu=mu, accel=accel)
    if left > 1e-7:
        raise RuntimeError(f"no accelerating drift at beta={beta}, V={V}, mu={mu}: {msg}")
    return z


@dataclass
class DriftDriver:
    """The ask of a driver accelerating a drift at beta_ref (see the module docstring)."""

    vehicle: Vehicle
    mu: float
    beta_ref: float
    accel: float  # [m/s^2] the plan's acceleration
    v_top: float  # [m/s] the plan stops accelerating here (the plan is then the steady drift)
    greed: float | None = None  # None: LQR torque; else torque = greed * plan torque
    v_grid: np.ndarray | None = None

    def __post_init__(self):
        if self.v_grid is None:
            self.v_grid = np.linspace(4.0, self.v_top + 3.0, 45)
        x = state_symbol()
        f3 = drift_dynamics(x, self.vehicle, mu=self.mu)[:3]
        jac = ca.Function("drift_jacobian", [x], [ca.jacobian(f3, x)])
        self._plans = {}
        for accel in (self.accel, 0.0):
            guess, rows = [0.5, -0.2, 450.0], []
            for V in self.v_grid:
                z = accelerating_drift(self.vehicle, self.mu, self.beta_ref, V, accel, guess)
                guess = z
                J = np.asarray(jac([z[0], self.beta_ref, V, z[1], z[2]]))
                A, B = J[:2, :2], J[:2, 3:5]
                P = solve_continuous_are(A, B, Q_DRIFT, R_DRIFT)
                rows.append((z, np.linalg.solve(R_DRIFT, B.T @ P)))
            self._plans[accel] = rows

    def plan(self, V: float, accelerating: bool):
        """(plan (r, delta, tau), LQR gain 2x2) at speed V, interpolated on the grid."""
        rows = self._plans[self.accel if accelerating else 0.0]
        Vc = float(np.clip(V, self.v_grid[0], self.v_grid[-1]))
        k = int(np.clip(np.searchsorted(self.v_grid, Vc), 1, len(self.v_grid) - 1))
        w = (Vc - self.v_grid[k - 1]) / (self.v_grid[k] - self.v_grid[k - 1])
        z = (1 - w) * rows[k - 1][0] + w * rows[k][0]
        K = (1 - w) * rows[k - 1][1] + w * rows[k][1]
        return z, K

    def steady(self, V: float) -> np.ndarray:
        """The start state: the steady drift (no acceleration) at speed V."""
        r, delta, tau = accelerating_drift(self.vehicle, self.mu, self.beta_ref, V, 0.0,
                                           self.plan(V, False)[0])
        return np.array([r, self.beta_ref, V, delta, tau])

    def ask(self, t: float, x) -> tuple[float, float]:
        """(handwheel [rad], torque [N m]) at time t for the measured state x."""
        accelerating = x[2] < self.v_top
        z, K = self.plan(x[2], accelerating)
        u = np.array([z[1], z[2]]) - K @ np.array([x[0] - z[0], x[1] - self.beta_ref])
        torque = u[1] if self.greed is None else self.greed * z[2]
        return float(u[0] * self.vehicle.steering_ratio), float(torque)
