"""The reference: the same QP as the C closed form, solved by Clarabel (an interior-point solver).

Rescaling: the weights span ten decades (w_tau ~ 1e-6 against w_eps ~ 1e4), which would leave
Clarabel with an ill-conditioned P; a request far outside the input box made it oscillate until
MaxIterations; and a large constant cost (a far-clipped request) swamps its relative gap
tolerance. So Clarabel solves for the weighted deviation from the box-clipped request c,
y_i = sqrt(w_i) (z_i - c_i) / S: P = I, q = sqrt(w) (c - z_des) / S, the barrier row divided by
its 2-norm, the box shifted by c, every right-hand side divided by the largest of them, S.
The answer is mapped back with z_i = c_i + S y_i / sqrt(w_i).
"""
from __future__ import annotations

import clarabel
import numpy as np
from scipy import sparse

TOLERANCE = 1e-13  # Clarabel gap and feasibility tolerances, tight enough for a 1e-6 comparison


def default_settings() -> clarabel.DefaultSettings:
    """Clarabel's settings as a user gets them (``clarabel.DefaultSettings()``, gap and
    feasibility tolerances 1e-8), only quiet: what ``slipguard.bench`` times as "defaults"."""
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    return settings


def reference_settings() -> clarabel.DefaultSettings:
    """The reference's settings: the defaults with the gap and feasibility tolerances at
    ``TOLERANCE`` (five decades tighter)."""
    settings = default_settings()
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = TOLERANCE
    return settings


def qp_data(f, x, u_des, mu=None):
    """(A (3,), b, weights (3,), z_des (3,), lo (2,), hi (2,)) of the filter's QP at x (and at
    the friction estimate mu, for a scheduled filter)."""
    h, lfh, lf2h, lglfh = f.terms(x) if mu is None else f.terms(x, mu)
    g = f.gains
    A = np.array([lglfh[0], lglfh[1], 1.0])
    b = lf2h + g["alpha0"] * g["alpha1"] * h + (g["alpha0"] + g["alpha1"]) * lfh
    if f.variant == "backup":  # h = h_b, relative degree one: L_f h_b + alpha h_b (lf2h = 0)
        b = lfh + f.backup["alpha"] * h
    w = np.array([g["w_delta"], g["w_tau"], g["w_eps"]])
    zd = np.array([u_des[0], u_des[1], 0.0])
    lo, hi = np.full(2, -np.inf), np.full(2, np.inf)
    bounds = f.input_bounds
    if bounds is not None:
        delta, tau, dt = x[3], x[4], f.dt
        tau_hi = bounds["tau_hi"]
        if bounds.get("tau_per_mu") is not None:  # scheduled: the friction limit at mu
            rng = f.schedule_range
            tau_hi = bounds["tau_per_mu"] * (rng["mu_lo"] if not np.isfinite(mu)
                                             else np.clip(mu, rng["mu_lo"], rng["mu_hi"]))
        lo = np.array([(-bounds["delta_max"] - delta) / dt, (bounds["tau_lo"] - tau) / dt])
        hi = np.array([(bounds["delta_max"] - delta) / dt, (tau_hi - tau) / dt])
    return A, b, w, zd, lo, hi


def clarabel_problem(f, x, u_des, mu=None, settings=None):
    """The rescaled QP at (x, u_des) as Clarabel's (P, q, A, b, cones, settings), and the map
    ``back(y) -> (u, slack)`` of its solution to the filter's units. settings: Clarabel's
    settings object (default: a fresh ``reference_settings()``)."""
    A, b, w, zd, lo, hi = qp_data(f, np.asarray(x, float), np.asarray(u_des, float), mu)
    s = np.sqrt(w)
    c = np.append(np.clip(zd[:2], lo, hi), 0.0)  # the request, clipped into the box
    row = A / s
    norm = np.linalg.norm(row)
    rows = [-row / norm]  # A z + b >= 0  <=>  -(A/s) y <= (A c + b)
    rhs = [(A @ c + b) / norm]
    for i in range(2):  # box rows y_i <= s_i (hi_i - c_i), -y_i <= -s_i (lo_i - c_i)
        unit = np.zeros(3)
        unit[i] = 1.0
        if np.isfinite(hi[i]):
            rows.append(unit)
            rhs.append(s[i] * (hi[i] - c[i]))
        if np.isfinite(lo[i]):
            rows.append(-unit)
            rhs.append(-s[i] * (lo[i] - c[i]))
    rhs = np.array(rhs)
    scale = max(1e-300, float(np.abs(rhs).max()))
    P = sparse.identity(3, format="csc")
    q = s * (c - zd) / scale
    Acon = sparse.csc_matrix(np.array(rows))
    rhs = rhs / scale
    settings = reference_settings() if settings is None else settings
    cones = [clarabel.NonnegativeConeT(len(rows))]

    def back(y):
        z = c + scale * np.asarray(y) / s
        return z[:2].copy(), float(z[2])

    return (P, q, Acon, rhs, cones, settings), back


def solve_clarabel(f, x, u_des, mu=None) -> tuple[np.ndarray, float]:
    """Solve the filter's QP at (x, u_des) with Clarabel (mu: a scheduled filter's friction
    estimate). Returns (u (2,), slack)."""
    problem, back = clarabel_problem(f, x, u_des, mu)
    sol = clarabel.DefaultSolver(*problem).solve()
    if str(sol.status) != "Solved":
        raise RuntimeError(f"Clarabel: {sol.status}")
    return back(polish(problem, np.asarray(sol.x), np.asarray(sol.z)))


def solve_clarabel_default(f, x, u_des, mu=None) -> tuple[np.ndarray, float, str, int]:
    """The same QP solved by Clarabel at its default settings and taken as it comes (no polish):
    what a user would get. Returns (u (2,), slack, Clarabel's status, its iterations); not the
    reference (see ``solve_clarabel``)."""
    problem, back = clarabel_problem(f, x, u_des, mu, default_settings())
    sol = clarabel.DefaultSolver(*problem).solve()
    u, slack = back(np.asarray(sol.x))
    return u, slack, str(sol.status), int(sol.iterations)


def polish(problem, y: np.ndarray, dual: np.ndarray) -> np.ndarray:
    """Clarabel's answer made exact on its own active set (as OSQP's polish does).

    An interior-point solver stops at a complementarity gap; where an active row's multiplier
    is tiny (a box edge with almost no cost pulling on it) the primal point then sits visibly
    inside the box (seen: 0.02 N m/s of torque rate, 1.8e-6 relative). The rows whose
    multiplier exceeds their slack are taken as active and the equality-constrained QP
    min 1/2 |y|^2 + q.y, A_act y = b_act is solved by its KKT system; the result is kept only if
    it is feasible and its multipliers are non-negative, else Clarabel's answer stands."""
    P, q, A, b, _, _ = problem
    A = A.toarray()
    slack = b - A @ y
    active = dual > np.maximum(slack, 0.0)
    if not active.any():
        polished, multipliers = -q, np.zeros(0)
    else:
        Aa = A[active]
        try:
            nu = np.linalg.solve(Aa @ Aa.T, b[active] + Aa @ q)
        except np.linalg.LinAlgError:
            return y
        polished, multipliers = -q + Aa.T @ nu, -nu  # y + q + Aa^T lambda = 0: lambda = -nu
    tol = 1e-12 * max(1.0, float(np.abs(b).max()))
    if np.all(A @ polished <= b + tol) and np.all(multipliers >= -tol):
        return polished
    return y
