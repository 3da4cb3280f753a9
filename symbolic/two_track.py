"""The higher-fidelity simulated car, in CasADi SX: a two-track vehicle the filter's model is not.

Where the single-track plant (``plant.py``) is the filter's own model with numbers perturbed,
this car differs in structure (docs/plant.md has the equations and their sources):

- four wheels at their track widths, the front pair steered by the same angle (no Ackermann);
- magic-formula tires, pure longitudinal and lateral curves D sin(C atan(B s - E (B s -
  atan(B s)))) with D = mu Fz (each peaks at the road's friction) and B C D = k Fz (the slope
  per newton of load), combined by the resultant slip: s = |(kappa, tan alpha)|, each force the
  pure curve at s times its component's share of s (kappa / s, tan alpha / s), so a spinning
  wheel loses side force and the resultant stays within about mu Fz;
- each wheel's spin: the front wheels roll free; the motor torque tau drives the rear wheels
  through a torque-sensing limited-slip differential (a clutch pack, as drift cars use): each
  rear wheel gets tau / 2, and the clutches move up to ``diff_lock`` |tau| from the faster wheel
  to the slower, a smooth Coulomb friction in their speed difference (``DIFF_SLIP``); open at
  zero torque, close to locked under drive. The slip ratio kappa = (r_w omega - v_x) / v_n of
  the wheel's own speed;
- lateral and longitudinal load transfer from the CG height, following the body's accelerations
  through a first-order lag (the chassis' roll and pitch; it also breaks the algebraic loop
  between loads and forces); the lateral share per axle is that axle's static share;
- a steering actuator with a first-order lag and a rate limit, a torque actuator with a lag.

State X = [r, beta, V, delta, tau, omega_fl, omega_fr, omega_rl, omega_rr, ax_f, ay_f] (rad/s,
rad, m/s, rad, N m, rad/s x 4, m/s^2 x 2); the filter sees the first five, as on the single-track plant.
The parameter vector is the single-track plant's (``plant.PARAM_NAMES``: the vehicle's numbers,
the run's friction, scales, CG height, lags and ranges; ``gamma`` unused) then the car's own
(``vehicles.two_track.CAR_PARAMS``).

Integration: fixed-step RK4 on the body, wheels and loads, the actuators on their exact paths
(as ``plant.py``). Wheel spin is stiff: its fastest rate is r_w^2 k_x Fz / (I_w v_n), 2 800/s
for MARTY's rear wheel at v_n = 1 m/s, so the step is a quarter millisecond
(``TWO_TRACK_SUBSTEPS`` per 5 ms period): h lambda = 0.7 there, 1.4 at the slip floor v_n =
0.5 m/s (RK4's real-axis bound is 2.78), and a test runs the same runs at a ten times finer step.
"""
from __future__ import annotations

import casadi as ca

from ..vehicles.two_track import CAR_PARAMS
from .plant import PARAM_NAMES, actuator_path

# Order of the two-track parameter vector: the single-track plant's, then the car's.
TWO_TRACK_PARAMS = PARAM_NAMES + CAR_PARAMS
NX_TWO_TRACK = 11  # the full state; the first five are what sensors and filter see
STATE_NAMES = ("r", "beta", "V", "delta", "tau", "omega_fl", "omega_fr", "omega_rl", "omega_rr",
               "ax_f", "ay_f")
V_SLIP_FLOOR = 0.5  # m/s: v_n = sqrt(v_x^2 + 0.5^2), so slips stay finite at standstill
TWO_TRACK_SUBSTEPS = 20  # RK4 steps per control period: 0.25 ms at 5 ms (module doc)
DIFF_SLIP = 1.0  # rad/s: the clutches' friction is tanh(speed difference / 1 rad/s) of full


def _named(p: ca.SX) -> dict[str, ca.SX]:
    return dict(zip(TWO_TRACK_PARAMS, (p[i] for i in range(len(TWO_TRACK_PARAMS)))))


def magic_formula(s: ca.SX, D: ca.SX, B: ca.SX, C: ca.SX, E: ca.SX) -> ca.SX:
    """The pure-slip curve D sin(C atan(B s - E (B s - atan(B s)))) [N]."""
    Bs = B * s
    return D * ca.sin(C * ca.atan(Bs - E * (Bs - ca.atan(Bs))))


def tire_forces(v_long: ca.SX, v_lat: ca.SX, wheel_speed: ca.SX, Fz: ca.SX, k_y: ca.SX,
                P: dict) -> tuple[ca.SX, ca.SX]:
    """(longitudinal, lateral) force [N] in the wheel's frame of one tire with load Fz [N],
    lateral slope k_y [1/rad per newton], moving at (v_long, v_lat) [m/s] with its rim at
    wheel_speed r_w omega [m/s]. The lateral force opposes v_lat (the model's sign)."""
    mu = P["mu"]
    v_n = ca.sqrt(v_long**2 + V_SLIP_FLOOR**2)
    kappa = (wheel_speed - v_long) / v_n
    tan_alpha = v_lat / v_n
    s = ca.sqrt(kappa**2 + tan_alpha**2 + 1e-12)
    D = mu * ca.fmax(Fz, 0.0)
    fx = magic_formula(s, D, P["k_x"] / (P["C_x"] * mu), P["C_x"], P["E_x"])
    fy = magic_formula(s, D, k_y / (P["C_y"] * mu), P["C_y"], P["E_y"])
    return kappa / s * fx, -tan_alpha / s * fy


