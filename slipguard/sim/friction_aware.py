"""The mu-drop scenario (``scheduled.run_mu_drop``: a drift at 8 m/s on mu 0.6, the road to 0.3
at t = 3 s) with the friction estimator in the loop instead of a scripted estimate delay:
``slipguard.FrictionAwareFilter`` measures the car and picks the friction it filters at
(docs/estimator.md). Also the grip-driving check (the tires in their linear range), and
``friction_aware_report``: every closed-loop run (the paper's scenarios, the figure-8 emulation,
the accelerating drifts, the mu drop) with the fixed, the scheduled and the friction-aware
filter side by side (``make demo``, step 3c)."""
from __future__ import annotations

import math

import numpy as np

from pathlib import Path

from .. import plots
from ..bindings.filter import SafetyFilter, method_of
from ..bindings.friction_aware import FrictionAwareFilter
from ..bindings.scheduled import ScheduledFilter
from ..vehicles.config import load_vehicle
from .experiment import MismatchedCar, run_experiment
from .loop import SPIN_BETA, Log, SensorNoise, simulate
from .metrics import summarize
from .runs import reference_h, run_scenario
from .scenarios import SCENARIO_NAMES
from .scheduled import DRIVER, MU_DRY, MU_WET, T_DROP, WithFixedEstimate, _plant, _summary, \
    equilibrium_at, fixed_filter_for_mu, run_accelerate, run_accelerate_scripted, run_mu_drop, \
    scheduled_reference

WARMUP_TICKS = 200  # 1 s of the steady dry drift shown to the estimator before t = 0


class Recorder:
    """A friction-aware filter that keeps each step's estimator fields (for the log)."""

    def __init__(self, fa: FrictionAwareFilter):
        self.fa, self.rows = fa, []

    def __getattr__(self, name):
        return getattr(self.fa, name)

    def step(self, x, u_des):
        u, info = self.fa.step(x, u_des)
        self.rows.append((info.mu_hat, info.mu_sigma, info.mu_used, info.excited,
                          int(info.est_status)))
        return u, info


def run_mu_drop_estimated(noise: SensorNoise | None = None, seed: int = 0,
                          duration: float = 10.0, fa: FrictionAwareFilter | None = None):
    """(log, estimator trace (n, 5): mu_hat, sigma, mu_used, excited, est_status; true mu (n,);
    summary row). The estimator is reset to mu0 = 0.6 and shown WARMUP_TICKS of the steady dry
    drift first (the host has been driving on the dry road)."""
    vehicle = load_vehicle().vehicle
    r, delta, tau = equilibrium_at(vehicle, -0.44, 8.0, MU_DRY)
    x0 = np.array([r, -0.44, 8.0, delta, tau])
    hw = delta * vehicle.steering_ratio
    fa = fa or FrictionAwareFilter()
    fa.reset(mu0=MU_DRY)
    for _ in range(WARMUP_TICKS):
        fa.step(x0, np.zeros(2))
    rec = Recorder(fa)
    dmax = fa.envelope["delta_max"]
    dry, wet = _plant(vehicle, MU_DRY, dmax), _plant(vehicle, MU_WET, dmax)
    log = simulate(x0, lambda t, x: (hw, tau), DRIVER, lambda t: dry if t < T_DROP else wet,
                   rec, duration, noise=noise, seed=seed)
    trace = np.array(rec.rows)
    mu_true = np.where(log.t < T_DROP, MU_DRY, MU_WET)

    def road(t):
        return MU_DRY if t < T_DROP else MU_WET

    row = _summary(log, scheduled_reference(fa.scheduled, road), "mu-drop-0.6-to-0.3",
                   "friction-aware")
    row["mu_within_10pct_s"] = time_to_track(log, trace, mu_true)
    return log, trace, mu_true, row


def time_to_track(log: Log, trace: np.ndarray, mu_true: np.ndarray, tol: float = 0.1) -> float:
    """Seconds after the drop until |mu_hat - mu| <= tol mu (first time; nan if never)."""
    after = log.t >= T_DROP
    inside = after & (np.abs(trace[:, 0] - mu_true) <= tol * mu_true)
    idx = np.flatnonzero(inside)
    return float(log.t[idx[0]] - T_DROP) if len(idx) else math.nan


