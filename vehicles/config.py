"""Vehicle files: load, validate and hold a vehicle's parameters, envelope, gains and limits.

A vehicle file (``vehicles/*.toml``) has the sections ``[vehicle]``, ``[envelope]``,
``[filter]``, ``[limits]`` and ``[codegen]``. Its ellipse lives in the derived-data file
``generated/<name>.envelope.toml`` (written by ``make envelope``). Every field is checked on
load; a bad one raises :class:`VehicleFileError` naming the file and the key.
"""
from __future__ import annotations

import importlib.resources
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .errors import VehicleFileError
from .provenance import check_inputs, envelope_inputs
from .tire import TIRE_KEYS, MagicFormula, read_tire


def package_folder(package: str) -> Path:
    """The folder of one of slipguard's subpackages, found through the import system: the
    checkout's folder under an editable install, the installed one under a plain ``pip
    install``. What the package reads at run time (vehicle files, templates, derived data, the
    committed C) ships in these folders as package data and is read there in place (gcc and
    cffi need real files, so a zipped install is refused)."""
    folder = importlib.resources.files(package)
    if not isinstance(folder, Path):
        raise RuntimeError(f"{package} is not installed as plain files ({folder!r})")
    return folder.resolve()


# The vehicle files (slipguard.vehicles, this file's package) and the derived data and
# committed C (slipguard.generated): found through the package, never through the checkout.
VEHICLES_DIR = Path(__file__).resolve().parent
GENERATED_DIR = package_folder("slipguard.generated")
DEFAULT_VEHICLE = VEHICLES_DIR / "marty.toml"
# The same car with the one-step ECBF filter (variant "bounded"): the comparisons' reference and
# the scheduled ellipse's owner.
BOUNDED_VEHICLE = VEHICLES_DIR / "marty-bounded.toml"
# The folder that the subpackages' folders share: the checkout's root (where tests/, the C
# harness and examples/ live) under an editable install, the installed slipguard/ folder
# otherwise. The committed files record names relative to it ("vehicles/marty.toml"), which an
# installed package reads back through the package with ``recorded_path``.
REPO_ROOT = VEHICLES_DIR.parent
# The folders that recorded names start with, as the subpackages that hold them.
_RECORDED_FOLDERS = {"vehicles": VEHICLES_DIR, "generated": GENERATED_DIR}


def recorded_path(name: str | Path) -> Path:
    """The file that a generated record names (a build's ``vehicle_file``): an absolute path as
    it is; ``vehicles/...`` and ``generated/...`` in the package's own vehicle files and derived
    data, wherever the package is installed; another relative name (a checkout's
    ``tests/data/...``) under REPO_ROOT."""
    path = Path(name)
    if path.is_absolute():
        return path
    head, *rest = path.parts
    if head in _RECORDED_FOLDERS and rest:
        return _RECORDED_FOLDERS[head].joinpath(*rest)
    return REPO_ROOT / path


FILTER_VARIANTS = ("paper", "bounded", "backup")  # backup: vehicles/backup.py, symbolic/backup.py

def _positive(v: float) -> bool:
    return v > 0.0


def _unit_open(v: float) -> bool:
    return 0.0 <= v < 1.0


def _below_half_pi(v: float) -> bool:
    return 0.0 < v < math.pi / 2


# Each checked field maps to (check, what the check demands); units are in the vehicle files.
_POS = (_positive, "must be > 0")


@dataclass(frozen=True)
class Vehicle:
    """Single-track model parameters (SI units)."""

    name: str
    m: float  # mass [kg]
    Iz: float  # yaw inertia [kg m^2]
    lf: float  # CG to front axle [m]
    lr: float  # CG to rear axle [m]
    Cf: float  # front cornering stiffness [N/rad]
    Cr: float  # rear cornering stiffness [N/rad]
    rw: float  # wheel radius [m]
    mu: float  # friction coefficient [-]
    g: float  # gravity [m/s^2]
    gamma: float  # coupled-slip factor [-]
    steering_ratio: float  # handwheel / road wheel [-]

    @property
    def wheelbase(self) -> float:
        """lf + lr [m]."""
        return self.lf + self.lr

    @property
    def Fz_f(self) -> float:
        """Static front axle load [N]."""
        return self.m * self.g * self.lr / self.wheelbase

    @property
    def Fz_r(self) -> float:
        """Static rear axle load [N]."""
        return self.m * self.g * self.lf / self.wheelbase

    @property
    def tau_filter_max(self) -> float:
        """Highest torque a filter may command [N m]: TAU_BELOW_SLIP of the friction limit.
        At and above the limit the model's rear force is clamped (the wheel spins), so the
        derivative of f in tau is zero there and the filter would see no torque authority:
        a box top at the limit is a trap where the filter cannot take torque away."""
        return TAU_BELOW_SLIP * self.tau_friction_limit

    @property
    def tau_box_top(self) -> float:
        """The bounded filter's default torque box top [N m]: tau_filter_max floored to
        0.1 N m (856.8 N m for the default car), so the C carries a round number."""
        return math.floor(self.tau_filter_max * 10.0) / 10.0

    @property
    def tau_friction_limit(self) -> float:
        """Rear torque at which the rear tire reaches mu Fz,r [N m]."""
        return self.mu * self.Fz_r * self.rw


