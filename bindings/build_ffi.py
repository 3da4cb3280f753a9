"""cffi build script (out-of-line API mode): compile generated filters into an extension.

``setup.py`` names ``ffibuilder`` here in ``cffi_modules``: cffi runs this file from the source
tree (a checkout or an unpacked sdist) and calls it, and it builds ``slipguard._generated`` from
every filter committed in that tree's ``generated/`` (each under its own prefix, so linking them
into one module is also a check that they coexist). ``make_ffibuilder`` serves on-demand builds
(``from_config``) from the installed package as well: it reads only the files it is given, and
importing this module builds nothing.
"""
from __future__ import annotations

import os
from pathlib import Path

from cffi import FFI

# The source tree's generated/, which the build of the extension reads (setup.py runs this file
# there); at run time the package finds its generated files through slipguard.generated.
SOURCE_GENERATED = Path(__file__).resolve().parent.parent / "generated"
# Same flags as the C harness and the ECU example, so the Python and C answers agree bit for bit.
COMPILE_ARGS = ["-O2", "-ffp-contract=off", "-fno-fast-math"]


def make_ffibuilder(module_name: str, sources: list[Path]) -> FFI:
    """An FFI builder for the filters whose ``.c`` files are ``sources`` (each with .h, .cdef)."""
    ffi = FFI()
    includes = []
    for source in sources:
        ffi.cdef(source.with_suffix(".cdef").read_text())
        includes.append(f'#include "{source.with_suffix(".h").name}"')
    dirs = sorted({str(s.parent) for s in sources})
    cwd = Path.cwd()
    rel = [os.path.relpath(s, cwd) if s.is_relative_to(cwd) else str(s) for s in sources]
    ffi.set_source(module_name, "\n".join(includes), sources=rel, include_dirs=dirs,
                   libraries=["m"], extra_compile_args=COMPILE_ARGS)
    return ffi


def committed_sources(folder: Path = SOURCE_GENERATED) -> list[Path]:
    """Every build committed in generated/ (each filter, its float twin, the simulated car)."""
    return sorted(p for p in folder.glob("*.c") if p.with_suffix(".cdef").exists())


def ffibuilder() -> FFI:
    """The builder of ``slipguard._generated`` (cffi calls a function named in cffi_modules)."""
    return make_ffibuilder("slipguard._generated", committed_sources())


if __name__ == "__main__":
    ffibuilder().compile(verbose=True)
