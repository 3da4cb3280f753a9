"""Find a compiled filter: the committed ones in ``slipguard._generated``, others built on demand.

A compiled filter is a cffi ``(ffi, lib)`` pair plus the JSON record it was generated with.
``from_config`` builds for a vehicle file that has no committed filter: codegen into a cache
folder (``$SLIPGUARD_CACHE``, default ``~/.cache/slipguard``), compile with cffi, import. Each
cache folder is filled privately and renamed into place whole (``publish``), so processes that
build the same filter at once never see each other's half-written files.
"""
from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ..vehicles.config import (BOUNDED_VEHICLE, GENERATED_DIR, Ellipse, envelope_path_for,
                               load_vehicle, package_folder)
from ..vehicles.provenance import envelope_inputs, input_differences, inputs_digest
from .build_ffi import COMPILE_ARGS, make_ffibuilder

HERE = Path(__file__).resolve().parent


@dataclass(frozen=True)
class CompiledFilter:
    """A compiled filter: its cffi handles, its record and the prefix of its C symbols."""

    ffi: Any
    lib: Any
    record: dict
    source: Path  # the generated .c file

    @property
    def prefix(self) -> str:
        """The C prefix, e.g. 'slipguard_'."""
        return self.record["prefix"]

    def function(self, name: str) -> Any:
        """The C function ``<prefix><name>``."""
        return getattr(self.lib, self.prefix + name)


def _record(source: Path) -> dict:
    return json.loads(source.with_suffix(".json").read_text())


def committed(prefix: str = "slipguard_") -> CompiledFilter:
    """The filter with ``prefix`` committed in generated/ and built into the extension."""
    # the compiled extension, built from generated/ at install time: imported on first use, so
    # that the package imports (and says what is missing) before it is built
    from slipguard import _generated

    source = GENERATED_DIR / f"{prefix}filter.c"
    if not source.exists():
        raise LookupError(f"no committed filter with prefix {prefix!r} in {GENERATED_DIR}")
    if not hasattr(_generated.lib, prefix + "filter_step"):
        raise LookupError(f"the installed extension lacks {prefix}filter_step: reinstall "
                          "(make install) after make codegen")
    return CompiledFilter(_generated.ffi, _generated.lib, _record(source), source)


def bounded_prefix() -> str:
    """The symbol prefix of the one-step filter's committed builds (``BOUNDED_VEHICLE``'s
    [codegen] prefix; its scheduled and friction-aware builds add "sched_", "fa_")."""
    return load_vehicle(BOUNDED_VEHICLE).prefix


def cache_dir() -> Path:
    """Where on-demand builds go."""
    return Path(os.environ.get("SLIPGUARD_CACHE", Path.home() / ".cache" / "slipguard"))


def _digest(*parts: bytes) -> str:
    digest = hashlib.sha256()
    for part in parts:
        digest.update(len(part).to_bytes(8, "little"))  # unambiguous concatenation
        digest.update(part)
    return digest.hexdigest()[:16]


def _canonical(data: Any) -> bytes:
    """Parsed data as canonical bytes: comments, spacing and key order do not enter."""
    return json.dumps(data, sort_keys=True, separators=(",", ":")).encode()


def _toml(path: Path) -> dict:
    with open(path, "rb") as fh:
        return tomllib.load(fh)


def compiler_version() -> str:
    """The first line of ``$CC --version`` for the compiler cffi builds with."""
    cc = os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc"
    try:
        out = subprocess.run([*shlex.split(cc), "--version"], capture_output=True, text=True,
                             timeout=30, check=False).stdout
    except OSError as exc:
        return f"{cc}: {exc}"
    return f"{cc}: {out.splitlines()[0] if out else '?'}"


# The subpackages below the bindings whose source feeds the C, found through the package.
_CODE_PACKAGES = ("slipguard.vehicles", "slipguard.symbolic", "slipguard.codegen")


def _code_files() -> list[Path]:
    """Every source file whose text feeds a generated and compiled filter: the vehicle-file
    reader (vehicles/), the model, the barrier, the schedule's form and the TOML writer
    (symbolic/), the emitter, templates and status codes (codegen/), and the cffi build script
    with its compile flags. (The pipeline's layers below bindings, whole.)"""
    vehicles, symbolic, codegen = (package_folder(p) for p in _CODE_PACKAGES)
    return [*sorted(vehicles.glob("*.py")), *sorted(symbolic.glob("*.py")),
            *sorted(codegen.rglob("*.py")), *sorted((codegen / "templates").glob("*.in")),
            HERE / "build_ffi.py"]


def _code_name(path: Path) -> str:
    """A code file's name in the build key: its subpackage's folder and the path below it
    ("codegen/templates/filter.c.in"), the same in a checkout and an installed package."""
    for package in (*_CODE_PACKAGES, "slipguard.bindings"):
        folder = package_folder(package)
        if path.is_relative_to(folder):
            return str(Path(folder.name, path.relative_to(folder)))
    raise ValueError(f"{path} is in none of {_CODE_PACKAGES}")


def publish(folder: Path, make: Callable[[Path], object]) -> Path:
    """``folder``, made once: ``make`` fills a private temporary sibling, which is then renamed
    to ``folder`` in one step, so a cache folder that exists is complete. When several
    processes race for the same folder, the first rename wins and the others discard their
    copies and use it."""
    if folder.is_dir():
        return folder
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        make(tmp)
        try:
            os.rename(tmp, folder)
        except OSError:
            if not folder.is_dir():  # not a lost race: a real error
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return folder


