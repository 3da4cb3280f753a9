"""Generate the simulated car (symbolic/plant.py) as C, for fast closed-loop simulation.

``slipguard_plant_step(x, cmd, p, x_next)`` integrates one control period. It is a simulation
tool, not part of the filter an ECU embeds; it is generated, committed and built the same way.
"""
from __future__ import annotations

from pathlib import Path

from ..symbolic.plant import PARAM_NAMES, plant_period_function
from .emit import c_literal, emit_function

PLANT_DT = 0.005  # s: one control period (200 Hz)
PLANT_SUBSTEPS = 5  # RK4 steps per period: 1 kHz
PREFIX = "slipguard_plant_"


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
    paths = [out_dir / "slipguard_plant.h", out_dir / "slipguard_plant.c",
             out_dir / "slipguard_plant.cdef"]
    for path, text in zip(paths, (header, source, "\n".join(_declarations()) + "\n")):
        path.write_text(text)
    return paths
