"""Turn a FilterSpec into files: the C header, the C source, the cffi cdef and a JSON record.

The header and the cdef are built from the same declarations below, so they cannot drift. The
C source is ``templates/filter.c.in`` with the emitted term functions and the spec's numbers
filled in. Nothing here stamps a time: the same spec always gives the same bytes.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from string import Template

import casadi as ca

from ..symbolic.interface import NU, NX, TERM_NAMES
from ..symbolic.spec import FilterSpec
from ..vehicles.paths import repo_relative
from ..vehicles.provenance import envelope_inputs, inputs_digest, schedule_inputs
from . import backup
from .emit import c_literal, emit_function
from .status import ACTIVE_RECOVERY, STATUS_CODES
from .qp import bounded_qp
from .text import TEMPLATES



@dataclass(frozen=True)
class Build:
    """One C build of a spec: its symbol prefix and precision."""

    prefix: str
    single: bool = False
    scheduled: bool = False  # the speed- and friction-scheduled filter (extra mu argument)

    @property
    def ctype(self) -> str:
        """The C type of ``<prefix>real``."""
        return "float" if self.single else "double"

    def lit(self, value: float) -> str:
        """An exact literal of this precision."""
        return c_literal(value, self.single)

INFO_FIELDS = (
    ("real", "h", "barrier value [-]"),
    ("real", "lfh", "L_f h [1/s]"),
    ("real", "lf2h", "L_f^2 h [1/s^2]"),
    ("real", "lglfh[2]", "L_g L_f h: per rad/s of steer rate, per N m/s of torque rate"),
    ("real", "slack", "QP slack eps [1/s^2; 1/s for the look-ahead method]"),
    ("int", "active", "1 if the barrier constraint is active (backup: ACTIVE_RECOVERY if the "
     "output is its recovery policy)"),
    ("int", "clipped", "1 if the barrier is inactive and the actuator box changed the request"),
    ("int", "status", "the status code of the step (also returned)"),
    ("real", "blend", "blend factor toward the recovery policy in [0, 1] (look-ahead filter; 0 "
     "where the request or the QP answers, and for the other variants)"),
)
# The scheduled build's info has one more field: the schedule check on its own.
SCHEDULE_FIELD = ("int", "schedule_status", "the schedule check alone: OK or ERR_SCHEDULE_RANGE")


def info_fields(scheduled: bool) -> tuple[tuple[str, str, str], ...]:
    """The fields of ``<prefix>info``, in order (the header and the cdef both use this)."""
    return INFO_FIELDS + ((SCHEDULE_FIELD,) if scheduled else ())


_INFO_DOC = """/* What one step reports (filled on every call, even on ERR_NULL when info != NULL).
 * status: the first failing check wins, as in the table of STATUS codes above: a bad state
 *   (2..5), then non-finite terms (8), then a bad request (6, 7; the request was repaired and
 *   filtered), else OK.
 * clipped: 1 when the output differs from the (sanitised) request because the actuator box of
 *   the QP (|delta + delta_dot dt| <= delta_max, tau_lo <= tau + tau_dot dt <= tau_hi) clipped
 *   it while the barrier was inactive (active = 0). 0 otherwise: when active = 1 (the box may
 *   also bind then), when nothing was changed, when the request was passed through on a bad
 *   state, and always for the paper's variant (no box).%s */"""
_SCHED_DOC = """
 * Scheduled build: schedule_status is the schedule check alone (ERR_SCHEDULE_RANGE when V or
 *   mu is outside the fitted range or mu is non-finite, else OK; ERR_NULL on a NULL pointer),
 *   made on every call, so it is never hidden by another status. status (and the return value)
 *   is ERR_SCHEDULE_RANGE only when every other check passed: a bad state or request keeps its
 *   own code in status and the schedule's problem is in schedule_status."""


_FLOOR_DOC = """/* Blend law: filter_step_floor is filter_step with a lower bound on the blend factor,
 *   lambda = max(clip((BLEND_START - h_b) / BLEND_WIDTH, 0, 1), blend_floor): for a caller that
 *   holds the blend between periods (the friction-aware build does, docs/design.md). A
 *   blend_floor outside [0, 1] (NaN included) is taken as 0 with ERR_REQUEST_RANGE (when no
 *   worse status). filter_step(x, u_des, ...) is filter_step_floor(x, u_des, ..., 0, ...). */"""