def two_track_rhs(X: ca.SX, p: ca.SX) -> ca.SX:
    """d/dt of [r, beta, V, omega_fl, omega_fr, omega_rl, omega_rr, ax_f, ay_f] at X; the
    actuators' own motion (delta, tau) is ``actuator_path``'s."""
    P = _named(p)
    r, beta, V, delta, tau, w_fl, w_fr, w_rl, w_rr, ax_f, ay_f = (X[i]
                                                                  for i in range(NX_TWO_TRACK))
    m, Iz = P["m"] * P["mass_scale"], P["Iz"] * P["Iz_scale"]
    lf, lr, g, rw, h = P["lf"], P["lr"], P["g"], P["rw"], P["h_cg"]
    L = lf + lr
    # each axle's lateral slope per newton: the model's cornering stiffness over its static
    # load (vehicles/tire.py's rule read backwards), times the run's stiffness scale
    k_f = P["Cf"] * P["Cf_scale"] / (P["m"] * g * lr / L)
    k_r = P["Cr"] * P["Cr_scale"] / (P["m"] * g * lf / L)
    # loads: static, minus/plus the lagged accelerations' transfer (y to the left: a left turn
    # loads the right wheels); the lateral transfer splits by the axles' static shares
    long_shift = m * ax_f * h / L / 2.0
    lat_f = m * ay_f * h * (lr / L) / P["track_f"]
    lat_r = m * ay_f * h * (lf / L) / P["track_r"]
    Fz_f0, Fz_r0 = m * g * lr / L / 2.0, m * g * lf / L / 2.0
    vx, vy = V * ca.cos(beta), V * ca.sin(beta)
    cd, sd = ca.cos(delta), ca.sin(delta)
    half_f, half_r = P["track_f"] / 2.0, P["track_r"] / 2.0
    # (x, y, load, rim speed, steered, slope) of fl, fr, rl, rr
    wheels = ((lf, half_f, Fz_f0 - long_shift - lat_f, rw * w_fl, True, k_f),
              (lf, -half_f, Fz_f0 - long_shift + lat_f, rw * w_fr, True, k_f),
              (-lr, half_r, Fz_r0 + long_shift - lat_r, rw * w_rl, False, k_r),
              (-lr, -half_r, Fz_r0 + long_shift + lat_r, rw * w_rr, False, k_r))
    Fx_sum = Fy_sum = Mz = 0.0
    longitudinal = []
    for x_i, y_i, Fz, rim, steered, k_y in wheels:
        wx, wy = vx - r * y_i, vy + r * x_i  # the wheel centre's velocity, body frame
        if steered:
            v_long, v_lat = wx * cd + wy * sd, -wx * sd + wy * cd
        else:
            v_long, v_lat = wx, wy
        f_long, f_lat = tire_forces(v_long, v_lat, rim, Fz, k_y, P)
        longitudinal.append(f_long)
        if steered:
            fbx, fby = f_long * cd - f_lat * sd, f_long * sd + f_lat * cd
        else:
            fbx, fby = f_long, f_lat
        Fx_sum, Fy_sum = Fx_sum + fbx, Fy_sum + fby
        Mz = Mz + x_i * fby - y_i * fbx
    cb, sb = ca.cos(beta), ca.sin(beta)
    r_dot = Mz / Iz
    V_dot = (cb * Fx_sum + sb * Fy_sum) / m
    beta_dot = (cb * Fy_sum - sb * Fx_sum) / (m * V) - r
    inertia = P["wheel_inertia"]
    w_fl_dot = -rw * longitudinal[0] / inertia
    w_fr_dot = -rw * longitudinal[1] / inertia
    # the differential: half the torque each, and the clutches' transfer from the faster wheel
    transfer = P["diff_lock"] * ca.fabs(tau) * ca.tanh((w_rl - w_rr) / DIFF_SLIP)
    w_rl_dot = (tau / 2.0 - transfer / 2.0 - rw * longitudinal[2]) / inertia
    w_rr_dot = (tau / 2.0 + transfer / 2.0 - rw * longitudinal[3]) / inertia
    ax_dot = (Fx_sum / m - ax_f) / P["load_lag"]
    ay_dot = (Fy_sum / m - ay_f) / P["load_lag"]
    return ca.vertcat(r_dot, beta_dot, V_dot, w_fl_dot, w_fr_dot, w_rl_dot, w_rr_dot, ax_dot,
                      ay_dot)


