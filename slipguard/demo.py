"""``python -m slipguard.demo`` (``make demo``): the main job with the default vehicle, in a few
minutes.

1. the safe set: the MPRE phase portraits and the MPREl (the paper's Fig. 3);
2. the filter's answer on a handful of named states;
3. the paper's three scenarios, both directions, with and without the filter, and the
   figure-8 emulation on a mismatched car with its post-hoc replay: figures, results table
   (printed, CSV, JSON) and the drive log, for the default (look-ahead) filter and, under
   ``one-step/``, the one-step filter; the intervention figures (request against command, the
   paper, one-step and look-ahead filters side by side);
4. the headline table on a sample of the held-out campaign (the first ``--episodes`` constant
   and ``--drop-episodes`` drop episodes of seed 20000; ``make campaign`` runs all 1500).

Everything goes under one output folder. ``make reproduce`` (``slipguard.reproduce``) runs the
rest behind docs/results.md and a short benchmark.
"""
from __future__ import annotations

import argparse
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from . import campaign, headline
from .bindings.filter import SafetyFilter
from .cli import cmd_envelope
from .intervention_figures import intervention_report
from .sim.report import full_report
from .vehicles.config import DEFAULT_VEHICLE

SAMPLE_EPISODES = (60, 30)  # constant, drop: the demo's sample of the held-out campaign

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
    """One line per named state: request, answer, h, blend factor and status."""
    print(f"{f!r}")
    print(f"{'state':<32}{'request':>22}{'filtered':>22}{'h':>9}{'blend':>7}{'recovery':>10}"
          f"  status")
    for name, x, u_des in NAMED_STATES:
        u, info = f.step(np.array(x), np.array(u_des))
        req = f"[{u_des[0]:6.2f}, {u_des[1]:8.0f}]"
        got = f"[{u[0]:6.2f}, {u[1]:8.0f}]"
        print(f"{name:<32}{req:>22}{got:>22}{info.h:9.3f}{info.blend:7.2f}"
              f"{str(info.recovery):>10}  {info.status.name}")


def headline_sample(out: Path, episodes: tuple[int, int], workers: int = 2) -> str:
    """The headline table on the first ``episodes`` (constant, drop) of the held-out seed."""
    campaign.run_sets(campaign.SETS, dict(zip(campaign.SETS, episodes)),
                      campaign.HELD_OUT_SEED, headline.FILTERS,
                      "process" if workers > 1 else "serial", workers, out, progress=True)
    return headline.from_summary(out)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m slipguard.demo", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    parser.add_argument("--episodes", type=int, default=SAMPLE_EPISODES[0],
                        help="constant-friction episodes of the headline sample")
    parser.add_argument("--drop-episodes", type=int, default=SAMPLE_EPISODES[1],
                        help="friction-drop episodes of the headline sample")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    print("== 1. the safe set")
    cmd_envelope(SimpleNamespace(vehicle=DEFAULT_VEHICLE, out=args.out / "envelope"))
    f = SafetyFilter()
    print("\n== 2. the default (look-ahead) filter on named states")
    show_named_states(f)
    print("\n== 3. closed loop: the paper's scenarios and the figure-8 emulation")
    full_report(f, args.out, progress=True)
    print(f"(figures, results.csv/json and the drive log under {args.out}/)")
    bounded = SafetyFilter.bounded()
    print(f"\n== 3'. the same with the one-step filter ({bounded.name})")
    full_report(bounded, args.out / "one-step", progress=True)
    print(f"(under {args.out}/one-step/)")
    intervention_report(args.out / "intervention")
    print(f"(what a driver feels, paper / one-step / look-ahead side by side: "
          f"{args.out}/intervention/intervention-figure8.png, intervention-episode.png)")
    print(f"\n== 4. the headline table on the first {args.episodes} + {args.drop_episodes} "
          f"episodes of held-out seed {campaign.HELD_OUT_SEED} (make campaign: 1000 + 500)")
    print(headline_sample(args.out / "headline", (args.episodes, args.drop_episodes)))


if __name__ == "__main__":
    main()