def _prototypes(p: str, scheduled: bool, blend: bool = False) -> list[str]:
    r = f"{p}real"
    mu = f", {r} mu" if scheduled else ""
    mus = f", const {r} *mu" if scheduled else ""
    floor = ([f"int {p}filter_step_floor(const {r} x[{NX}], const {r} u_des[{NU}]{mu}, "
              f"{r} blend_floor, {r} u_out[{NU}], {p}info *info);"] if blend else [])
    return [
        f"int {p}filter_step(const {r} x[{NX}], const {r} u_des[{NU}]{mu}, {r} u_out[{NU}], "
        f"{p}info *info);", *floor,
        f"long {p}filter_step_batch(long n, const {r} *x, const {r} *u_des{mus}, {r} *u_out, "
        f"{p}info *info);",
        f"int {p}terms(const {r} x[{NX}]{mu}, {r} terms[{len(TERM_NAMES)}]);",
        f"int {p}dynamics(const {r} x[{NX}]{mu}, {r} f[{NX}]);",
        f"const char *{p}status_name(int status);",
        f"const char *{p}build_id(void);",
    ]


def _declarations(p: str, ctype: str, with_comments: bool, scheduled: bool = False,
                  blend: bool = False) -> list[str]:
    P = p.upper()
    out = [f"typedef {ctype} {p}real;", ""]
    out += [f"#define {P}NX {NX}", f"#define {P}NU {NU}", f"#define {P}NTERMS {len(TERM_NAMES)}"]
    for name, value, meaning in STATUS_CODES:
        out.append(f"#define {P}{name} {value}" + (f"  /* {meaning} */" if with_comments else ""))
    out.append("")
    if with_comments:
        out += (_INFO_DOC % (_SCHED_DOC if scheduled else "")).splitlines()
    out.append(f"typedef struct {p}info {{")
    for kind, name, meaning in info_fields(scheduled):
        ctype_field = f"{p}real" if kind == "real" else "int"
        out.append(f"  {ctype_field} {name};" + (f"  /* {meaning} */" if with_comments else ""))
    out += [f"}} {p}info;", ""]
    if with_comments and blend:
        out += _FLOOR_DOC.splitlines()
    return out + _prototypes(p, scheduled, blend)


def _limit_defines(spec: FilterSpec, build: Build) -> list[str]:
    """The validity range as macros: public, so a host can see where the filter stops judging."""
    P = build.prefix.upper()
    lim = spec.config.limits
    values = (("V_MIN", lim.v_min, "m/s"), ("V_MAX", lim.v_max, "m/s"), ("R_MAX", lim.r_max, "rad/s"),
              ("BETA_LIMIT", math.pi / 2, "rad, exclusive"),
              ("DELTA_ABS_MAX", lim.delta_abs_max, "rad"), ("TAU_MIN", lim.tau_min, "N m"),
              ("TAU_MAX", lim.tau_max, "N m"), ("DELTA_RATE_MAX", lim.delta_rate_max, "rad/s"),
              ("TAU_RATE_MAX", lim.tau_rate_max, "N m/s"),
              ("DT", spec.config.dt, "s: the control period the filter was generated for"))
    if build.scheduled:
        rng = spec.schedule["range"]
        values += (("SCHED_V_LO", rng["v_lo"], "m/s, the schedule's fitted speeds"),
                   ("SCHED_V_HI", rng["v_hi"], "m/s"),
                   ("SCHED_MU_LO", rng["mu_lo"], "-, the schedule's fitted frictions"),
                   ("SCHED_MU_HI", rng["mu_hi"], "-"))
    out = ["/* The range in which states and requests are judged (vehicle file, [limits]). */"]
    for name, value, unit in values:
        out.append(f"#define {P}{name} {build.lit(value)}  /* {unit} */")
    return out


