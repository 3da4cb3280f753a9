"""Which simulated car a run uses: the single-track car (the filter's model, perturbed) or the
two-track car (a structure the model is not), by name, for the campaign, the paper's scenarios
and the figure-8.

A two-track car needs its vehicle file's ``[two-track]`` section. A filter names its vehicle
file in its record; a filter of the same car under another method (MARTY's one-step and paper
files, whose ``[vehicle]`` numbers are the default file's) drives the default file's car.
"""
from __future__ import annotations

from dataclasses import asdict

from ..symbolic.plant import PlantParams
from ..vehicles.config import DEFAULT_VEHICLE, Vehicle, load_vehicle
from ..vehicles.errors import VehicleFileError
from ..vehicles.fields import _read_toml
from ..vehicles.two_track import TwoTrackCar, load_two_track
from .plant import Plant
from .two_track import TwoTrackPlant

PLANT_KINDS = ("single-track", "two-track")


def check_kind(kind: str) -> str:
    if kind not in PLANT_KINDS:
        raise ValueError(f"plant must be one of {', '.join(PLANT_KINDS)}, not {kind!r}")
    return kind


def make_plant(kind: str, vehicle: Vehicle, params: PlantParams,
               car: TwoTrackCar | None = None) -> Plant | TwoTrackPlant:
    """The car of kind ``kind`` built on ``vehicle`` with the run's ``params`` (and, for the
    two-track car, its ``[two-track]`` numbers ``car``)."""
    if check_kind(kind) == "single-track":
        return Plant(vehicle, params)
    if car is None:
        raise ValueError("the two-track plant needs the car's [two-track] numbers")
    return TwoTrackPlant(vehicle, params, car)


def car_file_of(f) -> str:
    """The vehicle file whose ``[two-track]`` section is filter f's car (module doc)."""
    path = f.vehicle_file
    if "two-track" in _read_toml(path):
        return str(path)
    def numbers(vehicle: dict) -> dict:  # every model number but the file's name
        return {k: v for k, v in vehicle.items() if k != "name"}

    if numbers(asdict(load_vehicle(DEFAULT_VEHICLE).vehicle)) != numbers(dict(f.vehicle)):
        raise VehicleFileError(f"{path} has no [two-track] section and is not the default car: "
                               "add one to drive its two-track car (docs/plant.md)")
    return str(DEFAULT_VEHICLE)


def car_for(kind: str, f) -> TwoTrackCar | None:
    """The ``[two-track]`` numbers of filter f's car when ``kind`` is the two-track plant, None
    for the single-track one (which needs none)."""
    return None if check_kind(kind) == "single-track" else load_two_track(car_file_of(f))