# The torque box ends this fraction below the rear friction limit (Vehicle.tau_filter_max).
TAU_BELOW_SLIP = 0.999


_VEHICLE_CHECKS: dict[str, tuple[Callable[[float], bool], str]] = {
    "m": _POS, "Iz": _POS, "lf": _POS, "lr": _POS, "Cf": _POS, "Cr": _POS, "rw": _POS,
    "mu": _POS, "g": _POS, "gamma": (_unit_open, "must be in [0, 1)"),
    "steering_ratio": _POS,
}


@dataclass(frozen=True)
class Envelope:
    """Settings of the safe-set construction."""

    beta_max: float  # sideslip seeding the MPRE [rad]
    v_ref: float  # envelope speed [m/s]
    delta_max: float  # steering stop [rad]


_ENVELOPE_CHECKS = {
    "beta_max": (_below_half_pi, "must be in (0, pi/2)"),
    "v_ref": _POS,
    "delta_max": (_below_half_pi, "must be in (0, pi/2)"),
}


@dataclass(frozen=True)
class Gains:
    """ECBF poles and QP weights."""

    alpha0: float  # [1/s]
    alpha1: float  # [1/s]
    w_delta: float
    w_tau: float
    w_eps: float

    @property
    def p0(self) -> float:
        """alpha0 * alpha1 [1/s^2]."""
        return self.alpha0 * self.alpha1

    @property
    def p1(self) -> float:
        """alpha0 + alpha1 [1/s]."""
        return self.alpha0 + self.alpha1


_GAINS_CHECKS = {k: _POS for k in ("alpha0", "alpha1", "w_delta", "w_tau", "w_eps")}


@dataclass(frozen=True)
class Limits:
    """The range in which the filter judges states and requests."""

    v_min: float
    v_max: float
    r_max: float
    delta_abs_max: float
    tau_min: float
    tau_max: float
    delta_rate_max: float
    tau_rate_max: float


_LIMITS_CHECKS = {
    "v_min": _POS, "v_max": _POS, "r_max": _POS, "delta_abs_max": _POS,
    "tau_min": (math.isfinite, "must be finite"), "tau_max": (math.isfinite, "must be finite"),
    "delta_rate_max": _POS, "tau_rate_max": _POS,
}


