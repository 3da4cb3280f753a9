"""The single-track vehicle model of the paper's eq. (r), written once in CasADi SX.

State x = [r, beta, V, delta, tau]: yaw rate [rad/s], sideslip [rad], speed [m/s], road-wheel
steer [rad], rear-wheel torque [N m]. Input u = [delta_dot, tau_dot] [rad/s, N m/s].
x_dot = f(x) + g(x) u, with the coupled-slip tire of eq. (lateral), static loads (vertical),
rear-wheel drive (longitudinal) and atan2 slip angles (slips). Conventions: docs/design.md.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Union

import casadi as ca

from ..vehicles.config import Vehicle
from .interface import NU, NX

# An SX expression or a number: the model's functions take either (the plant passes symbols
# for every vehicle number, the filter's model passes the vehicle file's floats).
SXLike = Union[ca.SX, float]



def lateral_force(alpha: SXLike, Fy_max: SXLike, C: SXLike) -> ca.SX:
    """Lateral tire force [N] of the paper's eq. (lateral) at slip angle alpha [rad].

    Cubic in tan(alpha) below the sliding angle alpha_sl = atan(3 Fy_max / C), flat at
    -Fy_max sgn(alpha) above it. The two branches meet with equal value and slope (C^1).
    """
    t = ca.tan(alpha)
    grip = -C * t + C**2 / (3.0 * Fy_max) * ca.fabs(t) * t - C**3 / (27.0 * Fy_max**2) * t**3
    slide = -Fy_max * ca.sign(alpha)
    # |alpha| < alpha_sl = atan(3 Fy_max / C), tested as |tan alpha| < 3 Fy_max / C on
    # |alpha| < pi/2 (where tan is monotonic): the same branch without an atan per call.
    in_grip = ca.logic_and(ca.fabs(alpha) < ca.pi / 2, ca.fabs(t) < 3.0 * Fy_max / C)
    return ca.if_else(in_grip, grip, slide, True)


@dataclass
class TireState:
    """Intermediate tire quantities, kept for plots and tests."""

    alpha_f: ca.SX
    alpha_r: ca.SX
    Fx_r: ca.SX
    Fy_f: ca.SX
    Fy_r: ca.SX
    Fy_max_f: ca.SX
    Fy_max_r: ca.SX


def slip_angles(r: SXLike, beta: SXLike, V: SXLike, delta: SXLike, lf: SXLike,
                lr: SXLike) -> tuple[ca.SX, ca.SX]:
    """Front and rear axle slip angles [rad] (atan2 of the axles' lateral and longitudinal
    velocities; the front one relative to the road-wheel angle delta)."""
    alpha_f = ca.atan2(V * ca.sin(beta) + lf * r, V * ca.cos(beta)) - delta
    alpha_r = ca.atan2(V * ca.sin(beta) - lr * r, V * ca.cos(beta))
    return alpha_f, alpha_r


def body_dynamics(r: SXLike, beta: SXLike, V: SXLike, delta: SXLike, Fx_r: SXLike,
                  Fy_f: SXLike, Fy_r: SXLike, m: SXLike, Iz: SXLike, lf: SXLike,
                  lr: SXLike) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(r_dot, beta_dot, V_dot) of eq. (r) for given axle forces [N] (Fx,f = 0, so the front
    longitudinal terms drop): shared by the filter's model and the simulated car."""
    r_dot = (lf * Fy_f * ca.cos(delta) - lr * Fy_r) / Iz
    beta_dot = (Fy_f * ca.cos(delta - beta) - Fx_r * ca.sin(beta)
                + Fy_r * ca.cos(beta)) / (m * V) - r
    V_dot = (-Fy_f * ca.sin(delta - beta) + Fx_r * ca.cos(beta) + Fy_r * ca.sin(beta)) / m
    return r_dot, beta_dot, V_dot


def tire_forces(x: ca.SX, vehicle: Vehicle, mu: SXLike | None = None) -> TireState:
    """Slip angles and axle forces at state x (mu defaults to the vehicle's)."""
    r, beta, V, delta, tau = (x[i] for i in range(NX))
    mu = vehicle.mu if mu is None else mu
    lf, lr = vehicle.lf, vehicle.lr
    Fz_f, Fz_r = vehicle.Fz_f, vehicle.Fz_r
    alpha_f, alpha_r = slip_angles(r, beta, V, delta, lf, lr)
    # Rear drive force clamped at the friction limit: above it the wheel spins, the force
    # stays at mu Fz,r and Fy,max stays real (gamma < 1 keeps it above ~10 % of mu Fz,r).
    Fx_r = ca.fmin(ca.fmax(tau / vehicle.rw, -mu * Fz_r), mu * Fz_r)
    Fy_max_f = mu * Fz_f  # Fx,f = 0
    Fy_max_r = ca.sqrt((mu * Fz_r) ** 2 - vehicle.gamma * Fx_r**2)
    Fy_f = lateral_force(alpha_f, Fy_max_f, vehicle.Cf)
    Fy_r = lateral_force(alpha_r, Fy_max_r, vehicle.Cr)
    return TireState(alpha_f, alpha_r, Fx_r, Fy_f, Fy_r, Fy_max_f, Fy_max_r)


def drift_dynamics(x: ca.SX, vehicle: Vehicle, mu: SXLike | None = None) -> ca.SX:
    """f(x) of eq. (r) as a 5x1 SX (Fx,f = 0, so the front longitudinal terms drop)."""
    r, beta, V, delta = x[0], x[1], x[2], x[3]
    t = tire_forces(x, vehicle, mu)
    r_dot, beta_dot, V_dot = body_dynamics(r, beta, V, delta, t.Fx_r, t.Fy_f, t.Fy_r,
                                           vehicle.m, vehicle.Iz, vehicle.lf, vehicle.lr)
    return ca.vertcat(r_dot, beta_dot, V_dot, 0, 0)


def input_matrix() -> ca.SX:
    """g(x): the inputs integrate into delta and tau (5x2, constant)."""
    g = ca.SX(NX, NU)  # structurally sparse: only the two integrator entries exist
    g[3, 0] = 1
    g[4, 1] = 1
    return g


def state_symbol() -> ca.SX:
    """A fresh 5x1 state symbol."""
    return ca.SX.sym("x", NX)