def coverage(trace: np.ndarray, mu_true: np.ndarray, k: float = 2.0) -> tuple[int, int]:
    """(steps with |mu_hat - mu| <= k sigma, steps) over the excited steps."""
    exc = trace[:, 3] == 1
    return int(np.sum(np.abs(trace[exc, 0] - mu_true[exc]) <= k * trace[exc, 1])), int(exc.sum())


def run_grip(mu: float = 0.6, duration: float = 4.0, noise: SensorNoise | None = None,
             seed: int = 0):
    """Grip driving: 7 m/s, a gentle constant steer (0.5 rad of handwheel) and 150 N m, on
    friction mu; the tires stay in their linear range. Returns (log, trace)."""
    vehicle = load_vehicle().vehicle
    fa = FrictionAwareFilter()
    fa.reset(mu0=mu)
    rec = Recorder(fa)
    plant = _plant(vehicle, mu, fa.envelope["delta_max"])
    x0 = np.array([0.0, 0.0, 7.0, 0.0, 150.0])
    log = simulate(x0, lambda t, x: (0.5, 150.0), DRIVER, plant, rec, duration, noise=noise,
                   seed=seed)
    return log, np.array(rec.rows)


def run_mu_drop_told(noise: SensorNoise | None = None, seed: int = 0, delay: float = 0.0,
                     duration: float = 10.0, g=None) -> dict:
    """The same mu-drop episode (same start, driver, road, sensor noise and seed) with the
    scheduled filter *told* the road's friction ``delay`` s late (0: the true mu instantly):
    what a perfect estimator would give. Returns the summary row."""
    vehicle = load_vehicle().vehicle
    r, delta, tau = equilibrium_at(vehicle, -0.44, 8.0, MU_DRY)
    x0 = np.array([r, -0.44, 8.0, delta, tau])
    hw = delta * vehicle.steering_ratio
    g = g or ScheduledFilter()
    dmax = g.envelope["delta_max"]
    dry, wet = _plant(vehicle, MU_DRY, dmax), _plant(vehicle, MU_WET, dmax)

    def road(t):
        return MU_DRY if t < T_DROP else MU_WET

    log = simulate(x0, lambda t, x: (hw, tau), DRIVER, lambda t: dry if t < T_DROP else wet, g,
                   duration, noise=noise, seed=seed, mu_estimate=lambda t: road(t - delay))
    return _summary(log, scheduled_reference(g, road), "mu-drop-0.6-to-0.3",
                    f"scheduled-told-{delay:g}s")


def _scenario_rows(f, g, fa, name: str, clockwise: bool) -> list[dict]:
    """One paper scenario with the fixed filter, the scheduled filter told mu = 0.3 (the
    scenarios' car's) and the friction-aware filter (reset to its default mu0 first)."""
    fa.reset()
    rows = [run_scenario(filt, name, clockwise)[1]
            for filt in (f, WithFixedEstimate(g, 0.3), Recorder(fa))]
    return rows


def figure8_run(filt, seed: int, car: MismatchedCar = MismatchedCar()) -> tuple[Log, dict]:
    """The figure-8 emulation's filtered run with filt on noise seed ``seed``, and its summary
    row (h against ``reference_h``; the handwheel by the filter's steering ratio). ``car``:
    the emulated car (its sensor noise included)."""
    log, _ = run_experiment(filt, car=car, seed=seed)
    row = summarize(log, reference_h(filt), filt.vehicle["steering_ratio"])
    row.update(run="figure8" if seed == 1 else f"figure8-seed{seed}", filter=method_of(filt.variant))
    return log, row


def figure8_rows(f, g, fa, seed: int = 1) -> tuple[list[dict], Log, np.ndarray]:
    """The figure-8 emulation (sensor noise seed ``seed``; make demo's is 1) with the fixed,
    the scheduled (told mu = 0.3; the car has 0.27) and the friction-aware filter (reset to its
    default mu0): rows, and the friction-aware run's log and estimator trace."""
    rows = [figure8_run(f, seed)[1], figure8_run(WithFixedEstimate(g, 0.3), seed)[1]]
    fa.reset()
    rec = Recorder(fa)
    log, row = figure8_run(rec, seed)
    return rows + [row], log, np.array(rec.rows)


