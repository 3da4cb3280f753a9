"""An independent numpy implementation of the paper's model (not CasADi), for the tests.

Written straight from eqs. (r), (lateral), (vertical), (longitudinal), (slips) of the paper
and the conventions of docs/design.md; it shares no code with symbolic/.
"""
from __future__ import annotations

import numpy as np


class NumpyModel:
    """f(x) and the ellipse barrier for a vehicle given as a mapping of parameters."""

    def __init__(self, vehicle, ellipse, d_margin=0.0):
        self.v = dict(vehicle)
        self.e = dict(ellipse)
        self.d_margin = d_margin
        L = self.v["lf"] + self.v["lr"]
        self.Fz_f = self.v["m"] * self.v["g"] * self.v["lr"] / L
        self.Fz_r = self.v["m"] * self.v["g"] * self.v["lf"] / L

    @staticmethod
    def tire(alpha, Fmax, C):
        """Lateral force [N] of eq. (lateral)."""
        alpha_sl = np.arctan(3 * Fmax / C)
        t = np.tan(alpha)
        if abs(alpha) < alpha_sl:
            return -C * t + C * C / (3 * Fmax) * abs(t) * t - C**3 / (27 * Fmax**2) * t**3
        return -Fmax * np.sign(alpha)

    def slips(self, x):
        """(alpha_f, alpha_r) [rad]."""
        r, beta, V, delta, _ = x
        lf, lr = self.v["lf"], self.v["lr"]
        alpha_f = np.arctan2(V * np.sin(beta) + lf * r, V * np.cos(beta)) - delta
        alpha_r = np.arctan2(V * np.sin(beta) - lr * r, V * np.cos(beta))
        return alpha_f, alpha_r

    def forces(self, x):
        """(Fy_f, Fx_r, Fy_r, Fmax_f, Fmax_r) [N]."""
        v = self.v
        mu = v["mu"]
        alpha_f, alpha_r = self.slips(x)
        Fx_r = float(np.clip(x[4] / v["rw"], -mu * self.Fz_r, mu * self.Fz_r))
        Fmax_f = mu * self.Fz_f
        Fmax_r = np.sqrt((mu * self.Fz_r) ** 2 - v["gamma"] * Fx_r**2)
        return (self.tire(alpha_f, Fmax_f, v["Cf"]), Fx_r, self.tire(alpha_r, Fmax_r, v["Cr"]),
                Fmax_f, Fmax_r)

    def f(self, x):
        """Drift dynamics f(x) (5,)."""
        r, beta, V, delta, _ = x
        v = self.v
        Fy_f, Fx_r, Fy_r, _, _ = self.forces(x)
        r_dot = (v["lf"] * Fy_f * np.cos(delta) - v["lr"] * Fy_r) / v["Iz"]
        beta_dot = (Fy_f * np.cos(delta - beta) - Fx_r * np.sin(beta)
                    + Fy_r * np.cos(beta)) / (v["m"] * V) - r
        V_dot = (-Fy_f * np.sin(delta - beta) + Fx_r * np.cos(beta) + Fy_r * np.sin(beta)) / v["m"]
        return np.array([r_dot, beta_dot, V_dot, 0.0, 0.0])

    def h(self, x):
        e = self.e
        return e["d"] - self.d_margin - (e["a"] * x[1] ** 2 + e["b"] * x[1] * x[0] + e["c"] * x[0] ** 2)

    def grad_h(self, x):
        e = self.e
        r, beta = x[0], x[1]
        return np.array([-(e["b"] * beta + 2 * e["c"] * r), -(2 * e["a"] * beta + e["b"] * r),
                         0.0, 0.0, 0.0])

    def lfh(self, x):
        """L_f h = grad h . f."""
        return float(self.grad_h(x) @ self.f(x))

    def branch(self, x):
        """(front sliding?, rear sliding?) and the distance of each slip to its kink [rad]."""
        Fy_f, Fx_r, Fy_r, Fmax_f, Fmax_r = self.forces(x)
        alpha_f, alpha_r = self.slips(x)
        sl_f = np.arctan(3 * Fmax_f / self.v["Cf"])
        sl_r = np.arctan(3 * Fmax_r / self.v["Cr"])
        return (abs(alpha_f) > sl_f, abs(alpha_r) > sl_r,
                min(abs(abs(alpha_f) - sl_f), abs(abs(alpha_r) - sl_r)))
