"""The MPREl scheduled on speed and friction: a grid of fits and a smooth (a, b, c, d)(V, mu).

``python -m slipguard.schedule [VEHICLE] [--out DIR]`` (``make schedule``) fits the MPRE + MPREl
of ``slipguard.envelope`` at every (V, mu) of a grid (the vehicle file's beta_max and delta_max,
V = v_ref and mu replaced), fits a smooth representation, certifies it and writes
``generated/<name>.schedule.toml``: the grid, the fit coefficients, the settings and the CasADi
version. Nothing in codegen reads it yet. docs/schedule.md has the method and the numbers.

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
(slipguard.recoverability) at the point's own (V, mu).
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import os
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from .config import (DEFAULT_VEHICLE, GENERATED_DIR, Ellipse, VehicleConfig, VehicleFileError,
                     check_inputs, schedule_inputs)
from .envelope import load_config, with_mu
from .symbolic.mpre import CurveSettings, mpre_curves
from .symbolic.mprel import FitSettings, FittedEllipse, certify, fit_ellipse, segment_min_q
from .tomlfile import repo_relative, toml_table

# Grid point / evaluation statuses.
CERTIFIED = "certified"  # MPRE valid; the scheduled ellipse has no MPRE sample inside
DEGENERATE = "degenerate"  # forward curve captured: V held at v_lo_of(mu); recovery simulated
# Codes of schedule_status() for the host (the filter maps them onto its own status).
STATUS_OK = 0  # inside the fitted range, MPRE valid there
STATUS_SPEED_HELD = 1  # V below v_lo_of(mu) (mu above mu_hi(V)): the ellipse of v_lo_of(mu)
#                        at the same mu is used (recovery simulated at the degenerate points)
STATUS_OUT_OF_RANGE = 2  # V or mu outside the fitted box: the ellipse of the nearest edge


@dataclass(frozen=True)
class ScheduleSettings:
    """The grid, the fit form and the treatment of the degenerate corner."""

    speeds: tuple[float, ...] = (4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 14.0)  # [m/s]
    frictions: tuple[float, ...] = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)  # [-]
    # off-grid points checked too (the shrink d covers them): midpoints of the grid
    check_speeds: tuple[float, ...] = (4.5, 5.5, 6.5, 7.5, 9.0, 11.0, 13.0)  # [m/s]
    check_frictions: tuple[float, ...] = (0.25, 0.35, 0.45, 0.55, 0.65, 0.75, 0.85, 0.95)
    degree: int = 3  # total degree of P_a, P_b, P_c in (x, y)
    # mu_hi(V) = V^2 delta_max / (rho_star L g): measured capture threshold 2.376..2.460
    rho_star: float = 2.5
    eps_v: float = 0.05  # smoothing width of the speed hold [m/s]
    eps_mu: float = 0.01  # smoothing width of the friction hold [-]
    d_factor: float = 0.999  # d = d_factor * the smallest scale that keeps every check inside
    recover_spacing: float = 0.1  # grid of the recovery simulation at degenerate points
    recover_horizon: float = 6.0  # [s]

    @property
    def v_range(self) -> tuple[float, float]:
        return min(self.speeds), max(self.speeds)

    @property
    def mu_range(self) -> tuple[float, float]:
        return min(self.frictions), max(self.frictions)


def monomials(degree: int) -> list[tuple[int, int]]:
    """Exponents (i, j) of x^i y^j, total degree <= degree, in the data file's order."""
    return [(i, j) for i in range(degree + 1) for j in range(degree + 1 - i)]


def grid_config(config: VehicleConfig, V: float, mu: float) -> VehicleConfig:
    """The vehicle file at envelope speed V [m/s] and friction mu [-]."""
    config = dataclasses.replace(config, envelope=dataclasses.replace(config.envelope, v_ref=V))
    return with_mu(config, mu)


def forward_exits(mpre) -> bool:
    """The delta < 0 forward curve leaves the strip |beta| <= beta_max, |r| <= r_box (the MPRE
    premise); False: it is captured inside (by the full-countersteer cornering equilibrium)."""
    end = mpre.curves[(-1, "forward")][-1]
    return bool(abs(end[0]) > mpre.beta_max * (1 + 1e-12) or abs(end[1]) > mpre.r_box)


# ----------------------------------------------------------------------------------------
# Workers (top level: they run on a process pool)


