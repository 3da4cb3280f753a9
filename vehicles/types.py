"""What a vehicle file says, as types: the vehicle's parameters, the envelope settings, the gains,
the limits, the ellipse and the whole configuration, each field with the check its value must
pass on load (``config.load_vehicle`` applies them) and its unit.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Callable

import numpy as np

from .paths import GENERATED_DIR
from .tire import MagicFormula

FILTER_VARIANTS = ("paper", "bounded", "backup")  # backup: vehicles/backup.py, symbolic/backup.py

def _positive(v: float) -> bool:
    return v > 0.0


def _unit_open(v: float) -> bool:
    return 0.0 <= v < 1.0


def _below_half_pi(v: float) -> bool:
    return 0.0 < v < math.pi / 2


# Each checked field maps to (check, what the check demands); units are in the vehicle files.
_POS = (_positive, "must be > 0")


@dataclass(frozen=True)
class Vehicle:
    """Single-track model parameters (SI units)."""

    name: str
    m: float  # mass [kg]
    Iz: float  # yaw inertia [kg m^2]
    lf: float  # CG to front axle [m]
    lr: float  # CG to rear axle [m]
    Cf: float  # front cornering stiffness [N/rad]
    Cr: float  # rear cornering stiffness [N/rad]
    rw: float  # wheel radius [m]
    mu: float  # friction coefficient [-]
    g: float  # gravity [m/s^2]
    gamma: float  # coupled-slip factor [-]
    steering_ratio: float  # handwheel / road wheel [-]

    @property
    def wheelbase(self) -> float:
        """lf + lr [m]."""
        return self.lf + self.lr

    @property
    def Fz_f(self) -> float:
        """Static front axle load [N]."""
        return self.m * self.g * self.lr / self.wheelbase

    @property
    def Fz_r(self) -> float:
        """Static rear axle load [N]."""
        return self.m * self.g * self.lf / self.wheelbase

    @property
    def tau_filter_max(self) -> float:
        """Highest torque a filter may command [N m]: TAU_BELOW_SLIP of the friction limit.
        At and above the limit the model's rear force is clamped (the wheel spins), so the
        derivative of f in tau is zero there and the filter would see no torque authority:
        a box top at the limit is a trap where the filter cannot take torque away."""
        return TAU_BELOW_SLIP * self.tau_friction_limit

    @property
    def tau_box_top(self) -> float:
        """The one-step filter's default torque box top [N m]: tau_filter_max floored to
        0.1 N m (856.8 N m for the default car), so the C carries a round number."""
        return self.tau_top(TAU_BELOW_SLIP)

    def tau_top(self, share: float) -> float:
        """A torque box top at ``share`` of the friction limit, floored to 0.1 N m [N m]."""
        return math.floor(share * self.tau_friction_limit * 10.0) / 10.0

    @property
    def tau_friction_limit(self) -> float:
        """Rear torque at which the rear tire reaches mu Fz,r [N m]."""
        return self.mu * self.Fz_r * self.rw


# The torque box ends this fraction below the rear friction limit (Vehicle.tau_filter_max).
TAU_BELOW_SLIP = 0.999


_VEHICLE_CHECKS: dict[str, tuple[Callable[[float], bool], str]] = {
    "m": _POS, "Iz": _POS, "lf": _POS, "lr": _POS, "Cf": _POS, "Cr": _POS, "rw": _POS,
    "mu": _POS, "g": _POS, "gamma": (_unit_open, "must be in [0, 1)"),
    "steering_ratio": _POS,
}


@dataclass(frozen=True)
class Envelope:
    """Settings of the safe-set construction."""

    beta_max: float  # sideslip seeding the MPRE [rad]
    v_ref: float  # envelope speed [m/s]
    delta_max: float  # steering stop [rad]


_ENVELOPE_CHECKS = {
    "beta_max": (_below_half_pi, "must be in (0, pi/2)"),
    "v_ref": _POS,
    "delta_max": (_below_half_pi, "must be in (0, pi/2)"),
}


@dataclass(frozen=True)
class Gains:
    """ECBF poles and QP weights."""

    alpha0: float  # [1/s]
    alpha1: float  # [1/s]
    w_delta: float
    w_tau: float
    w_eps: float

    @property
    def p0(self) -> float:
        """alpha0 * alpha1 [1/s^2]."""
        return self.alpha0 * self.alpha1

    @property
    def p1(self) -> float:
        """alpha0 + alpha1 [1/s]."""
        return self.alpha0 + self.alpha1


_GAINS_CHECKS = {k: _POS for k in ("alpha0", "alpha1", "w_delta", "w_tau", "w_eps")}


@dataclass(frozen=True)
class Limits:
    """The range in which the filter judges states and requests."""

    v_min: float
    v_max: float
    r_max: float
    delta_abs_max: float
    tau_min: float
    tau_max: float
    delta_rate_max: float
    tau_rate_max: float


_LIMITS_CHECKS = {
    "v_min": _POS, "v_max": _POS, "r_max": _POS, "delta_abs_max": _POS,
    "tau_min": (math.isfinite, "must be finite"), "tau_max": (math.isfinite, "must be finite"),
    "delta_rate_max": _POS, "tau_rate_max": _POS,
}


@dataclass(frozen=True)
class Ellipse:
    """The safe set's ellipse {h >= 0}, h = d - (a beta^2 + b beta r + c r^2); beta [rad],
    r [rad/s]: the one type that owns h, its boundary, area and extents (the fit's MPREl has
    d = 1; a filter's barrier may keep a margin, ``h(beta, r, d_margin)``)."""

    a: float  # [1/rad^2]
    b: float  # [s/rad^2]
    c: float  # [s^2/rad^2]
    d: float = 1.0
    placeholder: bool = False  # a stand-in, before a fit replaces it

    def h(self, beta: float | np.ndarray, r: float | np.ndarray,
          d_margin: float = 0.0) -> float | np.ndarray:
        """Barrier value(s) at (beta, r) (numbers or numpy arrays), tightened by d_margin."""
        return (self.d - d_margin) - (self.a * beta**2 + self.b * beta * r + self.c * r**2)

    @property
    def matrix(self) -> np.ndarray:
        """Q with q = p^T Q p, p = (beta, r)."""
        return np.array([[self.a, self.b / 2], [self.b / 2, self.c]])

    @property
    def det(self) -> float:
        """ac - b^2/4 (> 0 for a positive definite ellipse)."""
        return self.a * self.c - self.b * self.b / 4

    @property
    def area(self) -> float:
        """Area of {h >= 0} [rad^2/s]."""
        return math.pi * self.d / math.sqrt(self.det)

    @property
    def beta_extent(self) -> float:
        """Largest |beta| on the ellipse [rad]."""
        return math.sqrt(self.d * self.c / self.det)

    @property
    def r_extent(self) -> float:
        """Largest |r| on the ellipse [rad/s]."""
        return math.sqrt(self.d * self.a / self.det)

    def boundary(self, n: int = 721, d_margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(beta, r) of n points around {h = 0} (closed: the last is the first) [rad, rad/s]."""
        t = np.linspace(0.0, 2.0 * np.pi, n)
        q = self.a * np.cos(t) ** 2 + self.b * np.cos(t) * np.sin(t) + self.c * np.sin(t) ** 2
        rho = np.sqrt((self.d - d_margin) / q)
        return rho * np.cos(t), rho * np.sin(t)


@dataclass(frozen=True)
class BackupSettings:
    """The recovery policy, the rollout and the barrier built on it (units in the file)."""

    horizon: float  # rollout length T [s]
    stages: int  # N fixed steps of T/N [-] of the integrator below
    delta_rate: float  # the policy's steering rate limit [rad/s]
    tau_rate: float  # the policy's torque rate limit [N m/s]
    eps_r: float  # sgn(r) ~ s(r / eps_r), s(z) = z / sqrt(1 + z^2) [rad/s]
    eps_delta: float  # rate saturation sat(e) ~ s(e / eps_delta) [rad]
    eps_tau: float  # [N m]
    kappa: float  # soft-min sharpness: min h - ln(N + 1) / kappa <= h_b <= min h [1/-]
    terminal_level: float  # the rollout must end in {q(beta, r) <= terminal_level} [-]
    alpha: float  # class-K gain of L_f h_b + L_g h_b u + alpha h_b >= 0 [1/s]
    # the countersteer direction's smooth sign s_p(r / eps_r), s_p(z) = z / (1 + z^p)^(1/p): p = 2
    # is s above; a larger power (4, 8, 16) keeps the slope 1/eps_r at r = 0 and saturates
    # sooner [-]
    sign_power: int = 2
    # the rollout's integrator: "rk4" (classical, four model evaluations a stage) or "rk3"
    # (Ralston's third-order method, three: the same stability region on the real axis within
    # 10 %, docs/benchmark.md "A cheaper integrator")
    integrator: str = "rk4"
    # the intervention law: "blend" slides the request toward the policy as h_b falls from
    # blend_start to blend_end (templates/qp_blend.c.in); "switch" projects the request onto
    # the rate condition above and commands the policy where that fails (qp_backup.c.in)
    law: str = "blend"
    blend_start: float | None = None  # h_b below which the output leaves the request [-]
    blend_end: float | None = None  # h_b at and below which the output is the policy [-]
    # the friction-aware build's hold on the blend (it owns a state): while the barrier is
    # active the blend factor falls at most this fast [1/s]; None: no hold (the stateless law)
    hold_release: float | None = None
    # ... and never stays more than this above the state's own blend of the last period [-]
    # (None: no band)
    hold_band: float | None = None
    # the friction range of the scheduled build ([codegen] scheduled = true), whose rollout
    # runs at the host's mu: outside it mu is held at the edge and the status says so [-]
    mu_lo: float | None = None
    mu_hi: float | None = None

    @property
    def step(self) -> float:
        """T / N [s]."""
        return self.horizon / self.stages

    def as_dict(self) -> dict:
        """The settings as plain numbers (the generated record stores them)."""
        return asdict(self)

    def barrier_dict(self) -> dict:
        """The settings the barrier and its law depend on: all but the friction-aware build's
        hold on the blend, which its own build id names (the filters' build ids digest these)."""
        return {k: v for k, v in asdict(self).items() if k not in ("hold_release", "hold_band")}



@dataclass(frozen=True)
class VehicleConfig:
    """Everything a vehicle file and its envelope file say."""

    path: Path
    vehicle: Vehicle
    envelope: Envelope
    variant: str
    gains: Gains
    dt: float  # control period [s]
    limits: Limits
    prefix: str
    ellipse: Ellipse
    envelope_path: Path
    tau_lo: float | None = None  # torque range kept inside the QP [N m] (variant "bounded")
    tau_hi: float | None = None
    # the box top's share of the rear friction limit mu Fz,r r_w at the filter's friction (the
    # file's for the fixed build, the host's or the estimate for the scheduled and
    # friction-aware ones): [filter] tau_share, TAU_BELOW_SLIP unless set
    tau_share: float = TAU_BELOW_SLIP
    single_precision: bool = False  # also generate a float build under '<prefix>f32_'
    d_margin: float = 0.0  # the filter's barrier uses d - d_margin (docs/filter.md)
    # the fixed-friction builds' own margin ([filter] d_margin_fixed; d_margin unless set): they
    # do not know the road's friction, so they may keep further inside (docs/filter.md)
    d_margin_fixed: float | None = None
    scheduled: bool = False  # also generate the speed/friction-scheduled filter '<prefix>sched_'
    friction_aware: bool = False  # also the friction estimator and '<prefix>fa_' (needs scheduled)
    tire: MagicFormula | None = None  # the file's [tire], when it gives Cf, Cr, mu (tire.py)
    backup: BackupSettings | None = None  # the [backup] section (variant "backup" only)

    def fixed_build(self) -> "VehicleConfig":
        """The configuration a fixed-friction build is generated from: d_margin is
        d_margin_fixed when the file sets one (the scheduled and friction-aware builds keep
        d_margin)."""
        if self.d_margin_fixed is None:
            return self
        return replace(self, d_margin=self.d_margin_fixed, d_margin_fixed=None)

    @property
    def schedule_path(self) -> Path:
        """The committed schedule data: generated/<name>.schedule.toml."""
        return GENERATED_DIR / f"{self.name}.schedule.toml"

    @property
    def name(self) -> str:
        """The vehicle's name."""
        return self.vehicle.name
