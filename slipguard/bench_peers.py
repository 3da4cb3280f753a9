"""``python -m slipguard.bench_peers`` (``make bench-peers``): slipguard beside its peers, one run.

The same filter problem on the same states (``bench.bench_states``), timed in one run with the
lines interleaved in a shuffled order each round (``bench``'s machinery):

- slipguard's C step (C loop) and ``f.step`` (Python): terms and QP;
- Clarabel (default settings), OSQP (default settings) and DAQP (default settings), each
  solving the shipped one-step filter's QP (``codegen/templates/qp_bounded.c.in``) built from the
  filter's own terms (``f.terms``: h, L_f h, L_f^2 h, L_gL_f h), the same box and weights, in the
  rescaled form of ``reference.clarabel_problem`` (the same matrices for all three): QP only,
  setup + solve per call, the matrices built beforehand;
- CBFpy: the same ECBF written as a CBFpy user writes it, the model and barrier in JAX
  (``MartyECBF``), CBFpy's autodiff for the Lie derivatives and its QP backend (qpax): terms
  and QP, one jitted ``safety_filter`` call per state.

Then the agreement of every answer with the shipped filter's (the C step's) per input.

How CBFpy's problem is made the same as the filter's (the state-dependent box as four
relative-degree-1 barriers, the slack as a third input through a dummy state, the QP hard) and
how its natural L1-relaxed form differs: docs/benchmark.md, "How CBFpy's problem is made the
same".
"""
from __future__ import annotations

import os

# CBFpy's README on a CPU: double precision and a single thread (it warns when these are unset).
os.environ.setdefault("JAX_ENABLE_X64", "1")
os.environ.setdefault("JAX_PLATFORMS", "cpu")
os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from importlib.metadata import version  # noqa: E402

import cbfpy  # noqa: E402
import clarabel  # noqa: E402
import daqp  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import osqp  # noqa: E402
import qpax  # noqa: E402
from scipy import sparse  # noqa: E402

from .bench import (CLoop, _say, _shown, bench_states, clarabel_round,  # noqa: E402
                    python_step_round)
from .bindings.filter import SafetyFilter  # noqa: E402
from .reference import clarabel_problem, default_settings  # noqa: E402

jax.config.update("jax_enable_x64", True)

C_STEP = "slipguard C step (C loop)"
PY_STEP = "slipguard f.step (Python)"
CLARABEL = "Clarabel, default settings"
OSQP = "OSQP, default settings"
OSQP_UPDATED = "OSQP, update + solve"
DAQP = "DAQP, default settings"
CBFPY = "CBFpy (qpax), same QP"
CBFPY_L1 = "CBFpy (qpax), L1-relaxed"
DAQP_INF = 1e30


# --- the filter's model and barrier in JAX, as a CBFpy user writes them (symbolic/model.py) ---

def lateral_force(alpha, fy_max, C):
    """The cubic-then-flat tire of symbolic/model.py's lateral_force."""
    t = jnp.tan(alpha)
    grip = -C * t + C**2 / (3.0 * fy_max) * jnp.abs(t) * t - C**3 / (27.0 * fy_max**2) * t**3
    slide = -fy_max * jnp.sign(alpha)
    in_grip = (jnp.abs(alpha) < jnp.pi / 2) & (jnp.abs(t) < 3.0 * fy_max / C)
    return jnp.where(in_grip, grip, slide)


def drift_dynamics(x, p):
    """(r_dot, beta_dot, V_dot) of symbolic/model.py's drift_dynamics; p the vehicle dict."""
    r, beta, V, delta, tau = x[0], x[1], x[2], x[3], x[4]
    L = p["lf"] + p["lr"]
    fz_f, fz_r = p["m"] * p["g"] * p["lr"] / L, p["m"] * p["g"] * p["lf"] / L
    mu = p["mu"]
    alpha_f = jnp.arctan2(V * jnp.sin(beta) + p["lf"] * r, V * jnp.cos(beta)) - delta
    alpha_r = jnp.arctan2(V * jnp.sin(beta) - p["lr"] * r, V * jnp.cos(beta))
    fx_r = jnp.clip(tau / p["rw"], -mu * fz_r, mu * fz_r)
    fy_f = lateral_force(alpha_f, mu * fz_f, p["Cf"])
    fy_r = lateral_force(alpha_r, jnp.sqrt((mu * fz_r) ** 2 - p["gamma"] * fx_r**2), p["Cr"])
    r_dot = (p["lf"] * fy_f * jnp.cos(delta) - p["lr"] * fy_r) / p["Iz"]
    beta_dot = (fy_f * jnp.cos(delta - beta) - fx_r * jnp.sin(beta)
                + fy_r * jnp.cos(beta)) / (p["m"] * V) - r
    V_dot = (-fy_f * jnp.sin(delta - beta) + fx_r * jnp.cos(beta) + fy_r * jnp.sin(beta)) / p["m"]
    return r_dot, beta_dot, V_dot


