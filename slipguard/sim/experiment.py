"""The figure-8 shared-control experiment of the paper's section V-C, emulated.

A scripted driver drifts counterclockwise and clockwise and transitions between them, with too
much torque and too little countersteer, on a car that is *not* the filter's model: the same
single-track model and coupled-slip tire, but longitudinal load transfer (CG height 0.45 m),
friction 10 % below the filter's (0.27 against 0.3), first-order actuator lags (50 ms steering,
30 ms torque) and Gaussian sensor noise at 200 Hz (``loop.SensorNoise``). Because the actuators lag, the driver model, the filter and the
command integrator read the held commands as delta and tau (``simulate(actuator_state=
"command")``); r, beta and V are measured. Then the paper's
post-hoc run (its Figs. 8/9): the same driver asks, replayed on the same car without the filter.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..symbolic.plant import MOTOR_TAU_RANGE, PlantParams
from .driver import PAPER_DRIVER, Ask, TrackingDriver, phased_ask, replayed_ask
from .loop import Log, SensorNoise, simulate
from .plants import car_for, make_plant
from .scaling import vehicle_of


# (seconds, handwheel rad, torque N m). 2 s straight, then six 10 s phases alternating
# counterclockwise and clockwise: a transition (no torque, 8 rad of handwheel into the new
# direction, 2 s; none before the first), a kick (1.5 rad at 800 N m, 856 N m the first time,
# 2.5 s), then a hold with too little countersteer and too much torque (-1.5 rad and 700 N m,
# where the drift needs about -4.5 rad and 415 N m; mirrored for clockwise), 5.5 s.
# Softer or shorter lifts did not transition the car (measured while tuning the script).
def _figure8_schedule(n_phases: int = 6) -> list[tuple[float, float, float]]:
    schedule = [(2.0, 0.0, 150.0)]
    for k in range(n_phases):
        s = 1.0 if k % 2 == 0 else -1.0  # +1: counterclockwise
        if k > 0:
            schedule.append((2.0, 8.0 * s, 0.0))
        schedule.append((2.5, 1.5 * s, 856.0 if k == 0 else 800.0))
        schedule.append((5.5, -1.5 * s, 700.0))
    return schedule


FIGURE8_SCHEDULE = tuple(_figure8_schedule())
# drift transitions the script asks for (six drifts, alternating): what ``metrics.transitions``
# counts on a run that follows it
FIGURE8_TRANSITIONS = 5


@dataclass(frozen=True)
class MismatchedCar:
    """The emulated car's differences from the filter's model (stated in docs/results.md, "The figure-8 emulation")."""

    mu: float = 0.27
    h_cg: float = 0.45  # m
    T_delta: float = 0.05  # s
    T_tau: float = 0.03  # s
    tau_range: tuple[float, float] = MOTOR_TAU_RANGE  # N m: drive and cut, no rear braking
    noise: SensorNoise = SensorNoise()

    def plant(self, vehicle, delta_max: float, kind: str = "single-track", car=None):
        """The plant of kind ``kind`` (sim.plants; ``car`` the two-track car's numbers) with
        these differences."""
        return make_plant(kind, vehicle,
                          PlantParams(mu=self.mu, h_cg=self.h_cg, T_delta=self.T_delta,
                                      T_tau=self.T_tau, delta_max=delta_max,
                                      tau_min=self.tau_range[0], tau_max=self.tau_range[1]),
                          car)


def figure8_ask(schedule=FIGURE8_SCHEDULE) -> tuple[Ask, float]:
    """The scripted driver's asks over time, and the script's length [s]."""
    return phased_ask(schedule)


def run_experiment(f, car: MismatchedCar = MismatchedCar(), seed: int = 1,
                   driver: TrackingDriver = PAPER_DRIVER,
                   v0: float = 7.0, progress: bool = False,
                   plant: str = "single-track") -> tuple[Log, Log]:
    """(filtered run, post-hoc unfiltered replay of the same asks) on the mismatched car, of
    kind ``plant`` (sim.plants: the two-track car has the same differences on top of its own
    structure)."""
    vehicle = vehicle_of(f)
    plant = car.plant(vehicle, f.envelope["delta_max"], plant, car_for(plant, f))
    ask, duration = figure8_ask()
    x0 = np.array([0.0, 0.0, v0, 0.0, 0.0])
    filtered = simulate(x0, ask, driver, plant, f, duration, car.noise, seed,
                        "figure 8, filtered" if progress else None, actuator_state="command")
    replay = replayed_ask(filtered.t, filtered.ask[:, 0], filtered.ask[:, 1])
    unfiltered = simulate(x0, replay, driver, plant, None, duration, car.noise, seed,
                          "figure 8, replayed without filter" if progress else None,
                          actuator_state="command")
    return filtered, unfiltered
