"""Is the MPREl recoverable in our model? Full countersteer from a grid of states inside it.

The MPRE is built on the recovery policy delta = -delta_max sgn(r), tau = 0 (paper section
III-B). From every point of a (beta, r) grid inside the ellipse at V = v_ref (delta, tau = 0),
that policy is simulated with the CasADi model: RK4 at step dt [s], the sign re-evaluated at
every step (a sample-and-hold bang-bang at 1/dt Hz; holding one sign for good flips the car
into the opposite spin). Speed is either held at v_ref (the MPRE's own assumption) or left to
the model's V dynamics. A state is *bounded* if |beta| stays below beta_bound and |r| below
r_bound throughout, and *recovered* if it ends within ``grip_beta`` [rad] and ``grip_r``
[rad/s] of straight-line grip driving (beta, r) = (0, 0); with free V, a bounded state whose
speed falls below the vehicle file's v_min first is *stopped* (frozen there: the slip angles
mean nothing at rest).
``slipguard recoverability [VEHICLE]`` prints the report.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..vehicles.config import Ellipse, VehicleConfig
from .drift import solve_drift
from .model import drift_dynamics


@dataclass(frozen=True)
class RecoverySettings:
    """The grid, the simulation and the verdicts."""

    spacing: float = 0.05  # grid spacing in beta [rad] and r [rad/s]
    dt: float = 1e-3  # RK4 step = sign re-evaluation period [s]
    horizon: float = 6.0  # [s]
    constant_speed: bool = True  # hold V = v_ref (MPRE assumption) or use the model's V_dot
    beta_bound: float = 1.2  # |beta| beyond this counts as a spin [rad]
    r_bound: float = 3.0  # |r| beyond this counts as a spin [rad/s]
    grip_beta: float = 0.05  # recovered: final |beta| below this [rad]
    grip_r: float = 0.05  # and final |r| below this [rad/s]


@dataclass(frozen=True)
class RecoveryReport:
    """Outcome of every grid state."""

    settings: RecoverySettings
    starts: np.ndarray  # (n, 2) initial (beta, r)
    bounded: np.ndarray  # (n,) bool
    recovered: np.ndarray  # (n,) bool
    stopped: np.ndarray  # (n,) bool: bounded, but V fell below v_min before recovering
    final: np.ndarray  # (n, 3) final (beta, r, V)
    peak_beta: np.ndarray  # (n,) largest |beta| reached [rad]

    @property
    def fraction_bounded(self) -> float:
        """Share of grid states that stay bounded."""
        return float(self.bounded.mean())

    @property
    def fraction_recovered(self) -> float:
        """Share of grid states that end near (0, 0)."""
        return float(self.recovered.mean())

    @property
    def fraction_stopped(self) -> float:
        """Share of grid states that stay bounded but come to rest (V < v_min) first."""
        return float(self.stopped.mean())

    def failures(self) -> list[tuple[float, float, float, float]]:
        """(beta0, r0, final beta, final r) of every state that neither recovers nor stops
        bounded."""
        bad = ~(self.recovered | self.stopped)
        return [(*self.starts[i], *self.final[i, :2]) for i in np.flatnonzero(bad)]


@dataclass(frozen=True)
class DriftEquilibrium:
    """A steady drift of the model: f(x) = 0 at given beta and V."""

    beta: float  # [rad]
    r: float  # [rad/s]
    delta: float  # road wheel [rad]
    tau: float  # rear wheel [N m]
    residual: float  # largest |f| left [SI]


def drift_equilibrium(config: VehicleConfig, beta: float, V: float | None = None
                      ) -> DriftEquilibrium:
    """Solve r_dot = beta_dot = V_dot = 0 for (r, delta, tau) at sideslip beta and speed V.

    Bounded least squares keeps |delta| <= delta_max, so the spurious roots with the wheels
    turned past the stop are not found; check ``residual`` (it is not small where no drift
    with the stop respected exists).
    """
    v = config.vehicle
    V = config.envelope.v_ref if V is None else V
    dmax = config.envelope.delta_max
    side = -1.0 if beta < 0 else 1.0  # counterclockwise drift: beta < 0, r > 0
    guess = [-side * v.mu * v.g / V, 0.7 * beta, 0.5 * v.tau_friction_limit]
    (r, delta, tau), left, _ = solve_drift(
        v, beta, guess, V=V, weights=(1.0, 1.0, 0.1),
        bounds=([-10, -dmax, 0.0], [10, dmax, 2 * v.tau_friction_limit]))
    return DriftEquilibrium(beta, float(r), float(delta), float(tau), left)


def grid_inside(ellipse: Ellipse, spacing: float) -> np.ndarray:
    """(beta, r) grid points with h > 0, spacing [rad, rad/s], aligned on the origin."""
    det = ellipse.a * ellipse.c - ellipse.b**2 / 4
    b_ext = np.sqrt(ellipse.d * ellipse.c / det)
    r_ext = np.sqrt(ellipse.d * ellipse.a / det)
    bs = np.arange(-np.floor(b_ext / spacing), np.floor(b_ext / spacing) + 1) * spacing
    rs = np.arange(-np.floor(r_ext / spacing), np.floor(r_ext / spacing) + 1) * spacing
    B, R = np.meshgrid(bs, rs, indexing="ij")
    keep = ellipse.h(B, R) > 0
    return np.column_stack([B[keep], R[keep]])


def policy_rollout(config: VehicleConfig, settings: RecoverySettings, n_starts: int):
    """CasADi Function: z0 = [r, beta, V] (3 x n_starts) -> trajectory (3 x n_steps*n_starts)."""
    z = ca.SX.sym("z", 3)
    dmax = config.envelope.delta_max

    def f(state, delta):
        xdot = drift_dynamics(ca.vertcat(state[0], state[1], state[2], delta, 0.0),
                              config.vehicle)
        v_dot = 0.0 if settings.constant_speed else xdot[2]
        return ca.vertcat(xdot[0], xdot[1], v_dot)

    h = settings.dt
    delta = -dmax * ca.sign(z[0])  # held over the step
    k1 = f(z, delta)
    k2 = f(z + h / 2 * k1, delta)
    k3 = f(z + h / 2 * k2, delta)
    k4 = f(z + h * k3, delta)
    z_next = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    # below v_min the slip angles mean nothing (the full-lock chatter can scrub the car to a
    # stop when V is free): freeze the state there and call it "stopped"
    z_next = ca.if_else(z[2] < config.limits.v_min, z, z_next)
    step = ca.Function("policy_step", [z], [z_next])
    n_steps = int(round(settings.horizon / settings.dt))
    return step.mapaccum("policy", n_steps).map(n_starts), n_steps


def check_recoverability(config: VehicleConfig,
                         settings: RecoverySettings = RecoverySettings()) -> RecoveryReport:
    """Simulate the recovery policy from every grid state inside the config's ellipse."""
    starts = grid_inside(config.ellipse, settings.spacing)
    n = len(starts)
    rollout, n_steps = policy_rollout(config, settings, n)
    v_ref = config.envelope.v_ref
    z0 = np.vstack([starts[:, 1], starts[:, 0], np.full(n, v_ref)])
    traj = np.array(rollout(z0)).reshape(3, n, n_steps)  # map concatenates horizontally
    r, beta = traj[0], traj[1]
    # a spun state may overflow the model (V -> 0 in the V-dynamics case): non-finite = spun
    finite = np.all(np.isfinite(traj), axis=(0, 2))
    bounded = finite & (np.nanmax(np.abs(beta), axis=1) <= settings.beta_bound) & (
        np.nanmax(np.abs(r), axis=1) <= settings.r_bound)
    final = traj[:, :, -1].T[:, [1, 0, 2]]
    stopped = bounded & (final[:, 2] < config.limits.v_min)
    recovered = bounded & ~stopped & (np.abs(final[:, 0]) <= settings.grip_beta) & (
        np.abs(final[:, 1]) <= settings.grip_r)
    peak = np.max(np.abs(np.c_[starts[:, 0], np.nan_to_num(beta, nan=np.inf)]), axis=1)
    return RecoveryReport(settings, starts, bounded, recovered, stopped, final, peak)