# The generated C's own version: bump it by hand when the emitted code's behaviour or API
# changes, so that a build identity names the generator that wrote it.
GENERATOR_VERSION = 3


def build_id(spec: FilterSpec, build: Build) -> str:
    """Which car, inputs, gains and variant a build was generated for: the vehicle name, a
    digest of every input of its safe set (the envelope's, and the schedule's for a scheduled
    build: what the derived files record; the look-ahead method's [backup] settings), the gains
    and margin, the variant, the precision, the generator's and CasADi's versions. Plain
    ASCII, no quotes or backslashes."""
    cfg = spec.config
    inputs = {"envelope": envelope_inputs(cfg.vehicle, cfg.envelope)}
    if build.scheduled and cfg.variant != "backup":  # the look-ahead method schedules no ellipse
        inputs["schedule"] = schedule_inputs(cfg.vehicle, cfg.envelope)
    if cfg.variant == "backup":  # the rollout's settings are part of its barrier
        inputs["backup"] = spec.backup.barrier_dict()
    g = cfg.gains
    return (f"{cfg.name} inputs={inputs_digest(inputs)} variant={cfg.variant}"
            f"{'+scheduled' if build.scheduled else ''} real={build.ctype} "
            f"alpha0={g.alpha0!r} alpha1={g.alpha1!r} w_delta={g.w_delta!r} w_tau={g.w_tau!r} "
            f"w_eps={g.w_eps!r} d_margin={cfg.d_margin!r} dt={cfg.dt!r} "
            f"generator={GENERATOR_VERSION} casadi={ca.__version__}")


def _recovery_define(spec: FilterSpec, build: Build) -> list[str]:
    """The look-ahead method's value of info.active when it commands its recovery policy and, for
    the blend law, where the blend runs (the law's numbers, for the host and the C checks)."""
    if spec.config.variant != "backup":
        return []
    P, s = build.prefix.upper(), spec.backup
    if s.law == "switch":
        return ["", "/* Look-ahead method, switch law: info.active is 0 (constraint inactive), 1 "
                "(active) or this: the", " * constraint could not be met in the actuator box, "
                "or h_b < 0, and the output is the recovery policy. */",
                f"#define {P}ACTIVE_RECOVERY {ACTIVE_RECOVERY}"]
    return ["", "/* Look-ahead method, blend law: the output slides from the request to the "
            "recovery policy as h_b", " * falls from BLEND_START to BLEND_START - BLEND_WIDTH "
            "(= BLEND_END; vehicle file, [backup]):", " * info.blend = clip((BLEND_START - h_b) "
            "/ BLEND_WIDTH, 0, 1). info.active is 0 (blend 0), 1", " * (0 < blend < 1) or "
            "ACTIVE_RECOVERY (blend 1: the output is the recovery policy). */",
            f"#define {P}ACTIVE_RECOVERY {ACTIVE_RECOVERY}",
            f"#define {P}BLEND_START {build.lit(s.blend_start)}",
            f"#define {P}BLEND_END {build.lit(s.blend_end)}",
            f"#define {P}BLEND_WIDTH {build.lit(s.blend_start - s.blend_end)}"]


def render_header(spec: FilterSpec, build: Build, banner: str) -> str:
    """The public header ``<prefix>filter.h``."""
    p = build.prefix
    guard = f"{p.upper()}FILTER_H"
    ident = [f"/* Build identity (also returned by {p}build_id()): an ECU can check at start-up",
             " * which car, safe-set inputs, gains and variant this filter was generated for. */",
             f"#define {p.upper()}BUILD_ID \"{build_id(spec, build)}\"", ""]
    body = "\n".join(ident + _declarations(p, build.ctype, with_comments=True,
                                           scheduled=build.scheduled, blend=blend_law(spec))
                     + [""] + _limit_defines(spec, build) + _recovery_define(spec, build))
    doc = (f"/* Inputs: x = [r rad/s, beta rad, V m/s, delta rad, tau N m],\n"
           f" * u = [delta_dot rad/s, tau_dot N m/s]. terms = [{', '.join(TERM_NAMES)}]. */")
    return (f"/* {banner} */\n#ifndef {guard}\n#define {guard}\n\n#ifdef __cplusplus\n"
            f"extern \"C\" {{\n#endif\n\n{doc}\n{body}\n\n#ifdef __cplusplus\n}}\n#endif\n\n"
            f"#endif /* {guard} */\n")


