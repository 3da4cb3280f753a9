"""The look-ahead (backup-set) barrier: h along a rollout of the smoothed recovery policy, by CasADi.

The recovery policy (the MPRE's, paper section III-B) steers toward -delta_max sgn(r) at the
steering rate limit and takes the torque to zero at the torque rate limit. Smoothed so that the
rollout is differentiable:
    delta_dot_b = R_delta s((-delta_max s_p(r / eps_r) - delta) / eps_delta),
    tau_dot_b   = R_tau s(-tau / eps_tau),        s(z) = z / sqrt(1 + z^2),
s_p(z) = z / (1 + z^p)^(1/p) with p = [backup] sign_power (s_2 = s).
The closed loop x_dot = F(x) = f(x) + g pi(x) is autonomous; one RK4 step of T/N is the stage
map Phi (taken in the body-frame velocity (vx, vy) instead of (beta, V): ``stage_map``), the
rollout x_0 = x, x_(k+1) = Phi(x_k). The barrier
    h_b(x) = -(1/kappa) ln( sum_(k<N) exp(-kappa h(x_k)) + exp(-kappa h_T(x_N)) ),
    h = (d - d_margin) - q(beta, r),   h_T = terminal_level - q(beta, r),
q the ellipse's quadratic form, is a soft-min: h_b <= min <= h_b + ln(N + 1)/kappa, so
h_b >= 0 puts every rollout point inside the filter's ellipse and the last one inside the
terminal set. h_b depends on delta and tau (the rollout starts from them), so it has relative
degree one in u = (delta_dot, tau_dot): L_g h_b = dh_b/d(delta, tau).

Recovery: h_b >= 0 certifies that the policy, applied from x, keeps the model inside the set.
Where the filter cannot keep that (h_b < 0 already, or no input in the actuator box satisfies
the constraint) it applies the policy itself, the command h_b was computed for: the
look-ahead (backup-set) filter's own fallback. So codegen also gets the policy as a Function.

What crosses to codegen, in the body-frame coordinates z = [r, vx, vy, delta, tau] that the C
carries from stage to stage (``body_state``; the same rollout as ``stage_map``'s in x up to
rounding, with beta's sincos once at the start instead of in every stage): an entry Function
x -> z_0 and its adjoint (x, lam) -> dz_0/dx^T lam, a stage Function z -> z_next
(``body_stage``), its adjoint (z, lam) -> dz_next/dz^T lam (CasADi's reverse mode of one
stage), a point Function (z, beta) -> (h, h_T), beta = atan2(vy, vx) taken by the C once per
point and kept, and its gradient (z, beta) -> grad_z h = grad_z h_T. The C template
(codegen/templates/backup.c.in) rolls out forward, keeping the points and their betas, then
sweeps back once: lam_N = w_N grad h_T(z_N), lam_k = w_k grad h(z_k) + dz_(k+1)/dz_k^T lam_(k+1),
with w_k the soft-min's weights, so dz_0/dx^T lam_0 = dh_b/dx_0 (h_b is a scalar: one reverse
sweep gives the whole gradient, where a forward sensitivity carries one column per
direction), and L_f h_b = dh_b/dx_0 . f(x_0), L_g h_b = its delta and tau entries.
``unrolled_terms`` is the same barrier
unrolled in CasADi, for the tests only.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..vehicles.backup import INTEGRATORS, BackupSettings, load_backup_settings
from ..vehicles.config import VehicleConfig
from .barrier import ellipse_barrier
from .interface import NX
from .model import body_frame_dynamics, drift_dynamics, input_matrix, state_symbol
from .spec import FilterSpec, build_spec


def smooth_sign(z):
    """z / sqrt(1 + z^2): a smooth sgn (odd, slope 1 at 0, within 1/(2 z^2) of sgn z for
    large |z|) with one sqrt instead of tanh's libm call: 12 per stage are saved."""
    return z / ca.sqrt(1 + z * z)


def power_sign(z, power: int):
    """z / (1 + z^p)^(1/p) for p = ``power``, a power of two (z^p by squarings, the root by
    square roots): a smooth sgn with slope 1 at 0 that saturates sooner as p grows
    (``smooth_sign`` is p = 2). 1 - |s_p(z)| is about 1/(p |z|^p) for large |z|."""
    zp, w = z * z, 2
    while w < power:
        zp, w = zp * zp, 2 * w
    root, w = 1 + zp, 1
    while w < power:
        root, w = ca.sqrt(root), 2 * w
    return z / root


