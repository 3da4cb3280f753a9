"""``slipguard.ScheduledFilter``: the filter scheduled on speed and friction, mu an input.

Same as ``SafetyFilter`` but every call takes the host's friction estimate mu, which enters
both the model and the ellipse (a, b, c, d)(V, mu); the ellipse depends on V, so the barrier's
Lie derivatives carry dh/dV * V_dot. Outside the schedule's fitted range mu is held at the
range's edge and the output is still filtered; ``info.schedule_status`` is then
``ERR_SCHEDULE_RANGE`` on every call, and ``info.status`` is ``ERR_SCHEDULE_RANGE`` too unless
another check (a bad state or request) owns it: the two are reported side by side, so neither
hides the other.
"""
from __future__ import annotations

from types import MappingProxyType

import numpy as np

from ..codegen.status import Status, describe
from ..symbolic.schedule_file import load_schedule, schedule_path_for
from ..symbolic.schedule_form import scheduled_ellipse
from ..vehicles.config import Envelope, Vehicle
from ..vehicles.provenance import check_inputs, schedule_inputs
from .filter import _STATUS, NTERMS, NU, NX, SafetyFilter, StepInfo, _matrix, _vector
from .library import bounded_prefix, committed


class ScheduledFilter(SafetyFilter):
    """The compiled scheduled filter of the default vehicle (prefix slipguard_sched_: the
    look-ahead method's rollout at the host's mu); ``ScheduledFilter.bounded()`` the one-step
    filter's, whose ellipse is scheduled on speed and friction."""

    _SCHEDULED_BUILD = True  # from_config makes the file's scheduled build

    def __init__(self, compiled=None):
        super().__init__(compiled if compiled is not None else committed("slipguard_sched_"))
        if not self._c.record.get("scheduled"):
            raise ValueError(f"{self.prefix}: not a scheduled build")
        self._schedule = None  # the look-ahead method schedules no ellipse: its rollout takes mu
        if self.variant != "backup":
            path = schedule_path_for(self.name)
            self._schedule = load_schedule(path)
            # the schedule file must still be the one of the car this C was generated for
            rec = self._c.record
            check_inputs(path, self._schedule, schedule_inputs(Vehicle(**rec["vehicle"]),
                                                               Envelope(**rec["envelope"])),
                         self.vehicle_file, "make schedule, then make codegen and make install")

    @classmethod
    def bounded(cls) -> "ScheduledFilter":
        """The committed scheduled one-step filter (vehicles/marty-bounded.toml's)."""
        return cls(committed(bounded_prefix() + "sched_"))

    @property
    def schedule_range(self) -> MappingProxyType:
        """The fitted range: v_lo, v_hi [m/s], mu_lo, mu_hi [-] and the hold's constants."""
        return MappingProxyType(self._c.record["schedule_range"])

    def ellipse_at(self, V: float, mu: float | None = None) -> dict:
        """(a, b, c, d) of the scheduled ellipse at speed V [m/s], friction mu (default: the
        vehicle file's), as the C code evaluates it (before d_margin). The look-ahead method's:
        the vehicle file's ellipse at every V and mu (only its rollout's model takes mu)."""
        if self._schedule is None:
            return {k: float(self._c.record["ellipse"][k]) for k in "abcd"}
        mu = self.vehicle["mu"] if mu is None else mu
        a, b, c, d = (float(v) for v in scheduled_ellipse(V, mu, self._schedule))
        return {"a": a, "b": b, "c": c, "d": d}

    @property
    def ellipse(self) -> MappingProxyType:
        """The scheduled ellipse at (v_ref, the vehicle file's mu)."""
        return MappingProxyType(self.ellipse_at(self.envelope["v_ref"]))

    def step(self, x, u_des, mu: float) -> tuple[np.ndarray, StepInfo]:
        """Filter one request at friction estimate mu [-]; see SafetyFilter.step."""
        xa, ua = _vector(x, NX, "x"), _vector(u_des, NU, "u_des")
        fb = self._ffi.from_buffer
        self._step(fb("double[]", xa), fb("double[]", ua), float(mu), self._out_c, self._info_c)
        return self._answer()

    def _answer(self) -> tuple[np.ndarray, StepInfo]:
        """The output and StepInfo of the last C call, from the instance's buffers."""
        h, lfh, lf2h, lglfh, slack, active, clipped, status, blend, sched = (
            self._info_buf.item())
        return self._out_buf.copy(), StepInfo(h, lfh, lf2h, lglfh, slack, active,
                                              clipped == 1, _STATUS[status], blend,
                                              _STATUS[sched])

    def step_floor(self, x, u_des, mu: float, blend_floor: float) -> tuple[np.ndarray, StepInfo]:
        """``step`` with a lower bound on the blend factor (C ``filter_step_floor``): the
        blend law at lambda = max(its own, blend_floor), for a caller that holds the blend
        between periods as ``FrictionAwareFilter`` does. A blend_floor outside [0, 1] (or NaN)
        is taken as 0 with ERR_REQUEST_RANGE. Look-ahead builds with the blend law only
        (ValueError for the others)."""
        if not hasattr(self._c.lib, self._c.prefix + "filter_step_floor"):
            raise ValueError(f"{self._c.prefix}: step_floor needs the look-ahead method's "
                             "blend law")
        xa, ua = _vector(x, NX, "x"), _vector(u_des, NU, "u_des")
        fb = self._ffi.from_buffer
        self._c.function("filter_step_floor")(fb("double[]", xa), fb("double[]", ua), float(mu),
                                              float(blend_floor), self._out_c, self._info_c)
        return self._answer()

    def step_batch(self, X, U, mu) -> tuple[np.ndarray, np.ndarray]:
        """N requests in one C loop; mu a scalar or (N,) estimates. ``info`` has the fields of
        SafetyFilter.step_batch plus schedule_status."""
        Xa, Ua = _matrix(X, NX, "X"), _matrix(U, NU, "U")
        if Xa.shape[0] != Ua.shape[0]:
            raise ValueError(f"X and U need the same number of rows ({Xa.shape[0]} != "
                             f"{Ua.shape[0]})")
        n = Xa.shape[0]
        mus = np.ascontiguousarray(np.broadcast_to(np.asarray(mu, float), (n,)))
        out = np.zeros((n, NU))
        info = np.zeros(n, dtype=self._info_dtype)
        self._run_batch(n, self._ptr(Xa), self._ptr(Ua), self._ptr(mus), self._ptr(out),
                        self._info_ptr(info))
        return out, info

    def terms(self, x, mu: float) -> tuple[float, float, float, np.ndarray]:
        """(h, L_f h, L_f^2 h, L_gL_f h) at x and mu; ValueError on a state out of range."""
        xa = _vector(x, NX, "x")
        out = np.zeros(NTERMS)
        status = self._terms(self._ptr(xa), float(mu), self._ptr(out))
        if status not in (Status.OK, Status.ERR_SCHEDULE_RANGE):
            raise ValueError(f"terms: state {xa.tolist()} rejected: {describe(status)}")
        return float(out[0]), float(out[1]), float(out[2]), out[3:5].copy()

    def dynamics(self, x, mu: float) -> np.ndarray:
        """f(x) at friction mu; ValueError on a state out of range."""
        xa = _vector(x, NX, "x")
        out = np.zeros(NX)
        status = self._dynamics(self._ptr(xa), float(mu), self._ptr(out))
        if status not in (Status.OK, Status.ERR_SCHEDULE_RANGE):
            raise ValueError(f"dynamics: state {xa.tolist()} rejected: {describe(status)}")
        return out
