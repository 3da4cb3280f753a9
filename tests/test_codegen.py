"""Generated C: deterministic, what the build uses, strict C99, libm only, prefixed symbols."""
from __future__ import annotations

import subprocess

import pytest

from ctools import LIBM, compile_c, symbols
from slipguard.codegen.generate import generate
from slipguard.config import GENERATED_DIR, VEHICLES_DIR, load_vehicle

VEHICLE_FILES = sorted(VEHICLES_DIR.glob("*.toml"))
C_HARNESS = GENERATED_DIR.parent / "tests" / "c"


@pytest.mark.parametrize("vehicle", VEHICLE_FILES, ids=lambda p: p.stem)
def test_codegen_is_deterministic_and_committed(vehicle, tmp_path):
    config = load_vehicle(vehicle)
    first = [p for files in generate(config, tmp_path / "a") for p in vars(files).values()]
    second = [p for files in generate(config, tmp_path / "b") for p in vars(files).values()]
    for a, b in zip(first, second):
        assert a.read_bytes() == b.read_bytes(), f"{a.name} differs between two runs"
        committed = GENERATED_DIR / a.name
        assert committed.read_bytes() == a.read_bytes(), (
            f"generated/{a.name} is not what codegen writes: run make codegen and commit")


def test_banner_and_no_timestamp():
    for source in GENERATED_DIR.glob("*filter.[ch]"):
        text = source.read_text()
        assert "do not edit, run `make codegen`" in text.splitlines()[0]
        assert "CasADi 3.8.2" in text.splitlines()[0]


GENERATED_SOURCES = sorted(GENERATED_DIR.glob("*filter.c"))


@pytest.mark.parametrize("source", GENERATED_SOURCES, ids=lambda p: p.stem)
def test_strict_c99_libm_only_prefixed(source, tmp_path):
    """No heap, stdio, exit or threads (libm only); no writable or thread-local static data,
    so calls from several tasks are safe; every external symbol carries the prefix."""
    prefix = source.name.removesuffix("filter.c")
    obj = compile_c([source], tmp_path / "filter.o", [GENERATED_DIR], link=False)
    undefined, external, everything = symbols(obj)
    assert undefined <= LIBM, f"calls outside libm: {sorted(undefined - LIBM)}"
    assert all(name.startswith(prefix) for name in external), sorted(external)
    # .data (D/d), .bss (B/b), common (C) and .tbss/.tdata would all show here
    writable = [(k, n) for k, n in everything if k in "DdBbCV"]
    assert not writable, writable
    sections = subprocess.run(["objdump", "-h", str(obj)], capture_output=True, text=True,
                              check=True).stdout
    for section in (".data", ".bss", ".tbss", ".tdata"):
        for line in sections.splitlines():
            parts = line.split()
            if len(parts) > 2 and parts[1] == section:
                assert int(parts[2], 16) == 0, f"{section} is not empty:\n{line}"


def test_c_only_program_links_no_heap_or_stdio(tmp_path):
    main = tmp_path / "main.c"
    main.write_text(
        '#include "slipguard_filter.h"\n'
        "int main(void) {\n"
        "  const slipguard_real x[5] = {0.1, -0.1, 7.0, 0.0, 100.0}, u[2] = {0.1, 10.0};\n"
        "  slipguard_real out[2];\n  slipguard_info info;\n"
        "  return slipguard_filter_step(x, u, out, &info);\n}\n")
    exe = compile_c([main, GENERATED_DIR / "slipguard_filter.c"], tmp_path / "main",
                    [GENERATED_DIR])
    undefined, _, _ = symbols(exe)
    names = {n.split("@")[0] for n in undefined}
    for banned in ("malloc", "calloc", "realloc", "free", "printf", "fprintf", "puts", "exit",
                   "abort", "__tls_get_addr", "pthread_create"):
        assert banned not in names, f"{banned} is linked"
    assert subprocess.run([str(exe)]).returncode == 0


def test_c_bad_input_harness(tmp_path):
    exe = compile_c([C_HARNESS / "bad_input.c", GENERATED_DIR / "slipguard_filter.c"],
                    tmp_path / "bad_input", [GENERATED_DIR])
    result = subprocess.run([str(exe)], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout
    assert "ok: 0 failed" in result.stdout


def test_two_filters_link_into_one_program(tmp_path):
    """The committed default and paper filters (different prefixes) coexist in one program."""
    main = tmp_path / "both.c"
    main.write_text(
        '#include "slipguard_filter.h"\n#include "slipguard_paper_filter.h"\n'
        "int main(void) {\n"
        "  const double x[5] = {0.1, -0.1, 7.0, 0.0, 100.0}, u[2] = {0.1, 10.0};\n"
        "  double a[2], b[2];\n"
        "  return slipguard_filter_step(x, u, a, 0) | slipguard_paper_filter_step(x, u, b, 0);\n"
        "}\n")
    exe = compile_c([main, GENERATED_DIR / "slipguard_filter.c",
                     GENERATED_DIR / "slipguard_paper_filter.c"], tmp_path / "both",
                    [GENERATED_DIR])
    assert subprocess.run([str(exe)]).returncode == 0