@dataclass(frozen=True)
class Ellipse:
    """The safe set's ellipse {h >= 0}, h = d - (a beta^2 + b beta r + c r^2); beta [rad],
    r [rad/s]: the one type that owns h, its boundary, area and extents (the fit's MPREl has
    d = 1; a filter's barrier may keep a margin, ``h(beta, r, d_margin)``)."""

    a: float  # [1/rad^2]
    b: float  # [s/rad^2]
    c: float  # [s^2/rad^2]
    d: float = 1.0
    placeholder: bool = False  # a stand-in, before a fit replaces it

    def h(self, beta: float | np.ndarray, r: float | np.ndarray,
          d_margin: float = 0.0) -> float | np.ndarray:
        """Barrier value(s) at (beta, r) (numbers or numpy arrays), tightened by d_margin."""
        return (self.d - d_margin) - (self.a * beta**2 + self.b * beta * r + self.c * r**2)

    @property
    def matrix(self) -> np.ndarray:
        """Q with q = p^T Q p, p = (beta, r)."""
        return np.array([[self.a, self.b / 2], [self.b / 2, self.c]])

    @property
    def det(self) -> float:
        """ac - b^2/4 (> 0 for a positive definite ellipse)."""
        return self.a * self.c - self.b * self.b / 4

    @property
    def area(self) -> float:
        """Area of {h >= 0} [rad^2/s]."""
        return math.pi * self.d / math.sqrt(self.det)

    @property
    def beta_extent(self) -> float:
        """Largest |beta| on the ellipse [rad]."""
        return math.sqrt(self.d * self.c / self.det)

    @property
    def r_extent(self) -> float:
        """Largest |r| on the ellipse [rad/s]."""
        return math.sqrt(self.d * self.a / self.det)

    def boundary(self, n: int = 721, d_margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(beta, r) of n points around {h = 0} (closed: the last is the first) [rad, rad/s]."""
        t = np.linspace(0.0, 2.0 * np.pi, n)
        q = self.a * np.cos(t) ** 2 + self.b * np.cos(t) * np.sin(t) + self.c * np.sin(t) ** 2
        rho = np.sqrt((self.d - d_margin) / q)
        return rho * np.cos(t), rho * np.sin(t)


@dataclass(frozen=True)
class VehicleConfig:
    """Everything a vehicle file and its envelope file say."""

    path: Path
    vehicle: Vehicle
    envelope: Envelope
    variant: str
    gains: Gains
    dt: float  # control period [s]
    limits: Limits
    prefix: str
    ellipse: Ellipse
    envelope_path: Path
    tau_lo: float | None = None  # torque range kept inside the QP [N m] (variant "bounded")
    tau_hi: float | None = None
    single_precision: bool = False  # also generate a float build under '<prefix>f32_'
    d_margin: float = 0.0  # the filter's barrier uses d - d_margin (docs/filter.md)
    scheduled: bool = False  # also generate the speed/friction-scheduled filter '<prefix>sched_'
    friction_aware: bool = False  # also the friction estimator and '<prefix>fa_' (needs scheduled)
    tire: MagicFormula | None = None  # the file's [tire], when it gives Cf, Cr, mu (tire.py)

    @property
    def schedule_path(self) -> Path:
        """The committed schedule data: generated/<name>.schedule.toml."""
        return GENERATED_DIR / f"{self.name}.schedule.toml"

    @property
    def name(self) -> str:
        """The vehicle's name."""
        return self.vehicle.name


def _number(section: dict[str, Any], key: str, where: str) -> float:
    if key not in section:
        raise VehicleFileError(f"{where}: missing key '{key}'")
    value = section[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise VehicleFileError(f"{where}: key '{key}' must be a number (got {value!r})")
    value = float(value)
    if not math.isfinite(value):
        raise VehicleFileError(f"{where}: key '{key}' must be finite (got {value!r})")
    return value


def _section(data: dict[str, Any], name: str, path: Path) -> dict[str, Any]:
    section = data.get(name)
    if not isinstance(section, dict):
        raise VehicleFileError(f"{path}: missing section [{name}]")
    return section


def _checked(data: dict[str, Any], name: str, checks: dict, path: Path) -> dict[str, float]:
    """The numbers of section [name], each checked; raises VehicleFileError on the first bad one."""
    section = _section(data, name, path)
    where = f"{path}: [{name}]"
    values = {}
    for key, (check, demand) in checks.items():
        value = _number(section, key, where)
        if not check(value):
            raise VehicleFileError(f"{where} key '{key}' {demand} (got {value!r})")
        values[key] = value
    return values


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


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise VehicleFileError(f"{path}: file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise VehicleFileError(f"{path}: not valid TOML ({exc})") from None


def _toml_scalar(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(float(value))


def write_vehicle_variant(path: Path, prefix: str, name: str | None = None,
                          source: Path = DEFAULT_VEHICLE, **keys) -> Path:
    """A copy of the vehicle file ``source`` for one extra filter: its own C prefix (and
    vehicle name, which picks the envelope file, if given), the double build only (no float or
    scheduled twin), and the given keys set (``mu=0.6, d_margin=0.3``...). Each key must
    appear once at the start of a line; its value is replaced and the line's comment kept.
    Written only when the text changes (an identical file keeps its cached build)."""
    text = source.read_text()
    keys = {"prefix": prefix, **({"name": name} if name else {}), "single_precision": False,
            "scheduled": False, "friction_aware": False, **keys}
    for key, value in keys.items():
        text, found = re.subn(rf"(?m)^{key} = \S+", f"{key} = {_toml_scalar(value)}", text,
                              count=1)
        if not found:
            raise VehicleFileError(f"{source}: no key {key!r} to replace")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
    return path


def vehicle_files(folder: Path = VEHICLES_DIR) -> list[Path]:
    """The vehicle files of ``folder`` (sorted), refused (VehicleFileError) if two share a
    ``[vehicle] name``: the name picks the derived data files in generated/."""
    paths = sorted(Path(folder).glob("*.toml"))
    seen: dict[str, Path] = {}
    for path in paths:
        name = _read_toml(path).get("vehicle", {}).get("name")
        if name in seen:
            raise VehicleFileError(f"{path} and {seen[name]} both have [vehicle] name = "
                                   f"{name!r}: vehicle names must be unique in {folder}")
        seen[name] = path
    return paths


def envelope_path_for(name: str) -> Path:
    """Where the derived ellipse of a vehicle file lives: generated/<name>.envelope.toml."""
    return GENERATED_DIR / f"{name}.envelope.toml"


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
    if dt <= 0:
        raise VehicleFileError(f"{path}: [filter] key 'dt' must be > 0 (got {dt!r})")
    tau_lo = tau_hi = None
    if variant in ("bounded", "backup"):  # both keep the actuator box inside the QP
        where = f"{path}: [filter]"
        tau_lo = _number(fsec, "tau_lo", where)
        # derived from the friction-limit rule (Vehicle.tau_box_top) unless the file sets a
        # lower top (a motor weaker than the rear friction limit)
        tau_hi = _number(fsec, "tau_hi", where) if "tau_hi" in fsec else vehicle.tau_box_top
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
    return VehicleConfig(path=path, vehicle=vehicle, envelope=envelope, variant=variant,
                         gains=gains, dt=dt, limits=limits, prefix=prefix, ellipse=ellipse,
                         envelope_path=env_path, tau_lo=tau_lo, tau_hi=tau_hi,
                         single_precision=flags["single_precision"],
                         scheduled=flags["scheduled"], d_margin=d_margin,
                         friction_aware=flags["friction_aware"], tire=vehicle_tire(data, path))
