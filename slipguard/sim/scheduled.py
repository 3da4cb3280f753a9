"""Scenarios beyond the paper, for the filter scheduled on speed and friction (docs/schedule.md).

- accelerate: a drift at 5 m/s, beta = -0.44 on mu = 0.3, accelerated to 12 m/s by a drift
  driver (gain-scheduled LQR on the model's accelerating drifts, ``drift_driver``); and the
  same start with a scripted greedy ask (650 N m, countersteer wound too little, no feedback).
- mu-drop: the model's steady drift at beta = -0.44, 8 m/s on mu = 0.6 (869 N m, beyond the
  wet friction limit); at t = 3 s the road drops to mu = 0.3 (a snow patch) and the driver
  keeps asking for the dry drift. The host's mu estimate follows the road with a pure
  delay of MU_ESTIMATE_DELAY. Compared: the scheduled filter (fed the estimate), a fixed filter
  generated for mu = 0.6 (what a filter tuned for the dry part would be), and no filter.
The reference set of every run is the scheduled ellipse at the true speed and friction.
"""
from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from .. import plots
from ..bindings.filter import SafetyFilter, method_of
from ..symbolic.plant import PlantParams
from ..vehicles.config import (DEFAULT_VEHICLE, Ellipse, Vehicle, load_vehicle,
                               write_vehicle_variant)
from .drift_driver import DriftDriver, accelerating_drift
from .driver import PAPER_DRIVER
from .experiment import run_experiment
from .loop import Log, simulate
from .metrics import summarize
from .plant import Plant
from .runs import reference_h, run_scenario
from .scenarios import SCENARIO_NAMES

MU_DRY, MU_WET, T_DROP = 0.6, 0.3, 3.0
MU_ESTIMATE_DELAY = 0.1  # s: the host's friction estimate lags the road by this much (how much
#                          later still recovers: mu_drop_delay_sweep, printed by make demo)
DRIVER = PAPER_DRIVER


def equilibrium_at(vehicle: Vehicle, beta: float, V: float, mu: float) -> np.ndarray:
    """(r, delta, tau) of the model's steady drift at sideslip beta and speed V on friction mu."""
    return accelerating_drift(vehicle, mu, beta, V, 0.0,
                              [mu * 9.81 / V, -0.3 * np.sign(-beta), 400.0])


def _plant(vehicle: Vehicle, mu: float, delta_max: float) -> Plant:
    return Plant(vehicle, PlantParams(mu=mu, delta_max=delta_max))


def fixed_filter_for_mu(mu: float, cache: Path | None = None, source: Path | None = None):
    """A fixed filter generated for friction mu: the vehicle file ``source`` (default: the
    default vehicle's) with mu replaced, its own MPREl fitted at v_ref (by from_config, into its
    cache, matched by the fit's inputs), compiled on demand (cached)."""
    source = Path(source) if source is not None else DEFAULT_VEHICLE
    cache = cache or Path(tempfile.gettempdir()) / "slipguard-fixed-mu"
    tag = f"{source.stem}-mu{int(round(mu * 100))}"
    # its torque box top follows mu by the vehicle file's rule, as the scheduled filter's does
    path = write_vehicle_variant(cache / f"{tag}.toml", f"slipguard_{tag.replace('-', '_')}_",
                                 name=tag, source=source, mu=mu)
    return SafetyFilter.from_config(path, cache=cache / "build")


def scheduled_reference(g, mu_of_t):
    """h on the true state with the scheduled ellipse at the true (V, mu(t))."""
    def h_at(t, x):
        e = g.ellipse_at(x[2], mu_of_t(t))
        return Ellipse(e["a"], e["b"], e["c"], e["d"]).h(x[1], x[0])
    return h_at


def _summary(log: Log, h_at, label: str, name: str) -> dict:
    s = summarize(log, None, h_values=[h_at(t, x) for t, x in zip(log.t, log.x)])
    s.update(run=label, filter=name)
    return s


ACCEL_BETA = -0.44  # rad: the drift angle held while accelerating (the paper's drift)
ACCEL = 0.7  # m/s^2: the drift driver's plan, 5 -> 12 m/s in 10 s
ACCEL_V = (5.0, 12.0)  # m/s


def _accelerate_runs(f, g, label, x0, ask, duration):
    vehicle = load_vehicle().vehicle
    plant = _plant(vehicle, vehicle.mu, f.envelope["delta_max"])
    h_at = scheduled_reference(g, lambda t: vehicle.mu)
    logs, rows = {}, []
    for name, filt, mu_est in (("scheduled", g, lambda t: vehicle.mu), (method_of(f.variant), f, None),
                               ("none", None, None)):
        log = simulate(x0, ask, DRIVER, plant, filt, duration, mu_estimate=mu_est)
        logs[name] = log
        row = _summary(log, h_at, label, name)
        reached = np.flatnonzero(log.x[:, 2] >= ACCEL_V[1] - 0.05)
        row["time_to_12_s"] = float(log.t[reached[0]]) if len(reached) else math.nan
        rows.append(row)
    return logs, rows


