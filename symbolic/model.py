"""The single-track vehicle model of the paper's eq. (r), written once in CasADi SX.

State x = [r, beta, V, delta, tau]: yaw rate [rad/s], sideslip [rad], speed [m/s], road-wheel
steer [rad], rear-wheel torque [N m]. Input u = [delta_dot, tau_dot] [rad/s, N m/s].
x_dot = f(x) + g(x) u, with the coupled-slip tire of eq. (lateral), static loads (vertical),
rear-wheel drive (longitudinal) and the slip angles of eq. (slips). Conventions: docs/design.md.

The filter's model evaluates the tire on each axle's velocity in its wheel's frame (the slip
angle's tangent as a ratio, the sines and cosines of beta and delta once): no atan2 or tan
(``wheel_velocities``, ``lateral_force_of_velocity``). The simulated car keeps the slip angles
themselves (``slip_angles``, ``lateral_force``, ``reference_angles``): the reference the
rewrite is checked against (tests/test_slip_rewrite.py). ``body_frame_dynamics`` is the same
model in the CG's body-frame velocity (vx, vy), which the look-ahead rollout integrates
(tests/test_body_frame.py checks it against the chain rule of this form).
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



def _grip_force(t: SXLike, Fy_max: SXLike, C: SXLike) -> ca.SX:
    """The cubic branch of eq. (lateral) [N] at t = tan(alpha)."""
    return -C * t + C**2 / (3.0 * Fy_max) * ca.fabs(t) * t - C**3 / (27.0 * Fy_max**2) * t**3


def lateral_force(alpha: SXLike, Fy_max: SXLike, C: SXLike) -> ca.SX:
    """Lateral tire force [N] of the paper's eq. (lateral) at slip angle alpha [rad] (the
    simulated car's form; the filter's model uses ``lateral_force_of_velocity``).

    Cubic in tan(alpha) below the sliding angle alpha_sl = atan(3 Fy_max / C), flat at
    -Fy_max sgn(alpha) above it. The two branches meet with equal value and slope (C^1).
    """
    t = ca.tan(alpha)
    # |alpha| < alpha_sl = atan(3 Fy_max / C), tested as |tan alpha| < 3 Fy_max / C on
    # |alpha| < pi/2 (where tan is monotonic): the same branch without an atan per call.
    in_grip = ca.logic_and(ca.fabs(alpha) < ca.pi / 2, ca.fabs(t) < 3.0 * Fy_max / C)
    return ca.if_else(in_grip, _grip_force(t, Fy_max, C), -Fy_max * ca.sign(alpha), True)


def lateral_force_of_velocity(v_fwd: SXLike, v_lat: SXLike, Fy_max: SXLike,
                              C: SXLike) -> ca.SX:
    """Lateral tire force [N] of eq. (lateral) from the wheel's forward and lateral velocity
    [m/s] in its own frame, tan(alpha) = v_lat / v_fwd: ``lateral_force`` without atan2 or tan.

    Grip where |v_lat| < (3 Fy_max / C) v_fwd, which is |tan alpha| < 3 Fy_max / C on
    v_fwd > 0, i.e. on |alpha| < pi/2 (the test also implies v_fwd > 0, so the ratio is only
    taken where the wheel rolls forward). Sliding elsewhere, at -Fy_max sgn(v_lat): the force
    opposes the wheel's lateral velocity. That is ``lateral_force``'s -Fy_max sgn(alpha)
    wherever |alpha| <= pi; they differ only where atan2's angle minus delta passes +-pi (the
    axle moving backward and sideways, |beta| beyond about pi/2 - |delta|), where sgn(alpha)
    would push along the lateral velocity: the rewrite keeps the physical sign there. The
    rollout's points are never range-checked, so that branch is defined, not assumed away.
    """
    in_grip = ca.fabs(v_lat) < 3.0 * Fy_max / C * v_fwd
    # CasADi's C evaluates both branches; the ratio's denominator is v_fwd only where it is
    # used, so no division by zero (or by a negative speed) is ever computed.
    t = v_lat / ca.if_else(in_grip, v_fwd, 1.0)
    return ca.if_else(in_grip, _grip_force(t, Fy_max, C), -Fy_max * ca.sign(v_lat), True)


def slip_angles(r: SXLike, beta: SXLike, V: SXLike, delta: SXLike, lf: SXLike,
                lr: SXLike) -> tuple[ca.SX, ca.SX]:
    """Front and rear axle slip angles [rad] of eq. (slips) (atan2 of the axles' lateral and
    longitudinal velocities; the front one relative to the road-wheel angle delta): the
    simulated car's form."""
    alpha_f = ca.atan2(V * ca.sin(beta) + lf * r, V * ca.cos(beta)) - delta
    alpha_r = ca.atan2(V * ca.sin(beta) - lr * r, V * ca.cos(beta))
    return alpha_f, alpha_r