class MartyECBF(cbfpy.CBFConfig):
    """The shipped one-step filter as a CBFpy config.

    exact=True: state [r, beta, V, delta, tau, zeta], input [delta_dot, tau_dot, eps]: the slack
    eps enters the ECBF row (only) through the dummy state zeta (always 0), cost
    1/2 sum w_i (z_i - z_des,i)^2, hard QP: the filter's QP exactly.
    exact=False: state [r, beta, V, delta, tau], input [delta_dot, tau_dot], the same weights
    on the inputs, CBFpy's default elastic L1 relaxation instead of the slack.
    In both, the box is four relative-degree-1 barriers with alpha = 1/dt (exactly the box)."""

    def __init__(self, f: SafetyFilter, exact: bool = True, solver_tol: float = 1e-3):
        self.p = {k: float(v) for k, v in f.vehicle.items() if k not in ("name",)}
        e, g = f.ellipse, f.gains
        self.ell = (e["a"], e["b"], e["c"], e["d"] - f.d_margin)
        self.alpha0, self.alpha1 = g["alpha0"], g["alpha1"]
        bounds = f.input_bounds
        self.box = (bounds["delta_max"], bounds["tau_lo"], bounds["tau_hi"])
        self.dt = f.dt
        self.exact = exact
        nu = 3 if exact else 2
        self.w = jnp.array([g["w_delta"], g["w_tau"], g["w_eps"]][:nu])
        super().__init__(n=nu + 3 if exact else 5, m=nu, relax_qp=not exact,
                         solver_tol=solver_tol)

    def f(self, z):
        r_dot, beta_dot, V_dot = drift_dynamics(z, self.p)
        return jnp.concatenate([jnp.stack([r_dot, beta_dot, V_dot]), jnp.zeros(self.n - 3)])

    def g(self, z):
        return jnp.eye(self.n, self.m, k=-3)  # the inputs integrate into delta, tau (and zeta)

    def h_2(self, z):
        a, b, c, d = self.ell
        r, beta = z[0], z[1]
        h = d - (a * beta**2 + b * beta * r + c * r**2)
        if self.exact:
            h = h + z[5] / self.alpha1  # zeta: d/du_eps of (L_f h + alpha1 h) is 1
        return jnp.array([h])

    def h_1(self, z):
        dmax, tau_lo, tau_hi = self.box
        return jnp.array([dmax - z[3], z[3] + dmax, tau_hi - z[4], z[4] - tau_lo])

    def alpha(self, h):
        return jnp.array([1.0 / self.dt] * 4 + [self.alpha0]) * h

    def alpha_2(self, h_2):
        return self.alpha1 * h_2

    def P(self, z, u_des):
        return jnp.diag(self.w)

    def q(self, z, u_des):
        return -self.w * u_des


def cbfpy_filter(f: SafetyFilter, exact: bool = True, solver_tol: float = 1e-3):
    """``call(x, u_des) -> (u (2,), slack)``: one jitted CBFpy ``safety_filter`` call, its
    answer brought back as numpy (what a caller then uses)."""
    cbf = cbfpy.CBF.from_config(MartyECBF(f, exact, solver_tol))
    zero = np.zeros(1)

    if exact:
        def call(x, u_des):
            out = np.asarray(cbf.safety_filter(np.concatenate([x, zero]),
                                               np.concatenate([u_des, zero])))
            return out[:2], float(out[2])
    else:
        def call(x, u_des):
            return np.asarray(cbf.safety_filter(x, u_des)), 0.0
    return call


# --- the solvers on the same rescaled QP ---

