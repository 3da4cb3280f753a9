"""The two-track simulated car as a Python object over its generated C step
(generated/slipguard_two_track.c): a ``Plant`` with wheels, loads and a steering actuator the
filter's model does not have (symbolic/two_track.py, docs/plant.md).

It steps the filter's five states like ``Plant`` does, and keeps the rest of its state (wheel
speeds, lagged accelerations) itself: ``step(x, cmd)`` continues from its own last state when x
is the five states it last returned, and starts a fresh car at x otherwise (wheels rolling free,
loads settled: ``slipguard_two_track_start``), so one object serves the oracle and every filter
of an episode, each run starting from the episode's x0.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..symbolic.plant import PlantParams
from ..symbolic.two_track import NX_TWO_TRACK
from ..vehicles.config import Vehicle
from ..vehicles.two_track import TwoTrackCar

__all__ = ["TwoTrackPlant"]


class _Carried:
    """The full state a car carries from one step to the next, shared by the cars of a road
    whose friction changes (``with_friction``), so the wheels keep spinning across the drop."""

    def __init__(self):
        self.full = np.zeros(NX_TWO_TRACK)
        self.last: np.ndarray | None = None  # the five states last returned


class TwoTrackPlant:
    """One two-track car: ``step(x, cmd)`` advances one 5 ms control period (RK4 at 4 kHz).

    x = [r, beta, V, delta, tau] (what the sensors and the filter see); cmd = [delta_cmd rad,
    tau_cmd N m], clipped to the actuator ranges (``params.delta_max``, ``params.tau_min``..
    ``params.tau_max``). ``full`` is the last full state (wheel speeds, lagged accelerations).
    """

    def __init__(self, vehicle: Vehicle, params: PlantParams, car: TwoTrackCar,
                 _carried: _Carried | None = None):
        # the compiled extension, built at install time: imported on first use, so that the
        # package imports (and says what is missing) before it is built
        from .. import _generated

        self.vehicle, self.params, self.car = vehicle, params, car
        lib = _generated.lib
        self._step_c, self._start_c = lib.slipguard_two_track_step, lib.slipguard_two_track_start
        self._p = np.array(params.vector(vehicle) + car.vector())
        if self._p.size != lib.SLIPGUARD_TWO_TRACK_NP:
            raise RuntimeError("the compiled two-track car takes another parameter vector: "
                               "rebuild the extension (make install)")
        self._carried = _carried if _carried is not None else _Carried()
        self._x5, self._cmd = np.zeros(5), np.zeros(2)
        self._in, self._out = np.zeros(NX_TWO_TRACK), np.zeros(NX_TWO_TRACK)
        fb = _generated.ffi.from_buffer
        self._views = {k: fb("double[]", v) for k, v in (("x5", self._x5), ("cmd", self._cmd),
                                                          ("p", self._p), ("in", self._in),
                                                          ("out", self._out))}

    def with_friction(self, mu: float) -> "TwoTrackPlant":
        """The same car on a road of friction mu, carrying this car's wheels and loads on."""
        return TwoTrackPlant(self.vehicle, replace(self.params, mu=mu), self.car, self._carried)

    @property
    def full(self) -> np.ndarray:
        return self._carried.full.copy()

    def start(self, x) -> np.ndarray:
        """The full state of a fresh car at x (wheels rolling free, loads settled)."""
        self._x5[:] = x
        v = self._views
        self._start_c(v["x5"], v["p"], v["out"])
        return self._out.copy()

    def step_full(self, X, cmd) -> np.ndarray:
        """The full state one period after full state X (nothing carried)."""
        self._in[:] = X
        self._cmd[:] = cmd
        v = self._views
        self._step_c(v["in"], v["cmd"], v["p"], v["out"])
        return self._out.copy()

    def step(self, x, cmd) -> np.ndarray:
        """The five states one period later (module doc: from its own state, or fresh at x)."""
        x = np.asarray(x, float)
        carried = self._carried
        if carried.last is None or not np.array_equal(x, carried.last):
            carried.full = self.start(x)
        carried.full = self.step_full(carried.full, cmd)
        carried.last = carried.full[:5].copy()
        return carried.last.copy()
