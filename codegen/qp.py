"""The bounded QP's C (templates/qp_bounded.c.in) for a given constraint: the one-step filter's
ECBF offset, or the look-ahead switch law's rate condition (which wraps it as solve_qp_box)."""
from __future__ import annotations

from string import Template

from .text import TEMPLATES

# The constraint's offset b of A z + b >= 0, from the terms t (the term order of symbolic.spec):
# the one-step ECBF L_f^2 h + p0 h + p1 L_f h, and the look-ahead rate condition L_f h_b + alpha h_b.
ECBF_OFFSET = "t[2] + ${P}P0 * t[0] + ${P}P1 * t[1]"
BACKUP_OFFSET = "t[1] + ${P}BK_ALPHA * t[0]"


def offset(build, template: str) -> str:
    """An offset's C for ``build`` (its prefix substituted)."""
    return Template(template).substitute(p=build.prefix, P=build.prefix.upper())


def bounded_qp(build, offset_template: str = ECBF_OFFSET, solve_name: str = "solve_qp") -> str:
    """qp_bounded.c.in for ``build`` with the constraint offset and the entry point's name."""
    return Template((TEMPLATES / "qp_bounded.c.in").read_text()).substitute(
        p=build.prefix, P=build.prefix.upper(), offset=offset(build, offset_template),
        solve_name=solve_name)
