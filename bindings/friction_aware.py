"""``slipguard.FrictionAwareFilter``: the friction estimator + the scheduled filter at mu_used.

Each step updates the EKF of ``symbolic/estimator.py`` with the measurement (r, beta, V) and the
applied (delta, tau), picks mu_used = clip(mu_hat - k_sigma max(0, sigma - sigma_ok), mu_floor,
the schedule's top) and filters the request with the scheduled filter at mu_used; all of it in
C (``generated/slipguard_fa_filter.c``). The wrapper keeps the estimator's state (a C struct it
owns) and a tick counter: one call is one control period.
"""
from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..codegen.status import ACTIVE_RECOVERY, EstStatus, Status
from ..vehicles.config import GENERATED_DIR, load_vehicle
from .filter import _STATUS, NU, NX, _matrix, _vector, info_dtype
from .library import (CompiledFilter, envelope_for, _record, bounded_prefix, build_key,
                      cache_dir, committed, compile_extension, load_extension, publish)
from .scheduled import ScheduledFilter

_EST = {int(s): s for s in EstStatus}


def _committed_fa(prefix: str) -> CompiledFilter:
    """The committed friction-aware build (it has <prefix>step, not <prefix>filter_step)."""
    # the compiled extension, built at install time: imported on first use (as library does)
    from slipguard import _generated

    source = GENERATED_DIR / f"{prefix}filter.c"
    if not source.exists() or not hasattr(_generated.lib, prefix + "step"):
        raise LookupError(f"no friction-aware build {prefix!r} installed: make codegen, make "
                          "install")
    return CompiledFilter(_generated.ffi, _generated.lib, _record(source), source)


class FAInfo:
    """What one friction-aware step reports: the scheduled filter's fields (h, lfh, lf2h, lglfh,
    slack, active, clipped, status, blend, schedule_status) and the estimator's (mu_hat, mu_sigma,
    mu_used, sensitivity, excited, jumped, est_status: a ``EstStatus``)."""

    __slots__ = ("h", "lfh", "lf2h", "lglfh", "slack", "active", "recovery", "clipped", "status",
                 "blend", "schedule_status", "mu_hat", "mu_sigma", "mu_used", "sensitivity", "excited",
                 "jumped", "est_status")

    def __init__(self, row):
        (self.h, self.lfh, self.lf2h, lglfh, self.slack, active, clipped, status, self.blend,
         sched,
         self.mu_hat, self.mu_sigma, self.mu_used, self.sensitivity, excited, jumped,
         est) = row
        self.lglfh = np.array(lglfh)
        self.active, self.clipped, self.excited, self.jumped = (active != 0, clipped == 1,
                                                                excited == 1, jumped == 1)
        self.recovery = active == ACTIVE_RECOVERY  # a backup inner filter's recovery
        self.status, self.schedule_status, self.est_status = (_STATUS[status], _STATUS[sched],
                                                              _EST[est])

    @property
    def ok(self) -> bool:
        return self.status == Status.OK

    def __repr__(self) -> str:
        return ("FAInfo(" + ", ".join(f"{k}={getattr(self, k)!r}" for k in self.__slots__)
                + ")")


DEFAULT_PREFIX = "slipguard_fa_"


