"""The MPREl scheduled on speed and friction: the committed grid, its smooth fit, certificates.
The schedule is the one-step filter's (vehicles/marty-bounded.toml, generated/marty-bounded.
schedule.toml); the default vehicle file's look-ahead method schedules no ellipse."""
from __future__ import annotations

import functools
import math
from dataclasses import asdict

import casadi as ca
import numpy as np
import pytest

from slipguard.symbolic.schedule_file import load_schedule, render_schedule
from slipguard.symbolic.schedule_fit import grid_point, recover_point, settings_from
from slipguard.symbolic.schedule_form import (CERTIFIED, STATUS_OK, STATUS_OUT_OF_RANGE,
                                              STATUS_SPEED_HELD, mu_hi, schedule_status,
                                              scheduled_ellipse, scheduled_ellipse_sx,
                                              scheduled_function, v_lo_of)
from slipguard.vehicles.config import GENERATED_DIR, load_vehicle
from slipguard.vehicles.provenance import input_differences, schedule_inputs

from schedule_checks import FILE_RTOL, SCHEDULED, check_grid_points

# The schedule of the vehicle file whose filter is scheduled (SCHEDULED)
SCHEDULE = GENERATED_DIR / "marty-bounded.schedule.toml"

# Tolerances, named once.
RECOMPUTE_RTOL = 1e-6  # a recomputed grid fit against the committed one
FIXED_COEF_RTOL = 0.08  # scheduled (a, b, c)/d at (v_ref, mu) against the fixed fit
FIXED_AREA_RTOL = 0.06  # and its area (the scheduled one is smaller: shrink d + fit error)
SX_ATOL = 1e-12  # CasADi expressions against the numpy twin
FD_RTOL = 1e-5  # CasADi's d/dV, d/dmu against central differences

# The only CasADi operations the scheduled expressions may contain on the way from V (smooth,
# no branches); mu, a parameter never differentiated, is also clipped with fmin/fmax.
SMOOTH_OPS = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_ASSIGN, ca.OP_ADD, ca.OP_SUB,
              ca.OP_MUL, ca.OP_DIV, ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE, ca.OP_SQRT, ca.OP_EXP,
              ca.OP_TANH, ca.OP_INV}
MU_CLIP_OPS = {ca.OP_FMIN, ca.OP_FMAX}


@functools.cache
def data() -> dict:
    return load_schedule(SCHEDULE)


def _task(V, mu):
    _, curves, fit = settings_from(data())
    return (str(SCHEDULED), V, mu, asdict(curves), asdict(fit))


def test_committed_file_records_its_source_and_covers_the_range():
    d = data()
    config = load_vehicle(SCHEDULED)
    src = d["source"]
    assert src["casadi"] == ca.__version__ == "3.8.2"
    assert src["vehicle_file"] == "vehicles/marty-bounded.toml"
    # every input of the fit is recorded and is this vehicle file's (within INPUT_REL_TOL)
    assert input_differences(d["inputs"], schedule_inputs(config.vehicle, config.envelope)) == []
    speeds = sorted({p["V"] for p in d["point"]})
    mus = sorted({p["mu"] for p in d["point"]})
    assert speeds[0] <= 4.0 and speeds[-1] >= 14.0 and len(speeds) >= 6
    assert mus[0] <= 0.2 and mus[-1] >= 1.0 and len(mus) >= 6
    assert len(d["point"]) == len(speeds) * len(mus)
    rng = d["range"]
    assert (rng["v_lo"], rng["v_hi"], rng["mu_lo"], rng["mu_hi"]) == pytest.approx(
        (4.0, 14.0, 0.2, 1.0), rel=FILE_RTOL)
    assert rng["delta_max"] == pytest.approx(config.envelope.delta_max, rel=FILE_RTOL)
    assert rng["wheelbase"] == pytest.approx(config.vehicle.wheelbase, rel=FILE_RTOL)
    assert rng["g"] == pytest.approx(config.vehicle.g, rel=FILE_RTOL)
    assert 0 < d["fit"]["d"] <= 1.0
    assert render_schedule(d) == SCHEDULE.read_text()  # the file is what the writer writes


