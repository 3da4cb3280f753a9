"""``python -m slipguard.reproduce`` (``make reproduce``): everything behind docs/results.md that
is neither the main job (``make demo``) nor the campaign (``make campaign``).

1. the one-step filter scheduled on speed and friction in two scenarios (an accelerating drift,
   a friction drop) beside the fixed one, and both scheduled filters with a late friction
   estimate;
2. every closed-loop run with the default friction-aware filter (the estimator in the loop)
   beside the default fixed and scheduled ones;
3. every closed-loop run with every filter family side by side (paper, one-step, look-ahead;
   fixed, told the friction, friction-aware), the figure-8 on held-out seeds 10000-10009;
4. the benchmark against Clarabel and the deterministic costs (shorter than ``make bench``).
Everything goes under one output folder; the long parts show progress bars.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from . import bench, results
from .bindings.filter import SafetyFilter
from .bindings.scheduled import ScheduledFilter
from .sim.compare import compare, summary_lines
from .sim.friction_aware import friction_aware_report, requirement_lines
from .sim.scheduled import mu_drop_delay_sweep, scheduled_report


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m slipguard.reproduce", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    f, bounded = SafetyFilter(), SafetyFilter.bounded()
    print("== 1. beyond the paper: the one-step filter scheduled on speed and friction")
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
    results.write(extra, args.out / "scheduled", stem="results")
    print("\n== 2. the default friction-aware filter (estimator in the loop, the look-ahead "
          "rollout at mu_used) beside the default fixed and scheduled ones")
    fa_rows = friction_aware_report(args.out / "friction_aware")
    results.print_table(fa_rows)
    print("\n".join(requirement_lines(fa_rows, f.envelope["v_ref"])))
    results.write(fa_rows, args.out / "friction_aware", stem="friction_aware")
    print("\n== 3. every filter side by side (figure-8: held-out seeds 10000-10009)")
    runs = compare(progress=True)
    print("\n".join(summary_lines(runs)))
    for part, part_rows in runs.items():
        results.write(part_rows, args.out / "compare", stem=part)
    print("\n== 4. benchmark (a shorter run than make bench's: 21 rounds, 5000 fuzz inputs)")
    bench.run(rounds=21, fuzz=5000, progress=True)


if __name__ == "__main__":
    main()
