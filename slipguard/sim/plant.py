"""The simulated car as a Python object over its generated C step (generated/slipguard_plant.c)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..codegen.plant import PLANT_DT  # s: the period the C plant was generated for
from ..symbolic.plant import PlantParams
from ..vehicles.config import Vehicle

__all__ = ["PLANT_DT", "Plant"]


class Plant:
    """One simulated car: ``step(x, cmd)`` advances one 5 ms control period (RK4 at 1 kHz).

    x = [r, beta, V, delta, tau]; cmd = [delta_cmd rad, tau_cmd N m], clipped by the plant to
    its actuator ranges (``params.delta_max``, ``params.tau_min``..``params.tau_max``).
    """

    def __init__(self, vehicle: Vehicle, params: PlantParams):
        # the compiled extension, built at install time: imported on first use, so that the
        # package imports (and says what is missing) before it is built
        from .. import _generated

        self.vehicle, self.params = vehicle, params
        self._ffi, self._step = _generated.ffi, _generated.lib.slipguard_plant_step
        self._p = np.array(params.vector(vehicle))
        self._x, self._cmd, self._out = np.zeros(5), np.zeros(2), np.zeros(5)
        fb = self._ffi.from_buffer
        self._views = (fb("double[]", self._x), fb("double[]", self._cmd), fb("double[]", self._p),
                       fb("double[]", self._out))

    def with_friction(self, mu: float) -> "Plant":
        """The same car on a road of friction mu."""
        return Plant(self.vehicle, replace(self.params, mu=mu))

    def step(self, x, cmd) -> np.ndarray:
        """The state one period later."""
        self._x[:] = x
        self._cmd[:] = cmd
        self._step(*self._views)
        return self._out.copy()