class FrictionAwareFilter:
    """A compiled friction-aware filter: by default the default vehicle's (prefix
    slipguard_fa_: the look-ahead method's rollout at mu_used); ``prefix`` names another committed
    one; ``FrictionAwareFilter.bounded()`` the one-step filter's (its scheduled ellipse at
    mu_used)."""

    def __init__(self, mu0: float | None = None, compiled=None,
                 scheduled: ScheduledFilter | None = None, prefix: str = DEFAULT_PREFIX):
        self._c = compiled if compiled is not None else _committed_fa(prefix)
        rec = self._c.record
        if rec.get("kind") != "friction_aware":
            raise ValueError(f"{self._c.prefix}: not a friction-aware build")
        self._sched = (scheduled if scheduled is not None
                       else ScheduledFilter(committed(rec["filter_prefix"])))
        if self._sched.prefix != rec["filter_prefix"]:
            raise ValueError(f"{self._c.prefix}: runs {rec['filter_prefix']}, not "
                             f"{self._sched.prefix}")
        ffi, p = self._c.ffi, self._c.prefix
        self._ffi = ffi
        self._step = self._c.function("step")
        self._init = self._c.function("init")
        self._info_dtype = info_dtype(ffi, f"{p}info")
        self._info_buf = np.zeros(1, dtype=self._info_dtype)
        self._info_c = ffi.from_buffer(f"{p}info[]", self._info_buf)
        self._out = np.zeros(NU)
        self._out_c = ffi.from_buffer("double[]", self._out)
        self.reset(mu0)

    @classmethod
    def bounded(cls, mu0: float | None = None) -> "FrictionAwareFilter":
        """The committed friction-aware one-step filter (vehicles/marty-bounded.toml's)."""
        return cls(mu0, prefix=bounded_prefix() + "fa_")

    @classmethod
    def from_config(cls, path, envelope_path=None, cache=None,
                    mu0: float | None = None) -> "FrictionAwareFilter":
        """Generate, compile (cached) and load the friction-aware filter of a vehicle file
        with ``[codegen] scheduled = true`` and ``friction_aware = true``: its scheduled filter,
        its double-precision estimator and the friction-aware step, linked into one cffi
        module in the cache (``$SLIPGUARD_CACHE`` or ``cache``), keyed as ``SafetyFilter.
        from_config``'s build is (``library.build_key``). The scheduled build reads the
        committed schedule of the file's ``[vehicle] name`` and is refused when its recorded
        inputs are not the file's (the gains and d_margin are not schedule inputs)."""
        # codegen (and CasADi with it) only when a filter is built: stepping never needs it
        from ..codegen.generate import generate
        from ..codegen.render import Build
        path, root = Path(path), Path(cache) if cache else cache_dir()
        envelope = Path(envelope_path) if envelope_path else envelope_for(path, root)
        config = load_vehicle(path, envelope)
        if not (config.scheduled and config.friction_aware):
            raise ValueError(f"{path}: a friction-aware filter needs [codegen] scheduled = true "
                             "and friction_aware = true")
        key = build_key(path, config.envelope_path)
        p = config.prefix
        names = [f"{p}{b}filter.c" for b in ("sched_", "est_", "fa_")]
        module_name = f"_slipguard_{p}fa_{key}"

        def make(tmp: Path) -> None:
            # the scheduled build only; generate adds the estimator(s) and the friction-aware step
            files = generate(config, tmp, [Build(p + "sched_", scheduled=True)])
            missing = [n for n in names if tmp / n not in {f.source for f in files}]
            if missing:
                raise RuntimeError(f"{path}: codegen did not write {missing}")
            compile_extension([tmp / n for n in names], module_name)

        folder = publish(root / f"{config.name}-fa-{key}", make)
        sources = [folder / n for n in names]
        ffi, lib = load_extension(sources, module_name)
        sched = ScheduledFilter(CompiledFilter(ffi, lib, _record(sources[0]), sources[0]))
        return cls(mu0, CompiledFilter(ffi, lib, _record(sources[2]), sources[2]), sched)

    # ---- state ----------------------------------------------------------------------------
    def reset(self, mu0: float | None = None) -> None:
        """Forget every car's estimate: the next step (or step_batch, any row count) starts
        from its measurement with mu0 (default: the vehicle file's mu) and its large variance."""
        self.mu0 = float(self.vehicle["mu"] if mu0 is None else mu0)
        self._state = self._ffi.new(f"{self._c.prefix}state *")
        self._init(self._state, self.mu0)
        self._tick = 0
        self._batch = None  # (states, n) once step_batch has fixed the row count

    # ---- computing -------------------------------------------------------------------------
    def step(self, x, u_des) -> tuple[np.ndarray, FAInfo]:
        """One control period: x = [r, beta, V, delta, tau] as measured/commanded, u_des the
        request. Returns (u, FAInfo)."""
        xa, ua = _vector(x, NX, "x"), _vector(u_des, NU, "u_des")
        self._tick += 1
        fb = self._ffi.from_buffer
        self._step(self._state, fb("double[]", xa), fb("double[]", ua), self._tick,
                   self._out_c, self._info_c)
        return self._out.copy(), FAInfo(self._info_buf.item())

    def step_batch(self, X, U) -> tuple[np.ndarray, np.ndarray]:
        """N cars, one period each: row i is its own car, whose estimator state persists
        between calls; the row count is fixed by the first call until ``reset()``. Returns
        (u (N, 2), info: structured array with FAInfo's fields)."""
        Xa, Ua = _matrix(X, NX, "X"), _matrix(U, NU, "U")
        n = Xa.shape[0]
        if Ua.shape[0] != n:
            raise ValueError(f"X and U need the same number of rows ({n} != {Ua.shape[0]})")
        if self._batch is None:
            states = self._ffi.new(f"{self._c.prefix}state[]", n)
            for i in range(n):
                self._init(self._ffi.addressof(states, i), self.mu0)
            self._batch = [states, n, 0]
        if self._batch[1] != n:
            raise ValueError(f"step_batch was started with {self._batch[1]} rows, got {n}: "
                             "call reset() to change the number of cars")
        self._batch[2] += 1
        states, tick = self._batch[0], self._batch[2]
        out = np.zeros((n, NU))
        info = np.zeros(n, dtype=self._info_dtype)
        ffi = self._ffi
        xp = ffi.cast("double *", ffi.from_buffer(Xa))
        up = ffi.cast("double *", ffi.from_buffer(Ua))
        op = ffi.cast("double *", ffi.from_buffer(out))
        ip = ffi.cast(f"{self._c.prefix}info *", ffi.from_buffer(info))
        for i in range(n):
            self._step(ffi.addressof(states, i), xp + NX * i, up + NU * i, tick, op + NU * i,
                       ip + i)
        return out, info

    # ---- what it was generated with ---------------------------------------------------------
    @property
    def scheduled(self) -> ScheduledFilter:
        return self._sched

    @property
    def tuning(self) -> MappingProxyType:
        """The estimator's numbers (symbolic/estimator.py, EstimatorTuning)."""
        return MappingProxyType(self._c.record["tuning"])

    @property
    def build_id(self) -> str:
        return self._ffi.string(self._c.function("build_id")()).decode("ascii")

    @property
    def prefix(self) -> str:
        return self._c.prefix

    @property
    def source(self):
        return self._c.source

    @property
    def variant(self) -> str:
        return "friction-aware"

    def __getattr__(self, name):  # dt, vehicle, gains, envelope, limits, ellipse_at, ...
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._sched, name)

    def __repr__(self) -> str:
        return f"FrictionAwareFilter({self._sched.name!r}, mu0={self.mu0!r})"
