"""The one-step ECBF filters' C closed form against Clarabel solving the same QP (the backup
filter's QP: tests/test_backup.py), and mirror symmetry of every fixed build."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import QP_RTOL, random_states
from numpy_model import NumpyModel
from slipguard import Status
from slipguard.reference import solve_clarabel

N_SAMPLES = 10_000


def _requests(rng, n):
    """Steer-rate [rad/s] and torque-rate [N m/s] requests, moderate to aggressive."""
    return np.column_stack([rng.uniform(-8.0, 8.0, n), rng.uniform(-4.0e4, 4.0e4, n)])


@pytest.fixture(scope="module")
def comparison(ecbf_filter):
    f = ecbf_filter
    rng = np.random.default_rng(10)
    X = random_states(rng, N_SAMPLES, f)
    U = _requests(rng, N_SAMPLES)
    u_c, info = f.step_batch(X, U)
    ref = np.array([np.append(*solve_clarabel(f, x, u)) for x, u in zip(X, U)])
    return f, X, U, u_c, info, ref


@pytest.mark.slow
def test_samples_cover_the_cases(comparison):
    f, X, U, u_c, info, ref = comparison
    model = NumpyModel(f.vehicle, f.ellipse, f.d_margin)
    tau_limit = model.v["mu"] * model.Fz_r * model.v["rw"]
    branches = np.array([model.branch(x)[:2] for x in X])
    assert np.all(info["status"] == Status.OK)
    assert 0.2 < info["active"].mean() < 0.8  # constraint active and inactive
    for axle in (0, 1):  # both tire branches on both axles, hundreds of each
        assert 500 < branches[:, axle].sum() < N_SAMPLES - 500
    near_limit = np.abs(np.abs(X[:, 4]) - tau_limit) < 0.05 * tau_limit
    assert near_limit.sum() >= 2000


@pytest.mark.slow
def test_closed_form_matches_clarabel(comparison):
    f, X, U, u_c, info, ref = comparison
    w = np.array([f.gains["w_delta"], f.gains["w_tau"], f.gains["w_eps"]])
    got = np.column_stack([u_c, info["slack"]])
    # The floor of each component: 1e-6 of that component's natural scale, 1/sqrt(w_i) in the
    # rescaled units the QP is solved in (see slipguard.reference), so a slack of 0 and an
    # input near 0 compare on absolute terms.
    floor = QP_RTOL * np.sqrt(w[0]) / np.sqrt(w)
    err = np.abs(got - ref)
    bad = err > QP_RTOL * np.abs(ref) + floor
    assert not bad.any(), (
        f"{bad.any(axis=1).sum()} of {len(X)} disagree; worst rows:\n"
        f"{np.column_stack([got, ref])[bad.any(axis=1)][:5]}")


def test_inactive_constraint_passes_request(comparison):
    f, X, U, u_c, info, ref = comparison
    inactive = info["active"] == 0
    if f.input_bounds is None:
        np.testing.assert_array_equal(u_c[inactive], U[inactive])  # exact: pass-through
    assert np.all(info["slack"][inactive] == 0.0)  # exact: pass-through


def test_mirror_symmetry(any_filter):
    """Flipping the signs of r, beta, delta (and delta_dot) mirrors the answer."""
    rng = np.random.default_rng(11)
    X = random_states(rng, 4000, any_filter)
    U = _requests(rng, 4000)
    M = np.array([-1.0, -1.0, 1.0, -1.0, 1.0])
    u, info = any_filter.step_batch(X, U)
    um, infom = any_filter.step_batch(X * M, U * [-1.0, 1.0])
    scale = np.abs(u).max(axis=0)
    np.testing.assert_allclose(um, u * [-1.0, 1.0], rtol=1e-9, atol=1e-12 * scale.max())
    np.testing.assert_allclose(infom["h"], info["h"], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(infom["active"], info["active"])


def test_polish_makes_a_weakly_held_box_edge_exact():
    """A box edge with almost no cost pulling on it: Clarabel's interior point stops inside
    it; the polish on Clarabel's active set lands on it exactly, and an inactive row stays
    inactive."""
    import clarabel
    from scipy import sparse

    from slipguard.reference import polish

    q = np.array([-1e-9, 0.3])  # unconstrained optimum y = (1e-9, -0.3)
    A = sparse.csc_matrix(np.array([[1.0, 0.0], [0.0, 1.0]]))  # y0 <= 0, y1 <= 1
    b = np.array([0.0, 1.0])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    problem = (sparse.identity(2, format="csc"), q, A, b,
               [clarabel.NonnegativeConeT(2)], settings)
    sol = clarabel.DefaultSolver(*problem).solve()
    y = polish(problem, np.asarray(sol.x), np.asarray(sol.z))
    assert y == pytest.approx([0.0, -0.3], abs=1e-12)  # the polished active set
    assert abs(sol.x[0]) > 0.0  # what the polish fixed
