"""Driver models: what the driver asks for (handwheel angle, torque) and the rates it becomes.

A driver *asks* for a handwheel angle [rad] and a rear torque [N m] over time (a script). The
stated driver model turns the ask into the requested rates the filter sees, by first-order
tracking of the ask from the measured steering and torque:
    delta_dot_d = (handwheel / ratio - delta) / T_steer,   tau_dot_d = (torque - tau) / T_torque.
The ratio (handwheel / road-wheel angle) is the car's: the vehicle file's ``steering_ratio``.
A driver made without one takes it from the car it drives (``for_vehicle``, which ``simulate``
calls with the plant's vehicle); it has no default of its own.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

Ask = Callable[[float, np.ndarray], tuple[float, float]]  # (t, measured x) -> (handwheel, torque)


@dataclass(frozen=True)
class TrackingDriver:
    """First-order tracking of the ask with time constants T_steer, T_torque [s]; steering_ratio
    None: the car's (set by ``for_vehicle``)."""

    steering_ratio: float | None = None
    T_steer: float = 0.1
    T_torque: float = 0.1

    def for_vehicle(self, vehicle) -> "TrackingDriver":
        """This driver in ``vehicle`` (a ``config.Vehicle`` or a filter's ``f.vehicle`` mapping):
        its steering ratio is the vehicle's unless one was given explicitly."""
        if self.steering_ratio is not None:
            return self
        ratio = vehicle["steering_ratio"] if hasattr(vehicle, "keys") else vehicle.steering_ratio
        return replace(self, steering_ratio=float(ratio))

    def rates(self, handwheel: float, torque: float, x_meas) -> np.ndarray:
        """Requested [delta_dot rad/s, tau_dot N m/s] for the ask at the measured state."""
        if self.steering_ratio is None:
            raise ValueError("TrackingDriver has no steering ratio: bind it to the car first "
                             "(driver.for_vehicle(vehicle))")
        return np.array([(handwheel / self.steering_ratio - x_meas[3]) / self.T_steer,
                         (torque - x_meas[4]) / self.T_torque])



# The driver of the paper's scenarios, the figure-8 and the campaign: both asks tracked with a
# 0.1 s time constant (docs/results.md, "Simulation").
PAPER_DRIVER = TrackingDriver(T_steer=0.1, T_torque=0.1)

def constant_ask(handwheel: float, torque: float) -> Ask:
    """The paper's scenario drivers: one handwheel angle and one torque, held."""
    return lambda t, x: (handwheel, torque)


def phased_ask(phases) -> tuple[Ask, float]:
    """A script of held asks: ``phases`` = ((duration s, handwheel rad, torque N m), ...), each
    held for its duration, the last one held on after the script ends. Returns the ask and the
    script's length [s]."""
    ends = np.cumsum([p[0] for p in phases])

    def ask(t, x):
        k = min(int(np.searchsorted(ends, t, side="right")), len(phases) - 1)
        return phases[k][1], phases[k][2]
    return ask, float(ends[-1])


def replayed_ask(times: np.ndarray, handwheel: np.ndarray, torque: np.ndarray) -> Ask:
    """Replay logged asks (zero-order hold on the log's time base)."""
    def ask(t, x):
        k = min(int(np.searchsorted(times, t + 1e-9, side="right")) - 1, len(times) - 1)
        k = max(k, 0)
        return float(handwheel[k]), float(torque[k])
    return ask
