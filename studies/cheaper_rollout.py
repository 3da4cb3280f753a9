"""``python -m studies.cheaper_rollout [stages:N[:ED[:ER[:ET[:P]]]] | horizon:T:N[:METHOD] ...]``: what
a cheaper rollout of the look-ahead barrier costs and gives back, on tuning data only.
``--modes``: why the RK4 step cannot simply grow nor RK4 give way to RK3 (the rollout's fast
closed-loop modes and each integrator's gain on them), and the committed barrier's smoothness
on gentle states by speed.

Each ``stages:`` variant is the default vehicle file with ``[backup] stages = N`` (the file's
horizon kept, so the RK4 step grows to horizon/N s) and, where given, the policy's other
smoothings ``eps_delta`` = ED, ``eps_r`` = ER, ``eps_tau`` = ET and ``sign_power`` = P
(``slipguard.sim.variants.rollout_variant``); each ``horizon:`` variant looks T s ahead in N
stages (``horizon_variant``; ``horizon:1.5:30`` is the default before 2026-12-21), of the
integrator METHOD where given (``horizon:1.0:20:rk3``: Ralston's RK3). The campaign's
filter names are the same. For the committed default and each variant it prints:

- instructions per step: callgrind's median and worst over ``make bench``'s first 200 states,
  the variant's C generated into a temporary folder;
- the rollout's error in (r, beta) against the same policy on the same model integrated by RK4
  at 1 ms, the worst over 40 random states along the horizon (as tests/test_backup.py
  measures the default's);
- the barrier's conditioning on 600 gentle states (|r| <= 0.2 rad/s, |beta| <= 0.1 rad,
  V 3-20 m/s, at the file's friction): how many keep L_f h_b within 1 % under a 1e-7
  relative change of the state (the default's test asks >= 99 %), and how many pass the zero
  request unchanged;
- the barrier against the committed default's on 4000 random drift states (|r| <= 1.2 rad/s,
  |beta| <= 0.9 rad, 3-14 m/s, the whole steering and torque range): how many each certifies
  (h_b >= 0), and on those in the blend band (the default's h_b in [-0.2, 0.4]) how many the
  variant puts more than 1e-3 lower and higher, and the largest change there;
- the paper's 18 runs (three scenarios, both directions, driver T 0.05/0.1/0.2 s) and the
  figure-8 on its tuning noise seeds 1-4: failures, and the takeover, switches and steering
  roughness pooled over the seeds as ``python -m slipguard.sim.compare`` pools them.

The campaign's spins come from ``slipguard campaign --seed 2 --filters driver,fixed,stages:...``
(a tuning seed); docs/benchmark.md quotes both.

``--vehicle CAR [horizon:T:N ...]``: another car's committed fixed build against each
``horizon:`` variant of that car's file (``campaign.car_filter``), one line each: instructions
on 200 of its bench states, the rollout's largest gain per stage on the closed loop linearised
at straight running (4.5-40 m/s; above 1 a mode grows along the rollout) and its steering
sensitivity there, the rollout error, the gentle states, and the barrier against the file's on
4000 drift states of the car's steering and torque range (docs/cars.md quotes them).
"""
from __future__ import annotations

import argparse
import tempfile

from pathlib import Path

import numpy as np

from slipguard import costs
from slipguard.bench import bench_states, gentle_states
from slipguard.bindings.filter import SafetyFilter
from slipguard.campaign import car_filter, named_filter
from slipguard.codegen.generate import generate
from slipguard.codegen.render import Build
from slipguard.sim.compare import Family, figure8_intervention, figure8_rows, scenario_rows
from slipguard.sim.variants import look_ahead_variant, margin_folder
from slipguard.symbolic.backup import (rollout_error, stability_gain, straight_running_gain,
                                       straight_running_modes)
from slipguard.vehicles.backup import INTEGRATORS
from slipguard.vehicles.config import envelope_path_for, load_vehicle

