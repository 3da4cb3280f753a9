"""The model's drift states: the one solver of r_dot = beta_dot = 0, V_dot = accel.

At a sideslip beta, three of (r, V, delta, tau) are unknown and one is given: the speed V (the
recovery study's and the drift driver's question: which yaw rate, steer and torque hold this
drift, or accelerate it) or the yaw rate r (the paper's equilibrium scenario: at which speed).
Unbounded problems use Powell's hybrid method (``scipy.optimize.fsolve``); with ``bounds`` a
bounded least-squares search keeps |delta| within the stop, so that the spurious roots with the
wheels past it are not found.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.optimize import fsolve, least_squares

from ..vehicles.config import Vehicle
from .model import drift_dynamics, state_symbol


def solve_drift(vehicle: Vehicle, beta: float, guess, *, V: float | None = None,
                r: float | None = None, mu=None, accel: float = 0.0, bounds=None,
                weights=None) -> tuple[np.ndarray, float, str]:
    """The unknowns z and the largest residual left [SI], with the solver's message.

    Give exactly one of ``V`` [m/s] (then z = (r, delta, tau)) and ``r`` [rad/s] (then
    z = (V, delta, tau)); beta [rad], mu [-] (default the vehicle's), accel [m/s^2]. The
    residual is f(x)[:3] - (0, 0, accel), times ``weights`` if given (a least-squares scaling);
    ``bounds`` = (lower, upper) on z selects the bounded search."""
    if (V is None) == (r is None):
        raise ValueError("solve_drift: give exactly one of V and r")
    x = state_symbol()
    f = ca.Function("f", [x], [drift_dynamics(x, vehicle, mu=mu)])

    def state(z):
        return [z[0], beta, V, z[1], z[2]] if r is None else [r, beta, z[0], z[1], z[2]]

    def residual(z):
        res = np.asarray(f(state(z))).ravel()[:3] - [0.0, 0.0, accel]
        return res if weights is None else res * np.asarray(weights)

    if bounds is None:
        z, _, _, message = fsolve(residual, guess, full_output=True)
    else:
        sol = least_squares(residual, guess, bounds=bounds, xtol=1e-14, ftol=1e-14, gtol=1e-14)
        z, message = sol.x, sol.message
    left = float(np.max(np.abs(np.asarray(f(state(z))).ravel()[:3] - [0.0, 0.0, accel])))
    return np.asarray(z, float), left, message