def _steering_path(start, cmd, rate, P, s):
    """The steering angle s seconds after ``start``: the lag's (or ideal ramp's) exact path,
    its change held within the rate limit (exact in either regime; in the sub-step where the
    limit releases, the lag restarts from the limited angle)."""
    free = actuator_path(start, cmd, rate, P["T_delta"], s)
    reach = P["steer_rate_max"] * s
    return start + ca.fmin(ca.fmax(free - start, -reach), reach)


def _actuators_at(act, cmd, rate, P, s):
    return ca.vertcat(_steering_path(act[0], cmd[0], rate[0], P, s),
                      actuator_path(act[1], cmd[1], rate[1], P["T_tau"], s))


def _state(body, act, rest):
    return ca.vertcat(body, act, rest)


def two_track_substep_function(h: float) -> ca.Function:
    """``substep(X, cmd, rate, p) -> X_next``: one RK4 step of h seconds; cmd are the clipped
    commands, rate the ideal actuators' held rates (``two_track_commands_function``)."""
    X = ca.SX.sym("X", NX_TWO_TRACK)
    cmd = ca.SX.sym("cmd", 2)
    rate = ca.SX.sym("rate", 2)
    p = ca.SX.sym("p", len(TWO_TRACK_PARAMS))
    P = _named(p)
    body, act, rest = X[0:3], X[3:5], X[5:NX_TWO_TRACK]
    y = ca.vertcat(body, rest)  # the integrated part: body, wheels, lagged accelerations
    half, full = _actuators_at(act, cmd, rate, P, h / 2), _actuators_at(act, cmd, rate, P, h)

    def f(y_, a_):
        return two_track_rhs(_state(y_[0:3], a_, y_[3:]), p)

    k1 = f(y, act)
    k2 = f(y + h / 2 * k1, half)
    k3 = f(y + h / 2 * k2, half)
    k4 = f(y + h * k3, full)
    y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    act_next = ca.vertcat(ca.fmin(ca.fmax(full[0], -P["delta_max"]), P["delta_max"]),
                          ca.fmin(ca.fmax(full[1], P["tau_min"]), P["tau_max"]))
    return ca.Function("two_track_substep", [X, cmd, rate, p],
                       [_state(y[0:3], act_next, y[3:])], ["X", "cmd", "rate", "p"],
                       ["X_next"], {"cse": True})


def two_track_commands_function(dt: float) -> ca.Function:
    """``commands(X, cmd_in, p) -> (cmd, rate)``: the commands clipped to the actuator ranges
    and the ideal actuators' rates over the period dt, (cmd - actuator) / dt."""
    X = ca.SX.sym("X", NX_TWO_TRACK)
    cmd_in = ca.SX.sym("cmd", 2)
    p = ca.SX.sym("p", len(TWO_TRACK_PARAMS))
    P = _named(p)
    cmd = ca.vertcat(ca.fmin(ca.fmax(cmd_in[0], -P["delta_max"]), P["delta_max"]),
                     ca.fmin(ca.fmax(cmd_in[1], P["tau_min"]), P["tau_max"]))
    rate = ca.vertcat((cmd[0] - X[3]) / dt, (cmd[1] - X[4]) / dt)
    return ca.Function("two_track_commands", [X, cmd_in, p], [cmd, rate],
                       ["X", "cmd", "p"], ["cmd_clipped", "rate"], {"cse": True})


def two_track_start_function() -> ca.Function:
    """``start(x, p) -> X``: the full state of a car at the filter's state x = [r, beta, V,
    delta, tau] whose wheels roll free (kappa = 0) and whose lagged accelerations are the ones its forces give at the static loads."""
    x = ca.SX.sym("x", 5)
    p = ca.SX.sym("p", len(TWO_TRACK_PARAMS))
    P = _named(p)
    r, beta, V, delta = x[0], x[1], x[2], x[3]
    vx, vy = V * ca.cos(beta), V * ca.sin(beta)
    half_f, half_r = P["track_f"] / 2.0, P["track_r"] / 2.0
    cd, sd, lateral = ca.cos(delta), ca.sin(delta), vy + r * P["lf"]
    rims = ((vx - r * half_f) * cd + lateral * sd, (vx + r * half_f) * cd + lateral * sd,
            vx - r * half_r, vx + r * half_r)  # each wheel's forward speed: fl, fr, rl, rr
    X0 = ca.vertcat(x, *(v / P["rw"] for v in rims), 0.0, 0.0)
    d = two_track_rhs(X0, p)
    # the lag's derivative is (a - a_f) / T: at a_f = 0 it is a / T
    X = ca.vertcat(X0[0:9], d[7] * P["load_lag"], d[8] * P["load_lag"])
    return ca.Function("two_track_start", [x, p], [X], ["x", "p"], ["X"], {"cse": True})