COUNT_STATES = 200  # make bench's first states
GENTLE_STATES = 600
DRIFT_STATES = 4000
BAND = (-0.2, 0.4)  # the default's h_b around its blend (0.2 to -0.1)
DEFAULT_VARIANTS = ("horizon:1.5:30", "horizon:0.75:15", "horizon:0.5:10")
FIGURE8_TUNING_SEEDS = range(1, 5)


def _variant_path(name: str) -> str:
    return look_ahead_variant(name, margin_folder())


def instructions(name: str | None, X: np.ndarray, U: np.ndarray) -> np.ndarray:
    """Callgrind counts per state of the committed default (None) or of a variant's C."""
    if name is None:
        return costs.step_counts("slipguard_", X, U)[0]
    return file_instructions(_variant_path(name), X, U)


def file_instructions(path, X: np.ndarray, U: np.ndarray) -> np.ndarray:
    """Callgrind counts per state of the fixed build of the vehicle file ``path``, its C
    generated into a temporary folder."""
    config = load_vehicle(path)
    with tempfile.TemporaryDirectory() as tmp:
        generate(config, Path(tmp), [Build(config.prefix)])
        return costs.step_counts(config.prefix, X, U, folder=Path(tmp))[0]


def car_rows(vehicle_file: str, names: list[str]) -> list[str]:
    """For another car's vehicle file: its committed fixed build and each ``horizon:`` variant
    of that file (``campaign.car_filter``), one line each: instructions on 200 of its bench
    states, the rollout's largest gain per stage at straight running (4.5-40 m/s) and its
    steering sensitivity there, the rollout error against 1 ms, gentle states, and each
    variant's barrier against the file's on 4000 drift states of the car's steering and torque
    range."""
    base = car_filter("fixed", vehicle_file)
    X, U = bench_states(base, COUNT_STATES)
    drift = drift_states(tau_hi=base.input_bounds["tau_hi"],
                         delta_max=base.envelope["delta_max"])
    h0 = barrier_values(base, drift)
    lines = []
    for name in ["file", *names]:
        f = base if name == "file" else car_filter(name, vehicle_file)
        config = load_vehicle(f.vehicle_file)
        counts = file_instructions(f.vehicle_file, X, U)
        change = "" if name == "file" else "; " + barrier_change(f, h0, drift, "the file")
        lines.append(f"{name} ({config.backup.horizon:g} s, {config.backup.stages} stages, "
                     f"{config.backup.integrator}): {cost_and_accuracy(f, config, counts, True)}"
                     f"{change}")
    return lines


def cost_and_accuracy(f, config, counts: np.ndarray, straight: bool = False) -> str:
    """The part of a variant's line every mode prints: instructions (median, worst), with
    ``straight`` the rollout's gain per stage at straight running and its steering
    sensitivity there, the rollout error against 1 ms, and the gentle states."""
    smooth, passes, _ = gentle(f)
    stability = (f"gain per stage at straight running {straight_running_gain(config):.2f}; "
                 f"{straight_running(f)}; " if straight else "")
    return (f"{np.median(counts):.0f} instructions (worst {counts.max()}); {stability}rollout "
            f"error (r, beta) {rollout_error(config, error_states()):.3f}; gentle states: L_f "
            f"h_b smooth on {smooth}/{GENTLE_STATES}, zero request passes on "
            f"{passes}/{GENTLE_STATES}")


def gentle(f, states=None) -> tuple[int, int, np.ndarray]:
    """(states whose L_f h_b moves < 1 % under a 1e-7 change, states passing the zero request,
    each state's |L_g h_b| steering entry) on ``states`` (default: ``bench.gentle_states``), as
    tests/test_backup.py checks the default."""
    smooth = passes = 0
    steer = []
    for x in gentle_states(GENTLE_STATES, 31) if states is None else states:
        _, lfh, _, lgh = f.terms(x)
        _, lfh2, _, _ = f.terms(x * (1 + 1e-7))
        smooth += abs(lfh - lfh2) <= 1e-2 * (1 + abs(lfh))
        steer.append(abs(lgh[0]))
        u, info = f.step(x, np.zeros(2))
        passes += (not info.active) and bool(np.all(u == 0.0))  # exact: pass-through
    return smooth, passes, np.array(steer)