@pytest.mark.slow
@pytest.mark.parametrize("V, mu", [(7.0, 0.3), (12.0, 0.8), (7.0, 0.8)])
def test_recompute_grid_points(V, mu):
    committed = next(p for p in data()["point"] if p["V"] == V and p["mu"] == mu)
    got = grid_point(_task(V, mu))
    assert got["status"] == committed["status"]
    assert got["forward_exits"] == committed["forward_exits"]
    if committed["status"] == CERTIFIED:
        np.testing.assert_allclose([got[k] for k in "abc"], [committed[k] for k in "abc"],
                                   rtol=RECOMPUTE_RTOL)
    else:  # (7, 0.8): the forward curve is captured and the raw MPREl is a sliver
        assert got["area"] < 0.5 * committed["fit_area"]


def test_scheduled_matches_the_fixed_fit_at_the_vehicle_files_point():
    config = load_vehicle(SCHEDULED)
    V, mu = config.envelope.v_ref, config.vehicle.mu
    fixed = config.ellipse
    a, b, c, d = (float(v) for v in scheduled_ellipse(V, mu, data()))
    assert int(schedule_status(V, mu, data())) == STATUS_OK
    np.testing.assert_allclose([a / d, b / d, c / d],
                               [fixed.a / fixed.d, fixed.b / fixed.d, fixed.c / fixed.d],
                               rtol=FIXED_COEF_RTOL)
    area = math.pi * d / math.sqrt(a * c - b * b / 4)
    area_fixed = math.pi * fixed.d / math.sqrt(fixed.a * fixed.c - fixed.b**2 / 4)
    assert area_fixed * (1 - FIXED_AREA_RTOL) <= area <= area_fixed


@pytest.mark.slow
def test_certified_at_every_grid_point():
    d = data()
    check_grid_points(d, d["point"])
    assert d["accuracy"]["certificates_ok"]
    assert all(r["scale"] >= d["fit"]["d"] for r in d["check"] if r["forward_exits"])


@pytest.mark.slow
def test_held_ellipse_recovers_at_a_degenerate_point():
    """(7 m/s, mu 0.9): the construction fails; the ellipse of the held speed v_lo_of(0.9)
    recovers there."""
    V, mu = 7.0, 0.9
    assert v_lo_of(mu, data()) > 8.0  # the speed really is held up
    abcd = tuple(float(v) for v in scheduled_ellipse(V, mu, data()))
    rep = recover_point((str(SCHEDULED), V, mu, abcd, 0.2, 4.0))
    assert rep["starts"] > 30 and rep["recovered"] == 1.0  # exact: integer


def test_positive_definite_over_and_beyond_the_range():
    V, mu = np.meshgrid(np.linspace(0.5, 40.0, 160), np.linspace(0.0, 2.0, 101))
    a, b, c, d = scheduled_ellipse(V, mu, data())
    assert np.all(np.isfinite([a, b, c])) and np.all(a > 0) and np.all(c > 0)
    assert np.all(4 * a * c - b * b > 0) and np.all(d > 0)


def _ops_on_the_path_from(fn: ca.Function, name: str) -> set[int]:
    """CasADi operations of ``fn`` that depend (transitively) on its input ``name``."""
    tainted, ops = set(), set()
    for k in range(fn.n_instructions()):
        op, ins, outs = fn.instruction_id(k), fn.instruction_input(k), fn.instruction_output(k)
        if op == ca.OP_INPUT:
            if fn.name_in(ins[0]) == name:
                tainted.add(outs[0])
            continue
        if op in (ca.OP_CONST, ca.OP_OUTPUT):
            continue
        if any(i in tainted for i in ins):
            tainted.update(outs)
            ops.add(op)
    return ops


