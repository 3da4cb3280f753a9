"""Vehicle files: load and validate a vehicle's parameters, envelope, gains, limits and, for the
look-ahead method, its ``[backup]`` settings.

A vehicle file (``vehicles/*.toml``) has the sections ``[vehicle]``, ``[envelope]``,
``[filter]``, ``[limits]`` and ``[codegen]`` (and ``[backup]`` for ``variant = "backup"``, an
optional ``[tire]``). Its ellipse lives in the derived-data file
``generated/<name>.envelope.toml`` (written by ``make envelope``). Every field is checked on
load; a bad one raises :class:`VehicleFileError` naming the file and the key. The types are in
``types.py``, the package's paths in ``paths.py``, the field readers in ``fields.py`` and the
TOML writers in ``tomltext.py``; this module re-exports their names, which the rest of the
package imports from here.
"""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

from .backup import BackupSettings, parse_backup
from .errors import VehicleFileError
from .fields import _checked, _number, _read_toml, _section
from .paths import (BOUNDED_VEHICLE, DEFAULT_VEHICLE, GENERATED_DIR, REPO_ROOT, VEHICLES_DIR,
                    envelope_path_for, package_folder, recorded_path, repo_relative)
from .provenance import check_inputs, envelope_inputs
from .tire import TIRE_KEYS, MagicFormula, read_tire
from .tomltext import toml_table, toml_value, write_vehicle_variant
from .types import (_ENVELOPE_CHECKS, _GAINS_CHECKS, _LIMITS_CHECKS, _VEHICLE_CHECKS,
                    FILTER_VARIANTS, TAU_BELOW_SLIP, Ellipse, Envelope, Gains, Limits, Vehicle,
                    VehicleConfig)

__all__ = ["BOUNDED_VEHICLE", "DEFAULT_VEHICLE", "FILTER_VARIANTS", "GENERATED_DIR",
           "REPO_ROOT", "TAU_BELOW_SLIP", "TIRE_DERIVED", "VEHICLES_DIR", "BackupSettings",
           "Ellipse", "Envelope", "Gains", "Limits", "Vehicle", "VehicleConfig",
           "VehicleFileError", "envelope_path_for", "load_ellipse", "load_vehicle",
           "package_folder", "recorded_path", "repo_relative", "toml_table", "toml_value",
           "vehicle_files", "vehicle_tire", "write_vehicle_variant"]


# The numbers a [tire] section gives the model (vehicles/tire.py's rule) instead of [vehicle].
TIRE_DERIVED = ("Cf", "Cr", "mu")


def _vehicle_numbers(data: dict[str, Any], path: Path) -> dict[str, float]:
    """[vehicle]'s numbers; with a [tire] section, Cf, Cr and mu come from it by the rule of
    ``vehicles/tire.py`` (C_axle = k_y Fz,axle at the static load, mu = mu_y) and must not
    also be in [vehicle] (one home for each number)."""
    if "tire" not in data:
        return _checked(data, "vehicle", _VEHICLE_CHECKS, path)
    both = [k for k in TIRE_DERIVED if k in _section(data, "vehicle", path)]
    if both:
        raise VehicleFileError(f"{path}: [vehicle] keys {both} come from [tire] (its rule: "
                               "vehicles/tire.py); remove them from [vehicle]")
    checks = {k: v for k, v in _VEHICLE_CHECKS.items() if k not in TIRE_DERIVED}
    values = _checked(data, "vehicle", checks, path)
    tire = vehicle_tire(data, path)
    loads = Vehicle(name="", Cf=math.nan, Cr=math.nan, mu=tire.mu_y, **values)  # Fz_f, Fz_r
    values.update(Cf=tire.axle_stiffness(loads.Fz_f), Cr=tire.axle_stiffness(loads.Fz_r),
                  mu=tire.mu_y)
    return values


def vehicle_tire(data: dict[str, Any], path: Path) -> MagicFormula | None:
    """The file's magic-formula tire ([tire]), or None when the file states Cf, Cr, mu."""
    if "tire" not in data:
        return None
    section, where = _section(data, "tire", path), f"{path}: [tire]"
    return read_tire(section.get("model"), {k: _number(section, k, where) for k in TIRE_KEYS},
                     where)


