"""The ``[backup]`` section of a vehicle file whose ``[filter] variant`` is ``"backup"``.

The backup-set filter (symbolic/backup.py) rolls a smoothed recovery policy forward over a
fixed horizon; these are the numbers of that rollout and of its barrier. Every key is checked
on load; a bad one raises :class:`VehicleFileError` naming the file and the key.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from .config import VehicleConfig, VehicleFileError, _checked, _read_toml, _section


@dataclass(frozen=True)
class BackupSettings:
    """The recovery policy, the rollout and the barrier built on it (units in the file)."""

    horizon: float  # rollout length T [s]
    stages: int  # N fixed RK4 steps of T/N [-]
    delta_rate: float  # the policy's steering rate limit [rad/s]
    tau_rate: float  # the policy's torque rate limit [N m/s]
    eps_r: float  # sgn(r) ~ s(r / eps_r), s(z) = z / sqrt(1 + z^2) [rad/s]
    eps_delta: float  # rate saturation sat(e) ~ s(e / eps_delta) [rad]
    eps_tau: float  # [N m]
    kappa: float  # soft-min sharpness: min h - ln(N + 1) / kappa <= h_b <= min h [1/-]
    terminal_level: float  # the rollout must end in {q(beta, r) <= terminal_level} [-]
    alpha: float  # class-K gain of L_f h_b + L_g h_b u + alpha h_b >= 0 [1/s]
    # the intervention law: "blend" slides the request toward the policy as h_b falls from
    # blend_start to blend_end (templates/qp_blend.c.in); "switch" projects the request onto
    # the rate condition above and commands the policy where that fails (qp_backup.c.in)
    law: str = "blend"
    blend_start: float | None = None  # h_b below which the output leaves the request [-]
    blend_end: float | None = None  # h_b at and below which the output is the policy [-]
    # the friction range of the scheduled build ([codegen] scheduled = true), whose rollout
    # runs at the host's mu: outside it mu is held at the edge and the status says so [-]
    mu_lo: float | None = None
    mu_hi: float | None = None

    @property
    def step(self) -> float:
        """T / N [s]."""
        return self.horizon / self.stages

    def as_dict(self) -> dict:
        """The settings as plain numbers (the generated record stores them)."""
        return asdict(self)


_POS = (lambda v: v > 0.0, "must be > 0")
_CHECKS = {k: _POS for k in ("horizon", "stages", "delta_rate", "tau_rate", "eps_r",
                              "eps_delta", "eps_tau", "kappa", "terminal_level", "alpha")}
MAX_STAGES = 200  # the C keeps per-stage values on the stack
LAWS = ("blend", "switch")


def load_backup_settings(config: VehicleConfig) -> BackupSettings:
    """The ``[backup]`` section of ``config``'s vehicle file, checked."""
    path = config.path
    data = _read_toml(path)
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
    if law == "blend":
        finite = (math.isfinite, "must be a finite number")
        values.update(_checked(data, "backup", {"blend_start": finite, "blend_end": finite},
                               path))
        if not values["blend_end"] < values["blend_start"]:
            raise VehicleFileError(f"{path}: [backup] needs blend_end < blend_start (got "
                                   f"{values['blend_end']!r}, {values['blend_start']!r})")
    if config.scheduled or "mu_lo" in section or "mu_hi" in section:
        values.update(_checked(data, "backup", {"mu_lo": _POS, "mu_hi": _POS}, path))
        if not values["mu_lo"] < values["mu_hi"]:
            raise VehicleFileError(f"{path}: [backup] needs mu_lo < mu_hi (got "
                                   f"{values['mu_lo']!r}, {values['mu_hi']!r})")
    level = values["terminal_level"]
    d_filter = config.ellipse.d - config.d_margin
    if level >= d_filter:
        raise VehicleFileError(f"{path}: [backup] key 'terminal_level' must be < d - d_margin "
                               f"= {d_filter!r} (got {level!r})")
    return BackupSettings(**values)