def _walls(path: str, V: float, mu: float, curves: dict, fit: dict):
    config = grid_config(load_config(path), V, mu)
    mpre = mpre_curves(config.vehicle, config.envelope, CurveSettings(**curves), mu)
    return config, mpre, mpre.walls(FitSettings(**fit).line_spacing)


def grid_point(task) -> dict:
    """One grid point: MPRE curves, the premise check, the MPREl fit and its certificate."""
    path, V, mu, curves, fit = task
    config, mpre, walls = _walls(path, V, mu, curves, fit)
    fs = FitSettings(**fit)
    end = mpre.curves[(-1, "forward")][-1]
    point = {"V": V, "mu": mu, "forward_exits": forward_exits(mpre),
             "forward_end": [float(end[0]), float(end[1])],
             "beta_dot_formula": mpre.check.beta_dot_formula}
    try:
        # where the region is not closed the fit's search meets degenerate shapes: quiet them
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            res = fit_ellipse(walls, mpre.beta_max, fs)
        cert = certify(walls, res.ellipse, mpre.beta_max, fs.grid_spacing)
        e = res.ellipse
        point.update(mprel_ok=cert.ok, a=e.a, b=e.b, c=e.c, area=e.area,
                     region_area=cert.region_area)
    except (ValueError, FloatingPointError, ZeroDivisionError):
        point.update(mprel_ok=False, a=math.nan, b=math.nan, c=math.nan, area=math.nan,
                     region_area=math.nan)
    point["status"] = CERTIFIED if point["forward_exits"] and point["mprel_ok"] else DEGENERATE
    return point


def wall_scale(task) -> dict:
    """min q of the given (a, b, c) over the MPRE walls at (V, mu), exact on segments (the
    ellipse q <= s touches them); and whether the MPRE premise holds there."""
    path, V, mu, curves, fit, abc = task
    _, mpre, walls = _walls(path, V, mu, curves, fit)
    return {"V": V, "mu": mu, "forward_exits": forward_exits(mpre),
            "scale": segment_min_q(walls, abc)}


def certify_point(task) -> dict:
    """The full certificate (nodes, segments, raster) of (a, b, c, d) at (V, mu)."""
    path, V, mu, curves, fit, abcd = task
    _, mpre, walls = _walls(path, V, mu, curves, fit)
    cert = certify(walls, FittedEllipse(*abcd), mpre.beta_max, FitSettings(**fit).grid_spacing)
    return {"ok": cert.ok, "max_h_nodes": cert.max_h_nodes,
            "max_h_segments": cert.max_h_segments,
            "grid_points_outside": cert.grid_points_outside,
            "region_closed": cert.region_closed}


def recover_point(task) -> dict:
    """The recovery policy (full countersteer, V held) from a grid inside (a, b, c, d) at the
    point's own (V, mu): fraction bounded and recovered."""
    from .recoverability import RecoverySettings, check_recoverability

    path, V, mu, abcd, spacing, horizon = task
    config = dataclasses.replace(grid_config(load_config(path), V, mu), ellipse=Ellipse(*abcd))
    rep = check_recoverability(config, RecoverySettings(spacing=spacing, horizon=horizon))
    return {"starts": int(len(rep.starts)), "bounded": rep.fraction_bounded,
            "recovered": rep.fraction_recovered}


def _map(fn, tasks, workers: int):
    if workers <= 1:
        return [fn(t) for t in tasks]
    with ProcessPoolExecutor(workers) as ex:
        return list(ex.map(fn, tasks))


# ----------------------------------------------------------------------------------------
# The smooth representation (numpy and CasADi SX from the same code)


class _NP:
    exp, tanh, sqrt = staticmethod(np.exp), staticmethod(np.tanh), staticmethod(np.sqrt)
    fmin, fmax = staticmethod(np.minimum), staticmethod(np.maximum)


class _CA:
    exp, tanh, sqrt = staticmethod(ca.exp), staticmethod(ca.tanh), staticmethod(ca.sqrt)
    fmin, fmax = staticmethod(ca.fmin), staticmethod(ca.fmax)


def _smin(x, m, eps, lib):
    """Smooth min(x, m) (C-infinity, at most min(x, m), within eps / 2 of it)."""
    return (x + m - lib.sqrt((x - m) * (x - m) + eps * eps)) / 2


