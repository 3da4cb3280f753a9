"""The ``[backup]`` section of a vehicle file whose ``[filter] variant`` is ``"backup"``.

The look-ahead filter (symbolic/backup.py) rolls a smoothed recovery policy forward over a
fixed horizon; these are the numbers of that rollout and of its barrier. Every key is checked
on load; a bad one raises :class:`VehicleFileError` naming the file and the key.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .errors import VehicleFileError
from .fields import _checked, _section
from .types import BackupSettings, VehicleConfig

__all__ = ["BackupSettings", "BlendHold", "HOLD_QUIET_SECONDS", "INTEGRATORS", "LAWS", "MAX_STAGES",
           "SIGN_POWERS", "blend_hold", "load_backup_settings", "parse_backup"]


_POS = (lambda v: v > 0.0, "must be > 0")
_CHECKS = {k: _POS for k in ("horizon", "stages", "delta_rate", "tau_rate", "eps_r",
                              "eps_delta", "eps_tau", "kappa", "terminal_level", "alpha")}
MAX_STAGES = 200  # the C keeps per-stage values on the stack
LAWS = ("blend", "switch")
INTEGRATORS = ("rk4", "rk3")  # symbolic/backup.py, body_stage
SIGN_POWERS = (2, 4, 8, 16)  # powers of two: the p-th root is log2(p) square roots
_NONNEG_FINITE = (lambda v: v >= 0.0 and math.isfinite(v), "must be a finite number >= 0")
_BAND = (lambda v: 0.0 < v <= 1.0, "must be in (0, 1]")


def parse_backup(data: dict[str, Any], path, scheduled: bool, d_filter: float) -> BackupSettings:
    """The ``[backup]`` section of the parsed vehicle file ``data`` (from ``path``), checked:
    ``scheduled`` asks for the friction range, ``d_filter`` (d - d_margin) bounds the terminal
    level. ``config.load_vehicle`` calls it for the look-ahead variant."""
    _section(data, "backup", path)
    values = _checked(data, "backup", _CHECKS, path)
    stages = values["stages"]
    if stages != math.floor(stages) or stages > MAX_STAGES:  # exact: integer
        raise VehicleFileError(f"{path}: [backup] key 'stages' must be an integer in "
                               f"1..{MAX_STAGES} (got {stages!r})")
    values["stages"] = int(stages)
    section = data["backup"]
    law = section.get("law", "blend")
    if law not in LAWS:
        raise VehicleFileError(f"{path}: [backup] key 'law' must be one of {', '.join(LAWS)} "
                               f"(got {law!r})")
    values["law"] = law
    power = section.get("sign_power", 2)
    if power not in SIGN_POWERS or isinstance(power, bool):
        raise VehicleFileError(f"{path}: [backup] key 'sign_power' must be one of "
                               f"{', '.join(map(str, SIGN_POWERS))} (got {power!r})")
    values["sign_power"] = int(power)
    integrator = section.get("integrator", "rk4")
    if integrator not in INTEGRATORS:
        raise VehicleFileError(f"{path}: [backup] key 'integrator' must be one of "
                               f"{', '.join(INTEGRATORS)} (got {integrator!r})")
    values["integrator"] = integrator
    if law == "blend":
        finite = (math.isfinite, "must be a finite number")
        values.update(_checked(data, "backup", {"blend_start": finite, "blend_end": finite},
                               path))
        if not values["blend_end"] < values["blend_start"]:
            raise VehicleFileError(f"{path}: [backup] needs blend_end < blend_start (got "
                                   f"{values['blend_end']!r}, {values['blend_start']!r})")
    # the friction-aware build's hold on the blend: checked under every law (a copy of a
    # file with law = "switch" keeps them), read only by the blend law's (blend_hold)
    for key, check in (("hold_release", _NONNEG_FINITE), ("hold_band", _BAND)):
        if key in section:
            values.update(_checked(data, "backup", {key: check}, path))
    if scheduled or "mu_lo" in section or "mu_hi" in section:
        values.update(_checked(data, "backup", {"mu_lo": _POS, "mu_hi": _POS}, path))
        if not values["mu_lo"] < values["mu_hi"]:
            raise VehicleFileError(f"{path}: [backup] needs mu_lo < mu_hi (got "
                                   f"{values['mu_lo']!r}, {values['mu_hi']!r})")
    level = values["terminal_level"]
    if level >= d_filter:
        raise VehicleFileError(f"{path}: [backup] key 'terminal_level' must be < d - d_margin "
                               f"= {d_filter!r} (got {level!r})")
    return BackupSettings(**values)


def load_backup_settings(config: VehicleConfig) -> BackupSettings:
    """The ``[backup]`` settings ``load_vehicle`` read with ``config`` (look-ahead files only)."""
    if config.backup is None:
        raise VehicleFileError(f"{config.path}: variant {config.variant!r} has no [backup] "
                               "settings (only variant 'backup' has)")
    return config.backup


# The blend hold's release: once the barrier has been inactive this long, the request passes
# bit for bit (the friction-aware build's promise, docs/design.md, "Intervention law") [s].
HOLD_QUIET_SECONDS = 0.1


@dataclass(frozen=True)
class BlendHold:
    """The friction-aware build's hold on the blend factor, per control period: while the
    barrier is active the blend falls at most ``step``, once it is inactive at most
    ``quiet_step`` (so that any blend reaches 0 within ``quiet`` periods), never more than
    ``band`` above the last period's own blend, and after ``quiet`` inactive periods the hold
    is released (the request passes bit for bit). Keys absent: release = 1/dt, both steps 1,
    band 1 (no hold)."""

    release: float  # 1/s
    quiet: int  # periods
    step: float  # [-] per period
    quiet_step: float  # [-] per period
    band: float = 1.0  # [-]: the blend stays at most this above the last period's own (1: none)


def blend_hold(config: VehicleConfig) -> BlendHold | None:
    """The hold of a vehicle file's friction-aware build, from ``[backup] hold_release`` and
    the control period; None where the filter has no blend (not the look-ahead method with the
    blend law)."""
    if config.backup is None or config.backup.law != "blend":
        return None
    settings = config.backup
    dt = config.dt
    quiet = max(1, math.floor(HOLD_QUIET_SECONDS / dt + 1e-9))
    release = settings.hold_release if settings.hold_release is not None else 1.0 / dt
    # after the last active call one step of ``step``, then quiet - 1 of ``quiet_step``: any
    # blend <= 1 is at 0 by the time the hold is released, so the release is no jump
    band = settings.hold_band if settings.hold_band is not None else 1.0
    return BlendHold(release=release, quiet=quiet, step=min(1.0, release * dt),
                     quiet_step=min(1.0, max(release * dt, 1.0 / max(1, quiet - 1))), band=band)