def backup_policy(x, config: VehicleConfig, s: BackupSettings, mu=None):
    """(delta_dot, tau_dot) of the smoothed recovery policy at x."""
    target = -config.envelope.delta_max * power_sign(x[0] / s.eps_r, s.sign_power)
    delta_dot = s.delta_rate * smooth_sign((target - x[3]) / s.eps_delta)
    tau_dot = s.tau_rate * smooth_sign(-x[4] / s.eps_tau)
    return ca.vertcat(delta_dot, tau_dot)


def closed_loop(x, config: VehicleConfig, s: BackupSettings, mu=None):
    """F(x) = f(x) + g pi(x): the model under the recovery policy (mu: the model's friction)."""
    return drift_dynamics(x, config.vehicle, mu) + input_matrix() @ backup_policy(x, config, s)


# The steering angle's increment to a stage's inner points is at most T/N delta_rate (the
# policy's rate is delta_rate |s(.)| < delta_rate): ``turned``'s series takes as many terms as
# keep its truncation below TURN_TRUNCATION at that bound, up to MAX_TURN [rad]: a tenth of
# double's unit roundoff (1.1e-16), and for the float build TURN_TRUNCATION_SINGLE, a tenth of
# float's (6.0e-8), so that each precision takes the terms its roundings can see and no more.
MAX_TURN = 1.0
TURN_TRUNCATION = 1e-17
TURN_TRUNCATION_SINGLE = 5e-9


def turn_terms(bound: float, truncation: float = TURN_TRUNCATION) -> int:
    """How many terms of sin's and of cos's Taylor series ``turned`` takes for increments up to
    ``bound`` [rad]: the fewest n with bound^(2n)/(2n)! and bound^(2n+1)/(2n+1)! (the first
    terms left out of cos and sin) below ``truncation``. 6 for the default's 0.15 rad (4 at
    TURN_TRUNCATION_SINGLE, the float build's)."""
    if not 0.0 < bound <= MAX_TURN:
        raise ValueError(f"the rollout's step turns delta by up to {bound:g} rad a stage; the "
                         f"series in body_stage is written for up to {MAX_TURN} rad")
    n = 1
    while bound ** (2 * n) / math.factorial(2 * n) >= truncation:
        n += 1
    return n


def turned(sin_a, cos_a, step, terms: int):
    """(sin, cos) of a + step [rad] from those of a, by the sum formulas and ``terms`` terms
    of the Taylor series of step's sine and cosine (``turn_terms``: their truncation is below
    1e-17, under the roundings). One libm call per stage for delta instead of four."""
    z = step * step
    sin_step, cos_step = 1, 1  # Horner from the highest term down
    for k in range(terms - 1, 0, -1):
        sin_step = 1 - z / ((2 * k) * (2 * k + 1)) * sin_step
        cos_step = 1 - z / ((2 * k - 1) * (2 * k)) * cos_step
    sin_step = step * sin_step
    return sin_a * cos_step + cos_a * sin_step, cos_a * cos_step - sin_a * sin_step


def _body_closed_loop(z, sin_delta, cos_delta, config: VehicleConfig, s: BackupSettings, mu):
    """The closed loop in the body frame: z = [r, vx, vy, delta, tau] -> z_dot."""
    return ca.vertcat(body_frame_dynamics(z, sin_delta, cos_delta, config.vehicle, mu),
                      backup_policy(z, config, s))  # the policy reads r, delta, tau: z[0, 3, 4]


def body_state(x):
    """x = [r, beta, V, delta, tau] -> z = [r, vx, vy, delta, tau], the CG's velocity in the
    body frame, (vx, vy) = V (cos beta, sin beta) [m/s]: the coordinates the rollout carries."""
    return ca.vertcat(x[0], x[2] * ca.cos(x[1]), x[2] * ca.sin(x[1]), x[3], x[4])


def state_of_body(z):
    """z = [r, vx, vy, delta, tau] -> x = [r, beta, V, delta, tau]: beta = atan2(vy, vx) in
    (-pi, pi], V = |(vx, vy)|."""
    return ca.vertcat(z[0], ca.atan2(z[2], z[1]), ca.sqrt(z[1] ** 2 + z[2] ** 2), z[3], z[4])


