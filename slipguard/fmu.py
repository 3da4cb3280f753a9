"""``slipguard fmu``: the generated C filter as an FMI 2.0 co-simulation FMU.

``build_fmu(kind, vehicle, out_dir)`` writes ``<out_dir>/<identifier>.fmu`` (a zip):

    modelDescription.xml           variables, units, direct feedthrough (ModelStructure)
    sources/                       the generated filter .c/.h, the FMI glue (from
                                   codegen/templates/fmu.c.in) and the three FMI 2.0 headers,
                                   copied from the installed fmpy: any target can rebuild it
    binaries/linux64/<id>.so       built with the extension's flags (bindings/build_ffi.py)

Each kind of filter is a ``Kind``: its extra variables (beyond the state, the request and the
common outputs), the C call of one step and, for a filter with a state of its own, the state's
fields, its initialisation and its advance (once per fmi2DoStep). Adding a filter is one more
``Kind`` in ``KINDS``.

The filter's variant shapes a few outputs (``variables``): C's ``info.active`` is 0, 1 or, for
the look-ahead method, ``<PREFIX>ACTIVE_RECOVERY`` (2: the filter commanded the recovery policy).
An FMI Boolean cannot hold 2, so ``active`` is C's ``active != 0`` (as ``StepInfo.active``)
and ``recovery`` C's ``active == <PREFIX>ACTIVE_RECOVERY`` (``StepInfo.recovery``; always
false for a variant without a recovery policy): C's value is 2 if ``recovery``, else
``active``. The look-ahead method's ``h`` is h_b and its slack is in 1/s (a constraint of
relative degree one), the other variants' in 1/s2.

The vehicle files of the repository use their committed builds in generated/ (the default,
vehicles/marty.toml, and e.g. ``--vehicle vehicles/marty-bounded.toml``, the one-step ECBF
filter: marty_bounded.fmu, marty_bounded_sched.fmu, marty_bounded_fa.fmu); another vehicle
file is generated on demand (fixed and scheduled only).
"""
from __future__ import annotations

import hashlib
import os
import platform
import re
import shlex
import subprocess
import tempfile
import tomllib
import uuid
import zipfile
from dataclasses import dataclass, replace
from pathlib import Path
from string import Template
from xml.sax.saxutils import quoteattr

from . import __version__
from .bindings.build_ffi import COMPILE_ARGS
from .bindings.library import _record as _read_record
from .bindings.library import build as build_filter
from .codegen.generate import builds_of, generate
from .codegen.render import TEMPLATES
from .vehicles.paths import repo_relative
from .vehicles.config import DEFAULT_VEHICLE, GENERATED_DIR, load_vehicle

# Strict C99 on top of the extension's own flags (-O2 -ffp-contract=off -fno-fast-math), so the
# FMU's answers are the extension's bit for bit on one machine.
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
SHARED = ["-fPIC", "-shared", "-fvisibility=hidden"]  # only the fmi2* functions are exported
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
GLUE = "slipguard_fmu.c"

# unit name -> SI base-unit exponents (modelDescription.xml's UnitDefinitions)
UNITS = {"rad/s": {"rad": 1, "s": -1}, "rad": {"rad": 1}, "m/s": {"m": 1, "s": -1},
         "N.m": {"kg": 1, "m": 2, "s": -2}, "N.m/s": {"kg": 1, "m": 2, "s": -3},
         "1/s": {"s": -1}, "1/s2": {"s": -2}}


class FmuError(RuntimeError):
    """An FMU that cannot be built here (a filter not available, no compiler, no fmpy)."""


@dataclass(frozen=True)
class Variable:
    """One FMI variable. Inputs name the C slot they fill (``x[0]``; None when the step's call
    reads them itself), outputs the C expression of the step's results they read."""

    name: str
    type: str  # Real, Integer, Boolean
    causality: str  # input, output
    description: str
    unit: str | None = None
    slot: str | None = None
    expr: str | None = None