def render_cdef(build: Build, blend: bool = False) -> str:
    """The cffi cdef text: the header's declarations without guards or comments (``blend``: the
    build has the blend law's filter_step_floor)."""
    return "\n".join(_declarations(build.prefix, build.ctype, with_comments=False,
                                   scheduled=build.scheduled, blend=blend)) + "\n"


def blend_law(spec: FilterSpec) -> bool:
    """Whether the spec's filter is the look-ahead method with the blend law."""
    return spec.config.variant == "backup" and spec.backup.law == "blend"


def _floor_fields(spec: FilterSpec, build: Build, mu: dict[str, str]) -> dict[str, str]:
    """Template pieces for the blend law's floor on the blend factor (empty for other laws):
    the step's extra argument, its local and check, the argument to solve_qp, filter_step's 0
    and the public filter_step_floor (``mu``: the build's ``_mu_fields``)."""
    p, P = build.prefix, build.prefix.upper()
    if not blend_law(spec):
        return dict(floor_param="", floor_decl="", floor_check="", floor_arg="", floor_zero="",
                    floor_fn="")
    fn = (f"\nint {p}filter_step_floor(const {p}real x[{P}NX], const {p}real u_des[{P}NU]"
          f"{mu['mu_param']},\n                          {p}real blend_floor, "
          f"{p}real u_out[{P}NU], {p}info *info) {{\n  return {p}step_impl(x, u_des"
          f"{mu['mu_call']}, blend_floor, u_out, info);\n}}\n")
    check = (f"\n  floor_used = blend_floor;\n"
             f"  if (!(floor_used >= {P}ZERO && floor_used <= {P}ONE)) {{ /* also a NaN */\n"
             f"    floor_used = {P}ZERO;\n"
             f"    if (request_status == {P}OK) {{\n"
             f"      request_status = {P}ERR_REQUEST_RANGE;\n    }}\n  }}")
    return dict(floor_param=f", {p}real blend_floor", floor_decl=f"\n  {p}real floor_used;",
                floor_check=check, floor_arg=", floor_used", floor_zero=f", {P}ZERO",
                floor_fn=fn)


def _mu_fields(build: Build, has_box: bool) -> dict[str, str]:
    """Template pieces for the extra mu argument of a scheduled build (empty otherwise).

    What each slot of filter.c.in becomes in a scheduled build (fixed builds: nothing, and
    ``mu_result`` = OK, ``tau_hi_expr`` = TAU_HI or ZERO):
      mu_param        ", real mu" after x in terms/dynamics/filter_step
      mu_call         ", mu": filter_step passing it on to step_impl
      mu_decl         the locals mu_used[1] and mu_status
      mu_prepare      mu_status = check_mu(x, mu, mu_used)  (templates/sched_mu.c.in)
      mu_args         ", mu_used" to the emitted term functions
      mu_result       what terms/dynamics return: mu_status
      mu_merge        status = mu_status when no other check failed
      mu_store*, mu_null  out->schedule_status (on every path, ERR_NULL included)
      mu_batch_*      the per-row mu array of filter_step_batch
      mu_check        the check_mu function itself (templates/sched_mu.c.in)
      tau_hi_expr     the box top mu_used * TAU_PER_MU (0.999 of the friction limit at mu)
    """
    p, P = build.prefix, build.prefix.upper()
    if not build.scheduled:
        return dict(mu_param="", mu_call="", mu_decl="", mu_prepare="", mu_args="",
                    mu_result=f"{P}OK",
                    mu_merge="", mu_store="", mu_store_in="", mu_null="", mu_batch_param="", mu_batch_null="",
                    mu_batch_arg="", mu_check="",
                    tau_hi_expr=f"{P}TAU_HI" if has_box else f"{P}ZERO")
    return dict(
        mu_param=f", {p}real mu", mu_call=", mu", mu_decl=f"\n  {p}real mu_used[1];\n  int mu_status;",
        mu_prepare=f"\n  mu_status = {p}check_mu(x, mu, mu_used);", mu_args=", mu_used",
        mu_result="mu_status",
        # the schedule's status only where no other check failed; always in its own field
        mu_merge=f"\n  if (status == {P}OK) {{\n    status = mu_status;\n  }}",
        mu_store="\n  out->schedule_status = mu_status;",
        mu_store_in="\n    out->schedule_status = mu_status;",
        mu_null=f"\n    out->schedule_status = {P}ERR_NULL;",
        mu_batch_param=f", const {p}real *mu", mu_batch_null=" || mu == NULL",
        mu_batch_arg=", mu[i]",
        mu_check=Template((TEMPLATES / "sched_mu.c.in").read_text()).substitute(p=p, P=P),
        # the torque that saturates the rear tire moves with the friction estimate
        tau_hi_expr=f"mu_used[0] * {P}TAU_PER_MU")


