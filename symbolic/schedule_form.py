"""The form of the safe set scheduled on speed and friction: (a, b, c, d)(V, mu) from a schedule
file's ``[range]`` and ``[fit]``, in numpy and in CasADi SX from the same code.

The fit that produces the coefficients is :mod:`slipguard.symbolic.schedule_fit`; the file is
read and written by :mod:`slipguard.symbolic.schedule_file`; docs/schedule.md has the method.
**Fit form** (positive definite for every (V, mu) by construction; C-infinity in V)::

    mu_e = min(max(mu, mu_lo), mu_hi)                   # a parameter: clipped
    V_e  = smax(V, max(v_lo, v_lo_of(mu_e)); eps_v) + smin(V, v_hi; eps_v) - V
    v_lo_of(mu) = sqrt(mu rho_star L g / delta_max)     # below it the MPRE degenerates
    x = (V_e - v_mid) / v_half,  y = (mu_e - mu_mid) / mu_half
    a = exp(P_a(x, y)),  c = exp(P_c(x, y)),  b = 2 sqrt(a c) tanh(P_b(x, y)),  d = const

with P_* polynomials of total degree ``degree`` and smin(x, m; e) = (x + m - sqrt((x - m)^2 +
e^2)) / 2, smax likewise (algebraic, never overflows, no branches). In V only +, -, *, /,
sqrt, exp and tanh appear, so CasADi differentiates h w.r.t. V with no kinks; mu, never a
differentiation variable, also passes through min/max.

**Degenerate corner.** Where the kinematic lateral acceleration at full lock V^2 delta_max / L
is below about 2.4 mu g, the full-countersteer forward curve is captured by the delta = -+
delta_max cornering equilibrium instead of leaving the strip |beta| <= beta_max: it is no
longer a boundary of the recoverable set, and the construction's region is cut by it (or not
closed). Such grid points are recorded with status "degenerate", left out of the fit, and the
schedule holds the speed up at v_lo_of(mu) there (rho_star above every measured threshold);
the held ellipse is checked there by simulating the recovery policy
(slipguard.symbolic.recoverability) at the point's own (V, mu).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any, TypedDict, Union

import numpy as np

if TYPE_CHECKING:
    import casadi as ca

# A number, a numpy array (broadcasting) or a CasADi expression: the form is evaluated on all.
# CasADi is imported only where an expression is built, so that the runtime (the one-step
# scheduled filter reads its schedule here) never loads it.
Real = Union[float, np.ndarray, "ca.SX", "ca.MX"]


class ScheduleRange(TypedDict):
    """The fitted box and the speed floor's constants (a schedule file's [range])."""

    v_lo: float  # [m/s]
    v_hi: float  # [m/s]
    mu_lo: float  # [-]
    mu_hi: float  # [-]
    rho_star: float  # [-] lateral-acceleration ratio of the speed floor
    delta_max: float  # [rad]
    wheelbase: float  # [m]
    g: float  # [m/s^2]
    eps_v: float  # [m/s] smoothing width of the speed hold
    eps_mu: float  # [-]


class ScheduleFit(TypedDict):
    """The smooth fit's coefficients (a schedule file's [fit]; the form in the module doc)."""

    form: str
    degree: int
    v_mid: float
    v_half: float
    mu_mid: float
    mu_half: float
    monomials: list[list[int]]
    log_a: list[float]
    log_c: list[float]
    atanh_rho: list[float]
    d: float


class Schedule(TypedDict, total=False):
    """A schedule file as read (``schedule_file.load_schedule``): the form reads ``range`` and
    ``fit``; the rest records how they were made (accuracy, source, inputs, settings, the grid
    points and the off-grid checks)."""

    range: ScheduleRange
    fit: ScheduleFit
    accuracy: dict[str, Any]
    source: dict[str, Any]
    inputs: dict[str, Any]
    settings: dict[str, Any]
    point: list[dict[str, Any]]
    check: list[dict[str, Any]]

# Statuses of a grid point in the schedule file.
CERTIFIED = "certified"  # MPRE valid; the scheduled ellipse has no MPRE sample inside
DEGENERATE = "degenerate"  # forward curve captured: V held at v_lo_of(mu); recovery simulated
# Codes of schedule_status() for the host (the filter maps them onto its own status).
STATUS_OK = 0  # inside the fitted range, MPRE valid there
STATUS_SPEED_HELD = 1  # V below v_lo_of(mu) (mu above mu_hi(V)): the ellipse of v_lo_of(mu)
#                        at the same mu is used (recovery simulated at the degenerate points)
STATUS_OUT_OF_RANGE = 2  # V or mu outside the fitted box: the ellipse of the nearest edge


def monomials(degree: int) -> list[tuple[int, int]]:
    """Exponents (i, j) of x^i y^j, total degree <= degree, in the data file's order."""
    return [(i, j) for i in range(degree + 1) for j in range(degree + 1 - i)]


