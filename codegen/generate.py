"""Write a vehicle file's filter into a folder: ``<prefix>filter.{h,c}``, the cffi cdef, a record.

``python -m slipguard.cli codegen [VEHICLE.toml ...]`` (``make codegen``) calls it per file.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from ..symbolic.backup import build_backup_spec
from ..symbolic.schedule_file import load_schedule
from ..symbolic.spec import build_scheduled_spec, build_spec
from ..vehicles.paths import repo_relative
from ..vehicles.config import VehicleConfig, load_vehicle
from .friction_aware import generate_friction_aware
from .plant import generate_plant, generate_two_track
from .render import Build, blend_law, render_cdef, render_header, render_record, render_source
from .text import banner

# Generated code depends on CasADi's differentiation and simplification: pin it exactly.
PINNED_CASADI = "3.8.2"


@dataclass(frozen=True)
class GeneratedFiles:
    """Paths of one generated filter."""

    header: Path
    source: Path
    cdef: Path
    record: Path


def _display_path(path: Path) -> str:
    """The vehicle file as the banner names it: relative to the repository, or its bare name
    outside it (no machine's folders in generated text)."""
    shown = Path(repo_relative(path))
    return shown.name if shown.is_absolute() else str(shown)


def builds_of(config: VehicleConfig) -> list[Build]:
    """The C builds a vehicle file asks for: double, plus float under '<prefix>f32_', plus the
    speed- and friction-scheduled filter under '<prefix>sched_'."""
    builds = [Build(config.prefix)]
    if config.single_precision:
        builds.append(Build(config.prefix + "f32_", single=True))
    if config.scheduled:
        builds.append(Build(config.prefix + "sched_", scheduled=True))
    return builds


def generate(config: VehicleConfig, out_dir: Path, builds: list[Build] | None = None,
             speed_channel: bool = True) -> list[GeneratedFiles]:
    """Generate the builds of ``config`` (default: every build it asks for) into ``out_dir``;
    returns the files written. A scheduled build reads the committed schedule, refused
    (StaleDerivedDataError) when its recorded inputs are not this vehicle file's.
    ``speed_channel=False`` builds a diagnostic scheduled filter whose L_gL_f h leaves out the
    path through V (see ``scheduled_lie_terms``); the product never does."""
    if ca.__version__ != PINNED_CASADI:
        raise RuntimeError(f"codegen needs CasADi {PINNED_CASADI} exactly (found {ca.__version__})")
    builds = builds_of(config) if builds is None else builds
    backup = config.variant == "backup"
    # refuse stale data before writing anything (the look-ahead method schedules no ellipse: its
    # scheduled build runs the rollout at the host's mu, with no schedule file)
    if any(build.scheduled for build in builds) and not backup:
        schedule = load_schedule(config.schedule_path, config)
    out_dir.mkdir(parents=True, exist_ok=True)
    # the fixed builds (double and float) from the fixed-build configuration (its own d_margin
    # if the file sets one), the scheduled one from the file's
    fixed = config.fixed_build()
    fixed_spec = build_backup_spec(fixed) if backup else build_spec(fixed)
    written = []
    for build in builds:
        spec = fixed_spec
        if build.single and backup:  # its rollout's series at float's precision
            spec = build_backup_spec(fixed, single=True)
        if build.scheduled:
            spec = (build_backup_spec(config, scheduled=True) if backup
                    else build_scheduled_spec(config, schedule, speed_channel))
        base = f"{build.prefix}filter"
        top = banner(_display_path(config.path), build.ctype)
        files = GeneratedFiles(out_dir / f"{base}.h", out_dir / f"{base}.c",
                               out_dir / f"{base}.cdef", out_dir / f"{base}.json")
        files.header.write_text(render_header(spec, build, top))
        files.source.write_text(render_source(spec, build, top, files.header.name))
        files.cdef.write_text(render_cdef(build, blend=blend_law(spec)))
        files.record.write_text(render_record(spec, build))
        written.append(files)
    # the friction estimator and the friction-aware filter (reads the scheduled record above)
    if config.friction_aware and any(b.scheduled for b in builds):
        written += [GeneratedFiles(*f) for f in
                    generate_friction_aware(config, out_dir, _display_path(config.path))]
    return written


def generate_file(vehicle_path: Path, out_dir: Path) -> list[GeneratedFiles]:
    """Load ``vehicle_path`` (with its committed ellipse) and generate its filter."""
    return generate(load_vehicle(vehicle_path), out_dir)


def generate_all(vehicle_paths: list[Path], out_dir: Path, plant: bool = True):
    """Everything ``make codegen`` writes: each vehicle file's builds, then (``plant``) the
    simulated cars. Yields (what, [written paths]) as each is written."""
    for path in vehicle_paths:
        for files in generate_file(path, out_dir):
            yield path.name, [files.source, files.header]
    if plant:
        yield "simulated car", generate_plant(out_dir, banner("symbolic/plant.py"))
        yield "two-track car", generate_two_track(out_dir, banner("symbolic/two_track.py"))