def osqp_solve(problem):
    """One OSQP setup + solve of a ``clarabel_problem`` (P, q, A, b): A y <= b."""
    P, q, A, b = problem[:4]
    solver = osqp.OSQP()
    solver.setup(P, q, A, np.full(len(b), -np.inf), b, verbose=False)
    return solver.solve().x


class OsqpUpdated:
    """One OSQP solver set up once (A with a full pattern) and then, per call, ``update`` (q, A's
    values, upper bounds) + ``solve``, warm-started from the previous state: OSQP used as in a
    control loop."""

    def __init__(self, problem):
        P, q, A, b = problem[:4]
        pattern = sparse.csc_matrix(np.ones(A.shape))
        pattern.data = A.toarray().flatten(order="F")
        self.shape = A.shape
        self.solver = osqp.OSQP()
        self.solver.setup(P, q, pattern, np.full(len(b), -np.inf), b, verbose=False)

    def __call__(self, item):
        q, ax, b = item
        self.solver.update(q=q, Ax=ax, u=b)
        return self.solver.solve().x

    def item(self, problem):
        _, q, A, b = problem[:4]
        if A.shape != self.shape:
            raise ValueError(f"OSQP was set up for {self.shape} constraints, not {A.shape}")
        return q, A.toarray().flatten(order="F"), b


def daqp_problem(problem):
    """DAQP's dense arrays of a ``clarabel_problem``."""
    P, q, A, b = problem[:4]
    return (np.ascontiguousarray(P.toarray()), np.ascontiguousarray(q),
            np.ascontiguousarray(A.toarray()), np.ascontiguousarray(b),
            np.full(len(b), -DAQP_INF), np.zeros(len(b), dtype=np.int32))


def daqp_solve(dense):
    return daqp.solve(*dense)[0]


def _round(solve, items, warm: int = 20) -> float:
    """ns per call of ``solve`` over all items (after a short untimed warm-up)."""
    for item in items[:warm]:
        solve(item)
    t0 = time.perf_counter_ns()
    for item in items:
        solve(item)
    return (time.perf_counter_ns() - t0) / len(items)


def _rows_round(call, rows, warm: int = 20) -> float:
    for x, u in rows[:warm]:
        call(x, u)
    t0 = time.perf_counter_ns()
    for x, u in rows:
        call(x, u)
    return (time.perf_counter_ns() - t0) / len(rows)


def peers(f: SafetyFilter, X, U):
    """Each peer's call and its inputs, prepared untimed: name -> (timing round, answers)."""
    problems = [clarabel_problem(f, x, u, settings=default_settings()) for x, u in zip(X, U)]
    clarabel_in = [p for p, _ in problems]
    dense = [daqp_problem(p) for p in clarabel_in]
    backs = [back for _, back in problems]
    rows = list(zip(X, U))
    exact, relaxed = cbfpy_filter(f, True), cbfpy_filter(f, False)
    osqp_timed, osqp_answers = OsqpUpdated(clarabel_in[0]), OsqpUpdated(clarabel_in[0])
    updates = [osqp_timed.item(p) for p in clarabel_in]

    def answers_qp(solve, items):
        return lambda: np.array([np.append(*back(solve(it))) for it, back in zip(items, backs)])

    def answers_rows(call):
        return lambda: np.array([np.append(*call(x, u)) for x, u in rows])

    clarabel_x = lambda p: np.asarray(clarabel.DefaultSolver(*p).solve().x)  # noqa: E731
    return {
        CLARABEL: (lambda: clarabel_round(clarabel_in), answers_qp(clarabel_x, clarabel_in)),
        OSQP: (lambda: _round(osqp_solve, clarabel_in), answers_qp(osqp_solve, clarabel_in)),
        OSQP_UPDATED: (lambda: _round(osqp_timed, updates), answers_qp(osqp_answers, updates)),
        DAQP: (lambda: _round(daqp_solve, dense), answers_qp(daqp_solve, dense)),
        CBFPY: (lambda: _rows_round(exact, rows), answers_rows(exact)),
        CBFPY_L1: (lambda: _rows_round(relaxed, rows), answers_rows(relaxed)),
    }


