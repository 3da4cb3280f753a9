"""MPRE curves: the nullcline seed at beta = -+beta_max and its forward/backward trajectories.

The maximum phase recoverable envelope (paper section III-B) lives in the (beta, r) plane at
constant speed V = v_ref [m/s], zero torque and full steering delta = -+delta_max [rad]. For
delta = -delta_max the seed is the beta-nullcline point at beta = -beta_max; the curve through it
is simulated forward and backward in time with the CasADi model of ``model.py`` (fixed-step RK4,
one CasADi ``mapaccum`` call per curve). The delta = +delta_max curves are simulated the same way
from the mirrored seed (r, beta) -> (-r, -beta), not copied, so the tests can check the mirror.
Arrays of points are (n, 2) with columns (beta [rad], r [rad/s]), the plot's axes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from ..vehicles.config import Envelope, Vehicle
from .model import drift_dynamics

# The two sides of the envelope: the sign of delta, and the seed's beta is -sign * beta_max.
SIDES = (-1, +1)
DIRECTIONS = ("forward", "backward")


@dataclass(frozen=True)
class CurveSettings:
    """How the MPRE curves are simulated and cut."""

    dt: float = 1e-3  # RK4 step [s]
    horizon: float = 6.0  # simulated time in each direction [s]
    r_box: float = 4.0  # a curve also stops where |r| exceeds this [rad/s]
    seed: str = "nullcline"  # "nullcline": the model's beta_dot = 0 root; "formula": docs/design.md


def phase_function(vehicle: Vehicle, v_ref: float, mu: float | None = None) -> ca.Function:
    """(z = [r, beta], delta) -> [r_dot, beta_dot] at V = v_ref, tau = 0 [rad/s^2, rad/s]."""
    z = ca.SX.sym("z", 2)
    delta = ca.SX.sym("delta")
    f = drift_dynamics(ca.vertcat(z[0], z[1], v_ref, delta, 0.0), vehicle, mu)
    return ca.Function("phase", [z, delta], [f[:2]], ["z", "delta"], ["z_dot"])


def rk4_rollout(phase: ca.Function, n_steps: int) -> ca.Function:
    """(z0, delta, dt) -> z at steps 1..n_steps (2 x n_steps); dt < 0 integrates backward."""
    z = ca.SX.sym("z", 2)
    delta = ca.SX.sym("delta")
    h = ca.SX.sym("h")
    k1 = phase(z, delta)
    k2 = phase(z + h / 2 * k1, delta)
    k3 = phase(z + h / 2 * k2, delta)
    k4 = phase(z + h * k3, delta)
    step = ca.Function("rk4", [z, delta, h], [z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    return step.mapaccum("rollout", n_steps)


def formula_yaw_rate(vehicle: Vehicle, envelope: Envelope, mu: float | None = None) -> float:
    """Mirror-consistent seed r [rad/s] at beta = -beta_max, delta = -delta_max (docs/design.md).

    r = mu (Fz,f cos(beta_max - delta_max) + Fz,r cos beta_max) / (m V): both axles at +mu Fz.
    """
    mu = vehicle.mu if mu is None else mu
    bm, dm = envelope.beta_max, envelope.delta_max
    return mu * (vehicle.Fz_f * math.cos(bm - dm) + vehicle.Fz_r * math.cos(bm)) / (
        vehicle.m * envelope.v_ref)


@dataclass(frozen=True)
class NullclineCheck:
    """The seed at beta = -beta_max, delta = -delta_max: the formula against the model."""

    beta: float  # -beta_max [rad]
    r_formula: float  # the closed-form seed of docs/design.md [rad/s]
    beta_dot_formula: float  # the model's beta_dot at the formula point [rad/s]
    r_nullcline: float  # the model's beta_dot = 0 root nearest the formula [rad/s]
    beta_dot_nullcline: float  # residual there [rad/s]
    r_seed: float  # the one used, per CurveSettings.seed [rad/s]


def nullcline_check(phase: ca.Function, vehicle: Vehicle, envelope: Envelope,
                    seed: str = "nullcline", mu: float | None = None) -> NullclineCheck:
    """Compare the formula's seed with the model's own beta-nullcline at beta = -beta_max.

    The root is bracketed on a 1 mrad/s scan of r over [-3 r_f, 3 r_f] and refined by Brent's
    method; of several roots, the one nearest the formula's r_f wins.
    """
    if seed not in ("nullcline", "formula"):
        raise ValueError(f"seed must be 'nullcline' or 'formula' (got {seed!r})")
    beta, delta = -envelope.beta_max, -envelope.delta_max
    r_f = formula_yaw_rate(vehicle, envelope, mu)

    def beta_dot(r: float) -> float:
        return float(phase(ca.vertcat(r, beta), delta)[1])

    span = 3.0 * abs(r_f)
    rs = np.linspace(-span, span, int(2 * span / 1e-3) + 1)
    values = np.array(phase.map(len(rs))(np.vstack([rs, np.full_like(rs, beta)]), delta))[1]
    flips = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))
    if flips.size == 0:
        raise ValueError(f"no beta-nullcline point at beta = {beta} within |r| <= {span:.3g}")
    roots = [brentq(beta_dot, rs[i], rs[i + 1], xtol=1e-14) for i in flips]
    r_n = min(roots, key=lambda r: abs(r - r_f))
    return NullclineCheck(beta=beta, r_formula=r_f, beta_dot_formula=beta_dot(r_f),
                          r_nullcline=r_n, beta_dot_nullcline=beta_dot(r_n),
                          r_seed=r_n if seed == "nullcline" else r_f)


@dataclass
class MPRE:
    """The four MPRE curves and the lines that close them; points are (beta, r)."""

    beta_max: float  # [rad]
    delta_max: float  # [rad]
    r_box: float  # [rad/s]
    check: NullclineCheck
    # curves[(side, direction)]: side = sign of delta, direction "forward" / "backward"
    curves: dict[tuple[int, str], np.ndarray] = field(default_factory=dict)

    def seed(self, side: int) -> np.ndarray:
        """Seed (beta, r) of a side: (-beta_max, r_seed) for delta < 0, mirrored for delta > 0."""
        return -side * np.array([self.check.beta, self.check.r_seed])

    def walls(self, line_spacing: float) -> list[np.ndarray]:
        """Polylines bounding the region: the four curves and the lines beta = +-beta_max.

        The lines span the curves' r range plus a margin and are sampled every
        ``line_spacing`` [rad/s] so that the fit, which constrains nodes, sees them.
        """
        r_all = np.concatenate([c[:, 1] for c in self.curves.values()])
        lo = max(-self.r_box, r_all.min() - 0.5)
        hi = min(self.r_box, r_all.max() + 0.5)
        r_line = np.linspace(lo, hi, int(math.ceil((hi - lo) / line_spacing)) + 1)
        lines = [np.column_stack([np.full_like(r_line, s * self.beta_max), r_line])
                 for s in (-1, 1)]
        return [*self.curves.values(), *lines]

    def wall_names(self) -> list[str]:
        """Names of ``walls()`` in order, e.g. 'delta<0 forward', 'beta=+beta_max'."""
        return [f"delta{'<' if s < 0 else '>'}0 {d}" for s, d in self.curves] + [
            "beta=-beta_max", "beta=+beta_max"]


def _cut(points: np.ndarray, beta_max: float, r_box: float) -> np.ndarray:
    """Keep a curve up to and including its first point outside the strip |beta| <= beta_max,
    |r| <= r_box: there it has run out, and the line beta = +-beta_max closes the region."""
    # a relative allowance so that the seed itself (exactly on the line) counts as inside
    outside = (np.abs(points[:, 0]) > beta_max * (1 + 1e-12)) | (np.abs(points[:, 1]) > r_box)
    outside[0] = False
    first = np.flatnonzero(outside)
    return points if first.size == 0 else points[: first[0] + 1]


def mpre_curves(vehicle: Vehicle, envelope: Envelope, settings: CurveSettings = CurveSettings(),
                mu: float | None = None) -> MPRE:
    """Seed, simulate and cut the four MPRE curves at V = v_ref, tau = 0, delta = -+delta_max."""
    phase = phase_function(vehicle, envelope.v_ref, mu)
    check = nullcline_check(phase, vehicle, envelope, settings.seed, mu)
    n = int(round(settings.horizon / settings.dt))
    rollout = rk4_rollout(phase, n)
    mpre = MPRE(envelope.beta_max, envelope.delta_max, settings.r_box, check)
    for side in SIDES:
        # side -1: seed (r_seed, -beta_max) at delta = -delta_max; side +1 is its mirror image
        z0 = -side * np.array([check.r_seed, check.beta])  # model order [r, beta]
        for direction in DIRECTIONS:
            h = settings.dt if direction == "forward" else -settings.dt
            z = np.array(rollout(z0, side * envelope.delta_max, h))
            path = np.column_stack([np.r_[z0[1], z[1]], np.r_[z0[0], z[0]]])  # (beta, r)
            mpre.curves[(side, direction)] = _cut(path, envelope.beta_max, settings.r_box)
    return mpre
