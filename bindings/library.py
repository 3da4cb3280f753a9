"""Find a compiled filter: the committed ones in ``slipguard._generated``, others built on demand.

A compiled filter is a cffi ``(ffi, lib)`` pair plus the JSON record it was generated with.
``from_config`` builds for a vehicle file that has no committed filter: codegen into a cache
folder (``$SLIPGUARD_CACHE``, default ``~/.cache/slipguard``), compile with cffi, import.
"""
from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

GENERATED = Path(__file__).resolve().parent.parent / "generated"
CODEGEN = Path(__file__).resolve().parent.parent / "codegen"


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

    def function(self, name: str):
        """The C function ``<prefix><name>``."""
        return getattr(self.lib, self.prefix + name)


def _record(source: Path) -> dict:
    return json.loads(source.with_suffix(".json").read_text())


def committed(prefix: str = "slipguard_") -> CompiledFilter:
    """The filter with ``prefix`` committed in generated/ and built into the extension."""
    from slipguard import _generated  # built from generated/ at install time

    source = GENERATED / f"{prefix}filter.c"
    if not source.exists():
        raise LookupError(f"no committed filter with prefix {prefix!r} in {GENERATED}")
    if not hasattr(_generated.lib, prefix + "filter_step"):
        raise LookupError(f"the installed extension lacks {prefix}filter_step: reinstall "
                          "(make install) after make codegen")
    return CompiledFilter(_generated.ffi, _generated.lib, _record(source), source)


def cache_dir() -> Path:
    """Where on-demand builds go."""
    return Path(os.environ.get("SLIPGUARD_CACHE", Path.home() / ".cache" / "slipguard"))


def _fingerprint(*paths: Path) -> str:
    digest = hashlib.sha256()
    for path in paths:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    import casadi

    digest.update(casadi.__version__.encode())
    return digest.hexdigest()[:16]


def _vehicle_name(vehicle_path: Path) -> str:
    import tomllib

    with open(vehicle_path, "rb") as fh:
        return str(tomllib.load(fh).get("vehicle", {}).get("name", ""))


def _fit_envelope(vehicle_path: Path, cache: Path) -> Path:
    """A new vehicle file without a committed envelope: fit its MPREl into the cache (keyed
    by the file's bytes) and return the envelope file."""
    from ..config import Ellipse, load_vehicle
    from ..envelope import compute_envelope, write_envelope

    folder = cache / f"envelope-{_fingerprint(vehicle_path)}"
    found = sorted(folder.glob("*.envelope.toml"))
    if found:
        return found[0]
    placeholder = Ellipse(1.0, 0.0, 1.0, 1.0, placeholder=True)  # replaced by the fit
    result = compute_envelope(load_vehicle(vehicle_path, ellipse=placeholder))
    return write_envelope(result, folder)


def build(vehicle_path: Path, envelope_path: Path | None = None,
          cache: Path | None = None) -> CompiledFilter:
    """Fit (if it has no committed envelope), generate and compile the filter of
    ``vehicle_path``, reusing an identical earlier build."""
    from cffi import FFI  # noqa: F401  (fail early with a clear ImportError)

    from ..codegen.generate import generate
    from ..config import envelope_path_for, load_vehicle

    folder_root = cache or cache_dir()
    if envelope_path is None and not envelope_path_for(_vehicle_name(vehicle_path)).exists():
        envelope_path = _fit_envelope(vehicle_path, folder_root)
    config = load_vehicle(vehicle_path, envelope_path)
    inputs = [vehicle_path, config.envelope_path, *sorted(CODEGEN.rglob("*.py")),
              *sorted((CODEGEN / "templates").glob("*.in")),
              *sorted((CODEGEN.parent / "symbolic").glob("*.py"))]
    key = _fingerprint(*inputs)
    folder = folder_root / f"{config.name}-{key}"
    module_name = f"_slipguard_{config.prefix}{key}"
    files = generate(config, folder)[0]  # the double build; a float build is for C hosts
    return compile_generated(files.source, module_name)


def compile_generated(source: Path, module_name: str) -> CompiledFilter:
    """Compile a generated ``<prefix>filter.c`` (with its .h, .cdef and .json beside it) into
    the cffi extension ``module_name`` in its folder, reusing an earlier build of that name,
    and load it."""
    from .build_ffi import make_ffibuilder

    folder = source.parent
    built = list(folder.glob(f"{module_name}*.so"))
    if not built:
        ffibuilder = make_ffibuilder(module_name, [source])
        built = [Path(ffibuilder.compile(tmpdir=str(folder)))]
    if module_name in sys.modules:
        module = sys.modules[module_name]
    else:
        spec = importlib.util.spec_from_file_location(module_name, built[0])
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        sys.modules[module_name] = module
    return CompiledFilter(module.ffi, module.lib, _record(source), source)