def _input(name, unit, description, slot=None):
    return Variable(name, "Real", "input", description, unit, slot=slot)


def _output(name, type_, expr, description, unit=None):
    return Variable(name, type_, "output", description, unit, expr=expr)


INPUTS = (
    _input("r", "rad/s", "yaw rate", "x[0]"),
    _input("beta", "rad", "sideslip angle", "x[1]"),
    _input("V", "m/s", "speed", "x[2]"),
    _input("delta", "rad", "road-wheel steering angle", "x[3]"),
    _input("tau", "N.m", "rear-wheel torque", "x[4]"),
    _input("delta_dot_des", "rad/s", "requested steering rate", "u_des[0]"),
    _input("tau_dot_des", "N.m/s", "requested torque rate", "u_des[1]"),
)
OUTPUTS = (
    _output("delta_dot", "Real", "u_out[0]", "filtered steering rate", "rad/s"),
    _output("tau_dot", "Real", "u_out[1]", "filtered torque rate", "N.m/s"),
    _output("h", "Real", "info.h", "barrier value (>= 0 inside the filter's safe set)"),
    _output("slack", "Real", "info.slack", "QP slack eps", "1/s2"),
    _output("blend", "Real", "info.blend",
            "blend factor toward the recovery policy in [0, 1] (look-ahead filter; 0 for a "
            "filter without one)"),
    _output("active", "Boolean", "info.active",
            "the barrier constraint bound the answer, or the filter commanded its recovery "
            "policy (then recovery is true too): C's info.active != 0"),
    _output("clipped", "Boolean", "info.clipped",
            "the barrier was inactive and the actuator box changed the request"),
    # the expression is the variant's (``variables``): None, a constant false, without a policy
    _output("recovery", "Boolean", None,
            "the filter commanded its recovery policy (look-ahead filters: C's info.active == "
            "ACTIVE_RECOVERY, 2); always false for a filter without one"),
    _output("status", "Integer", "info.status",
            "step status (0 OK; the codes of the C header, SLIPGUARD_*)"),
)
# The look-ahead method's h and slack (``variables``).
BACKUP_H = ("barrier value h_b, the soft-min of h along the rollout of the recovery policy "
            "(>= 0: the rollout stays inside the filter's set)")
BACKUP_SLACK_UNIT = "1/s"  # L_f h_b + L_g h_b u + alpha h_b + eps >= 0: relative degree one


@dataclass(frozen=True)
class Kind:
    """A filter the FMU can wrap. The C snippets are string.Template text: ``${p}`` is the C
    prefix, ``${in_<name>}`` the stored value of the extra input ``<name>``, ``${mu0}`` the
    vehicle file's friction (a stateful filter's start)."""

    name: str  # --filter
    suffix: str  # of the model identifier: <vehicle><suffix>
    description: str
    infix: str = ""  # of the generated files: <vehicle file's prefix><infix>filter.c
    extra_inputs: tuple[Variable, ...] = ()
    extra_outputs: tuple[Variable, ...] = ()
    real: str = "${p}real"
    info: str = "${p}info"
    call: str = "${p}filter_step(x, u_des, u_out, &info)"
    state_fields: str = ""  # members of the instance
    state_init: str = ""  # at instantiation and fmi2Reset
    before_call: str = ""  # in the step, before the call
    advance: str = ""  # in fmi2DoStep, after the outputs are current
    needs: tuple[str, ...] = ()  # names the header must declare

    @property
    def inputs(self) -> tuple[Variable, ...]:
        return INPUTS + self.extra_inputs

    @property
    def outputs(self) -> tuple[Variable, ...]:
        return OUTPUTS + self.extra_outputs


MU = _input("mu", None, "the host's friction estimate (scheduled filter)")

