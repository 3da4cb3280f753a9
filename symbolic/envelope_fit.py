"""The envelope fit of a vehicle file: the MPRE curves, the MPREl fit and its certificate.

Its file is written and read by :mod:`slipguard.symbolic.envelope_file`; ``slipguard
fit-envelope`` (``make envelope``) refits the committed ones. Units: beta [rad], r [rad/s],
area [rad^2/s].
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from ..vehicles.config import Ellipse, VehicleConfig, load_vehicle
from .mpre import MPRE, CurveSettings, mpre_curves
from .mprel import Certificate, FitResult, FitSettings, certify, fit_ellipse

# load_vehicle needs some ellipse; the fit must not depend on the one it is about to replace
_ANY_ELLIPSE = Ellipse(1.0, 0.0, 1.0, 1.0, placeholder=True)


class EnvelopeError(RuntimeError):
    """The construction gave no certified ellipse (e.g. the curves enclose no region)."""

    def __init__(self, message: str, certificate: Certificate | None = None):
        super().__init__(message)
        self.certificate = certificate


@dataclass(frozen=True)
class EnvelopeResult:
    """Everything one envelope fit produced."""

    config: VehicleConfig
    mu: float  # friction used [-]
    beta_max: float  # [rad]
    curve_settings: CurveSettings
    fit_settings: FitSettings
    mpre: MPRE
    fit: FitResult
    certificate: Certificate

    @property
    def ellipse(self) -> Ellipse:
        """The MPREl, d = 1."""
        return self.fit.ellipse


def load_config(path: str | Path) -> VehicleConfig:
    """A vehicle file, read without its (possibly stale or missing) envelope file."""
    return load_vehicle(path, ellipse=_ANY_ELLIPSE)


def compute_envelope(config: VehicleConfig, curves: CurveSettings = CurveSettings(),
                     fit: FitSettings = FitSettings(), mu: float | None = None,
                     beta_max: float | None = None) -> EnvelopeResult:
    """MPRE curves, MPREl fit and certificate; ``mu``/``beta_max`` override the vehicle file."""
    envelope = config.envelope
    if beta_max is not None:
        envelope = dataclasses.replace(envelope, beta_max=beta_max)
    mu = config.vehicle.mu if mu is None else mu
    mpre = mpre_curves(config.vehicle, envelope, curves, mu)
    walls = mpre.walls(fit.line_spacing)
    result = fit_ellipse(walls, envelope.beta_max, fit)
    cert = certify(walls, result.ellipse, envelope.beta_max, fit.grid_spacing)
    if not cert.ok:
        why = "the curves enclose no region around the origin" if not cert.region_closed \
            else f"the MPREl failed its certificate: {cert}"
        raise EnvelopeError(f"{config.name} (mu={mu:g}, beta_max={envelope.beta_max:g}): {why}",
                            cert)
    return EnvelopeResult(config, mu, envelope.beta_max, curves, fit, mpre, result, cert)


def with_mu(config: VehicleConfig, mu: float) -> VehicleConfig:
    """The same vehicle file with another friction coefficient (the model, drift states too)."""
    return dataclasses.replace(config, vehicle=dataclasses.replace(config.vehicle, mu=mu))
