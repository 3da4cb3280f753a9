"""Copies of the default vehicle file that differ in one setting, for runs side by side.

Each is written (only when its text changes, so an identical file keeps its cached build) into
a folder of run outputs and returns the path; ``SafetyFilter.from_config`` builds it.
"""
from __future__ import annotations

from pathlib import Path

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


def rollout_variant(stages: int, folder: Path, eps_delta: float | None = None) -> str:
    """A copy of the default vehicle file whose 1.5 s rollout takes ``stages`` RK4 steps (and,
    if given, another steering-loop smoothing ``eps_delta``), the double build only, for
    weighing a cheaper rollout against the closed loop; returns its path."""
    tag = f"n{stages:03d}" + ("" if eps_delta is None else f"e{int(round(eps_delta * 100)):03d}")
    keys = {"stages": stages} | ({} if eps_delta is None else {"eps_delta": eps_delta})
    path = write_vehicle_variant(folder / f"marty-{tag}.toml", f"slipguard_{tag}_", **keys)
    return str(path)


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