# ----------------------------------------------------------------------------------------
# The smooth representation (numpy and CasADi SX from the same code)


class _NP:
    exp, tanh, sqrt = staticmethod(np.exp), staticmethod(np.tanh), staticmethod(np.sqrt)
    fmin, fmax = staticmethod(np.minimum), staticmethod(np.maximum)



def _smin(x, m, eps, lib):
    """Smooth min(x, m) (C-infinity, at most min(x, m), within eps / 2 of it)."""
    return (x + m - lib.sqrt((x - m) * (x - m) + eps * eps)) / 2


def _smax(x, m, eps, lib):
    """Smooth max(x, m) (C-infinity, at least max(x, m), within eps / 2 of it)."""
    return (x + m + lib.sqrt((x - m) * (x - m) + eps * eps)) / 2


def v_lo_of(mu: Real, data: Schedule, lib=None) -> Real:
    """Lowest speed at which the MPRE construction works at friction mu [m/s]: where the
    kinematic lateral acceleration at full lock V^2 delta_max / L reaches rho_star mu g."""
    rng = data["range"]
    k = rng["rho_star"] * rng["wheelbase"] * rng["g"] / rng["delta_max"]
    return (lib or _NP).sqrt(mu * k)


def _held(V, mu, data: Schedule, lib):
    """(V_e, mu_e): speed and friction held to where the fit is valid.

    mu is the host's estimate, a parameter: h is never differentiated in it, so it is clipped
    to [mu_lo, mu_hi] (continuous, no smoothing needed). V is a state: its hold must be smooth
    (C2 at least, for L_f^2 h), so it uses smax/smin. The speed floor is the larger of v_lo and
    v_lo_of(mu): below it the construction degenerates and the ellipse of the floor speed (same
    mu) is used. The two speed holds are summed rather than nested,
    V_e = smax(V, floor) + smin(V, v_hi) - V, so their square roots run side by side; with
    floor + eps_v << v_hi each correction is below eps_v^2 / (4 (v_hi - floor)) where the other
    acts, and V_e stays in [floor, v_hi]."""
    rng = data["range"]
    mu_e = lib.fmax(lib.fmin(mu, rng["mu_hi"]), rng["mu_lo"])
    v_floor = lib.fmax(v_lo_of(mu_e, data, lib), rng["v_lo"])
    eps = rng["eps_v"]
    V_e = _smax(V, v_floor, eps, lib) + _smin(V, rng["v_hi"], eps, lib) - V
    return V_e, mu_e


def _poly(coefs, exps, x, y):
    """sum_k coefs[k] x^i_k y^j_k, evaluated by Horner's rule in y, then in x: the same
    polynomial with the fewest products, which matters once CasADi differentiates it twice."""
    by_power = {}
    for k, (i, j) in zip(coefs, exps):
        by_power.setdefault(i, {})[j] = k
    total = 0.0
    for i in range(max(by_power), -1, -1):
        inner = 0.0
        row = by_power.get(i, {})
        for j in range(max(row, default=0), -1, -1):
            inner = inner * y + row.get(j, 0.0)
        total = total * x + inner
    return total


