"""What is physically possible: the recovery an ideal host would command from the start.

From the episode's first tick, on the true car and road, the steering command is driven toward
-delta_max sgn r (sgn of the true yaw rate, re-read every tick) no faster than the steering
actuator's rate limit (the vehicle file's [limits] delta_rate_max), the car's own steering lag
acting through the plant, and the torque command is zero at once (the car's torque lag acting).
An episode the oracle does not spin is one a filter could have saved.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from .loop import SPIN_BETA, STOP_BETA
from .plant import PLANT_DT, Plant


def oracle_run(x0, plant: Plant | Callable[[float], Plant], duration: float,
               delta_rate_max: float) -> np.ndarray:
    """The true states at the start of each tick (n, 5) under the oracle's recovery; stops
    early at |beta| >= STOP_BETA. ``plant`` may be a function of time (a road that changes)."""
    plant_at = plant if callable(plant) and not isinstance(plant, Plant) else (lambda t: plant)
    dt = PLANT_DT
    n = int(round(duration / dt))
    delta_max = plant_at(0.0).params.delta_max
    x = np.array(x0, float)
    held = float(x[3])  # the steering command the host holds
    step = delta_rate_max * dt
    rows = []
    for k in range(n):
        t = k * dt
        rows.append(x.copy())
        target = -delta_max * np.sign(x[0])
        held = float(np.clip(held + np.clip(target - held, -step, step), -delta_max, delta_max))
        x = plant_at(t).step(x, np.array([held, 0.0]))
        if abs(x[1]) >= STOP_BETA or not np.all(np.isfinite(x)):
            rows.append(x.copy())
            break
    return np.array(rows)


def oracle_saves(x0, plant, duration: float, delta_rate_max: float) -> bool:
    """True if the oracle's recovery keeps |beta| < SPIN_BETA for the whole episode."""
    xs = oracle_run(x0, plant, duration, delta_rate_max)
    return bool(np.all(np.isfinite(xs)) and np.max(np.abs(xs[:, 1])) < SPIN_BETA)