def body_stage(z, config: VehicleConfig, s: BackupSettings, mu=None,
               truncation: float = TURN_TRUNCATION):
    """One step of T/N of the closed loop in the body frame by ``[backup] integrator``'s method
    (``INTEGRATORS``), z -> z_next (z as ``body_state``'s): ``model.body_frame_dynamics`` needs
    no sine or cosine of beta and no division by V at the inner points; delta's sine and cosine
    there are turned from the stage's own (``turned``): one sincos of delta per stage. The C
    rollout carries z from stage to stage (codegen/templates/backup.c.in), so beta's sincos is
    taken once, at the rollout's start (``body_state``), and its atan2 only where h needs beta
    (the point function). ``truncation``: the series' (``turn_terms``; the float build's is
    TURN_TRUNCATION_SINGLE)."""
    h = s.step
    n = turn_terms(h * s.delta_rate, truncation)
    sin_d, cos_d = ca.sin(z[3]), ca.cos(z[3])

    def at(increment):  # the closed loop at z + increment (delta's turned by its 4th entry)
        return _body_closed_loop(z + increment, *turned(sin_d, cos_d, increment[3], n), config,
                                 s, mu)

    # [backup] integrator (INTEGRATORS): the classical RK4, or Ralston's RK3, the third-order
    # three-evaluation method of least truncation error. Their stability polynomials reach
    # -2.785 and -2.513 on the real axis (the steering loop's fast mode near r = 0 sets that
    # need, docs/limitations.md); both move delta by at most h * delta_rate at every inner
    # point (nonnegative coefficients of at most 1), the bound the series of ``turned`` takes.
    k1 = _body_closed_loop(z, sin_d, cos_d, config, s, mu)
    if s.integrator == "rk3":  # Ralston's: c = (0, 1/2, 3/4), b = (2/9, 1/3, 4/9)
        k2 = at(h / 2 * k1)
        k3 = at(3 * h / 4 * k2)
        return z + h / 9 * (2 * k1 + 3 * k2 + 4 * k3)
    if s.integrator != "rk4":
        raise ValueError(f"unknown integrator {s.integrator!r} (one of {INTEGRATORS})")
    # (written out, not by at(): CasADi then keeps delta's increments as nodes of their own,
    # and the emitted C and its roundings stay those the campaigns were run with)
    k2 = _body_closed_loop(z + h / 2 * k1, *turned(sin_d, cos_d, h / 2 * k1[3], n), config, s,
                           mu)
    k3 = _body_closed_loop(z + h / 2 * k2, *turned(sin_d, cos_d, h / 2 * k2[3], n), config, s,
                           mu)
    k4 = _body_closed_loop(z + h * k3, *turned(sin_d, cos_d, h * k3[3], n), config, s, mu)
    return z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


# The stability polynomials R(z) of the integrators, z = lambda h: one step multiplies the
# linear mode e^(lambda t) by R(z). Every explicit three-stage third-order method has the same
# (and every four-stage fourth-order one RK4's), so this is the whole family's.
_STABILITY = {"rk4": (1.0, 1.0, 1 / 2, 1 / 6, 1 / 24), "rk3": (1.0, 1.0, 1 / 2, 1 / 6)}


def stability_gain(method: str, z: complex) -> float:
    """|R(z)|, the integrator ``method``'s amplification of the mode e^(lambda t) over one step
    of h, z = lambda h: above 1 the step makes the mode grow (RK4 reaches -2.785 on the real
    axis and +-2.83i on the imaginary one, RK3 -2.513 and +-1.73i)."""
    return abs(sum(c * z ** k for k, c in enumerate(_STABILITY[method])))


STRAIGHT_SPEEDS = tuple(float(v) for v in np.linspace(4.5, 40.0, 40))  # [m/s]


def straight_running_modes(config: VehicleConfig, s: BackupSettings | None = None,
                           speeds=STRAIGHT_SPEEDS) -> list[np.ndarray]:
    """The eigenvalues [1/s] of the rollout's closed loop (the model under the smoothed
    policy, ``closed_loop``) linearised at straight running (r = beta = delta = 0, no torque),
    one array per speed of ``speeds`` [m/s]: the steering-yaw pair (the largest imaginary
    part, near 55 rad/s on MARTY), the torque servo (-tau_rate / eps_tau), V's own zero mode."""
    s = load_backup_settings(config) if s is None else s
    x = state_symbol()
    jac = ca.Function("J", [x], [ca.jacobian(closed_loop(x, config, s), x)])
    return [np.linalg.eigvals(np.array(jac([0.0, 0.0, v, 0.0, 0.0]))) for v in speeds]


