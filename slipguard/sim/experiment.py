"""The figure-8 shared-control experiment of the paper's section V-C, emulated.

A scripted driver drifts counterclockwise and clockwise and transitions between them, with too
much torque and too little countersteer, on a car that is *not* the filter's model: the same
single-track model and coupled-slip tire, but longitudinal load transfer (CG height 0.45 m),
friction 10 % below the filter's (0.27 against 0.3), first-order actuator lags (50 ms steering,
30 ms torque) and Gaussian sensor noise at 200 Hz (``loop.SensorNoise``). Then the paper's
post-hoc run (its Figs. 8/9): the same driver asks, replayed on the same car without the filter.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import load_vehicle
from ..symbolic.plant import PlantParams
from .driver import Ask, TrackingDriver, replayed_ask
from .loop import Log, SensorNoise, simulate
from .plant import Plant

# (seconds, handwheel rad, torque N m): turn in, hold a drift with too little countersteer and
# too much torque, lift and flick into the other direction, hold that drift, and again.
FIGURE8_PHASES = (
    (1.0, 0.0, 250.0),
    (2.0, 1.5, 856.0),  # initiate counterclockwise
    (7.0, -1.5, 700.0),  # hold: the drift needs ~ -4.5 rad and ~400 N m
    (1.0, -2.5, 150.0),  # lift, flick right
    (2.0, -1.5, 856.0),  # initiate clockwise
    (7.0, 1.5, 700.0),  # hold clockwise
    (1.0, 2.5, 150.0),  # lift, flick left
)
REPEATS = 3  # 3 x 21 s = 63 s


@dataclass(frozen=True)
class MismatchedCar:
    """The emulated car's differences from the filter's model (stated in the README)."""

    mu: float = 0.27
    h_cg: float = 0.45  # m
    T_delta: float = 0.05  # s
    T_tau: float = 0.03  # s
    tau_range: tuple[float, float] = (0.0, 1000.0)  # N m: drive and cut, no rear braking
    noise: SensorNoise = SensorNoise()

    def plant(self, vehicle, delta_max: float) -> Plant:
        """The plant with these differences."""
        return Plant(vehicle, PlantParams(mu=self.mu, h_cg=self.h_cg, T_delta=self.T_delta,
                                          T_tau=self.T_tau, delta_max=delta_max,
                                          tau_min=self.tau_range[0],
                                          tau_max=self.tau_range[1]))


def figure8_ask(phases=FIGURE8_PHASES, repeats: int = REPEATS) -> tuple[Ask, float]:
    """The scripted driver's asks over time, and the script's length [s]."""
    schedule = [p for _ in range(repeats) for p in phases]
    ends = np.cumsum([p[0] for p in schedule])

    def ask(t, x):
        k = min(int(np.searchsorted(ends, t, side="right")), len(schedule) - 1)
        return schedule[k][1], schedule[k][2]
    return ask, float(ends[-1])


def run_experiment(f, car: MismatchedCar = MismatchedCar(), seed: int = 1,
                   driver: TrackingDriver = TrackingDriver(T_steer=0.1, T_torque=0.1),
                   v0: float = 7.0, progress: bool = False) -> tuple[Log, Log]:
    """(filtered run, post-hoc unfiltered replay of the same asks) on the mismatched car."""
    vehicle = load_vehicle(f.vehicle_file).vehicle
    plant = car.plant(vehicle, f.envelope["delta_max"])
    ask, duration = figure8_ask()
    x0 = np.array([0.0, 0.0, v0, 0.0, 0.0])
    filtered = simulate(x0, ask, driver, plant, f, duration, car.noise, seed,
                        "figure 8, filtered" if progress else None)
    replay = replayed_ask(filtered.t, filtered.ask[:, 0], filtered.ask[:, 1])
    unfiltered = simulate(x0, replay, driver, plant, None, duration, car.noise, seed,
                          "figure 8, replayed without filter" if progress else None)
    return filtered, unfiltered