def describe_report(report: RecoveryReport, name: str) -> str:
    """A few lines for the terminal, failures listed."""
    s = report.settings
    speed = "V held at v_ref" if s.constant_speed else "V from the model's dynamics"
    lines = [f"{name}: {len(report.starts)} states inside the MPREl (grid {s.spacing:g}), "
             f"delta = -delta_max sgn(r) every {s.dt * 1e3:g} ms, tau = 0, {speed}, "
             f"{s.horizon:g} s",
             f"  bounded (|beta| <= {s.beta_bound:g} rad, |r| <= {s.r_bound:g} rad/s): "
             f"{report.fraction_bounded:.1%}; recovered (final |beta| <= {s.grip_beta:g} rad, "
             f"|r| <= {s.grip_r:g} rad/s): {report.fraction_recovered:.1%}; stopped bounded "
             f"(V < v_min first): {report.fraction_stopped:.1%}; "
             f"largest |beta| reached {report.peak_beta.max():.3f} rad; final V "
             f"{report.final[:, 2].min():.2f}..{report.final[:, 2].max():.2f} m/s"]
    for b0, r0, bf, rf in report.failures():
        lines.append(f"  fails: (beta, r) = ({b0:+.3f}, {r0:+.3f}) -> ({bf:+.3f}, {rf:+.3f})")
    return "\n".join(lines)