def straight_running_gain(config: VehicleConfig, s: BackupSettings | None = None,
                          speeds=STRAIGHT_SPEEDS) -> float:
    """The largest gain per stage (``stability_gain``: ``[backup] integrator`` at the file's
    step) on ``straight_running_modes`` over ``speeds`` [m/s], V's own zero mode left out:
    above 1 a mode (the steering-yaw pair) grows along the rollout, which then is not the
    policy's trajectory and whose derivatives blow up in ordinary driving. From 4.5 m/s: below
    about 4.3 m/s MARTY's own RK4 step lets the pair grow (docs/limitations.md)."""
    s = load_backup_settings(config) if s is None else s
    modes = np.concatenate(straight_running_modes(config, s, speeds))
    return max(stability_gain(s.integrator, s.step * lam) for lam in modes if abs(lam) > 1e-9)


class RolloutStepWarning(UserWarning):
    """The rollout's step lets a straight-running mode grow (``straight_running_gain`` > 1)."""


def stage_map(x, config: VehicleConfig, s: BackupSettings, mu=None):
    """One RK4 step of T/N of the closed loop in x's coordinates: Phi(x), the body-frame
    stage (``body_stage``) between ``body_state`` and ``state_of_body``. The same flow as
    ``reference_stage_map``'s (beta, V) stage, discretised in other coordinates, for the same
    accuracy (tests/test_backup.py measures both against a 1 ms rollout). The C carries z
    between stages instead, which is this map's composition up to rounding (``rollout_barrier``
    and ``unrolled_terms``, the tests' independent AD, take this one). beta comes back in
    (-pi, pi]: a rollout whose sideslip turns past pi (a car spinning round) is wrapped there,
    far below the barrier's zero."""
    return state_of_body(body_stage(body_state(x), config, s, mu))