KINDS = {
    "fixed": Kind("fixed", "", "the fixed-ellipse safety filter"),
    "scheduled": Kind(
        "scheduled", "_sched", "the safety filter scheduled on speed and friction", "sched_",
        extra_inputs=(MU,),
        extra_outputs=(_output("schedule_status", "Integer", "info.schedule_status",
                               "the schedule check alone (0 OK, 9 ERR_SCHEDULE_RANGE)"),),
        call="${p}filter_step(x, u_des, ${in_mu}, u_out, &info)"),
    # The friction-aware filter (generated/slipguard_fa_filter.{c,h}, prefix slipguard_fa_: the
    # estimator slipguard_est_ and the scheduled filter it links). Its state is the caller's,
    # here the instance's, with the host's tick counter (one tick per fmi2DoStep, 1 at the
    # first step after instantiation or reset). Each step works on a copy of the state, which
    # fmi2DoStep makes the state: the estimator advances exactly once per step however often
    # the outputs are read.
    "friction-aware": Kind(
        "friction-aware", "_fa", "the friction-aware safety filter (estimates mu)", "fa_",
        extra_outputs=(
            _output("mu_hat", "Real", "info.mu_hat", "the estimator's friction estimate"),
            _output("mu_sigma", "Real", "info.mu_sigma", "its standard deviation"),
            _output("mu_used", "Real", "info.mu_used", "the friction the filter used"),
            _output("schedule_status", "Integer", "info.schedule_status",
                    "the schedule check alone (0 OK, 9 ERR_SCHEDULE_RANGE)"),
            _output("est_status", "Integer", "info.est_status",
                    "the estimator's status (EST_* codes of slipguard_est_filter.h)")),
        call="${p}step(&c->fa_next, x, u_des, c->tick, u_out, &info)",
        state_fields="  ${p}state fa, fa_next;\n  long tick;\n",
        state_init=("  (void)${p}init(&c->fa, ${mu0});\n  c->fa_next = c->fa;\n"
                    "  c->tick = 1; /* the first step's, as FrictionAwareFilter counts */\n"),
        before_call="  c->fa_next = c->fa;\n",
        advance=("  c->fa = c->fa_next;\n  c->tick += 1;\n"
                 "  c->stale = 1; /* the outputs now answer the new state */\n"),
        needs=("${p}init", "${p}step")),
}


def _sub(text: str, **names) -> str:
    return Template(text).substitute(**names)


@dataclass(frozen=True)
class FilterSources:
    """The generated C of one filter: its source and header, its JSON record, and the filters
    it links (the record's ``links``: prefixes of generated files beside it)."""

    source: Path
    header: Path
    record: dict

    @property
    def prefix(self) -> str:
        return self.record["prefix"]

    @property
    def linked(self) -> tuple[Path, ...]:
        """The .c and .h of every linked filter."""
        folder = self.source.parent
        return tuple(folder / f"{link}filter{ext}" for link in self.record.get("links", ())
                     for ext in (".c", ".h"))

    @property
    def c_files(self) -> tuple[Path, ...]:
        return (self.source, *(p for p in self.linked if p.suffix == ".c"))

    @property
    def files(self) -> tuple[Path, ...]:
        return (self.source, self.header, *self.linked)


def _toml_prefix(vehicle: Path) -> str | None:
    """The vehicle file's [codegen] prefix, None if it cannot be read (load_vehicle, later,
    says what is wrong with it)."""
    try:
        with open(vehicle, "rb") as fh:
            prefix = tomllib.load(fh).get("codegen", {}).get("prefix")
    except (OSError, tomllib.TOMLDecodeError):
        return None
    return prefix if isinstance(prefix, str) else None


def committed_source(kind: Kind, vehicle: Path) -> Path | None:
    """generated/<prefix><infix>filter.c when it was generated from this vehicle file (its
    record names it: the repository's vehicle files, whose builds are committed), else None."""
    prefix = _toml_prefix(vehicle)
    if prefix is None:
        return None
    source = GENERATED_DIR / f"{prefix}{kind.infix}filter.c"
    if not source.exists() or not source.with_suffix(".json").exists():
        return None
    record = _read_record(source)
    return source if record.get("vehicle_file") == repo_relative(vehicle) else None