def _smax(x, m, eps, lib):
    """Smooth max(x, m) (C-infinity, at least max(x, m), within eps / 2 of it)."""
    return (x + m + lib.sqrt((x - m) * (x - m) + eps * eps)) / 2


def v_lo_of(mu, data: dict, lib=None):
    """Lowest speed at which the MPRE construction works at friction mu [m/s]: where the
    kinematic lateral acceleration at full lock V^2 delta_max / L reaches rho_star mu g."""
    rng = data["range"]
    k = rng["rho_star"] * rng["wheelbase"] * rng["g"] / rng["delta_max"]
    return (lib or _NP).sqrt(mu * k)


def _held(V, mu, data: dict, lib):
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


def _abcd(V, mu, data: dict, lib):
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


def scheduled_ellipse(V, mu, data: dict):
    """(a, b, c, d) of the scheduled ellipse at speed V [m/s] and friction mu [-] (numpy;
    arrays broadcast). ``data`` is :func:`load_schedule`'s mapping."""
    V, mu = np.asarray(V, float), np.asarray(mu, float)
    return _abcd(V, mu, data, _NP)


def scheduled_ellipse_sx(V, mu, data: dict):
    """(a, b, c, d) as CasADi expressions of V and mu (SX or MX symbols, or numbers), built from
    +, -, *, /, sqrt, exp and tanh only: smooth, so CasADi can differentiate h w.r.t. V."""
    return _abcd(V, mu, data, _CA)


def mu_hi(V, data: dict):
    """Largest friction at which the schedule's MPRE is valid at speed V [-]:
    min(V^2 delta_max / (rho_star L g), mu_hi of the range), the inverse of :func:`v_lo_of`.
    Above it the speed is held up at v_lo_of(mu) (status STATUS_SPEED_HELD)."""
    rng = data["range"]
    V = np.asarray(V, float)
    return np.minimum(V * V * rng["delta_max"] / (rng["rho_star"] * rng["wheelbase"] * rng["g"]),
                      rng["mu_hi"])


def schedule_status(V, mu, data: dict):
    """STATUS_OK, STATUS_SPEED_HELD or STATUS_OUT_OF_RANGE for (V, mu) (numpy, broadcasts)."""
    rng = data["range"]
    V, mu = np.asarray(V, float), np.asarray(mu, float)
    out = (V < rng["v_lo"]) | (V > rng["v_hi"]) | (mu < rng["mu_lo"]) | (mu > rng["mu_hi"])
    held = mu > mu_hi(np.clip(V, rng["v_lo"], rng["v_hi"]), data)
    return np.where(out, STATUS_OUT_OF_RANGE, np.where(held, STATUS_SPEED_HELD, STATUS_OK))


def scheduled_function(data: dict, name: str = "scheduled_ellipse") -> ca.Function:
    """CasADi Function (V, mu) -> (a, b, c, d), SX inside."""
    V, mu = ca.SX.sym("V"), ca.SX.sym("mu")
    return ca.Function(name, [V, mu], list(scheduled_ellipse_sx(V, mu, data)),
                       ["V", "mu"], ["a", "b", "c", "d"])


# ----------------------------------------------------------------------------------------
# Fitting


def _targets(points: list[dict]) -> np.ndarray:
    """(log a, log c, atanh(b / (2 sqrt(a c)))) of each grid fit."""
    a, b, c = (np.array([p[k] for p in points]) for k in "abc")
    return np.column_stack([np.log(a), np.log(c), np.arctanh(b / (2 * np.sqrt(a * c)))])


def fit_polynomials(points: list[dict], degree: int, v_mid: float, v_half: float,
                    mu_mid: float, mu_half: float) -> dict:
    """Least-squares P_a, P_c, P_b over the certified grid points (d filled in later)."""
    exps = monomials(degree)
    x = (np.array([p["V"] for p in points]) - v_mid) / v_half
    y = (np.array([p["mu"] for p in points]) - mu_mid) / mu_half
    A = np.column_stack([x**i * y**j for i, j in exps])
    coef, *_ = np.linalg.lstsq(A, _targets(points), rcond=None)
    return {"form": "a = exp(P_a), c = exp(P_c), b = 2 sqrt(a c) tanh(P_b), P_* = sum "
                    "coef x^i y^j over monomials, x = (V_e - v_mid)/v_half, "
                    "y = (mu_e - mu_mid)/mu_half",
            "degree": degree, "v_mid": v_mid, "v_half": v_half, "mu_mid": mu_mid,
            "mu_half": mu_half, "monomials": [list(e) for e in exps],
            "log_a": [float(v) for v in coef[:, 0]], "log_c": [float(v) for v in coef[:, 1]],
            "atanh_rho": [float(v) for v in coef[:, 2]], "d": 1.0}