def rk4_step(F, x, h):
    """x + one classical RK4 step of h [s] of x_dot = F(x) (F a CasADi Function or a callable
    on SX)."""
    k1 = F(x)
    k2 = F(x + h / 2 * k1)
    k3 = F(x + h / 2 * k2)
    k4 = F(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def reference_stage_map(x, config: VehicleConfig, s: BackupSettings, mu=None):
    """One RK4 step of T/N of the closed loop in (beta, V) itself, libm's sines and cosines at
    each point: the rollout before ``stage_map``'s body frame (tests and docs/benchmark.md
    compare the two)."""
    return rk4_step(lambda y: closed_loop(y, config, s, mu), x, s.step)


def rollout_error(config: VehicleConfig, states, fine_step: float = 1e-3,
                  stage=None) -> float:
    """The rollout's accuracy: the worst |(r, beta)| difference, at the rollout's points over
    the horizon, between its RK4 stages (``stage``: ``stage_map`` unless given) and the same
    policy on the same model integrated by RK4 at ``fine_step`` [s] in (beta, V), from each of
    ``states`` (rows of x) [rad/s, rad]."""
    s = config.backup
    x = state_symbol()
    stage = stage_map if stage is None else stage
    coarse = ca.Function("coarse", [x], [stage(x, config, s)]).mapaccum(s.stages)
    F = ca.Function("F", [x], [closed_loop(x, config, s)])
    per = round(s.step / fine_step)
    fine = ca.Function("fine", [x], [rk4_step(F, x, fine_step)]).mapaccum(s.stages * per)
    return max(float(np.abs(np.array(coarse(x0))[:2] - np.array(fine(x0))[:2, per - 1::per])
                     .max()) for x0 in states)


def _quad(x, config: VehicleConfig):
    """q(beta, r) = a beta^2 + b beta r + c r^2 (the ellipse's form, d = 0)."""
    e = config.ellipse
    return e.d - ellipse_barrier(x, e)


@dataclass
class BackupSpec(FilterSpec):
    """A FilterSpec with the rollout's stage, adjoint and point Functions and its settings."""

    backup: BackupSettings | None = None
    entry: ca.Function | None = None  # x[5] -> z_0[5], the body-frame coordinates
    entry_adjoint: ca.Function | None = None  # (x[5], lam[5]) -> dz_0/dx^T lam [5]
    stage: ca.Function | None = None  # z[5] -> z_next[5], one stage in z
    adjoint: ca.Function | None = None  # (z[5], lam[5]) -> dz_next/dz^T lam [5]
    point: ca.Function | None = None  # (z[5], beta = atan2(vy, vx)) -> [h, h_T]
    # (z[5], beta) -> grad_z h (5), which is also grad_z h_T: both a constant less the same q
    point_gradient: ca.Function | None = None
    policy: ca.Function | None = None  # x[5] -> (delta_dot, tau_dot) of the recovery policy

    def rollout_functions(self) -> dict[str, ca.Function]:
        """The rollout's Functions by the name codegen gives them after the build's prefix,
        in the order it emits them (codegen/backup.py; codegen/render.py reads their
        constants)."""
        return {"backup_entry": self.entry, "backup_entry_adjoint": self.entry_adjoint,
                "backup_stage": self.stage, "backup_stage_adjoint": self.adjoint,
                "backup_point": self.point, "backup_point_gradient": self.point_gradient,
                "backup_policy": self.policy}


def stage_functions(config: VehicleConfig, s: BackupSettings, mu: ca.SX | None = None,
                    single: bool = False):
    """The rollout's CasADi Functions, in the body-frame coordinates z the C carries (see the
    module's doc): (entry, entry_adjoint, stage, adjoint, point, point_gradient). With a symbol
    ``mu`` the stage and its adjoint take it as their last input: the rollout's model at that
    friction (the scheduled build's; h and h_T keep the vehicle file's ellipse). ``single``:
    the float build's stage, whose series for delta stops at TURN_TRUNCATION_SINGLE.
    The point's values and its gradient are two Functions because the C needs the values on
    both ways (the soft-min's minimum forward, its weights back) and the gradient only on the
    way back."""
    x, z, lam = state_symbol(), ca.SX.sym("z", NX), ca.SX.sym("lam", NX)
    opts = {"cse": True}
    z0 = body_state(x)
    entry = ca.Function("entry", [x], [ca.densify(z0)], ["x"], ["z"], opts)
    entry_adjoint = ca.Function("entry_adjoint", [x, lam],
                                [ca.densify(ca.jtimes(z0, x, lam, True))], ["x", "lam"],
                                ["lam_x"], opts)
    zn = body_stage(z, config, s, mu, TURN_TRUNCATION_SINGLE if single else TURN_TRUNCATION)
    extra, extra_names = ([], []) if mu is None else ([mu], ["mu"])
    stage = ca.Function("stage", [z, *extra], [ca.densify(zn)], ["z", *extra_names],
                        ["z_next"], opts)
    adjoint = ca.Function("stage_adjoint", [z, lam, *extra],
                          [ca.densify(ca.jtimes(zn, z, lam, True))],
                          ["z", "lam", *extra_names], ["lam_prev"], opts)
    # h and h_T read beta = atan2(vy, vx), which the C takes once per point and keeps (it
    # passes it in): the point's Functions take (z, beta), and the gradient is the total one
    # in z, through CasADi's d beta / dz (no atan2 in it)
    beta = ca.SX.sym("beta")
    q = _quad(ca.vertcat(z[0], beta), config)  # q(beta, r) reads r and beta only
    h = (config.ellipse.d - config.d_margin) - q
    h_t = s.terminal_level - q
    dbeta_dz = ca.jacobian(state_of_body(z)[1], z).T
    grad = ca.jacobian(h, z).T + ca.jacobian(h, beta) * dbeta_dz
    point = ca.Function("point", [z, beta], [ca.densify(ca.vertcat(h, h_t))], ["z", "beta"],
                        ["h"], opts)
    point_gradient = ca.Function("point_gradient", [z, beta], [ca.densify(grad)],
                                 ["z", "beta"], ["grad_h"], opts)
    return entry, entry_adjoint, stage, adjoint, point, point_gradient


def policy_function(config: VehicleConfig, s: BackupSettings) -> ca.Function:
    """x -> (delta_dot [rad/s], tau_dot [N m/s]) of the smoothed recovery policy: what the
    filter commands when it recovers (the rollout's own policy)."""
    x = state_symbol()
    return ca.Function("policy", [x], [ca.densify(backup_policy(x, config, s))], ["x"],
                       ["u_b"], {"cse": True})


def soft_min(values, kappa: float):
    """-(1/kappa) ln sum exp(-kappa v), shifted by the min (as the C computes it)."""
    m = ca.mmin(values)
    return m - ca.log(ca.sum1(ca.exp(-kappa * (values - m)))) / kappa


def rollout_barrier(x, config: VehicleConfig, s: BackupSettings, mu=None, stage=None):
    """h_b(x), the rollout unrolled symbolically (tests and the Python reference only;
    ``stage``: ``stage_map`` unless given)."""
    d_filter = config.ellipse.d - config.d_margin
    stage = stage_map if stage is None else stage
    values = []
    xk = x
    for _ in range(s.stages):
        values.append(d_filter - _quad(xk, config))
        xk = stage(xk, config, s, mu)
    values.append(s.terminal_level - _quad(xk, config))
    return soft_min(ca.vertcat(*values), s.kappa), xk


def unrolled_terms(config: VehicleConfig, s: BackupSettings | None = None,
                   scheduled: bool = False) -> ca.Function:
    """x -> [h_b, L_f h_b, 0, L_g h_b (2)] with the rollout unrolled and differentiated by
    CasADi's own AD (what the C's loop must reproduce; never emitted). ``scheduled``: (x, mu)
    -> terms, the model (rollout and f) at friction mu."""
    s = load_backup_settings(config) if s is None else s
    x = state_symbol()
    mu = ca.SX.sym("mu") if scheduled else None
    hb, _ = rollout_barrier(x, config, s, mu)
    grad = ca.jacobian(hb, x)
    lfh = grad @ drift_dynamics(x, config.vehicle, mu)
    lgh = grad @ input_matrix()
    out = ca.densify(ca.vertcat(hb, lfh, 0, lgh.T))
    ins, names = ([x], ["x"]) if mu is None else ([x, mu], ["x", "mu"])
    return ca.Function("unrolled_terms", ins, [out], names, ["terms"], {"cse": True})


def backup_range(config: VehicleConfig, s: BackupSettings) -> dict:
    """The scheduled build's range (``Schedule["range"]``'s keys that codegen reads): the
    [backup] friction range, and every speed the filter judges ([limits]): the rollout's model
    holds at any speed, so only check_state bounds V."""
    return {"v_lo": config.limits.v_min, "v_hi": config.limits.v_max, "mu_lo": s.mu_lo,
            "mu_hi": s.mu_hi}


def build_backup_spec(config: VehicleConfig, scheduled: bool = False,
                      single: bool = False) -> BackupSpec:
    """The spec of a look-ahead filter: the plain model's dynamics (and the ellipse terms,
    for the record) plus the rollout's stage, adjoint, point and policy Functions.
    ``scheduled``: the build whose rollout and f take the host's friction mu (dynamics (x, mu),
    stage (x, mu), adjoint (x, lam, mu));
    its ``schedule`` holds only the range (:func:`backup_range`). ``single``: the float
    build's (its stage's series for delta at float's precision, ``stage_functions``)."""
    s = load_backup_settings(config)
    gain = straight_running_gain(config, s)
    if gain > 1.0:  # generated all the same: the studies weigh such steps on purpose
        warnings.warn(f"{config.path}: the rollout's {s.integrator} step of {s.step:g} s lets "
                      f"its straight-running modes grow {gain:.2f}x a stage (4.5-40 m/s): its "
                      f"barrier's derivatives blow up in ordinary driving; take more [backup] "
                      f"stages (docs/cars.md, \"The look-ahead\")", RolloutStepWarning,
                      stacklevel=2)
    base = build_spec(config)
    mu = ca.SX.sym("mu") if scheduled else None
    entry, entry_adjoint, stage, adjoint, point, point_gradient = stage_functions(
        config, s, mu, single)
    dynamics, schedule = base.dynamics, None
    if scheduled:
        x = state_symbol()
        dynamics = ca.Function("dynamics", [x, mu],
                               [ca.densify(drift_dynamics(x, config.vehicle, mu=mu))],
                               ["x", "mu"], ["f"], {"cse": True})
        schedule = {"range": backup_range(config, s)}
    return BackupSpec(config=config, terms=base.terms, dynamics=dynamics, lgh=base.lgh,
                      schedule=schedule, backup=s, entry=entry, entry_adjoint=entry_adjoint,
                      stage=stage, adjoint=adjoint, point=point,
                      point_gradient=point_gradient,
                      policy=policy_function(config, s))