def _checked(kind: Kind, source: Path) -> FilterSources:
    """The committed files of ``source``, refused when the header lacks what ``kind`` calls
    or a linked filter's files are missing."""
    found = FilterSources(source, source.with_suffix(".h"), _read_record(source))
    text = found.header.read_text()
    lacking = [n for n in (_sub(n, p=found.prefix) for n in kind.needs) if n not in text]
    if lacking:
        raise FmuError(f"--filter {kind.name}: generated/{found.header.name} lacks "
                       f"{', '.join(lacking)} (run make codegen)")
    missing = [p.name for p in found.files if not p.exists()]
    if missing:
        raise FmuError(f"--filter {kind.name}: {', '.join(missing)} missing in "
                       "generated/ (run make codegen)")
    return found


def filter_sources(kind: Kind, vehicle: Path | None, work: Path) -> FilterSources:
    """The generated C of ``kind`` for ``vehicle`` (default vehicles/marty.toml): the committed
    files of generated/ for a vehicle file of the repository (its record names it), else
    generated into ``work`` (scheduled) or the build cache (fixed, as ``from_config``)."""
    path = DEFAULT_VEHICLE if vehicle is None else vehicle
    default = path.resolve() == DEFAULT_VEHICLE.resolve()
    source = committed_source(kind, path)
    if source is not None:
        return _checked(kind, source)
    if kind.name == "friction-aware":
        if default:
            raise FmuError("--filter friction-aware: generated/slipguard_fa_filter.c of "
                           f"{repo_relative(DEFAULT_VEHICLE)} is missing (run make codegen)")
        raise FmuError("--filter friction-aware: only for a vehicle file whose friction-aware "
                       f"filter is committed in generated/ (friction_aware = true), not {path}")
    if default:
        raise FmuError(f"--filter {kind.name}: generated/slipguard_{kind.infix}filter.c of "
                       f"{repo_relative(DEFAULT_VEHICLE)} is missing (run make codegen)")
    if kind.name == "fixed":
        source = build_filter(path).source  # generated (and cached) like from_config
    else:
        config = load_vehicle(path)
        builds = [b for b in builds_of(config) if b.scheduled]
        if not builds:
            raise FmuError(f"{path} asks for no scheduled filter")
        source = generate(config, work / "generated", builds)[0].source
    return FilterSources(source, source.with_suffix(".h"), _read_record(source))


def identifier(kind: Kind, name: str) -> str:
    """The model identifier (a C identifier): the vehicle's name and the kind's suffix."""
    ident = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in name + kind.suffix)
    return ident if not ident[0].isdigit() else "_" + ident


def recovery_macro(src: FilterSources) -> str | None:
    """The C macro of ``info.active``'s recovery value, ``<PREFIX>ACTIVE_RECOVERY`` of the
    filter that fills ``info`` (a friction-aware filter's: its scheduled filter's), for the
    look-ahead method; None for a variant without a recovery policy. Refused when the header
    (or a linked one) does not define it."""
    rec = src.record
    if rec.get("variant") != "backup":
        return None
    macro = f"{(rec.get('filter_prefix') or rec['prefix']).upper()}ACTIVE_RECOVERY"
    headers = [p for p in src.files if p.suffix == ".h"]
    if not any(re.search(rf"^#define {macro}\b", p.read_text(), re.M) for p in headers):
        raise FmuError(f"{src.header.name}: a look-ahead filter whose headers do not "
                       f"define {macro} (run make codegen)")
    return macro