def _abcd(V, mu, data: Schedule, lib):
    fit = data["fit"]
    V_e, mu_e = _held(V, mu, data, lib)
    x = (V_e - fit["v_mid"]) / fit["v_half"]
    y = (mu_e - fit["mu_mid"]) / fit["mu_half"]
    exps = [tuple(e) for e in fit["monomials"]]
    pa, pc = _poly(fit["log_a"], exps, x, y), _poly(fit["log_c"], exps, x, y)
    pb = _poly(fit["atanh_rho"], exps, x, y)
    # a = exp(P_a), c = exp(P_c), b = 2 sqrt(a c) tanh(P_b), with two exponentials, not three
    root_a, root_c = lib.exp(pa / 2), lib.exp(pc / 2)
    a, c = root_a * root_a, root_c * root_c
    b = 2 * (root_a * root_c) * lib.tanh(pb)
    return a, b, c, fit["d"] + 0 * a


def scheduled_ellipse(V: Real, mu: Real, data: Schedule) -> tuple[Real, Real, Real, Real]:
    """(a, b, c, d) of the scheduled ellipse at speed V [m/s] and friction mu [-] (numpy;
    arrays broadcast). ``data`` is :func:`load_schedule`'s mapping."""
    V, mu = np.asarray(V, float), np.asarray(mu, float)
    return _abcd(V, mu, data, _NP)


def scheduled_ellipse_sx(V: Real, mu: Real, data: Schedule
                         ) -> tuple[Real, Real, Real, Real]:
    """(a, b, c, d) as CasADi expressions of V and mu (SX or MX symbols, or numbers), built from
    +, -, *, /, sqrt, exp and tanh only: smooth, so CasADi can differentiate h w.r.t. V."""
    import casadi as ca  # only where an expression is built: the runtime never needs it
    return _abcd(V, mu, data, ca)  # casadi itself has exp, tanh, sqrt, fmin, fmax


def mu_hi(V: Real, data: Schedule) -> np.ndarray:
    """Largest friction at which the schedule's MPRE is valid at speed V [-]:
    min(V^2 delta_max / (rho_star L g), mu_hi of the range), the inverse of :func:`v_lo_of`.
    Above it the speed is held up at v_lo_of(mu) (status STATUS_SPEED_HELD)."""
    rng = data["range"]
    V = np.asarray(V, float)
    return np.minimum(V * V * rng["delta_max"] / (rng["rho_star"] * rng["wheelbase"] * rng["g"]),
                      rng["mu_hi"])


def schedule_status(V: Real, mu: Real, data: Schedule) -> np.ndarray:
    """STATUS_OK, STATUS_SPEED_HELD or STATUS_OUT_OF_RANGE for (V, mu) (numpy, broadcasts)."""
    rng = data["range"]
    V, mu = np.asarray(V, float), np.asarray(mu, float)
    out = (V < rng["v_lo"]) | (V > rng["v_hi"]) | (mu < rng["mu_lo"]) | (mu > rng["mu_hi"])
    held = mu > mu_hi(np.clip(V, rng["v_lo"], rng["v_hi"]), data)
    return np.where(out, STATUS_OUT_OF_RANGE, np.where(held, STATUS_SPEED_HELD, STATUS_OK))


def scheduled_function(data: Schedule, name: str = "scheduled_ellipse") -> ca.Function:
    """CasADi Function (V, mu) -> (a, b, c, d), SX inside."""
    import casadi as ca  # only where an expression is built: the runtime never needs it
    V, mu = ca.SX.sym("V"), ca.SX.sym("mu")
    return ca.Function(name, [V, mu], list(scheduled_ellipse_sx(V, mu, data)),
                       ["V", "mu"], ["a", "b", "c", "d"])
