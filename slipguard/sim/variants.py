"""Copies of the default vehicle file that differ in one setting, for runs side by side.

Each is written (only when its text changes, so an identical file keeps its cached build) into
a folder of run outputs and returns the path; ``SafetyFilter.from_config`` builds it.
"""
from __future__ import annotations

from pathlib import Path

from ..vehicles.backup import INTEGRATORS
from ..vehicles.config import load_vehicle, write_vehicle_variant
from ..vehicles.paths import DEFAULT_VEHICLE


def margin_folder() -> Path:
    return Path("out/campaign/vehicles")


def margin_variant(d_margin: float, folder: Path) -> str:
    """A copy of the default vehicle file whose fixed build has the barrier margin ``d_margin``
    ([filter] d_margin_fixed; d_margin too where the new margin is below it, since d_margin <=
    d_margin_fixed), same ellipse, for comparing margins; returns its path. Build it once
    (``campaign_filter``) before starting workers."""
    tag = f"m{int(round(d_margin * 100)):03d}"
    path = write_vehicle_variant(folder / f"marty-{tag}.toml", f"slipguard_{tag}_",
                                 d_margin_fixed=d_margin,
                                 d_margin=min(d_margin, load_vehicle().d_margin))
    return str(path)


def switch_variant(folder: Path) -> str:
    """A copy of the default vehicle file with the switch law (``[backup] law = "switch"``:
    the projection onto the rate condition, the policy where it fails), every build of it, for
    runs beside the blend law; returns its path."""
    path = write_vehicle_variant(folder / "marty-switch.toml", "slipguard_switch_",
                                 law="switch", scheduled=True, friction_aware=True)
    return str(path)


def blend_variant(start: float, end: float, folder: Path) -> str:
    """A copy of the default vehicle file whose blend runs from h_b = start to h_b = end (the
    double build only), for tuning the law; returns its path."""
    tag = f"b{int(round(start * 100)):+04d}{int(round(end * 100)):+04d}".replace("+", "p")
    tag = tag.replace("-", "m")
    path = write_vehicle_variant(folder / f"marty-{tag}.toml", f"slipguard_{tag}_",
                                 blend_start=start, blend_end=end)
    return str(path)


def torque_share_variant(share: float, folder: Path) -> str:
    """A copy of the default vehicle file whose every build's torque box tops at ``share`` of
    the rear friction limit (``[filter] tau_share``, and the fixed build's ``tau_hi`` that share
    of the limit at the file's mu, floored to 0.1 N m), with its scheduled and friction-aware
    builds, for weighing a torque margin; returns its path."""
    tag = f"t{int(round(share * 1000)):04d}"
    path = write_vehicle_variant(folder / f"marty-{tag}.toml", f"slipguard_{tag}_",
                                 tau_share=share, tau_hi=load_vehicle().vehicle.tau_top(share),
                                 scheduled=True, friction_aware=True)
    return str(path)


def rollout_variant(name: str, folder: Path) -> str:
    """A copy of the default vehicle file for the campaign name ``stages:N[:ED[:ER[:ET[:P]]]]``
    (or ``friction-aware-stages:...``): its rollout (the file's horizon) takes N RK4 steps, with the policy's
    smoothing ``[backup] eps_delta`` = ED [rad], ``eps_r`` = ER [rad/s], ``eps_tau`` = ET
    [N m] and ``sign_power`` = P where given, for weighing a cheaper rollout against the closed
    loop; the double build only, or with its scheduled and friction-aware builds for the
    friction-aware name. Returns its path."""
    friction_aware = name.startswith("friction-aware-")
    n, *eps = name.split(":")[1:]
    if len(eps) > 4:
        raise ValueError(f"{name!r}: stages:N[:EPS_DELTA[:EPS_R[:EPS_TAU[:SIGN_POWER]]]]")
    keys = {"stages": int(n)} | dict(zip(("eps_delta", "eps_r", "eps_tau", "sign_power"),
                                         (float(v) for v in eps)))
    tag = f"n{int(n):03d}" + "".join(
        f"{letter}{int(round(keys[key] * scale)):03d}" for letter, key, scale in
        (("e", "eps_delta", 100), ("r", "eps_r", 100), ("t", "eps_tau", 1),
         ("p", "sign_power", 1)) if key in keys)
    return _look_ahead_copy(folder, tag, friction_aware, keys)