def _correct_scale(fit: dict, points: list[dict], scales: list[float]) -> None:
    """P_a, P_c -= the least-squares polynomial (same monomials) of log(scale) at the points."""
    exps = [tuple(e) for e in fit["monomials"]]
    x = (np.array([q["V"] for q in points]) - fit["v_mid"]) / fit["v_half"]
    y = (np.array([q["mu"] for q in points]) - fit["mu_mid"]) / fit["mu_half"]
    A = np.column_stack([x**i * y**j for i, j in exps])
    ell, *_ = np.linalg.lstsq(A, np.log(scales), rcond=None)
    fit["log_a"] = [float(v - e) for v, e in zip(fit["log_a"], ell)]
    fit["log_c"] = [float(v - e) for v, e in zip(fit["log_c"], ell)]


def _range(config: VehicleConfig, s: ScheduleSettings) -> dict:
    (v_lo, v_hi), (mu_lo, mu_hi_) = s.v_range, s.mu_range
    return {"v_lo": v_lo, "v_hi": v_hi, "mu_lo": mu_lo, "mu_hi": mu_hi_,
            "rho_star": s.rho_star, "delta_max": config.envelope.delta_max,
            "wheelbase": config.vehicle.wheelbase, "g": config.vehicle.g,
            "eps_v": s.eps_v, "eps_mu": s.eps_mu}