@dataclass
class Angles:
    """Sines and cosines the body equations need: of beta, of delta and of delta - beta."""

    sin_beta: ca.SX
    cos_beta: ca.SX
    cos_delta: ca.SX
    sin_delta_beta: ca.SX
    cos_delta_beta: ca.SX


def reference_angles(beta: SXLike, delta: SXLike) -> Angles:
    """Each sine and cosine by its own call (the simulated car's form)."""
    return Angles(ca.sin(beta), ca.cos(beta), ca.cos(delta), ca.sin(delta - beta),
                  ca.cos(delta - beta))


def model_angles(sin_beta: SXLike, cos_beta: SXLike, sin_delta: SXLike,
                 cos_delta: SXLike) -> Angles:
    """The same from the sines and cosines of beta and delta alone (the filter's model: four
    calls instead of five, shared with ``wheel_velocities``), by the difference identities."""
    return Angles(sin_beta, cos_beta, cos_delta,
                  sin_delta * cos_beta - cos_delta * sin_beta,
                  cos_delta * cos_beta + sin_delta * sin_beta)


def wheel_velocities(r: SXLike, V: SXLike, sin_beta: SXLike, cos_beta: SXLike,
                     sin_delta: SXLike, cos_delta: SXLike, lf: SXLike,
                     lr: SXLike) -> tuple[tuple, tuple]:
    """((v_fwd, v_lat) front, (v_fwd, v_lat) rear) [m/s]: each axle's velocity in its wheel's
    frame (the front one turned by delta). tan of ``slip_angles``' angle is v_lat / v_fwd."""
    return body_wheel_velocities(r, V * cos_beta, V * sin_beta, sin_delta, cos_delta, lf, lr)


def body_wheel_velocities(r: SXLike, vx: SXLike, vy: SXLike, sin_delta: SXLike,
                          cos_delta: SXLike, lf: SXLike, lr: SXLike) -> tuple[tuple, tuple]:
    """``wheel_velocities`` from the CG's velocity in the body frame (vx forward, vy left)
    [m/s]."""
    vy_f, vy_r = vy + lf * r, vy - lr * r
    front = (vx * cos_delta + vy_f * sin_delta, vy_f * cos_delta - vx * sin_delta)
    return front, (vx, vy_r)


def axle_forces(front: tuple, rear: tuple, tau: SXLike, vehicle: Vehicle,
                mu: SXLike) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(Fx_r, Fy_f, Fy_r) [N]: the rear drive force and both lateral tire forces at the
    wheels' velocities (``wheel_velocities``), rear torque tau [N m], friction mu."""
    # Rear drive force clamped at the friction limit: above it the wheel spins, the force
    # stays at mu Fz,r and Fy,max stays real (gamma < 1 keeps it above ~10 % of mu Fz,r).
    Fz_r = vehicle.Fz_r
    Fx_r = ca.fmin(ca.fmax(tau / vehicle.rw, -mu * Fz_r), mu * Fz_r)
    Fy_max_r = ca.sqrt((mu * Fz_r) ** 2 - vehicle.gamma * Fx_r**2)
    Fy_f = lateral_force_of_velocity(*front, mu * vehicle.Fz_f, vehicle.Cf)  # Fx,f = 0
    Fy_r = lateral_force_of_velocity(*rear, Fy_max_r, vehicle.Cr)
    return Fx_r, Fy_f, Fy_r


