"""The C of the backup variant: the emitted stage and point functions, the rollout loop that
defines ``<prefix>eval_terms`` (templates/backup.c.in) and its QP (templates/qp_backup.c.in).

Called by ``render.render_source`` for ``variant = "backup"``; everything else of the filter
(input checks, statuses, the public API) is filter.c.in's, as for the other variants.
"""
from __future__ import annotations

from pathlib import Path
from string import Template

from .emit import emit_function

TEMPLATES = Path(__file__).resolve().parent / "templates"
# The one line of the bounded QP that forms the constraint's offset from the ECBF terms.
_BOUNDED_B = "const ${p}real b = t[2] + ${P}P0 * t[0] + ${P}P1 * t[1];"
_BACKUP_B = "const ${p}real b = t[1] + ${P}BK_ALPHA * t[0];"
# The bounded QP's entry point, renamed: qp_backup.c.in's solve_qp wraps it with the recovery.
_BOUNDED_ENTRY = "static void ${p}solve_qp("
_BACKUP_ENTRY = "static void ${p}solve_qp_box("


def backup_term_functions(spec, build, names: dict[float, str]) -> str:
    """The stage, adjoint, point and policy functions (CasADi's) and the rollout loop
    ``<prefix>eval_terms``."""
    p, P, s = build.prefix, build.prefix.upper(), spec.backup
    real, single = f"{p}real", build.single
    sfx = "f" if single else ""
    stage = emit_function(spec.stage, f"{p}backup_stage", real, single, names)
    adjoint = emit_function(spec.adjoint, f"{p}backup_stage_adjoint", real, single, names)
    point = emit_function(spec.point, f"{p}backup_point", real, single, names)
    policy = emit_function(spec.policy, f"{p}backup_policy", real, single, names)
    mu = dict(mu_param="", mu_arg="", mu_doc="")
    if build.scheduled:  # the rollout's model (and f) at the host's friction, checked by check_mu
        mu = dict(mu_param=f", const {real} mu[1]", mu_arg=", mu",
                  mu_doc=("\n * Scheduled build: the model of the rollout and of f runs at "
                          "mu (check_mu's, held in\n * [SCHED_MU_LO, SCHED_MU_HI]); h and h_T "
                          "keep the vehicle file's ellipse."))
    loop = Template((TEMPLATES / "backup.c.in").read_text()).substitute(
        p=p, P=P, stages=s.stages, kappa=build.lit(s.kappa), step=repr(s.step),
        horizon=repr(s.horizon), m_exp=f"exp{sfx}", m_log=f"log{sfx}", **mu)
    return "\n".join((stage, adjoint, point, policy, loop))


def backup_qp(spec, build) -> str:
    """The intervention law of ``[backup] law``: qp_blend.c.in (the request blended toward the
    policy by h_b), or qp_backup.c.in (the bounded QP's algorithm with the backup constraint's
    offset, wrapped by the recovery switch)."""
    p, P = build.prefix, build.prefix.upper()
    if spec.backup.law == "blend":
        return Template((TEMPLATES / "qp_blend.c.in").read_text()).substitute(p=p, P=P)
    bounded = (TEMPLATES / "qp_bounded.c.in").read_text()
    if bounded.count(_BOUNDED_B) != 1 or bounded.count(_BOUNDED_ENTRY) != 1:
        raise RuntimeError("qp_bounded.c.in no longer forms b or names solve_qp as qp_backup "
                           "expects")
    bounded = bounded.replace(_BOUNDED_B, _BACKUP_B).replace(_BOUNDED_ENTRY, _BACKUP_ENTRY)
    solver = Template(bounded).substitute(p=p, P=P)
    # the wrapper forms the same offset: one home for it, _BACKUP_B
    return Template((TEMPLATES / "qp_backup.c.in").read_text()).substitute(
        p=p, P=P, bounded_qp=solver, backup_b=Template(_BACKUP_B).substitute(p=p, P=P))


def backup_defines(spec, build) -> str:
    """The backup constraint's gain (vehicle file, [backup] alpha); the blend law's numbers
    are the header's (render._recovery_define)."""
    P, s = build.prefix.upper(), spec.backup
    out = (f"/* Backup constraint L_f h_b + L_g h_b u + alpha h_b + eps >= 0 (vehicle file, "
           f"[backup]). */\n#define {P}BK_ALPHA {build.lit(s.alpha)}\n")
    return out
