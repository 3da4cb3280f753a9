"""The reference: the same QP as the C closed form, solved by Clarabel (an interior-point solver).

Rescaling: the weights span many decades (w_tau ~ 1e-6 against w_delta ~ 1), which would leave
Clarabel with an ill-conditioned P. We substitute y_i = sqrt(w_i) z_i, so P = I and
q = -sqrt(w) * z_des, and divide the barrier row by its 2-norm, so every constraint row has unit
scale; the answer is mapped back with z_i = y_i / sqrt(w_i).
"""
from __future__ import annotations

import clarabel
import numpy as np
from scipy import sparse

TOLERANCE = 1e-12  # Clarabel's gap and feasibility tolerances


def qp_data(f, x, u_des):
    """(A (3,), b, weights (3,), z_des (3,), lo (2,), hi (2,)) of the filter's QP at x."""
    h, lfh, lf2h, lglfh = f.terms(x)
    g = f.gains
    A = np.array([lglfh[0], lglfh[1], 1.0])
    b = lf2h + g["alpha0"] * g["alpha1"] * h + (g["alpha0"] + g["alpha1"]) * lfh
    w = np.array([g["w_delta"], g["w_tau"], g["w_eps"]])
    zd = np.array([u_des[0], u_des[1], 0.0])
    lo, hi = np.full(2, -np.inf), np.full(2, np.inf)
    bounds = f.input_bounds
    if bounds is not None:
        delta, tau, dt = x[3], x[4], f.dt
        lo = np.array([(-bounds["delta_max"] - delta) / dt, (bounds["tau_lo"] - tau) / dt])
        hi = np.array([(bounds["delta_max"] - delta) / dt, (bounds["tau_hi"] - tau) / dt])
    return A, b, w, zd, lo, hi


def solve_clarabel(f, x, u_des) -> tuple[np.ndarray, float]:
    """Solve the filter's QP at (x, u_des) with Clarabel. Returns (u (2,), slack)."""
    A, b, w, zd, lo, hi = qp_data(f, np.asarray(x, float), np.asarray(u_des, float))
    s = np.sqrt(w)
    row = A / s
    norm = np.linalg.norm(row)
    rows = [-row / norm]
    rhs = [b / norm]
    for i in range(2):  # box rows y_i <= s_i hi_i and -y_i <= -s_i lo_i, where finite
        unit = np.zeros(3)
        unit[i] = 1.0
        if np.isfinite(hi[i]):
            rows.append(unit)
            rhs.append(s[i] * hi[i])
        if np.isfinite(lo[i]):
            rows.append(-unit)
            rhs.append(-s[i] * lo[i])
    P = sparse.identity(3, format="csc")
    q = -s * zd
    Acon = sparse.csc_matrix(np.array(rows))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = TOLERANCE
    settings.tol_ktratio = 1e-10
    solver = clarabel.DefaultSolver(P, q, Acon, np.array(rhs), [clarabel.NonnegativeConeT(len(rows))],
                                    settings)
    sol = solver.solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        raise RuntimeError(f"Clarabel: {sol.status}")
    z = np.asarray(sol.x) / s
    return z[:2].copy(), float(z[2])
