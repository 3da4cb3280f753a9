"""How the drivers' asks scale from the default car (MARTY) to another car.

The paper's scenarios and the campaign's episodes state their asks for MARTY: speeds, road-wheel
and handwheel angles, torques. On another car they scale by three ratios of that car's numbers
over MARTY's: its envelope speed v_ref, its road-wheel stop delta_max, and its rear friction-limit
torque mu Fz,r r_w. Each ratio is a number over itself on MARTY, so exactly 1: MARTY's runs are
the same to the last bit.
"""
from __future__ import annotations

from functools import lru_cache

from ..vehicles.config import Vehicle, load_vehicle


def ask_measures(vehicle: Vehicle, envelope) -> tuple[float, float, float]:
    """(v_ref [m/s], road-wheel stop [rad], rear friction-limit torque mu Fz,r r_w [N m]) of a
    car: its model numbers and a mapping of its envelope's."""
    return envelope["v_ref"], envelope["delta_max"], vehicle.tau_friction_limit


@lru_cache(maxsize=1)
def _marty() -> tuple[float, float, float]:
    """MARTY's measures, from the default vehicle file."""
    config = load_vehicle()
    e = config.envelope
    return ask_measures(config.vehicle, {"v_ref": e.v_ref, "delta_max": e.delta_max})


def vehicle_of(f) -> Vehicle:
    """The model parameters filter f was generated with (from its record, so a filter built
    from any vehicle file works without reading the file or its envelope again)."""
    return Vehicle(**dict(f.vehicle))


def ask_scales(f) -> tuple[float, float, float]:
    """(speed, steering, torque) scales of filter f's car against MARTY's (module doc)."""
    mine = ask_measures(vehicle_of(f), f.envelope)  # the numbers of f's C
    return tuple(m / theirs for m, theirs in zip(mine, _marty()))