def _variant_defines(spec: FilterSpec, build: Build) -> str:
    cfg = spec.config
    P = build.prefix.upper()
    lit = build.lit
    if cfg.variant == "paper":
        return ""
    lines = ["/* Actuator ranges kept inside the QP (vehicle file, [envelope] and [filter]). */",
             f"#define {P}DELTA_MAX {lit(cfg.envelope.delta_max)}",
             f"#define {P}TAU_LO {lit(cfg.tau_lo)}",
             f"#define {P}TAU_HI {lit(cfg.tau_hi)}",
             f"/* Scheduled filter: tau_hi = mu TAU_PER_MU, {cfg.tau_share} of the friction "
             f"limit mu Fz,r r_w at the\n * estimate (at the limit the model's torque "
             f"derivative vanishes: the filter could not cut torque). */"
             if build.scheduled else "",
             f"#define {P}TAU_PER_MU {lit(cfg.tau_share * cfg.vehicle.Fz_r * cfg.vehicle.rw)}"
             if build.scheduled else "",
             ]
    return "\n".join(line for line in lines if line) + "\n"


def _named_constants(spec: FilterSpec, build: Build) -> list[tuple[str, float, str]]:
    """(macro, value, meaning) of the model's and the barrier's numbers that the emitted terms
    use as they are: each named in the C where it appears. Only values that no other named
    number shares (a constant equal to two names is left a literal); derived products stay
    literals (CasADi folds them)."""
    cfg, P = spec.config, build.prefix.upper()
    v, e = cfg.vehicle, cfg.ellipse
    candidates = [("LF", v.lf, "m, CG to front axle"), ("LR", v.lr, "m, CG to rear axle"),
                  ("MASS", v.m, "kg"), ("IZ", v.Iz, "kg m^2, yaw inertia"),
                  ("CF", v.Cf, "N/rad, front cornering stiffness"),
                  ("CR", v.Cr, "N/rad, rear cornering stiffness")]
    if not build.scheduled:  # the scheduled ellipse is a function of (V, mu), not numbers
        candidates += [("ELLIPSE_A", e.a, "1/rad^2"), ("ELLIPSE_B", e.b, "s/rad^2"),
                       ("ELLIPSE_C", e.c, "s^2/rad^2"),
                       ("ELLIPSE_D_FILTER", e.d - cfg.d_margin, "-, d - d_margin")]
    values = [value for _, value, _ in candidates]
    return [(f"{P}{name}", value, meaning) for name, value, meaning in candidates
            if values.count(value) == 1]


def _constants_used(fn: ca.Function) -> set[float]:
    """The constants of a CasADi Function's instruction list."""
    return {fn.instruction_constant(k) for k in range(fn.n_instructions())
            if fn.instruction_id(k) == ca.OP_CONST}


def _constant_defines(constants: list[tuple[str, float, str]], build: Build) -> str:
    lines = ["/* The model's and the barrier's numbers, named where the terms use them (vehicle",
             " * file and envelope file); products of them appear as literals. */"]
    lines += [f"#define {name} {build.lit(value)}  /* {meaning} */"
              for name, value, meaning in constants]
    return "\n".join(lines) + "\n\n"