def run_accelerate(f, g, duration: float = 15.0) -> tuple[dict, list[dict]]:
    """The drift driver of ``drift_driver`` holds beta = -0.44 on mu = 0.3 while its plan
    accelerates at 0.7 m/s^2 from the steady drift at 5 m/s to 12 m/s, then holds 12 m/s."""
    vehicle = load_vehicle().vehicle
    driver = DriftDriver(vehicle, vehicle.mu, ACCEL_BETA, ACCEL, ACCEL_V[1])
    return _accelerate_runs(f, g, "accelerate-5-to-12", driver.steady(ACCEL_V[0]), driver.ask,
                            duration)


def run_accelerate_scripted(f, g, duration: float = 15.0) -> tuple[dict, list[dict]]:
    """A scripted ask from the same 5 m/s drift: 650 N m (the drift needs ~435 at 5 m/s) and
    the countersteer wound from -3.4 to -4.5 rad over 12 s (a 12 m/s drift needs -5.5): more
    torque than the drift can take and no feedback, the greedy case."""
    vehicle = load_vehicle().vehicle
    r, delta, tau = equilibrium_at(vehicle, ACCEL_BETA, ACCEL_V[0], vehicle.mu)
    x0 = np.array([r, ACCEL_BETA, ACCEL_V[0], delta, tau])
    hw0 = delta * vehicle.steering_ratio

    def ask(t, x):
        return hw0 + (-4.5 - hw0) * min(1.0, t / 12.0), 650.0

    return _accelerate_runs(f, g, "accelerate-scripted", x0, ask, duration)


def run_mu_drop(g, fixed_dry, duration: float = 10.0,
                estimate_delay: float = MU_ESTIMATE_DELAY) -> tuple[dict, list[dict]]:
    """Drift on mu 0.6, road to 0.3 at t = 3 s, estimate delayed by ``estimate_delay`` [s];
    ``fixed_dry`` None runs the scheduled filter alone (and the car without a filter)."""
    vehicle = load_vehicle().vehicle
    r, delta, tau = equilibrium_at(vehicle, -0.44, 8.0, MU_DRY)
    x0 = np.array([r, -0.44, 8.0, delta, tau])
    hw = delta * vehicle.steering_ratio

    def ask(t, x):
        return hw, tau

    dmax = g.envelope["delta_max"]
    dry, wet = _plant(vehicle, MU_DRY, dmax), _plant(vehicle, MU_WET, dmax)

    def road(t):
        return MU_DRY if t < T_DROP else MU_WET

    def estimate(t):
        return road(max(0.0, t - estimate_delay))

    h_at = scheduled_reference(g, road)
    logs, rows = {}, []
    runs = [("scheduled", g, estimate), ("fixed-mu0.6", fixed_dry, None), ("none", None, None)]
    for name, filt, mu_est in [r for r in runs if r[0] != "fixed-mu0.6" or fixed_dry]:
        log = simulate(x0, (lambda t, x: ask(t, x)), DRIVER,
                       lambda t: dry if t < T_DROP else wet, filt, duration,
                       mu_estimate=mu_est)
        logs[name] = log
        rows.append(_summary(log, h_at, "mu-drop-0.6-to-0.3", name))
    return logs, rows


def mu_drop_delay_sweep(g, delays=(0.05, 0.1, 0.15, 0.2)) -> list[dict]:
    """The mu-drop scenario with the scheduled filter at each estimate delay [s]."""
    rows = []
    for delay in delays:
        row = run_mu_drop(g, None, estimate_delay=delay)[1][0]
        row.update(run=f"mu-drop, estimate {delay:g} s late")
        rows.append(row)
    return rows


class WithFixedEstimate:
    """A scheduled filter fed one constant friction estimate, usable wherever a fixed filter
    is (the paper's scenarios, the figure-8 emulation)."""

    def __init__(self, g, mu: float):
        self.g, self.mu = g, mu
        self.variant = f"scheduled(mu={mu:g})"

    def __getattr__(self, name):
        return getattr(self.g, name)

    def step(self, x, u_des):
        return self.g.step(x, u_des, self.mu)

    def ellipse_at(self, V):
        return self.g.ellipse_at(V, self.mu)


def paper_runs_with_schedule(g) -> list[dict]:
    """The paper's scenarios (counterclockwise) and the figure-8 emulation with the scheduled
    filter, told mu = 0.3 (the figure-8 car has 0.27, as the fixed filter is not told)."""
    s = WithFixedEstimate(g, 0.3)
    rows = [run_scenario(s, name)[1] for name in SCENARIO_NAMES]
    filtered, _ = run_experiment(s)
    summary = summarize(filtered, reference_h(s), g.vehicle["steering_ratio"])
    summary.update(run="figure8", filter=s.variant)
    return rows + [summary]


def scheduled_report(f, g, out: Path | None = None) -> list[dict]:
    """Both scenarios, side by side, and the paper's runs with the scheduled filter: table
    rows, and figures into out if given."""
    rows = paper_runs_with_schedule(g)
    for label, (logs, part) in (("accelerate", run_accelerate(f, g)),
                                ("accelerate-scripted", run_accelerate_scripted(f, g)),
                                ("mu-drop", run_mu_drop(g, fixed_filter_for_mu(
                                    MU_DRY, source=f.vehicle_file)))):
        rows += part
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            plots.phase_overlay(logs, g.ellipse, f"{label}: the runs side by side",
                                out / f"{label}-compare.png")
            first = next(iter(logs))
            plots.time_traces(logs[first], g.vehicle["steering_ratio"],
                              f"{label}: {first} filter vs driver", out / f"{label}-traces.png",
                              unfiltered=logs["none"])
    return rows
