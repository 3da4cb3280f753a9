"""The filter spec: the numbers and CasADi Functions that codegen turns into C.

This is the one object that crosses from ``symbolic`` to ``codegen``: a vehicle config plus
``terms`` (x -> [h, L_f h, L_f^2 h, L_gL_f h]) and ``dynamics`` (x -> f(x)).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..config import VehicleConfig
from .barrier import ellipse_barrier, lie_terms
from .model import drift_dynamics, input_matrix, state_symbol

TERM_NAMES = ("h", "lfh", "lf2h", "lglfh_delta", "lglfh_tau")


@dataclass
class FilterSpec:
    """Everything codegen needs for one filter."""

    config: VehicleConfig
    terms: ca.Function  # x[5] -> terms[5] in the order of TERM_NAMES
    dynamics: ca.Function  # x[5] -> f(x)[5]
    lgh: ca.Function  # x[5] -> L_g h [2] (identically zero; kept for the tests)

    def to_dict(self) -> dict:
        """Serialisable form: numbers as they are, Functions in CasADi's own serialisation."""
        return {
            "vehicle_file": str(self.config.path),
            "terms": self.terms.serialize(),
            "dynamics": self.dynamics.serialize(),
        }


def build_spec(config: VehicleConfig) -> FilterSpec:
    """Write the model and barrier for ``config`` and differentiate them."""
    x = state_symbol()
    f = drift_dynamics(x, config.vehicle)
    g = input_matrix()
    lie = lie_terms(ellipse_barrier(x, config.ellipse, config.d_margin), x, f, g)
    out = ca.densify(ca.vertcat(lie.h, lie.lfh, lie.lf2h, lie.lglfh.T))
    opts = {"cse": True}
    terms = ca.Function("terms", [x], [out], ["x"], ["terms"], opts)
    dynamics = ca.Function("dynamics", [x], [ca.densify(f)], ["x"], ["f"], opts)
    lgh = ca.Function("lgh", [x], [ca.densify(lie.lgh.T)], ["x"], ["lgh"], opts)
    return FilterSpec(config=config, terms=terms, dynamics=dynamics, lgh=lgh)
