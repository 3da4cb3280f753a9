"""``python -m slipguard.sim.speed_channel [--scan]``: why the scheduled filter spins the
paper's transition scenario (the fixed one keeps it). Prints the evidence the README quotes.

The scheduled set shrinks as the car slows, and the transition loses speed in its deep slide.
Through h's dependence on V the ECBF sees that torque keeps the speed up (tau -> V_dot -> V), so
the torque entry of L_gL_f h can change sign and the filter raises torque, which deepens the
slide. Evidence:

1. the ellipse at mu = 0.3 and 5 and 7 m/s;
2. L_gL_f h of both filters at states of the scheduled run;
3. how often each filter commands more torque than the driver asks, in the transition;
4. the transition with two diagnostic filters, each without one ingredient: a fixed filter
   carrying the scheduled ellipse frozen at 7 m/s (no V-dependence at all), and a scheduled
   filter whose L_gL_f h leaves out the speed channel (h, L_f h and L_f^2 h unchanged). Both
   are built in a temporary folder; neither is part of the product (the second drops a true
   term of the constraint);
5. with ``--scan``: the scheduled filter's transition at seven gain settings.
"""
from __future__ import annotations

import argparse
import dataclasses
import re
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from ..vehicles.config import GENERATED_DIR, load_vehicle, write_vehicle_variant

STATES = ((0.15, -0.98, 7.0, 0.0, 0.0), (0.649, -0.971, 6.275, -0.625, 664.0))
SCAN = ({}, {"w_tau": 2e-6}, {"w_tau": 1e-5}, {"alpha0": 1.0, "alpha1": 8.0},
        {"alpha0": 0.5, "alpha1": 12.0}, {"alpha0": 1.0, "alpha1": 4.0}, {"d_margin": 0.5})


def scheduled_variant(folder: Path, tag: str, without_speed_channel: bool = False, **changes):
    """A scheduled filter of the default vehicle with gains/d_margin changed, and optionally
    with the speed channel left out of L_gL_f h, compiled into ``folder``."""
    from ..bindings.library import compile_generated
    from ..bindings.scheduled import ScheduledFilter
    from ..codegen import generate as gen
    from ..symbolic import spec as spec_module
    from ..symbolic.barrier import LieTerms, lie_terms

    config = load_vehicle()
    gains = dataclasses.replace(config.gains,
                                **{k: v for k, v in changes.items() if k != "d_margin"})
    config = dataclasses.replace(config, gains=gains, single_precision=False,
                                 d_margin=changes.get("d_margin", config.d_margin))
    exact = spec_module.scheduled_lie_terms

    def no_speed_channel(x, mu, f, g, cfg, schedule):
        from ..symbolic.schedule_form import scheduled_ellipse_sx

        full = exact(x, mu, f, g, cfg, schedule)
        k = ca.SX.sym("k", 3)  # the ellipse frozen at the current speed for the input term
        r, beta = x[0], x[1]
        frozen = (schedule["fit"]["d"] - cfg.d_margin) - (k[0] * beta**2 + k[1] * beta * r
                                                           + k[2] * r**2)
        a, b, c, _ = scheduled_ellipse_sx(x[2], mu, schedule)
        lglfh = ca.substitute([lie_terms(frozen, x, f, g).lglfh], [k], [ca.vertcat(a, b, c)])[0]
        return LieTerms(full.h, full.lfh, full.lf2h, lglfh, full.lgh)

    folder = folder / tag
    folder.mkdir(parents=True, exist_ok=True)
    if without_speed_channel:
        spec_module.scheduled_lie_terms = no_speed_channel
    try:
        files = next(f for f in gen.generate(config, folder) if "sched" in f.source.name)
    finally:
        spec_module.scheduled_lie_terms = exact
    return ScheduledFilter(compile_generated(files.source, f"_slipguard_diag_{tag}"))


