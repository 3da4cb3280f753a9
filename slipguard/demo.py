"""``python -m slipguard.demo`` (``make demo``): the main job with the default vehicle.

1. the safe set: the MPRE phase portraits and the MPREl (the paper's Fig. 3);
2. the filter's answer on a handful of named states;
3. the paper's three scenarios, both directions, with and without the filter, and the
   figure-8 emulation on a mismatched car with its post-hoc replay: figures, results table
   (printed, CSV, JSON) and the drive log, for the default (backup-set) filter and (3', under
   bounded/) the one-step filter; then (3b) the one-step filter scheduled on speed and
   friction in two scenarios (an accelerating drift, a friction drop) beside the fixed one,
   and both scheduled filters with a late friction estimate; then (3c) every closed-loop
   run with the default friction-aware filter (the estimator in the loop) beside the default
   fixed and scheduled ones; then (3d) every
   closed-loop run with every filter family side by side (paper, one-step, backup-set; fixed,
   told the friction, friction-aware), the figure-8 on held-out seeds;
4. the benchmark against Clarabel and the deterministic costs (shorter than ``make bench``).
Everything goes under one output folder.
"""
from __future__ import annotations

import argparse
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from . import bench, results
from .bindings.filter import SafetyFilter
from .bindings.scheduled import ScheduledFilter
from .cli import cmd_envelope
from .sim.compare import compare, summary_lines
from .sim.friction_aware import friction_aware_report, requirement_lines
from .intervention_figures import intervention_report
from .sim.report import full_report
from .sim.scheduled import mu_drop_delay_sweep, scheduled_report
from .vehicles.config import DEFAULT_VEHICLE

# (name, x = [r rad/s, beta rad, V m/s, delta rad, tau N m], request [delta_dot, tau_dot])
NAMED_STATES = (
    ("straight, gentle request", [0.0, 0.0, 7.0, 0.0, 100.0], [0.2, 500.0]),
    ("drift equilibrium (paper)", [0.44, -0.44, 6.48, -0.297, 415.0], [0.5, 3000.0]),
    ("deep drift, more torque asked", [0.60, -0.70, 7.0, -0.20, 700.0], [1.0, 20000.0]),
    ("transition start (paper)", [0.15, -0.98, 7.0, 0.10, 800.0], [2.0, 10000.0]),
    ("bad sensor: NaN yaw rate", [float("nan"), 0.0, 7.0, 0.0, 0.0], [0.1, 0.0]),
    ("standstill", [0.0, 0.0, 0.2, 0.0, 0.0], [0.1, 0.0]),
)


def show_named_states(f: SafetyFilter) -> None:
    """One line per named state: request, answer, h and status."""
    print(f"{f!r}")
    print(f"{'state':<32}{'request':>22}{'filtered':>22}{'h':>9}{'active':>8}{'recovery':>10}"
          f"  status")
    for name, x, u_des in NAMED_STATES:
        u, info = f.step(np.array(x), np.array(u_des))
        req = f"[{u_des[0]:6.2f}, {u_des[1]:8.0f}]"
        got = f"[{u[0]:6.2f}, {u[1]:8.0f}]"
        print(f"{name:<32}{req:>22}{got:>22}{info.h:9.3f}{str(info.active):>8}"
              f"{str(info.recovery):>10}  {info.status.name}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m slipguard.demo", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    print("== 1. the safe set")
    cmd_envelope(SimpleNamespace(vehicle=DEFAULT_VEHICLE, out=args.out / "envelope"))
    f = SafetyFilter()
    print("\n== 2. the filter on named states")
    show_named_states(f)
    print("\n== 3. closed loop: the paper's scenarios and the figure-8 emulation")
    rows = full_report(f, args.out, progress=True)
    print(f"(figures, results.csv/json and the drive log under {args.out}/)")
    intervention_report(args.out / "intervention")
    print(f"(what a driver feels, paper / one-step / default side by side: "
          f"{args.out}/intervention/intervention-figure8.png, intervention-episode.png)")
    bounded = SafetyFilter.bounded()
    print(f"\n== 3'. the same with the one-step filter ({bounded.name}, variant "
          f"{bounded.variant})")
    full_report(bounded, args.out / "bounded", progress=True)
    print(f"(under {args.out}/bounded/)")
    print("\n== 3b. beyond the paper: the one-step filter scheduled on speed and friction")

    extra = scheduled_report(bounded, ScheduledFilter.bounded(), args.out / "scheduled")
    results.print_table(extra)
    for row in extra:
        if "time_to_12_s" in row:
            print(f"{row['run']:<22}{row['filter']:<13}reaches 12 m/s at t = "
                  f"{row['time_to_12_s']:.2f} s" if row["time_to_12_s"] == row["time_to_12_s"]
                  else f"{row['run']:<22}{row['filter']:<13}does not reach 12 m/s")

    for g in (ScheduledFilter.bounded(), ScheduledFilter()):
        for row in mu_drop_delay_sweep(g):
            print(f"{row['run']:<34}scheduled {g.variant}: spun "
                  f"{'yes' if row['spun_out'] else 'no'}, min h {row['min_h']:.3f}")
    print("\n== 3c. the default friction-aware filter (estimator in the loop, the backup "
          "filter's rollout at mu_used) beside the default fixed and scheduled ones")
    fa_rows = friction_aware_report(args.out / "friction_aware")
    results.print_table(fa_rows)
    print("\n".join(requirement_lines(fa_rows, f.envelope["v_ref"])))
    results.write(fa_rows, args.out / "friction_aware", stem="friction_aware")
    results.write(rows + extra, args.out, stem="results")
    print("\n== 3d. every filter side by side (figure-8: held-out seeds 10000-10009)")
    runs = compare()
    print("\n".join(summary_lines(runs)))
    for part, part_rows in runs.items():
        results.write(part_rows, args.out / "compare", stem=part)
    print("\n== 4. benchmark (a shorter run than make bench's: 21 rounds, 5000 fuzz inputs)")
    bench.run(rounds=21, fuzz=5000)


if __name__ == "__main__":
    main()
