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
    schedule: dict | None = None  # the scheduled filter's data (its Functions take x and mu)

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


def build_scheduled_spec(config: VehicleConfig, schedule: dict) -> FilterSpec:
    """The filter scheduled on speed and friction: mu is a second input (the host's estimate),
    entering both the model f(x, mu) and the ellipse (a, b, c, d)(V, mu); h depends on V, so
    L_f h carries dh/dV * V_dot, all by CasADi's differentiation."""
    from ..schedule import scheduled_ellipse_sx

    x = state_symbol()
    mu = ca.SX.sym("mu")
    f = drift_dynamics(x, config.vehicle, mu=mu)
    a, b, c, d = scheduled_ellipse_sx(x[2], mu, schedule)
    r, beta = x[0], x[1]
    h = (d - config.d_margin) - (a * beta**2 + b * beta * r + c * r**2)
    lie = lie_terms(h, x, f, input_matrix())
    out = ca.densify(ca.vertcat(lie.h, lie.lfh, lie.lf2h, lie.lglfh.T))
    opts = {"cse": True}
    terms = ca.Function("terms", [x, mu], [out], ["x", "mu"], ["terms"], opts)
    dynamics = ca.Function("dynamics", [x, mu], [ca.densify(f)], ["x", "mu"], ["f"], opts)
    lgh = ca.Function("lgh", [x, mu], [ca.densify(lie.lgh.T)], ["x", "mu"], ["lgh"], opts)
    return FilterSpec(config=config, terms=terms, dynamics=dynamics, lgh=lgh, schedule=schedule)