def horizon_variant(name: str, folder: Path, source: Path = DEFAULT_VEHICLE,
                    prefix: str = "slipguard_") -> str:
    """A copy of the vehicle file ``source`` (C prefix ``prefix``; the default vehicle's unless
    given) for the campaign name ``horizon:T:N[:METHOD]`` (or ``friction-aware-horizon:...``):
    its rollout looks ``[backup] horizon`` = T s ahead in ``stages`` = N steps of
    ``integrator`` = METHOD (``INTEGRATORS``; the file's where not given), the policy and
    everything else as the file has them, for weighing the look-ahead's length and its
    integrator against the closed loop (and for running a previous setting beside today's);
    the double build only, or with its scheduled and friction-aware builds for the
    friction-aware name. Returns its path."""
    friction_aware = name.startswith("friction-aware-")
    parts = name.split(":")[1:]
    if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] not in INTEGRATORS):
        raise ValueError(f"{name!r}: horizon:T:N[:METHOD] (T the look-ahead [s], N its "
                         f"stages, METHOD one of {', '.join(INTEGRATORS)})")
    horizon, stages = float(parts[0]), int(parts[1])
    keys = {"horizon": horizon, "stages": stages} | (
        {"integrator": parts[2]} if len(parts) == 3 else {})
    tag = f"h{int(round(horizon * 1000)):04d}n{stages:03d}" + "".join(parts[2:])
    return _look_ahead_copy(folder, tag, friction_aware, keys, Path(source), prefix)


def _look_ahead_copy(folder: Path, tag: str, friction_aware: bool, keys: dict,
                     source: Path = DEFAULT_VEHICLE, prefix: str = "slipguard_") -> str:
    """The vehicle file ``source`` (C prefix ``prefix``) with the rollout's ``keys`` set, named
    by ``tag`` (``marty-<tag>.toml``, ``slipguard_<tag>_`` for the default vehicle's); the
    double build only, or with its scheduled and friction-aware builds. Returns its path."""
    tag += "fa" if friction_aware else ""
    extra = {"scheduled": True, "friction_aware": True} if friction_aware else {}
    path = write_vehicle_variant(folder / f"{source.stem}-{tag}.toml", f"{prefix}{tag}_",
                                 source=source, **keys, **extra)
    return str(path)


LOOK_AHEAD_NAMES = ("stages:", "horizon:")  # and each with friction-aware- before it


def look_ahead_variant(name: str, folder: Path) -> str:
    """The vehicle file of a look-ahead campaign name, ``stages:...`` (``rollout_variant``) or
    ``horizon:...`` (``horizon_variant``), either with ``friction-aware-`` before it."""
    if name.removeprefix("friction-aware-").startswith("horizon:"):
        return horizon_variant(name, folder)
    return rollout_variant(name, folder)


def hold_variant(name: str, folder: Path, source: Path = DEFAULT_VEHICLE,
                 prefix: str = "slipguard_") -> str:
    """A copy of the vehicle file ``source`` (C prefix ``prefix``) whose friction-aware build
    holds the blend as the campaign name ``friction-aware-hold:R[:W]`` says ([backup]
    hold_release = R 1/s, hold_band = W, default 1: no band; R = 1/dt = 200 with no band is no
    hold, the stateless law), with its scheduled and friction-aware builds, for weighing the
    hold; returns its path."""
    release, *rest = (float(v) for v in name.split(":")[1:])
    band = rest[0] if rest else 1.0
    tag = f"h{int(round(release * 100)):06d}" + (
        "" if band >= 1.0 else f"w{int(round(band * 1000)):04d}")
    path = write_vehicle_variant(folder / f"{Path(source).stem}-{tag}.toml", f"{prefix}{tag}_",
                                 source=Path(source), hold_release=release, hold_band=band,
                                 scheduled=True, friction_aware=True)
    return str(path)
