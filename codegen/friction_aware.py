"""Write the friction estimator and the friction-aware filter of a vehicle file (``[codegen]
friction_aware = true``): ``<prefix>est_filter.*`` (+ ``<prefix>f32_est_filter.*`` when it asks
for single precision) and ``<prefix>fa_filter.*``, which calls ``<prefix>sched_filter_step``."""
from __future__ import annotations

import json
from pathlib import Path

from ..symbolic.estimator import build_estimator_spec
from ..vehicles.backup import blend_hold
from ..vehicles.config import VehicleConfig
from . import estimator_render as er
from .text import banner


def generate_friction_aware(config: VehicleConfig, out_dir: Path,
                            display_path: str) -> list[tuple[Path, Path, Path, Path]]:
    """(header, source, cdef, record) of each build written; the scheduled filter's record
    must already be in ``out_dir`` (generate writes it first)."""
    spec = build_estimator_spec(config)
    vehicle_file = json.loads((out_dir / f"{config.prefix}sched_filter.json").read_text())
    sched_record = vehicle_file
    written = []

    def paths(base):
        return tuple(out_dir / f"{base}.{ext}" for ext in ("h", "c", "cdef", "json"))


    ests = [(config.prefix + "est_", False)]
    if config.single_precision:
        ests.append((config.prefix + "f32_est_", True))
    for p, single in ests:
        h, c, cdef, rec = paths(f"{p}filter")
        b = banner(display_path, "friction estimator, " + ("float" if single else "double"))
        h.write_text(er.render_est_header(spec, p, single, b))
        c.write_text(er.render_est_source(spec, p, single, b, h.name))
        cdef.write_text(er.render_est_cdef(p, single))
        rec.write_text(er.render_est_record(spec, p, single, sched_record["vehicle_file"]))
        written.append((h, c, cdef, rec))
    p, est, sched = config.prefix + "fa_", config.prefix + "est_", config.prefix + "sched_"
    h, c, cdef, rec = paths(f"{p}filter")
    b = banner(display_path, "friction-aware filter, double")
    hold = blend_hold(config)  # None: the scheduled filter has no blend to hold
    bid = er.fa_build_id(spec, p, sched_record["build_id"], hold)
    h.write_text(er.render_fa_header(spec, p, est, sched, b, bid, hold))
    c.write_text(er.render_fa_source(p, est, sched, b, h.name, hold is not None))
    cdef.write_text(er.render_fa_cdef(p, est, sched, hold is not None))
    rec.write_text(er.render_fa_record(spec, p, est, sched, sched_record["vehicle_file"], bid,
                                       sched_record))
    written.append((h, c, cdef, rec))
    return written