def qpax_converged(f: SafetyFilter, X, U) -> tuple[np.ndarray, np.ndarray]:
    """qpax's own (converged, iterations) on CBFpy's exact QP per state (``safety_filter``
    returns the last iterate either way): the same qp_data, solved again with its flags."""
    cbf = cbfpy.CBF.from_config(cfg := MartyECBF(f, True))

    @jax.jit
    def flag(z, u):
        P, q, A, b, G, h = cbf.qp_data(z, u)
        return qpax.solve_qp(P, q, A, b, G, h, solver_tol=cfg.solver_tol)[4:]

    zero = np.zeros(1)
    out = np.array([[int(v) for v in flag(np.concatenate([x, zero]), np.concatenate([u, zero]))]
                    for x, u in zip(X, U)])
    return out[:, 0].astype(bool), out[:, 1]


def cbfpy_terms_error(f: SafetyFilter, X) -> tuple[float, float]:
    """Max over the states of |CBFpy's - the filter's| / (|the filter's| + 1) for the ECBF row's
    A = L_gL_f h and b = L_f^2 h + p0 h + p1 L_f h (CBFpy's from its JAX autodiff)."""
    cbf = cbfpy.CBF.from_config(MartyECBF(f, True))
    row = jax.jit(lambda z: (-cbf.G_qp(z, jnp.zeros(3))[4, :2], cbf.h_qp(z, jnp.zeros(3))[4]))
    g = f.gains
    err_a = err_b = 0.0
    for x in X:
        a_j, b_j = (np.asarray(v) for v in row(np.append(x, 0.0)))
        h, lfh, lf2h, lglfh = f.terms(x)
        b = lf2h + g["alpha0"] * g["alpha1"] * h + (g["alpha0"] + g["alpha1"]) * lfh
        err_a = max(err_a, float(np.max(np.abs(a_j - lglfh) / (np.abs(lglfh) + 1.0))))
        err_b = max(err_b, abs(float(b_j) - b) / (abs(b) + 1.0))
    return err_a, err_b


def _times(r: float) -> str:
    return f"{r:.{0 if r >= 100 else (1 if r >= 10 else 2)}f}x"


