"""The fit behind the scheduled safe set: MPREl fits over a (V, mu) grid, a smooth fit of them
in the form of :mod:`slipguard.symbolic.schedule_form`, its shrink d, certificates, and the
recovery simulation at the degenerate points. ``slipguard fit-schedule`` (``make schedule``)
runs it and writes the schedule file (:mod:`slipguard.symbolic.schedule_file`).


It fits the MPRE + MPREl
of ``slipguard.symbolic.envelope_fit`` at every (V, mu) of a grid (the vehicle file's beta_max and delta_max,
V = v_ref and mu replaced), fits a smooth representation, certifies it and writes
"""
from __future__ import annotations

import dataclasses
import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import casadi as ca
import numpy as np

from ..vehicles.config import DEFAULT_VEHICLE, Ellipse, VehicleConfig
from ..vehicles.provenance import schedule_inputs
from .envelope_fit import load_config, with_mu
from .mpre import CurveSettings, mpre_curves
from .mprel import FitSettings, certify, fit_ellipse, segment_min_q
from .recoverability import RecoverySettings, check_recoverability
from .schedule_form import (CERTIFIED, DEGENERATE, Schedule, monomials, schedule_status,
                            scheduled_ellipse)
from ..vehicles.paths import repo_relative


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
    cert = certify(walls, Ellipse(*abcd), mpre.beta_max, FitSettings(**fit).grid_spacing)
    return {"ok": cert.ok, "max_h_nodes": cert.max_h_nodes,
            "max_h_segments": cert.max_h_segments,
            "grid_points_outside": cert.grid_points_outside,
            "region_closed": cert.region_closed}


def recover_point(task) -> dict:
    """The recovery policy (full countersteer, V held) from a grid inside (a, b, c, d) at the
    point's own (V, mu): fraction bounded and recovered."""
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
                     workers: int | None = None, log: Callable[[str], None] = print
                     ) -> Schedule:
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
        e = Ellipse(a / dd, b / dd, c / dd)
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


def settings_from(data: Schedule) -> tuple[ScheduleSettings, CurveSettings, FitSettings]:
    """The settings recorded in a schedule file."""
    g = {k: tuple(v) if isinstance(v, list) else v for k, v in data["settings"]["grid"].items()}
    return (ScheduleSettings(**g), CurveSettings(**data["settings"]["curves"]),
            FitSettings(**data["settings"]["fit"]))
