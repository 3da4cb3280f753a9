"""The simulated car (plant), in CasADi SX: the filter's model plus what the filter does not know.

The plant is the single-track model of ``model.py`` — its slip angles, coupled-slip tire and
body equations are the same functions, in their reference form (atan2 slip angles, the tire in
tan alpha: the filter's model evaluates the same tire without them), with every vehicle number
an input here, so one generated plant serves any vehicle file — with, on top, per ``PlantParams``:
a friction and masses that may differ from the filter's, longitudinal load transfer (CG height
h_cg), and first-order actuator lags. One call of the CasADi Function built
here integrates one control period with fixed-step RK4 sub-steps (1 kHz by default) on the
body, the actuators on their exact paths (stable for any lag, 0 included).
"""
from __future__ import annotations

from dataclasses import astuple, dataclass

import casadi as ca

from ..vehicles.config import Vehicle
from .model import body_dynamics, lateral_force, reference_angles, slip_angles

# Order of the plant parameter vector p: the vehicle's numbers first, then the plant's own.
VEHICLE_PARAMS = ("m", "Iz", "lf", "lr", "Cf", "Cr", "rw", "g", "gamma")
PARAM_NAMES = VEHICLE_PARAMS + ("mu", "mass_scale", "Iz_scale", "Cf_scale", "Cr_scale", "h_cg",
                                "T_delta", "T_tau", "delta_max", "tau_min", "tau_max")


# The simulated car's motor range [N m]: it drives and cuts to zero, no rear braking (which
# would eat the rear axle's lateral grip as drive torque does), up to 1000 N m, above the
# filter's box (0.999 of the friction limit) so that the box, not the motor, limits the filter.
MOTOR_TAU_RANGE = (0.0, 1000.0)


@dataclass(frozen=True)
class PlantParams:
    """What the simulated car is, beyond the vehicle file (SI units).

    mu: friction [-]; *_scale: multipliers on m, Iz, Cf, Cr [-]; h_cg: CG height for
    longitudinal load transfer [m] (0 = static loads, the filter's model); T_delta, T_tau:
    first-order actuator time constants [s] (0 = ideal: the commanded rate is held over the
    period, the filter's model); delta_max [rad], tau_min, tau_max [N m]: actuator ranges
    (delta_max is the vehicle file's steering stop, given by the caller; the torque range is
    the simulated motor's, MOTOR_TAU_RANGE, unless given).
    """

    mu: float
    mass_scale: float = 1.0
    Iz_scale: float = 1.0
    Cf_scale: float = 1.0
    Cr_scale: float = 1.0
    h_cg: float = 0.0
    T_delta: float = 0.0
    T_tau: float = 0.0
    delta_max: float | None = None
    tau_min: float = MOTOR_TAU_RANGE[0]
    tau_max: float = MOTOR_TAU_RANGE[1]

    def vector(self, vehicle: Vehicle) -> list[float]:
        """The parameter vector p (order of PARAM_NAMES) for a car built on ``vehicle``."""
        if self.delta_max is None:
            raise ValueError("PlantParams.delta_max is the steering stop [rad]: give the "
                             "vehicle file's [envelope] delta_max")
        return [float(getattr(vehicle, k)) for k in VEHICLE_PARAMS] + list(astuple(self))