def run(n: int = 2000, rounds: int = 31, c_passes: int = 10, seed: int = 7) -> dict:
    """Time every line on the same states, print the tables; returns the medians in ns and the
    agreement rows."""
    f = SafetyFilter.bounded()  # the one-step filter (the default vehicle file's is the backup)
    if f.variant != "bounded":
        raise RuntimeError("the peers are written for the one-step filter (variant 'bounded'), "
                           f"not {f.variant!r}")
    X, U = bench_states(f, n, seed)
    u_c, info = f.step_batch(X, U)
    shipped = np.column_stack([u_c, info["slack"]])
    active = info["active"] == 1
    t_start = t_setup = time.perf_counter()
    lines_peers = peers(f, X, U)
    loop = CLoop(X, U, f.prefix)
    rows = list(zip(X, U))
    lines = {C_STEP: lambda: loop.round(c_passes), PY_STEP: lambda: python_step_round(f, rows)}
    lines.update({name: timing for name, (timing, _) in lines_peers.items()})
    for timing in lines.values():  # compile the jitted calls, warm every solver
        timing()
    t_setup = time.perf_counter() - t_setup
    names = list(lines)
    samples = {name: [] for name in names}
    order = np.random.default_rng(0)
    t0 = time.perf_counter()
    try:
        for _ in range(rounds):
            for k in order.permutation(len(names)):
                samples[names[k]].append(lines[names[k]]())
    finally:
        loop.close()
    t_timed = time.perf_counter() - t0
    med = {name: statistics.median(v) for name, v in samples.items()}

    print(f"slipguard bench-peers: filter {f.name!r} (variant {f.variant}), the same {n} states "
          f"(bench_states, seed {seed}), {int(active.sum())} with the barrier active "
          f"({100 * active.mean():.0f} %), {int(info['clipped'].sum())} clipped by the box.")
    print("versions: " + ", ".join(f"{p} {version(p)}" for p in (
        "clarabel", "osqp", "daqp", "cbfpy", "qpax", "jax", "jaxlib", "numpy")))
    _say(f"{rounds} rounds, the lines interleaved in a shuffled order each round ({t_timed:.0f} s; "
         f"setup, jit compiles and warm-up {t_setup:.0f} s before); a round's figure is the mean "
         f"per call over all {n} states (C loop: {c_passes} passes after an untimed one; the "
         f"others one pass after a short warm-up). slipguard and CBFpy: terms + QP per call. "
         f"Clarabel, OSQP, DAQP: the QP only, from the filter's own terms (f.terms), setup + "
         f"solve per call on matrices built beforehand (the rescaled QP of "
         f"slipguard.reference, the same for the three). CBFpy: one jitted safety_filter call "
         f"on numpy inputs, its answer taken back as numpy. Median over the rounds, 25th-75th "
         f"percentiles of the rounds, and the median over the C step's and over Clarabel's:")
    print(f"{'what':<30}{'median':>10}{'p25 - p75':>22}{'/ C step':>10}{'/ Clarabel':>12}")
    for name in names:
        p25, p75 = np.percentile(samples[name], [25, 75])
        print(f"{name:<30}{_shown(med[name]):>10}{_shown(p25) + ' - ' + _shown(p75):>22}"
              f"{_times(med[name] / med[C_STEP]):>10}{_times(med[name] / med[CLARABEL]):>12}")

    w = np.array([f.gains["w_delta"], f.gains["w_tau"], f.gains["w_eps"]])
    scale = np.sqrt(w[0] / w)
    converged, iterations = qpax_converged(f, X, U)
    err_a, err_b = cbfpy_terms_error(f, X)
    print()
    _say(f"agreement with the shipped filter (its C step's answer u, slack) on the same states, "
         f"per input: max |answer - shipped| / (|shipped| + s), s = {scale[0]:g} rad/s, "
         f"{scale[1]:.0f} N m/s, {scale[2]:g} (s_i = sqrt(w_delta / w_i), as make bench); the "
         f"states over 1e-6 and over 1e-3 of those; and max |answer - shipped|. CBFpy, "
         f"L1-relaxed is a different QP where the barrier is active (no quadratic slack): "
         f"compared only on the {int((~active).sum())} inactive states, where the two coincide.")
    print(f"{'answer':<30}{'states':>7}{'delta_dot':>10}{'tau_dot':>10}{'slack':>10}"
          f"{'> 1e-6':>8}{'> 1e-3':>8}{'max abs: delta_dot':>20}{'tau_dot':>10}{'slack':>10}")
    agreement = {}
    for name, (_, answers) in lines_peers.items():
        got = answers()
        keep = ~active if name == CBFPY_L1 else np.ones(n, bool)
        err = np.abs(got - shipped)[keep]
        rel = err / (np.abs(shipped[keep]) + scale)
        worst = rel.max(axis=1)
        agreement[name] = rel.max(axis=0)
        print(f"{name:<30}{int(keep.sum()):>7}{rel.max(axis=0)[0]:>10.1e}{rel.max(axis=0)[1]:>10.1e}"
              f"{rel.max(axis=0)[2]:>10.1e}{int((worst > 1e-6).sum()):>8}"
              f"{int((worst > 1e-3).sum()):>8}{err.max(axis=0)[0]:>20.1e}"
              f"{err.max(axis=0)[1]:>10.1e}{err.max(axis=0)[2]:>10.1e}")
        if name == CBFPY:
            med_rel = np.median(rel, axis=0)
            bad = np.flatnonzero(worst > 1e-3)
            where = "; ".join(
                f"state {i}: shipped {'active' if active[i] else 'inactive'}, slack "
                f"{shipped[i, 2]:.1e}, CBFpy's {got[i, 2]:.1e}" for i in bad[:3])
            _say(f"  {name}: median over the states {med_rel[0]:.1e}, {med_rel[1]:.1e}, "
                 f"{med_rel[2]:.1e}; over 1e-3: {where or 'none'}. qpax's own flag (CBFpy's "
                 f"safety_filter does not return it): converged on {int(converged.sum())} of "
                 f"{n}, iterations median {np.median(iterations):.0f}, max {iterations.max()} "
                 f"(its cap: 30). Its terms (JAX autodiff of its own model) against f.terms: "
                 f"A {err_a:.1e}, b {err_b:.1e} (max |diff| / (|f.terms'| + 1)).")
    print(f"(bench-peers: {time.perf_counter() - t_start:.0f} s in all)")
    return {"medians": med, "agreement": agreement}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m slipguard.bench_peers", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--states", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=31)
    parser.add_argument("--c-passes", type=int, default=10,
                        help="passes over the states per round of the C loop")
    args = parser.parse_args(argv)
    run(args.states, args.rounds, args.c_passes)


if __name__ == "__main__":
    main()