def render_source(spec: FilterSpec, build: Build, banner: str, header_name: str) -> str:
    """The C source ``<prefix>filter.c``."""
    cfg = spec.config
    p, P, single, lit = build.prefix, build.prefix.upper(), build.single, build.lit
    ctype = build.ctype
    real = f"{p}real"

    used = _constants_used(spec.terms) | _constants_used(spec.dynamics)
    if cfg.variant == "backup":  # the rollout's functions (codegen/backup.py)
        used = {c for fn in (*spec.rollout_functions().values(), spec.dynamics)
                for c in _constants_used(fn)}
    constants = [c for c in _named_constants(spec, build) if c[1] in used]
    names = {value: name for name, value, _ in constants}
    terms = emit_function(spec.terms, f"{p}eval_terms", real, single, names)
    dynamics = emit_function(spec.dynamics, f"{p}eval_dynamics", real, single, names)
    if cfg.variant == "backup":  # eval_terms is the rollout loop, after eval_dynamics it calls
        terms, dynamics = dynamics, backup.backup_term_functions(spec, build, names)
        qp = backup.backup_defines(spec, build) + backup.backup_qp(spec, build)
    elif cfg.variant == "bounded":
        qp = bounded_qp(build)
    else:
        qp = Template((TEMPLATES / f"qp_{cfg.variant}.c.in").read_text()).substitute(p=p, P=P)
    gains = cfg.gains
    mu = _mu_fields(build, cfg.variant != "paper")
    sfx = "f" if single else ""
    cases = "\n".join(f"    case {P}{name}: return \"{name}\";" for name, _, _ in STATUS_CODES)
    return Template((TEMPLATES / "filter.c.in").read_text()).substitute(
        banner=banner, vehicle=cfg.name, variant=cfg.variant, p=p, P=P, ctype=ctype,
        header=header_name, m_fabs=f"fabs{sfx}", m_copysign=f"copysign{sfx}",
        zero=lit(0.0), one=lit(1.0), p0=lit(gains.p0), p1=lit(gains.p1), w_delta=lit(gains.w_delta),
        w_tau=lit(gains.w_tau), w_eps=lit(gains.w_eps),
        variant_defines=_variant_defines(spec, build),
        term_functions=_constant_defines(constants, build) + terms + "\n" + dynamics,
        qp_solver=qp, status_cases=cases, **mu, **_floor_fields(spec, build, mu))


def render_record(spec: FilterSpec, build: Build) -> str:
    """JSON record of the numbers a filter was generated with (read by the Python wrapper)."""
    cfg = spec.config
    record = {
        "prefix": build.prefix, "real": build.ctype, "vehicle_file": repo_relative(cfg.path), "variant": cfg.variant, "name": cfg.name,
        "vehicle": {k: v for k, v in asdict(cfg.vehicle).items()},
        "envelope": asdict(cfg.envelope), "gains": asdict(cfg.gains), "dt": cfg.dt,
        "limits": asdict(cfg.limits),
        "input_bounds": ({"delta_max": cfg.envelope.delta_max, "tau_lo": cfg.tau_lo,
                          "tau_hi": cfg.tau_hi,
                          "tau_per_mu": (cfg.tau_share * cfg.vehicle.Fz_r * cfg.vehicle.rw
                                         if build.scheduled else None)}
                         if cfg.variant != "paper" else None),
        "ellipse": {k: getattr(cfg.ellipse, k) for k in ("a", "b", "c", "d", "placeholder")},
        "d_margin": cfg.d_margin,
        "scheduled": build.scheduled,
        "schedule_range": spec.schedule["range"] if build.scheduled else None,
        "status_codes": {name: value for name, value, _ in STATUS_CODES},
        "term_names": list(TERM_NAMES),
        "casadi_version": ca.__version__,
        "build_id": build_id(spec, build),
    }
    if cfg.variant == "backup":  # the rollout's settings (vehicle file, [backup])
        record["backup"] = spec.backup.as_dict()
    return json.dumps(record, indent=2, sort_keys=True) + "\n"