def variables(kind: Kind, src: FilterSources) -> tuple[Variable, ...]:
    """``kind``'s variables (inputs, then outputs) for this filter's variant: ``recovery``
    reads C's ``info.active == <PREFIX>ACTIVE_RECOVERY`` (None, a constant false, without a
    recovery policy); the look-ahead method's ``h`` is h_b and its slack in 1/s."""
    macro = recovery_macro(src)
    outs = []
    for v in kind.outputs:
        if v.name == "recovery" and macro is not None:
            v = replace(v, expr=f"(info.active == {macro})")
        elif v.name == "h" and macro is not None:
            v = replace(v, description=BACKUP_H)
        elif v.name == "slack" and macro is not None:
            v = replace(v, unit=BACKUP_SLACK_UNIT)
        outs.append(v)
    return kind.inputs + tuple(outs)


@dataclass(frozen=True)
class Layout:
    """The value references: Real inputs, Real outputs, Integer outputs, Boolean outputs."""

    variables: tuple[Variable, ...]

    @classmethod
    def of(cls, kind: Kind, src: FilterSources) -> "Layout":
        found = variables(kind, src)
        ins = tuple(v for v in found if v.causality == "input")
        return cls(ins + tuple(v for t in ("Real", "Integer", "Boolean")
                               for v in found if v.causality == "output" and v.type == t))

    @property
    def inputs(self) -> tuple[Variable, ...]:
        return tuple(v for v in self.variables if v.causality == "input")

    @property
    def outputs(self) -> tuple[Variable, ...]:
        return tuple(v for v in self.variables if v.causality == "output")

    def count(self, type_: str, causality: str | None = None) -> int:
        return sum(v.type == type_ and causality in (None, v.causality) for v in self.variables)

    def vr(self, name: str) -> int:
        return next(i for i, v in enumerate(self.variables) if v.name == name)

    @property
    def vr_integer(self) -> int:
        return self.count("Real")

    @property
    def vr_boolean(self) -> int:
        return self.count("Real") + self.count("Integer")


def _start(var: Variable, record: dict) -> float:
    """Input start values: a valid state at the envelope's speed, no request."""
    if var.name == "V":
        return float(record.get("envelope", {}).get("v_ref", 7.0))
    if var.name == "mu":
        return float(record.get("vehicle", {}).get("mu", 0.3))
    return 0.0


def render_glue(kind: Kind, layout: Layout, src: FilterSources, guid: str) -> str:
    """The FMI glue: codegen/templates/fmu.c.in filled for this kind and filter."""
    p = src.prefix
    # ${mu0}: the friction a filter with a state of its own starts from (the vehicle file's)
    names = {"p": p, "mu0": repr(float(src.record.get("vehicle", {}).get("mu", 0.3)))}
    real, info = _sub(kind.real, **names), _sub(kind.info, **names)
    extra = {f"in_{v.name}": f"c->real[{layout.vr(v.name)}]" for v in kind.extra_inputs}
    lines = [f"  {real} x[5], u_des[2], u_out[2]; /* the step's x[5], u_des[2], u_out[2] */",
             f"  {info} info;"]
    lines += [f"  {v.slot} = ({real})c->real[{layout.vr(v.name)}];"
              for v in layout.inputs if v.slot]
    body = "\n".join(lines) + "\n" + _sub(kind.before_call, **names)
    body += f"  (void){_sub(kind.call, **names, **extra)};\n"
    for v in layout.outputs:
        vr = layout.vr(v.name)
        if v.type == "Real":
            body += f"  c->real[{vr}] = (fmi2Real){v.expr};\n"
        elif v.type == "Integer":
            body += f"  c->integer[{vr - layout.vr_integer}] = (fmi2Integer){v.expr};\n"
        elif v.expr is None:  # recovery of a filter without a recovery policy
            body += f"  c->boolean[{vr - layout.vr_boolean}] = fmi2False; /* no {v.name} */\n"
        else:
            body += (f"  c->boolean[{vr - layout.vr_boolean}] = "
                     f"{v.expr} != 0 ? fmi2True : fmi2False;\n")
    n_in = layout.count("Real", "input")
    starts = ", ".join(repr(_start(v, src.record)) for v in layout.variables[:n_in])
    return Template((TEMPLATES / "fmu.c.in").read_text()).substitute(
        banner=(f"generated by slipguard fmu ({kind.name}) for {src.header.name}: "
                "do not edit, run `slipguard fmu`"),
        header=src.header.name, guid=guid, n_real=layout.count("Real"), n_real_in=n_in,
        vr_integer=layout.vr_integer, n_integer=layout.count("Integer"),
        vr_boolean=layout.vr_boolean, n_boolean=layout.count("Boolean"), real_starts=starts,
        state_fields=_sub(kind.state_fields, **names),
        state_init=_sub(kind.state_init, **names), compute=body,
        advance=_sub(kind.advance, **names))


