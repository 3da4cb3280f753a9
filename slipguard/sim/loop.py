"""The closed loop: car at 1 kHz (RK4), filter at 200 Hz with zero-order hold, driver in front.

Each 5 ms tick: the sensors read the car (plus optional noise); the driver model turns its ask
into requested rates; the filter (if any) bends them; the command is the rate integrated over
one period from the measured angle and torque (delta_cmd = delta + delta_dot dt, the paper's
finite differences); the car's actuators take it (ideal, or with lags) for one period.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from .driver import Ask, TrackingDriver
from .plant import PLANT_DT, Plant

SPIN_BETA = 1.2  # rad (69 deg): a car past this sideslip has spun out
STOP_BETA = 1.5  # rad: integration stops here (the model means nothing near 90 deg)


@dataclass(frozen=True)
class SensorNoise:
    """Gaussian noise added to each measured state at 200 Hz: std of r [rad/s], beta [rad],
    V [m/s], delta [rad], tau [N m]."""

    std: tuple[float, float, float, float, float] = (0.01, 0.005, 0.05, 0.002, 5.0)


NO_NOISE = SensorNoise((0.0,) * 5)  # perfect sensors: the true state, every tick


@dataclass
class Log:
    """One run at the control rate (arrays of length n)."""

    t: np.ndarray  # s, start of each tick
    x: np.ndarray  # (n, 5) true state at the start of each tick
    x_meas: np.ndarray  # (n, 5) what the sensors read
    ask: np.ndarray  # (n, 2) the driver's ask: handwheel [rad], torque [N m]
    driver_cmd: np.ndarray  # (n, 2) the driver's own command [rad road wheel, N m]: its model
    #                        integrated on itself from the start, whatever the filter did
    u_des: np.ndarray  # (n, 2) requested rates
    u: np.ndarray  # (n, 2) rates after the filter (= u_des without one)
    cmd_des: np.ndarray  # (n, 2) the command the request alone would give
    cmd: np.ndarray  # (n, 2) the command sent
    h: np.ndarray  # filter's h (NaN without a filter)
    active: np.ndarray  # barrier constraint active
    recovery: np.ndarray  # the output was the recovery policy (look-ahead method)
    clipped: np.ndarray  # the barrier was inactive and the actuator box changed the request
    blend: np.ndarray  # blend factor toward the recovery policy [0, 1] (0 without one)
    x_filter: np.ndarray  # (n, 5) the state the filter was handed (after a SensorPath's bias
    #                      and latency; x_meas without one)
    slack: np.ndarray
    status: np.ndarray
    step_ns: np.ndarray  # wall time of each filter call from Python [ns]
    stopped: bool = False  # integration stopped at |beta| >= STOP_BETA
    meta: dict = field(default_factory=dict)


def simulate(x0, ask: Ask, driver: TrackingDriver, plant: Plant, filt=None, duration=10.0,
             noise: SensorNoise | None = None, seed: int = 0, progress: str | None = None,
             actuator_state: str = "measured", mu_estimate=None) -> Log:
    """Run one closed loop from x0 for ``duration`` seconds; ``filt=None`` runs unfiltered.

    ``actuator_state`` says what the driver model, the filter and the command integrator take
    as the current steering angle and torque: "measured" (the sensors; the paper's
    delta_cmd = delta + delta_dot dt) or "command" (the previous command, which the host holds:
    with lagging actuators the measured angle trails the command, and integrating from it would
    leave driver and filter with ~dt/T_lag of their authority).
    ``progress``: a label to show a progress bar (tqdm, in simulated seconds) under.
    ``plant`` may also be a function of time returning the car (a road whose grip changes);
    ``mu_estimate(t)`` gives a scheduled filter the host's friction estimate at each tick.
    A driver without a steering ratio takes the car's (``plant.vehicle.steering_ratio``, the
    vehicle file's); the ratio used is in ``log.meta["steering_ratio"]``.
    """
    plant_at = plant if callable(plant) and not isinstance(plant, Plant) else (lambda t: plant)
    plant = plant_at(0.0)
    driver = driver.for_vehicle(plant.vehicle)
    if actuator_state not in ("measured", "command"):
        raise ValueError(f"actuator_state must be 'measured' or 'command', not {actuator_state!r}")
    dt = PLANT_DT  # the generated car's period, which must be the filter's control period
    if filt is not None and not math.isclose(getattr(filt, "dt", dt), dt, rel_tol=1e-12):
        raise ValueError(f"the filter was generated for a control period of {filt.dt} s, the "
                         f"simulated car steps {dt} s")
    n = int(round(duration / dt))
    rng = np.random.default_rng(seed)
    rows = {k: np.full((n, 5), np.nan) for k in ("x", "x_meas")}
    rows.update({k: np.full((n, 2), np.nan)
                 for k in ("ask", "driver_cmd", "u_des", "u", "cmd_des", "cmd")})
    h, slack, step_ns = np.full(n, np.nan), np.zeros(n), np.zeros(n)
    active, status = np.zeros(n, bool), np.zeros(n, int)
    recovery, clipped, blend = np.zeros(n, bool), np.zeros(n, bool), np.zeros(n)
    rows["x_filter"] = np.full((n, 5), np.nan)
    x = np.array(x0, float)
    held = x[3:5].copy()  # the commands the host holds (used with actuator_state="command")
    own = x.copy()  # the driver's own command, as if nothing stood between driver and car
    lo = np.array([-plant.params.delta_max, plant.params.tau_min])
    hi = np.array([plant.params.delta_max, plant.params.tau_max])
    stopped, last = False, n
    bar = None
    if progress:
        bar = tqdm(total=round(duration), desc=progress, unit="sim s", leave=False)
    for k in range(n):
        if bar is not None and k % 200 == 0 and k:
            bar.update(1)
        t = k * dt
        xm = x + rng.normal(0.0, noise.std) if noise is not None else x.copy()
        if actuator_state == "command":
            xm[3:5] = held
        hw, tq = ask(t, xm)
        u_des = driver.rates(hw, tq, xm)
        driver_cmd = np.clip(own[3:5] + driver.rates(hw, tq, own) * dt, lo, hi)
        own[3:5] = driver_cmd
        if filt is not None:
            t0 = time.perf_counter_ns()
            if mu_estimate is None:
                u, info = filt.step(xm, u_des)
            else:
                u, info = filt.step(xm, u_des, mu=mu_estimate(t))
            step_ns[k] = time.perf_counter_ns() - t0
            h[k], slack[k], active[k], status[k] = info.h, info.slack, info.active, info.status
            recovery[k], clipped[k] = info.recovery, info.clipped
            blend[k] = getattr(info, "blend", float(info.recovery))
            rows["x_filter"][k] = getattr(filt, "last_x", xm)
        else:
            u = u_des
        cmd_des = xm[3:5] + u_des * dt
        cmd = xm[3:5] + u * dt
        held = np.clip(cmd, lo, hi)  # what the actuators are asked for, within their ranges
        if filt is None:
            rows["x_filter"][k] = xm
        for key, value in (("x", x), ("x_meas", xm), ("ask", (hw, tq)),
                           ("driver_cmd", driver_cmd), ("u_des", u_des),
                           ("u", u), ("cmd_des", cmd_des), ("cmd", cmd)):
            rows[key][k] = value
        x = plant_at(t).step(x, cmd)
        if abs(x[1]) >= STOP_BETA or not np.all(np.isfinite(x)):
            stopped, last = True, k + 1
            break
    if bar is not None:
        bar.close()
    cut = slice(0, last)
    return Log(t=np.arange(n)[cut] * dt, **{k: v[cut] for k, v in rows.items()}, h=h[cut],
               active=active[cut], recovery=recovery[cut], clipped=clipped[cut],
               blend=blend[cut], slack=slack[cut], status=status[cut], step_ns=step_ns[cut],
               stopped=stopped, meta={"steering_ratio": driver.steering_ratio, "dt": dt})
