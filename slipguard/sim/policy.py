"""The recovery policy u_b(x) of the look-ahead filter, in numpy: the yardstick of takeover.

The same formula the filter's rollout uses (vehicle file, ``[backup]``), written here
independently of the generated C so the intervention metrics can measure every filter (the
paper's and the one-step filter have no policy of their own) against the command a full
recovery would give, and so tests can check the C's recovery output against it:
    delta_dot_b = R_delta s((-delta_max s_p(r / eps_r) - delta) / eps_delta),
    tau_dot_b   = R_tau s(-tau / eps_tau),        s(z) = z / sqrt(1 + z^2),
s_p(z) = z / (1 + z^p)^(1/p), p = [backup] sign_power,
then kept in the actuator box of one control period (as the filter keeps it).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bindings.filter import SafetyFilter


def smooth_sign(z):
    """z / sqrt(1 + z^2)."""
    z = np.asarray(z, float)
    return z / np.sqrt(1.0 + z * z)


def power_sign(z, power: int = 2):
    """z / (1 + |z|^p)^(1/p); ``smooth_sign`` itself at p = 2."""
    if power == 2:
        return smooth_sign(z)
    z = np.asarray(z, float)
    return z / (1.0 + np.abs(z) ** power) ** (1.0 / power)


@dataclass(frozen=True)
class RecoveryPolicy:
    """The smoothed recovery policy of a vehicle file's ``[backup]`` settings and its box.

    delta_rate [rad/s], tau_rate [N m/s], eps_r [rad/s], eps_delta [rad], eps_tau [N m],
    delta_max [rad], tau_lo, tau_hi [N m], dt [s] (the control period of the box),
    sign_power [-] (the countersteer direction's s_p).
    """

    delta_rate: float
    tau_rate: float
    eps_r: float
    eps_delta: float
    eps_tau: float
    delta_max: float
    tau_lo: float
    tau_hi: float
    dt: float
    sign_power: int = 2

    @classmethod
    def of(cls, f) -> "RecoveryPolicy":
        """The policy of a look-ahead filter ``f`` (its ``backup`` and ``input_bounds``)."""
        b, box = f.backup, f.input_bounds
        if b is None or box is None:
            raise ValueError(f"{f!r} has no recovery policy (not a look-ahead filter)")
        return cls(b["delta_rate"], b["tau_rate"], b["eps_r"], b["eps_delta"], b["eps_tau"],
                   box["delta_max"], box["tau_lo"], box["tau_hi"], f.dt,
                   int(b.get("sign_power", 2)))

    def __call__(self, x) -> np.ndarray:
        """u_b at x: (..., 5) states -> (..., 2) rates [rad/s, N m/s], inside the box."""
        x = np.asarray(x, float)
        r, delta, tau = x[..., 0], x[..., 3], x[..., 4]
        target = -self.delta_max * power_sign(r / self.eps_r, self.sign_power)
        u = np.stack([self.delta_rate * smooth_sign((target - delta) / self.eps_delta),
                      self.tau_rate * smooth_sign(-tau / self.eps_tau)], axis=-1)
        lo = np.stack([(-self.delta_max - delta) / self.dt, (self.tau_lo - tau) / self.dt], -1)
        hi = np.stack([(self.delta_max - delta) / self.dt, (self.tau_hi - tau) / self.dt], -1)
        return np.clip(u, lo, hi)


_YARDSTICK: list = []


def default_yardstick() -> tuple[RecoveryPolicy, tuple[float, float]]:
    """(u_b, QP weights (w_delta, w_tau)) of the committed default filter: the yardstick every
    filter's intervention is measured against (loaded once)."""
    if not _YARDSTICK:
        f = SafetyFilter()
        _YARDSTICK.append((RecoveryPolicy.of(f), (f.gains["w_delta"], f.gains["w_tau"])))
    return _YARDSTICK[0]