def body_dynamics(r: SXLike, V: SXLike, angles: Angles, Fx_r: SXLike, Fy_f: SXLike,
                  Fy_r: SXLike, m: SXLike, Iz: SXLike, lf: SXLike,
                  lr: SXLike) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(r_dot, beta_dot, V_dot) of eq. (r) for given axle forces [N] (Fx,f = 0, so the front
    longitudinal terms drop): shared by the filter's model and the simulated car."""
    a = angles
    r_dot = (lf * Fy_f * a.cos_delta - lr * Fy_r) / Iz
    beta_dot = (Fy_f * a.cos_delta_beta - Fx_r * a.sin_beta
                + Fy_r * a.cos_beta) / (m * V) - r
    V_dot = (-Fy_f * a.sin_delta_beta + Fx_r * a.cos_beta + Fy_r * a.sin_beta) / m
    return r_dot, beta_dot, V_dot


def drift_dynamics(x: ca.SX, vehicle: Vehicle, mu: SXLike | None = None) -> ca.SX:
    """f(x) of eq. (r) as a 5x1 SX at friction mu (default: the vehicle's). Fx,f = 0, so the
    front longitudinal terms drop."""
    r, beta, V, delta, tau = (x[i] for i in range(NX))
    mu = vehicle.mu if mu is None else mu
    lf, lr = vehicle.lf, vehicle.lr
    sin_beta, cos_beta, sin_delta, cos_delta = ca.sin(beta), ca.cos(beta), ca.sin(delta), \
        ca.cos(delta)
    front, rear = wheel_velocities(r, V, sin_beta, cos_beta, sin_delta, cos_delta, lf, lr)
    Fx_r, Fy_f, Fy_r = axle_forces(front, rear, tau, vehicle, mu)
    angles = model_angles(sin_beta, cos_beta, sin_delta, cos_delta)
    r_dot, beta_dot, V_dot = body_dynamics(r, V, angles, Fx_r, Fy_f, Fy_r, vehicle.m,
                                           vehicle.Iz, lf, lr)
    return ca.vertcat(r_dot, beta_dot, V_dot, 0, 0)


def body_frame_dynamics(z: ca.SX, sin_delta: SXLike, cos_delta: SXLike, vehicle: Vehicle,
                        mu: SXLike | None = None) -> ca.SX:
    """(r_dot, vx_dot, vy_dot) [rad/s^2, m/s^2] of the same model in the body frame: z = [r,
    vx, vy, delta, tau], vx = V cos beta and vy = V sin beta the CG's velocity along and across
    the body [m/s], with delta's sine and cosine given. The same forces as ``drift_dynamics``
    (Newton's law in the rotating frame: vx_dot = Fx/m + r vy, vy_dot = Fy/m - r vx), with no
    sine or cosine of beta and no division by V: the rollout integrates this form
    (symbolic/backup.py)."""
    r, vx, vy, tau = z[0], z[1], z[2], z[4]
    mu = vehicle.mu if mu is None else mu
    front, rear = body_wheel_velocities(r, vx, vy, sin_delta, cos_delta, vehicle.lf, vehicle.lr)
    Fx_r, Fy_f, Fy_r = axle_forces(front, rear, tau, vehicle, mu)
    r_dot = (vehicle.lf * Fy_f * cos_delta - vehicle.lr * Fy_r) / vehicle.Iz
    vx_dot = (Fx_r - Fy_f * sin_delta) / vehicle.m + r * vy
    vy_dot = (Fy_f * cos_delta + Fy_r) / vehicle.m - r * vx
    return ca.vertcat(r_dot, vx_dot, vy_dot)


def input_matrix() -> ca.SX:
    """g(x): the inputs integrate into delta and tau (5x2, constant)."""
    g = ca.SX(NX, NU)  # structurally sparse: only the two integrator entries exist
    g[3, 0] = 1
    g[4, 1] = 1
    return g


def state_symbol() -> ca.SX:
    """A fresh 5x1 state symbol."""
    return ca.SX.sym("x", NX)
