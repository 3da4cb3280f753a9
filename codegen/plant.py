"""Generate the simulated cars as C, for fast closed-loop simulation.

``slipguard_plant_step(x, cmd, p, x_next)`` integrates one control period of the single-track
car (symbolic/plant.py); ``slipguard_two_track_step(X, cmd, p, X_next)`` one of the two-track
car (symbolic/two_track.py), whose full state X the caller keeps. They are simulation tools,
not part of the filter an ECU embeds; they are generated, committed and built the same way.
"""
from __future__ import annotations

from pathlib import Path

from ..symbolic.plant import PARAM_NAMES, plant_period_function
from ..symbolic.two_track import (NX_TWO_TRACK, STATE_NAMES, TWO_TRACK_PARAMS,
                                  TWO_TRACK_SUBSTEPS, two_track_commands_function,
                                  two_track_start_function, two_track_substep_function)
from .emit import c_literal, emit_function

PLANT_DT = 0.005  # s: one control period (200 Hz)
PLANT_SUBSTEPS = 5  # RK4 steps per period: 1 kHz
PREFIX = "slipguard_plant_"


def _write(out_dir: Path, stem: str, header: str, source: str, declarations: list[str]):
    """Write <stem>.h, .c and .cdef (the declarations cffi reads) into out_dir."""
    paths = [out_dir / f"{stem}{suffix}" for suffix in (".h", ".c", ".cdef")]
    for path, text in zip(paths, (header, source, "\n".join(declarations) + "\n")):
        path.write_text(text)
    return paths


def _declarations() -> list[str]:
    return [f"#define SLIPGUARD_PLANT_NP {len(PARAM_NAMES)}",
            f"void {PREFIX}step(const double x[5], const double cmd[2], "
            f"const double p[{len(PARAM_NAMES)}], double x_next[5]);"]


def generate_plant(out_dir: Path, banner: str) -> list[Path]:
    """Write slipguard_plant.{h,c,cdef} into out_dir."""
    fn = plant_period_function(PLANT_DT, PLANT_SUBSTEPS)
    body = emit_function(fn, f"{PREFIX}eval", "double", single=False)
    params = "\n".join(f" *   p[{i}] {name}" for i, name in enumerate(PARAM_NAMES))
    header = (f"/* {banner} */\n#ifndef SLIPGUARD_PLANT_H\n#define SLIPGUARD_PLANT_H\n\n"
              f"/* One control period ({c_literal(PLANT_DT, False)} s, {PLANT_SUBSTEPS} RK4 "
              f"steps) of the simulated car.\n * x = [r, beta, V, delta, tau], "
              f"cmd = [delta_cmd, tau_cmd], parameters:\n{params} */\n"
              + "\n".join(_declarations()) + "\n\n#endif\n")
    source = (f"/* {banner} */\n#include <math.h>\n\n#include \"slipguard_plant.h\"\n\n{body}\n"
              f"void {PREFIX}step(const double x[5], const double cmd[2], "
              f"const double p[{len(PARAM_NAMES)}], double x_next[5]) {{\n"
              f"  {PREFIX}eval(x, cmd, p, x_next);\n}}\n")
    return _write(out_dir, "slipguard_plant", header, source, _declarations())


TWO_TRACK_PREFIX = "slipguard_two_track_"


def _two_track_declarations() -> list[str]:
    n_p = len(TWO_TRACK_PARAMS)
    return [f"#define SLIPGUARD_TWO_TRACK_NX {NX_TWO_TRACK}",
            f"#define SLIPGUARD_TWO_TRACK_NP {n_p}",
            f"void {TWO_TRACK_PREFIX}start(const double x[5], const double p[{n_p}], "
            f"double X[{NX_TWO_TRACK}]);",
            f"void {TWO_TRACK_PREFIX}step(const double X[{NX_TWO_TRACK}], const double cmd[2], "
            f"const double p[{n_p}], double X_next[{NX_TWO_TRACK}]);"]


def generate_two_track(out_dir: Path, banner: str) -> list[Path]:
    """Write slipguard_two_track.{h,c,cdef} into out_dir: the two-track car
    (symbolic/two_track.py), one control period per call as TWO_TRACK_SUBSTEPS RK4 steps."""
    n_p, nx, pre = len(TWO_TRACK_PARAMS), NX_TWO_TRACK, TWO_TRACK_PREFIX
    h = PLANT_DT / TWO_TRACK_SUBSTEPS
    parts = [emit_function(two_track_commands_function(PLANT_DT), f"{pre}commands", "double",
                           single=False),
             emit_function(two_track_substep_function(h), f"{pre}substep", "double",
                           single=False),
             emit_function(two_track_start_function(), f"{pre}start_eval", "double",
                           single=False)]
    params = "\n".join(f" *   p[{i}] {name}" for i, name in enumerate(TWO_TRACK_PARAMS))
    states = ", ".join(STATE_NAMES)
    header = (f"/* {banner} */\n#ifndef SLIPGUARD_TWO_TRACK_H\n#define SLIPGUARD_TWO_TRACK_H\n\n"
              f"/* The two-track simulated car: one control period ({c_literal(PLANT_DT, False)} "
              f"s, {TWO_TRACK_SUBSTEPS} RK4 steps) per step call.\n * X = [{states}], "
              f"cmd = [delta_cmd, tau_cmd]; start() fills X from x = X[0..4]\n * (wheels "
              f"rolling free, loads settled). Parameters:\n{params} */\n"
              + "\n".join(_two_track_declarations()) + "\n\n#endif\n")
    body = "\n".join(parts)
    source = (f"/* {banner} */\n#include <math.h>\n\n#include \"slipguard_two_track.h\"\n\n"
              f"{body}\n"
              f"void {pre}start(const double x[5], const double p[{n_p}], double X[{nx}]) {{\n"
              f"  {pre}start_eval(x, p, X);\n}}\n\n"
              f"void {pre}step(const double X[{nx}], const double cmd[2], "
              f"const double p[{n_p}], double X_next[{nx}]) {{\n"
              f"  double cur[{nx}], nxt[{nx}], clipped[2], rate[2];\n"
              f"  int i, k;\n"
              f"  {pre}commands(X, cmd, p, clipped, rate);\n"
              f"  for (i = 0; i < {nx}; i++) {{\n    cur[i] = X[i];\n  }}\n"
              f"  for (k = 0; k < {TWO_TRACK_SUBSTEPS}; k++) {{\n"
              f"    {pre}substep(cur, clipped, rate, p, nxt);\n"
              f"    for (i = 0; i < {nx}; i++) {{\n      cur[i] = nxt[i];\n    }}\n"
              f"  }}\n"
              f"  for (i = 0; i < {nx}; i++) {{\n    X_next[i] = cur[i];\n  }}\n}}\n")
    return _write(out_dir, "slipguard_two_track", header, source, _two_track_declarations())