def envelope_for(vehicle_path: Path, cache: Path) -> Path:
    """The envelope file whose recorded inputs are this vehicle file's: the committed one of
    its name if it matches, else one fitted earlier into the cache (keyed by those inputs,
    not by the file's bytes or name), else a new fit into the cache."""
    # Imported here: the fit needs SciPy, about 0.4 s to import, and only a new car needs it.
    from ..symbolic.envelope_file import write_envelope
    from ..symbolic.envelope_fit import compute_envelope

    placeholder = Ellipse(1.0, 0.0, 1.0, 1.0, placeholder=True)  # replaced by the fit
    config = load_vehicle(vehicle_path, ellipse=placeholder)
    expected = envelope_inputs(config.vehicle, config.envelope)
    committed_file = envelope_path_for(config.name)
    if committed_file.exists() and not input_differences(_toml(committed_file).get("inputs"),
                                                         expected):
        return committed_file
    folder = publish(cache / f"envelope-{inputs_digest(expected)}",
                     lambda tmp: write_envelope(compute_envelope(config), tmp))
    for found in sorted(folder.glob("*.envelope.toml")):
        if not input_differences(_toml(found).get("inputs"), expected):
            return found
    raise RuntimeError(f"{folder} holds no envelope file of {vehicle_path}'s inputs")


def build_key(vehicle_path: Path, envelope_path: Path) -> str:
    """The cache key of a compiled filter: every input of it — the vehicle file's parsed
    content and where it lies (recorded in the C), the envelope file's parsed content, the
    text of every source file that feeds the C (``_code_files``), the compile flags, the
    compiler's version and CasADi's."""
    import casadi  # its version is part of the key; only a build needs it, never a step
    parts = [str(vehicle_path.resolve()).encode(), _canonical(_toml(vehicle_path)),
             _canonical(_toml(envelope_path)), _canonical(COMPILE_ARGS),
             compiler_version().encode(), casadi.__version__.encode()]
    for path in _code_files():
        parts += [_code_name(path).encode(), path.read_bytes()]
    return _digest(*parts)


def build(vehicle_path: Path, envelope_path: Path | None = None,
          cache: Path | None = None, scheduled: bool = False) -> CompiledFilter:
    """Generate and compile the double-precision filter of ``vehicle_path`` (``scheduled``:
    its speed- and friction-scheduled build, refused when the file does not ask for one),
    reusing an identical earlier build. Its ellipse: ``envelope_path`` if given (refused if its
    recorded inputs are not the vehicle file's), else the envelope file matching its inputs,
    fitted into the cache when there is none."""
    # codegen (and CasADi with it) only when a filter is built: stepping never needs it
    from ..codegen.generate import builds_of, generate
    folder_root = cache or cache_dir()
    if envelope_path is None:
        envelope_path = envelope_for(vehicle_path, folder_root)
    config = load_vehicle(vehicle_path, envelope_path)
    key = build_key(vehicle_path, config.envelope_path)
    # one folder per build (publish makes a folder once, whole): the fixed and the scheduled
    # builds of one file are two folders, as the friction-aware one is a third
    folder = folder_root / f"{config.name}-{'sched-' if scheduled else ''}{key}"
    # a float build is for C hosts; the fixed and the scheduled builds have their own classes
    chosen = [b for b in builds_of(config) if b.scheduled == scheduled and not b.single]
    if not chosen:
        raise ValueError(f"{vehicle_path}: asks for no scheduled build "
                         "(set scheduled = true in its [codegen] table)")
    module_name = f"_slipguard_{chosen[0].prefix}{key}"
    source_name = f"{chosen[0].prefix}filter.c"

    def make(tmp: Path) -> None:
        source = generate(config, tmp, chosen[:1])[0].source
        compile_extension([source], module_name)

    return compile_generated(publish(folder, make) / source_name, module_name)


def compile_extension(sources: list[Path], module_name: str) -> Path:
    """Compile generated ``sources`` (each with its .h and .cdef; several are linked into one
    module) into the cffi extension ``module_name`` in the first one's folder, with the
    package's flags (``build_ffi.COMPILE_ARGS``): the one compile path of every filter built at
    run time. Returns the shared object."""
    return Path(make_ffibuilder(module_name, sources).compile(tmpdir=str(sources[0].parent)))


def load_extension(sources: list[Path], module_name: str):
    """(ffi, lib) of the cffi extension ``module_name`` of generated ``sources``, compiled
    (``compile_extension``) unless an earlier build of that name is in their folder."""
    folder = sources[0].parent
    built = list(folder.glob(f"{module_name}*.so")) or [compile_extension(sources, module_name)]
    if module_name not in sys.modules:
        spec = importlib.util.spec_from_file_location(module_name, built[0])
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        sys.modules[module_name] = module
    module = sys.modules[module_name]
    return module.ffi, module.lib


def compile_generated(source: Path, module_name: str) -> CompiledFilter:
    """Compile a generated ``<prefix>filter.c`` (with its .h, .cdef and .json beside it) into
    the cffi extension ``module_name`` in its folder, reusing an earlier build of that name,
    and load it."""
    return CompiledFilter(*load_extension([source], module_name), _record(source), source)