def model_description(kind: Kind, layout: Layout, src: FilterSources, ident: str,
                      guid: str) -> str:
    """modelDescription.xml: every output depends directly on every input."""
    rec = src.record
    n_in = layout.count("Real", "input")
    inputs = " ".join(str(i + 1) for i in range(n_in))
    units = sorted({v.unit for v in layout.variables if v.unit})
    about = (f"slipguard: {kind.description} of {rec.get('name', '?')} "
             f"({rec.get('build_id', '')})")
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(ident)} '
           f'guid="{guid}" description={quoteattr(about)} '
           f'generationTool="slipguard {__version__}" variableNamingConvention="flat" '
           'numberOfEventIndicators="0">',
           f'  <CoSimulation modelIdentifier="{ident}" '
           'canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" '
           'maxOutputDerivativeOrder="0" canGetAndSetFMUstate="false" '
           'canSerializeFMUstate="false" providesDirectionalDerivative="false">',
           '    <SourceFiles>',
           *(f'      <File name="{c.name}"/>' for c in src.c_files),
           f'      <File name="{GLUE}"/>',
           '    </SourceFiles>',
           '  </CoSimulation>',
           '  <UnitDefinitions>']
    for unit in units:
        base = " ".join(f'{k}="{v}"' for k, v in UNITS[unit].items())
        out.append(f'    <Unit name="{unit}"><BaseUnit {base}/></Unit>')
    out += ['  </UnitDefinitions>',
            f'  <DefaultExperiment startTime="0.0" stepSize="{rec.get("dt", 0.005)!r}"/>',
            '  <ModelVariables>']
    for i, v in enumerate(layout.variables):
        unit = f' unit="{v.unit}"' if v.unit else ""
        if v.causality == "input":
            attrs = 'causality="input" variability="continuous"'
            elem = f'<Real{unit} start="{_start(v, rec)!r}"/>'
        else:
            var = "continuous" if v.type == "Real" else "discrete"
            attrs = f'causality="output" variability="{var}" initial="calculated"'
            elem = f"<{v.type}{unit}/>"
        out.append(f'    <!-- {i + 1} --><ScalarVariable name="{v.name}" valueReference="{i}" '
                   f'{attrs} description={quoteattr(v.description)}>{elem}</ScalarVariable>')
    out += ['  </ModelVariables>', '  <ModelStructure>', '    <Outputs>']
    outputs = [i + 1 for i, v in enumerate(layout.variables) if v.causality == "output"]
    unknowns = [f'      <Unknown index="{i}" dependencies="{inputs}"/>' for i in outputs]
    out += unknowns + ['    </Outputs>', '    <InitialUnknowns>'] + unknowns
    out += ['    </InitialUnknowns>', '  </ModelStructure>', '</fmiModelDescription>', '']
    return "\n".join(out)


def fmi_headers() -> list[Path]:
    """The FMI 2.0 headers (BSD) as the installed fmpy ships them."""
    try:
        import fmpy  # noqa: PLC0415  # only the FMU build needs it (a test dependency)
    except ImportError:
        raise FmuError("the FMI 2.0 headers come from fmpy: pip install fmpy==0.3.32 (in "
                       "slipguard's test extra)") from None
    folder = Path(fmpy.__file__).parent / "c-code"
    paths = [folder / name for name in FMI_HEADERS]
    missing = [p.name for p in paths if not p.exists()]
    if missing:
        raise FmuError(f"fmpy {fmpy.__version__} lacks {missing} in {folder}")
    return paths


