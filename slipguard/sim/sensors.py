"""What a production filter's sensor path adds to the simulator's noise: a constant bias per
episode and a few ticks of latency, applied to the measurement the filter sees (``SensorPath``);
and a host that low-passes its measurements before the filter (``Smoothed``)."""
from __future__ import annotations

from collections import deque

import numpy as np


class SensorPath:
    """Wraps a filter: each ``step(x_meas, u_des, **kw)`` hands the inner filter the measured
    r, beta, V of ``latency`` ticks ago (the first ticks repeat the first measurement) plus
    ``bias`` (r, beta, V offsets), and the current delta, tau (the commands the host holds:
    the host knows them without delay). Everything else is the inner filter's. One per run."""

    def __init__(self, filt, bias=(0.0, 0.0, 0.0), latency: int = 0):
        if latency < 0:
            raise ValueError(f"latency is a number of ticks >= 0, not {latency}")
        self.filt, self.latency = filt, int(latency)
        self.bias = np.asarray(bias, float)
        self._past: deque = deque(maxlen=self.latency + 1)
        self.seen: list[np.ndarray] = []  # what the inner filter was given (for tests)
        self.record = False
        self.last_x: np.ndarray | None = None  # what the inner filter was given last

    @property
    def dt(self) -> float:
        return self.filt.dt

    def measurement(self, x_meas) -> np.ndarray:
        """The state the inner filter sees for this tick's measurement x_meas."""
        x_meas = np.asarray(x_meas, float)
        self._past.append(x_meas[:3].copy())
        old = self._past[0]  # latency ticks ago once the buffer is full
        return np.concatenate([old + self.bias, x_meas[3:5]])

    def step(self, x_meas, u_des, **kw):
        x = self.measurement(x_meas)
        self.last_x = x
        if self.record:
            self.seen.append(x)
        return self.filt.step(x, u_des, **kw)


class Smoothed:
    """A host that low-passes its measurements before the filter: each ``step(x, u_des, **kw)``
    hands the inner filter r, beta, V after a first-order lag of time constant ``tau`` [s] at
    the filter's period (x_hat += dt / (tau + dt) * (x - x_hat), started at the first
    measurement), and delta, tau as given. ``reset`` restarts it (and the inner filter, if it
    has a state). For weighing a pre-filter against the noise it removes and the lag it adds."""

    def __init__(self, filt, tau: float):
        if not tau >= 0.0:
            raise ValueError(f"tau is a time constant >= 0 s, not {tau}")
        self.filt, self.tau = filt, float(tau)
        self.gain = filt.dt / (self.tau + filt.dt)
        self._x_hat: np.ndarray | None = None

    @property
    def dt(self) -> float:
        return self.filt.dt

    def __getattr__(self, name):  # everything else (vehicle, limits, ...) is the inner filter's
        filt = self.__dict__.get("filt")
        if filt is None:  # (before __init__ has run, e.g. while unpickling)
            raise AttributeError(name)
        return getattr(filt, name)

    def reset(self) -> None:
        self._x_hat = None
        if hasattr(self.filt, "reset"):
            self.filt.reset()

    def step(self, x, u_des, **kw):
        x = np.asarray(x, float)
        if self._x_hat is None or not np.all(np.isfinite(self._x_hat)) or self.tau == 0.0:
            self._x_hat = x[:3].copy()  # (tau = 0: the measurement itself, bit for bit)
        else:
            self._x_hat = self._x_hat + self.gain * (x[:3] - self._x_hat)
        return self.filt.step(np.concatenate([self._x_hat, x[3:5]]), u_des, **kw)