def friction_aware_report(out: Path | None = None, seeds=(1,)) -> list[dict]:
    """Every closed-loop run with the fixed filter (``SafetyFilter``), the scheduled filter
    told mu (``ScheduledFilter``, as ``scheduled_report``) and the friction-aware filter
    (``FrictionAwareFilter``, reset before each run: to its default mu0, the vehicle file's 0.3,
    except in the mu drop, reset to 0.6 with 1 s of the dry drift, ``run_mu_drop_estimated``):
    the paper's scenarios (CCW and CW), the figure-8 emulation (``seeds``), the accelerating
    drift (drift driver, scripted greedy ask) and the mu drop 0.6 -> 0.3. Table rows (the
    unfiltered car where the scenario runs it anyway); figures of mu_hat +- sigma against the
    true mu into out if given."""
    f, g, fa = SafetyFilter(), ScheduledFilter(), FrictionAwareFilter()
    rows: list[dict] = []
    for name in SCENARIO_NAMES:
        for clockwise in (False, True):
            rows += _scenario_rows(f, g, fa, name, clockwise)
    traces = {}
    for seed in seeds:
        part, log, trace = figure8_rows(f, g, fa, seed)
        rows += part
        traces[part[-1]["run"]] = (log, trace, np.full(len(log.t), MismatchedCar().mu))
    for run in (run_accelerate, run_accelerate_scripted):
        _, part = run(f, g)
        fa.reset()
        _, fa_part = run(Recorder(fa), g)
        rows += part[:2] + [r for r in fa_part if r["filter"] == "friction-aware"] + part[2:]
    _, part = run_mu_drop(g, fixed_filter_for_mu(MU_DRY, source=f.vehicle_file))
    told = run_mu_drop_told()
    log, trace, mu_true, row = run_mu_drop_estimated()
    rows += part[:1] + [told] + part[1:2] + [row] + part[2:]
    traces["mu-drop-0.6-to-0.3"] = (log, trace, mu_true)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        for label, (log, trace, mu) in traces.items():
            plots.mu_estimate(log.t, trace, mu, f"{label}: friction-aware filter's estimate",
                              out / f"{label}-mu.png")
    return rows


def requirement_lines(rows: list[dict], v_ref: float) -> list[str]:
    """The issue's checks on the friction-aware rows: the transition does not spin; initiation
    and equilibrium hold |beta| >= 0.3 for >= 2 s with V < 1.5 v_ref."""
    lines = []
    for r in (r for r in rows if r["filter"] == "friction-aware"):
        if r["run"].startswith("transition"):
            ok = not r["spun_out"]
            what = f"spun {'yes' if r['spun_out'] else 'no'}, max |beta| {r['max_abs_beta']:.2f}"
        elif r["run"].startswith(("initiation", "equilibrium")):
            ok = r["drift_held_s"] >= 2.0 and r["max_V"] < 1.5 * v_ref and not r["spun_out"]
            what = (f"drift held {r['drift_held_s']:.2f} s (>= 2), max V {r['max_V']:.2f} m/s "
                    f"(< {1.5 * v_ref:.1f})")
        else:
            continue
        lines.append(f"{r['run']:<22}friction-aware: {what}: {'met' if ok else 'NOT MET'}")
    return lines


SEEDS = tuple(range(1, 21))  # the noisy mu-drop episodes: seeds 1..20


def noisy_mu_drop(seeds=SEEDS) -> list[dict]:
    """Per seed, the figure-8's sensor noise (SensorNoise()): the friction-aware filter
    (spun, max |beta|, min h, time to 10 %, coverage) and the scheduled filter told the true mu
    instantly on the same episode (spun, max |beta|, min h)."""
    rows = []
    noise = SensorNoise()
    for seed in seeds:
        log, trace, mu_true, row = run_mu_drop_estimated(noise=noise, seed=seed)
        spin = np.flatnonzero(np.abs(log.x[:, 1]) >= SPIN_BETA)
        k = spin[0] if len(spin) else None
        told = run_mu_drop_told(noise=noise, seed=seed)
        covered, excited = coverage(trace, mu_true)
        rows.append({"seed": seed, "spun": row["spun_out"], "max_abs_beta": row["max_abs_beta"],
                     "t_spin_s": float(log.t[k]) if k is not None else math.nan,
                     "mu_hat_at_spin": float(trace[k, 0]) if k is not None else math.nan,
                     "min_h": row["min_h"], "t10_s": row["mu_within_10pct_s"],
                     "covered": covered, "excited": excited, "told_spun": told["spun_out"],
                     "told_max_abs_beta": told["max_abs_beta"], "told_min_h": told["min_h"]})
    return rows