def test_sx_twin_matches_numpy_is_smooth_in_V_and_differentiates():
    d = data()
    f = scheduled_function(d)
    used = {f.instruction_id(k) for k in range(f.n_instructions())}
    assert used <= SMOOTH_OPS | MU_CLIP_OPS, used - SMOOTH_OPS - MU_CLIP_OPS
    assert _ops_on_the_path_from(f, "V") <= SMOOTH_OPS  # no kink anywhere in V
    V, mu = ca.SX.sym("V"), ca.SX.sym("mu")
    out = ca.vertcat(*scheduled_ellipse_sx(V, mu, d))
    jac = ca.Function("jac_ellipse", [V, mu], [ca.jacobian(out, ca.vertcat(V, mu))])
    hess = ca.Function("d2_ellipse", [V, mu], [ca.jacobian(ca.jacobian(out, V), V)])
    ev = ca.Function("ev_ellipse", [V, mu], [out])
    rng = np.random.default_rng(6)
    # random points, plus the edges of the speed holds where a kink would show: the range's
    # ends and the speed floor v_lo_of(mu) at friction where it is above v_lo
    pts = [(rng.uniform(3.0, 16.0), rng.uniform(0.21, 0.99)) for _ in range(30)]
    pts += [(4.0, 0.21), (14.0, 0.99), (float(v_lo_of(0.6, d)), 0.6),
            (float(v_lo_of(0.9, d)), 0.9), (float(v_lo_of(0.45, d)), 0.45)]
    for v, m in pts:
        np.testing.assert_allclose(np.array(ev(v, m)).ravel(),
                                   np.array(scheduled_ellipse(v, m, d), float), atol=SX_ATOL)
        J = np.array(jac(v, m))
        hv, hm = 1e-6, 1e-7
        fd = np.column_stack([
            (np.array(ev(v + hv, m)) - np.array(ev(v - hv, m))).ravel() / (2 * hv),
            (np.array(ev(v, m + hm)) - np.array(ev(v, m - hm))).ravel() / (2 * hm)])
        np.testing.assert_allclose(J, fd, rtol=FD_RTOL, atol=1e-6)
        # second derivative in V (L_f^2 h needs it), against differences of the first
        fd2 = (np.array(jac(v + hv, m))[:, 0] - np.array(jac(v - hv, m))[:, 0]) / (2 * hv)
        np.testing.assert_allclose(np.array(hess(v, m)).ravel(), fd2, rtol=1e-4, atol=1e-4)


def test_status_codes():
    d = data()
    assert int(schedule_status(7.0, 0.3, d)) == STATUS_OK
    assert int(schedule_status(12.0, 1.0, d)) == STATUS_OK
    assert int(schedule_status(7.0, 0.9, d)) == STATUS_SPEED_HELD
    assert int(schedule_status(4.0, 0.3, d)) == STATUS_SPEED_HELD
    for V, mu in [(3.0, 0.3), (15.0, 0.3), (7.0, 0.1), (10.0, 1.1)]:
        assert int(schedule_status(V, mu, d)) == STATUS_OUT_OF_RANGE
    # the speed is held where the construction fails: mu_hi grows with V^2 and reaches the
    # range top; v_lo_of is its inverse
    assert 0.55 < float(mu_hi(7.0, d)) < 0.609  # the measured capture threshold at 7 m/s
    assert float(mu_hi(10.0, d)) == 1.0  # exact: pass-through
    assert float(v_lo_of(float(mu_hi(7.0, d)), d)) == pytest.approx(7.0, rel=1e-12)
    # below the floor the ellipse no longer changes with V; mu outside the range is clipped
    floor = float(v_lo_of(0.8, d))
    e1, e2 = scheduled_ellipse(floor - 2.0, 0.8, d), scheduled_ellipse(floor - 1.0, 0.8, d)
    np.testing.assert_allclose(np.array(e1, float), np.array(e2, float), rtol=1e-3)
    np.testing.assert_array_equal(np.array(scheduled_ellipse(10.0, 1.3, d), float),  # exact: same-machine
                                  np.array(scheduled_ellipse(10.0, 1.0, d), float))
