"""The C of the look-ahead method: the emitted stage and point functions, the rollout loop that
defines ``<prefix>eval_terms`` (templates/backup.c.in) and its QP (templates/qp_backup.c.in).

Called by ``render.render_source`` for ``variant = "backup"``; everything else of the filter
(input checks, statuses, the public API) is filter.c.in's, as for the other variants.
"""
from __future__ import annotations

from string import Template

from .emit import emit_function
from .qp import BACKUP_OFFSET, bounded_qp, offset
from .text import TEMPLATES


def backup_term_functions(spec, build, names: dict[float, str]) -> str:
    """The entry, stage, adjoint, point, point gradient and policy functions (CasADi's) and
    the rollout loop ``<prefix>eval_terms``."""
    p, P, s = build.prefix, build.prefix.upper(), spec.backup
    real, single = f"{p}real", build.single
    sfx = "f" if single else ""
    # the rollout is the step's time: its divisions by constants are folded (emit.py)
    functions = [emit_function(fn, f"{p}{name}", real, single, names, reciprocals=True)
                 for name, fn in spec.rollout_functions().items()]
    mu = dict(mu_param="", mu_arg="", mu_doc="")
    if build.scheduled:  # the rollout's model (and f) at the host's friction, checked by check_mu
        mu = dict(mu_param=f", const {real} mu[1]", mu_arg=", mu",
                  mu_doc=("\n * Scheduled build: the model of the rollout and of f runs at "
                          "mu (check_mu's, held in\n * [SCHED_MU_LO, SCHED_MU_HI]); h and h_T "
                          "keep the vehicle file's ellipse."))
    loop = Template((TEMPLATES / "backup.c.in").read_text()).substitute(
        p=p, P=P, stages=s.stages, kappa=build.lit(s.kappa), step=repr(s.step),
        horizon=repr(s.horizon), m_exp=f"exp{sfx}", m_log=f"log{sfx}", m_atan2=f"atan2{sfx}",
        **mu)
    return "\n".join((*functions, loop))


def backup_qp(spec, build) -> str:
    """The intervention law of ``[backup] law``: qp_blend.c.in (the request blended toward the
    policy by h_b), or qp_backup.c.in (the bounded QP's algorithm with the backup constraint's
    offset, wrapped by the recovery switch)."""
    p, P = build.prefix, build.prefix.upper()
    if spec.backup.law == "blend":
        return Template((TEMPLATES / "qp_blend.c.in").read_text()).substitute(p=p, P=P)
    # the bounded QP with the rate condition's offset, entered as solve_qp_box: qp_backup.c.in's
    # solve_qp wraps it with the recovery and forms the same offset (one home: BACKUP_OFFSET)
    solver = bounded_qp(build, BACKUP_OFFSET, "solve_qp_box")
    return Template((TEMPLATES / "qp_backup.c.in").read_text()).substitute(
        p=p, P=P, bounded_qp=solver,
        backup_b=f"const {p}real b = {offset(build, BACKUP_OFFSET)};")


def backup_defines(spec, build) -> str:
    """The backup constraint's gain (vehicle file, [backup] alpha); the blend law's numbers
    are the header's (render._recovery_define)."""
    P, s = build.prefix.upper(), spec.backup
    out = (f"/* Backup constraint L_f h_b + L_g h_b u + alpha h_b + eps >= 0 (vehicle file, "
           f"[backup]). */\n#define {P}BK_ALPHA {build.lit(s.alpha)}\n")
    return out
