"""Run the paper's scenarios with and without a filter, and write their figures and table."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from tqdm import tqdm

from .. import plots
from ..bindings.filter import method_of
from ..symbolic.plant import PlantParams
from ..vehicles.config import Ellipse
from .driver import PAPER_DRIVER, TrackingDriver, constant_ask
from .loop import Log, simulate
from .metrics import summarize
from .plants import car_for, check_kind, make_plant
from .scaling import ask_scales, vehicle_of
from .scenarios import SCENARIO_NAMES, scenario

# The scenarios' single-track car is the filter's own model (the paper's simulations): same
# friction, static loads, ideal actuators. The two-track car is the nominal one of the vehicle
# file's [two-track] section: the same friction, its CG height and its steering lag. Torque: a
# rear motor that drives up to 1000 N m and can cut to zero, no braking (braking the rear axle
# eats its lateral grip like drive torque does).
SCENARIO_DRIVER = PAPER_DRIVER


def nominal_plant(f, kind: str = "single-track"):
    """The car of the paper's simulations for filter f, of kind ``kind`` (sim.plants)."""
    vehicle, car = vehicle_of(f), car_for(kind, f)
    params = PlantParams(mu=vehicle.mu, delta_max=f.envelope["delta_max"])
    if car is not None:  # the two-track car's nominal CG height and steering lag
        params = replace(params, h_cg=car.h_cg, T_delta=car.steer_lag)
    return make_plant(kind, vehicle, params, car)


def actuator_state_of(kind: str) -> str:
    """What the driver and filter read as the actuators' state on a car of kind ``kind``: the
    measured angle and torque on the ideal single-track car, the held commands on the lagging
    two-track car (``loop.simulate``'s ``actuator_state``: integrating from a lagging measured
    angle would leave them a fraction of their authority)."""
    return "measured" if check_kind(kind) == "single-track" else "command"


def reference_h(f):
    """h of the filter's ellipse on a true state (speed-scheduled ellipses read V)."""
    def h_of(x):
        e = f.ellipse_at(x[2]) if hasattr(f, "ellipse_at") else f.ellipse
        return Ellipse(e["a"], e["b"], e["c"], e["d"]).h(x[1], x[0])
    return h_of


def run_scenario(f, name: str, clockwise: bool = False, filtered: bool = True,
                 driver: TrackingDriver = SCENARIO_DRIVER,
                 plant: str = "single-track") -> tuple[Log, dict]:
    """One scenario run (its asks scaled to f's car) on the ``plant`` kind of car; returns its
    log and summary."""
    vehicle = vehicle_of(f)
    s = scenario(name, vehicle, clockwise, scales=ask_scales(f))
    log = simulate(s.x0, constant_ask(s.handwheel, s.torque), driver, nominal_plant(f, plant),
                   f if filtered else None, s.duration, actuator_state=actuator_state_of(plant))
    summary = summarize(log, reference_h(f), vehicle.steering_ratio)
    summary.update(run=s.label, filter=method_of(f.variant) if filtered else "none")
    return log, summary


def run_scenarios(f, out: Path | None = None, names=SCENARIO_NAMES,
                  progress: bool = False, plant: str = "single-track") -> list[dict]:
    """Every scenario, both directions, with and without f, on the ``plant`` kind of car;
    figures into out if given."""

    results = []
    runs = [(name, cw) for name in names for cw in (False, True)]
    for name, clockwise in tqdm(runs, desc="scenarios", disable=not progress, leave=False):
        log_f, sum_f = run_scenario(f, name, clockwise, True, plant=plant)
        log_u, sum_u = run_scenario(f, name, clockwise, False, plant=plant)
        results += [sum_f, sum_u]
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            ratio = f.vehicle["steering_ratio"]
            label = sum_f["run"]
            plots.phase_intervention(log_f, f.ellipse, ratio,
                                     f"{label}: filter - driver", out / f"{label}-phase.png")
            plots.time_traces(log_f, ratio, f"{label}: filter vs driver",
                              out / f"{label}-traces.png", unfiltered=log_u)
            plots.phase_compare(log_f, log_u, f.ellipse, f"{label}: with and without",
                                out / f"{label}-compare.png")
    return results