def fixed_with_scheduled_ellipse(folder: Path, V: float = 7.0, mu: float = 0.3):
    """The default fixed filter carrying the scheduled ellipse at (V, mu), compiled into
    ``folder``."""
    from ..bindings.filter import SafetyFilter
    from ..symbolic.schedule_file import load_schedule
    from ..symbolic.schedule_form import scheduled_ellipse

    a, b, c, d = (float(v) for v in scheduled_ellipse(V, mu, load_schedule()))
    vehicle = write_vehicle_variant(folder / "martyfrozen.toml", "slipguard_frozen_",
                                    name="martyfrozen")
    env = (GENERATED_DIR / "marty.envelope.toml").read_text()
    env = re.sub(r"\[ellipse\]\na = .*\nb = .*\nc = .*\nd = .*\n",
                 f"[ellipse]\na = {a!r}\nb = {b!r}\nc = {c!r}\nd = {d!r}\n", env)
    envelope = folder / "martyfrozen.envelope.toml"
    envelope.write_text(env)
    return SafetyFilter.from_config(vehicle, envelope_path=envelope, cache=folder / "build")


def _transition(filt, mu=None):
    from .runs import run_scenario
    from .scheduled import WithFixedEstimate

    return run_scenario(filt if mu is None else WithFixedEstimate(filt, mu), "transition")


def main(argv=None) -> None:
    from ..bindings.filter import SafetyFilter
    from ..bindings.scheduled import ScheduledFilter
    from ..symbolic.schedule_file import load_schedule
    from ..symbolic.schedule_form import scheduled_ellipse

    parser = argparse.ArgumentParser(prog="python -m slipguard.sim.speed_channel",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scan", action="store_true", help="also the seven-point gain scan")
    args = parser.parse_args(argv)
    fixed, sched = SafetyFilter(), ScheduledFilter()
    data = load_schedule()
    print("1. scheduled ellipse (a, b, c, d) at mu = 0.3:")
    for V in (5.0, 7.0):
        print(f"   V = {V:g} m/s: " + ", ".join(f"{float(v):.3f}"
                                                for v in scheduled_ellipse(V, 0.3, data)))
    print("2. L_gL_f h [delta, tau] at (r, beta, V, delta, tau):")
    for x in STATES:
        xa = np.array(x)
        print(f"   {x}: fixed {np.array2string(fixed.terms(xa)[3], precision=6)}, "
              f"scheduled {np.array2string(sched.terms(xa, 0.3)[3], precision=6)}")
    print("3. transition: steps with the commanded torque rate above the driver's:")
    for name, filt, mu in (("fixed", fixed, None), ("scheduled", sched, 0.3)):
        log, row = _transition(filt, mu)
        ok = np.isfinite(log.u[:, 1])
        raised = float(np.mean(log.u[ok, 1] > log.u_des[ok, 1] + 1.0))
        print(f"   {name:<10} {raised:6.1%} of {int(ok.sum())} steps; spun {row['spun_out']}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        print("4. transition with the diagnostic filters:")
        row = _transition(fixed_with_scheduled_ellipse(tmp))[1]
        print(f"   fixed, scheduled ellipse frozen at 7 m/s: spun {row['spun_out']}, "
              f"min h {row['min_h']:.3f}")
        row = _transition(scheduled_variant(tmp, "nospeed", without_speed_channel=True), 0.3)[1]
        print(f"   scheduled without the speed channel in L_gL_f h: spun {row['spun_out']}, "
              f"min h {row['min_h']:.3f}")
        if args.scan:
            print("5. scheduled filter's transition over gain settings:")
            for k, changes in enumerate(SCAN):
                row = _transition(scheduled_variant(tmp, f"scan{k}", **changes), 0.3)[1]
                print(f"   {changes or 'the vehicle file'}: spun {row['spun_out']}, "
                      f"min h {row['min_h']:.3f}")


if __name__ == "__main__":
    main()
