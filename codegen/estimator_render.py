"""The friction estimator and the friction-aware filter as C: headers, sources, cdefs, records.

``<prefix>est_filter.{h,c}`` (and ``<prefix>f32_est_filter`` in float when the vehicle file asks
for single precision): the EKF of ``symbolic/estimator.py``, the caller owning its state.
``<prefix>fa_filter.{h,c}``: estimator + the scheduled filter ``<prefix>sched_filter_step`` at
the friction the rule picks (link both .c files). Nothing here stamps a time.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from string import Template

import casadi as ca

from ..symbolic.estimator import EstimatorSpec
from ..vehicles.backup import BlendHold
from .emit import c_literal, emit_function
from .status import EST_STATUS_CODES, STATUS_CODES
from .text import TEMPLATES


EST_OUT_FIELDS = (("real", "mu_hat"), ("real", "mu_sigma"), ("real", "sensitivity"),
                  ("int", "excited"), ("int", "jumped"), ("int", "status"))
FA_INFO_FIELDS = (("real", "h"), ("real", "lfh"), ("real", "lf2h"), ("real", "lglfh[2]"),
                  ("real", "slack"), ("int", "active"), ("int", "clipped"), ("int", "status"),
                  ("real", "blend"), ("int", "schedule_status"), ("real", "mu_hat"), ("real", "mu_sigma"),
                  ("real", "mu_used"), ("real", "sensitivity"), ("int", "excited"),
                  ("int", "jumped"), ("int", "est_status"))
GENERATOR_VERSION = 1


def _lit(v: float, single: bool) -> str:
    return c_literal(float(v), single)


def _est_declarations(p: str, ctype: str) -> list[str]:
    P = p.upper()
    out = [f"typedef {ctype} {p}real;", ""]
    out += [f"#define {P}{name} {value}" for name, value, _ in EST_STATUS_CODES]
    out += ["", f"typedef struct {p}state {{", f"  {p}real z[4];", f"  {p}real P[16];",
            f"  {p}real jump;", f"  {p}real mu0;", f"  {p}real sens;", "  long last_tick;",
            "  int started;", "  int excited;", f"}} {p}state;", "",
            f"typedef struct {p}out {{"]
    out += [f"  {p + 'real' if k == 'real' else 'int'} {n};" for k, n in EST_OUT_FIELDS]
    out += [f"}} {p}out;", "",
            f"int {p}init({p}state *s, {p}real mu0);",
            f"int {p}step({p}state *s, const {p}real x[5], long tick, {p}out *out);",
            f"const char *{p}status_name(int status);"]
    return out


def _est_defines(spec: EstimatorSpec, p: str, single: bool) -> list[str]:
    P, t, lim = p.upper(), spec.tuning, spec.config.limits
    vals = (("DT", spec.config.dt, "s: the control period (one tick)"),
            ("MU0_DEFAULT", spec.config.vehicle.mu, "- : mu0 when init is given none in range"),
            ("MU_MIN", t.mu_min, "- : the estimate is kept in [MU_MIN, MU_MAX]"),
            ("MU_MAX", t.mu_max, "-"), ("MU_FLOOR", t.mu_floor, "- : the lowest friction used"),
            ("EXCITE_THRESHOLD", t.excite_threshold, "- : excited when sensitivity > this"),
            ("V_MIN", lim.v_min, "m/s: measurements outside [limits] are skipped"),
            ("V_MAX", lim.v_max, "m/s"), ("R_MAX", lim.r_max, "rad/s"),
            ("BETA_LIMIT", math.pi / 2, "rad, exclusive"),
            ("DELTA_ABS_MAX", lim.delta_abs_max, "rad"), ("TAU_MIN", lim.tau_min, "N m"),
            ("TAU_MAX", lim.tau_max, "N m"))
    out = [f"#define {P}{n} {_lit(v, single)}  /* {u} */" for n, v, u in vals]
    return out + [f"#define {P}MAX_GAP {int(t.max_gap)}L  /* ticks */"]


def _guarded(p: str, banner: str, doc: str, body: list[str], includes: str = "") -> str:
    guard = f"{p.upper()}FILTER_H"
    return (f"/* {banner} */\n#ifndef {guard}\n#define {guard}\n{includes}\n#ifdef __cplusplus\n"
            f"extern \"C\" {{\n#endif\n\n{doc}\n" + "\n".join(body)
            + f"\n\n#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {guard} */\n")


EST_DOC = """/* Friction estimator (docs/estimator.md): an EKF on z = (r, beta, V, mu).
 * x = [r rad/s, beta rad, V m/s (measured), delta rad, tau N m (applied)], one call per control
 * period with the host's tick counter (tick = last accepted tick + 1; see the status codes).
 * The caller owns the state: init it once (mu0: the reset default; out of range -> MU0_DEFAULT),
 * then step. out: mu_hat, mu_sigma (its standard deviation), sensitivity (|dh/dmu| of the
 * predicted measurement over one period, in noise units), excited (sensitivity above
 * EXCITE_THRESHOLD: the estimate was updated), jumped (a friction change was detected and the
 * variance inflated), status (also returned). */"""


def render_est_header(spec: EstimatorSpec, p: str, single: bool, banner: str) -> str:
    ctype = "float" if single else "double"
    return _guarded(p, banner, EST_DOC, _est_declarations(p, ctype) + [""]
                    + _est_defines(spec, p, single))


def render_est_cdef(p: str, single: bool) -> str:
    return "\n".join(_est_declarations(p, "float" if single else "double")) + "\n"


def render_est_source(spec: EstimatorSpec, p: str, single: bool, banner: str,
                      header: str) -> str:
    t = spec.tuning
    real = f"{p}real"
    lit = lambda v: _lit(v, single)  # noqa: E731
    sfx = "f" if single else ""
    cases = "\n".join(f"    case {p.upper()}{n}: return \"{n}\";" for n, _, _ in EST_STATUS_CODES)
    return Template((TEMPLATES / "estimator.c.in").read_text()).substitute(
        banner=banner, vehicle=spec.config.name, p=p, P=p.upper(), header=header,
        zero=lit(0.0), one=lit(1.0), half=lit(0.5), m_fabs=f"fabs{sfx}", m_sqrt=f"sqrt{sfx}",
        r_diag=", ".join(lit(s * s) for s in t.meas_std),
        meas_std=", ".join(lit(s) for s in t.meas_std),
        q_diag=", ".join(lit(s * s) for s in t.process_std),
        p_floor=", ".join(lit(v) for v in t.p_floor),
        q_mu=lit(t.mu_walk_std ** 2), q_mu_idle=lit(t.mu_walk_std_idle ** 2),
        p_mu0=lit(t.mu0_std ** 2), p_mu_max=lit(t.mu_sigma_max ** 2),
        jump_alpha=lit(t.jump_alpha), jump_level=lit(t.jump_level),
        p_mu_jump=lit(t.mu_jump_std ** 2),
        predict_function=emit_function(spec.predict, f"{p}eval_predict", real, single),
        status_cases=cases)


def est_build_id(spec: EstimatorSpec, p: str, single: bool) -> str:
    t = spec.tuning
    return (f"{spec.config.name} estimator prefix={p} real={'float' if single else 'double'} "
            f"dt={spec.config.dt!r} tuning={json.dumps(t.as_dict(), sort_keys=True)} "
            f"generator={GENERATOR_VERSION} casadi={ca.__version__}").replace('"', "'")


def render_est_record(spec: EstimatorSpec, p: str, single: bool, vehicle_file: str) -> str:
    rec = {"prefix": p, "kind": "estimator", "real": "float" if single else "double",
           "name": spec.config.name, "vehicle_file": vehicle_file, "dt": spec.config.dt,
           "tuning": spec.tuning.as_dict(),
           "status_codes": {n: v for n, v, _ in EST_STATUS_CODES},
           "casadi_version": ca.__version__, "build_id": est_build_id(spec, p, single)}
    return json.dumps(rec, indent=2, sort_keys=True) + "\n"


# ---- the friction-aware filter ---------------------------------------------------------------

FA_DOC = """/* Friction-aware filter: the estimator (%(e)sstep) + the scheduled filter
 * (%(s)sfilter_step) at mu_used. Link %(e)sfilter.c and %(s)sfilter.c with this file.
 * Each step: update the estimate with x (measured r, beta, V; applied delta, tau) at tick,
 * pick mu_used = clip(mu_hat - K_SIGMA max(0, mu_sigma - SIGMA_OK), MU_FLOOR, the schedule's
 * SCHED_MU_HI) (while not excited mu_sigma grows, so mu_used falls to MU_FLOOR; never the last
 * estimate unchanged), then filter u_des at mu_used. The return value and info.status are the
 * filter's (the command's safety: its table, docs/filter.md, "Bad input"); schedule_status is the
 * schedule's own check; est_status the estimator's (EST_* codes): nothing is hidden. */"""


def _fa_declarations(p: str, est: str, sched: str, held: bool) -> list[str]:
    hold_fields = ([f"  {p}real hold_blend;  /* the blend factor of the last filtered call */",
                    f"  {p}real hold_raw;  /* its state's own (stateless) blend */",
                    "  long hold_tick;  /* its tick */",
                    "  long hold_active_tick;  /* the last tick with the barrier active "
                    "(h_b < BLEND_START) */",
                    "  int hold_started;  /* 0 after init or an unfiltered call: no hold */"]
                   if held else [])
    out = [f"typedef double {p}real;  /* = {sched}real */", "",
           f"typedef struct {p}state {{", f"  {est}state est;", *hold_fields,
           f"}} {p}state;", "",
           f"typedef struct {p}info {{"]
    out += [f"  {p + 'real' if k == 'real' else 'int'} {n};" for k, n in FA_INFO_FIELDS]
    out += [f"}} {p}info;", "",
            f"int {p}init({p}state *s, {p}real mu0);",
            f"int {p}step({p}state *s, const {p}real x[5], const {p}real u_des[2], long tick, "
            f"{p}real u_out[2], {p}info *info);",
            f"const char *{p}build_id(void);"]
    return out


def render_fa_header(spec: EstimatorSpec, p: str, est: str, sched: str, banner: str,
                     build_id: str, hold: BlendHold | None) -> str:
    P = p.upper()
    t = spec.tuning
    defs = [f"#define {P}K_SIGMA {_lit(t.k_sigma, False)}",
            f"#define {P}SIGMA_OK {_lit(t.sigma_ok, False)}",
            f"#define {P}MU_FLOOR {_lit(t.mu_floor, False)}",
            f"#define {P}DT {_lit(spec.config.dt, False)}",
            f"#define {P}MU0 {_lit(spec.config.vehicle.mu, False)}  /* the vehicle file's mu: "
            "a new car's start (init's mu0) */",
            f"#define {P}BUILD_ID \"{build_id}\""]
    if hold is not None:
        defs[-1:-1] = [
            "/* The hold on the blend factor (vehicle file, [backup] hold_release): while the "
            "barrier is", " * active the blend falls at most HOLD_STEP per period (1: no hold), "
            "once it is inactive at", " * most HOLD_QUIET_STEP, and never stays more than "
            "HOLD_BAND above the last call's own blend", " * ([backup] hold_band; 1: no band); "
            "after HOLD_QUIET inactive periods the request passes. */",
            f"#define {P}HOLD_RELEASE {_lit(hold.release, False)}  /* 1/s */",
            f"#define {P}HOLD_QUIET {hold.quiet}  /* periods */",
            f"#define {P}HOLD_STEP {_lit(hold.step, False)}",
            f"#define {P}HOLD_QUIET_STEP {_lit(hold.quiet_step, False)}",
            f"#define {P}HOLD_BAND {_lit(hold.band, False)}"]
    inc = f'\n#include "{est}filter.h"\n#include "{sched}filter.h"\n'
    return _guarded(p, banner, FA_DOC % {"e": est, "s": sched},
                    _fa_declarations(p, est, sched, hold is not None) + [""] + defs, inc)


def render_fa_cdef(p: str, est: str, sched: str, held: bool) -> str:
    return "\n".join(_fa_declarations(p, est, sched, held)) + "\n"


def render_fa_source(p: str, est: str, sched: str, banner: str, header: str,
                     held: bool) -> str:
    """``held``: the scheduled filter has the blend law, whose blend this build holds
    (templates/fa_hold.c.in); else each step is the scheduled filter's alone."""
    keys = dict(p=p, P=p.upper(), e=est, E=est.upper(), s=sched, S=sched.upper())
    if held:
        pieces = dict(
            hold_fns=Template((TEMPLATES / "fa_hold.c.in").read_text()).substitute(**keys),
            hold_init=("  s->hold_blend = 0.0;\n  s->hold_raw = 0.0;\n  s->hold_tick = 0;\n"
                       "  s->hold_active_tick = 0;\n  s->hold_started = 0;\n"),
            step_call=(f"    status = {sched}filter_step_floor(x, u_des, mu_used, "
                       f"{p}hold_floor(s, tick), u_out, &f);\n"
                       f"    {p}hold_update(s, tick, status, &f);\n"))
    else:
        pieces = dict(hold_fns="", hold_init="",
                      step_call=f"    status = {sched}filter_step(x, u_des, mu_used, u_out, &f);\n")
    return Template((TEMPLATES / "friction_aware.c.in").read_text()).substitute(
        banner=banner, header=header, **keys, **pieces)


def fa_build_id(spec: EstimatorSpec, p: str, sched_build_id: str,
                hold: BlendHold | None) -> str:
    held = "" if hold is None else f" hold_release={hold.release!r} hold_band={hold.band!r}"
    return (f"{est_build_id(spec, p, False)}{held} "
            f"filter=[{sched_build_id}]").replace('"', "'")


def render_fa_record(spec: EstimatorSpec, p: str, est: str, sched: str, vehicle_file: str,
                     build_id: str, sched_record: dict) -> str:
    rec = dict(sched_record)
    rec.update({"prefix": p, "kind": "friction_aware", "estimator_prefix": est,
                "filter_prefix": sched, "links": [est, sched], "tuning": spec.tuning.as_dict(),
                "est_status_codes": {n: v for n, v, _ in EST_STATUS_CODES},
                "status_codes": {n: v for n, v, _ in STATUS_CODES},
                "vehicle_file": vehicle_file, "build_id": build_id})
    return json.dumps(rec, indent=2, sort_keys=True) + "\n"
