"""``studies.law_alternatives``: the measured alternatives to the default's law are what they
say. The projection is the exact nearest box input meeting the rate condition (against
Clarabel's solve of the same QP and a dense search), and the shaped law with the default's
knots is the C filter's own law, output for output."""
import clarabel
import numpy as np
import pytest
from scipy import sparse

from conftest import random_states
from slipguard import SafetyFilter, Status
from slipguard.reference import qp_data
from studies.law_alternatives import SHAPES, Shaped, project


def _clarabel(u0, g, c0, w, lo, hi):
    """min sum w_i (u_i - u0_i)^2 / 2 s.t. g . u >= -c0, lo <= u <= hi, by Clarabel, in the
    scaled input s = W^1/2 u (the weights span 6 decades, which Clarabel's tolerances feel)."""
    k = np.sqrt(w)
    P = sparse.csc_matrix(np.eye(2))
    A = sparse.csc_matrix(np.vstack([-g / k, np.eye(2), -np.eye(2)]))
    b = np.concatenate([[c0], k * hi, -k * lo])
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-10
    sol = clarabel.DefaultSolver(P, -k * u0, A, b, [clarabel.NonnegativeConeT(5)], s).solve()
    return np.array(sol.x) / k, str(sol.status)


def test_projection_is_the_nearest_box_input_meeting_the_condition():
    rng = np.random.default_rng(5)
    w = np.array([1.0, 5.0e-7])
    checked = {"moved": 0, "infeasible": 0, "kept": 0}
    for _ in range(400):
        lo = np.array([rng.uniform(-300, -1), rng.uniform(-1e5, -10)])
        hi = np.array([rng.uniform(1, 300), rng.uniform(10, 1e5)])
        u0 = rng.uniform(lo, hi)
        g = rng.normal(size=2) * [rng.uniform(0.001, 1.0), rng.uniform(1e-6, 1e-3)]
        c0 = rng.normal() * rng.choice([5.0, 300.0])  # met, moved onto it, or out of reach
        u = project(u0, g, c0, w, lo, hi)
        best = c0 + g @ np.where(g > 0, hi, lo)
        if best < 0.0:
            assert u is None
            checked["infeasible"] += 1
            continue
        assert np.all(u >= lo) and np.all(u <= hi)
        assert c0 + g @ u >= -1e-9 * (1 + abs(c0))
        if c0 + g @ u0 >= 0:
            assert np.array_equal(u, u0)  # exact: pass-through
            checked["kept"] += 1
            continue
        ref, status = _clarabel(u0, g, c0, w, lo, hi)
        assert status == "Solved"
        cost = lambda v: float(w @ (v - u0) ** 2)  # noqa: E731
        assert cost(u) <= cost(ref) * (1 + 1e-6) + 1e-9, (u, ref)
        assert np.all(np.abs(u - ref) <= 1e-6 * (hi - lo) + 1e-5 * np.abs(ref)), (u, ref)
        checked["moved"] += 1
    assert min(checked.values()) > 30, checked


def test_shaped_law_with_the_default_knots_is_the_c_law():
    f = SafetyFilter()
    s = Shaped(f, SHAPES["default"])
    knots = ((f.backup["blend_start"], 0.0), (f.backup["blend_end"], 1.0))
    assert SHAPES["default"] == knots  # exact: parsed
    rng = np.random.default_rng(8)
    X = random_states(rng, 400, f)
    U = np.column_stack([rng.uniform(-8, 8, len(X)), rng.uniform(-4e4, 4e4, len(X))])
    blending = 0
    for x, ud in zip(X, U):
        u, info = f.step(x, ud)
        if info.status != Status.OK:
            continue
        v, mine = s.step(x, ud)
        lo, hi = qp_data(f, x, ud)[4:]
        # the same segment, lambda from the same h_b: equal to rounding over the segment
        assert np.all(np.abs(v - u) <= 1e-12 * (hi - lo)), (x, ud, v, u)
        assert mine.blend == pytest.approx(info.blend, abs=1e-12)
        assert (mine.recovery, bool(mine.active)) == (info.recovery, bool(info.active))  # exact: integer
        blending += 0.0 < info.blend < 1.0
    assert blending > 20