def drift_states(n: int = DRIFT_STATES, seed: int = 11, tau_hi: float = 470.0,
                 delta_max: float = 0.71) -> np.ndarray:
    """States across the drift region (|r| <= 1.2 rad/s, |beta| <= 0.9 rad, 3-14 m/s, the
    whole steering range |delta| <= delta_max rad, torque 0..tau_hi N m), inside and outside
    the set."""
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-1.2, 1.2, n), rng.uniform(-0.9, 0.9, n),
                            rng.uniform(3.0, 14.0, n), rng.uniform(-delta_max, delta_max, n),
                            rng.uniform(0.0, tau_hi, n)])


def barrier_values(f, states) -> np.ndarray:
    """h_b of ``f`` on each state."""
    return np.array([f.terms(x)[0] for x in states])


def barrier_change(f, h0: np.ndarray, states, label: str = "the default") -> str:
    """How ``f``'s h_b differs from the default's ``h0`` on ``states`` (one line): how many
    each certifies, and on the default's blend band how many are lower / higher by more than
    1e-3 and the largest change there."""
    h = barrier_values(f, states)
    band = (h0 >= BAND[0]) & (h0 <= BAND[1])
    d = (h - h0)[band]
    return (f"certified {int(np.sum(h >= 0))} ({label} {int(np.sum(h0 >= 0))}) of "
            f"{len(states)} drift states; in {label}'s band {BAND[0]:g}..{BAND[1]:g} "
            f"({int(band.sum())}) lower by > 1e-3 on {int(np.sum(d < -1e-3))}, higher on "
            f"{int(np.sum(d > 1e-3))}, largest change {np.abs(d).max():.3g}")


def error_states(n: int = 40, seed: int = 3) -> np.ndarray:
    """The states the rollout error is measured from: across the drift region, torque up to
    850 N m."""
    return drift_states(n, seed, tau_hi=850.0)


def stiff_modes(speeds=(3.0, 7.0, 20.0), steps=(0.05, 0.075, 0.1)) -> list[str]:
    """The rollout's closed loop (the model under the smoothed recovery policy, the default
    file) linearised at straight running (r = beta = delta = 0, no torque) at each speed: its
    steering-loop pair (the largest imaginary part) and its fastest real mode (the torque
    servo, tau_rate / eps_tau), and each integrator's gain on each at each step [s] (RK4, the
    default's, and RK3, ``stability_gain``). One line per speed."""
    config = load_vehicle(SafetyFilter().vehicle_file)
    lines = []
    for v, lam in zip(speeds, straight_running_modes(config, speeds=speeds)):
        pair = lam[np.argmax(np.abs(lam.imag))]
        real = min(lam[np.abs(lam.imag) < 1e-9].real)
        gains = "; ".join(
            f"{method.upper()} h {h:g} s: {stability_gain(method, h * pair):.2f}, "
            f"{stability_gain(method, h * real):.2f}" for method in INTEGRATORS for h in steps)
        lines.append(f"V {v:g} m/s: steering pair {pair.real:.1f} {pair.imag:+.1f}i 1/s, fastest "
                     f"real mode {real:.1f} 1/s; gain (pair, real) {gains}")
    return lines


def speed_bands(bands=((1.0, 2.0), (2.0, 3.0), (3.0, 4.5), (4.5, 7.0)), n: int = 300,
                seed: int = 5, f=None) -> list[str]:
    """The committed default's barrier (or ``f``'s) on gentle states (|r| <= 0.2 rad/s, |beta| <= 0.1 rad,
    |delta| <= 0.1 rad, 0-300 N m) in each speed band [m/s]: how many keep L_f h_b within 1 %
    under a 1e-7 relative change, how many pass the zero request, and the worst and median
    |L_g h_b| steering entry (the low-speed growth shows in it). One line per band."""
    f, rng, lines = f or SafetyFilter(), np.random.default_rng(seed), []
    for lo, hi in bands:
        states = [np.array([rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.1), rng.uniform(lo, hi),
                            rng.uniform(-0.1, 0.1), rng.uniform(0.0, 300.0)]) for _ in range(n)]
        smooth, passes, steer = gentle(f, states)
        lines.append(f"V {lo:g}-{hi:g} m/s: L_f h_b smooth on {smooth}/{n}, the zero request "
                     f"passes on {passes}/{n}, |L_g h_b| steering entry worst {steer.max():.3g}, "
                     f"median {np.median(steer):.2g}")
    return lines


