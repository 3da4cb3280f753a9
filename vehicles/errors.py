"""The vehicles layer's errors: a bad vehicle or envelope file, and derived data computed
from other inputs than the vehicle file holds."""
from __future__ import annotations


class VehicleFileError(ValueError):
    """A vehicle or envelope file is missing a field or holds an impossible value."""


class StaleDerivedDataError(VehicleFileError):
    """A derived data file (envelope, schedule) was computed from other inputs than the vehicle
    file now holds: using it would give the new car the old car's safe set."""
