"""The ``[two-track]`` section of a vehicle file: what the higher-fidelity simulated car adds.

The filter never reads it. The two-track plant (``symbolic/two_track.py``) takes the car's
model numbers from ``[vehicle]`` (mass, inertia, geometry, wheel radius, each axle's cornering
stiffness and the friction) and, from this section, what the single-track model leaves out:
track widths, a CG height, the wheels' spin inertia, the rear differential's lock, the
steering actuator's rate limit and lag, the load-transfer lag, and the tire's magic-formula shape (longitudinal always; lateral only
when the file has no ``[tire]``, whose shape is the lateral one, one home for each number).
Every key is checked on load; a bad one raises :class:`VehicleFileError` naming the file and
the key.
"""
from __future__ import annotations

from dataclasses import astuple, dataclass, fields
from pathlib import Path

from .errors import VehicleFileError
from .fields import _checked, _number, _read_toml, _section
from .tire import TIRE_KEYS, read_tire

__all__ = ["CAR_PARAMS", "TwoTrackCar", "load_two_track"]


@dataclass(frozen=True)
class TwoTrackCar:
    """The two-track plant's own numbers (SI units). The shapes are magic-formula factors
    (``symbolic/two_track.py``): C a shape factor in (1, 2), E a curvature < 1, k_x the
    longitudinal slip stiffness per newton of load [1/unit slip]."""

    track_f: float  # front track width [m]
    track_r: float  # rear track width [m]
    h_cg: float  # CG height [m]: the nominal car's (scenarios, figure-8)
    wheel_inertia: float  # spin inertia of one wheel [kg m^2]
    diff_lock: float  # the rear differential's clutches move up to this share of |tau| [-]
    steer_rate_max: float  # the steering actuator's rate limit, road wheel [rad/s]
    steer_lag: float  # the nominal steering actuator's first-order lag [s]
    load_lag: float  # the loads follow the accelerations through this first-order lag [s]
    C_x: float  # longitudinal shape factor [-]
    E_x: float  # longitudinal curvature [-]
    k_x: float  # longitudinal slip stiffness per newton of load [-]
    C_y: float  # lateral shape factor [-]
    E_y: float  # lateral curvature [-]

    def vector(self) -> list[float]:
        """The numbers in the order of ``symbolic.two_track.CAR_PARAMS`` (all but the nominal
        CG height and steering lag, which the run's ``PlantParams`` carry)."""
        values = dict(zip((f.name for f in fields(self)), astuple(self)))
        return [values[k] for k in CAR_PARAMS]


# The car's numbers the plant's parameter vector carries (symbolic/two_track.py's order).
CAR_PARAMS = ("track_f", "track_r", "wheel_inertia", "diff_lock", "steer_rate_max", "load_lag", "C_x", "E_x",
              "k_x", "C_y", "E_y")

_POS = (lambda v: v > 0.0, "must be > 0")
_NONNEG = (lambda v: v >= 0.0, "must be >= 0")
_SHAPE = (lambda v: 1.0 < v < 2.0, "must be in (1, 2): one peak")
_CURVE = (lambda v: v < 1.0, "must be < 1")
_CHECKS = {"track_f": _POS, "track_r": _POS, "h_cg": _NONNEG, "wheel_inertia": _POS,
           "diff_lock": _NONNEG,
           "steer_rate_max": _POS, "steer_lag": _NONNEG, "load_lag": _POS, "p_cx1": _SHAPE,
           "p_ex1": _CURVE, "p_kx1": _POS}
_LATERAL = {"p_cy1": _SHAPE, "p_ey1": _CURVE}


def load_two_track(path: str | Path) -> TwoTrackCar:
    """The ``[two-track]`` section of vehicle file ``path``, checked. The lateral shape is the
    file's ``[tire]`` one when it has a ``[tire]`` (then ``[two-track]`` must not repeat it)."""
    path = Path(path)
    data = _read_toml(path)
    if "two-track" not in data:
        raise VehicleFileError(f"{path} has no [two-track] section: the two-track plant needs "
                               "its track widths, CG height, wheel inertia, steering actuator "
                               "and tire shape (docs/plant.md)")
    section = _section(data, "two-track", path)
    values = _checked(data, "two-track", _CHECKS, path)
    if "tire" in data:
        repeated = [k for k in _LATERAL if k in section]
        if repeated:
            raise VehicleFileError(f"{path}: [two-track] keys {repeated} are [tire]'s "
                                   "(one home for each number): remove them")
        where = f"{path}: [tire]"
        tire = read_tire(data["tire"].get("model"),
                         {k: _number(data["tire"], k, where) for k in TIRE_KEYS}, where)
        lateral = {"C_y": tire.C, "E_y": tire.E}
    else:
        shape = _checked(data, "two-track", _LATERAL, path)
        lateral = {"C_y": shape["p_cy1"], "E_y": shape["p_ey1"]}
    return TwoTrackCar(track_f=values["track_f"], track_r=values["track_r"],
                       h_cg=values["h_cg"], wheel_inertia=values["wheel_inertia"],
                       diff_lock=values["diff_lock"],
                       steer_rate_max=values["steer_rate_max"], steer_lag=values["steer_lag"],
                       load_lag=values["load_lag"], C_x=values["p_cx1"], E_x=values["p_ex1"],
                       k_x=values["p_kx1"], **lateral)
