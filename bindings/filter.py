"""``slipguard.SafetyFilter``: the compiled C filter as a Python object.

The wrapper checks shapes and hands numpy buffers to C; it adds no arithmetic of its own.
``step_batch`` is one C loop over the rows.
"""
from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..codegen.status import ACTIVE_RECOVERY, Status, describe
from ..symbolic.interface import NU, NX, TERM_NAMES
from ..vehicles.config import recorded_path
from .library import CompiledFilter, bounded_prefix, build, committed

NTERMS = len(TERM_NAMES)


class StepInfo:
    """What one filter step reports; units as in the C header.

    h [-], lfh [1/s], lf2h [1/s^2], lglfh (2,) [per rad/s, per N m/s], slack [1/s^2],
    active (the barrier changed the answer: the constraint bound it, or the look-ahead filter
    blended toward its recovery policy), recovery (look-ahead filter: the output is the
    recovery policy itself; C's active == ACTIVE_RECOVERY), blend (look-ahead filter: the blend
    factor toward the recovery policy, in [0, 1]; 0 for the other variants), clipped (the barrier
    was inactive and the actuator box changed the request; always False for the paper's
    variant), status (a
    ``slipguard.Status``), schedule_status (scheduled filter only: the schedule check on its
    own, ``Status.OK`` or ``Status.ERR_SCHEDULE_RANGE``; None for a fixed filter).
    """

    __slots__ = ("h", "lfh", "lf2h", "_lglfh", "slack", "active", "recovery", "clipped",
                 "status", "blend", "schedule_status")

    def __init__(self, h, lfh, lf2h, lglfh, slack, active, clipped, status, blend=0.0,
                 schedule_status=None):
        """``active`` is C's int: 0, 1, or ACTIVE_RECOVERY (the look-ahead method's recovery)."""
        self.h, self.lfh, self.lf2h, self._lglfh = h, lfh, lf2h, lglfh
        self.slack, self.clipped, self.status, self.blend = slack, clipped, status, blend
        self.active, self.recovery = active != 0, active == ACTIVE_RECOVERY
        self.schedule_status = schedule_status

    @property
    def lglfh(self) -> np.ndarray:
        """L_g L_f h, (2,)."""
        return np.array(self._lglfh)

    @property
    def ok(self) -> bool:
        """True when the step had no complaint about its inputs."""
        return self.status == Status.OK

    def __repr__(self) -> str:
        sched = ("" if self.schedule_status is None
                 else f", schedule_status={self.schedule_status!r}")
        return (f"StepInfo(h={self.h!r}, lfh={self.lfh!r}, lf2h={self.lf2h!r}, "
                f"lglfh={list(self._lglfh)!r}, slack={self.slack!r}, active={self.active!r}, "
                f"recovery={self.recovery!r}, blend={self.blend!r}, clipped={self.clipped!r}, "
                f"status={self.status!r}{sched})")


class FilterCallError(RuntimeError):
    """The C filter refused a call as a whole (bad pointer or count): a bug in the caller."""


def info_dtype(ffi, info_type: str) -> np.dtype:
    """A numpy dtype with the layout of the C struct ``info_type``, field by field from cffi
    (names, offsets and size as the compiler laid them out)."""
    names, formats, offsets = [], [], []
    for name, field in ffi.typeof(info_type).fields:
        ctype = field.type
        item = ctype.item if ctype.kind == "array" else ctype
        fmt = f"{_SCALAR[item.cname]}{ffi.sizeof(item)}"
        if ctype.kind == "array":
            fmt = (fmt, ctype.length)
        names.append(name)
        formats.append(fmt)
        offsets.append(field.offset)
    return np.dtype({"names": names, "formats": formats, "offsets": offsets,
                     "itemsize": ffi.sizeof(info_type)})


_SCALAR = {"double": "f", "float": "f", "int": "i"}  # numpy kind of each C field type


_STATUS = {int(s): s for s in Status}
_F8 = np.dtype(np.float64)
_SHAPE_X, _SHAPE_U = (NX,), (NU,)


