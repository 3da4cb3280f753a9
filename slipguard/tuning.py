"""``python -m slipguard.tuning``: the documented search that chose the default filter's gains.

For each (alpha0, alpha1, w_tau, d_margin) of a grid, a Python twin of the bounded filter (the
compiled filter's C terms, this module's exact box-constrained projection with the candidate
gains; the C closed form is the same algorithm, checked against Clarabel in the tests) runs:
the paper's three scenarios with the stated driver (T = 0.1 s), then at driver time constants
0.05 and 0.2 s, and — if the nominal scenarios pass — the figure-8 emulation on four noise
seeds. A scenario passes when it does not spin and, for those starting inside the MPREl, keeps
min h >= -0.02, holds the drift >= 2 s and stays below 1.5 v_ref. Prints one line per point.
"""
from __future__ import annotations

import argparse
import itertools
from concurrent.futures import ProcessPoolExecutor
from types import SimpleNamespace

import numpy as np

GRID = {"alpha0": (0.35, 0.5, 0.7), "alpha1": (6.0, 8.0, 12.0), "w_tau": (2e-7, 5e-7, 1e-6),
        "d_margin": (0.25, 0.3, 0.35)}


class TunedFilter:
    """The bounded variant with other gains: C terms of ``base``, the QP solved here."""

    def __init__(self, base, alpha0, alpha1, w_tau, d_margin, w_delta=1.0, w_eps=1e4):
        self.base = base
        self.p0, self.p1 = alpha0 * alpha1, alpha0 + alpha1
        self.w, self.w_eps = np.array([w_delta, w_tau]), w_eps
        self.extra_margin = d_margin - base.d_margin
        b = base.input_bounds
        self.delta_max, self.tau_lo, self.tau_hi, self.dt = (b["delta_max"], b["tau_lo"],
                                                             b["tau_hi"], base.dt)
        for name in ("vehicle", "envelope", "ellipse", "vehicle_file", "input_bounds"):
            setattr(self, name, getattr(base, name))
        self.variant = "tuned"

    def step(self, x, u_des):
        """(u, info) as SafetyFilter.step, for valid inputs."""
        h, lfh, lf2h, A = self.base.terms(x)
        h -= self.extra_margin
        b = lf2h + self.p0 * h + self.p1 * lfh
        zd = np.asarray(u_des, float)
        lo = np.array([(-self.delta_max - x[3]) / self.dt, (self.tau_lo - x[4]) / self.dt])
        hi = np.array([(self.delta_max - x[3]) / self.dt, (self.tau_hi - x[4]) / self.dt])

        def phi(lam):
            return b + lam / self.w_eps + A @ np.clip(zd + lam * A / self.w, lo, hi)

        if phi(0.0) >= 0:
            return np.clip(zd, lo, hi), SimpleNamespace(h=h, slack=0.0, active=False, status=0)
        with np.errstate(divide="ignore"):
            kinks = sorted(k for k in np.concatenate([(lo - zd) * self.w / A,
                                                      (hi - zd) * self.w / A])
                           if np.isfinite(k) and k > 0)
        lam_prev, phi_prev, lam = 0.0, phi(0.0), None
        for k in kinks:
            phi_k = phi(k)
            if phi_k >= 0:
                lam = lam_prev + (k - lam_prev) * ((-phi_prev) / (phi_k - phi_prev))
                break
            lam_prev, phi_prev = k, phi_k
        if lam is None:
            lam = lam_prev - phi_prev * self.w_eps
        return (np.clip(zd + lam * A / self.w, lo, hi),
                SimpleNamespace(h=h, slack=lam / self.w_eps, active=True, status=0))


def _passes(name: str, s: dict) -> bool:
    if s["spun_out"]:
        return False
    if s["h0"] < 0:  # starts outside the set (the transition): not spinning is what counts
        return True
    return s["min_h"] >= -0.02 and s["drift_held_s"] >= 2.0 and s["max_V"] < 10.5


def evaluate(point: tuple[float, float, float, float]) -> tuple:
    """(point, {(scenario, T): pass}, [figure-8 (no spin, max |beta|, min h) per seed] or None)."""
    from .bindings.filter import SafetyFilter
    from .sim.driver import TrackingDriver
    from .sim.experiment import run_experiment
    from .sim.metrics import summarize
    from .sim.runs import reference_h, run_scenario
    from .sim.scenarios import SCENARIO_NAMES

    base = SafetyFilter()
    f = TunedFilter(base, *point)
    passed = {}
    for T in (0.1, 0.05, 0.2):
        for name in SCENARIO_NAMES:
            _, s = run_scenario(f, name, driver=TrackingDriver(T_steer=T, T_torque=T))
            passed[(name, T)] = _passes(name, s)
        if T == 0.1 and not all(passed[(n, 0.1)] for n in SCENARIO_NAMES):
            return point, passed, None
    figure8 = []
    for seed in (1, 2, 3, 4):
        filtered, _ = run_experiment(f, seed=seed)
        s = summarize(filtered, reference_h(base))
        figure8.append((not s["spun_out"], round(s["max_abs_beta"], 2), round(s["min_h"], 2)))
    return point, passed, figure8


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m slipguard.tuning", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    points = list(itertools.product(*GRID.values()))
    print("alpha0 alpha1 w_tau d_margin | nominal (T=0.1) | scenarios passed over T=0.05/0.1/0.2"
          " | figure-8 seeds 1-4 (no spin, max|beta|, min h)")
    with ProcessPoolExecutor(args.workers) as pool:
        for point, passed, figure8 in pool.map(evaluate, points):
            nominal = "pass" if figure8 is not None else "FAIL"
            f8 = "-" if figure8 is None else " ".join(
                f"{'ok' if ok else 'SPUN'}({b},{h})" for ok, b, h in figure8)
            print(f"{point[0]:<6} {point[1]:<6} {point[2]:<7.0e} {point[3]:<8} | {nominal:<15} "
                  f"| {sum(passed.values())}/{len(passed)} | {f8}", flush=True)


if __name__ == "__main__":
    main()
