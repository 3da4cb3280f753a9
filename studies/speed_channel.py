"""``python -m studies.speed_channel [--scan]``: why the scheduled one-step filter
(vehicles/marty-bounded.toml's, ``ScheduledFilter.bounded()``) spins the paper's transition
scenario (the fixed one keeps it). Prints the evidence docs/results.md quotes.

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
import tempfile
from pathlib import Path

import numpy as np

from slipguard.bindings.filter import SafetyFilter
from slipguard.bindings.library import compile_generated
from slipguard.bindings.scheduled import ScheduledFilter
from slipguard.codegen.generate import builds_of, generate
from slipguard.codegen.render import Build
from slipguard.sim.runs import run_scenario
from slipguard.sim.scheduled import WithFixedEstimate
from slipguard.symbolic.schedule_file import load_schedule
from slipguard.symbolic.schedule_form import scheduled_ellipse
from slipguard.vehicles.config import BOUNDED_VEHICLE, Ellipse, load_vehicle, write_vehicle_variant

STATES = ((0.15, -0.98, 7.0, 0.0, 0.0), (0.649, -0.971, 6.275, -0.625, 664.0))
SCAN = ({}, {"w_tau": 2e-6}, {"w_tau": 1e-5}, {"alpha0": 1.0, "alpha1": 8.0},
        {"alpha0": 0.5, "alpha1": 12.0}, {"alpha0": 1.0, "alpha1": 4.0}, {"d_margin": 0.5})


def scheduled_variant(folder: Path, tag: str, without_speed_channel: bool = False, **changes):
    """A scheduled filter of the default vehicle with gains/d_margin changed, and optionally
    with the speed channel left out of L_gL_f h (codegen's ``speed_channel`` parameter),
    compiled into ``folder``."""
    config = load_vehicle(BOUNDED_VEHICLE)
    gains = dataclasses.replace(config.gains,
                                **{k: v for k, v in changes.items() if k != "d_margin"})
    config = dataclasses.replace(config, gains=gains, single_precision=False,
                                 d_margin=changes.get("d_margin", config.d_margin))
    folder = folder / tag
    files = generate(config, folder, [Build(config.prefix + "sched_", scheduled=True)],
                     speed_channel=not without_speed_channel)[0]
    return ScheduledFilter(compile_generated(files.source, f"_slipguard_diag_{tag}"))


def fixed_with_scheduled_ellipse(folder: Path, V: float = 7.0, mu: float = 0.3):
    """The default fixed filter carrying the scheduled ellipse at (V, mu) (given to the vehicle
    file's loader, no file edited), compiled into ``folder``."""
    a, b, c, d = (float(v) for v in scheduled_ellipse(V, mu, load_schedule()))
    path = write_vehicle_variant(folder / "martyfrozen.toml", "slipguard_frozen_",
                                 name="martyfrozen", source=BOUNDED_VEHICLE)
    config = load_vehicle(path, ellipse=Ellipse(a, b, c, d))
    files = generate(config, folder / "frozen", builds_of(config))[0]
    return SafetyFilter(compile_generated(files.source, "_slipguard_diag_frozen"))


def _transition(filt, mu=None):
    return run_scenario(filt if mu is None else WithFixedEstimate(filt, mu), "transition")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m studies.speed_channel",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scan", action="store_true", help="also the seven-point gain scan")
    args = parser.parse_args(argv)
    fixed, sched = SafetyFilter.bounded(), ScheduledFilter.bounded()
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