def straight_running(f, speeds=(5.0, 10.0, 20.0), delta: float = 1e-9) -> str:
    """The barrier's steering sensitivity at straight running, r = beta = 0, delta = ``delta``
    [rad] (a hair off zero, so that the rollout's countersteer sign has a side), 200 N m, at
    each speed [m/s]: |L_g h_b|'s steering entry, where a rollout whose integrator keeps the
    steering pair from growing gives nearly 0 (the pair's growth over the stages shows as a
    large entry)."""
    entries = [abs(float(f.terms([0.0, 0.0, v, delta, 200.0])[3][0])) for v in speeds]
    return "straight running, |L_g h_b| steering entry: " + ", ".join(
        f"{e:.3g} at {v:g} m/s" for v, e in zip(speeds, entries))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m studies.cheaper_rollout",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("variants", nargs="*",
                        help=f"campaign names (default: {' '.join(DEFAULT_VARIANTS)})")
    parser.add_argument("--modes", action="store_true",
                        help="print the rollout's fast modes and each integrator's gain on them, "
                             "the default's gentle states by speed and its steering "
                             "sensitivity at straight running (each named variant's too), "
                             "and stop")
    parser.add_argument("--vehicle", help="another car's vehicle file: its committed fixed "
                        "build against each named horizon: variant of that file (instructions, "
                        "straight-running stability, rollout error, gentle states, barrier), "
                        "and stop")
    args = parser.parse_args(argv)
    if args.vehicle:
        print("\n".join(car_rows(args.vehicle, args.variants)), flush=True)
        return
    if args.modes:
        print("\n".join(stiff_modes() + speed_bands() + [straight_running(SafetyFilter())]))
        for name in args.variants:
            variant = named_filter(name)[0]
            print("\n".join(f"{name}: {line}" for line in
                            speed_bands(f=variant) + [straight_running(variant)]))
        return
    X, U = bench_states(SafetyFilter(), COUNT_STATES)
    drift = drift_states()
    h0 = barrier_values(SafetyFilter(), drift)
    args.variants = args.variants or list(DEFAULT_VARIANTS)
    fams = [Family("fixed", SafetyFilter())] + [Family(n, named_filter(n)[0])
                                                for n in args.variants]
    scenarios, figure8 = scenario_rows(fams), figure8_rows(fams, FIGURE8_TUNING_SEEDS)
    for fam in fams:
        counts = instructions(None if fam.name == "fixed" else fam.name, X, U)
        config = load_vehicle(fam.fixed.vehicle_file if fam.name == "fixed"
                              else _variant_path(fam.name), envelope_path_for("marty"))
        failed = [f"{r['run']} T={r['driver_T']:g} ({r['verdict']})" for r in scenarios
                  if r["filter"] == fam.name and r["verdict"]]
        f8 = [r for r in figure8 if r["filter"] == fam.name]
        change = "" if fam.name == "fixed" else barrier_change(fam.fixed, h0, drift) + "; "
        iv = figure8_intervention(f8)
        print(f"{fam.name}: {cost_and_accuracy(fam.fixed, config, counts)}; "
              f"{change}paper runs failed {len(failed)} of 18 {failed}; "
              f"figure-8 seeds 1-4 passed {sum(not r['verdict'] for r in f8)} of {len(f8)}, "
              f"takeover {100 * iv['takeover']:.1f} %, {60 * iv['switches_per_s']:.0f} "
              f"switches per 60 s, steering roughness {iv['steer_roughness']:.1f}x",
              flush=True)


if __name__ == "__main__":
    main()