def compute_schedule(path: Path = DEFAULT_VEHICLE, settings: ScheduleSettings = ScheduleSettings(),
                     curves: CurveSettings = CurveSettings(), fit: FitSettings = FitSettings(),
                     workers: int | None = None, log=print) -> dict:
    """Grid of MPREl fits, the smooth fit, its shrink d and the certificates: the data file's
    mapping (see :func:`render_schedule`)."""
    workers = workers or min(2, os.cpu_count() or 1)
    config = load_config(path)
    cs, fsd, p = asdict(curves), asdict(fit), str(path)
    grid = [(V, mu) for V in settings.speeds for mu in settings.frictions]
    log(f"schedule: {len(grid)} grid fits on {workers} processes")
    points = _map(grid_point, [(p, V, mu, cs, fsd) for V, mu in grid], workers)
    good = [q for q in points if q["status"] == CERTIFIED]
    (v_lo, v_hi), (mu_lo, mu_hi_) = settings.v_range, settings.mu_range
    data = {"range": _range(config, settings),
            "fit": fit_polynomials(good, settings.degree, (v_lo + v_hi) / 2, (v_hi - v_lo) / 2,
                                   (mu_lo + mu_hi_) / 2, (mu_hi_ - mu_lo) / 2)}

    # the scale s at which the fitted ellipse (d = 1) first touches each grid point's walls;
    # least squares on the coefficients does not aim at the walls, so log s is fitted by a
    # polynomial of the same degree and taken off P_a and P_c (the same form, new coefficients)
    abc = [tuple(float(v) for v in scheduled_ellipse(q["V"], q["mu"], data)[:3]) for q in good]
    log(f"schedule: wall scale at {len(good)} grid points (scale correction)")
    first = _map(wall_scale, [(p, q["V"], q["mu"], cs, fsd, e) for q, e in zip(good, abc)],
                 workers)
    _correct_scale(data["fit"], good, [sc["scale"] for sc in first])

    # then again at the grid points and at off-grid check points where the MPRE premise holds
    checks = [(V, mu) for V in settings.check_speeds for mu in settings.check_frictions]
    pts = [(q["V"], q["mu"]) for q in good] + checks
    abc = [tuple(float(v) for v in scheduled_ellipse(V, mu, data)[:3]) for V, mu in pts]
    log(f"schedule: wall scale at {len(pts)} points")
    scales = _map(wall_scale, [(p, V, mu, cs, fsd, e) for (V, mu), e in zip(pts, abc)], workers)
    valid = [sc for sc in scales if sc["forward_exits"]]
    s_min = min(sc["scale"] for sc in valid)
    d = settings.d_factor * min(1.0, s_min)
    data["fit"]["d"] = d
    check_rows = [{"V": sc["V"], "mu": sc["mu"], "forward_exits": sc["forward_exits"],
                   "scale": sc["scale"]} for sc in scales[len(good):]]

    # per grid point: the scheduled ellipse, its accuracy and its certificate
    for q in points:
        a, b, c, dd = (float(v) for v in scheduled_ellipse(q["V"], q["mu"], data))
        e = FittedEllipse(a / dd, b / dd, c / dd)
        q.update(fit_a=a, fit_b=b, fit_c=c, fit_area=e.area,
                 status_code=int(schedule_status(q["V"], q["mu"], data)))
        if q["status"] == CERTIFIED:
            q["rel_err"] = [abs(a / dd - q["a"]) / abs(q["a"]), abs(b / dd - q["b"]) / abs(q["b"]),
                            abs(c / dd - q["c"]) / abs(q["c"])]
            q["area_loss"] = 1.0 - e.area / q["area"]
    for q, sc in zip(good, scales):
        q["scale"] = sc["scale"]
    log("schedule: certificates")
    certs = _map(certify_point, [(p, q["V"], q["mu"], cs, fsd,
                                  (q["fit_a"], q["fit_b"], q["fit_c"], d)) for q in good], workers)
    for q, cert in zip(good, certs):
        q["certificate"] = cert
    bad = [q for q in points if q["status"] == DEGENERATE]
    log(f"schedule: recovery simulation at {len(bad)} degenerate points")
    recs = _map(recover_point, [(p, q["V"], q["mu"], (q["fit_a"], q["fit_b"], q["fit_c"], d),
                                 settings.recover_spacing, settings.recover_horizon)
                                for q in bad], workers)
    for q, rec in zip(bad, recs):
        q["recovery"] = rec

    errs = np.array([q["rel_err"] for q in good])
    data["accuracy"] = {
        "max_rel_err_a": float(errs[:, 0].max()), "max_rel_err_b": float(errs[:, 1].max()),
        "max_rel_err_c": float(errs[:, 2].max()),
        "max_area_loss": float(max(q["area_loss"] for q in good)),
        "mean_area_loss": float(np.mean([q["area_loss"] for q in good])),
        "min_scale_grid": float(min(q["scale"] for q in good)),
        "max_scale_grid": float(max(q["scale"] for q in good)),
        "min_scale_checks": float(min(r["scale"] for r in check_rows if r["forward_exits"])),
        "certified_points": len(good), "certificates_ok": all(q["certificate"]["ok"] for q in good),
        "degenerate_points": len(bad),
        "degenerate_min_recovered": float(min(q["recovery"]["recovered"] for q in bad))
        if bad else 1.0}
    data["source"] = {"vehicle_file": repo_relative(path), "casadi": ca.__version__,
                      "beta_max": config.envelope.beta_max,
                      "delta_max": config.envelope.delta_max, "v_ref": config.envelope.v_ref,
                      "mu": config.vehicle.mu}
    data["inputs"] = schedule_inputs(config.vehicle, config.envelope)
    data["settings"] = {"grid": _settings_dict(settings), "curves": cs, "fit": fsd}
    data["point"] = points
    data["check"] = check_rows
    return data


def _settings_dict(s: ScheduleSettings) -> dict:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(s).items()}


def settings_from(data: dict) -> tuple[ScheduleSettings, CurveSettings, FitSettings]:
    """The settings recorded in a schedule file."""
    g = {k: tuple(v) if isinstance(v, list) else v for k, v in data["settings"]["grid"].items()}
    return (ScheduleSettings(**g), CurveSettings(**data["settings"]["curves"]),
            FitSettings(**data["settings"]["fit"]))


# ----------------------------------------------------------------------------------------
# The data file