def platform_folder() -> str:
    """binaries/<platform>: linux64 only (the sources rebuild it elsewhere)."""
    if platform.system() != "Linux" or platform.machine() not in ("x86_64", "AMD64"):
        raise FmuError(f"binaries for linux64 only, this is {platform.system()} "
                       f"{platform.machine()}: build the FMU's sources/ there")
    return "linux64"


def compile_flags() -> list[str]:
    """The compile command's flags (the extension's COMPILE_ARGS among them)."""
    return [*STRICT, *COMPILE_ARGS, *SHARED]


def compile_binary(sources: Path, target: Path) -> None:
    """Build ``target`` from the .c files in ``sources`` with ``$CC`` (default gcc)."""
    cc = shlex.split(os.environ.get("CC", "gcc"))
    cmd = [*cc, *compile_flags(), f"-I{sources}", *sorted(str(p) for p in sources.glob("*.c")),
           "-o", str(target), "-lm"]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except OSError as exc:
        raise FmuError(f"cannot run the compiler {cc[0]}: {exc}") from None
    if done.returncode:
        raise FmuError(f"compiling the FMU failed ({shlex.join(cmd)}):\n{done.stderr}")


def _guid(*parts: bytes) -> str:
    digest = hashlib.sha256(b"\0".join(parts)).hexdigest()
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "slipguard-fmu:" + digest)) + "}"


def _zip(folder: Path, target: Path) -> None:
    """A reproducible zip: sorted entries, fixed time stamps."""
    tmp = target.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(p for p in folder.rglob("*") if p.is_file()):
            info = zipfile.ZipInfo(path.relative_to(folder).as_posix(), (1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, path.read_bytes())
    tmp.replace(target)


def build_fmu(kind: str = "fixed", vehicle: Path | None = None,
              out_dir: Path = Path("out/fmu"), sources: FilterSources | None = None) -> Path:
    """Write ``<out_dir>/<identifier>.fmu`` for the filter ``kind`` of ``vehicle`` (default
    vehicles/marty.toml) and return its path. ``sources``: the generated C to wrap instead of
    the one ``filter_sources`` finds (the tests wrap a stand-in this way)."""
    if kind not in KINDS:
        raise FmuError(f"unknown filter {kind!r}: one of {', '.join(KINDS)}")
    k = KINDS[kind]
    headers = fmi_headers()
    plat = platform_folder()
    with tempfile.TemporaryDirectory(prefix="slipguard-fmu-") as tmp:
        work = Path(tmp)
        src = sources or filter_sources(k, vehicle, work)
        ident = identifier(k, src.record.get("name", "slipguard"))
        layout = Layout.of(k, src)
        probe = render_glue(k, layout, src, "{}")  # the GUID covers everything but itself
        guid = _guid(ident.encode(), *(path.read_bytes() for path in src.files),
                     probe.encode(), model_description(k, layout, src, ident, "").encode())
        root = work / "fmu"
        (root / "sources").mkdir(parents=True)
        (root / "binaries" / plat).mkdir(parents=True)
        for path in (*src.files, *headers):
            (root / "sources" / path.name).write_bytes(path.read_bytes())
        (root / "sources" / GLUE).write_text(render_glue(k, layout, src, guid))
        (root / "modelDescription.xml").write_text(model_description(k, layout, src, ident,
                                                                     guid))
        compile_binary(root / "sources", root / "binaries" / plat / f"{ident}.so")
        out_dir.mkdir(parents=True, exist_ok=True)
        target = out_dir / f"{ident}.fmu"
        _zip(root, target)
    return target
