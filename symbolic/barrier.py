"""The barrier h on the ellipse and its Lie derivatives, all by CasADi's differentiation.

h(x) = d - (a beta^2 + b beta r + c r^2). L_f h, L_f^2 h and L_g L_f h are obtained with
``ca.jtimes``/``ca.jacobian`` of the expressions, never by hand. L_g h is identically zero
(h depends only on r and beta, g acts on delta and tau): h has relative degree 2.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..vehicles.config import Ellipse


def ellipse_barrier(x: ca.SX, ellipse: Ellipse, d_margin: float = 0.0) -> ca.SX:
    """h(x) for the ellipse (a, b, c, d), tightened by d_margin; x = [r, beta, ...].

    h = (d - d_margin) - (a beta^2 + b beta r + c r^2): the filter keeps the state inside the
    ellipse scaled by sqrt(1 - d_margin / d), a margin for what its model does not know.
    """
    r, beta = x[0], x[1]
    return (ellipse.d - d_margin) - (ellipse.a * beta**2 + ellipse.b * beta * r
                                     + ellipse.c * r**2)


@dataclass
class LieTerms:
    """h and its Lie derivatives along x_dot = f + g u, as SX expressions of x."""

    h: ca.SX
    lfh: ca.SX
    lf2h: ca.SX
    lglfh: ca.SX  # 1x2
    lgh: ca.SX  # 1x2, identically zero for the ellipse


def lie_terms(h: ca.SX, x: ca.SX, f: ca.SX, g: ca.SX) -> LieTerms:
    """Differentiate h along f and g (x the state symbol, f 5x1, g 5x2)."""
    lfh = ca.jtimes(h, x, f)
    lgh = ca.jacobian(h, x) @ g
    lf2h = ca.jtimes(lfh, x, f)
    lglfh = ca.jacobian(lfh, x) @ g
    return LieTerms(h=h, lfh=lfh, lf2h=lf2h, lglfh=lglfh, lgh=lgh)
