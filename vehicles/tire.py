"""A vehicle file's magic-formula tire (``[tire]``) and the rule that gives the model its tire.

The file states the tire's pure lateral magic formula per tire, at zero camber and with its load
dependence folded into per-newton coefficients (the simplified form of the CommonRoad vehicle
models, Althoff et al. 2017, whose published cars the vehicle files in ``vehicles/cars/`` use):

    Fy(alpha, Fz) = D sin(C atan(B alpha - E (B alpha - atan(B alpha)))),
    D = mu_y Fz,   K = B C D = k_y Fz,   so B = k_y / (C mu_y),

C the shape factor, mu_y the peak friction, E the curvature, k_y the cornering stiffness per
newton of load [1/rad]. The model's single-track tire (``symbolic/model.py``: cubic in tan alpha
up to its sliding angle, then flat) takes three numbers from it, by one stated rule:

- an axle's cornering stiffness is the slope of its two tires at zero slip at the static
  load: C_axle = B C D = k_y Fz,axle (the sum over its tires: the per-tire slope k_y Fz,tire
  is linear in the load);
- the friction is the formula's peak over its load: mu = D / Fz = mu_y.

Both curves then start with the same slope and end at the same peak; the model reaches that
peak at tan alpha = 3 mu Fz / C (for these tires about 8 degrees), the formula near
alpha = tan(pi / (2 C)) / B and falls a little past it (E < 1), which the model does not.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import VehicleFileError


@dataclass(frozen=True)
class MagicFormula:
    """The pure lateral magic formula per tire (module doc); dimensionless but k_y [1/rad]."""

    C: float  # shape factor [-]
    mu_y: float  # peak friction D / Fz [-]
    E: float  # curvature [-]
    k_y: float  # cornering stiffness per newton of load, K / Fz [1/rad]

    def lateral_force(self, alpha: float, Fz: float) -> float:
        """Fy [N] at slip angle alpha [rad] and load Fz [N], opposing the slip (Fy < 0 for
        alpha > 0, the model's sign)."""
        B = self.k_y / (self.C * self.mu_y)
        Ba = B * alpha
        return -self.mu_y * Fz * math.sin(self.C * math.atan(Ba - self.E * (Ba - math.atan(Ba))))

    def axle_stiffness(self, Fz_axle: float) -> float:
        """The rule's cornering stiffness of an axle at its static load [N/rad]."""
        return self.k_y * Fz_axle


# [tire] keys: the file's name (CommonRoad's p_*y1) of each field
TIRE_FIELDS = {"p_cy1": "C", "p_dy1": "mu_y", "p_ey1": "E", "p_ky1": "k_y"}
TIRE_KEYS = tuple(TIRE_FIELDS)


def read_tire(model, numbers: dict[str, float], where: str) -> MagicFormula:
    """The [tire] section's formula from its model name and its numbers (TIRE_KEYS, already
    read as finite numbers), checked: model = "magic-formula", a shape factor in (1, 2) (so the
    curve has a single peak), a positive peak friction, E < 1 and a nonzero k_y (the files'
    sign convention varies: its magnitude is used)."""
    if model != "magic-formula":
        raise VehicleFileError(f"{where} key 'model' must be \"magic-formula\" (got {model!r})")
    values = {TIRE_FIELDS[key]: value for key, value in numbers.items()}
    if not 1.0 < values["C"] < 2.0:
        raise VehicleFileError(f"{where} key 'p_cy1' must be in (1, 2) (got {values['C']!r})")
    if not values["mu_y"] > 0.0:
        raise VehicleFileError(f"{where} key 'p_dy1' must be > 0 (got {values['mu_y']!r})")
    if not values["E"] < 1.0:
        raise VehicleFileError(f"{where} key 'p_ey1' must be < 1 (got {values['E']!r})")
    if values["k_y"] == 0.0:  # exact: parsed
        raise VehicleFileError(f"{where} key 'p_ky1' must not be 0")
    values["k_y"] = abs(values["k_y"])
    return MagicFormula(**values)