def vehicle_files(folder: Path = VEHICLES_DIR) -> list[Path]:
    """The vehicle files of ``folder`` and of its ``cars/`` (the published cars other than the
    default; each sorted), refused (VehicleFileError) if two share a ``[vehicle] name``: the
    name picks the derived data files in generated/."""
    paths = sorted(Path(folder).glob("*.toml")) + sorted((Path(folder) / "cars").glob("*.toml"))
    seen: dict[str, Path] = {}
    for path in paths:
        name = _read_toml(path).get("vehicle", {}).get("name")
        if name in seen:
            raise VehicleFileError(f"{path} and {seen[name]} both have [vehicle] name = "
                                   f"{name!r}: vehicle names must be unique in {folder}")
        seen[name] = path
    return paths


def load_ellipse(path: Path) -> Ellipse:
    """Read and validate an envelope file's ``[ellipse]`` (positive definite, d > 0)."""
    return _ellipse_of(_read_toml(path), path)


def _ellipse_of(data: dict[str, Any], path: Path) -> Ellipse:
    section = _section(data, "ellipse", path)
    where = f"{path}: [ellipse]"
    a, b, c, d = (_number(section, k, where) for k in "abcd")
    if a <= 0 or c <= 0 or 4 * a * c - b * b <= 0:
        raise VehicleFileError(
            f"{where} keys 'a', 'b', 'c' must make a positive definite ellipse "
            f"(a > 0, c > 0, 4ac > b^2; got a={a!r}, b={b!r}, c={c!r})")
    if d <= 0:
        raise VehicleFileError(f"{where} key 'd' must be > 0 (got {d!r})")
    placeholder = bool(section.get("placeholder", False))
    return Ellipse(a, b, c, d, placeholder)