def main() -> None:
    """``python -m slipguard.sim.friction_aware``: the figures of docs/estimator.md."""
    _, trace, mu_true, row = run_mu_drop_estimated()
    told = run_mu_drop_told()
    print("mu drop 0.6 -> 0.3 at 8 m/s, noise-free (estimator reset to 0.6, 1 s warm-up):")
    print(f"  friction-aware: spun {row['spun_out']}, max |beta| {row['max_abs_beta']:.3f} rad, "
          f"min h {row['min_h']:.3f}, mu_hat within 10 % after {row['mu_within_10pct_s']:.3f} s")
    print(f"  scheduled told the true mu instantly: spun {told['spun_out']}, max |beta| "
          f"{told['max_abs_beta']:.3f} rad, min h {told['min_h']:.3f}")
    rows = noisy_mu_drop()
    print(f"mu drop under the figure-8's sensor noise, seeds {SEEDS[0]}..{SEEDS[-1]}:")
    print("  seed  spun  max|beta|   min_h   t10_s  covered/excited | told: spun  max|beta|   "
          "min_h")
    for r in rows:
        print(f"  {r['seed']:4d}  {str(r['spun']):5s} {r['max_abs_beta']:8.3f} {r['min_h']:8.3f} "
              f"{r['t10_s']:7.3f} {r['covered']:6d}/{r['excited']:<6d} |       "
              f"{str(r['told_spun']):5s} {r['told_max_abs_beta']:8.3f} {r['told_min_h']:8.3f}")
    cov, exc = sum(r["covered"] for r in rows), sum(r["excited"] for r in rows)
    t10 = np.array([r["t10_s"] for r in rows])
    print(f"  coverage |mu_hat - mu| <= 2 sigma: {cov}/{exc} excited steps = {100 * cov / exc:.1f} %")
    print(f"  time to within 10 %: median {np.nanmedian(t10):.3f} s, <= 0.1 s in "
          f"{int(np.sum(t10 <= 0.1 + 1e-9))} of {len(rows)} seeds, never in "
          f"{int(np.sum(np.isnan(t10)))}")
    print(f"  spun (|beta| >= 1.2 rad): friction-aware {sum(r['spun'] for r in rows)} of "
          f"{len(rows)} (seeds {[r['seed'] for r in rows if r['spun']]}); scheduled told the "
          f"true mu instantly {sum(r['told_spun'] for r in rows)} of {len(rows)} (seeds "
          f"{[r['seed'] for r in rows if r['told_spun']]})")
    for r in (r for r in rows if r["spun"]):
        print(f"  seed {r['seed']}: |beta| >= 1.2 at t = {r['t_spin_s']:.3f} s ({r['t_spin_s'] - T_DROP:.2f} s "
              f"after the drop), mu_hat then {r['mu_hat_at_spin']:.3f} (true {MU_WET})")
    for mu in (0.6, 0.3):
        _, gt = run_grip(mu=mu)
        print(f"grip driving on mu {mu} (7 m/s, 4 s, noise-free, reset to mu0 = {mu}): excited "
              f"{int(gt[:, 3].sum())} of {len(gt)} steps, sigma {gt[0, 1]:.3f} -> {gt[-1, 1]:.3f}, "
              f"mu_used {gt[0, 2]:.3f} -> {gt[-1, 2]:.3f} (max {gt[:, 2].max():.3f})")
        _, gt = run_grip(mu=mu, noise=SensorNoise(), seed=1)
        print(f"  with the figure-8 noise (seed 1): excited {int(gt[:, 3].sum())} of {len(gt)}, "
              f"sigma -> {gt[-1, 1]:.3f}, mu_used max {gt[:, 2].max():.3f}")


if __name__ == "__main__":
    main()
