"""What a production filter's sensor path adds to the simulator's noise: a constant bias per
episode and a few ticks of latency, applied to the measurement the filter sees."""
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