def plant_rhs(x: ca.SX, p: ca.SX) -> ca.SX:
    """(r_dot, beta_dot, V_dot) of the plant at x = [r, beta, V, delta, tau]; the actuators'
    own motion is ``actuator_path``'s."""
    P = dict(zip(PARAM_NAMES, (p[i] for i in range(len(PARAM_NAMES)))))
    r, beta, V, delta, tau = (x[i] for i in range(5))
    m, Iz = P["m"] * P["mass_scale"], P["Iz"] * P["Iz_scale"]
    lf, lr, g, mu, h = P["lf"], P["lr"], P["g"], P["mu"], P["h_cg"]
    L = lf + lr
    # Drive force at the rear tire, limited by friction on the load-transferred rear axle:
    # Fz,r = (m g lf + h Fx,r)/L (a_x ~ Fx,r/m), so the limits solve Fx = +-mu Fz,r(Fx).
    fx_hi = mu * m * g * lf / (L - mu * h)
    fx_lo = -mu * m * g * lf / (L + mu * h)
    Fx_r = ca.fmin(ca.fmax(tau / P["rw"], fx_lo), fx_hi)
    Fz_r = (m * g * lf + h * Fx_r) / L
    Fz_f = (m * g * lr - h * Fx_r) / L
    alpha_f, alpha_r = slip_angles(r, beta, V, delta, lf, lr)
    Fy_max_r = ca.sqrt(ca.fmax((mu * Fz_r) ** 2 - P["gamma"] * Fx_r**2, 1e-6))
    Fy_f = lateral_force(alpha_f, mu * Fz_f, P["Cf"] * P["Cf_scale"])
    Fy_r = lateral_force(alpha_r, Fy_max_r, P["Cr"] * P["Cr_scale"])
    r_dot, beta_dot, V_dot = body_dynamics(r, V, reference_angles(beta, delta), Fx_r, Fy_f,
                                           Fy_r, m, Iz, lf, lr)
    return ca.vertcat(r_dot, beta_dot, V_dot)


def actuator_path(start: ca.SX, cmd: ca.SX, rate: ca.SX, lag: ca.SX, s: float) -> ca.SX:
    """The actuator's position s seconds after ``start``, exactly: with a first-order lag
    ``lag`` [s] toward ``cmd``, cmd + (start - cmd) exp(-s/lag); ideal (lag 0), the held
    ``rate``'s ramp start + rate s. Exact rather than integrated, because an explicit step
    is unstable for lags below about h/2.8 (0.36 ms at a 1 ms sub-step: the campaign draws
    lags from 0) and the lag's path does not depend on the body's state."""
    decay = ca.exp(-s / ca.fmax(lag, 1e-12))
    return ca.if_else(lag > 0, cmd + (start - cmd) * decay, start + rate * s, True)


def plant_period_function(dt: float, substeps: int) -> ca.Function:
    """``step(x, cmd, p) -> x_next``: one control period dt of the plant, ``substeps`` RK4 steps.

    cmd = [delta_cmd, tau_cmd], clipped to the actuator ranges in p. With ideal actuators the
    angle and torque move linearly to cmd over the period (rate = (cmd - x)/dt, held); with
    lags they follow the lag's exact exponential toward cmd (``actuator_path``), at every
    RK4 stage's time. The angle and torque are kept inside their ranges after each sub-step.
    """
    x = ca.SX.sym("x", 5)
    cmd_in = ca.SX.sym("cmd", 2)
    p = ca.SX.sym("p", len(PARAM_NAMES))
    P = dict(zip(PARAM_NAMES, (p[i] for i in range(len(PARAM_NAMES)))))
    cmd = ca.vertcat(ca.fmin(ca.fmax(cmd_in[0], -P["delta_max"]), P["delta_max"]),
                     ca.fmin(ca.fmax(cmd_in[1], P["tau_min"]), P["tau_max"]))
    rate = ca.vertcat((cmd[0] - x[3]) / dt, (cmd[1] - x[4]) / dt)
    lag = ca.vertcat(P["T_delta"], P["T_tau"])
    h = dt / substeps
    body, act = x[0:3], x[3:5]
    for _ in range(substeps):
        # RK4 on the body; the actuators at each stage's time on their exact path
        path = [ca.vertcat(*(actuator_path(act[i], cmd[i], rate[i], lag[i], s)
                             for i in range(2))) for s in (h / 2, h)]
        k1 = plant_rhs(ca.vertcat(body, act), p)
        k2 = plant_rhs(ca.vertcat(body + h / 2 * k1, path[0]), p)
        k3 = plant_rhs(ca.vertcat(body + h / 2 * k2, path[0]), p)
        k4 = plant_rhs(ca.vertcat(body + h * k3, path[1]), p)
        body = body + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        act = ca.vertcat(ca.fmin(ca.fmax(path[1][0], -P["delta_max"]), P["delta_max"]),
                         ca.fmin(ca.fmax(path[1][1], P["tau_min"]), P["tau_max"]))
    state = ca.vertcat(body, act)
    return ca.Function("plant_period", [x, cmd_in, p], [state], ["x", "cmd", "p"], ["x_next"],
                       {"cse": True})
