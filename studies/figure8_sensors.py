"""``python -m studies.figure8_sensors [--seeds A-B] [--smooth TAU]``: the figure-8 emulation
with perfect sensors beside its noisy runs, for every filter ``sim.compare`` runs (the paper's, the
one-step and the default look-ahead filters, each scheduled build told the car's 0.27, each
friction-aware one reset).

The emulated car is ``sim.experiment.MismatchedCar``; with clean sensors its noise is zero, so
the run is the same on every seed and is run once. Prints per filter the clean run's verdict
(spun, or the transitions made of five) and its intervention (``metrics.intervention_figures``:
takeover, switches per 60 s, steering and torque roughness, as ``sim.compare``'s table), and,
with ``--seeds``, the same figures pooled over those noise seeds (``sim.compare``'s figure-8
column; the held-out seeds 10000-10019 take about 10 minutes). What the two columns separate:
the intervention that answers to the drive from the one that answers to the sensors.
``--smooth TAU`` puts every filter behind a host that low-passes its measurements
(``sim.sensors.Smoothed``), to weigh that pre-filter on the held-out seeds.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from slipguard.sim.compare import families, filter_variants, seed_range
from slipguard.sim.experiment import FIGURE8_TRANSITIONS, MismatchedCar
from slipguard.sim.friction_aware import figure8_run
from slipguard.sim.loop import NO_NOISE
from slipguard.sim.metrics import intervention_figures
from slipguard.sim.sensors import Smoothed

CLEAN_CAR = MismatchedCar(noise=NO_NOISE)


def verdict(row: dict) -> str:
    """"spun", or the transitions made of the script's five."""
    return "spun" if row["spun_out"] else f"{row['transitions']} of {FIGURE8_TRANSITIONS}"


def felt(rows: list[dict]) -> str:
    """The runs' pooled intervention, as sim.compare prints it (roughness over unspun runs)."""
    iv = intervention_figures([r["iv_sums"] for r in rows], [r["spun_out"] for r in rows])
    rough = [iv["steer_roughness"], iv["torque_roughness"]]
    shown = ", ".join(f"{v:.2f}×" if np.isfinite(v) else "–" for v in rough)
    return f"{100 * iv['takeover']:.1f} %, {60 * iv['switches_per_s']:.0f}, {shown}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m studies.figure8_sensors",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", default="", help="noise seeds A-B to pool beside it")
    parser.add_argument("--families", default="paper,one-step,look-ahead",
                        help="sim.compare's families to run, comma-separated")
    parser.add_argument("--smooth", type=float, default=0.0,
                        help="every filter behind a host that low-passes r, beta, V with this "
                        "time constant [s] (sim.sensors.Smoothed; 0: none)")
    args = parser.parse_args(argv)
    seeds = seed_range(args.seeds) if args.seeds else []
    wanted = args.families.split(",")
    t0 = time.perf_counter()

    def fresh(fam, k):
        # filter_variants hands each run its filters afresh (the friction-aware one reset)
        filt = filter_variants(fam, CLEAN_CAR.mu)[k][1]
        return Smoothed(filt, args.smooth) if args.smooth > 0 else filt

    print("| filter | clean: verdict | clean: takeover, switches per 60 s, roughness steering, "
          "torque |" + (f" noisy, seeds {args.seeds}: passed, spun; takeover, switches per "
                        "60 s, roughness steering, torque |" if seeds else ""))
    print("|---|---|---|" + ("---|" if seeds else ""))
    for fam in (f for f in families() if f.name in wanted):
        labels = [label for label, _ in filter_variants(fam, CLEAN_CAR.mu)]
        for k, label in enumerate(labels):
            clean = figure8_run(fresh(fam, k), 1, CLEAN_CAR)[1]
            shown = label + (f" (smoothed {args.smooth:g} s)" if args.smooth > 0 else "")
            cells = [shown, verdict(clean), felt([clean])]
            if seeds:
                noisy = [figure8_run(fresh(fam, k), seed)[1] for seed in seeds]
                passed = sum(verdict(r) == f"{FIGURE8_TRANSITIONS} of {FIGURE8_TRANSITIONS}"
                             for r in noisy)
                spun = sum(r["spun_out"] for r in noisy)
                cells.append(f"{passed} of {len(noisy)}, {spun} spun; {felt(noisy)}")
            print("| " + " | ".join(cells) + " |", flush=True)
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
