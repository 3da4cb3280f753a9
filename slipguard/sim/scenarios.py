"""The paper's three simulated scenarios (section V-B), counterclockwise and mirrored clockwise.

Each starts at 7 m/s with delta = tau = 0 unless stated and holds one driver ask (MARTY's
numbers; on another car scaled by ``sim.scaling.ask_scales``):
- initiation: near the origin, ask 1.5 rad handwheel and 856 N m;
- equilibrium: at the model's drift equilibrium at (beta, r) = (-0.44, 0.44), with the speed,
  steering and torque it needs (solved from the filter's model), ask -1.5 rad and 700 N m;
- transition: at (beta, r) = (-0.98, 0.15), ask 1.5 rad and 800 N m.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..symbolic.drift import solve_drift
from ..vehicles.config import Vehicle

SCENARIO_NAMES = ("initiation", "equilibrium", "transition")
MIRROR = np.array([-1.0, -1.0, 1.0, -1.0, 1.0])  # clockwise: r, beta, delta change sign


@dataclass(frozen=True)
class Scenario:
    """Start state, the held ask, the run length."""

    name: str
    x0: np.ndarray  # [r, beta, V, delta, tau]
    handwheel: float  # rad
    torque: float  # N m
    duration: float  # s
    clockwise: bool = False

    @property
    def label(self) -> str:
        """e.g. 'initiation-ccw'."""
        return f"{self.name}-{'cw' if self.clockwise else 'ccw'}"


def drift_equilibrium(vehicle: Vehicle, beta: float, r: float) -> np.ndarray:
    """(V, delta, tau) with r_dot = beta_dot = V_dot = 0 at (beta, r), from the model."""
    z, left, msg = solve_drift(vehicle, beta, [7.0, -0.3 * np.sign(r), 400.0], r=r)
    if left > 1e-8:
        raise RuntimeError(f"no drift equilibrium at beta={beta}, r={r}: {msg}")
    return z


def scenario(name: str, vehicle: Vehicle, clockwise: bool = False, duration: float = 10.0,
             v0: float = 7.0, scales: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> Scenario:
    """One of the paper's scenarios for ``vehicle``; its asks (the numbers above, MARTY's) times
    ``scales`` = (speed, steering, torque) for another car (``sim.scaling.ask_scales``: exactly
    1 on MARTY). The equilibrium starts at the car's own drift equilibrium at the same (beta, r)."""
    speed, steer, torque = scales
    if name == "initiation":
        x0, hw, tq = np.array([0.0, 0.0, v0 * speed, 0.0, 0.0]), 1.5 * steer, 856.0 * torque
    elif name == "equilibrium":
        V, delta, tau = drift_equilibrium(vehicle, -0.44, 0.44)
        x0, hw, tq = np.array([0.44, -0.44, V, delta, tau]), -1.5 * steer, 700.0 * torque
    elif name == "transition":
        x0, hw, tq = (np.array([0.15, -0.98, v0 * speed, 0.0, 0.0]), 1.5 * steer,
                      800.0 * torque)
    else:
        raise ValueError(f"unknown scenario {name!r}; one of {SCENARIO_NAMES}")
    if clockwise:
        x0, hw = x0 * MIRROR, -hw
    return Scenario(name, x0, hw, tq, duration, clockwise)
