"""The safe set: MPRE curves, the MPREl fit and its certificate, the committed envelope files."""
from __future__ import annotations

import argparse
import functools
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import slipguard
from slipguard.cli import cmd_envelope
from slipguard.symbolic.envelope_file import read_settings, render_envelope
from slipguard.symbolic.envelope_fit import compute_envelope, load_config, with_mu
from slipguard.symbolic.mprel import H_TOL, edge_nodes
from slipguard.symbolic.recoverability import RecoverySettings, check_recoverability
from slipguard.vehicles.config import (BOUNDED_VEHICLE, GENERATED_DIR, load_ellipse, load_vehicle,
                                       VEHICLES_DIR)
from slipguard.vehicles.provenance import envelope_inputs, input_differences

DEFAULT = VEHICLES_DIR / "marty.toml"
PAPER = VEHICLES_DIR / "marty-paper.toml"
SECOND = Path(__file__).parent / "data" / "roadster.toml"  # a different car, no committed C

# Tolerances, named once.
NODE_SPACING_MAX = 5e-3  # stated spacing of the boundary samples [(beta, r) plane]
BRUTE_AREA_RTOL = 5e-3  # a 300 x 300 shape grid lands within this below the fitted optimum
RECOMPUTE_RTOL = 1e-6  # recomputed (a, b, c) against the committed file
MIRROR_ATOL = 1e-12  # +delta_max curves against the mirrored -delta_max curves
C_H_ATOL = 1e-12  # the C filter's h against the formula with the committed (a, b, c, d)


@functools.cache
def envelope(path: Path, mu: float | None = None):
    config = load_config(path)
    return compute_envelope(config if mu is None else with_mu(config, mu))


@pytest.mark.parametrize("path", [DEFAULT, SECOND], ids=lambda p: p.stem)
def test_certificate(path):
    res = envelope(path)
    cert = res.certificate
    assert cert.region_closed
    assert cert.node_spacing <= NODE_SPACING_MAX
    assert cert.max_h_nodes <= H_TOL, "a boundary node lies strictly inside the ellipse"
    assert cert.max_h_segments <= H_TOL, "a boundary segment enters the ellipse"
    assert cert.grid_points_in_ellipse > 100_000  # the dense grid really is dense
    assert cert.grid_points_outside == 0, "ellipse grid points outside the region"
    assert cert.ok


def _brute_force_area(points: np.ndarray, n: int = 300) -> float:
    """Largest area over a grid of shapes (a, b, c) = s (1, rho sqrt(kappa), kappa), the scale s
    exact (the nearest point on the ellipse); written apart from the fit's own search."""
    b2, br, r2 = points[:, 0] ** 2, points[:, 0] * points[:, 1], points[:, 1] ** 2
    rho = np.linspace(-1.98, 1.98, n)  # b / sqrt(ac), |rho| < 2 for positive definite
    best = 0.0
    for kappa in np.geomspace(1e-2, 1e2, n):  # c / a
        q = b2 + rho[:, None] * math.sqrt(kappa) * br + kappa * r2
        s = 1.0 / q.min(axis=1)
        area = math.pi / (s * math.sqrt(kappa) * np.sqrt(1 - rho**2 / 4))
        best = max(best, float(area.max()))
    return best


@pytest.mark.slow
def test_fit_is_positive_definite_and_beats_brute_force():
    res = envelope(DEFAULT)
    e = res.ellipse
    assert e.a > 0 and e.c > 0 and 4 * e.a * e.c - e.b**2 > 0 and e.d == 1.0  # exact: pass-through
    walls = res.mpre.walls(res.fit_settings.line_spacing)
    points = edge_nodes(walls, res.beta_max, res.fit_settings.grid_spacing)
    brute = _brute_force_area(points)
    assert e.area >= brute * (1 - 1e-9), "the grid found a bigger feasible ellipse"
    assert e.area <= brute * (1 + BRUTE_AREA_RTOL)


@pytest.mark.parametrize("path", [DEFAULT, PAPER], ids=lambda p: p.stem)
def test_recompute_reproduces_committed(path):
    config = load_vehicle(path)
    committed = tomllib.loads(config.envelope_path.read_text())
    # the committed fit was made from this vehicle file as it is now
    assert committed["source"]["casadi"] == "3.8.2"
    assert input_differences(committed["inputs"],
                             envelope_inputs(config.vehicle, config.envelope)) == []
    curves, fit = read_settings(config.envelope_path)
    res = compute_envelope(load_config(path), curves, fit) if path != DEFAULT else envelope(path)
    assert res.curve_settings == curves and res.fit_settings == fit  # exact: parsed
    got = np.array([res.ellipse.a, res.ellipse.b, res.ellipse.c, res.ellipse.d])
    want = np.array([config.ellipse.a, config.ellipse.b, config.ellipse.c, config.ellipse.d])
    np.testing.assert_allclose(got, want, rtol=RECOMPUTE_RTOL)
    assert not config.ellipse.placeholder


@pytest.mark.parametrize("other", [PAPER, BOUNDED_VEHICLE], ids=lambda p: p.stem)
def test_paper_variant_holds_the_same_ellipse(other):
    """The same car in another variant's vehicle file: its committed envelope is the same."""
    a, b = load_vehicle(DEFAULT).ellipse, load_vehicle(other).ellipse
    assert (a.a, a.b, a.c, a.d) == pytest.approx((b.a, b.b, b.c, b.d), rel=RECOMPUTE_RTOL)