def load_vehicle(path: str | Path = DEFAULT_VEHICLE, envelope_path: str | Path | None = None,
                 ellipse: Ellipse | None = None) -> VehicleConfig:
    """Load and validate a vehicle file and its ellipse.

    Parameters
    ----------
    path : vehicle file (``vehicles/*.toml``).
    envelope_path : the derived ellipse file; default ``generated/<name>.envelope.toml``.
    ellipse : use this ellipse instead of reading one (the envelope fit itself does this).
    """
    path = Path(path)
    data = _read_toml(path)
    vsec = _section(data, "vehicle", path)
    name = vsec.get("name")
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z][A-Za-z0-9_-]*", name):
        raise VehicleFileError(f"{path}: [vehicle] key 'name' must be a word (got {name!r})")
    vehicle = Vehicle(name=name, **_vehicle_numbers(data, path))
    envelope = Envelope(**_checked(data, "envelope", _ENVELOPE_CHECKS, path))
    gains = Gains(**_checked(data, "filter", _GAINS_CHECKS, path))
    fsec = _section(data, "filter", path)
    variant = fsec.get("variant")
    if variant not in FILTER_VARIANTS:
        raise VehicleFileError(
            f"{path}: [filter] key 'variant' must be one of {FILTER_VARIANTS} (got {variant!r})")
    dt = _number(fsec, "dt", f"{path}: [filter]")
    d_margin = _number(fsec, "d_margin", f"{path}: [filter]") if "d_margin" in fsec else 0.0
    d_margin_fixed = (_number(fsec, "d_margin_fixed", f"{path}: [filter]")
                      if "d_margin_fixed" in fsec else None)
    if dt <= 0:
        raise VehicleFileError(f"{path}: [filter] key 'dt' must be > 0 (got {dt!r})")
    tau_lo = tau_hi = None
    tau_share = TAU_BELOW_SLIP
    if variant in ("bounded", "backup"):  # both keep the actuator box inside the QP
        where = f"{path}: [filter]"
        tau_lo = _number(fsec, "tau_lo", where)
        if "tau_share" in fsec:  # a torque margin below the friction limit (docs/filter.md)
            tau_share = _number(fsec, "tau_share", where)
            if not 0.0 < tau_share <= TAU_BELOW_SLIP:
                raise VehicleFileError(f"{where} key 'tau_share' must be in (0, "
                                       f"{TAU_BELOW_SLIP}] (got {tau_share!r})")
        # derived from the friction-limit rule (tau_share of the limit floored to 0.1 N m,
        # Vehicle.tau_top) unless the file sets a lower top (a motor weaker than that)
        tau_hi = (_number(fsec, "tau_hi", where) if "tau_hi" in fsec
                  else vehicle.tau_top(tau_share))
        if tau_hi <= tau_lo:
            raise VehicleFileError(f"{where} key 'tau_hi' must be > tau_lo")
        if tau_hi > vehicle.tau_filter_max:
            raise VehicleFileError(
                f"{where} key 'tau_hi' must be <= {vehicle.tau_filter_max:.6g} N m, "
                f"{TAU_BELOW_SLIP} of the rear friction limit mu Fz,r r_w = "
                f"{vehicle.tau_friction_limit:.6g} (got {tau_hi!r}): at the limit the rear "
                f"wheel spins, the model's force stops growing with torque and the filter "
                f"could not take torque away")
    limits = Limits(**_checked(data, "limits", _LIMITS_CHECKS, path))
    if limits.v_max <= limits.v_min:
        raise VehicleFileError(f"{path}: [limits] key 'v_max' must be > v_min")
    if limits.tau_max <= limits.tau_min:
        raise VehicleFileError(f"{path}: [limits] key 'tau_max' must be > tau_min")
    if limits.delta_abs_max < envelope.delta_max:
        raise VehicleFileError(f"{path}: [limits] key 'delta_abs_max' must be >= delta_max")
    prefix = _section(data, "codegen", path).get("prefix")
    if not isinstance(prefix, str) or not re.fullmatch(r"[a-z][a-z0-9_]*_", prefix):
        raise VehicleFileError(
            f"{path}: [codegen] key 'prefix' must be a lower-case C identifier ending in '_' "
            f"(got {prefix!r})")
    flags = {}
    for key in ("single_precision", "scheduled", "friction_aware"):
        flags[key] = _section(data, "codegen", path).get(key, False)
        if not isinstance(flags[key], bool):
            raise VehicleFileError(f"{path}: [codegen] key '{key}' must be true or false")
    env_path = Path(envelope_path) if envelope_path else envelope_path_for(name)
    if ellipse is None:
        env_data = _read_toml(env_path)
        check_inputs(env_path, env_data, envelope_inputs(vehicle, envelope), path,
                     f"make envelope (or slipguard fit-envelope {path})")
        ellipse = _ellipse_of(env_data, env_path)
    if not 0.0 <= d_margin < ellipse.d:
        raise VehicleFileError(f"{path}: [filter] key 'd_margin' must be in [0, d) (got "
                               f"{d_margin!r}, d = {ellipse.d!r})")
    if d_margin_fixed is not None and not d_margin <= d_margin_fixed < ellipse.d:
        raise VehicleFileError(f"{path}: [filter] key 'd_margin_fixed' must be in [d_margin, d) "
                               f"(got {d_margin_fixed!r}, d_margin = {d_margin!r}, "
                               f"d = {ellipse.d!r})")
    widest = d_margin if d_margin_fixed is None else d_margin_fixed
    backup = (parse_backup(data, path, flags["scheduled"], ellipse.d - widest)
              if variant == "backup" else None)
    return VehicleConfig(path=path, vehicle=vehicle, envelope=envelope, variant=variant,
                         gains=gains, dt=dt, limits=limits, prefix=prefix, ellipse=ellipse,
                         envelope_path=env_path, tau_lo=tau_lo, tau_hi=tau_hi,
                         tau_share=tau_share,
                         single_precision=flags["single_precision"],
                         scheduled=flags["scheduled"], d_margin=d_margin,
                         d_margin_fixed=d_margin_fixed,
                         friction_aware=flags["friction_aware"], tire=vehicle_tire(data, path),
                         backup=backup)