def _numbers(value, what: str) -> np.ndarray:
    """value as a contiguous float64 array; anything but ints and floats is refused."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nesting
        raise ValueError(f"{what} must be an array of numbers ({exc})") from None
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{what} must hold numbers, got dtype {arr.dtype}")
    return np.ascontiguousarray(arr, dtype=np.float64)


def _vector(value, n: int, what: str) -> np.ndarray:
    arr = _numbers(value, what)
    if arr.shape != (n,):
        raise ValueError(f"{what} must have shape ({n},), got {arr.shape}")
    return arr


def _matrix(value, n: int, what: str) -> np.ndarray:
    arr = _numbers(value, what)
    if arr.ndim != 2 or arr.shape[1] != n:
        raise ValueError(f"{what} must have shape (N, {n}), got {arr.shape}")
    return arr


# The vehicle file's [filter] variant -> the method's name in tables, figures and the campaign
METHODS = {"paper": "paper", "bounded": "one-step", "backup": "look-ahead"}


def method_of(variant: str) -> str:
    """A filter's label for tables: its method's name, or ``variant`` itself when it names no
    method (e.g. 'friction-aware', a build)."""
    return METHODS.get(variant, variant)


class SafetyFilter:
    """The compiled safety filter of one vehicle file.

    ``SafetyFilter()`` is the default vehicle's committed filter (the look-ahead method),
    ``SafetyFilter.bounded()`` the same car's one-step ECBF filter (vehicles/marty-bounded.toml);
    ``SafetyFilter.from_config`` builds (and caches) the filter of any vehicle file. State x = [r, beta, V, delta, tau]
    [rad/s, rad, m/s, rad, N m]; request u_des = [delta_dot, tau_dot] [rad/s, N m/s].
    """

    _SCHEDULED_BUILD = False  # which build of a vehicle file from_config makes

    def __init__(self, compiled: CompiledFilter | None = None):
        self._c = compiled if compiled is not None else committed("slipguard_")
        rec = self._c.record
        if rec["real"] != "double":
            raise ValueError("SafetyFilter wraps double-precision builds only")
        p = self._c.prefix
        # the compiled C's own dimensions (<PREFIX>NX, NU, NTERMS) must be the model's
        sizes = tuple(getattr(self._c.lib, f"{p.upper()}{k}") for k in ("NX", "NU", "NTERMS"))
        if sizes != (NX, NU, NTERMS):
            raise ValueError(f"{p}: compiled for (NX, NU, NTERMS) = {sizes}, the model has "
                             f"{(NX, NU, NTERMS)}: regenerate (make codegen, make install)")
        ffi = self._c.ffi
        self._ffi = ffi
        self._step = self._c.function("filter_step")
        self._step_batch = self._c.function("filter_step_batch")
        self._terms = self._c.function("terms")
        self._dynamics = self._c.function("dynamics")
        self._info_type = f"{p}info"
        # A numpy dtype with the C struct's layout, taken field by field from cffi.
        self._info_dtype = info_dtype(ffi, self._info_type)
        # Persistent output buffers for step(), each with a cffi view made once.
        self._out_buf = np.zeros(NU)
        self._info_buf = np.zeros(1, dtype=self._info_dtype)
        self._out_c = ffi.from_buffer("double[]", self._out_buf)
        self._info_c = ffi.from_buffer(f"{self._info_type}[]", self._info_buf)

    # ---- construction -------------------------------------------------------------------
    @classmethod
    def bounded(cls) -> "SafetyFilter":
        """The committed one-step ECBF filter of the default car (variant "bounded")."""
        return cls(committed(bounded_prefix()))

    @classmethod
    def from_config(cls, path: str | Path, envelope_path: str | Path | None = None,
                    cache: str | Path | None = None) -> "SafetyFilter":
        """Generate, compile (cached) and load the filter of a vehicle file: the build of this
        class's kind (``ScheduledFilter.from_config``: the scheduled one)."""
        return cls(build(Path(path), Path(envelope_path) if envelope_path else None,
                         Path(cache) if cache else None, scheduled=cls._SCHEDULED_BUILD))

    # ---- what it was generated with -----------------------------------------------------
    @property
    def name(self) -> str:
        """The vehicle's name."""
        return self._c.record["name"]

    @property
    def prefix(self) -> str:
        """Prefix of the C symbols."""
        return self._c.prefix

    @property
    def variant(self) -> str:
        """Which filter variant was generated ('paper', 'bounded' or 'backup': the vehicle
        file's key)."""
        return self._c.record["variant"]

    @property
    def method(self) -> str:
        """The method by its name in tables and figures: 'paper', 'one-step' or 'look-ahead'."""
        return method_of(self.variant)

    @property
    def vehicle(self) -> MappingProxyType:
        """Model parameters: m, Iz, lf, lr, Cf, Cr, mu, rw, g, gamma, steering_ratio."""
        return MappingProxyType(self._c.record["vehicle"])

    @property
    def ellipse(self) -> MappingProxyType:
        """The barrier's ellipse: a, b, c, d (and whether it is a placeholder)."""
        return MappingProxyType(self._c.record["ellipse"])

    @property
    def d_margin(self) -> float:
        """The filter keeps h = (d - d_margin) - (...) >= 0: a margin inside the ellipse."""
        return self._c.record["d_margin"]

    @property
    def gains(self) -> MappingProxyType:
        """alpha0, alpha1 [1/s] and the weights w_delta, w_tau, w_eps."""
        return MappingProxyType(self._c.record["gains"])

    @property
    def envelope(self) -> MappingProxyType:
        """beta_max [rad], v_ref [m/s], delta_max [rad]."""
        return MappingProxyType(self._c.record["envelope"])

    @property
    def limits(self) -> MappingProxyType:
        """The range in which states and requests are judged (see the vehicle file)."""
        return MappingProxyType(self._c.record["limits"])

    @property
    def input_bounds(self) -> MappingProxyType | None:
        """delta_max, tau_lo, tau_hi kept inside the QP (None for the paper's variant)."""
        bounds = self._c.record["input_bounds"]
        return None if bounds is None else MappingProxyType(bounds)

    @property
    def backup(self) -> MappingProxyType | None:
        """The rollout's settings of a look-ahead filter (vehicle file, [backup]); None
        for the other variants."""
        settings = self._c.record.get("backup")
        return None if settings is None else MappingProxyType(settings)

    @property
    def dt(self) -> float:
        """Control period the filter was generated for [s]."""
        return self._c.record["dt"]

    @property
    def build_id(self) -> str:
        """The compiled C's build identity (``<prefix>build_id()``, ``<PREFIX>BUILD_ID``):
        vehicle name, digest of the safe set's inputs, gains, variant, generator version."""
        return self._ffi.string(self._c.function("build_id")()).decode("ascii")

    @property
    def vehicle_file(self) -> Path:
        """The vehicle file this filter was generated from (the package's own for a committed
        filter, wherever the package is installed)."""
        return recorded_path(self._c.record["vehicle_file"])

    @property
    def source(self) -> Path:
        """The generated C file."""
        return self._c.source

    # ---- computing ----------------------------------------------------------------------
    def _c_view(self, value, n: int, what: str):
        """A ``double[]`` view of value: zero-copy for a contiguous float64 (n,) array (the
        fast path, ~0.5 us), else after full checking and conversion."""
        if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (n,):
            try:
                return self._ffi.from_buffer("double[]", value)
            except (TypeError, ValueError, BufferError):  # a strided view: copy it below
                pass
        return self._ffi.from_buffer("double[]", _vector(value, n, what))

    def _ptr(self, arr: np.ndarray):
        return self._ffi.cast("double *", self._ffi.from_buffer(arr))

    def step(self, x, u_des) -> tuple[np.ndarray, StepInfo]:
        """Filter one request. Returns (u [delta_dot, tau_dot], StepInfo).

        A bad state or request never raises: its status says what happened (see
        ``slipguard.Status``) and the output is finite. Wrong shapes raise ValueError.
        Not thread-safe on one instance (it reuses its buffers); use one filter per thread.
        """
        fb = self._ffi.from_buffer
        # Inline fast path (a method call here costs as much as the C step): zero-copy views
        # of float64 (n,) arrays; anything else goes through the full checks of _c_view.
        if type(x) is np.ndarray and x.dtype == _F8 and x.shape == _SHAPE_X:
            try:
                xc = fb("double[]", x)
            except (TypeError, ValueError, BufferError):
                xc = self._c_view(x, NX, "x")
        else:
            xc = self._c_view(x, NX, "x")
        if type(u_des) is np.ndarray and u_des.dtype == _F8 and u_des.shape == _SHAPE_U:
            try:
                uc = fb("double[]", u_des)
            except (TypeError, ValueError, BufferError):
                uc = self._c_view(u_des, NU, "u_des")
        else:
            uc = self._c_view(u_des, NU, "u_des")
        self._step(xc, uc, self._out_c, self._info_c)
        h, lfh, lf2h, lglfh, slack, active, clipped, status, blend = self._info_buf.item()
        return self._out_buf.copy(), StepInfo(h, lfh, lf2h, lglfh, slack, active,
                                              clipped == 1, _STATUS[status], blend)

    def step_batch(self, X, U) -> tuple[np.ndarray, np.ndarray]:
        """Filter N requests in one C loop: X (N, 5), U (N, 2) -> (u (N, 2), info).

        ``info`` is a numpy structured array with the fields of the C struct (those of StepInfo:
        h, lfh, lf2h, lglfh, slack, active, clipped, status, blend), one row per input. Raises
        FilterCallError if the C loop refuses the call as a whole (it returns -1).
        """
        Xa = _matrix(X, NX, "X")
        Ua = _matrix(U, NU, "U")
        if Xa.shape[0] != Ua.shape[0]:
            raise ValueError(f"X and U need the same number of rows ({Xa.shape[0]} != "
                             f"{Ua.shape[0]})")
        n = Xa.shape[0]
        out = np.zeros((n, NU))
        info = np.zeros(n, dtype=self._info_dtype)
        self._run_batch(n, self._ptr(Xa), self._ptr(Ua), self._ptr(out), self._info_ptr(info))
        return out, info

    def _info_ptr(self, info: np.ndarray):
        return self._ffi.cast(f"{self._info_type} *", self._ffi.from_buffer(info))

    def _run_batch(self, n: int, *pointers) -> int:
        """Call ``<prefix>filter_step_batch(n, *pointers)``; returns its count of rows whose
        status is not OK and raises FilterCallError when it refuses the call (-1: a NULL
        pointer or n < 0), instead of handing back untouched zeros that read as OK."""
        failed = self._step_batch(n, *pointers)
        if failed < 0:
            raise FilterCallError(f"{self.prefix}filter_step_batch refused the call (returned "
                                  f"{failed}: a NULL pointer or n < 0, here n = {n})")
        return failed

    def terms(self, x) -> tuple[float, float, float, np.ndarray]:
        """(h, L_f h, L_f^2 h, L_gL_f h (2,)) at x. Raises ValueError on a state out of range."""
        xa = _vector(x, NX, "x")
        out = np.zeros(NTERMS)
        status = self._terms(self._ptr(xa), self._ptr(out))
        if status != Status.OK:
            raise ValueError(f"terms: state {xa.tolist()} rejected: {describe(status)}")
        return float(out[0]), float(out[1]), float(out[2]), out[3:5].copy()

    def dynamics(self, x) -> np.ndarray:
        """f(x) (5 values) of the filter's model. Raises ValueError on a state out of range."""
        xa = _vector(x, NX, "x")
        out = np.zeros(NX)
        status = self._dynamics(self._ptr(xa), self._ptr(out))
        if status != Status.OK:
            raise ValueError(f"dynamics: state {xa.tolist()} rejected: {describe(status)}")
        return out

    def __repr__(self) -> str:
        e = self.ellipse
        return (f"SafetyFilter({self.name!r}, variant={self.variant!r}, "
                f"ellipse=(a={e['a']:.4g}, b={e['b']:.4g}, c={e['c']:.4g}, d={e['d']:.4g}))")