def render_schedule(data: dict) -> str:
    """The schedule file's text: deterministic, floats as repr."""
    src = data["source"]
    lines = [f"# MPREl scheduled on speed and friction for {src['vehicle_file']}, written by "
             f"`make schedule` (python -m slipguard.schedule) with CasADi {src['casadi']}.",
             "# Do not edit. [range] + [fit] define (a, b, c, d)(V, mu) (slipguard/schedule.py,"
             " docs/schedule.md);",
             "# [[point]] is the grid of MPREl fits, [[check]] the off-grid points the shrink d"
             " covers;",
             "# [inputs] every input value it was computed from (a changed one is refused).",
             ""]
    lines += toml_table("[range]", data["range"]) + toml_table("[fit]", data["fit"])
    lines += toml_table("[accuracy]", data["accuracy"]) + toml_table("[source]", data["source"])
    inputs = data["inputs"]  # what load_schedule(path, config) compares with the vehicle file
    lines += toml_table("[inputs]", {"fit_version": inputs["fit_version"]})
    for k in ("vehicle", "envelope"):
        lines += toml_table(f"[inputs.{k}]", inputs[k])
    for k in ("grid", "curves", "fit"):
        lines += toml_table(f"[settings.{k}]", data["settings"][k])
    for q in data["point"]:
        lines += toml_table("[[point]]", q)
    for q in data["check"]:
        lines += toml_table("[[check]]", q)
    return "\n".join(lines).rstrip() + "\n"


def schedule_path_for(name: str, out_dir: Path = GENERATED_DIR) -> Path:
    """generated/<name>.schedule.toml."""
    return Path(out_dir) / f"{name}.schedule.toml"


def write_schedule(data: dict, out_dir: Path = GENERATED_DIR, name: str | None = None) -> Path:
    """Write the schedule file; returns its path."""
    name = name or Path(data["source"]["vehicle_file"]).stem
    path = schedule_path_for(name, out_dir)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render_schedule(data))
    return path


def load_schedule(path: str | Path | None = None, config: VehicleConfig | None = None) -> dict:
    """Read a schedule file (default: the default vehicle's committed one). With ``config``,
    refuse (StaleDerivedDataError) a file whose recorded inputs are not that vehicle file's."""
    path = Path(path) if path else schedule_path_for(DEFAULT_VEHICLE.stem)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise VehicleFileError(f"{path}: schedule file not found (make schedule writes it)") \
            from None
    if config is not None:
        check_inputs(path, data, schedule_inputs(config.vehicle, config.envelope), config.path,
                     f"make schedule (or python -m slipguard.schedule {config.path})")
    return data


def summary(data: dict) -> str:
    """A few lines for the terminal."""
    acc, rng = data["accuracy"], data["range"]
    pts = data["point"]
    lines = [f"{data['source']['vehicle_file']}: V {rng['v_lo']}..{rng['v_hi']} m/s, "
             f"mu {rng['mu_lo']}..{rng['mu_hi']}, V held above sqrt(mu {rng['rho_star']} L g/"
             f"delta_max); degree {data['fit']['degree']}, d = {data['fit']['d']:.6g}",
             f"  {acc['certified_points']} certified grid points "
             f"(certificates {'ok' if acc['certificates_ok'] else 'FAILED'}), "
             f"{acc['degenerate_points']} degenerate (recovered >= "
             f"{acc['degenerate_min_recovered']:.1%})",
             f"  fit vs grid: max rel err a {acc['max_rel_err_a']:.3g}, "
             f"b {acc['max_rel_err_b']:.3g}, c {acc['max_rel_err_c']:.3g}; "
             f"area loss max {acc['max_area_loss']:.3g}, mean "
             f"{acc['mean_area_loss']:.3g}; wall scale grid {acc['min_scale_grid']:.4f}.."
             f"{acc['max_scale_grid']:.4f}, checks >= {acc['min_scale_checks']:.4f}"]
    speeds = sorted({q["V"] for q in pts})
    mus = sorted({q["mu"] for q in pts})
    lines.append("  status (C certified, D degenerate):  mu " + " ".join(f"{m:4g}" for m in mus))
    for V in speeds:
        row = {q["mu"]: q for q in pts if q["V"] == V}
        lines.append(f"    V = {V:4g}: " + " ".join(
            f"{'C' if row[m]['status'] == CERTIFIED else 'D':>4}" for m in mus))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """``python -m slipguard.schedule [VEHICLE] [--out DIR]`` (make schedule)."""
    parser = argparse.ArgumentParser(prog="python -m slipguard.schedule", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("vehicle", nargs="?", type=Path, default=DEFAULT_VEHICLE)
    parser.add_argument("--out", type=Path, default=GENERATED_DIR, help="output folder")
    parser.add_argument("--workers", type=int, default=None, help="processes (default 2)")
    args = parser.parse_args(argv)
    data = compute_schedule(args.vehicle, workers=args.workers)
    path = write_schedule(data, args.out)
    print(summary(data))
    print(f"  wrote {repo_relative(path)}")


if __name__ == "__main__":
    main()
