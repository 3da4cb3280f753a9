"""L_f h, L_f^2 h, L_gL_f h of the one-step ECBF filters (h the ellipse's) from the compiled C
against an independent numpy model; f(x) of every fixed build against it. (The default vehicle
file's look-ahead filter has h_b, a rollout's barrier, instead: tests/test_backup.py.)"""
from __future__ import annotations

import numpy as np
from conftest import FD_RTOL, random_states
from numpy_model import NumpyModel

from slipguard.symbolic.spec import build_spec
from slipguard.vehicles.config import BOUNDED_VEHICLE, load_vehicle

KINK_CLEARANCE = 1e-4  # skip states this close [rad] to a tire kink: FD would straddle it


def _fd_checks(f, n=1500, seed=1):
    model = NumpyModel(f.vehicle, f.ellipse, f.d_margin)
    rng = np.random.default_rng(seed)
    X = random_states(rng, n, f)
    tau_limit = model.v["mu"] * model.Fz_r * model.v["rw"]
    rows, branches = [], set()
    for x in X:
        front, rear, clearance = model.branch(x)
        if clearance < KINK_CLEARANCE or abs(abs(x[4]) - tau_limit) < 1e-2:
            continue
        branches.add((bool(front), bool(rear)))
        h, lfh, lf2h, lglfh = f.terms(x)
        fx = model.f(x)
        eps = 1e-6 / max(1.0, np.linalg.norm(fx))
        fd_lf2h = (model.lfh(x + eps * fx) - model.lfh(x - eps * fx)) / (2 * eps)
        fd_lglfh = []
        for j, step in ((3, 1e-7), (4, 1e-3)):  # steer [rad], torque [N m]
            e = np.zeros(5)
            e[j] = step
            fd_lglfh.append((model.lfh(x + e) - model.lfh(x - e)) / (2 * step))
        rows.append((h, model.h(x), lfh, model.lfh(x), lf2h, fd_lf2h, *lglfh, *fd_lglfh))
    return np.array(rows), branches


def _close(got, want, scale):
    return np.abs(got - want) <= FD_RTOL * np.abs(want) + FD_RTOL * scale


def test_lie_derivatives_match_finite_differences(ecbf_filter):
    rows, branches = _fd_checks(ecbf_filter)
    assert len(rows) >= 1000
    # both tire branches on both axles, in every combination
    assert branches == {(False, False), (False, True), (True, False), (True, True)}
    h, h_np, lfh, lfh_np, lf2h, lf2h_fd, lg_d, lg_t, lg_d_fd, lg_t_fd = rows.T
    np.testing.assert_allclose(h, h_np, rtol=1e-12, atol=1e-12)
    assert np.all(_close(lfh, lfh_np, 1e-3 * np.abs(lfh_np).max()))
    assert np.all(_close(lf2h, lf2h_fd, 1e-3 * np.abs(lf2h_fd).max()))
    assert np.all(_close(lg_d, lg_d_fd, 1e-3 * np.abs(lg_d_fd).max()))
    assert np.all(_close(lg_t, lg_t_fd, 1e-3 * np.abs(lg_t_fd).max()))


def test_dynamics_match_numpy_model(any_filter):
    model = NumpyModel(any_filter.vehicle, any_filter.ellipse, any_filter.d_margin)
    X = random_states(np.random.default_rng(2), 1000, any_filter)
    for x in X:
        np.testing.assert_allclose(any_filter.dynamics(x), model.f(x), rtol=1e-10, atol=1e-9)


def test_lgh_is_identically_zero():
    """h depends on r and beta only, g acts on delta and tau: L_g h is structurally zero."""
    from slipguard.symbolic.barrier import ellipse_barrier, lie_terms
    from slipguard.symbolic.model import drift_dynamics, input_matrix, state_symbol

    config = load_vehicle(BOUNDED_VEHICLE)  # the one-step filter's ellipse barrier
    x = state_symbol()
    lie = lie_terms(ellipse_barrier(x, config.ellipse), x, drift_dynamics(x, config.vehicle),
                    input_matrix())
    assert lie.lgh.shape == (1, 2) and lie.lgh.nnz() == 0
    assert lie.lglfh.nnz() == 2  # while L_gL_f h is not: relative degree 2
    spec = build_spec(config)
    for x0 in np.random.default_rng(3).uniform(-1, 1, (200, 5)) + [0, 0, 7, 0, 0]:
        assert np.all(np.asarray(spec.lgh(x0)) == 0.0)  # exact: structural-zero
