"""The filter spec: the numbers and CasADi Functions that codegen turns into C.

This is the one object that crosses from ``symbolic`` to ``codegen``: a vehicle config plus
``terms`` (x -> [h, L_f h, L_f^2 h, L_gL_f h]) and ``dynamics`` (x -> f(x)).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..vehicles.config import VehicleConfig
from .barrier import LieTerms, ellipse_barrier, lie_terms
from .model import drift_dynamics, input_matrix, state_symbol
from .schedule_form import Schedule, scheduled_ellipse_sx



@dataclass
class FilterSpec:
    """Everything codegen needs for one filter."""

    config: VehicleConfig
    terms: ca.Function  # x[5] -> terms[5] in the order of interface.TERM_NAMES
    dynamics: ca.Function  # x[5] -> f(x)[5]
    lgh: ca.Function  # x[5] -> L_g h [2] (identically zero; kept for the tests)
    schedule: Schedule | None = None  # the scheduled filter's data (its Functions take x and mu)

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


def scheduled_barrier(x: ca.SX, mu: ca.SX, config: VehicleConfig, schedule: Schedule) -> ca.SX:
    """h(x, mu) of the scheduled filter written directly: the ellipse (a, b, c, d)(V, mu) of
    ``schedule_form`` at the state's own speed V = x[2], tightened by d_margin."""
    a, b, c, d = scheduled_ellipse_sx(x[2], mu, schedule)
    r, beta = x[0], x[1]
    return (d - config.d_margin) - (a * beta**2 + b * beta * r + c * r**2)


def scheduled_lie_terms(x: ca.SX, mu: ca.SX, f: ca.SX, g: ca.SX, config: VehicleConfig,
                        schedule: Schedule,
                        speed_channel: bool = True) -> LieTerms:
    """The Lie derivatives of :func:`scheduled_barrier`, by CasADi, in fewer operations.

    h depends on V only through k(V) = (a, b, c)(V, mu). Differentiating h along f twice
    directly makes CasADi expand the schedule's chain (holds, cubics, exp, tanh) once per
    direction. Instead CasADi differentiates k twice in V on its own (k, k', k''), and the
    Lie derivatives are taken of the quadratic Taylor model
        h_T(x) = (d - d_margin) - k_T(V) . (beta^2, beta r, r^2),
        k_T(V) = k0 + k1 (V - V0) + k2 (V - V0)^2 / 2,
    with V0, k0, k1, k2 free symbols, which are then replaced by V, k(V), k'(V), k''(V).
    At V = V0 the model agrees with h in value, first and second derivatives in every state,
    and h, L_f h, L_f^2 h and L_gL_f h use no higher derivatives, so the result is the same
    function (tests/test_scheduled_terms.py checks it against the direct differentiation).

    ``speed_channel=False`` (a diagnostic, never shipped: it drops a true term) takes L_gL_f h
    of the ellipse frozen at the current speed, leaving out tau -> V_dot -> V; h, L_f h and
    L_f^2 h are unchanged."""
    V0 = ca.SX.sym("V0")
    k0, k1, k2 = ca.SX.sym("k0", 3), ca.SX.sym("k1", 3), ca.SX.sym("k2", 3)
    dv = x[2] - V0
    k_taylor = k0 + k1 * dv + k2 * (dv * dv / 2)
    d = schedule["fit"]["d"]
    r, beta = x[0], x[1]
    h_taylor = (d - config.d_margin) - (k_taylor[0] * beta**2 + k_taylor[1] * beta * r
                                        + k_taylor[2] * r**2)
    lie = lie_terms(h_taylor, x, f, g)
    V = ca.SX.sym("V")
    a, b, c, _ = scheduled_ellipse_sx(V, mu, schedule)
    k = ca.vertcat(a, b, c)
    dk = ca.jacobian(k, V)
    d2k = ca.jacobian(dk, V)
    kv = ca.substitute([k, dk, d2k], [V], [x[2]])
    exprs = ca.substitute([lie.h, lie.lfh, lie.lf2h, lie.lglfh, lie.lgh],
                          [V0, k0, k1, k2], [x[2], *kv])
    terms = LieTerms(*exprs)
    if not speed_channel:
        frozen = (d - config.d_margin) - (k0[0] * beta**2 + k0[1] * beta * r + k0[2] * r**2)
        lglfh = ca.substitute([lie_terms(frozen, x, f, g).lglfh], [k0], [kv[0]])[0]
        terms = LieTerms(terms.h, terms.lfh, terms.lf2h, lglfh, terms.lgh)
    return terms


def build_scheduled_spec(config: VehicleConfig, schedule: Schedule,
                         speed_channel: bool = True) -> FilterSpec:
    """The filter scheduled on speed and friction: mu is a second input (the host's estimate),
    entering both the model f(x, mu) and the ellipse (a, b, c, d)(V, mu); h depends on V, so
    L_f h carries dh/dV * V_dot, all by CasADi's differentiation (:func:`scheduled_lie_terms`)."""
    x = state_symbol()
    mu = ca.SX.sym("mu")
    f = drift_dynamics(x, config.vehicle, mu=mu)
    lie = scheduled_lie_terms(x, mu, f, input_matrix(), config, schedule, speed_channel)
    out = ca.densify(ca.vertcat(lie.h, lie.lfh, lie.lf2h, lie.lglfh.T))
    opts = {"cse": True}
    terms = ca.Function("terms", [x, mu], [out], ["x", "mu"], ["terms"], opts)
    dynamics = ca.Function("dynamics", [x, mu], [ca.densify(f)], ["x", "mu"], ["f"], opts)
    lgh = ca.Function("lgh", [x, mu], [ca.densify(lie.lgh.T)], ["x", "mu"], ["lgh"], opts)
    return FilterSpec(config=config, terms=terms, dynamics=dynamics, lgh=lgh, schedule=schedule)