def test_envelope_file_round_trip(tmp_path):
    res = envelope(DEFAULT)
    path = tmp_path / "x.envelope.toml"
    path.write_text(render_envelope(res))
    e = load_ellipse(path)
    assert (e.a, e.b, e.c, e.d) == (res.ellipse.a, res.ellipse.b, res.ellipse.c, 1.0)  # exact: same-machine
    assert render_envelope(res) == render_envelope(envelope(DEFAULT))  # deterministic text  # exact: same-machine


@pytest.mark.parametrize("path", [DEFAULT, SECOND], ids=lambda p: p.stem)
def test_positive_steer_curves_mirror_negative(path):
    curves = envelope(path).mpre.curves
    for direction in ("forward", "backward"):
        neg, pos = curves[(-1, direction)], curves[(1, direction)]
        assert neg.shape == pos.shape
        np.testing.assert_allclose(pos, -neg, rtol=0, atol=MIRROR_ATOL)


def test_seed_is_on_the_models_nullcline():
    res = envelope(DEFAULT)
    check = res.mpre.check
    assert abs(check.beta_dot_nullcline) < 1e-9 and check.r_seed == check.r_nullcline
    # at the default beta_max both axles saturate at the seed: the formula is the nullcline
    assert abs(check.beta_dot_formula) < 1e-9
    # at beta_max = 0.6 full countersteer turns the front force around: the formula misses
    small = compute_envelope(load_config(DEFAULT), beta_max=0.6).mpre.check
    assert small.beta_dot_formula < -0.2 and small.r_nullcline < 0.5 * small.r_formula


@pytest.mark.slow
def test_changing_mu_changes_the_ellipse(tmp_path):
    """mu 0.2 -> 0.3 -> 0.5 (vehicle files written with that mu): the area and the yaw-rate
    extent grow (r scales with mu g / V), the sideslip extent shrinks slightly."""
    text = DEFAULT.read_text()
    rows = []
    for mu in (0.2, 0.3, 0.5):
        path = tmp_path / f"mu{mu}.toml"
        # the torque box follows the friction limit (a box above it is rejected)
        path.write_text(text.replace("mu = 0.3 ", f"mu = {mu} ", 1)
                        .replace("tau_hi = 856.8 ", f"tau_hi = {856.8 * mu / 0.3:.1f} ", 1))
        assert load_config(path).vehicle.mu == mu  # exact: parsed
        e = envelope(path).ellipse
        rows.append((e.area, e.beta_extent, e.r_extent, e.a, e.b, e.c))
    area, beta_ext, r_ext = (np.array(col) for col in list(zip(*rows))[:3])
    assert np.all(np.diff(area) > 0.05) and np.all(np.diff(r_ext) > 0.05)
    assert np.all(np.diff(beta_ext) < 0)
    assert len({row[3:] for row in rows}) == 3


@pytest.mark.parametrize("name", ["default", "bounded", "paper"])
def test_generated_filter_uses_the_fitted_ellipse(name, default_filter, bounded_filter,
                                                  paper_filter):
    f = {"default": default_filter, "bounded": bounded_filter, "paper": paper_filter}[name]
    config = load_vehicle({"default": DEFAULT, "bounded": BOUNDED_VEHICLE, "paper": PAPER}[name])
    e = config.ellipse
    # the filter may keep a margin inside the ellipse: h = (d - d_margin) - q (config.py)
    d_filter = e.d - getattr(config, "d_margin", 0.0)
    assert dict(f.ellipse)["a"] == e.a and dict(f.ellipse)["b"] == e.b  # exact: codegen-text
    assert dict(f.ellipse)["c"] == e.c and dict(f.ellipse)["d"] == e.d  # exact: codegen-text
    rng = np.random.default_rng(3)
    for _ in range(50):
        beta, r = rng.uniform(-0.9, 0.9), rng.uniform(-1.3, 1.3)
        x = [r, beta, rng.uniform(4.0, 12.0), rng.uniform(-0.5, 0.5), rng.uniform(0, 500)]
        h = f.terms(x)[0]
        h_ellipse = d_filter - (e.a * beta**2 + e.b * beta * r + e.c * r**2)
        if f.variant == "backup":  # h_b, a soft-min of h over a rollout that starts at x
            assert h <= h_ellipse + C_H_ATOL
        else:
            assert h == pytest.approx(h_ellipse, abs=C_H_ATOL)
    assert isinstance(f, slipguard.SafetyFilter)


@pytest.mark.slow
def test_cli_draws_a_figure_for_another_vehicle(tmp_path, capsys):
    cmd_envelope(argparse.Namespace(vehicle=SECOND, out=tmp_path))
    png = tmp_path / "roadster-phase-portrait.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    own = load_ellipse(tmp_path / "roadster.envelope.toml")
    default = load_vehicle(DEFAULT).ellipse
    assert abs(own.a - default.a) > 0.1  # its own ellipse, not the default's
    assert "roadster: a=" in capsys.readouterr().out
    assert not (GENERATED_DIR / "roadster.envelope.toml").exists()


@pytest.mark.slow
def test_recovery_policy_recovers_the_ellipse_and_flags_spins():
    config = load_vehicle(DEFAULT)
    coarse = RecoverySettings(spacing=0.15, horizon=4.0)
    report = check_recoverability(config, coarse)
    assert len(report.starts) > 30 and report.fraction_recovered == 1.0
    # a far bigger "ellipse" holds states that spin: the check must see them
    from dataclasses import replace

    from slipguard.vehicles.config import Ellipse

    big = replace(config, ellipse=Ellipse(0.3, 0.0, 0.3, 1.0))
    spins = check_recoverability(big, replace(coarse, spacing=0.3))
    assert 0 < len(spins.failures()) < len(spins.starts)
